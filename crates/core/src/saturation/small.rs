//! [`Prepared`] for small networks (`n ≤` [`MAX_N`], `m ≤` [`MAX_M`], every
//! planar plant) without heap allocation beyond the result's own lists.
//!
//! A sweep prepares one geometry per grid point (the SVD of MATH.md §2, the
//! facets of MATH.md §4, the least-squares map and the range projector);
//! on the nalgebra path that is dozens of small `DMatrix` allocations for a
//! few hundred flops. Here the same steps run on fixed-size stack arrays.
//!
//! **Same arithmetic, same bits.** Every step repeats the general path's
//! operations in the same order ([`super::decomp::Decomposition`],
//! [`super::decomp::jacobi_svd`], [`super::gauge::enumerate_facets`] and
//! [`Prepared`]'s build), including nalgebra's own summation orders:
//! [`na_dot`] is nalgebra's dot product (eight interleaved partial sums over
//! blocks of eight, then the tail), and its matrix–vector
//! product (`y = a₀x₀`, then `y += aⱼxⱼ` for `j ≥ 1`; products of these sizes
//! never reach `matrixmultiply`, which nalgebra uses only above 5 × 5). So
//! the result equals the general path's bit for bit, rank decisions and
//! facet lists included; `tests/it/small.rs` holds the two to exact
//! equality on random, rank-deficient and degenerate `G`.
//!
//! These sizes always take the facets: `C(m, r−1) · r⁴/3 ≤ C(16, 3) · 4⁴/3
//! < 5·10⁴`, far below [`super::MAX_FACET_WORK`].

use super::gauge::{Facets, FACET_RTOL};
use super::{decomp, Method, Prepared};

/// Most coordinates of the small path.
pub const MAX_N: usize = 4;
/// Most tendons of the small path.
pub const MAX_M: usize = 16;

/// Whether `G` (n × m) takes the small path.
pub fn fits(n: usize, m: usize) -> bool {
    (1..=MAX_N).contains(&n) && (1..=MAX_M).contains(&m)
}

/// nalgebra's `dot` for dynamic vectors (`Matrix::dotx`): eight partial
/// sums over whole blocks of eight, combined as `(a₀+a₄), (a₁+a₅), …`, then
/// the remaining entries one by one. For fewer than eight entries it is the
/// plain sum from `0.0`.
#[inline(always)]
pub fn na_dot(x: &[f64], y: &[f64]) -> f64 {
    let len = x.len();
    let mut acc = [0.0f64; 8];
    let mut i = 0;
    while len - i >= 8 {
        for k in 0..8 {
            acc[k] += x[i + k] * y[i + k];
        }
        i += 8;
    }
    let mut res = 0.0;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    for k in i..len {
        res += x[k] * y[k];
    }
    res
}

