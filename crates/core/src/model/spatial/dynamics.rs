//! `M(q) q̈ + V(q, q̇) q̇ + g(q) = τ` for a [`SpatialNetwork`] (MATH.md §7,
//! the paper's eq. 7), in the coordinates of [`super`]'s module docs.
//!
//! Bars are slender: no inertia about their own axis, `I` about
//! the centre of mass across it. With `|ψ̇|² = θ̇² + cos²θ φ̇²`:
//! - pinned: `K = ½ (m a_c² + I)(θ̇² + cos²θ φ̇²)`, so `M = J_o diag(1, cos²θ)`,
//!   `J_o = m a_c² + I`;
//! - free: `K = ½ m |ṗ_c|² + ½ I (θ̇² + cos²θ φ̇²)`, `M = diag(m, m, m, I, I cos²θ)`
//!   (the paper's `diag(m I, I₁(q))`);
//! - `V` from the Christoffel symbols of `M` (eq. 7), so `Ṁ − 2V` is skew;
//! - `g(q) = ∂U/∂q`, `U = −Σ m γ·p_c` for a uniform field `γ`; Plant 2 is in
//!   zero gravity (§8), `γ = 0`.

use super::{direction, Mount, SpatialBar, SpatialNetwork};
use glam::DVec3;
use nalgebra::{DMatrix, DVector};

/// `M(q)`, `V(q, q̇)`, `g(q)` of a [`SpatialNetwork`] (module docs).
#[derive(Clone, Debug)]
pub struct SpatialDynamics {
    bars: Vec<SpatialBar>,
    offsets: Vec<usize>,
    pub n: usize,
    pub gravity: [f64; 3],
}

impl SpatialDynamics {
    pub fn new(net: &SpatialNetwork, gravity: [f64; 3]) -> Self {
        SpatialDynamics {
            bars: net.bars.clone(),
            offsets: net.offsets(),
            n: net.n(),
            gravity,
        }
    }

