//! The independent references `taut verify` compares each field with: the
//! Clarabel LP for `S∞` (and over the torque-box vertices for the worst
//! case), a QR pseudo-inverse for `S₂` and the bound, and an LP of its own
//! for `α*`. None of them uses the facet enumeration the engine evaluates.
//!
//! A reference that cannot be computed is not an error of `verify`: the
//! `String` of [`independent_pinv`], [`ls_and_bound`] and [`alpha_lp`]
//! (Clarabel's status, a failed factorisation) becomes [`Ref::Failed`], and
//! the point is counted unverified in the report.

use super::{PINV_RTOL, RATIO_MIN_S_INF};
use crate::engine::cpu::point_inputs;
use crate::lp::{self, LpOutcome};
use crate::saturation::{saturation_of, Decomposition};
use crate::study::{Metric, Study};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector};

/// A reference value of one metric at one point.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Ref {
    Value(f64),
    Infeasible,
    /// The LP could not solve it (Clarabel's status).
    Failed(String),
    /// Not compared, with the reason.
    Skipped,
}

/// `G⁺` without any SVD (independent of the engine's Jacobi SVD; nalgebra's
/// bidiagonal SVD is not used because it is wrong on rank-deficient matrices):
/// column-pivoted Householder QR `G P = Q R`, rank `r` from `|R_ii| > tol·|R_00|`,
/// so `G = Q_r B` with `B = R_r Pᵀ` of full row rank and
/// `G⁺ = Bᵀ (B Bᵀ)⁻¹ Q_rᵀ` (Cholesky of the r × r matrix `B Bᵀ`).
fn independent_pinv(g: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
    let (n, m) = g.shape();
    let qr = g.clone().col_piv_qr();
    let q = qr.q();
    let r = qr.r();
    let k = n.min(m);
    let r00 = if k > 0 { r[(0, 0)].abs() } else { 0.0 };
    let rank = (0..k)
        .filter(|&i| r00 > 0.0 && r[(i, i)].abs() > PINV_RTOL * r00)
        .count();
    if rank == 0 {
        return Ok(DMatrix::zeros(m, n));
    }
    // B = R_r Pᵀ: undo the column permutation on the first r rows of R.
    let mut b = r.rows(0, rank).into_owned();
    qr.p().inv_permute_columns(&mut b);
    let bbt = &b * b.transpose();
    let chol = bbt
        .cholesky()
        .ok_or_else(|| "B Bᵀ is not positive definite (rank decision failed)".to_string())?;
    let qr_t = q.columns(0, rank).transpose();
    Ok(b.transpose() * chol.solve(&qr_t))
}

