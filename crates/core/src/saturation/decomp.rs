//! Rank, pseudo-inverse `G⁺`, orthonormal nullspace `G⊥` and the range test
//! (MATH.md §2), all from one SVD.
//!
//! **Tolerances** (stated once, used everywhere):
//! - rank: singular values `σᵢ > RANK_RTOL · σ_max` count; `σ_max = 0` is rank 0;
//! - range: `τ ∈ range(G)` when `‖τ − U_r U_rᵀ τ‖₂ ≤ RANGE_RTOL · (‖τ‖₂ + σ_max · f̄_y)`,
//!   with `f̄_y` the mean yield, so the test is relative to the torques the
//!   network can produce and to `τ` itself.

use nalgebra::{DMatrix, DVector};

/// Relative rank tolerance on singular values.
pub const RANK_RTOL: f64 = 1e-9;
/// Relative tolerance of the range test.
pub const RANGE_RTOL: f64 = 1e-9;

/// The SVD-derived pieces of `G` (n × m) the maths needs.
#[derive(Clone, Debug)]
/// WGSL twin: `lq` and `pinv_apply` in `shaders/geometry.wgsl` (Gram–Schmidt
/// in f32, rank test `encode::RANK_RTOL`, not this SVD's `RANK_RTOL`).
pub struct Decomposition {
    pub n: usize,
    pub m: usize,
    pub rank: usize,
    /// Largest singular value of `G`.
    pub sigma_max: f64,
    /// Singular values, descending.
    pub sigma: Vec<f64>,
    /// Orthonormal basis of `range(G)` (n × rank).
    pub range: DMatrix<f64>,
    /// `G⁺` (m × n).
    pub pinv: DMatrix<f64>,
    /// Orthonormal basis of `null(G)` (m × (m − rank)), the paper's `G⊥`.
    pub null: DMatrix<f64>,
}

impl Decomposition {
    pub fn new(g: &DMatrix<f64>) -> Self {
        Self::compute(g, true)
    }

    /// As [`Decomposition::new`] without the nullspace basis (`null` is left
    /// m × 0): the sweeps need only the range, `G⁺` and the rank.
    pub fn without_null(g: &DMatrix<f64>) -> Self {
        Self::compute(g, false)
    }

    fn compute(g: &DMatrix<f64>, with_null: bool) -> Self {
        let (n, m) = g.shape();
        // Jacobi rotates the columns of its argument pairwise, so it runs on
        // the side with fewer columns: G (m ≤ n) or Gᵀ (n < m, the usual
        // redundant network; n(n−1)/2 column pairs instead of m(m−1)/2).
        // Either way: G = Σ_j σ_j u_j v_jᵀ with u_j ∈ Rⁿ, v_j ∈ Rᵐ.
        let (sigma_all, u_all, v_all) = if n < m {
            let (w, vt) = jacobi_svd(&g.transpose()); // Gᵀ V' = W: Gᵀ = W V'ᵀ, G = V' Wᵀ
            let norms: Vec<f64> = (0..n).map(|j| w.column(j).norm()).collect();
            let vcols = DMatrix::from_fn(m, n, |a, j| {
                if norms[j] > 0.0 {
                    w[(a, j)] / norms[j]
                } else {
                    0.0
                }
            });
            (norms, vt, vcols)
        } else {
            let (w, v) = jacobi_svd(g); // G V = W: columns σ_j u_j
            let norms: Vec<f64> = (0..m).map(|j| w.column(j).norm()).collect();
            let ucols = DMatrix::from_fn(n, m, |a, j| {
                if norms[j] > 0.0 {
                    w[(a, j)] / norms[j]
                } else {
                    0.0
                }
            });
            (norms, ucols, v)
        };
        let count = sigma_all.len();
        let mut order: Vec<usize> = (0..count).collect();
        order.sort_by(|&a, &b| sigma_all[b].total_cmp(&sigma_all[a]));
        let sigma: Vec<f64> = order.iter().map(|&i| sigma_all[i]).collect();
        let sigma_max = sigma.first().copied().unwrap_or(0.0);
        let rank = if sigma_max > 0.0 {
            sigma.iter().filter(|&&s| s > RANK_RTOL * sigma_max).count()
        } else {
            0
        };
        let mut range = DMatrix::zeros(n, rank);
        let mut vr = DMatrix::zeros(m, rank);
        let mut pinv = DMatrix::zeros(m, n);
        for (c, &i) in order.iter().take(rank).enumerate() {
            let s = sigma_all[i];
            range.set_column(c, &u_all.column(i));
            vr.set_column(c, &v_all.column(i));
            // pinv += v_i u_iᵀ / σ_i
            for a in 0..m {
                let va = v_all[(a, i)] / s;
                for b in 0..n {
                    pinv[(a, b)] += va * u_all[(b, i)];
                }
            }
        }
        let null = if !with_null {
            DMatrix::zeros(m, 0)
        } else if n < m {
            complete_basis(&vr)
        } else {
            let mut null = DMatrix::zeros(m, m - rank);
            for (c, &i) in order.iter().skip(rank).enumerate() {
                null.set_column(c, &v_all.column(i));
            }
            null
        };
        Decomposition {
            n,
            m,
            rank,
            sigma_max,
            sigma,
            range,
            pinv,
            null,
        }
    }

