//! The independent references `taut verify` compares each field with, and
//! what the metrics' references share at one point ([`RefPoint`]): the
//! Clarabel LP for `S∞` (and over the torque-box vertices), a QR
//! pseudo-inverse for the least-squares tensions `t₂`, and an LP of its own
//! for `α*`. None of them uses the facet enumeration the engine evaluates.
//!
//! A reference that cannot be computed is not an error of `verify`: the
//! `String` of [`independent_pinv`], [`ls_and_bound`] and [`alpha_lp_from`]
//! (Clarabel's status, a failed factorisation) becomes [`Ref::Failed`], and
//! the point is counted unverified in the report.

use super::BoxRef;
use crate::lp::{self, LpOutcome};
use crate::saturation::Decomposition;
use clarabel::solver::{NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector};
use std::cell::OnceCell;

/// Relative singular-value cut-off of the independent pseudo-inverse
/// (the engine's rank tolerance, `saturation::decomp::RANK_RTOL`).
pub const PINV_RTOL: f64 = crate::saturation::decomp::RANK_RTOL;

/// A reference value of one metric at one point.
#[derive(Clone, Debug, PartialEq)]
pub enum Ref {
    Value(f64),
    Infeasible,
    /// The LP could not solve it (Clarabel's status).
    Failed(String),
    /// Not compared, with the reason.
    Skipped,
}

impl Ref {
    /// `f` of the value; the other cases as they are.
    pub fn map(self, f: impl FnOnce(f64) -> f64) -> Ref {
        match self {
            Ref::Value(v) => Ref::Value(f(v)),
            other => other,
        }
    }
}

/// One point's inputs and the references its metrics share, each computed
/// once, when a metric first asks for it.
///
/// Force ranges `[f_min, f_max]` (MATH.md §1.1) are held as the widths
/// `fy = f_max − f_min` (the yields when `f_min = 0`) and the torque
/// shift `b = G f_min`: every LP is solved at `x − b` for the widths.
pub struct RefPoint<'a> {
    pub g: &'a DMatrix<f64>,
    /// The range widths `f_max − f_min` (for `[0, f_y]` the yields).
    pub fy: std::borrow::Cow<'a, [f64]>,
    pub f_min: std::borrow::Cow<'a, [f64]>,
    shift: Option<Vec<f64>>,
    pub tau: &'a [f64],
    pub torque_box: Option<BoxRef<'a>>,
    dec: OnceCell<Decomposition>,
    s_inf: OnceCell<Ref>,
    ls: OnceCell<Result<(Vec<f64>, f64), String>>,
}

