//! Where the nodes of a [`SpatialNetwork`] are, their Jacobians `∂p/∂q`,
//! and the coupling matrix `G(q)` (the module docs of [`super`]: a tendon
//! from A to B has the column `J_Bᵀu − J_Aᵀu`).

use super::{direction, Mount, SpatialNetwork, SpatialNodeAt};
use crate::model::{Degenerate, NOISE_RTOL, ZERO_LENGTH_RTOL};
use glam::DVec3;
use nalgebra::DMatrix;

impl SpatialNetwork {
    /// Position of a point `s` metres along bar `b` (from the pinned / first
    /// end) and its Jacobian columns for the bar's own coordinates
    /// (`jac[c] = ∂p/∂q_{off+c}`).
    fn point_on_bar(&self, q: &[f64], b: usize, s: f64, jac: &mut [DVec3; 5]) -> DVec3 {
        let bar = &self.bars[b];
        let off = self.offsets()[b];
        match bar.mount {
            Mount::Pinned { pivot } => {
                let [psi, pt, pp] = direction(q[off], q[off + 1]);
                jac[0] = s * pt;
                jac[1] = s * pp;
                DVec3::from_array(pivot) + s * psi
            }
            Mount::Free => {
                let [psi, pt, pp] = direction(q[off + 3], q[off + 4]);
                let r = s - bar.com;
                jac[0] = DVec3::X;
                jac[1] = DVec3::Y;
                jac[2] = DVec3::Z;
                jac[3] = r * pt;
                jac[4] = r * pp;
                DVec3::new(q[off], q[off + 1], q[off + 2]) + r * psi
            }
        }
    }

    /// Position of node `i` and its full Jacobian `∂p/∂q` (`jac[k] = ∂p/∂q_k`).
    pub fn node_kinematics(&self, q: &[f64], i: usize, jac: &mut [DVec3]) -> DVec3 {
        jac.iter_mut().for_each(|c| *c = DVec3::ZERO);
        match self.nodes[i].at {
            SpatialNodeAt::Base(p) => DVec3::from_array(p),
            SpatialNodeAt::Bar { bar, along } => {
                let s = along.metres(self.bars[bar].length);
                let mut local = [DVec3::ZERO; 5];
                let p = self.point_on_bar(q, bar, s, &mut local);
                let off = self.offsets()[bar];
                let d = self.bars[bar].dofs();
                jac[off..off + d].copy_from_slice(&local[..d]);
                p
            }
        }
    }

    pub fn node_positions(&self, q: &[f64]) -> Vec<DVec3> {
        let mut jac = vec![DVec3::ZERO; self.n()];
        (0..self.nodes.len())
            .map(|i| self.node_kinematics(q, i, &mut jac))
            .collect()
    }

    /// Both ends of every bar at `q`.
    pub fn bar_endpoints(&self, q: &[f64]) -> Vec<[DVec3; 2]> {
        let mut jac = [DVec3::ZERO; 5];
        (0..self.bars.len())
            .map(|b| {
                [
                    self.point_on_bar(q, b, 0.0, &mut jac),
                    self.point_on_bar(q, b, self.bars[b].length, &mut jac),
                ]
            })
            .collect()
    }

    /// `G(q)` (n × m), `τ = G t`; [`Degenerate`] when a tendon has zero length.
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, Degenerate> {
        let n = self.n();
        assert_eq!(q.len(), n, "configuration length (use check_q first)");
        let mut g = DMatrix::zeros(n, self.m());
        let mut ja = vec![DVec3::ZERO; n];
        let mut jb = vec![DVec3::ZERO; n];
        let size = self.size();
        for (j, t) in self.tendons.iter().enumerate() {
            let pa = self.node_kinematics(q, t.from, &mut ja);
            let pb = self.node_kinematics(q, t.to, &mut jb);
            let d = pa - pb;
            let len = d.length();
            if !(len > ZERO_LENGTH_RTOL * size) {
                return Err(Degenerate {
                    tendon: t.name.clone(),
                });
            }
            let u = d / len;
            for k in 0..n {
                let v = (jb[k] - ja[k]).dot(u);
                g[(k, j)] = if v.abs() < NOISE_RTOL * size { 0.0 } else { v };
            }
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::spatial::test_networks::two_bars;
    use crate::model::spatial::{plant2, plant2_home};

    #[test]
    fn node_jacobians_equal_finite_differences() {
        let mut rnd = crate::util::test_rng(3u64);
        for net in [two_bars(), plant2(100.0)] {
            net.validate().unwrap();
            let n = net.n();
            for trial in 0..20 {
                let q: Vec<f64> = if net.name == "plant2" {
                    plant2_home().iter().map(|v| v + 0.2 * rnd()).collect()
                } else {
                    (0..n).map(|_| 1.2 * rnd()).collect()
                };
                let mut jac = vec![DVec3::ZERO; n];
                let mut scratch = vec![DVec3::ZERO; n];
                for i in 0..net.nodes.len() {
                    net.node_kinematics(&q, i, &mut jac);
                    for k in 0..n {
                        let h = 1e-6;
                        let (mut qp, mut qm) = (q.clone(), q.clone());
                        qp[k] += h;
                        qm[k] -= h;
                        let pp = net.node_kinematics(&qp, i, &mut scratch);
                        let pm = net.node_kinematics(&qm, i, &mut scratch);
                        for c in 0..3 {
                            let fd = (pp[c] - pm[c]) / (2.0 * h);
                            assert!(
                                (fd - jac[k][c]).abs() < 1e-7,
                                "{} trial {trial} node {i} q{k} axis {c}: {fd} vs {}",
                                net.name,
                                jac[k][c]
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn g_is_the_gradient_of_tendon_lengths() {
        // Virtual work: a tendon pulling with unit tension does work −dℓ, so
        // its column of G is −∂ℓ/∂q, checked here by finite differences.
        let net = two_bars();
        let mut rnd = crate::util::test_rng(5u64);
        let q: Vec<f64> = (0..net.n()).map(|_| rnd()).collect();
        let g = net.coupling(&q).unwrap();
        let len = |q: &[f64], j: usize| {
            let p = net.node_positions(q);
            let t = &net.tendons[j];
            (p[t.from] - p[t.to]).length()
        };
        for j in 0..net.m() {
            for k in 0..net.n() {
                let h = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[k] += h;
                qm[k] -= h;
                let fd = -(len(&qp, j) - len(&qm, j)) / (2.0 * h);
                assert!(
                    (fd - g[(k, j)]).abs() < 1e-7,
                    "G[{k},{j}] {} vs {fd}",
                    g[(k, j)]
                );
            }
        }
    }
}
