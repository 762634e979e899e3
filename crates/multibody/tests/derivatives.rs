//! Analytic derivatives against central differences, on every test model at
//! random configurations within the joint limits.
//!
//! Tolerance, entrywise: |analytic − central| ≤ tol · max(1, |analytic|).

mod common;

use common::{central, load, sample_q, Rng, MODELS};
use nalgebra::{DMatrix, DVector, Matrix3};
use taut_multibody::Model;

const CONFIGS: usize = 24;

fn close(what: &str, model: &str, a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol * a.abs().max(1.0),
        "{model}: {what}: analytic {a} vs difference {b} (tol {tol})"
    );
}

fn for_each_config(mut f: impl FnMut(&str, &Model, &[f64], &mut Rng)) {
    for (s, name) in MODELS.iter().enumerate() {
        let model = load(name);
        let mut rng = Rng(0x7461_7574 + s as u64);
        for _ in 0..CONFIGS {
            let q = sample_q(&model, &mut rng);
            f(name, &model, &q, &mut rng);
        }
    }
}

#[test]
fn length_jacobian_matches_central_differences() {
    for_each_config(|name, model, q, _| {
        let ck = model.cable_kinematics(q);
        let lengths = model.cable_lengths(q);
        assert!((&ck.lengths - &lengths).norm() < 1e-12 * lengths.norm().max(1.0));
        for i in 0..model.num_q() {
            let fd = central(|x| model.cable_lengths(x).as_slice().to_vec(), q, i, 1e-6);
            for (c, d) in fd.iter().enumerate() {
                close(&format!("L[{c},{i}]"), name, ck.jacobian[(c, i)], *d, 1e-7);
            }
        }
        let g = model.cable_matrix(q);
        assert_eq!(g, -ck.jacobian.transpose());
    });
}

#[test]
fn gravity_force_is_minus_gradient_of_potential() {
    for_each_config(|name, model, q, _| {
        let g = model.gravity_force(q);
        for i in 0..model.num_q() {
            let dv = central(|x| vec![model.potential_energy(x)], q, i, 1e-6)[0];
            close(&format!("g[{i}]"), name, g[i], -dv, 1e-7);
        }
    });
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for_each_config(|name, model, q, _| {
        let m = model.mass_matrix(q);
        assert_eq!(m, m.transpose(), "{name}: M not symmetric");
        let eig = m.clone().symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        assert!(
            lo > 1e-9 * hi && lo > 0.0,
            "{name}: M not positive definite: {eig}"
        );
    });
}

/// ½ q̇ᵀ M q̇ against velocities from central differences of the link poses
/// (an independent check of the link Jacobians that build M).
#[test]
fn mass_matrix_gives_finite_difference_kinetic_energy() {
    for_each_config(|name, model, q, rng| {
        let qd: Vec<f64> = (0..model.num_q()).map(|_| rng.range(-1.0, 1.0)).collect();
        let h = 1e-6;
        let at = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
        let (pp, pm) = (model.link_poses(&at(h)), model.link_poses(&at(-h)));
        let mut t = 0.0;
        for (k, l) in model.links().iter().enumerate() {
            let v = (pp[k].transform_point(&l.com) - pm[k].transform_point(&l.com)) / (2.0 * h);
            // R(+h) R(−h)ᵀ ≈ I + [2h ω]×
            let w_hat: Matrix3<f64> = (pp[k].rotation * pm[k].rotation.transpose()
                - pm[k].rotation * pp[k].rotation.transpose())
                / (4.0 * h);
            let w = nalgebra::Vector3::new(w_hat[(2, 1)], w_hat[(0, 2)], w_hat[(1, 0)]);
            let r = model.link_poses(q)[k].rotation;
            let i_w = r * l.inertia * r.transpose();
            t += 0.5 * (l.mass * v.norm_squared() + w.dot(&(i_w * w)));
        }
        let m = model.mass_matrix(q);
        let qdv = DVector::from_column_slice(&qd);
        let t_m = 0.5 * qdv.dot(&(&m * &qdv));
        close("kinetic energy", name, t_m, t, 1e-7);
        close(
            "kinetic_energy()",
            name,
            model.kinetic_energy(q, &qd),
            t_m,
            1e-12,
        );
    });
}

/// C(q, q̇) q̇ against the Christoffel sum over central differences of M:
/// c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k.
#[test]
fn coriolis_matches_christoffel_of_mass_matrix() {
    for_each_config(|name, model, q, rng| {
        let n = model.num_q();
        let qd: Vec<f64> = (0..n).map(|_| rng.range(-1.5, 1.5)).collect();
        let h = 1e-5;
        let dm: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                let mut qp = q.to_vec();
                let mut qm = q.to_vec();
                qp[k] += h;
                qm[k] -= h;
                (model.mass_matrix(&qp) - model.mass_matrix(&qm)) / (2.0 * h)
            })
            .collect();
        let c = model.coriolis(q, &qd);
        for i in 0..n {
            let mut ci = 0.0;
            for j in 0..n {
                for k in 0..n {
                    ci += (dm[k][(i, j)] - 0.5 * dm[i][(j, k)]) * qd[j] * qd[k];
                }
            }
            close(&format!("C q̇ [{i}]"), name, c[i], ci, 1e-6);
        }
        // No velocity, no Coriolis force.
        assert!(model.coriolis(q, &vec![0.0; n]).norm() == 0.0);
    });
}
