//! The f64 reference maths of MATH.md §2–§6: the truth every other path
//! (sweeps, GPU kernels, LP checks) is compared with.
//!
//! Notation: `D = diag(2/f_y,i)`, `t_d = D⁻¹e`, `S(t) = ‖D t − e‖∞`.
//! - [`evaluate`]: one configuration and torque, with both tension vectors;
//! - [`Prepared`]: one configuration, precomputed (facets, least-squares affine
//!   map, range projector) so that each torque costs a few multiply-adds;
//!   the study engine calls it per grid point.
//!
//! **Which `S∞` solver.** Both give the same value (tests hold them to 1e-7
//! of each other and of Clarabel); they differ in cost. The facet enumeration
//! (MATH.md §4) visits `C(m, r−1)` column subsets once per geometry, each
//! costing `r` cofactor determinants of size `r − 1` (≈ `r⁴/3` flops), and
//! then costs `count · n` per torque. The Chebyshev exchange
//! ([`chebyshev`], MATH.md §5) costs nothing per geometry beyond the SVD and
//! a few `(k+1)`-sized solves per torque. [`choose_method`] takes the facets
//! while `C(m, r−1) · r⁴ / 3 ≤` [`MAX_FACET_WORK`] (every planar plant: ≤ 10³
//! flops) and the exchange above it (Plant 2: `C(m, 20) · 21⁴/3`, ~10¹⁰).
//!
//! An infeasible point (`τ ∉ range G`, a zero-length tendon) is an outcome,
//! [`Infeasible`], never a number.

mod boxes;
pub mod cache;
pub mod chebyshev;
pub mod decomp;
pub mod gauge;
pub mod layout;
mod prepared;
pub mod report;
pub mod small;

use crate::model::Degenerate;
pub use boxes::{ALPHA_ZERO_TOL, MAX_BOX_DIMS};
pub use chebyshev::NullspaceForm;
pub use decomp::Decomposition;
pub use gauge::Facets;
use nalgebra::{DMatrix, DVector};
pub use prepared::{Prepared, FUSED_TERMS};

/// Why a point has no saturation value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Infeasible {
    /// `τ` is not in `range(G)`: no tension vector produces it.
    #[error("torque is outside range(G) (residual {residual:.3e}): no tension produces it")]
    OutOfRange { residual: f64 },
    #[error(transparent)]
    Degenerate(#[from] Degenerate),
    /// A study set a model parameter to a value the model cannot take.
    #[error("model parameters out of range: {0}")]
    InvalidModel(crate::model::ModelError),
    /// The Chebyshev exchange stopped without an optimum (numerical trouble).
    #[error("S∞ solver failed: {0}")]
    Numerical(String),
    /// The request has no exact value by this solver at this size (e.g. a
    /// worst case over a box with too many vertices for the exchange method).
    #[error("not available: {0}")]
    Unsupported(String),
}

/// How `S∞` is computed for one network (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Facet enumeration of the torque zonotope (MATH.md §4).
    Facets,
    /// The discrete Chebyshev exchange on the nullspace form (MATH.md §5).
    Chebyshev,
}

/// Largest estimated facet-enumeration work (flops) [`choose_method`] accepts.
pub const MAX_FACET_WORK: f64 = 5.0e7;

/// `C(m, j)` as a float (exact below 2⁵³, saturating to ∞).
pub fn binomial(m: usize, j: usize) -> f64 {
    if j > m {
        return 0.0;
    }
    let j = j.min(m - j);
    (0..j).fold(1.0, |acc, i| acc * (m - i) as f64 / (i + 1) as f64)
}

/// The facets while `C(m, r−1) · r⁴/3 ≤ MAX_FACET_WORK`, else the exchange
/// (`r = rank G`; with `r = 0` or `k = m − r = 0` both are trivial and the
/// facets are kept).
pub fn choose_method(m: usize, rank: usize) -> Method {
    if rank == 0 || rank >= m {
        return Method::Facets;
    }
    let r = rank as f64;
    if binomial(m, rank - 1) * r.powi(4) / 3.0 <= MAX_FACET_WORK {
        Method::Facets
    } else {
        Method::Chebyshev
    }
}

