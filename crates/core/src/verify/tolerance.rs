//! The tolerance a stored value must meet, by the backend that made its
//! field and the dtype it is stored in.

use serde::{Deserialize, Serialize};

/// The tolerance a stored value must meet: `rel·max(scale, |ref|) + rounding·|ref|`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    pub rel: f64,
    pub rounding: f64,
}

impl Tolerance {
    /// The tolerance for a field made by `backend` and stored as `dtype`
    /// (`float32`/`float64`).
    pub fn for_field(backend: &str, dtype: &str) -> Tolerance {
        let f32_storage = dtype != "float64";
        let rounding = if f32_storage {
            f32::EPSILON as f64
        } else {
            0.0
        };
        if backend == "cpu" {
            Tolerance {
                rel: if f32_storage { 1e-6 } else { 1e-7 },
                rounding,
            }
        } else {
            // gpu (f32 arithmetic), merged `cpu+gpu`, or unknown: the loosest.
            Tolerance {
                rel: 1e-4,
                rounding,
            }
        }
    }

    pub fn at(&self, reference: f64, scale: f64) -> f64 {
        self.rel * scale.max(reference.abs()) + self.rounding * reference.abs()
    }

    pub fn describe(&self, scale: &str) -> String {
        if self.rounding > 0.0 {
            format!(
                "{:.0e}·max({scale}, |ref|) + {:.2e}·|ref| (float32 rounding)",
                self.rel, self.rounding
            )
        } else {
            format!("{:.0e}·max({scale}, |ref|)", self.rel)
        }
    }
}
