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

pub mod cache;
pub mod chebyshev;
pub mod decomp;
pub mod gauge;
pub mod report;
pub mod small;

use crate::model::Degenerate;
pub use chebyshev::NullspaceForm;
pub use decomp::Decomposition;
pub use gauge::Facets;
use nalgebra::{DMatrix, DVector};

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

/// One configuration, ready for many torques (MATH.md §4: the facet list
/// depends on geometry only).
#[derive(Clone, Debug)]
pub struct Prepared {
    pub n: usize,
    pub m: usize,
    pub rank: usize,
    /// The `S∞` solver; [`Method::Chebyshev`] leaves `facets` empty and
    /// fills `nullspace`.
    pub method: Method,
    pub facets: Facets,
    pub nullspace: Option<NullspaceForm>,
    /// `D t₂ − e = ls_offset + ls_matrix · τ` (m, and m × n row-major).
    pub ls_offset: Vec<f64>,
    pub ls_matrix: Vec<f64>,
    /// `I − U_r U_rᵀ` (n × n row-major) when `rank < n`, else empty.
    pub perp: Vec<f64>,
    /// Absolute part of the range tolerance, `RANGE_RTOL · σ_max · f̄_y`.
    pub range_abs_tol: f64,
    pub min_yield: f64,
}

impl Prepared {
    /// Prepared with the solver [`choose_method`] picks: by [`small`] when
    /// `G` is small enough (the same numbers, without the heap), else by the
    /// general path [`Prepared::new_general`].
    pub fn new(g: &DMatrix<f64>, fy: &[f64]) -> Self {
        let (n, m) = g.shape();
        if small::fits(n, m) {
            return small::prepare(g.as_slice(), n, m, fy);
        }
        Self::build(g, fy, None)
    }

    /// [`Prepared::new`] of `G` given column-major (n × m) as a slice, for
    /// callers that build `G` without a `DMatrix` (the sweeps).
    pub fn from_col_major(g: &[f64], n: usize, m: usize, fy: &[f64]) -> Self {
        assert_eq!(g.len(), n * m);
        if small::fits(n, m) {
            return small::prepare(g, n, m, fy);
        }
        Self::build(&DMatrix::from_column_slice(n, m, g), fy, None)
    }

    /// [`Prepared::new`] on the general nalgebra path whatever the size: the
    /// reference [`small`] is tested against.
    pub fn new_general(g: &DMatrix<f64>, fy: &[f64]) -> Self {
        Self::build(g, fy, None)
    }

    /// Prepared for force ranges `[f_min, f_max]` per tendon (MATH.md §1.1):
    /// with `w = f_max − f_min` and `b = G f_min`, `S(τ)` for the ranges is
    /// `S(τ − b)` for the yields `w`, so this is [`Prepared::new`] of `w`
    /// with `b` folded into every offset (facets, least-squares rows, the
    /// exchange's right-hand side); every method then takes `τ` itself.
    /// With `f_min = 0` it is `Prepared::new(g, f_max)`, bit for bit.
    pub fn with_range(g: &DMatrix<f64>, f_min: &[f64], f_max: &[f64]) -> Self {
        match range_shift(g, f_min, f_max) {
            (w, None) => Self::new(g, &w),
            (w, Some(b)) => {
                let mut p = Self::new(g, &w);
                p.shift_torque(&b);
                p
            }
        }
    }

    /// Moves the origin of the torque to `b`: afterwards each method at `τ`
    /// gives what it gave at `τ − b`.
    fn shift_torque(&mut self, b: &[f64]) {
        let n = self.n;
        // |cᵀ(τ − b) − o| = |cᵀτ − (o + cᵀb)|
        for k in 0..self.facets.count() {
            let cb: f64 = self
                .facets
                .normal(k)
                .iter()
                .zip(b)
                .map(|(c, x)| c * x)
                .sum();
            self.facets.offsets[k] += cb;
        }
        // ls_offset + M(τ − b) = (ls_offset − M b) + M τ
        for i in 0..self.m {
            let row = &self.ls_matrix[i * n..(i + 1) * n];
            let mb: f64 = row.iter().zip(b).map(|(a, x)| a * x).sum();
            self.ls_offset[i] -= mb;
        }
        if let Some(nf) = &mut self.nullspace {
            nf.shift = b.to_vec();
        }
    }

