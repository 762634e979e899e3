//! `S∞` for large `n` and small `k`: the discrete Chebyshev exchange method
//! on the nullspace form of the LP (MATH.md §5).
//!
//! With `A = D G⊥` (m × k, full column rank: `G⊥` is orthonormal and `D` a
//! positive diagonal) and `w = D G⁺ τ − e`,
//!
//! ```text
//! S∞ = min_λ ‖A λ + w‖∞ = max { wᵀu : Aᵀu = 0, ‖u‖₁ ≤ 1 }.
//! ```
//!
//! The dual on the right, written with `u = u⁺ − u⁻` as a standard-form LP in
//! `v = (u⁺, u⁻) ≥ 0`, has `k + 1` equality rows (`Aᵀ(u⁺ − u⁻) = 0`,
//! `eᵀv = 1`) and `2m` columns `(s·a_i, 1)` with costs `s·w_i`, `s = ±1`. A
//! basis is a **reference**: `k + 1` rows `i` of `A` with signs `s_i`. Its
//! simplex multipliers `(ℓ, z)` solve the levelled equations
//! `s_i (w_i − a_iᵀℓ) = z` on the reference, i.e. `λ = −ℓ` makes the residual
//! `±z` on those rows, and the reduced cost of column `(i, s)` is
//! `s (w_i − a_iᵀℓ) − z`: a row whose residual exceeds the level `z` enters,
//! one reference row leaves by the ratio test, and `z` never decreases. This
//! is Stiefel's exchange method, the primal simplex on the dual (a dual
//! simplex on the primal `min z`). At the optimum every `|(Aλ + w)_i| ≤ z`.
//!
//! The state is fixed-size: the `k + 1` reference indices and signs; each step
//! refactors the `(k+1) × (k+1)` basis from scratch (partial-pivoting LU), so
//! rounding does not accumulate. Dantzig's rule picks the entering row; after
//! [`DEGENERATE_SWITCH`] steps in a row without progress the method switches
//! to Bland's rule, which cannot cycle. There is no recursion.
//!
//! The start is a feasible basis built directly: `k` rows of `A` that are
//! linearly independent (greedy, by Gram–Schmidt on the rows) plus the row of
//! largest `|w_i|`; the unique `u` with `A_Rᵀu = 0` on those `k + 1` rows,
//! scaled to `‖u‖₁ = 1`, gives the signs and a basic feasible `v = |u|`.

use nalgebra::{DMatrix, DVector};

/// Consecutive non-improving steps after which Bland's rule takes over.
pub const DEGENERATE_SWITCH: usize = 50;
/// A reduced cost must exceed `OPT_RTOL · (1 + ‖w‖∞)` for its row to enter.
pub const OPT_RTOL: f64 = 1e-13;
/// Rows of a Gram–Schmidt residual below `INDEP_RTOL · ‖a_i‖` count as dependent.
const INDEP_RTOL: f64 = 1e-10;

/// The optimum of `min_λ ‖A λ + w‖∞`.
#[derive(Clone, Debug, PartialEq)]
pub struct Minimax {
    /// `max_i |(A λ + w)_i|` at the returned `λ`.
    pub value: f64,
    pub lambda: Vec<f64>,
    /// Simplex steps taken.
    pub iterations: usize,
}

/// Why the exchange stopped without an optimum.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExchangeError {
    #[error("Chebyshev exchange: A ({m} × {k}) does not have full column rank")]
    RankDeficient { m: usize, k: usize },
    #[error("Chebyshev exchange: the reference became singular (step {step})")]
    SingularBasis { step: usize },
    #[error("Chebyshev exchange: no optimum after {0} steps")]
    IterationLimit(usize),
    #[error("Chebyshev exchange: non-finite input")]
    NonFinite,
}

/// The partial-pivoting LU factors of a dense row-major `k × k` matrix
/// (or of its transpose), for solving several right-hand sides: each
/// [`Lu::solve`] does the operations, in the order, that eliminating
/// the right-hand side alongside the matrix would (the same bits). One
/// `Lu` is factored again and again ([`Lu::factor`]) without allocating.
struct Lu {
    /// The upper factor above the diagonal and on it; the multipliers below.
    m: Vec<f64>,
    /// The row swapped with row `col` at step `col`.
    piv: Vec<usize>,
    k: usize,
}

impl Lu {
    fn with_size(k: usize) -> Lu {
        Lu {
            m: vec![0.0; k * k],
            piv: vec![0; k],
            k,
        }
    }

