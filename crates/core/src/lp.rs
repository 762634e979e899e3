//! The verification LP (MATH.md §5), solved with Clarabel.
//!
//! Nullspace form: minimise `z` over `(λ, z)` subject to
//! `−z ≤ (Aλ + w)_i ≤ z`, `A = D G⊥`, `w = D G⁺ τ − e`
//! (`k + 1` variables, `2m` inequalities). It shares only the SVD
//! (`G⁺`, `G⊥`, the range test) with the closed forms, not the facet
//! enumeration it checks.

use crate::saturation::{Decomposition, Infeasible};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::{DMatrix, DVector};

/// The outcome of one LP solve.
#[derive(Clone, Debug, PartialEq)]
pub enum LpOutcome {
    /// Solved: the minimal saturation and the tensions reaching it.
    Solved { s_inf: f64, t: Vec<f64> },
    /// The point has no tension solution at all.
    Infeasible(Infeasible),
    /// Clarabel stopped without a solution (numerical trouble); never agreement.
    Failed(String),
}

/// The Clarabel settings of every LP taut solves (this one, and `taut
/// verify`'s α LP): quiet, gap and feasibility tolerances of 1e-12, at most
/// 200 iterations.
pub fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .max_iter(200)
        .build()
        .expect("valid settings")
}

/// [`s_inf`] for force ranges `[f_min, f_max]`: the LP at `τ − G f_min`
/// for the yields `f_max − f_min` (MATH.md §1.1), its tensions shifted
/// back by `f_min`.
pub fn s_inf_range(g: &DMatrix<f64>, f_min: &[f64], f_max: &[f64], tau: &[f64]) -> LpOutcome {
    match crate::saturation::range_shift(g, f_min, f_max) {
        (w, None) => s_inf(g, &w, tau),
        (w, Some(b)) => {
            let shifted: Vec<f64> = tau.iter().zip(&b).map(|(t, b)| t - b).collect();
            match s_inf(g, &w, &shifted) {
                LpOutcome::Solved { s_inf, t } => LpOutcome::Solved {
                    s_inf,
                    t: t.iter().zip(f_min).map(|(t, lo)| t + lo).collect(),
                },
                other => other,
            }
        }
    }
}

/// Solves `min_λ ‖D t(λ) − e‖∞` for `τ = G t` with Clarabel.
pub fn s_inf(g: &DMatrix<f64>, fy: &[f64], tau: &[f64]) -> LpOutcome {
    let (n, m) = g.shape();
    let dec = Decomposition::new(g);
    let tau_v = DVector::from_column_slice(tau);
    let mean_fy = fy.iter().sum::<f64>() / m as f64;
    if !dec.in_range(&tau_v, mean_fy) {
        return LpOutcome::Infeasible(Infeasible::OutOfRange {
            residual: dec.range_residual(&tau_v),
        });
    }
    debug_assert_eq!(tau.len(), n);
    let k = dec.null.ncols();
    let t0 = &dec.pinv * &tau_v;
    let w: Vec<f64> = (0..m).map(|i| 2.0 / fy[i] * t0[i] - 1.0).collect();
    let a = DMatrix::from_fn(m, k, |i, j| 2.0 / fy[i] * dec.null[(i, j)]);

    // Variables (λ₁..λ_k, z). Rows:  (Aλ)_i − z + s = −w_i ;  −(Aλ)_i − z + s = w_i.
    let nv = k + 1;
    let mut dense = vec![vec![0.0; nv]; 2 * m];
    let mut rhs = vec![0.0; 2 * m];
    for i in 0..m {
        for j in 0..k {
            dense[i][j] = a[(i, j)];
            dense[m + i][j] = -a[(i, j)];
        }
        dense[i][k] = -1.0;
        dense[m + i][k] = -1.0;
        rhs[i] = -w[i];
        rhs[m + i] = w[i];
    }
    let amat = CscMatrix::from(&dense);
    let p = CscMatrix::<f64>::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[k] = 1.0;
    let cones = [NonnegativeConeT(2 * m)];
    let mut solver = match DefaultSolver::new(&p, &q, &amat, &rhs, &cones, settings()) {
        Ok(s) => s,
        Err(e) => return LpOutcome::Failed(format!("{e:?}")),
    };
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            let lam = DVector::from_column_slice(&x[..k]);
            let t = &t0 + &dec.null * lam;
            let s = crate::saturation::saturation_of(t.as_slice(), fy);
            LpOutcome::Solved {
                s_inf: s,
                t: t.iter().copied().collect(),
            }
        }
        other => LpOutcome::Failed(format!("{other:?}")),
    }
}
