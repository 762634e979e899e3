//! The one numeric guard at the input boundary, and overflow-safe norms.
//!
//! Every number taut reads — from a study file, a network file or the
//! command line — passes one of [`signed`], [`positive`] or
//! [`non_negative`] before it is used. The accepted range is
//! `|x| ≤ MAX_MAGNITUDE = 1e12`, and `x ≥ MIN_POSITIVE = 1e-12` for the
//! quantities that must be positive (lengths, yield forces). The reason:
//! within it every product the maths forms (a length times a yield times a
//! torque is at most 1e36, its square 1e72) is far from f64's overflow at
//! 1.8e308, so `S∞`, `S₂`, the range test and the tensions evaluate correctly
//! even when yields, lengths and torques are 24 orders of magnitude apart —
//! and a value outside it (1e155 N, a `nan` typed into a study) is refused
//! with its name instead of coming out as a perfect saturation of 0.
//!
//! The norms the range test uses ([`norm2`]) are scaled by the largest
//! entry, so they cannot overflow or underflow whatever the caller passes.
//! The GPU kernel computes in f32 and accepts a narrower range; it checks
//! its own inputs (`engine::gpu::encode`).

use std::fmt::Display;

/// Largest magnitude of any number taut accepts.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Smallest value of a quantity that must be positive (a length, a yield).
pub const MIN_POSITIVE: f64 = 1e-12;

/// A number outside the range taut accepts.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NumberError {
    #[error("{what} = {value} is not a finite number")]
    NotFinite { what: String, value: f64 },
    #[error("{what} = {value:e} is beyond the range taut accepts (|x| ≤ 1e12); rescale the units")]
    TooLarge { what: String, value: f64 },
    #[error("{what} must be > 0 (at least 1e-12), got {value}")]
    NotPositive { what: String, value: f64 },
    #[error("{what} must be ≥ 0, got {value}")]
    Negative { what: String, value: f64 },
}

fn finite_bounded(what: &dyn Display, v: f64) -> Result<f64, NumberError> {
    if !v.is_finite() {
        return Err(NumberError::NotFinite {
            what: what.to_string(),
            value: v,
        });
    }
    if v.abs() > MAX_MAGNITUDE {
        return Err(NumberError::TooLarge {
            what: what.to_string(),
            value: v,
        });
    }
    Ok(v)
}

/// `v` finite with `|v| ≤ MAX_MAGNITUDE` (a coordinate, a torque, a factor).
pub fn signed(what: impl Display, v: f64) -> Result<f64, NumberError> {
    finite_bounded(&what, v)
}

/// `v` finite with `MIN_POSITIVE ≤ v ≤ MAX_MAGNITUDE` (a length, a yield).
pub fn positive(what: impl Display, v: f64) -> Result<f64, NumberError> {
    let v = finite_bounded(&what, v)?;
    if v < MIN_POSITIVE {
        return Err(NumberError::NotPositive {
            what: what.to_string(),
            value: v,
        });
    }
    Ok(v)
}

/// `v` finite with `0 ≤ v ≤ MAX_MAGNITUDE` (a mass, an inertia).
pub fn non_negative(what: impl Display, v: f64) -> Result<f64, NumberError> {
    let v = finite_bounded(&what, v)?;
    if v < 0.0 {
        return Err(NumberError::Negative {
            what: what.to_string(),
            value: v,
        });
    }
    Ok(v)
}

/// [`signed`] of every entry, naming it `what[i]`.
pub fn signed_all(what: impl Display, v: &[f64]) -> Result<(), NumberError> {
    for (i, x) in v.iter().enumerate() {
        signed(format_args!("{what}[{i}]"), *x)?;
    }
    Ok(())
}

/// Keys whose integers are identifiers, not quantities (exempt from the
/// magnitude bound of [`check_toml`]).
const NOT_QUANTITIES: &[&str] = &["seed"];

