//! `S∞` without an LP: the gauge of the torque zonotope (MATH.md §4).
//!
//! With `Ĝ = G D⁻¹` and `b = τ − G t_d`,
//! `S∞ = min { ‖x‖∞ : Ĝ x = b } = max_F |c_Fᵀ b| / h_F`, `h_F = Σ_j |c_Fᵀ ĝ_j|`,
//! over the normals `c_F` orthogonal to `r − 1` linearly independent columns
//! of `Ĝ`, `r = rank Ĝ`. The enumeration runs in the `r`-dimensional range of
//! `Ĝ` (coordinates `U_rᵀ`), so rank-deficient networks need no special case;
//! the normals are mapped back to torque space as `U_r y`, which gives the same
//! value on every `b ∈ range(G)`.
//!
//! A normal is the generalized cross product of the `r − 1` columns
//! (`y_i = (−1)^i det` of the columns with row `i` removed); it is skipped when
//! `‖y‖ ≤ FACET_RTOL · Π‖a_j‖` (the columns are dependent).

use nalgebra::{DMatrix, DVector};

/// Relative size below which a cofactor normal counts as zero.
pub const FACET_RTOL: f64 = 1e-10;
/// Relative size below which `yᵀa_j` counts as zero in the primal recovery
/// (column `j` lies in the facet's hyperplane).
pub const ONFACET_RTOL: f64 = 1e-9;

/// Determinant of a small dense matrix (row-major `k × k`): closed forms for
/// `k ≤ 3`, else Gaussian elimination with partial pivoting (destroying `a`).
pub fn det(a: &mut [f64], k: usize) -> f64 {
    // Closed forms for the minors of n ≤ 4 (every planar built-in): the
    // cofactor expansions, exact for these sizes as elimination is.
    match k {
        0 => return 1.0,
        1 => return a[0],
        2 => return a[0] * a[3] - a[1] * a[2],
        3 => {
            return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6])
                + a[2] * (a[3] * a[7] - a[4] * a[6])
        }
        _ => {}
    }
    let mut d = 1.0;
    for col in 0..k {
        let mut piv = col;
        for r in col + 1..k {
            if a[r * k + col].abs() > a[piv * k + col].abs() {
                piv = r;
            }
        }
        let p = a[piv * k + col];
        if p == 0.0 {
            return 0.0;
        }
        if piv != col {
            for c in 0..k {
                a.swap(col * k + c, piv * k + c);
            }
            d = -d;
        }
        d *= p;
        for r in col + 1..k {
            let f = a[r * k + col] / p;
            if f != 0.0 {
                for c in col..k {
                    a[r * k + c] -= f * a[col * k + c];
                }
            }
        }
    }
    d
}