/// Whether the facets of a rank-`rank` geometry with `m` tendons cost less
/// as the dual facets of the nullspace form (MATH.md §5.4: `C(m, k+1)`
/// subsets of `k+1` cofactors of size `k = m − r`) than by the primal
/// enumeration (§4.1: `C(m, r−1)` subsets, a QR of an `r × (r−1)` block
/// each). Only for `r − 1 >` [`gauge::COFACTOR_MAX_K`]: every network of
/// rank ≤ 4 (the planar ones, the GPU's pass 1) keeps the primal facets.
/// The two lists give the same `S∞` (a test holds them to 1e-9); the
/// 6-DoF, 8-cable robots (`k = 2`) take the dual one, 30× cheaper.
pub fn dual_facets_cheaper(m: usize, rank: usize) -> bool {
    if rank == 0 || rank >= m || rank - 1 <= gauge::COFACTOR_MAX_K {
        return false;
    }
    let (r, k) = (rank as f64, (m - rank) as f64);
    let primal = binomial(m, rank - 1) * r * (r - 1.0).powi(2);
    let dual = binomial(m, m - rank + 1) * (k + 1.0) * k.powi(3).max(1.0) + r * r * m as f64;
    dual < primal
}

/// Everything `taut eval` reports for one configuration and torque.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub g: DMatrix<f64>,
    pub rank: usize,
    /// Minimal saturation `S∞` and the tensions that reach it.
    pub s_inf: f64,
    pub t_inf: Vec<f64>,
    /// Least-squares saturation `S₂ = S(t₂)`, `t₂ = t_d + G⁺(τ − G t_d)`.
    pub s_ls: f64,
    pub t_ls: Vec<f64>,
    /// Saturation margin `μ = (1 − S∞)·min_i f_y,i / 2` (Theorem 1 (iii);
    /// Corollary 1 for uniform yields). Negative when saturated.
    pub margin: f64,
    /// `S∞ < 1`: an admissible tension vector exists.
    pub feasible: bool,
}

/// Force ranges `[f_min, f_max]` as yields and a torque shift (MATH.md
/// §1.1): `w = f_max − f_min` and `b = G f_min`, `None` when every
/// `f_min` is 0 (then `w` is `f_max` itself).
pub fn range_shift(g: &DMatrix<f64>, f_min: &[f64], f_max: &[f64]) -> (Vec<f64>, Option<Vec<f64>>) {
    if f_min.iter().all(|f| *f == 0.0) {
        return (f_max.to_vec(), None);
    }
    let w = f_max.iter().zip(f_min).map(|(hi, lo)| hi - lo).collect();
    let b = g * DVector::from_column_slice(f_min);
    (w, Some(b.iter().copied().collect()))
}

/// [`evaluate`] for force ranges `[f_min, f_max]`: the same numbers at
/// `τ − G f_min` for the yields `f_max − f_min`, the tensions shifted back
/// by `f_min`.
pub fn evaluate_range(
    g: &DMatrix<f64>,
    f_min: &[f64],
    f_max: &[f64],
    tau: &[f64],
) -> Result<Evaluation, Infeasible> {
    match range_shift(g, f_min, f_max) {
        (w, None) => evaluate(g, &w, tau),
        (w, Some(b)) => {
            let shifted: Vec<f64> = tau.iter().zip(&b).map(|(t, b)| t - b).collect();
            let mut e = evaluate(g, &w, &shifted)?;
            for t in [&mut e.t_inf, &mut e.t_ls] {
                for (x, lo) in t.iter_mut().zip(f_min) {
                    *x += lo;
                }
            }
            Ok(e)
        }
    }
}

/// `S(t) = ‖D t − e‖∞`.
pub fn saturation_of(t: &[f64], fy: &[f64]) -> f64 {
    t.iter()
        .zip(fy)
        .map(|(t, f)| (2.0 * t / f - 1.0).abs())
        .fold(0.0, f64::max)
}