/// The guard over a whole TOML file before it is deserialized: every
/// number in it, at any depth, is finite and `|x| ≤ MAX_MAGNITUDE` (its
/// error names the key, e.g. `axes[0].range[1]`). Text that is not TOML
/// passes here; the typed parse that follows reports its syntax. The typed
/// validation then applies the stricter per-quantity rules ([`positive`]).
pub fn check_toml(src: &str) -> Result<(), NumberError> {
    let Ok(table) = toml::from_str::<toml::Table>(src) else {
        return Ok(());
    };
    fn walk(v: &toml::Value, path: &mut String, key: &str) -> Result<(), NumberError> {
        match v {
            toml::Value::Float(x) => signed(&*path, *x).map(|_| ()),
            toml::Value::Integer(i) if !NOT_QUANTITIES.contains(&key) => {
                signed(&*path, *i as f64).map(|_| ())
            }
            toml::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    let len = path.len();
                    path.push_str(&format!("[{i}]"));
                    walk(x, path, key)?;
                    path.truncate(len);
                }
                Ok(())
            }
            toml::Value::Table(t) => {
                for (k, x) in t {
                    let len = path.len();
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(k);
                    walk(x, path, k)?;
                    path.truncate(len);
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    let mut path = String::new();
    walk(&toml::Value::Table(table), &mut path, "")
}

/// `‖v‖₂`, scaled by the largest entry so that it neither overflows nor
/// underflows (`‖(1e200, 1e200)‖ = 1.414e200`, not ∞). NaN in, NaN out.
pub fn norm2(v: impl IntoIterator<Item = f64> + Clone) -> f64 {
    let scale = v.clone().into_iter().fold(0.0f64, |a, x| {
        if x.is_nan() || a.is_nan() {
            f64::NAN
        } else {
            a.max(x.abs())
        }
    });
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    scale
        * v.into_iter()
            .map(|x| {
                let y = x / scale;
                y * y
            })
            .sum::<f64>()
            .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guards_refuse_what_they_name() {
        assert!(matches!(
            signed("tau[0]", f64::NAN),
            Err(NumberError::NotFinite { .. })
        ));
        assert!(matches!(
            signed("tau[0]", 1e155),
            Err(NumberError::TooLarge { .. })
        ));
        assert_eq!(signed("tau[0]", -1e12), Ok(-1e12));
        assert!(matches!(
            positive("yield", 0.0),
            Err(NumberError::NotPositive { .. })
        ));
        assert!(matches!(
            positive("yield", 1e-13),
            Err(NumberError::NotPositive { .. })
        ));
        assert!(matches!(
            non_negative("mass", -1.0),
            Err(NumberError::Negative { .. })
        ));
        let e = signed_all("tau", &[1.0, f64::INFINITY]).unwrap_err();
        assert!(e.to_string().starts_with("tau[1] = inf"), "{e}");
    }

    #[test]
    fn toml_guard_names_the_key_of_any_number() {
        let e = check_toml("a = 1\n[[axes]]\nrange = [0.0, 1e200]\n").unwrap_err();
        assert!(e.to_string().starts_with("axes[0].range[1] = 1e200"), "{e}");
        let e = check_toml("[limits]\nv = nan\n").unwrap_err();
        assert!(matches!(e, NumberError::NotFinite { .. }), "{e}");
        assert!(check_toml("seed = 123456789012345678\nx = -1e12\n").is_ok());
        assert!(check_toml("not toml [").is_ok());
        assert!(check_toml("n = 10000000000000\n").is_err());
    }

    #[test]
    fn scaled_norm_neither_overflows_nor_underflows() {
        let big = norm2([1e200, 1e200]);
        assert!((big / 1e200 - 2f64.sqrt()).abs() < 1e-15, "{big}");
        let tiny = norm2([3e-200, 4e-200]);
        assert!((tiny / 1e-200 - 5.0).abs() < 1e-14, "{tiny}");
        assert_eq!(norm2([0.0, 0.0]), 0.0);
        assert!(norm2([1.0, f64::NAN]).is_nan());
        assert!(norm2([f64::NAN, 1.0]).is_nan());
        assert_eq!(norm2([3.0, -4.0]), 5.0);
    }
}