    /// Factors `a` (`aᵀ` when `transpose`); false when a pivot is not above
    /// `tiny` (singular).
    fn factor(&mut self, a: &[f64], transpose: bool, tiny: f64) -> bool {
        let k = self.k;
        let (m, piv) = (&mut self.m[..], &mut self.piv[..]);
        if transpose {
            for idx in 0..k * k {
                m[idx] = a[(idx % k) * k + idx / k];
            }
        } else {
            m.copy_from_slice(&a[..k * k]);
        }
        for col in 0..k {
            let mut p = col;
            for r in col + 1..k {
                if m[r * k + col].abs() > m[p * k + col].abs() {
                    p = r;
                }
            }
            if !(m[p * k + col].abs() > tiny) {
                return false;
            }
            piv[col] = p;
            if p != col {
                for c in 0..k {
                    m.swap(col * k + c, p * k + c);
                }
            }
            let d = m[col * k + col];
            for r in col + 1..k {
                let f = m[r * k + col] / d;
                if f != 0.0 {
                    for c in col + 1..k {
                        m[r * k + c] -= f * m[col * k + c];
                    }
                }
                m[r * k + col] = f;
            }
        }
        true
    }

    /// Solves in place: `b` becomes `x`.
    fn solve(&self, b: &mut [f64]) {
        let (k, m, piv) = (self.k, &self.m[..], &self.piv[..]);
        // Every row swap first: the multipliers below the diagonal moved
        // with their rows at each later swap (as LAPACK's getrs); each entry
        // then meets the same operations as in the interleaved elimination.
        for (col, &p) in piv.iter().enumerate() {
            if p != col {
                b.swap(col, p);
            }
        }
        for col in 0..k {
            for r in col + 1..k {
                let f = m[r * k + col];
                if f != 0.0 {
                    b[r] -= f * b[col];
                }
            }
        }
        for col in (0..k).rev() {
            let mut s = b[col];
            for c in col + 1..k {
                s -= m[col * k + c] * b[c];
            }
            b[col] = s / m[col * k + col];
        }
    }
}

/// Solves `a x = b` in place for a dense row-major `k × k` matrix (partial
/// pivoting). `transpose` solves `aᵀ x = b`. Returns false when singular
/// (a pivot below `tiny`).
fn lu_solve(a: &[f64], k: usize, b: &mut [f64], transpose: bool, tiny: f64) -> bool {
    let mut lu = Lu::with_size(k);
    let ok = lu.factor(a, transpose, tiny);
    if ok {
        lu.solve(b);
    }
    ok
}

/// `k` linearly independent rows of `a` (m × k), greedily by largest
/// Gram–Schmidt residual; `None` when `a` has rank `< k` or an entry that
/// is not finite (which [`minimax`] reports first, as non-finite input).
fn independent_rows(a: &DMatrix<f64>) -> Option<Vec<usize>> {
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (m, k) = a.shape();
    let mut basis: Vec<DVector<f64>> = Vec::with_capacity(k);
    let mut chosen = Vec::with_capacity(k);
    let mut resid: Vec<DVector<f64>> = (0..m).map(|i| a.row(i).transpose()).collect();
    let norms: Vec<f64> = resid.iter().map(|r| r.norm()).collect();
    for _ in 0..k {
        let best = (0..m)
            .filter(|i| !chosen.contains(i))
            .max_by(|&i, &j| resid[i].norm().total_cmp(&resid[j].norm()))?;
        let nb = resid[best].norm();
        if !(nb > INDEP_RTOL * norms[best]) || nb == 0.0 {
            return None;
        }
        let e = &resid[best] / nb;
        for r in resid.iter_mut() {
            let d = r.dot(&e);
            r.axpy(-d, &e, 1.0);
        }
        basis.push(e);
        chosen.push(best);
    }
    Some(chosen)
}

/// `min_λ ‖a λ + w‖∞` for `a` (m × k) of full column rank, by the exchange
/// method of the module docs.
///
/// One function on purpose (about 160 lines): the iteration — levelled
/// solve on the reference, the most violated row, the ratio test, the
/// exchange, the anti-cycling switch — shares its state (reference,
/// signs, factorisation) on every line, and reads top to bottom in the
/// order of MATH.md §5.2; split, each part would take and return all of it.
pub fn minimax(a: &DMatrix<f64>, w: &DVector<f64>) -> Result<Minimax, ExchangeError> {
    minimax_from(a, w, independent_rows(a).as_deref())
}

