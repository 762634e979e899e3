//! The verification LP (MATH.md §5), solved with Clarabel.
//!
//! Nullspace form: minimise `z` over `(λ, z)` subject to
//! `−z ≤ (Aλ + w)_i ≤ z`, `A = D G⊥`, `w = D G⁺ τ − e`
//! (`k + 1` variables, `2m` inequalities). It shares only the SVD
//! (`G⁺`, `G⊥`, the range test) with the closed forms, not the facet
//! enumeration it checks.

use crate::saturation::{Decomposition, Infeasible};
use clarabel::algebra::CscMatrix;
pub use clarabel::solver::SupportedConeT;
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

/// A linear conic program for Clarabel, built row by row: minimise `qᵀx`
/// subject to `A x + s = b`, `s` in a product of cones taken in row order.
/// The one problem builder of taut: the verification LP ([`s_inf`]),
/// `taut verify`'s α LP (`metric::reference`) and the minimum-time
/// programs of `taut_motion::trajectory::smooth`.
#[derive(Clone, Debug)]
pub struct Program {
    nv: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
}

/// What Clarabel returned.
pub struct ProgramSolution {
    pub status: SolverStatus,
    pub x: Vec<f64>,
}

impl Program {
    /// A program in `nv` variables, without rows yet.
    pub fn new(nv: usize) -> Self {
        Program {
            nv,
            rows: Vec::new(),
            cols: Vec::new(),
            vals: Vec::new(),
            b: Vec::new(),
        }
    }

    /// Appends the row `Σ v·x_j + s = b` of the `(j, v)` entries; exact
    /// zeros are not stored (as a dense row converted to CSC drops them).
    pub fn row(&mut self, entries: impl IntoIterator<Item = (usize, f64)>, b: f64) {
        let r = self.b.len();
        for (j, v) in entries {
            debug_assert!(j < self.nv);
            if v != 0.0 {
                self.rows.push(r);
                self.cols.push(j);
                self.vals.push(v);
            }
        }
        self.b.push(b);
    }

    /// Multiplies column `j` of `A` by `s[j]` (a change of variables
    /// `x = s ∘ x̃`, for the caller to map the solution back).
    pub fn scale_columns(&mut self, s: &[f64]) {
        for (v, c) in self.vals.iter_mut().zip(&self.cols) {
            *v *= s[*c];
        }
    }

    /// Solves with objective `q` over `cones` (their sizes sum to the
    /// rows), `P = 0`.
    pub fn solve(
        self,
        q: &[f64],
        cones: &[SupportedConeT<f64>],
        settings: DefaultSettings<f64>,
    ) -> Result<ProgramSolution, String> {
        let a =
            CscMatrix::new_from_triplets(self.b.len(), self.nv, self.rows, self.cols, self.vals);
        let p = CscMatrix::<f64>::zeros((self.nv, self.nv));
        let mut solver = DefaultSolver::new(&p, q, &a, &self.b, cones, settings)
            .map_err(|e| format!("{e:?}"))?;
        solver.solve();
        Ok(ProgramSolution {
            status: solver.solution.status,
            x: solver.solution.x,
        })
    }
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
    let mut prog = Program::new(nv);
    for i in 0..m {
        prog.row((0..k).map(|j| (j, a[(i, j)])).chain([(k, -1.0)]), -w[i]);
    }
    for i in 0..m {
        prog.row((0..k).map(|j| (j, -a[(i, j)])).chain([(k, -1.0)]), w[i]);
    }
    let mut q = vec![0.0; nv];
    q[k] = 1.0;
    let solution = match prog.solve(&q, &[NonnegativeConeT(2 * m)], settings()) {
        Ok(s) => s,
        Err(e) => return LpOutcome::Failed(e),
    };
    match solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solution.x;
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