/// `S₂ = S(t₂)`, `t₂ = t_d + G⁺(τ − G t_d)`, and the §4 bound `k₁ + k₂‖τ‖∞`.
fn ls_and_bound(g: &DMatrix<f64>, fy: &[f64], tau: &[f64]) -> Result<(f64, f64), String> {
    let m = fy.len();
    let pinv = independent_pinv(g)?;
    let td = DVector::from_iterator(m, fy.iter().map(|f| f / 2.0));
    let tau_v = DVector::from_column_slice(tau);
    let t2 = &td + &pinv * (&tau_v - g * &td);
    let s_ls = saturation_of(t2.as_slice(), fy);
    let dpinv = DMatrix::from_fn(m, g.nrows(), |i, k| 2.0 / fy[i] * pinv[(i, k)]);
    let k1 = (&dpinv * (g * &td)).amax();
    let k2 = (0..m)
        .map(|i| dpinv.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let tinf = tau.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Ok((s_ls, k1 + k2 * tinf))
}

fn lp_ref(o: LpOutcome) -> Ref {
    match o {
        LpOutcome::Solved { s_inf, .. } => Ref::Value(s_inf),
        LpOutcome::Infeasible(_) => Ref::Infeasible,
        LpOutcome::Failed(s) => Ref::Failed(s),
    }
}

/// `α_v = sup{α ≥ 0 : ∃λ, 0 ≤ α p + G⊥λ ≤ f_y}`, `p = G⁺τ_v`: the largest
/// scale of the torque `τ_v` some admissible-or-boundary tension produces
/// (`S∞(ατ_v) ≤ 1` ⇔ `0 ≤ t ≤ f_y`). `+∞` when Clarabel certifies it unbounded.
fn alpha_lp(p: &DVector<f64>, null: &DMatrix<f64>, fy: &[f64]) -> Result<f64, String> {
    alpha_lp_from(&DVector::zeros(p.len()), p, null, fy)
}

/// `max α ≥ 0` with `0 ≤ p₀ + α p + G⊥λ ≤ f_y` for some `λ`: the largest
/// step along the tensions `p` from `p₀` (the LP of [`alpha_lp`], shifted).
fn alpha_lp_from(
    p0: &DVector<f64>,
    p: &DVector<f64>,
    null: &DMatrix<f64>,
    fy: &[f64],
) -> Result<f64, String> {
    let (m, k) = null.shape();
    let nv = k + 1;
    // Rows of A x + s = b, s ≥ 0, x = (λ, α):
    //   −(G⊥λ + αp)_i ≤ 0,   (G⊥λ + αp)_i ≤ f_y,i,   −α ≤ 0.
    let mut dense = vec![vec![0.0; nv]; 2 * m + 1];
    let mut rhs = vec![0.0; 2 * m + 1];
    for i in 0..m {
        for j in 0..k {
            dense[i][j] = -null[(i, j)];
            dense[m + i][j] = null[(i, j)];
        }
        dense[i][k] = -p[i];
        dense[m + i][k] = p[i];
        rhs[i] = p0[i];
        rhs[m + i] = fy[i] - p0[i];
    }
    dense[2 * m][k] = -1.0;
    let a = CscMatrix::from(&dense);
    let pm = CscMatrix::<f64>::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[k] = -1.0;
    let cones = [NonnegativeConeT(2 * m + 1)];
    let mut solver = DefaultSolver::new(&pm, &q, &a, &rhs, &cones, lp::settings())
        .map_err(|e| format!("{e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x[k].max(0.0)),
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(f64::INFINITY),
        other => Err(format!("alpha LP: {other:?}")),
    }
}

/// The torque-box vertices around `tau` (only the components whose half-width
/// is not 0 vary).
fn box_vertices(study: &Study, tau: &[f64]) -> Vec<Vec<f64>> {
    let b = study
        .torque_box
        .as_ref()
        .expect("validated: metric needs a box");
    let center: Vec<f64> = tau.iter().zip(&b.center).map(|(t, c)| t + c).collect();
    let free: Vec<usize> = (0..study.n).filter(|&i| b.half[i] != 0.0).collect();
    (0..1usize << free.len())
        .map(|mask| {
            let mut v = center.clone();
            for (bit, &i) in free.iter().enumerate() {
                v[i] += if mask >> bit & 1 == 1 {
                    b.half[i]
                } else {
                    -b.half[i]
                };
            }
            v
        })
        .collect()
}

pub(super) fn vertex_count(study: &Study) -> usize {
    study
        .torque_box
        .as_ref()
        .map(|b| b.half.iter().filter(|h| **h != 0.0).count())
        .map(|k| if k >= 32 { usize::MAX } else { 1usize << k })
        .unwrap_or(1)
}

/// References of the `wanted` metrics at one point.
pub(super) fn references(study: &Study, flat: u64, wanted: &[Metric]) -> Vec<Ref> {
    let (g, fy, tau) = match point_inputs(study, flat) {
        Ok(x) => x,
        Err(_) => return vec![Ref::Infeasible; wanted.len()],
    };
    let needs = |m: Metric| wanted.contains(&m);
    let s_inf = (needs(Metric::SInf) || needs(Metric::Margin) || needs(Metric::Ratio))
        .then(|| lp_ref(lp::s_inf(&g, &fy, &tau)));
    let dec = Decomposition::new(&g);
    let mean_fy = fy.iter().sum::<f64>() / fy.len() as f64;
    let own_in_range = dec.in_range(&DVector::from_column_slice(&tau), mean_fy);
    let ls = (needs(Metric::SLs) || needs(Metric::Ratio) || needs(Metric::BoundLs)).then(|| {
        if own_in_range {
            ls_and_bound(&g, &fy, &tau)
        } else {
            Err(String::new())
        }
    });
    let ls_ref = |pick: fn(&(f64, f64)) -> f64| match &ls {
        Some(Ok(v)) => Ref::Value(pick(v)),
        Some(Err(e)) if e.is_empty() => Ref::Infeasible,
        Some(Err(e)) => Ref::Failed(format!("pseudo-inverse: {e}")),
        None => unreachable!("computed when needed"),
    };
    let min_fy = fy.iter().copied().fold(f64::INFINITY, f64::min);
    wanted
        .iter()
        .map(|m| match m {
            Metric::SInf => s_inf.clone().expect("computed"),
            Metric::SLs => ls_ref(|v| v.0),
            Metric::BoundLs => ls_ref(|v| v.1),
            Metric::Margin => match s_inf.clone().expect("computed") {
                Ref::Value(s) => Ref::Value((1.0 - s) * min_fy / 2.0),
                other => other,
            },
            Metric::Ratio => match (s_inf.clone().expect("computed"), ls_ref(|v| v.0)) {
                (Ref::Value(a), Ref::Value(_)) if a < RATIO_MIN_S_INF => Ref::Skipped,
                (Ref::Value(a), Ref::Value(b)) => Ref::Value(b / a),
                (Ref::Failed(e), _) | (_, Ref::Failed(e)) => Ref::Failed(e),
                _ => Ref::Infeasible,
            },
            Metric::WorstCase | Metric::Alpha | Metric::AlphaBox if !own_in_range => {
                Ref::Infeasible
            }
            Metric::WorstCase => {
                let mut worst = 0.0f64;
                for v in box_vertices(study, &tau) {
                    match lp_ref(lp::s_inf(&g, &fy, &v)) {
                        Ref::Value(s) => worst = worst.max(s),
                        other => return other,
                    }
                }
                Ref::Value(worst)
            }
            Metric::Alpha => alpha_ref(study, &g, &fy, &tau, &dec),
            Metric::AlphaBox => alpha_box_ref(study, &g, &fy, &tau, &dec),
        })
        .collect()
}

fn alpha_ref(study: &Study, g: &DMatrix<f64>, fy: &[f64], tau: &[f64], dec: &Decomposition) -> Ref {
    let mean_fy = fy.iter().sum::<f64>() / fy.len() as f64;
    let verts = box_vertices(study, tau);
    // A box leaving range(G) cannot be sustained at any scale > 0: α* = 0.
    if verts
        .iter()
        .any(|v| !dec.in_range(&DVector::from_column_slice(v), mean_fy))
    {
        return Ref::Value(0.0);
    }
    // Zero torque already saturated (no strictly admissible prestress): α* = 0.
    match lp_ref(lp::s_inf(g, fy, &vec![0.0; study.n])) {
        Ref::Value(s0) if s0 >= 1.0 - 1e-9 => return Ref::Value(0.0),
        Ref::Value(_) => {}
        other => return other,
    }
    let mut a = f64::INFINITY;
    for v in verts {
        let p = &dec.pinv * DVector::from_column_slice(&v);
        match alpha_lp(&p, &dec.null, fy) {
            Ok(av) => a = a.min(av),
            Err(e) => return Ref::Failed(e),
        }
    }
    Ref::Value(a)
}

/// `α*_box`: per vertex `δ_v` of `±h`, the LP's largest step from the
/// point's own torque `τ + c` (its tensions `G⁺(τ + c)`) along `G⁺δ_v`.
fn alpha_box_ref(
    study: &Study,
    g: &DMatrix<f64>,
    fy: &[f64],
    tau: &[f64],
    dec: &Decomposition,
) -> Ref {
    let mean_fy = fy.iter().sum::<f64>() / fy.len() as f64;
    let b = study
        .torque_box
        .as_ref()
        .expect("validated: metric needs a box");
    let center: Vec<f64> = tau.iter().zip(&b.center).map(|(t, c)| t + c).collect();
    let verts = box_vertices(study, tau);
    if verts
        .iter()
        .any(|v| !dec.in_range(&DVector::from_column_slice(v), mean_fy))
    {
        return Ref::Value(0.0);
    }
    match lp_ref(lp::s_inf(g, fy, &center)) {
        Ref::Value(s) if s >= 1.0 - 1e-9 => return Ref::Value(0.0),
        Ref::Value(_) => {}
        other => return other,
    }
    let p0 = &dec.pinv * DVector::from_column_slice(&center);
    let mut a = f64::INFINITY;
    for v in verts {
        let delta: Vec<f64> = v.iter().zip(&center).map(|(x, c)| x - c).collect();
        let p = &dec.pinv * DVector::from_column_slice(&delta);
        match alpha_lp_from(&p0, &p, &dec.null, fy) {
            Ok(av) => a = a.min(av),
            Err(e) => return Ref::Failed(e),
        }
    }
    Ref::Value(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The QR pseudo-inverse satisfies the four Moore–Penrose conditions on
    /// rank-deficient products, wide and tall (where nalgebra's SVD fails).
    #[test]
    fn independent_pinv_is_the_moore_penrose_inverse() {
        let mut rnd = crate::util::test_rng(11u64);
        for trial in 0..200 {
            let (n, m, k) = (1 + trial % 5, 1 + trial % 9, 1 + trial % 4);
            let a = DMatrix::from_fn(n, k, |_, _| rnd());
            let b = DMatrix::from_fn(k, m, |_, _| rnd());
            let g = a * b;
            let p = independent_pinv(&g).unwrap();
            assert!((&g * &p * &g - &g).amax() < 1e-10, "GPG = G, trial {trial}");
            assert!(
                (&p * &g * &p - &p).amax() < 1e-8 * (1.0 + p.amax()),
                "PGP = P, trial {trial}"
            );
            let gp = &g * &p;
            let pg = &p * &g;
            assert!(
                (&gp - gp.transpose()).amax() < 1e-9,
                "GP symmetric, trial {trial}"
            );
            assert!(
                (&pg - pg.transpose()).amax() < 1e-9,
                "PG symmetric, trial {trial}"
            );
        }
    }

    #[test]
    fn alpha_lp_matches_the_facet_alpha() {
        let g = DMatrix::from_row_slice(2, 4, &[1.0, -0.5, 0.2, -0.7, 0.3, 1.0, -1.0, 0.1]);
        let fy = [100.0; 4];
        let p = crate::saturation::Prepared::new(&g, &fy);
        let dec = Decomposition::new(&g);
        let (c, h) = ([5.0, -3.0], [10.0, 4.0]);
        let mut a = f64::INFINITY;
        for v in 0..4 {
            let t = [
                c[0] + if v & 1 == 0 { -h[0] } else { h[0] },
                c[1] + if v & 2 == 0 { -h[1] } else { h[1] },
            ];
            let pv = &dec.pinv * DVector::from_column_slice(&t);
            a = a.min(alpha_lp(&pv, &dec.null, &fy).unwrap());
        }
        let exact = p.alpha(&c, &h);
        assert!((a - exact).abs() < 1e-8 * exact.max(1.0), "{a} vs {exact}");
    }

    #[test]
    fn independent_ls_matches_the_engine() {
        let g = DMatrix::from_row_slice(2, 3, &[1.0, -0.5, 0.2, 0.3, 1.0, -1.0]);
        let fy = [100.0, 80.0, 120.0];
        let p = crate::saturation::Prepared::new(&g, &fy);
        for tau in [[0.0, 0.0], [10.0, -5.0], [-30.0, 20.0]] {
            let (s2, bound) = ls_and_bound(&g, &fy, &tau).unwrap();
            assert!((s2 - p.s_ls(&tau).unwrap()).abs() < 1e-12);
            assert!((bound - p.ls_bound(&tau)).abs() < 1e-12);
        }
    }
}