/// [`minimax`] with the start's `k` independent rows of `a` given
/// ([`independent_rows`]): they depend on
/// `a` alone, so one configuration's many torques share them
/// ([`NullspaceForm::solve`]); the same steps and numbers as [`minimax`].
fn minimax_from(
    a: &DMatrix<f64>,
    w: &DVector<f64>,
    rows: Option<&[usize]>,
) -> Result<Minimax, ExchangeError> {
    let (m, k) = a.shape();
    assert_eq!(w.len(), m, "w has {} entries, A has {m} rows", w.len());
    if !a.iter().chain(w.iter()).all(|v| v.is_finite()) {
        return Err(ExchangeError::NonFinite);
    }
    let achieved = |lam: &[f64]| -> f64 {
        (0..m)
            .map(|i| (w[i] + (0..k).map(|j| a[(i, j)] * lam[j]).sum::<f64>()).abs())
            .fold(0.0, f64::max)
    };
    if k == 0 {
        return Ok(Minimax {
            value: w.amax(),
            lambda: vec![],
            iterations: 0,
        });
    }
    let rows = rows.ok_or(ExchangeError::RankDeficient { m, k })?;
    if m == k {
        // A is invertible: the residual can be made zero.
        let flat: Vec<f64> = (0..k * k).map(|idx| a[(rows[idx / k], idx % k)]).collect();
        let mut lam: Vec<f64> = rows.iter().map(|&i| -w[i]).collect();
        if !lu_solve(&flat, k, &mut lam, false, 0.0) {
            return Err(ExchangeError::SingularBasis { step: 0 });
        }
        return Ok(Minimax {
            value: achieved(&lam),
            lambda: lam,
            iterations: 0,
        });
    }
    let kk = k + 1;
    let wmax = w.amax();
    let opt_tol = OPT_RTOL * (1.0 + wmax);
    let amax = a.amax().max(1e-300);
    let tiny = 1e-14 * amax;

    // Initial reference: the independent rows plus the row of largest |w_i|.
    let extra = (0..m)
        .filter(|i| !rows.contains(i))
        .max_by(|&i, &j| w[i].abs().total_cmp(&w[j].abs()))
        .expect("m > k");
    // u on `rows` solves A_Sᵀ u_S = −a_extra, u_extra = 1.
    let flat: Vec<f64> = (0..k * k).map(|idx| a[(rows[idx / k], idx % k)]).collect();
    let mut us: Vec<f64> = (0..k).map(|j| -a[(extra, j)]).collect();
    if !lu_solve(&flat, k, &mut us, true, 0.0) {
        return Err(ExchangeError::SingularBasis { step: 0 });
    }
    // Basis: (row, sign) per reference slot.
    let mut basis: Vec<(usize, f64)> = rows
        .iter()
        .zip(&us)
        .map(|(&i, &u)| (i, if u < 0.0 { -1.0 } else { 1.0 }))
        .collect();
    basis.push((extra, 1.0));

    let mut bmat = vec![0.0; kk * kk];
    let mut v = vec![0.0; kk];
    let mut y = vec![0.0; kk];
    let mut d = vec![0.0; kk];
    let mut resid = vec![0.0; m];
    // B's factors and Bᵀ's, refactored each step.
    let (mut lu, mut lut) = (Lu::with_size(kk), Lu::with_size(kk));
    // A column-major: a_ij = a_cols[j·m + i] (what `a[(i, j)]` reads).
    let a_cols = a.as_slice();
    let mut stalled = 0usize;
    let mut last_z = f64::NEG_INFINITY;
    let limit = 100 * (m + k) + 1000;
    for step in 0..limit {
        // B: column c = (s a_i, 1), row-major.
        for (c, &(i, s)) in basis.iter().enumerate() {
            for r in 0..k {
                bmat[r * kk + c] = s * a[(i, r)];
            }
            bmat[k * kk + c] = 1.0;
        }
        v.iter_mut().for_each(|x| *x = 0.0);
        v[k] = 1.0;
        // B's factors serve v here and d below (B does not change between).
        if !lu.factor(&bmat, false, tiny) {
            return Err(ExchangeError::SingularBasis { step });
        }
        lu.solve(&mut v);
        for (c, &(i, s)) in basis.iter().enumerate() {
            y[c] = s * w[i];
        }
        if !lut.factor(&bmat, true, tiny) {
            return Err(ExchangeError::SingularBasis { step });
        }
        lut.solve(&mut y);
        let z = y[k];
        // Residuals w_i − a_iᵀℓ, with λ = −ℓ.
        for (i, r) in resid.iter_mut().enumerate() {
            *r = w[i] - (0..k).map(|j| a_cols[j * m + i] * y[j]).sum::<f64>();
        }
        let bland = stalled >= DEGENERATE_SWITCH;
        // Entering column (i, s): reduced cost s·resid_i − z > tol.
        let mut enter: Option<(usize, f64, f64)> = None;
        'scan: for (i, &r) in resid.iter().enumerate() {
            for s in [1.0, -1.0] {
                let rc = s * r - z;
                if rc > opt_tol && !basis.contains(&(i, s)) {
                    if bland {
                        enter = Some((i, s, rc));
                        break 'scan;
                    }
                    if enter.is_none_or(|(_, _, best)| rc > best) {
                        enter = Some((i, s, rc));
                    }
                }
            }
        }
        let Some((ei, es, _)) = enter else {
            let lambda: Vec<f64> = y[..k].iter().map(|v| -v).collect();
            return Ok(Minimax {
                value: achieved(&lambda),
                lambda,
                iterations: step,
            });
        };
        // Direction d = B⁻¹ (s a_i, 1).
        for r in 0..k {
            d[r] = es * a[(ei, r)];
        }
        d[k] = 1.0;
        lu.solve(&mut d);
        let dmax = d.iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
        let piv_tol = 1e-11 * dmax;
        // Ratio test: min v_c / d_c over d_c > 0 (some d_c > 0: Σ d_c = 1).
        let mut leave: Option<(usize, f64)> = None;
        for c in 0..kk {
            if d[c] > piv_tol {
                let ratio = v[c].max(0.0) / d[c];
                let better = match leave {
                    None => true,
                    Some((lc, lr)) => {
                        let tie = (ratio - lr).abs() <= 1e-12 * (1.0 + lr);
                        if tie {
                            if bland {
                                basis[c] < basis[lc]
                            } else {
                                d[c] > d[lc]
                            }
                        } else {
                            ratio < lr
                        }
                    }
                };
                if better {
                    leave = Some((c, ratio));
                }
            }
        }
        let Some((lc, _)) = leave else {
            return Err(ExchangeError::SingularBasis { step });
        };
        basis[lc] = (ei, es);
        if z > last_z + opt_tol {
            stalled = 0;
            last_z = z;
        } else {
            stalled += 1;
        }
    }
    Err(ExchangeError::IterationLimit(limit))
}