impl<'a> RefPoint<'a> {
    /// A point with tendon ranges `[0, f_y]`.
    pub fn new(
        g: &'a DMatrix<f64>,
        fy: &'a [f64],
        tau: &'a [f64],
        torque_box: Option<BoxRef<'a>>,
    ) -> RefPoint<'a> {
        RefPoint {
            g,
            fy: fy.into(),
            f_min: vec![0.0; fy.len()].into(),
            shift: None,
            tau,
            torque_box,
            dec: OnceCell::new(),
            s_inf: OnceCell::new(),
            ls: OnceCell::new(),
        }
    }

    /// A point with force ranges `[f_min, f_max]`.
    pub fn with_range(
        g: &'a DMatrix<f64>,
        f_min: &'a [f64],
        f_max: &'a [f64],
        tau: &'a [f64],
        torque_box: Option<BoxRef<'a>>,
    ) -> RefPoint<'a> {
        let (w, shift) = crate::saturation::range_shift(g, f_min, f_max);
        RefPoint {
            fy: w.into(),
            f_min: f_min.into(),
            shift,
            ..RefPoint::new(g, f_max, tau, torque_box)
        }
    }

    /// `x − b`: a torque in the shifted problem (`x` itself for `[0, f_y]`).
    fn shifted(&self, x: &[f64]) -> Vec<f64> {
        match &self.shift {
            None => x.to_vec(),
            Some(b) => x.iter().zip(b).map(|(x, b)| x - b).collect(),
        }
    }

    /// `G⁺(x − b)`: the least-norm tensions above `f_min` for the torque `x`.
    pub fn base_tensions(&self, x: &[f64]) -> DVector<f64> {
        &self.dec().pinv * DVector::from_vec(self.shifted(x))
    }

    /// `G`'s SVD (`G⁺`, `G⊥`, the range test).
    pub fn dec(&self) -> &Decomposition {
        self.dec.get_or_init(|| Decomposition::new(self.g))
    }

    pub fn mean_fy(&self) -> f64 {
        self.fy.iter().sum::<f64>() / self.fy.len() as f64
    }

    pub fn min_fy(&self) -> f64 {
        self.fy.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Whether `v` lies in `range(G)` (the engine's documented range test).
    pub fn in_range(&self, v: &[f64]) -> bool {
        self.dec()
            .in_range(&DVector::from_column_slice(v), self.mean_fy())
    }

    /// Whether the point's own torque does.
    pub fn own_in_range(&self) -> bool {
        self.in_range(self.tau)
    }

    /// The LP `S∞` of the point's torque (MATH.md §5).
    pub fn s_inf_lp(&self) -> Ref {
        self.s_inf
            .get_or_init(|| self.s_inf_lp_at(self.tau))
            .clone()
    }

    /// The LP `S∞` of another torque.
    pub fn s_inf_lp_at(&self, tau: &[f64]) -> Ref {
        lp_ref(lp::s_inf(self.g, &self.fy, &self.shifted(tau)))
    }

    /// `f` of the least-squares tensions above `f_min`, `t₂ − f_min` with
    /// `t₂ = c + G⁺(τ − G c)` (QR `G⁺`, `c` the ranges' centres), and the
    /// §4 bound `k₁ + k₂‖τ‖∞`; infeasible when the torque leaves `range(G)`.
    pub fn with_ls(&self, f: impl FnOnce(&[f64], f64) -> f64) -> Ref {
        if !self.own_in_range() {
            return Ref::Infeasible;
        }
        match self
            .ls
            .get_or_init(|| ls_and_bound(self.g, &self.f_min, &self.fy, self.tau))
        {
            Ok((t2, bound)) => Ref::Value(f(t2, *bound)),
            Err(e) => Ref::Failed(format!("pseudo-inverse: {e}")),
        }
    }

    /// The vertices of the torque box around the point's torque (only the
    /// components whose half-width is not 0 vary).
    pub fn box_vertices(&self) -> Vec<Vec<f64>> {
        let b = self
            .torque_box
            .expect("validated: the metric needs a torque box");
        let center = self.box_center();
        let free: Vec<usize> = (0..center.len()).filter(|&i| b.half[i] != 0.0).collect();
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

    /// The LP reference of a box scale (`alpha`, `alpha_box`): the largest
    /// `α` for which every torque `origin + α(τ_v − origin)` over the box's
    /// vertices `τ_v` is sustained — per vertex the LP's largest step from
    /// the tensions of `origin` along `G⁺(τ_v − origin)`, the minimum over
    /// the vertices. Infeasible when the point's own torque leaves
    /// `range(G)`; 0 when the box does, or when `origin` itself saturates
    /// (`S∞_LP(origin) ≥ 1 − 1e-9`).
    pub fn box_scale(&self, origin: &[f64]) -> Ref {
        if !self.own_in_range() {
            return Ref::Infeasible;
        }
        let verts = self.box_vertices();
        if verts.iter().any(|v| !self.in_range(v)) {
            return Ref::Value(0.0);
        }
        match self.s_inf_lp_at(origin) {
            Ref::Value(s) if s >= 1.0 - 1e-9 => return Ref::Value(0.0),
            Ref::Value(_) => {}
            other => return other,
        }
        let dec = self.dec();
        let p0 = self.base_tensions(origin);
        let mut a = f64::INFINITY;
        for v in verts {
            let delta: Vec<f64> = v.iter().zip(origin).map(|(x, o)| x - o).collect();
            let p = &dec.pinv * DVector::from_column_slice(&delta);
            match alpha_lp_from(&p0, &p, &dec.null, &self.fy) {
                Ok(av) => a = a.min(av),
                Err(e) => return Ref::Failed(e),
            }
        }
        Ref::Value(a)
    }

    /// `τ + c`, the torque box's centre.
    pub fn box_center(&self) -> Vec<f64> {
        let b = self
            .torque_box
            .expect("validated: the metric needs a torque box");
        self.tau.iter().zip(b.center).map(|(t, c)| t + c).collect()
    }
}

/// The number of vertices of a torque box (`usize::MAX` for ≥ 2³²; 1 without a box).
pub fn vertex_count(half: Option<&[f64]>) -> usize {
    half.map(|h| h.iter().filter(|h| **h != 0.0).count())
        .map(|k| if k >= 32 { usize::MAX } else { 1usize << k })
        .unwrap_or(1)
}

/// `G⁺` without any SVD (independent of the engine's Jacobi SVD; nalgebra's
/// bidiagonal SVD is not used because it is wrong on rank-deficient matrices):
/// column-pivoted Householder QR `G P = Q R`, rank `r` from `|R_ii| > tol·|R_00|`,
/// so `G = Q_r B` with `B = R_r Pᵀ` of full row rank and
/// `G⁺ = Bᵀ (B Bᵀ)⁻¹ Q_rᵀ` (Cholesky of the r × r matrix `B Bᵀ`).
pub fn independent_pinv(g: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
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

/// `t₂ − f_min` with `t₂ = t_d + G⁺(τ − G t_d)`, `t_d = f_min + w/2` the
/// ranges' centres (`w` their widths; for `[0, f_y]` `t_d = f_y/2`), and
/// the §4 bound `k₁ + k₂‖τ‖∞` (`D = diag(2/w)`).
pub fn ls_and_bound(
    g: &DMatrix<f64>,
    f_min: &[f64],
    fy: &[f64],
    tau: &[f64],
) -> Result<(Vec<f64>, f64), String> {
    let m = fy.len();
    let pinv = independent_pinv(g)?;
    let td = DVector::from_iterator(m, f_min.iter().zip(fy).map(|(lo, f)| lo + f / 2.0));
    let tau_v = DVector::from_column_slice(tau);
    let t2 = &td + &pinv * (&tau_v - g * &td);
    let above: Vec<f64> = t2.iter().zip(f_min).map(|(t, lo)| t - lo).collect();
    let dpinv = DMatrix::from_fn(m, g.nrows(), |i, k| 2.0 / fy[i] * pinv[(i, k)]);
    let k1 = (&dpinv * (g * &td)).amax();
    let k2 = (0..m)
        .map(|i| dpinv.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let tinf = tau.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Ok((above, k1 + k2 * tinf))
}

fn lp_ref(o: LpOutcome) -> Ref {
    match o {
        LpOutcome::Solved { s_inf, .. } => Ref::Value(s_inf),
        LpOutcome::Infeasible(_) => Ref::Infeasible,
        LpOutcome::Failed(s) => Ref::Failed(s),
    }
}

/// `max α ≥ 0` with `0 ≤ p₀ + α p + G⊥λ ≤ f_y` for some `λ`: the largest
/// step along the tensions `p` from `p₀`; with `p₀ = 0` and `p = G⁺τ_v`
/// the largest scale of the torque `τ_v` some admissible-or-boundary
/// tension produces (`S∞(ατ_v) ≤ 1` ⇔ `0 ≤ t ≤ f_y`). `+∞` when Clarabel
/// certifies it unbounded.
pub fn alpha_lp_from(
    p0: &DVector<f64>,
    p: &DVector<f64>,
    null: &DMatrix<f64>,
    fy: &[f64],
) -> Result<f64, String> {
    let (m, k) = null.shape();
    let nv = k + 1;
    // Rows of A x + s = b, s ≥ 0, x = (λ, α):
    //   −(G⊥λ + αp)_i ≤ 0,   (G⊥λ + αp)_i ≤ f_y,i,   −α ≤ 0.
    let mut prog = lp::Program::new(nv);
    for i in 0..m {
        prog.row(
            (0..k).map(|j| (j, -null[(i, j)])).chain([(k, -p[i])]),
            p0[i],
        );
    }
    for i in 0..m {
        prog.row(
            (0..k).map(|j| (j, null[(i, j)])).chain([(k, p[i])]),
            fy[i] - p0[i],
        );
    }
    prog.row([(k, -1.0)], 0.0);
    let mut q = vec![0.0; nv];
    q[k] = -1.0;
    let solution = prog.solve(&q, &[NonnegativeConeT(2 * m + 1)], lp::settings())?;
    match solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solution.x[k].max(0.0)),
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(f64::INFINITY),
        other => Err(format!("alpha LP: {other:?}")),
    }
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
            let zero = DVector::zeros(4);
            a = a.min(alpha_lp_from(&zero, &pv, &dec.null, &fy).unwrap());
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
            let (t2, bound) = ls_and_bound(&g, &[0.0; 3], &fy, &tau).unwrap();
            let s2 = crate::saturation::saturation_of(&t2, &fy);
            assert!((s2 - p.s_ls(&tau).unwrap()).abs() < 1e-12);
            assert!((bound - p.ls_bound(&tau)).abs() < 1e-12);
        }
    }
}