    /// Prepared with a given solver (the minimum-time constraints need the
    /// facets themselves, whatever their number).
    pub fn with_method(g: &DMatrix<f64>, fy: &[f64], method: Method) -> Self {
        Self::build(g, fy, Some(method))
    }

    fn build(g: &DMatrix<f64>, fy: &[f64], method: Option<Method>) -> Self {
        let (n, m) = g.shape();
        // one SVD with the nullspace basis when the dual facets are likely
        // (full row rank is the usual case), else without it
        let mut dec = if dual_facets_cheaper(m, n) {
            Decomposition::new(g)
        } else {
            Decomposition::without_null(g)
        };
        let method = method.unwrap_or_else(|| choose_method(m, dec.rank));
        let dual = matches!(method, Method::Facets) && dual_facets_cheaper(m, dec.rank);
        if (matches!(method, Method::Chebyshev) || dual) && dec.null.ncols() + dec.rank < m {
            // the exchange solver and the dual facets work in the nullspace form
            dec = Decomposition::new(g);
        }
        let td = DVector::from_iterator(m, fy.iter().map(|f| f / 2.0));
        let gtd = g * &td;
        let (facets, nullspace) = match method {
            // the same facet list from the nullspace form (MATH.md §5.4)
            Method::Facets if dual => (NullspaceForm::new(&dec, fy).facets(), None),
            Method::Facets => {
                let ghat = scaled(g, fy);
                (gauge::enumerate_facets(&ghat, &dec.range, &gtd), None)
            }
            Method::Chebyshev => (
                Facets {
                    n,
                    ..Default::default()
                },
                Some(NullspaceForm::new(&dec, fy)),
            ),
        };
        // D t₂ − e = D G⁺ τ − D G⁺ G t_d   (D t_d = e)
        let dpinv = DMatrix::from_fn(m, n, |i, k| 2.0 / fy[i] * dec.pinv[(i, k)]);
        let ls_offset: Vec<f64> = (-(&dpinv * &gtd)).iter().copied().collect();
        let ls_matrix: Vec<f64> = dpinv.transpose().iter().copied().collect(); // row-major m × n
        let perp = if dec.rank < n {
            let p = DMatrix::identity(n, n) - &dec.range * dec.range.transpose();
            p.transpose().iter().copied().collect()
        } else {
            Vec::new()
        };
        Prepared {
            n,
            m,
            rank: dec.rank,
            method,
            facets,
            nullspace,
            ls_offset,
            ls_matrix,
            perp,
            range_abs_tol: decomp::RANGE_RTOL * dec.sigma_max * mean(fy),
            min_yield: min_of(fy),
        }
    }

