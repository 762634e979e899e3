//! Rigid-body dynamics of the planar serial chains of a [`Network`]
//! (MATH.md §7, the paper's eq. 7):
//!
//! `M(q) q̈ + V(q, q̇) q̇ + g(q) = τ`,   `τ = G(q) t`.
//!
//! In absolute bar angles the centre of mass of bar `i` of a chain is
//! `p_ci = p_o + Σ_{k<i} a_k e(θ_k) + a_ci e(θ_i)`, `e(θ) = (cos θ, sin θ)`, so
//! `∂p_ci/∂θ_k = L_ik e⊥(θ_k)` with `L_ik = a_k` (k < i), `a_ci` (k = i), 0 (k > i).
//! Hence
//!
//! - `M_jk = α_jk cos(θ_j − θ_k) + δ_jk I_j`,  `α_jk = Σ_i m_i L_ij L_ik`
//!   (`I_j` about the centre of mass; chains are independent, so `M` is block diagonal);
//! - `V_kj = Σ_i c_ijk q̇_i` with the Christoffel symbols
//!   `c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`, which makes `Ṁ − 2V` skew;
//! - `g(q) = ∂U/∂q` with `U = −Σ_i m_i γ·p_ci` for a uniform gravity field
//!   `γ` (m/s²), i.e. `g_k = −Σ_i m_i L_ik γ·e⊥(θ_k)`. Plant 1's plane is
//!   horizontal (§7 of the paper: gravity acts orthogonal to it): `γ = 0`.

use super::Network;
use nalgebra::{DMatrix, DVector};

/// The constant part of the mass matrix and the gravity map of a network.
#[derive(Clone, Debug)]
pub struct Dynamics {
    pub n: usize,
    /// `α_jk` (n × n, zero across chains).
    alpha: DMatrix<f64>,
    /// Rotational inertia about the centre of mass, per coordinate.
    inertia: Vec<f64>,
    /// `β_k = Σ_i m_i L_ik` (first moment about joint k), so `g_k = −β_k γ·e⊥(θ_k)`.
    beta: Vec<f64>,
    /// Uniform gravitational acceleration (m/s²) in the plane.
    pub gravity: [f64; 2],
}

impl Dynamics {
    pub fn new(net: &Network, gravity: [f64; 2]) -> Self {
        let n = net.n();
        let mut alpha = DMatrix::zeros(n, n);
        let mut inertia = vec![0.0; n];
        let mut beta = vec![0.0; n];
        for (ch, off) in net.chains.iter().zip(net.chain_offsets()) {
            let nb = ch.bars.len();
            // L[i][k] for this chain
            let lever = |i: usize, k: usize| -> f64 {
                if k < i {
                    ch.bars[k].length
                } else if k == i {
                    ch.bars[i].com
                } else {
                    0.0
                }
            };
            for (i, bar) in ch.bars.iter().enumerate() {
                inertia[off + i] = bar.inertia;
                for j in 0..nb {
                    beta[off + j] += bar.mass * lever(i, j);
                    for k in 0..nb {
                        alpha[(off + j, off + k)] += bar.mass * lever(i, j) * lever(i, k);
                    }
                }
            }
        }
        Dynamics {
            n,
            alpha,
            inertia,
            beta,
            gravity,
        }
    }