    /// `‖τ − U_r U_rᵀ τ‖₂`, the distance of `τ` from `range(G)`.
    pub fn range_residual(&self, tau: &DVector<f64>) -> f64 {
        let proj = &self.range * (self.range.transpose() * tau);
        crate::numeric::norm2((tau - proj).iter().copied())
    }

    /// The range test with the tolerance of the module docs.
    pub fn in_range(&self, tau: &DVector<f64>, mean_yield: f64) -> bool {
        let norm = crate::numeric::norm2(tau.iter().copied());
        self.range_residual(tau) <= self.range_tolerance(norm, mean_yield)
    }

    /// The absolute residual allowed for a torque of norm `tau_norm`.
    pub fn range_tolerance(&self, tau_norm: f64, mean_yield: f64) -> f64 {
        RANGE_RTOL * (tau_norm + self.sigma_max * mean_yield)
    }
}

/// An orthonormal basis of the complement of the orthonormal columns of `q`
/// (m × r): the last `m − r` columns of `Q = H₀ H₁ ⋯ H_{r−1}`, the
/// Householder reflections that triangularise `q` (its first `r` columns
/// span `range(q)`, so the others span the complement). `O(r·m·(m − r))`
/// flops: 10⁶ for a 1000-tendon network of rank 1.
pub fn complete_basis(q: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, r) = q.shape();
    let mut a = q.clone();
    // Reflector j acts on rows j.. : H_j = I − 2 v vᵀ, ‖v‖ = 1 (identity
    // when its column is already zero below the diagonal).
    let mut reflectors: Vec<DVector<f64>> = Vec::with_capacity(r);
    for j in 0..r {
        let x = a.view((j, j), (m - j, 1)).clone_owned();
        let norm = crate::numeric::norm2(x.iter().copied());
        let mut v = DVector::zeros(m - j);
        if norm > 0.0 {
            v.copy_from(&x.column(0));
            v[0] += if x[0] >= 0.0 { norm } else { -norm };
            let vn = crate::numeric::norm2(v.iter().copied());
            v /= vn;
            for c in j..r {
                let d: f64 = (0..m - j).map(|i| v[i] * a[(j + i, c)]).sum();
                for i in 0..m - j {
                    a[(j + i, c)] -= 2.0 * d * v[i];
                }
            }
        }
        reflectors.push(v);
    }
    let mut out = DMatrix::zeros(m, m - r);
    for c in 0..m - r {
        let mut x = DVector::zeros(m);
        x[r + c] = 1.0;
        for (j, v) in reflectors.iter().enumerate().rev() {
            let d: f64 = (0..m - j).map(|i| v[i] * x[j + i]).sum();
            if d != 0.0 {
                for i in 0..m - j {
                    x[j + i] -= 2.0 * d * v[i];
                }
            }
        }
        out.set_column(c, &x);
    }
    out
}

/// The one-sided Jacobi rotation `(c, s)` that makes columns `p`, `q`
/// orthogonal, from `α = ‖w_p‖²`, `β = ‖w_q‖²`, `γ = w_pᵀw_q`; `None` when
/// they already are (to rounding) or one is below `noise`. Shared by this
/// SVD and the fixed-size one of [`super::small`], so both rotate alike.
#[inline(always)]
pub fn jacobi_rotation(alpha: f64, beta: f64, gamma: f64, noise: f64) -> Option<(f64, f64)> {
    if gamma == 0.0
        || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt()
        || alpha.min(beta) <= noise
    {
        return None;
    }
    let zeta = (beta - alpha) / (2.0 * gamma);
    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
    let c = 1.0 / (1.0 + t * t).sqrt();
    Some((c, c * t))
}