/// Advances `idx` (a strictly increasing `k`-subset of `0..m`) to the next
/// subset in lexicographic order; false after the last one.
pub fn next_subset(idx: &mut [usize], m: usize) -> bool {
    let k = idx.len();
    for i in (0..k).rev() {
        if idx[i] < m - k + i {
            idx[i] += 1;
            for j in i + 1..k {
                idx[j] = idx[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// Subsets of more columns than this get their normal from a Householder
/// QR ([`normal_by_qr`]) instead of `r` cofactors: one factorisation of the
/// `r × k` block instead of `r` determinants of `k × k` (6× fewer
/// operations at `r = 6`, the 6-DoF cable robots). Up to it (every planar
/// network, `r ≤ 4`, and the GPU's pass 1) the cofactors stay, bit for bit.
pub const COFACTOR_MAX_K: usize = 3;

/// The unit normal `y` of the hyperplane spanned by the columns `idx` of
/// `a` (`r × m`, column-major slice; `idx.len() = r − 1`) and the
/// `(r−1)`-volume of those columns (the norm the cofactor vector would
/// have): Householder QR of the `r × k` block, `y = Q e_r` (the last column
/// of Q, orthogonal to the block), the volume `Π |R_jj|`. `work` holds `r·k`
/// numbers. Returns 0 (and `y` unset) when the columns are dependent.
fn normal_by_qr(a: &[f64], r: usize, idx: &[usize], work: &mut [f64], y: &mut [f64]) -> f64 {
    let k = idx.len();
    // work: the block, column-major r × k; Householder vectors overwrite it
    for (c, &j) in idx.iter().enumerate() {
        work[c * r..(c + 1) * r].copy_from_slice(&a[j * r..(j + 1) * r]);
    }
    let mut volume = 1.0;
    for j in 0..k {
        let (head, tail) = work.split_at_mut((j + 1) * r);
        let v = &mut head[j * r + j..j * r + r];
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            return 0.0;
        }
        let alpha = if v[0] > 0.0 { -norm } else { norm };
        volume *= norm;
        v[0] -= alpha;
        let vn = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in v.iter_mut() {
            *x /= vn;
        }
        for c in 0..k - j - 1 {
            let col = &mut tail[c * r + j..c * r + r];
            let d: f64 = v.iter().zip(col.iter()).map(|(p, q)| p * q).sum();
            for (q, p) in col.iter_mut().zip(v.iter()) {
                *q -= 2.0 * d * p;
            }
        }
    }
    // y = H₀ H₁ … H_{k−1} e_{r−1}
    y.iter_mut().for_each(|x| *x = 0.0);
    y[r - 1] = 1.0;
    for j in (0..k).rev() {
        let v = &work[j * r + j..j * r + r];
        let d: f64 = v.iter().zip(&y[j..]).map(|(p, q)| p * q).sum();
        for (q, p) in y[j..].iter_mut().zip(v) {
            *q -= 2.0 * d * p;
        }
    }
    volume
}

/// Calls `f(subset, y, h)` for every `(r−1)`-subset of the columns of `a`
/// (r × m, full row rank) with a non-vanishing normal: `y` is the unit normal
/// and `h = Σ_j |yᵀa_j|`. Normals of up to [`COFACTOR_MAX_K`] columns come
/// from cofactors, larger ones from a QR ([`normal_by_qr`]); a subset is
/// skipped when the volume of its columns is below `FACET_RTOL` of the
/// product of their norms. The sign of `y` is arbitrary (a facet and its
/// opposite give the same `|c̃ᵀτ − o|`).
/// WGSL twin: `facet_normal` and the subset loop of `write_facets` in
/// `shaders/geometry.wgsl` (the cofactor path).
pub fn for_each_normal(a: &DMatrix<f64>, mut f: impl FnMut(&[usize], &DVector<f64>, f64)) {
    let (r, m) = a.shape();
    if r == 0 {
        return;
    }
    let k = r - 1;
    if k > COFACTOR_MAX_K {
        let mut idx: Vec<usize> = (0..k).collect();
        let col_norms: Vec<f64> = (0..m).map(|j| a.column(j).norm()).collect();
        let mut work = vec![0.0; r * k];
        let mut y = DVector::zeros(r);
        let cols = a.as_slice();
        loop {
            let scale: f64 = idx.iter().map(|&j| col_norms[j]).product();
            let volume = normal_by_qr(cols, r, &idx, &mut work, y.as_mut_slice());
            if volume > FACET_RTOL * scale && scale > 0.0 {
                let h: f64 = (0..m)
                    .map(|j| {
                        let c = &cols[j * r..(j + 1) * r];
                        c.iter()
                            .zip(y.iter())
                            .map(|(p, q)| p * q)
                            .sum::<f64>()
                            .abs()
                    })
                    .sum();
                if h > 0.0 {
                    f(&idx, &y, h);
                }
            }
            if !next_subset(&mut idx, m) {
                break;
            }
        }
        return;
    }
    let mut idx: Vec<usize> = (0..k).collect();
    let col_norms: Vec<f64> = (0..m).map(|j| a.column(j).norm()).collect();
    let mut minor = vec![0.0; k * k];
    let mut y = DVector::zeros(r);
    loop {
        let scale: f64 = idx.iter().map(|&j| col_norms[j]).product();
        for i in 0..r {
            // minor: rows of `a` except i, columns idx
            let mut rr = 0;
            for row in 0..r {
                if row == i {
                    continue;
                }
                for (c, &j) in idx.iter().enumerate() {
                    minor[rr * k + c] = a[(row, j)];
                }
                rr += 1;
            }
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            y[i] = sign * det(&mut minor, k);
        }
        let norm = y.norm();
        if norm > FACET_RTOL * scale && scale > 0.0 {
            y /= norm;
            let h: f64 = (0..m).map(|j| y.dot(&a.column(j)).abs()).sum();
            if h > 0.0 {
                f(&idx, &y, h);
            }
        }
        if !next_subset(&mut idx, m) {
            break;
        }
    }
}

/// The facet normals of a network at one geometry, in torque space and scaled
/// by `1/h`, with their offsets: `S∞(τ) = max_F |c̃_Fᵀ τ − o_F|`, `o_F = c̃_Fᵀ G t_d`.
#[derive(Clone, Debug, Default)]
pub struct Facets {
    pub n: usize,
    /// `count × n`, row-major.
    pub normals: Vec<f64>,
    pub offsets: Vec<f64>,
}

impl Facets {
    pub fn count(&self) -> usize {
        self.offsets.len()
    }

    pub fn normal(&self, f: usize) -> &[f64] {
        &self.normals[f * self.n..(f + 1) * self.n]
    }

    /// `(normal, offset)` of every facet, the normal as an array; `N` must
    /// be `self.n`.
    pub fn rows<const N: usize>(&self) -> impl Iterator<Item = (&[f64; N], f64)> + '_ {
        assert_eq!(N, self.n);
        self.normals
            .chunks_exact(N)
            .map(|c| -> &[f64; N] { c.try_into().expect("N entries") })
            .zip(self.offsets.iter().copied())
    }

    /// `S∞` at torque `tau` (assumed in `range(G)`; 0 when there are no facets,
    /// i.e. rank 0, where `t = t_d` is optimal).
    pub fn s_inf(&self, tau: &[f64]) -> f64 {
        // Fixed-size rows for the small n of planar networks: the dot
        // products unroll and four running maxima overlap.
        match self.n {
            1 => self.s_inf_n::<1>(tau),
            2 => self.s_inf_n::<2>(tau),
            3 => self.s_inf_n::<3>(tau),
            4 => self.s_inf_n::<4>(tau),
            _ => {
                let tau = &tau[..self.n];
                let mut s = 0.0f64;
                for (c, o) in self.normals.chunks_exact(self.n.max(1)).zip(&self.offsets) {
                    let mut v = -o;
                    for (a, b) in c.iter().zip(tau) {
                        v += a * b;
                    }
                    // `max` without NaN handling: the values are finite here.
                    if v.abs() > s {
                        s = v.abs();
                    }
                }
                s
            }
        }
    }

    fn s_inf_n<const N: usize>(&self, tau: &[f64]) -> f64 {
        let t: [f64; N] = tau[..N].try_into().expect("n entries");
        let value = |c: &[f64], o: f64| {
            let mut v = -o;
            for k in 0..N {
                v += c[k] * t[k];
            }
            v.abs()
        };
        let mut s = [0.0f64; 4];
        let mut rows = self
            .normals
            .chunks_exact(4 * N)
            .zip(self.offsets.chunks_exact(4));
        for (c, o) in &mut rows {
            for l in 0..4 {
                let v = value(&c[l * N..(l + 1) * N], o[l]);
                if v > s[l] {
                    s[l] = v;
                }
            }
        }
        let done = self.offsets.len() / 4 * 4;
        for (c, o) in self.normals[done * N..]
            .chunks_exact(N)
            .zip(&self.offsets[done..])
        {
            let v = value(c, *o);
            if v > s[0] {
                s[0] = v;
            }
        }
        s[0].max(s[1]).max(s[2].max(s[3]))
    }
}

/// Enumerates the facets of the zonotope `Ĝ·[−1,1]ᵐ` of `ghat = G D⁻¹` whose
/// range has orthonormal basis `range` (n × r); `gtd = G t_d`.
pub fn enumerate_facets(ghat: &DMatrix<f64>, range: &DMatrix<f64>, gtd: &DVector<f64>) -> Facets {
    let n = ghat.nrows();
    let a = range.transpose() * ghat;
    let mut out = Facets {
        n,
        ..Default::default()
    };
    let r = range.ncols();
    // c = U_r y / h, written straight into the flat normal list (no vector
    // per facet: this runs once per facet of every geometry of a sweep).
    for_each_normal(&a, |_, y, h| {
        let mut o = 0.0;
        for i in 0..n {
            let mut c = 0.0;
            for k in 0..r {
                c += range[(i, k)] * y[k];
            }
            c /= h;
            o += c * gtd[i];
            out.normals.push(c);
        }
        out.offsets.push(o);
    });
    out
}

/// Solves `min ‖x‖∞ s.t. ghat x = b` exactly by the facet enumeration and
/// recovers a minimizer (complementary slackness at the best facet, then the
/// same problem on the facet's columns, one dimension lower).
///
/// Returns `None` when `b ∉ range(ghat)` (tolerance of [`super::decomp`]).
pub fn gauge_solve(ghat: &DMatrix<f64>, b: &DVector<f64>) -> Option<(f64, DVector<f64>)> {
    let dec = super::decomp::Decomposition::new(ghat);
    if dec.range_residual(b) > super::decomp::RANGE_RTOL * (b.norm() + dec.sigma_max) {
        return None;
    }
    let a = dec.range.transpose() * ghat;
    let c = dec.range.transpose() * b;
    Some(solve_reduced(&a, &c))
}

/// `min ‖x‖∞ s.t. a x = c` for `a` (r × m) of full row rank `r`, `c ∈ Rʳ`.
fn solve_reduced(a: &DMatrix<f64>, c: &DVector<f64>) -> (f64, DVector<f64>) {
    let (r, m) = a.shape();
    let mut x = DVector::zeros(m);
    if r == 0 || c.norm() == 0.0 {
        return (0.0, x);
    }
    let mut best: Option<(f64, DVector<f64>)> = None;
    for_each_normal(a, |_, y, h| {
        let v = y.dot(c).abs() / h;
        if best.as_ref().is_none_or(|(bv, _)| v > *bv) {
            best = Some((v, y.clone()));
        }
    });
    let Some((s, y)) = best else {
        return (0.0, x);
    };
    if s == 0.0 {
        return (0.0, x);
    }
    let sign_b = y.dot(c).signum();
    // Forced coordinates: x_j = S·sign(yᵀa_j)·sign(yᵀc) off the facet.
    let mut on_facet = Vec::new();
    let mut rest = c.clone();
    for j in 0..m {
        let col = a.column(j);
        let w = y.dot(&col);
        if w.abs() <= ONFACET_RTOL * col.norm() {
            on_facet.push(j);
        } else {
            x[j] = s * w.signum() * sign_b;
            rest -= col * x[j];
        }
    }
    if !on_facet.is_empty() {
        // The facet's columns span the hyperplane yᵀz = 0 (rank r − 1); solve
        // the same problem there, in its own orthonormal coordinates.
        let sub = a.select_columns(&on_facet);
        let dec = super::decomp::Decomposition::new(&sub);
        if dec.rank < r {
            let a2 = dec.range.transpose() * &sub;
            let c2 = dec.range.transpose() * &rest;
            let (_, x2) = solve_reduced(&a2, &c2);
            for (k, &j) in on_facet.iter().enumerate() {
                x[j] = x2[k];
            }
        } else {
            // Numerically ambiguous facet (a column just above the on-facet
            // tolerance): least-squares on the facet columns keeps a x = c.
            let x2 = dec.pinv * &rest;
            for (k, &j) in on_facet.iter().enumerate() {
                x[j] = x2[k];
            }
        }
    }
    (s, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The QR normal is the cofactor normal up to sign, and its volume the
    /// cofactor vector's norm, on random blocks (r = 5..8), dependent
    /// columns giving volume 0.
    #[test]
    fn qr_normals_equal_cofactor_normals() {
        let mut rnd = crate::util::test_rng(17u64);
        for trial in 0..400 {
            let r = 5 + trial % 4;
            let k = r - 1;
            let mut a = DMatrix::from_fn(r, k, |_, _| rnd());
            if trial % 9 == 0 {
                let c0 = a.column(0).into_owned();
                a.set_column(k - 1, &(c0 * 3.0));
            }
            let idx: Vec<usize> = (0..k).collect();
            let mut work = vec![0.0; r * k];
            let mut y = vec![0.0; r];
            let vol = normal_by_qr(a.as_slice(), r, &idx, &mut work, &mut y);
            // cofactors
            let mut cof = vec![0.0; r];
            let mut minor = vec![0.0; k * k];
            for (i, ci) in cof.iter_mut().enumerate() {
                for (rr, row) in (0..r).filter(|&row| row != i).enumerate() {
                    for c in 0..k {
                        minor[rr * k + c] = a[(row, c)];
                    }
                }
                *ci = if i % 2 == 0 { 1.0 } else { -1.0 } * det(&mut minor, k);
            }
            let norm = cof.iter().map(|x| x * x).sum::<f64>().sqrt();
            if trial % 9 == 0 {
                assert!(
                    vol <= 1e-12 * (1.0 + norm) || norm <= 1e-12,
                    "trial {trial}: {vol}"
                );
                continue;
            }
            assert!(
                (vol - norm).abs() <= 1e-10 * norm,
                "trial {trial}: volume {vol} vs {norm}"
            );
            let dot: f64 = y.iter().zip(&cof).map(|(p, q)| p * q / norm).sum();
            assert!(
                (dot.abs() - 1.0).abs() <= 1e-10,
                "trial {trial}: |y·ŷ| = {dot}"
            );
        }
    }

    #[test]
    fn det_small() {
        let mut a = vec![2.0, 1.0, 1.0, 3.0];
        assert!((det(&mut a, 2) - 5.0).abs() < 1e-15);
        let mut e: Vec<f64> = vec![];
        assert_eq!(det(&mut e, 0), 1.0);
        // closed forms (k ≤ 3) and elimination (k ≥ 4) against nalgebra's LU
        let mut rnd = crate::util::test_rng(3);
        for k in 1..=6 {
            for _ in 0..50 {
                let m = DMatrix::from_fn(k, k, |_, _| rnd());
                let mut rows: Vec<f64> = (0..k * k).map(|i| m[(i / k, i % k)]).collect();
                let want = m.determinant();
                assert!((det(&mut rows, k) - want).abs() < 1e-13, "k = {k}");
            }
        }
    }

    #[test]
    fn subsets_count() {
        let mut idx = vec![0, 1, 2];
        let mut n = 1;
        while next_subset(&mut idx, 6) {
            n += 1;
        }
        assert_eq!(n, 20);
    }

    #[test]
    fn one_dof_gauge() {
        // n = 1: S = |b| / Σ|ĝ_j|
        let g = DMatrix::from_row_slice(1, 3, &[1.0, -2.0, 0.5]);
        let b = DVector::from_vec(vec![1.75]);
        let (s, x) = gauge_solve(&g, &b).unwrap();
        assert!((s - 0.5).abs() < 1e-14);
        assert!(((&g * &x) - &b).norm() < 1e-14);
        assert!((x.amax() - s).abs() < 1e-14);
    }

    #[test]
    fn duplicate_columns_recover_bounded_x() {
        // Two antagonistic pairs along each axis (the two-link pulley shape).
        let g = DMatrix::from_row_slice(2, 4, &[1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0]);
        let b = DVector::from_vec(vec![0.6, -0.2]);
        let (s, x) = gauge_solve(&g, &b).unwrap();
        assert!((s - 0.3).abs() < 1e-14, "{s}");
        assert!(((&g * &x) - &b).norm() < 1e-14);
        assert!(x.amax() <= s + 1e-14);
    }
}