    /// `M(q)`.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        DMatrix::from_fn(n, n, |j, k| {
            let a = self.alpha[(j, k)];
            let v = if a == 0.0 {
                0.0
            } else {
                a * (q[j] - q[k]).cos()
            };
            if j == k {
                v + self.inertia[j]
            } else {
                v
            }
        })
    }

    /// `∂M/∂q_l` for every `l`: `∂M_jk/∂θ_l = −α_jk sin(θ_j − θ_k)(δ_lj − δ_lk)`.
    pub fn mass_matrix_partials(&self, q: &[f64]) -> Vec<DMatrix<f64>> {
        let n = self.n;
        (0..n)
            .map(|l| {
                let mut d = DMatrix::zeros(n, n);
                for k in 0..n {
                    if k == l {
                        continue;
                    }
                    // Only entries in row l or column l depend on θ_l.
                    let s = self.alpha[(l, k)] * (q[l] - q[k]).sin();
                    d[(l, k)] = -s;
                    d[(k, l)] = -s;
                }
                d
            })
            .collect()
    }

    /// `V(q, q̇)` from the Christoffel symbols (module docs).
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        christoffel_coriolis(&self.mass_matrix_partials(q), qd)
    }

    /// `V(q, q̇) q̇` without forming `V`; for these chains it reduces to
    /// `Σ_j α_kj sin(θ_k − θ_j) θ̇_j²` (the Christoffel sum, simplified).
    pub fn coriolis_times(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let n = self.n;
        DVector::from_fn(n, |k, _| {
            (0..n)
                .map(|j| {
                    let a = self.alpha[(k, j)];
                    if a == 0.0 || j == k {
                        0.0
                    } else {
                        a * (q[k] - q[j]).sin() * qd[j] * qd[j]
                    }
                })
                .sum()
        })
    }

    /// `g(q)`.
    pub fn gravity_torque(&self, q: &[f64]) -> DVector<f64> {
        let [gx, gy] = self.gravity;
        DVector::from_fn(self.n, |k, _| {
            let (s, c) = q[k].sin_cos();
            // e⊥ = (−sin, cos)
            -self.beta[k] * (gx * -s + gy * c)
        })
    }

    /// Kinetic energy `½ q̇ᵀ M q̇`.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let v = DVector::from_column_slice(qd);
        0.5 * v.dot(&(self.mass_matrix(q) * &v))
    }

    /// Potential energy `U = −Σ m_i γ·p_ci` up to a constant (the bases'
    /// positions drop out of `g`, so they are left out here as well).
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let [gx, gy] = self.gravity;
        (0..self.n)
            .map(|k| {
                let (s, c) = q[k].sin_cos();
                -self.beta[k] * (gx * c + gy * s)
            })
            .sum()
    }

    /// Forward dynamics `q̈ = M⁻¹(τ − V q̇ − g)`; `None` when `M` is singular
    /// (a massless, inertia-free bar).
    pub fn acceleration(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<DVector<f64>> {
        let rhs =
            DVector::from_column_slice(tau) - self.coriolis_times(q, qd) - self.gravity_torque(q);
        self.mass_matrix(q).cholesky().map(|c| c.solve(&rhs))
    }
}

/// `V(q, q̇)` of any mass matrix from its partials `dm[l] = ∂M/∂q_l`
/// (n of them, n × n each): `V_kj = Σ_i c_ijk q̇_i` with the Christoffel symbols
/// `c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`, which makes `Ṁ − 2V`
/// skew (shared by the planar and the 3-D models).
pub fn christoffel_coriolis(dm: &[DMatrix<f64>], qd: &[f64]) -> DMatrix<f64> {
    let n = dm.len();
    DMatrix::from_fn(n, n, |k, j| {
        (0..n)
            .map(|i| 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i])
            .sum()
    })
}

/// Generalized forces as a function of `(t, q, q̇)`.
pub type ForceLaw<'a> = dyn Fn(f64, &[f64], &[f64]) -> Vec<f64> + 'a;

/// One classical RK4 step of the second-order system `q̈ = accel(t, q, q̇)`
/// (shared by the planar and the 3-D models). `None` when `accel` fails.
pub fn rk4_second_order(
    t: f64,
    q: &[f64],
    qd: &[f64],
    h: f64,
    f: impl Fn(f64, &[f64], &[f64]) -> Option<Vec<f64>>,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = q.len();
    let add =
        |x: &[f64], k: &[f64], s: f64| -> Vec<f64> { (0..n).map(|i| x[i] + s * k[i]).collect() };
    let k1a = f(t, q, qd)?;
    let q2 = add(q, qd, h / 2.0);
    let v2 = add(qd, &k1a, h / 2.0);
    let k2a = f(t + h / 2.0, &q2, &v2)?;
    let q3 = add(q, &v2, h / 2.0);
    let v3 = add(qd, &k2a, h / 2.0);
    let k3a = f(t + h / 2.0, &q3, &v3)?;
    let q4 = add(q, &v3, h);
    let v4 = add(qd, &k3a, h);
    let k4a = f(t + h, &q4, &v4)?;
    let qn = (0..n)
        .map(|i| q[i] + h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]))
        .collect();
    let vn = (0..n)
        .map(|i| qd[i] + h / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]))
        .collect();
    Some((qn, vn))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin;

    #[test]
    fn christoffel_product_matches_the_simplified_sum() {
        let net = builtin::plant1(0.5, 1.0, 100.0);
        let d = Dynamics::new(&net, [0.0, -9.81]);
        let q = [0.3, 1.1, 2.0, -0.4];
        let qd = [0.7, -1.3, 0.2, 2.1];
        let v = d.coriolis(&q, &qd) * DVector::from_column_slice(&qd);
        let w = d.coriolis_times(&q, &qd);
        assert!((v - w).amax() < 1e-12);
    }
}
