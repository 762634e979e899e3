//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use taut_multibody::Model;

/// The hand-written test models, `tests/models/NAME_{bodies,cables}.xml`.
pub const MODELS: [&str; 6] = [
    "point_xz",
    "arm_2r",
    "spatial_8",
    "chain_us",
    "planar_tree",
    "axis_zoo",
];

pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/models")
}

pub fn bodies_path(name: &str) -> PathBuf {
    models_dir().join(format!("{name}_bodies.xml"))
}

pub fn cables_path(name: &str) -> PathBuf {
    models_dir().join(format!("{name}_cables.xml"))
}

pub fn load(name: &str) -> Model {
    Model::from_caspr(bodies_path(name), cables_path(name), None)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// SplitMix64: a small deterministic generator (no `rand` dependency).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi].
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// A configuration drawn uniformly within the model's joint limits.
pub fn sample_q(model: &Model, rng: &mut Rng) -> Vec<f64> {
    let (lo, hi) = (model.q_min(), model.q_max());
    lo.iter()
        .zip(&hi)
        .map(|(&a, &b)| {
            assert!(
                a.is_finite() && b.is_finite(),
                "test models need finite limits"
            );
            rng.range(a, b)
        })
        .collect()
}

/// Central difference of a vector function along coordinate i.
pub fn central<F: Fn(&[f64]) -> Vec<f64>>(f: F, q: &[f64], i: usize, h: f64) -> Vec<f64> {
    let mut qp = q.to_vec();
    let mut qm = q.to_vec();
    qp[i] += h;
    qm[i] -= h;
    let (a, b) = (f(&qp), f(&qm));
    a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect()
}