/// [`decomp::jacobi_svd`] on the columns `w` (`rows` entries of each used,
/// overwritten by `A V`), `v` (one column of `w.len()` entries per column of
/// `w`) receiving `V`.
#[inline(always)]
fn jacobi<const L: usize>(w: &mut [[f64; L]], rows: usize, v: &mut [[f64; MAX_N]]) {
    let cols = w.len();
    for (j, vc) in v.iter_mut().enumerate().take(cols) {
        for (i, x) in vc.iter_mut().enumerate() {
            *x = if i == j { 1.0 } else { 0.0 };
        }
    }
    // `a.norm()`: nalgebra sums the columns' squared norms in column order.
    let mut norm2 = 0.0;
    for c in w.iter() {
        norm2 += na_dot(&c[..rows], &c[..rows]);
    }
    let noise = (f64::EPSILON * norm2.sqrt()).powi(2);
    for _sweep in 0..80 {
        let mut rotated = false;
        for p in 0..cols {
            for q in p + 1..cols {
                let (lo, hi) = w.split_at_mut(q);
                let (wp, wq) = (&mut lo[p][..rows], &mut hi[0][..rows]);
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for (&x, &y) in wp.iter().zip(wq.iter()) {
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                let Some((c, s)) = super::decomp::jacobi_rotation(alpha, beta, gamma, noise) else {
                    continue;
                };
                rotated = true;
                for (x, y) in wp.iter_mut().zip(wq.iter_mut()) {
                    let (a, b) = (*x, *y);
                    *x = c * a - s * b;
                    *y = s * a + c * b;
                }
                let (lo, hi) = v.split_at_mut(q);
                let (vp, vq) = (&mut lo[p][..cols], &mut hi[0][..cols]);
                for (x, y) in vp.iter_mut().zip(vq.iter_mut()) {
                    let (a, b) = (*x, *y);
                    *x = c * a - s * b;
                    *y = s * a + c * b;
                }
            }
        }
        if !rotated {
            break;
        }
    }
}

/// The parts of [`decomp::Decomposition::without_null`] the sweeps use,
/// for `n = N`.
struct Dec<const N: usize> {
    rank: usize,
    sigma_max: f64,
    /// Orthonormal basis of `range(G)`: columns `0..rank`.
    range: [[f64; N]; N],
    /// `G⁺` (m × N) by columns: `pinv[b][a] = G⁺_ab`.
    pinv: [[f64; MAX_M]; N],
}

/// [`decomp::Decomposition::without_null`] of `g` (N × m, column-major).
#[inline(always)]
fn decompose<const N: usize>(g: &[f64], m: usize) -> Dec<N> {
    // σ_j, u_j (columns of N entries) and v_j (columns of m entries),
    // j < count = min(N, m).
    let mut sigma_all = [0.0; N];
    let mut u_all = [[0.0; N]; N];
    let mut v_all = [[0.0; MAX_M]; N];
    let mut v = [[0.0; MAX_N]; MAX_N];
    let count = N.min(m);
    if N < m {
        // Jacobi on Gᵀ (m × N): Gᵀ V' = W, G = V' Wᵀ; column j of Gᵀ is row j of G.
        let mut w = [[0.0; MAX_M]; N];
        for (j, c) in w.iter_mut().enumerate() {
            for (a, x) in c.iter_mut().enumerate().take(m) {
                *x = g[a * N + j];
            }
        }
        jacobi(&mut w, m, &mut v[..N]);
        for j in 0..N {
            sigma_all[j] = na_dot(&w[j][..m], &w[j][..m]).sqrt();
            for a in 0..m {
                v_all[j][a] = if sigma_all[j] > 0.0 {
                    w[j][a] / sigma_all[j]
                } else {
                    0.0
                };
            }
            u_all[j].copy_from_slice(&v[j][..N]);
        }
    } else {
        // Jacobi on G (N × m, m ≤ N): G V = W, columns σ_j u_j.
        let mut w = [[0.0; N]; MAX_N];
        for (j, c) in w.iter_mut().enumerate().take(m) {
            c.copy_from_slice(&g[j * N..(j + 1) * N]);
        }
        jacobi(&mut w[..m], N, &mut v[..m]);
        for j in 0..m {
            sigma_all[j] = na_dot(&w[j], &w[j]).sqrt();
            for a in 0..N {
                u_all[j][a] = if sigma_all[j] > 0.0 {
                    w[j][a] / sigma_all[j]
                } else {
                    0.0
                };
            }
            v_all[j][..m].copy_from_slice(&v[j][..m]);
        }
    }
    // Descending σ, ties in index order (the general path's stable sort).
    let mut order = [0usize; N];
    for (i, o) in order.iter_mut().enumerate() {
        *o = i;
    }
    for i in 1..count {
        let mut j = i;
        while j > 0
            && sigma_all[order[j]]
                .total_cmp(&sigma_all[order[j - 1]])
                .is_gt()
        {
            order.swap(j, j - 1);
            j -= 1;
        }
    }
    let sigma_max = if count > 0 { sigma_all[order[0]] } else { 0.0 };
    let rank = if sigma_max > 0.0 {
        (0..count)
            .filter(|&c| sigma_all[order[c]] > decomp::RANK_RTOL * sigma_max)
            .count()
    } else {
        0
    };
    let mut range = [[0.0; N]; N];
    let mut pinv = [[0.0; MAX_M]; N];
    for (c, &i) in order.iter().take(rank).enumerate() {
        let s = sigma_all[i];
        range[c] = u_all[i];
        // pinv += v_i u_iᵀ / σ_i
        for a in 0..m {
            let va = v_all[i][a] / s;
            for b in 0..N {
                pinv[b][a] += va * u_all[i][b];
            }
        }
    }
    Dec {
        rank,
        sigma_max,
        range,
        pinv,
    }
}

/// [`Prepared::new`] of `g` (n × m, column-major, [`fits`]) and yields `fy`,
/// equal to the general path bit for bit (module docs).
pub fn prepare(g: &[f64], n: usize, m: usize, fy: &[f64]) -> Prepared {
    assert!(fits(n, m) && g.len() == n * m && fy.len() == m);
    match n {
        1 => prepare_n::<1>(g, m, fy),
        2 => prepare_n::<2>(g, m, fy),
        3 => prepare_n::<3>(g, m, fy),
        _ => prepare_n::<4>(g, m, fy),
    }
}

fn prepare_n<const N: usize>(g: &[f64], m: usize, fy: &[f64]) -> Prepared {
    let dec = decompose::<N>(g, m);
    let r = dec.rank;
    debug_assert_eq!(super::choose_method(m, r), Method::Facets);
    let mut td = [0.0; MAX_M];
    for j in 0..m {
        td[j] = fy[j] / 2.0;
    }
    // G t_d, as nalgebra's gemv sums: a₀x₀ first, then + aⱼxⱼ in order.
    let mut gtd = [0.0; N];
    for (i, v) in gtd.iter_mut().enumerate() {
        let mut y = g[i] * td[0];
        for j in 1..m {
            y += g[j * N + i] * td[j];
        }
        *v = y;
    }
    // Ĝ = G D⁻¹ by columns.
    let mut ghat = [[0.0; N]; MAX_M];
    for (j, c) in ghat.iter_mut().enumerate().take(m) {
        let f = fy[j] / 2.0;
        for (i, x) in c.iter_mut().enumerate() {
            *x = g[j * N + i] * f;
        }
    }
    let facets = match r {
        0 => Facets {
            n: N,
            ..Default::default()
        },
        1 => facets::<N, 1>(&ghat, m, &dec.range, &gtd),
        2 => facets::<N, 2>(&ghat, m, &dec.range, &gtd),
        3 => facets::<N, 3>(&ghat, m, &dec.range, &gtd),
        _ => facets::<N, 4>(&ghat, m, &dec.range, &gtd),
    };
    // D t₂ − e = D G⁺ τ − D G⁺ G t_d: dpinv = D G⁺ (m × N) by columns.
    let mut dpinv = [[0.0; MAX_M]; N];
    for (dc, pc) in dpinv.iter_mut().zip(&dec.pinv) {
        for i in 0..m {
            dc[i] = 2.0 / fy[i] * pc[i];
        }
    }
    let ls_offset: Vec<f64> = (0..m)
        .map(|i| {
            let mut y = dpinv[0][i] * gtd[0];
            for k in 1..N {
                y += dpinv[k][i] * gtd[k];
            }
            -y
        })
        .collect();
    let mut ls_matrix = Vec::with_capacity(m * N);
    for i in 0..m {
        for dc in &dpinv {
            ls_matrix.push(dc[i]);
        }
    }
    let perp = if r < N {
        // I − U_r U_rᵀ, row-major; entry (a, b) as nalgebra's product sums
        // it, u_{a0}u_{b0} first (the same numbers as entry (b, a)).
        let u = &dec.range;
        let mut p = Vec::with_capacity(N * N);
        for i in 0..N {
            for k in 0..N {
                let mut uu = 0.0;
                if r > 0 {
                    uu = u[0][i] * u[0][k];
                    for c in u.iter().take(r).skip(1) {
                        uu += c[i] * c[k];
                    }
                }
                let id = if i == k { 1.0 } else { 0.0 };
                p.push(id - uu);
            }
        }
        p
    } else {
        Vec::new()
    };
    Prepared {
        n: N,
        m,
        rank: r,
        method: Method::Facets,
        facets,
        nullspace: None,
        ls_offset,
        ls_matrix,
        perp,
        range_abs_tol: decomp::RANGE_RTOL * dec.sigma_max * super::mean(fy),
        min_yield: super::min_of(fy),
    }
}

/// [`super::gauge::enumerate_facets`] for rank `R` (with
/// [`super::gauge::for_each_normal`] inlined): `ghat` (columns of Ĝ),
/// `range` (columns `0..R` of `U_r`), `gtd = G t_d`.
///
/// The normal of a column subset is the vector of signed cofactors
/// `y_i = (−1)^i det(A without row i, subset columns)`; the general path
/// evaluates each `(R−1) × (R−1)` minor by [`super::gauge::det`]'s closed
/// forms. Here the same expressions are evaluated, but for `R = 4` the
/// 2 × 2 determinants inside the 3 × 3 cofactor expansion (over the minor's
/// last two rows, for a pair of the subset's columns) are taken from a table
/// computed once per column pair: each entry is the same expression on the
/// same numbers wherever it is used, so every cofactor has the same bits.
#[inline(always)]
fn facets<const N: usize, const R: usize>(
    ghat: &[[f64; N]; MAX_M],
    m: usize,
    range: &[[f64; N]; N],
    gtd: &[f64; N],
) -> Facets {
    // A = U_rᵀ Ĝ (R × m) by columns, summed as nalgebra's gemv: u₀ĝ₀ first.
    let mut a = [[0.0; R]; MAX_M];
    for (ac, gc) in a.iter_mut().zip(ghat).take(m) {
        for (k, x) in ac.iter_mut().enumerate() {
            let u = &range[k];
            let mut y = u[0] * gc[0];
            for i in 1..N {
                y += u[i] * gc[i];
            }
            *x = y;
        }
    }
    let a = &a[..m];
    let bound = super::binomial(m, R - 1) as usize;
    let mut out = Facets {
        n: N,
        normals: Vec::with_capacity(bound * N),
        offsets: Vec::with_capacity(bound),
    };
    let mut col_norms = [0.0; MAX_M];
    for (c, ac) in col_norms.iter_mut().zip(a) {
        *c = na_dot(ac, ac).sqrt();
    }
    // Subsets' unnormalised normals `y` and the products of their columns'
    // norms, gathered in blocks and then tested, normalised and mapped
    // lane by lane (`for_each_normal` / `enumerate_facets` per lane, in the
    // same order of operations; the lane loops vectorise).
    let mut block = Block::<R>::default();
    let mut emit = |y: [f64; R], scale: f64| {
        block.y[block.len] = y;
        block.scale[block.len] = scale;
        block.len += 1;
        if block.len == LANES {
            block.flush(a, range, gtd, &mut out);
        }
    };
    // Subsets in lexicographic order (`next_subset`); the scale is the
    // product of the column norms from 1.0, left to right.
    let mut y = [0.0; R];
    match R {
        1 => {
            y[0] = 1.0; // det of the empty minor
            emit(y, 1.0);
        }
        2 => {
            for c0 in 0..m {
                // minors: row 1 (i = 0), row 0 (i = 1)
                y[0] = a[c0][1];
                y[1] = -a[c0][0];
                emit(y, 1.0 * col_norms[c0]);
            }
        }
        3 => {
            // minor rows (r0, r1) for i = 0, 1, 2
            const ROWS: [(usize, usize); 3] = [(1, 2), (0, 2), (0, 1)];
            for c0 in 0..m {
                for c1 in c0 + 1..m {
                    for (i, &(r0, r1)) in ROWS.iter().enumerate() {
                        let d = a[c0][r0] * a[c1][r1] - a[c0][r1] * a[c1][r0];
                        y[i] = if i % 2 == 0 { d } else { -d };
                    }
                    emit(y, 1.0 * col_norms[c0] * col_norms[c1]);
                }
            }
        }
        _ => {
            // det3 = M₀(M₄M₈ − M₅M₇) − M₁(M₃M₈ − M₅M₆) + M₂(M₃M₇ − M₄M₆) with
            // M the minor's rows (r0, r1, r2) × columns (c0, c1, c2): the
            // 2 × 2 parts are d(r1, r2; cb, cc) = A[r1,cb]A[r2,cc] − A[r1,cc]A[r2,cb]
            // for the column pairs (c1, c2), (c0, c2), (c0, c1). The minors
            // of i = 0..3 have rows (1,2,3), (0,2,3), (0,1,3), (0,1,2): three
            // distinct (r1, r2) pairs, tabulated per column pair.
            const PAIRS: [(usize, usize); 3] = [(2, 3), (1, 3), (1, 2)];
            // Column pair (cb, cc), cb < cc, at `pair(cb, cc)` (row-major
            // upper triangle).
            let pair = |cb: usize, cc: usize| cb * m - cb * (cb + 1) / 2 + cc - cb - 1;
            let mut d2 = [[0.0; 3]; MAX_M * (MAX_M - 1) / 2];
            for cb in 0..m {
                for cc in cb + 1..m {
                    for (p, &(r1, r2)) in PAIRS.iter().enumerate() {
                        d2[pair(cb, cc)][p] = a[cb][r1] * a[cc][r2] - a[cb][r2] * a[cc][r1];
                    }
                }
            }
            // (first minor row r0, row-pair index, sign) for i = 0..3
            const MINORS: [(usize, usize, bool); 4] =
                [(1, 0, false), (0, 0, true), (0, 1, false), (0, 2, true)];
            for c0 in 0..m {
                for c1 in c0 + 1..m {
                    for c2 in c1 + 1..m {
                        let (d12, d02, d01) =
                            (&d2[pair(c1, c2)], &d2[pair(c0, c2)], &d2[pair(c0, c1)]);
                        for (i, &(r0, p, neg)) in MINORS.iter().enumerate() {
                            let d = a[c0][r0] * d12[p] - a[c1][r0] * d02[p] + a[c2][r0] * d01[p];
                            y[i] = if neg { -d } else { d };
                        }
                        emit(y, 1.0 * col_norms[c0] * col_norms[c1] * col_norms[c2]);
                    }
                }
            }
        }
    }
    block.flush(a, range, gtd, &mut out);
    out
}

/// Subsets per block of [`facets`].
const LANES: usize = 8;

/// Up to [`LANES`] subsets' normals awaiting their tests.
struct Block<const R: usize> {
    len: usize,
    y: [[f64; R]; LANES],
    scale: [f64; LANES],
}

impl<const R: usize> Default for Block<R> {
    fn default() -> Self {
        Block {
            len: 0,
            y: [[0.0; R]; LANES],
            scale: [0.0; LANES],
        }
    }
}

impl<const R: usize> Block<R> {
    /// Tests, normalises and maps the block's normals (each lane exactly as
    /// `for_each_normal` and `enumerate_facets` do one subset) and pushes
    /// the facets in subset order. Unused lanes hold a zero normal, which
    /// fails the first test.
    #[inline(always)]
    fn flush<const N: usize>(
        &mut self,
        a: &[[f64; R]],
        range: &[[f64; N]; N],
        gtd: &[f64; N],
        out: &mut Facets,
    ) {
        if self.len == 0 {
            return;
        }
        for l in self.len..LANES {
            self.y[l] = [0.0; R];
            self.scale[l] = 0.0;
        }
        // ‖y‖ (nalgebra's dot: the plain sum from 0 below eight entries).
        let mut norm = [0.0; LANES];
        for (nl, y) in norm.iter_mut().zip(&self.y) {
            let mut t = 0.0;
            for v in y {
                t += v * v;
            }
            *nl = t.sqrt();
        }
        let mut keep = [false; LANES];
        let mut y = self.y;
        for l in 0..LANES {
            keep[l] = norm[l] > FACET_RTOL * self.scale[l] && self.scale[l] > 0.0;
            for v in &mut y[l] {
                *v /= norm[l];
            }
        }
        // h = Σ_j |yᵀa_j| (every term ≥ 0, so the sum's starting zero does
        // not matter).
        let mut h = [0.0; LANES];
        for ac in a {
            for (hl, yl) in h.iter_mut().zip(&y) {
                *hl += na_dot(yl, ac).abs();
            }
        }
        for l in 0..self.len {
            if !(keep[l] && h[l] > 0.0) {
                continue;
            }
            // c = U_r y / h, o = cᵀ G t_d
            let mut o = 0.0;
            for i in 0..N {
                let mut c = 0.0;
                for k in 0..R {
                    c += range[k][i] * y[l][k];
                }
                c /= h[l];
                o += c * gtd[i];
                out.normals.push(c);
            }
            out.offsets.push(o);
        }
        self.len = 0;
    }
}