/// One-sided (Hestenes) Jacobi SVD: rotates the columns of `a` (n × m) until
/// they are mutually orthogonal, returning `(A V, V)` with `V` (m × m)
/// orthogonal. Columns of `A V` are `σ_j u_j`; those of `V` with `σ_j = 0`
/// span `null(A)`. Chosen over a bidiagonal SVD because it is accurate for
/// the rank-deficient matrices networks produce (and it returns the full `V`).
pub fn jacobi_svd(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = a.shape();
    let mut w = a.clone();
    let mut v = DMatrix::identity(m, m);
    // Columns below this squared norm are rounding noise (the nullspace of a
    // rank-deficient matrix); rotating them against each other never converges.
    let noise = (f64::EPSILON * a.norm()).powi(2);
    for _sweep in 0..80 {
        let mut rotated = false;
        for p in 0..m {
            for q in p + 1..m {
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for i in 0..n {
                    let (x, y) = (w[(i, p)], w[(i, q)]);
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                let Some((c, s)) = jacobi_rotation(alpha, beta, gamma, noise) else {
                    continue;
                };
                rotated = true;
                for i in 0..n {
                    let (x, y) = (w[(i, p)], w[(i, q)]);
                    w[(i, p)] = c * x - s * y;
                    w[(i, q)] = s * x + c * y;
                }
                for i in 0..m {
                    let (x, y) = (v[(i, p)], v[(i, q)]);
                    v[(i, p)] = c * x - s * y;
                    v[(i, q)] = s * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    (w, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_and_null_of_a_rank_deficient_matrix() {
        // rank 1, n = 2, m = 3
        let g = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]);
        let d = Decomposition::new(&g);
        assert_eq!(d.rank, 1);
        assert_eq!(d.null.shape(), (3, 2));
        assert!((&g * &d.null).norm() < 1e-12);
        assert!((d.null.transpose() * &d.null - DMatrix::identity(2, 2)).norm() < 1e-12);
        // Moore–Penrose conditions
        assert!((&g * &d.pinv * &g - &g).norm() < 1e-12);
        assert!((&d.pinv * &g * &d.pinv - &d.pinv).norm() < 1e-12);
        assert!(d.in_range(&DVector::from_vec(vec![1.0, 2.0]), 1.0));
        assert!(!d.in_range(&DVector::from_vec(vec![1.0, 0.0]), 1.0));
    }

    #[test]
    fn jacobi_reconstructs_rank_deficient_products() {
        // nalgebra 0.33's bidiagonal SVD fails this (errors of order 1).
        let mut rnd = crate::util::test_rng(7u64);
        for trial in 0..300 {
            let (n, m, k) = (1 + trial % 5, 2 + trial % 9, 1 + trial % 3);
            let a = DMatrix::from_fn(n, k, |_, _| rnd());
            let b = DMatrix::from_fn(k, m, |_, _| rnd());
            let g = a * b;
            let d = Decomposition::new(&g);
            assert_eq!(d.rank, k.min(n).min(m));
            assert!((&g * &d.pinv * &g - &g).amax() < 1e-12);
            assert!((&g * &d.null).amax() < 1e-12);
            let r = &d.range;
            assert!((r.transpose() * r - DMatrix::identity(d.rank, d.rank)).amax() < 1e-12);
            assert!((r * (r.transpose() * &g) - &g).amax() < 1e-12);
        }
    }

    #[test]
    fn complement_is_orthonormal_and_orthogonal() {
        let mut rnd = crate::util::test_rng(11u64);
        for (m, r) in [(2, 1), (5, 2), (9, 4), (30, 21), (300, 3)] {
            let g = DMatrix::from_fn(r, m, |_, _| rnd());
            let d = Decomposition::new(&g);
            let c = complete_basis(&d.pinv.clone().qr().q());
            assert_eq!(c.shape(), (m, m - r));
            assert!((c.transpose() * &c - DMatrix::identity(m - r, m - r)).amax() < 1e-12);
            assert!((&g * &c).amax() < 1e-12, "m = {m}, r = {r}");
        }
    }

    #[test]
    fn tall_matrix() {
        let g = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let d = Decomposition::new(&g);
        assert_eq!(d.rank, 2);
        assert_eq!(d.null.shape(), (2, 0));
        assert!((&d.pinv * &g - DMatrix::identity(2, 2)).norm() < 1e-12);
    }
}
