//! Path constraints as linear inequalities in `(u, x) = (s̈, ṡ²)` (MATH.md §8).
//!
//! Along `q(s)`: `q̇ = q' ṡ`, `q̈ = q' s̈ + q'' ṡ²`, so
//! `τ = M q' u + (M q'' + V(q, q') q') x + g(q) =: m(s) u + c(s) x + g(s)`
//! (`V(q, q̇)` is linear in `q̇`, hence `V(q, q'ṡ) q'ṡ = V(q, q') q' ṡ²`).
//!
//! **Tension bounds.** The paper's admissible set is `0 ≤ t ≤ f_y`. Bounds
//! `t_min ≤ t ≤ t_max` (Fig. 7: 5 ≤ t ≤ 95 N) are the same problem in
//! `t' = t − t_min` with yield `f_y' = t_max − t_min`, because
//! `G t = G t' + G t_min`: the saturation maths runs on `f_y'` and the torque
//! `τ' = τ − G t_min`. [`TensionBounds`] is the one place that does this shift;
//! every tension the solver reports is shifted back, `t = t_min + t'`.
//!
//! **Theorem 2** (`λ` free): `τ'` must lie in the torque zonotope, i.e. for
//! every facet `F` of [`Prepared`], `−1 ≤ c̃_Fᵀτ' − o_F ≤ 1`.
//! **Corollary 2** (`λ₂`): `D t₂' − e = ls_offset + ls_matrix·τ'` must lie in
//! `[−1, 1]` (`0 ≤ t₂' ≤ f_y'`), `2m` inequalities.
//! When `rank G < n`, both add `|p_iᵀτ'| ≤ ε` for the rows of the projector
//! onto `range(G)⊥` (`ε` = [`Prepared::range_abs_tol`]): `τ` must be producible.
//!
//! Each row `(a, b, c)` means `a u + b x ≤ c`.

use crate::trajectory::path::{Path, PathPoint};
use crate::trajectory::MinTimeError;
use nalgebra::{DMatrix, DVector};
use taut_core::model::{AnyDynamics, AnyNetwork};
use taut_core::saturation::{self, Prepared};

/// Which tension solution the constraint is built on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Theorem 2: any admissible tension (`λ` free, the exact torque zonotope).
    LambdaFree,
    /// Corollary 2: the least-squares tensions `t₂` (`λ = λ₂`).
    Lambda2,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::LambdaFree => "lambda-free",
            Method::Lambda2 => "lambda2",
        }
    }
}

/// Per-tendon bounds `t_min ≤ t ≤ t_max` (N).
#[derive(Clone, Debug, PartialEq)]
pub struct TensionBounds {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

impl TensionBounds {
    /// The network's own ranges: the paper's `0 ≤ t ≤ f_y` with the
    /// yields, a CASPR model's cables' `[f_min, f_max]`.
    pub fn from_yields(net: &AnyNetwork) -> Self {
        TensionBounds {
            min: net.force_min(),
            max: net.yields(),
        }
    }

    /// The same bounds for every tendon.
    pub fn uniform(m: usize, min: f64, max: f64) -> Self {
        TensionBounds {
            min: vec![min; m],
            max: vec![max; m],
        }
    }

    pub fn validate(&self, m: usize) -> Result<(), String> {
        if self.min.len() != m || self.max.len() != m {
            return Err(format!(
                "tension bounds list {} / {} values, the network has {m} tendons",
                self.min.len(),
                self.max.len()
            ));
        }
        for (j, (lo, hi)) in self.min.iter().zip(&self.max).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && *lo >= 0.0 && hi > lo) {
                return Err(format!(
                    "tendon {}: tension bounds need 0 ≤ min < max, got [{lo}, {hi}]",
                    j + 1
                ));
            }
        }
        Ok(())
    }

    /// The shifted yield `f_y' = t_max − t_min`.
    pub fn shifted_yields(&self) -> Vec<f64> {
        self.max.iter().zip(&self.min).map(|(a, b)| a - b).collect()
    }

    /// The mid-range tensions `t_mid = (t_min + t_max)/2`, the centre the
    /// least-squares law (Corollary 2) projects onto `null G`.
    pub fn mid(&self) -> Vec<f64> {
        self.min
            .iter()
            .zip(&self.max)
            .map(|(a, c)| 0.5 * (a + c))
            .collect()
    }

    /// `G t_min`, subtracted from `τ` to get `τ'`.
    pub fn torque_offset(&self, g: &DMatrix<f64>) -> DVector<f64> {
        g * DVector::from_column_slice(&self.min)
    }

    /// `t = t_min + t'`.
    pub fn unshift(&self, t_shifted: &[f64]) -> Vec<f64> {
        t_shifted
            .iter()
            .zip(&self.min)
            .map(|(t, lo)| t + lo)
            .collect()
    }
}