/// One configuration's nullspace form, ready for many torques:
/// `S∞(τ) = min_λ ‖A λ + W τ − e‖∞` with `A = D G⊥`, `W = D G⁺`.
#[derive(Clone, Debug)]
pub struct NullspaceForm {
    pub n: usize,
    pub m: usize,
    /// `A = D G⊥` (m × k).
    pub a: DMatrix<f64>,
    /// `W = D G⁺` (m × n).
    pub dpinv: DMatrix<f64>,
    /// `G⁺` (m × n) and `G⊥` (m × k), to recover the tensions.
    pub pinv: DMatrix<f64>,
    pub null: DMatrix<f64>,
    pub fy: Vec<f64>,
    /// `b = G f_min` of force ranges `[f_min, f_max]` (`fy` then holds
    /// `f_max − f_min`): the form solves at `τ − b` (MATH.md §1.1); empty
    /// for ranges `[0, f_y]`.
    pub shift: Vec<f64>,
    /// The exchange's start rows of `a` ([`independent_rows`]), found once
    /// per configuration.
    rows: Option<Vec<usize>>,
}

impl NullspaceForm {
    pub fn new(dec: &super::Decomposition, fy: &[f64]) -> Self {
        let (m, n) = dec.pinv.shape();
        let k = dec.null.ncols();
        let a = DMatrix::from_fn(m, k, |i, j| 2.0 / fy[i] * dec.null[(i, j)]);
        let rows = independent_rows(&a);
        NullspaceForm {
            n,
            m,
            rows,
            a,
            dpinv: DMatrix::from_fn(m, n, |i, j| 2.0 / fy[i] * dec.pinv[(i, j)]),
            pinv: dec.pinv.clone(),
            null: dec.null.clone(),
            fy: fy.to_vec(),
            shift: Vec::new(),
        }
    }

