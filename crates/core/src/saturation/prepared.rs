//! [`Prepared`]: one configuration's `G` made ready for many torques —
//! construction by facets or the exchange, the range test, `S∞`, `S₂`
//! and their line kernels (MATH.md §2–§5). The torque-box metrics are in
//! [`super::boxes`].

use super::*;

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
    pub(super) fn s_inf_unchecked(&self, tau: &[f64]) -> Result<f64, Infeasible> {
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
}

/// The first `N` entries of `x` as an array (callers check the length).
pub(super) fn fixed<const N: usize>(x: &[f64]) -> &[f64; N] {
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

/// Most terms [`Prepared`]'s line kernels keep in registers (one pass over
/// the line instead of one per term).
pub const FUSED_TERMS: usize = 8;