    /// Rotational inertia `J` of bar `b` in `M_θθ = J`, `M_φφ = J cos²θ`, and
    /// the index of its `θ`.
    fn rot(&self, b: usize) -> (f64, usize) {
        let bar = &self.bars[b];
        let off = self.offsets[b];
        match bar.mount {
            Mount::Pinned { .. } => (bar.mass * bar.com * bar.com + bar.inertia, off),
            Mount::Free => (bar.inertia, off + 3),
        }
    }

    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for b in 0..self.bars.len() {
            if self.bars[b].mount == Mount::Free {
                let off = self.offsets[b];
                for c in 0..3 {
                    m[(off + c, off + c)] = self.bars[b].mass;
                }
            }
            let (j, t) = self.rot(b);
            let c = q[t].cos();
            m[(t, t)] = j;
            m[(t + 1, t + 1)] = j * c * c;
        }
        m
    }

    /// `∂M/∂q_l` for every `l`: only `∂M_φφ/∂θ = −J sin 2θ` is non-zero.
    pub fn mass_matrix_partials(&self, q: &[f64]) -> Vec<DMatrix<f64>> {
        let mut out = vec![DMatrix::zeros(self.n, self.n); self.n];
        for b in 0..self.bars.len() {
            let (j, t) = self.rot(b);
            out[t][(t + 1, t + 1)] = -j * (2.0 * q[t]).sin();
        }
        out
    }

    /// `V(q, q̇)`, `V_kj = Σ_i c_ijk q̇_i`,
    /// `c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`
    /// ([`christoffel_coriolis`](crate::model::dynamics::christoffel_coriolis)).
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        crate::model::dynamics::christoffel_coriolis(&self.mass_matrix_partials(q), qd)
    }

    /// Centre of mass of bar `b` and its Jacobian columns (bar coordinates).
    fn com(&self, q: &[f64], b: usize) -> (DVec3, Vec<DVec3>) {
        let bar = &self.bars[b];
        let off = self.offsets[b];
        match bar.mount {
            Mount::Pinned { pivot } => {
                let [psi, pt, pp] = direction(q[off], q[off + 1]);
                let s = bar.com;
                (DVec3::from_array(pivot) + s * psi, vec![s * pt, s * pp])
            }
            Mount::Free => (
                DVec3::new(q[off], q[off + 1], q[off + 2]),
                vec![DVec3::X, DVec3::Y, DVec3::Z, DVec3::ZERO, DVec3::ZERO],
            ),
        }
    }

    /// `g(q) = −Σ m J_cᵀ γ`.
    pub fn gravity_torque(&self, q: &[f64]) -> DVector<f64> {
        let mut g = DVector::zeros(self.n);
        for b in 0..self.bars.len() {
            let (_, jac) = self.com(q, b);
            for (c, col) in jac.iter().enumerate() {
                let d = col.dot(DVec3::from_array(self.gravity));
                g[self.offsets[b] + c] = -self.bars[b].mass * d;
            }
        }
        g
    }

    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let v = DVector::from_column_slice(qd);
        0.5 * v.dot(&(self.mass_matrix(q) * &v))
    }

    /// `U = −Σ m γ·p_c`.
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        (0..self.bars.len())
            .map(|b| {
                let (p, _) = self.com(q, b);
                -self.bars[b].mass * p.dot(DVec3::from_array(self.gravity))
            })
            .sum()
    }

    /// `q̈ = M⁻¹(τ − V q̇ − g)`; `None` when `M` is singular (a vertical bar,
    /// a massless one).
    pub fn acceleration(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<DVector<f64>> {
        let v = DVector::from_column_slice(qd);
        let rhs =
            DVector::from_column_slice(tau) - self.coriolis(q, qd) * v - self.gravity_torque(q);
        self.mass_matrix(q).cholesky().map(|c| c.solve(&rhs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::spatial::test_networks::two_bars;
    use crate::model::spatial::{SpatialNode, SpatialNodeAt};
    use crate::model::Along;

    #[test]
    fn m_dot_minus_2v_is_skew_and_m_matches_kinetic_energy() {
        let net = two_bars();
        let d = SpatialDynamics::new(&net, [0.0, 0.0, -9.81]);
        let mut rnd = crate::util::test_rng(9u64);
        let n = net.n();
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let qd: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
            let dm = d.mass_matrix_partials(&q);
            let mut mdot = DMatrix::zeros(n, n);
            for l in 0..n {
                mdot += &dm[l] * qd[l];
            }
            // Ṁ by finite differences along q̇, independently of the partials.
            let h = 1e-6;
            let qp: Vec<f64> = (0..n).map(|i| q[i] + h * qd[i]).collect();
            let qm: Vec<f64> = (0..n).map(|i| q[i] - h * qd[i]).collect();
            let fd = (d.mass_matrix(&qp) - d.mass_matrix(&qm)) / (2.0 * h);
            assert!((&fd - &mdot).amax() < 1e-7);
            let s = &fd - d.coriolis(&q, &qd) * 2.0;
            assert!(
                (&s + s.transpose()).amax() < 1e-7,
                "{}",
                (&s + s.transpose()).amax()
            );
            // ½ q̇ᵀMq̇ equals Σ ½ m |ṗ_c|² + ½ I |ψ̇|², from node velocities.
            let mut ke = 0.0;
            let mut jac = vec![DVec3::ZERO; n];
            for (b, bar) in net.bars.iter().enumerate() {
                let com_node = SpatialNetwork {
                    nodes: vec![SpatialNode {
                        name: "c".into(),
                        at: SpatialNodeAt::Bar {
                            bar: b,
                            along: Along::Metres(bar.com),
                        },
                    }],
                    ..net.clone()
                };
                com_node.node_kinematics(&q, 0, &mut jac);
                let v: DVec3 = (0..n).map(|k| jac[k] * qd[k]).sum();
                ke += 0.5 * bar.mass * v.length_squared();
                let off = net.offsets()[b] + if bar.mount == Mount::Free { 3 } else { 0 };
                let [_, pt, pp] = direction(q[off], q[off + 1]);
                let w = pt * qd[off] + pp * qd[off + 1];
                ke += 0.5 * bar.inertia * w.length_squared();
            }
            assert!((ke - d.kinetic_energy(&q, &qd)).abs() < 1e-12 * (1.0 + ke));
        }
    }

    #[test]
    fn energy_is_conserved_without_tendons() {
        let net = two_bars();
        for gravity in [[0.0; 3], [0.0, 0.0, -9.81]] {
            let d = SpatialDynamics::new(&net, gravity);
            let any = crate::model::AnyDynamics::Spatial(d.clone());
            // Elevations near the equator and a modest θ̇, away from cos θ = 0.
            let mut q = vec![0.4, 0.3, 0.1, 0.2, -0.3, -0.2, 1.0];
            let mut qd = vec![0.3, 1.5, 0.2, -0.4, 0.5, 0.25, -1.2];
            let energy = |q: &[f64], qd: &[f64]| d.kinetic_energy(q, qd) + d.potential_energy(q);
            let e0 = energy(&q, &qd);
            let zero = |_: f64, _: &[f64], _: &[f64]| vec![0.0; 7];
            let h = 1e-3;
            for s in 0..2000 {
                (q, qd) = any.rk4_step(s as f64 * h, &q, &qd, h, &zero).unwrap();
            }
            let drift = (energy(&q, &qd) - e0).abs() / e0.abs().max(d.kinetic_energy(&q, &qd));
            eprintln!("gravity {gravity:?}: relative energy drift {drift:.2e} over 2 s");
            assert!(
                drift < 1e-8,
                "gravity {gravity:?}: relative drift {drift:e}"
            );
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let net = two_bars();
        let d = SpatialDynamics::new(&net, [0.3, -1.0, -9.81]);
        let q = vec![0.4, 0.3, 0.1, 0.2, -0.3, -0.2, 1.0];
        let g = d.gravity_torque(&q);
        for k in 0..7 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let fd = (d.potential_energy(&qp) - d.potential_energy(&qm)) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-7);
        }
    }
}