    /// `w = D G⁺ (τ − b) − e` (`b` = [`NullspaceForm::shift`], 0 without one).
    pub fn w(&self, tau: &[f64]) -> DVector<f64> {
        let mut t = DVector::from_column_slice(tau);
        for (x, b) in t.iter_mut().zip(&self.shift) {
            *x -= b;
        }
        (&self.dpinv * t).add_scalar(-1.0)
    }

    /// `S∞(τ)` and `λ∞*`, for `τ` in `range(G)` (not checked here).
    pub fn solve(&self, tau: &[f64]) -> Result<Minimax, ExchangeError> {
        minimax_from(&self.a, &self.w(tau), self.rows.as_deref())
    }

    /// The same `S∞` as [`NullspaceForm::solve`] as a facet list in torque
    /// space (MATH.md §5.4): every vertex of the dual polytope
    /// `{u : Aᵀu = 0, ‖u‖₁ ≤ 1}` lives on `k + 1` rows `S` (a reference of
    /// §5.2), where `u_S` spans the kernel of `A_Sᵀ` (the generalized cross
    /// product of the `k` columns of `A_S`, `k × k` cofactors). With
    /// `w = Wτ − e`, `uᵀw = cᵀτ − o` for `c = W_Sᵀu_S / ‖u_S‖₁`,
    /// `o = Σ u_S / ‖u_S‖₁`, so `S∞(τ) = max_S |cᵀτ − o|` for `τ` in `range(G)`.
    /// A subset whose cofactors vanish (`‖u‖₁ ≤ FACET_RTOL · Π‖a_i‖ / min‖a_i‖`)
    /// is skipped: the vertex it would give is found on another subset.
    /// `C(m, k+1)` subsets of `k³`-sized work each, against the `r⁴` of the
    /// primal enumeration: what lets the GPU evaluate Plant 2 from a table.
    pub fn facets(&self) -> super::Facets {
        let (m, k) = self.a.shape();
        let n = self.n;
        let mut out = super::Facets {
            n,
            ..Default::default()
        };
        if m <= k {
            return out; // G = 0: every torque in range is 0, S∞ = 0
        }
        let norms: Vec<f64> = (0..m).map(|i| self.a.row(i).norm()).collect();
        let mut idx: Vec<usize> = (0..=k).collect();
        let mut minor = vec![0.0; k * k];
        let mut u = vec![0.0; k + 1];
        // column-major slices: a[(i, c)] = a[c·m + i], dpinv[(i, j)] = dpinv[j·m + i]
        let (a, dpinv) = (self.a.as_slice(), self.dpinv.as_slice());
        loop {
            for (p, up) in u.iter_mut().enumerate() {
                let mut r = 0;
                for (q, &i) in idx.iter().enumerate() {
                    if q == p {
                        continue;
                    }
                    for c in 0..k {
                        minor[r * k + c] = a[c * m + i];
                    }
                    r += 1;
                }
                let sign = if p % 2 == 0 { 1.0 } else { -1.0 };
                *up = sign * super::gauge::det(&mut minor, k);
            }
            let norm1: f64 = u.iter().map(|v| v.abs()).sum();
            let (prod, least) = idx.iter().fold((1.0, f64::INFINITY), |(p, l), &i| {
                (p * norms[i], l.min(norms[i]))
            });
            let scale = if k == 0 { 1.0 } else { prod / least };
            if norm1 > super::gauge::FACET_RTOL * scale && scale > 0.0 {
                for j in 0..n {
                    let c: f64 = idx
                        .iter()
                        .zip(&u)
                        .map(|(&i, up)| up * dpinv[j * m + i])
                        .sum();
                    out.normals.push(c / norm1);
                }
                let mut o = u.iter().sum::<f64>() / norm1;
                if !self.shift.is_empty() {
                    // |cᵀ(τ − b) − o| = |cᵀτ − (o + cᵀb)|
                    let c = &out.normals[out.normals.len() - n..];
                    o += c.iter().zip(&self.shift).map(|(x, y)| x * y).sum::<f64>();
                }
                out.offsets.push(o);
            }
            if !super::gauge::next_subset(&mut idx, m) {
                break;
            }
        }
        out
    }