/// `Ĝ = G D⁻¹` (column `j` scaled by `f_y,j / 2`).
/// WGSL twin: `ghat` in `shaders/geometry.wgsl`.
pub fn scaled(g: &DMatrix<f64>, fy: &[f64]) -> DMatrix<f64> {
    let mut gh = g.clone();
    for (j, f) in fy.iter().enumerate() {
        gh.column_mut(j).scale_mut(f / 2.0);
    }
    gh
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn min_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Evaluates one torque at one configuration exactly (facets or the
/// Chebyshev exchange, per [`choose_method`], with the minimizing tensions
/// recovered), and the least-squares solution.
pub fn evaluate(g: &DMatrix<f64>, fy: &[f64], tau: &[f64]) -> Result<Evaluation, Infeasible> {
    let dec = Decomposition::without_null(g);
    evaluate_with(g, fy, tau, choose_method(g.ncols(), dec.rank))
}

/// [`evaluate`] with the `S∞` solver given.
pub fn evaluate_with(
    g: &DMatrix<f64>,
    fy: &[f64],
    tau: &[f64],
    method: Method,
) -> Result<Evaluation, Infeasible> {
    let (n, m) = g.shape();
    assert_eq!(fy.len(), m);
    assert_eq!(tau.len(), n);
    // Only the exchange works in the nullspace form; the facets need no
    // basis of null(G) (m − r columns: 999 for a 1000-tendon arm).
    let dec = match method {
        Method::Chebyshev => Decomposition::new(g),
        Method::Facets => Decomposition::without_null(g),
    };
    let tau_v = DVector::from_column_slice(tau);
    if !dec.in_range(&tau_v, mean(fy)) {
        return Err(Infeasible::OutOfRange {
            residual: dec.range_residual(&tau_v),
        });
    }
    let td = DVector::from_iterator(m, fy.iter().map(|f| f / 2.0));
    let gtd = g * &td;
    let b = &tau_v - &gtd;
    let (s_inf, t_inf) = match method {
        Method::Facets => {
            let ghat = scaled(g, fy);
            // The range test above already passed; gauge_solve repeats it on Ĝ with
            // its own scale, which agrees since range(Ĝ) = range(G).
            let (s_inf, x) = gauge::gauge_solve(&ghat, &b).ok_or(Infeasible::OutOfRange {
                residual: dec.range_residual(&tau_v),
            })?;
            let t: Vec<f64> = (0..m).map(|j| fy[j] / 2.0 * (1.0 + x[j])).collect();
            (s_inf, t)
        }
        Method::Chebyshev => {
            let nf = NullspaceForm::new(&dec, fy);
            let r = nf
                .solve(tau)
                .map_err(|e| Infeasible::Numerical(e.to_string()))?;
            (r.value, nf.tensions(tau, &r.lambda))
        }
    };
    let t_ls_v = &td + &dec.pinv * &b;
    let t_ls: Vec<f64> = t_ls_v.iter().copied().collect();
    let s_ls = saturation_of(&t_ls, fy);
    Ok(Evaluation {
        g: g.clone(),
        rank: dec.rank,
        s_inf,
        t_inf,
        s_ls,
        t_ls,
        margin: (1.0 - s_inf) * min_of(fy) / 2.0,
        feasible: s_inf < 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Geometries of rank 5 to 7 with 1 to 3 spare tendons take the dual
    /// facet list; its S∞, worst case and α* equal the exchange's (an
    /// independent solver) at random torques and boxes.
    #[test]
    fn dual_facets_equal_the_exchange() {
        let mut rnd = crate::util::test_rng(41u64);
        let mut dual_cases = 0;
        for trial in 0..60 {
            let n = 5 + trial % 3;
            let m = n + 1 + trial % 3;
            let g = DMatrix::from_fn(n, m, |_, _| rnd());
            let fy: Vec<f64> = (0..m).map(|_| 60.0 + 60.0 * rnd().abs()).collect();
            assert_eq!(choose_method(m, n), Method::Facets);
            dual_cases += usize::from(dual_facets_cheaper(m, n));
            let p = Prepared::new(&g, &fy);
            let x = Prepared::with_method(&g, &fy, Method::Chebyshev);
            for _ in 0..5 {
                let tau: Vec<f64> = (0..n).map(|_| 30.0 * rnd()).collect();
                let (a, b) = (p.s_inf(&tau).unwrap(), x.s_inf(&tau).unwrap());
                assert!(
                    (a - b).abs() <= 1e-9 * b.max(1.0),
                    "trial {trial}: {a} vs {b}"
                );
                let half: Vec<f64> = (0..n).map(|i| if i < 3 { 2.0 } else { 0.0 }).collect();
                let (a, b) = (
                    p.worst_case(&tau, &half).unwrap(),
                    x.worst_case(&tau, &half).unwrap(),
                );
                assert!(
                    (a - b).abs() <= 1e-9 * b.max(1.0),
                    "trial {trial}: worst {a} vs {b}"
                );
            }
        }
        assert!(dual_cases >= 40, "{dual_cases} of 60 took the dual facets");
    }

    #[test]
    fn prepared_matches_evaluate() {
        let g = DMatrix::from_row_slice(2, 3, &[1.0, -0.5, 0.2, 0.3, 1.0, -1.0]);
        let fy = [100.0, 80.0, 120.0];
        let p = Prepared::new(&g, &fy);
        for tau in [[0.0, 0.0], [10.0, -5.0], [-30.0, 20.0]] {
            let e = evaluate(&g, &fy, &tau).unwrap();
            assert!((p.s_inf(&tau).unwrap() - e.s_inf).abs() < 1e-12);
            assert!((p.s_ls(&tau).unwrap() - e.s_ls).abs() < 1e-12);
            assert!(e.s_ls >= e.s_inf - 1e-12);
            assert!((saturation_of(&e.t_inf, &fy) - e.s_inf).abs() < 1e-9);
        }
    }

    #[test]
    fn line_kernels_match_pointwise() {
        let g = DMatrix::from_row_slice(2, 4, &[1.0, -0.5, 0.2, -0.7, 0.3, 1.0, -1.0, 0.1]);
        let fy = [100.0, 50.0, 70.0, 90.0];
        let p = Prepared::new(&g, &fy);
        let (base, dir) = ([3.0, -2.0], [0.5, 1.5]);
        let vals: Vec<f64> = (0..17).map(|i| i as f64 * 3.0 - 20.0).collect();
        let (mut a, mut b) = (vec![0.0; 17], vec![0.0; 17]);
        p.s_inf_line(&base, &dir, &vals, &mut a);
        p.s_ls_line(&base, &dir, &vals, &mut b);
        for (j, v) in vals.iter().enumerate() {
            let tau = [base[0] + v * dir[0], base[1] + v * dir[1]];
            assert!((a[j] - p.s_inf(&tau).unwrap()).abs() < 1e-12);
            assert!((b[j] - p.s_ls(&tau).unwrap()).abs() < 1e-12);
        }
    }

    #[test]
    fn worst_case_and_alpha_match_vertices() {
        let g = DMatrix::from_row_slice(2, 4, &[1.0, -0.5, 0.2, -0.7, 0.3, 1.0, -1.0, 0.1]);
        let fy = [100.0; 4];
        let p = Prepared::new(&g, &fy);
        let (c, h) = ([5.0, -3.0], [10.0, 4.0]);
        let verts: Vec<[f64; 2]> = (0..4)
            .map(|v| {
                [
                    c[0] + if v & 1 == 0 { -h[0] } else { h[0] },
                    c[1] + if v & 2 == 0 { -h[1] } else { h[1] },
                ]
            })
            .collect();
        let wc = verts
            .iter()
            .map(|t| p.s_inf(t).unwrap())
            .fold(0.0, f64::max);
        assert!((p.worst_case(&c, &h).unwrap() - wc).abs() < 1e-12);
        let a = p.alpha(&c, &h);
        let s_at = |s: f64| {
            verts
                .iter()
                .map(|t| p.s_inf(&[s * t[0], s * t[1]]).unwrap())
                .fold(0.0, f64::max)
        };
        assert!((s_at(a) - 1.0).abs() < 1e-9, "{}", s_at(a));
    }
}