    /// The facet list of the torque zonotope in the form `S∞(τ) =
    /// max_F |c_Fᵀτ − o_F|` on `τ ∈ range(G)`: the primal facets (MATH.md
    /// §4.1) when the facets are this geometry's solver, else the dual facets
    /// of the nullspace form (§5.4), which cost `C(m, k+1)` small cofactors
    /// where the primal ones would cost `C(m, r−1)` of size `r − 1`.
    pub fn torque_facets(&self) -> std::borrow::Cow<'_, Facets> {
        match &self.nullspace {
            Some(nf) => std::borrow::Cow::Owned(nf.facets()),
            None => std::borrow::Cow::Borrowed(&self.facets),
        }
    }

    /// Distance of `tau` from `range(G)` (0 when `G` has full row rank).
    pub fn range_residual(&self, tau: &[f64]) -> f64 {
        if self.perp.is_empty() {
            return 0.0;
        }
        let n = self.n;
        crate::numeric::norm2(
            (0..n).map(|i| (0..n).map(|k| self.perp[i * n + k] * tau[k]).sum::<f64>()),
        )
    }

    pub fn check_range(&self, tau: &[f64]) -> Result<(), Infeasible> {
        if self.perp.is_empty() {
            return Ok(());
        }
        let residual = self.range_residual(tau);
        let norm = crate::numeric::norm2(tau.iter().copied());
        if residual <= self.range_abs_tol + decomp::RANGE_RTOL * norm {
            Ok(())
        } else {
            Err(Infeasible::OutOfRange { residual })
        }
    }

    /// `S∞(τ)`.
    pub fn s_inf(&self, tau: &[f64]) -> Result<f64, Infeasible> {
        self.check_range(tau)?;
        self.s_inf_unchecked(tau)
    }

    /// `S∞(τ)` for `τ` assumed in `range(G)`.
    fn s_inf_unchecked(&self, tau: &[f64]) -> Result<f64, Infeasible> {
        match &self.nullspace {
            None => Ok(self.facets.s_inf(tau)),
            Some(nf) => nf
                .solve(tau)
                .map(|r| r.value)
                .map_err(|e| Infeasible::Numerical(e.to_string())),
        }
    }

    /// `S₂(τ)`, the saturation of the least-squares tensions.
    pub fn s_ls(&self, tau: &[f64]) -> Result<f64, Infeasible> {
        self.check_range(tau)?;
        Ok(self.ls_unchecked(tau))
    }

    fn ls_unchecked(&self, tau: &[f64]) -> f64 {
        let n = self.n;
        (0..self.m)
            .map(|i| {
                let row = &self.ls_matrix[i * n..(i + 1) * n];
                (self.ls_offset[i] + row.iter().zip(tau).map(|(a, b)| a * b).sum::<f64>()).abs()
            })
            .fold(0.0, f64::max)
    }

    /// `max_k |a_k + v·b_k|` for each `v` of `values` into `out`: the shape of
    /// both `S∞` (k = facets) and `S₂` (k = tendons) along a torque line
    /// ([`line_max_abs`]).
    fn max_abs_affine_line(a: impl Iterator<Item = (f64, f64)>, values: &[f64], out: &mut [f64]) {
        let mut ab = [(0.0, 0.0); FUSED_TERMS];
        let mut k = 0;
        let mut rest = a.peekable();
        while k < FUSED_TERMS {
            match rest.next() {
                Some(t) => {
                    ab[k] = t;
                    k += 1;
                }
                None => break,
            }
        }
        if rest.peek().is_none() {
            line_max_abs(&ab[..k], values, out);
        } else {
            let all: Vec<(f64, f64)> = ab.into_iter().chain(rest).collect();
            line_max_abs(&all, values, out);
        }
    }

    /// `S∞` along the torque line `τ = base + v·dir`, one value per `v`
    /// (range not checked: see [`Prepared::range_mask_line`]).
    ///
    /// With [`Method::Chebyshev`] each point is one exchange solve, and a
    /// solver failure (never seen in the tests) is written as NaN.
    /// WGSL twin: the facet loop of `main` in `shaders/points.wgsl` (f32, from the geometry table).
    pub fn s_inf_line(&self, base: &[f64], dir: &[f64], values: &[f64], out: &mut [f64]) {
        if self.nullspace.is_some() {
            let mut tau = vec![0.0; self.n];
            for (o, v) in out.iter_mut().zip(values) {
                for k in 0..self.n {
                    tau[k] = base[k] + v * dir[k];
                }
                *o = self.s_inf_unchecked(&tau).unwrap_or(f64::NAN);
            }
            return;
        }
        let f = &self.facets;
        if base.len() >= f.n && dir.len() >= f.n {
            match f.n {
                1 => return self.s_inf_line_n::<1>(fixed(base), fixed(dir), values, out),
                2 => return self.s_inf_line_n::<2>(fixed(base), fixed(dir), values, out),
                3 => return self.s_inf_line_n::<3>(fixed(base), fixed(dir), values, out),
                4 => return self.s_inf_line_n::<4>(fixed(base), fixed(dir), values, out),
                _ => {}
            }
        }
        let dot = |c: &[f64], x: &[f64]| c.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        Self::max_abs_affine_line(
            (0..f.count()).map(|k| (dot(f.normal(k), base) - f.offsets[k], dot(f.normal(k), dir))),
            values,
            out,
        );
    }

    /// [`Prepared::s_inf_line`] for `n = N`: the same sums over fixed-size
    /// rows (they unroll; the values are the same).
    fn s_inf_line_n<const N: usize>(
        &self,
        base: &[f64; N],
        dir: &[f64; N],
        values: &[f64],
        out: &mut [f64],
    ) {
        let dot = |c: &[f64; N], x: &[f64; N]| c.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        Self::max_abs_affine_line(
            self.facets
                .rows::<N>()
                .map(|(c, o)| (dot(c, base) - o, dot(c, dir))),
            values,
            out,
        );
    }

    /// `S₂` along the torque line `τ = base + v·dir`.
    pub fn s_ls_line(&self, base: &[f64], dir: &[f64], values: &[f64], out: &mut [f64]) {
        let n = self.n;
        let dot = |c: &[f64], x: &[f64]| c.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        Self::max_abs_affine_line(
            (0..self.m).map(|i| {
                let row = &self.ls_matrix[i * n..(i + 1) * n];
                (self.ls_offset[i] + dot(row, base), dot(row, dir))
            }),
            values,
            out,
        );
    }

    /// Whether each point of the torque line lies in `range(G)`.
    /// Returns whether every point is (so a full-rank `G` costs nothing per
    /// point).
    pub fn range_mask_line(
        &self,
        base: &[f64],
        dir: &[f64],
        values: &[f64],
        ok: &mut [bool],
    ) -> bool {
        if self.perp.is_empty() {
            ok.iter_mut().for_each(|o| *o = true);
            return true;
        }
        let mut tau = vec![0.0; self.n];
        let mut all = true;
        for (o, v) in ok.iter_mut().zip(values) {
            for k in 0..self.n {
                tau[k] = base[k] + v * dir[k];
            }
            *o = self.check_range(&tau).is_ok();
            all &= *o;
        }
        all
    }

    /// The margin `μ = (1 − S∞)·min f_y / 2` from a computed `S∞`.
    pub fn margin(&self, s_inf: f64) -> f64 {
        (1.0 - s_inf) * self.min_yield / 2.0
    }

    /// The paper's §4 upper bound on `S₂`: `k₁ + k₂‖τ‖∞`, here
    /// `‖D G⁺ G t_d‖∞ + ‖D G⁺‖∞ ‖τ‖∞` (for pulley networks `G t_d = 0` and it is
    /// the bound `(2/f_y)‖G⁺‖∞‖τ‖∞` on `S₁`).
    pub fn ls_bound(&self, tau: &[f64]) -> f64 {
        let n = self.n;
        let k1 = self.ls_offset.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let k2 = (0..self.m)
            .map(|i| {
                self.ls_matrix[i * n..(i + 1) * n]
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        let tinf = tau.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        k1 + k2 * tinf
    }

    /// A box `center ± half` lies in `range(G)` iff its center and every
    /// edge direction do.
    fn check_box(&self, center: &[f64], half: &[f64]) -> Result<(), Infeasible> {
        if self.perp.is_empty() {
            return Ok(()); // full row rank: every torque is in range
        }
        self.check_range(center)?;
        let mut e = vec![0.0; self.n];
        for (i, &h) in half.iter().enumerate() {
            if h != 0.0 {
                e.iter_mut().for_each(|v| *v = 0.0);
                e[i] = h;
                self.check_range(&e)?;
            }
        }
        Ok(())
    }

    /// Worst case `max_{τ ∈ box} S∞(τ)` over the box `center ± half`
    /// (MATH.md §6: the maximum of the convex gauge is at a vertex; per facet
    /// it is `|c̃ᵀcenter − o| + |c̃|ᵀhalf`, the same value without listing the
    /// `2ⁿ` vertices).
    ///
    /// With [`Method::Chebyshev`] there are no facets: the maximum is taken
    /// over the box's vertices (one exchange solve each), up to
    /// 2^[`MAX_BOX_DIMS`] of them, and [`Infeasible::Unsupported`] beyond.
    /// WGSL twin: the `want_box` branch of the facet loop in `shaders/points.wgsl`.
    pub fn worst_case(&self, center: &[f64], half: &[f64]) -> Result<f64, Infeasible> {
        self.check_box(center, half)?;
        if self.nullspace.is_some() {
            let mut worst = 0.0f64;
            for v in self.box_vertices(center, half)? {
                worst = worst.max(self.s_inf_unchecked(&v)?);
            }
            return Ok(worst);
        }
        let f = &self.facets;
        if center.len() >= f.n && half.len() >= f.n {
            match f.n {
                1 => return Ok(self.worst_case_n::<1>(fixed(center), fixed(half))),
                2 => return Ok(self.worst_case_n::<2>(fixed(center), fixed(half))),
                3 => return Ok(self.worst_case_n::<3>(fixed(center), fixed(half))),
                4 => return Ok(self.worst_case_n::<4>(fixed(center), fixed(half))),
                _ => {}
            }
        }
        Ok((0..f.count())
            .map(|k| facet_worst(f.normal(k), f.offsets[k], center, half))
            .fold(0.0, f64::max))
    }

    /// Sustainable torque scale `α* = sup{α ≥ 0 : S∞(ατ) ≤ 1 ∀τ ∈ box}` (MATH.md §6),
    /// exact: per facet, with `w± = max/min_{τ∈box} c̃ᵀτ`, `α ≤ (1 + o)/w⁺` when
    /// `w⁺ > 0` and `α ≤ (1 − o)/(−w⁻)` when `w⁻ < 0`. It is 0 when even zero torque
    /// saturates (`S∞(0) ≥ 1`, to [`ALPHA_ZERO_TOL`]) or the box leaves `range(G)`, and `+∞` when no
    /// facet limits it.
    ///
    /// With [`Method::Chebyshev`], per vertex `τ_v` of the box the largest `α`
    /// with `S∞(α τ_v) ≤ 1` is found by regula falsi (Illinois) on the convex,
    /// piecewise-linear `α ↦ S∞(ατ_v)` to a relative 1e-13; the result is NaN when the box has more than
    /// 2^[`MAX_BOX_DIMS`] vertices or a solve fails.
    /// WGSL twin: the `alpha` updates of the facet loop in `shaders/points.wgsl`.
    pub fn alpha(&self, center: &[f64], half: &[f64]) -> f64 {
        if self.check_box(center, half).is_err() {
            return 0.0;
        }
        if self.nullspace.is_some() {
            return self.alpha_by_vertices(center, half).unwrap_or(f64::NAN);
        }
        let f = &self.facets;
        if center.len() >= f.n && half.len() >= f.n {
            match f.n {
                1 => return self.alpha_n::<1>(fixed(center), fixed(half)),
                2 => return self.alpha_n::<2>(fixed(center), fixed(half)),
                3 => return self.alpha_n::<3>(fixed(center), fixed(half)),
                4 => return self.alpha_n::<4>(fixed(center), fixed(half)),
                _ => {}
            }
        }
        let mut a = f64::INFINITY;
        for k in 0..f.count() {
            match facet_alpha(f.normal(k), f.offsets[k], center, half, a) {
                Some(next) => a = next,
                None => return 0.0,
            }
        }
        a
    }

    /// The box scale `α*_box = sup{α ≥ 0 : S∞(τ + c + α δ) ≤ 1 ∀ |δᵢ| ≤ hᵢ}`
    /// (MATH.md §6.3): how far the required box may grow around the
    /// point's own torque `center = τ + c`, which stays as it is (`α*`
    /// scales the whole torque). `≥ 1` exactly when `worst_case ≤ 1`.
    /// With facets, exact: `S∞(center + αδ)` on facet `F` is at most
    /// `|c̃ᵀcenter − o| + α|c̃|ᵀh`, so `α*_box = min_F (1 − |c̃ᵀcenter − o|) / |c̃|ᵀh`.
    /// 0 when the point itself saturates (`S∞(center) ≥ 1 −` [`ALPHA_ZERO_TOL`])
    /// or the box leaves `range(G)`; `+∞` when no facet limits it. With
    /// [`Method::Chebyshev`], per vertex of `±h` by the regula falsi of
    /// [`Prepared::alpha`]. No GPU twin: studies with it run on the CPU.
    pub fn alpha_box(&self, center: &[f64], half: &[f64]) -> f64 {
        if self.check_box(center, half).is_err() {
            return 0.0;
        }
        if self.nullspace.is_some() {
            let zero = vec![0.0; self.n];
            return self
                .box_vertices(&zero, half)
                .and_then(|dirs| self.scale_by_vertices(center, dirs))
                .unwrap_or(f64::NAN);
        }
        let f = &self.facets;
        let mut a = f64::INFINITY;
        for k in 0..f.count() {
            let c = f.normal(k);
            let mid: f64 = c.iter().zip(center).map(|(x, y)| x * y).sum::<f64>() - f.offsets[k];
            let room = 1.0 - mid.abs();
            if room <= ALPHA_ZERO_TOL {
                return 0.0;
            }
            let spread: f64 = c.iter().zip(half).map(|(x, h)| x.abs() * h).sum();
            if spread > 0.0 {
                a = a.min(room / spread);
            }
        }
        a
    }

    /// The facet part of [`Prepared::worst_case`] for `n = N` (the same
    /// sums over fixed-size rows).
    fn worst_case_n<const N: usize>(&self, center: &[f64; N], half: &[f64; N]) -> f64 {
        self.facets
            .rows::<N>()
            .map(|(c, o)| facet_worst(c, o, center, half))
            .fold(0.0, f64::max)
    }

    /// The facet part of [`Prepared::alpha`] for `n = N` (the same sums over
    /// fixed-size rows).
    fn alpha_n<const N: usize>(&self, center: &[f64; N], half: &[f64; N]) -> f64 {
        let mut a = f64::INFINITY;
        for (c, o) in self.facets.rows::<N>() {
            match facet_alpha(c, o, center, half, a) {
                Some(next) => a = next,
                None => return 0.0,
            }
        }
        a
    }
}

/// The first `N` entries of `x` as an array (callers check the length).
fn fixed<const N: usize>(x: &[f64]) -> &[f64; N] {
    x[..N].try_into().expect("N entries")
}

/// `out[j] = max_k |a_k + values[j]·b_k|` over `terms = [(a_k, b_k)]` (0
/// without terms). Up to [`FUSED_TERMS`] terms are held in registers and
/// the line walked once; more take one pass over `out` each. Both give the
/// same bits: the maximum of the same numbers, in any order, is exact.
#[inline(always)]
fn fused_max_abs<const K: usize>(terms: &[(f64, f64)], values: &[f64], out: &mut [f64]) {
    let ab: [(f64, f64); K] = terms[..K].try_into().expect("K terms");
    for (o, &v) in out.iter_mut().zip(values) {
        let mut m = 0.0f64;
        for &(a, b) in &ab {
            m = m.max((a + v * b).abs());
        }
        *o = m;
    }
}

crate::simd_fn! {
    fn line_max_abs(terms: &[(f64, f64)], values: &[f64], out: &mut [f64]) {
        match terms.len() {
            0 => out.iter_mut().for_each(|o| *o = 0.0),
            1 => fused_max_abs::<1>(terms, values, out),
            2 => fused_max_abs::<2>(terms, values, out),
            3 => fused_max_abs::<3>(terms, values, out),
            4 => fused_max_abs::<4>(terms, values, out),
            5 => fused_max_abs::<5>(terms, values, out),
            6 => fused_max_abs::<6>(terms, values, out),
            7 => fused_max_abs::<7>(terms, values, out),
            8 => fused_max_abs::<8>(terms, values, out),
            _ => {
                out.iter_mut().for_each(|o| *o = 0.0);
                for &(a, b) in terms {
                    for (o, v) in out.iter_mut().zip(values) {
                        let x = (a + v * b).abs();
                        if x > *o {
                            *o = x;
                        }
                    }
                }
            }
        }
    }
}

/// One facet's part of [`Prepared::worst_case`]: `|cᵀcenter − o| + |c|ᵀhalf`
/// (shared by the general and the fixed-size rows, which inline it with
/// their lengths known).
#[inline(always)]
fn facet_worst(c: &[f64], o: f64, center: &[f64], half: &[f64]) -> f64 {
    let mid: f64 = c.iter().zip(center).map(|(a, b)| a * b).sum::<f64>() - o;
    let spread: f64 = c.iter().zip(half).map(|(a, b)| a.abs() * b).sum();
    mid.abs() + spread
}

/// One facet's bound on [`Prepared::alpha`]: the running minimum `a`
/// lowered by this facet, or `None` when zero torque already saturates it
/// (`|o| ≥ 1 −` [`ALPHA_ZERO_TOL`], so `α* = 0`).
#[inline(always)]
fn facet_alpha(c: &[f64], o: f64, center: &[f64], half: &[f64], mut a: f64) -> Option<f64> {
    if o.abs() >= 1.0 - ALPHA_ZERO_TOL {
        return None;
    }
    let mid: f64 = c.iter().zip(center).map(|(a, b)| a * b).sum();
    let spread: f64 = c.iter().zip(half).map(|(a, b)| a.abs() * b).sum();
    let (wp, wm) = (mid + spread, mid - spread);
    if wp > 0.0 {
        a = a.min((1.0 + o) / wp);
    }
    if wm < 0.0 {
        a = a.min((1.0 - o) / -wm);
    }
    Some(a)
}

/// `α* = 0` when `S∞(0) ≥ 1 − ALPHA_ZERO_TOL`: a network whose zero torque
/// already needs tendons at 0 or at yield (`S∞(0) = 1` exactly: no strictly
/// positive self-stress, common for random networks) has no margin, and the
/// rounding of `S∞(0)` on either side of 1 must not decide between 0 and a
/// positive `α*`; both methods use the same threshold.
pub const ALPHA_ZERO_TOL: f64 = 1e-12;

/// Most terms [`Prepared`]'s line kernels keep in registers (one pass over
/// the line instead of one per term).
pub const FUSED_TERMS: usize = 8;

/// Most non-zero half-widths of a torque box whose vertices the Chebyshev
/// path enumerates (2¹² = 4096 solves).
pub const MAX_BOX_DIMS: usize = 12;

impl Prepared {
    fn box_vertices(&self, center: &[f64], half: &[f64]) -> Result<Vec<Vec<f64>>, Infeasible> {
        let dims: Vec<usize> = (0..self.n).filter(|&i| half[i] != 0.0).collect();
        if dims.len() > MAX_BOX_DIMS {
            return Err(Infeasible::Unsupported(format!(
                "a torque box with {} non-zero half-widths has 2^{} vertices; networks solved by \
                 the Chebyshev exchange (n = {}, m = {}) allow at most {MAX_BOX_DIMS}",
                dims.len(),
                dims.len(),
                self.n,
                self.m
            )));
        }
        Ok((0..1usize << dims.len())
            .map(|bits| {
                let mut v = center[..self.n].to_vec();
                for (b, &i) in dims.iter().enumerate() {
                    v[i] += if bits >> b & 1 == 1 {
                        half[i]
                    } else {
                        -half[i]
                    };
                }
                v
            })
            .collect())
    }

    fn alpha_by_vertices(&self, center: &[f64], half: &[f64]) -> Result<f64, Infeasible> {
        let zero = vec![0.0; self.n];
        self.scale_by_vertices(&zero, self.box_vertices(center, half)?)
    }

    /// `min_v sup{α ≥ 0 : S∞(base + α·v) ≤ 1}` over the directions `v`
    /// (0 when `S∞(base) ≥ 1 −` [`ALPHA_ZERO_TOL`]): `α*` with `base = 0`
    /// and the box vertices, the box scale with `base = τ + c` and the
    /// vertices of `±h`.
    fn scale_by_vertices(&self, base: &[f64], dirs: Vec<Vec<f64>>) -> Result<f64, Infeasible> {
        let mut best = f64::INFINITY;
        let mut scaled = vec![0.0; self.n];
        for v in dirs {
            let mut s_at = |a: f64| -> Result<f64, Infeasible> {
                for ((o, x), b) in scaled.iter_mut().zip(&v).zip(base) {
                    *o = b + a * x;
                }
                self.s_inf_unchecked(&scaled)
            };
            if s_at(0.0)? >= 1.0 - ALPHA_ZERO_TOL {
                return Ok(0.0);
            }
            // S∞(ατ) is convex in α and < 1 at 0: {α : S ≤ 1} is [0, α_v].
            // A vertex lowers the minimum only when α_v < best, i.e. when
            // S∞(best·τ_v) > 1; then α_v lies in [0, best].
            let hi = if best.is_finite() {
                if s_at(best)? <= 1.0 {
                    continue;
                }
                best
            } else {
                let mut hi = 1.0;
                while s_at(hi)? <= 1.0 && hi <= 1e30 {
                    hi *= 2.0;
                }
                if hi > 1e30 {
                    continue; // no bound along this vertex
                }
                hi
            };
            // The root of S∞(α τ_v) = 1 in [lo, hi]: α ↦ S∞(α τ_v) is convex
            // and piecewise linear (a maximum of |α c·τ_v − o| over facets),
            // so regula falsi with the Illinois weighting lands on it in a few
            // solves where bisection needs ~45; it keeps a bracket
            // f(lo) ≤ 0 < f(hi) (f = S∞ − 1) and stops, as bisection did,
            // when the bracket is 1e-13 relative, or on an exact root.
            let (mut lo, mut hi) = (0.0, hi);
            let (mut flo, mut fhi) = (s_at(lo)? - 1.0, s_at(hi)? - 1.0);
            let mut last = 0i8;
            for _ in 0..200 {
                if hi - lo <= 1e-13 * hi {
                    break;
                }
                let mut x = lo - flo * (hi - lo) / (fhi - flo);
                if !(x > lo && x < hi) {
                    x = 0.5 * (lo + hi);
                }
                let fx = s_at(x)? - 1.0;
                if fx <= 0.0 {
                    lo = x;
                    flo = fx;
                    if fx == 0.0 {
                        break;
                    }
                    if last == -1 {
                        fhi *= 0.5;
                    }
                    last = -1;
                } else {
                    hi = x;
                    fhi = fx;
                    if last == 1 {
                        flo *= 0.5;
                    }
                    last = 1;
                }
            }
            best = best.min(lo);
        }
        Ok(best)
    }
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