    /// The tensions `t = G⁺τ + G⊥λ` (with a shift, of `τ − b`: the
    /// tensions above `f_min`).
    pub fn tensions(&self, tau: &[f64], lambda: &[f64]) -> Vec<f64> {
        let mut tv = DVector::from_column_slice(tau);
        for (x, b) in tv.iter_mut().zip(&self.shift) {
            *x -= b;
        }
        let t = &self.pinv * tv + &self.null * DVector::from_column_slice(lambda);
        t.iter().copied().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_free_parameter_by_hand() {
        // min_λ max(|λ − 1|, |λ + 3|, |2λ|): the optimum levels rows 0 and 1 → λ = −1, z = 2.
        let a = DMatrix::from_column_slice(3, 1, &[1.0, 1.0, 2.0]);
        let w = DVector::from_vec(vec![-1.0, 3.0, 0.0]);
        let r = minimax(&a, &w).unwrap();
        assert!((r.value - 2.0).abs() < 1e-14, "{r:?}");
        assert!((r.lambda[0] + 1.0).abs() < 1e-14);
    }

    #[test]
    fn square_and_empty() {
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 0.0, 1.0]);
        let w = DVector::from_vec(vec![1.0, -2.0]);
        let r = minimax(&a, &w).unwrap();
        assert!(r.value < 1e-14);
        let e = DMatrix::<f64>::zeros(3, 0);
        let r = minimax(&e, &DVector::from_vec(vec![0.5, -0.7, 0.1])).unwrap();
        assert_eq!(r.value, 0.7);
    }

    #[test]
    fn rejects_rank_deficient_and_non_finite() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 2.0, 4.0, -1.0, -2.0]);
        let w = DVector::from_vec(vec![0.0, 1.0, 2.0]);
        assert!(matches!(
            minimax(&a, &w),
            Err(ExchangeError::RankDeficient { .. })
        ));
        let a = DMatrix::from_row_slice(2, 1, &[1.0, f64::NAN]);
        let w = DVector::from_vec(vec![0.0, 1.0]);
        assert_eq!(minimax(&a, &w), Err(ExchangeError::NonFinite));
    }

    /// The dual facets give the exchange solver's value at every torque
    /// (random networks with k = 1..4 free directions, n up to 24).
    #[test]
    fn dual_facets_equal_the_exchange() {
        let mut rnd = crate::util::test_rng(23u64);
        for (n, m) in [(1, 2), (2, 5), (4, 8), (6, 9), (12, 15), (24, 27)] {
            for _ in 0..4 {
                let g = DMatrix::from_fn(n, m, |_, _| rnd());
                let fy: Vec<f64> = (0..m).map(|_| 50.0 + 50.0 * rnd().abs()).collect();
                let dec = crate::saturation::Decomposition::new(&g);
                let nf = NullspaceForm::new(&dec, &fy);
                let f = nf.facets();
                assert_eq!(
                    f.count(),
                    crate::saturation::binomial(m, m - n + 1) as usize
                );
                for _ in 0..20 {
                    let tau: Vec<f64> = (0..n).map(|_| 30.0 * rnd()).collect();
                    let exact = nf.solve(&tau).unwrap().value;
                    let by_facets = f.s_inf(&tau);
                    assert!(
                        (exact - by_facets).abs() < 1e-9 * (1.0 + exact),
                        "n {n} m {m}: {exact} vs {by_facets}"
                    );
                }
            }
        }
    }

    #[test]
    fn matches_brute_force_over_references() {
        // Independent check: the optimum of a Chebyshev problem in k = 2 is
        // levelled on some 3 rows; enumerate all 3-subsets and sign patterns.
        let mut rnd = crate::util::test_rng(11u64);
        for _ in 0..50 {
            let m = 7;
            let a = DMatrix::from_fn(m, 2, |_, _| rnd());
            let w = DVector::from_fn(m, |_, _| rnd());
            let r = minimax(&a, &w).unwrap();
            // max over dual vertices: u supported on 3 rows with Aᵀu = 0, ‖u‖₁ = 1.
            let mut best = 0.0f64;
            for i in 0..m {
                for j in i + 1..m {
                    for l in j + 1..m {
                        let ai = a.row(i);
                        let aj = a.row(j);
                        let al = a.row(l);
                        // u = cross product of the three rows' columns.
                        let u = [
                            aj[0] * al[1] - aj[1] * al[0],
                            al[0] * ai[1] - al[1] * ai[0],
                            ai[0] * aj[1] - ai[1] * aj[0],
                        ];
                        let norm: f64 = u.iter().map(|x| x.abs()).sum();
                        if norm > 1e-12 {
                            let val = (u[0] * w[i] + u[1] * w[j] + u[2] * w[l]).abs() / norm;
                            best = best.max(val);
                        }
                    }
                }
            }
            assert!((r.value - best).abs() < 1e-12, "{} vs {best}", r.value);
        }
    }
}