/// Everything the solver needs at one grid point.
#[derive(Clone, Debug)]
pub struct Station {
    pub s: f64,
    pub point: PathPoint,
    /// `m(s) = M q'`.
    pub m: Vec<f64>,
    /// `c(s) = M q'' + V(q, q') q'`.
    pub c: Vec<f64>,
    /// `g(s) − G t_min` (the shifted torque offset).
    pub g: Vec<f64>,
    pub coupling: DMatrix<f64>,
    /// Saturation maths on the shifted yields (the solver [`Prepared::new`]
    /// picks: facets for the planar plants, the nullspace form for Plant 2).
    pub prepared: Prepared,
    /// The method's rows `a u + b x ≤ c` (module docs), only those that bound
    /// `Ω` for `0 ≤ x ≤` [`X_CAP`](super::X_CAP) ([`super::topp::prune`]).
    pub rows: Vec<[f64; 3]>,
}

impl Station {
    pub fn new(
        net: &AnyNetwork,
        dynamics: &AnyDynamics,
        path: &Path,
        bounds: &TensionBounds,
        s: f64,
        method: Method,
    ) -> Result<Station, MinTimeError> {
        let point = path.eval(s)?;
        let coupling = net
            .coupling(&point.q)
            .map_err(|e| MinTimeError::Degenerate { s, why: e })?;
        let mass = dynamics.mass_matrix(&point.q);
        let dq = DVector::from_column_slice(&point.dq);
        let ddq = DVector::from_column_slice(&point.ddq);
        let m = &mass * &dq;
        let c = &mass * &ddq + dynamics.coriolis_times(&point.q, &point.dq);
        let g = dynamics.gravity_torque(&point.q) - bounds.torque_offset(&coupling);
        let prepared = Prepared::new(&coupling, &bounds.shifted_yields());
        let mut st = Station {
            s,
            point,
            m: m.iter().copied().collect(),
            c: c.iter().copied().collect(),
            g: g.iter().copied().collect(),
            coupling,
            prepared,
            rows: Vec::new(),
        };
        st.rows = super::topp::prune(&st.all_rows(method), 0.0, super::X_CAP);
        Ok(st)
    }

    /// `τ'(u, x) = m u + c x + g`.
    pub fn torque(&self, u: f64, x: f64) -> Vec<f64> {
        (0..self.m.len())
            .map(|k| self.m[k] * u + self.c[k] * x + self.g[k])
            .collect()
    }

    /// Every row `a u + b x ≤ c` of the method's constraint (module docs),
    /// redundant ones included.
    pub fn all_rows(&self, method: Method) -> Vec<[f64; 3]> {
        let n = self.m.len();
        let dot = |w: &[f64], v: &[f64]| -> f64 { w.iter().zip(v).map(|(a, b)| a * b).sum() };
        let mut rows = Vec::new();
        // lo ≤ wᵀτ' ≤ hi as two rows.
        let mut band = |w: &[f64], lo: f64, hi: f64| {
            let (a, b, d) = (dot(w, &self.m), dot(w, &self.c), dot(w, &self.g));
            rows.push([a, b, hi - d]);
            rows.push([-a, -b, d - lo]);
        };
        let p = &self.prepared;
        match method {
            Method::LambdaFree => {
                let facets = p.torque_facets();
                for f in 0..facets.count() {
                    let o = facets.offsets[f];
                    band(facets.normal(f), o - 1.0, o + 1.0);
                }
            }
            Method::Lambda2 => {
                for i in 0..p.m {
                    let o = p.ls_offset[i];
                    band(&p.ls_matrix[i * n..(i + 1) * n], -1.0 - o, 1.0 - o);
                }
            }
        }
        if !p.perp.is_empty() {
            let eps = p.range_abs_tol;
            for i in 0..n {
                band(&p.perp[i * n..(i + 1) * n], -eps, eps);
            }
        }
        rows
    }

    /// The tensions (unshifted, N) the method applies for `(u, x)`: `t₂` for
    /// Corollary 2, the min-max tensions `t∞` (MATH.md §4 primal recovery)
    /// for Theorem 2. `None` when `τ ∉ range(G)`.
    pub fn tensions(
        &self,
        method: Method,
        bounds: &TensionBounds,
        u: f64,
        x: f64,
    ) -> Option<Vec<f64>> {
        let tau = self.torque(u, x);
        let fy = bounds.shifted_yields();
        let p = &self.prepared;
        let shifted: Vec<f64> = match method {
            Method::Lambda2 => {
                let n = p.n;
                (0..p.m)
                    .map(|i| {
                        let v = p.ls_offset[i] + dot_slice(&p.ls_matrix[i * n..(i + 1) * n], &tau);
                        fy[i] / 2.0 * (1.0 + v)
                    })
                    .collect()
            }
            Method::LambdaFree => saturation::evaluate(&self.coupling, &fy, &tau).ok()?.t_inf,
        };
        Some(bounds.unshift(&shifted))
    }
}

fn dot_slice(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
