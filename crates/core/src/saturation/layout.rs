//! The layout kernel: one configuration's facet data computed once for all
//! candidate tendons of a `[layouts]` study, and each layout's [`Prepared`]
//! picked and summed from it (MATH.md §6.5.1).
//!
//! At one configuration every layout's `G` is a choice of the same
//! candidate columns `g_j`. A facet normal of a layout is the normal `y_F`
//! of an `(n−1)`-subset `F` of its columns (MATH.md §4), so it is one of the
//! `C(K, n−1)` normals of the `K` candidates; what the layout adds is only
//! the sums over its own columns: `h_F = Σ_{j∈L} |y_Fᵀĝ_j|` and
//! `o_F = Σ_{j∈L} y_Fᵀĝ_j / h_F` (`G t_d = Σ ĝ_j`). [`LayoutTable`] holds,
//! per configuration, the unit normals, their projections `y_Fᵀĝ_j` on every
//! candidate and each candidate's `g_j g_jᵀ` (the rank test);
//! [`LayoutTable::prepare`] assembles a layout from them with a few table
//! reads per facet instead of an SVD and a facet enumeration.
//!
//! **Not the same bits.** The per-layout path ([`super::small`]) works in
//! the layout's own SVD basis; here the normals are taken in torque space
//! directly. Both are the same facets of the same zonotope, so the values
//! agree to rounding; the layout kernel answers only where that rounding
//! stays far below [`KERNEL_RTOL`], and returns `None` (the caller then
//! prepares the layout itself) elsewhere:
//! - where the layout may not have full row rank: with `M = G_L G_Lᵀ =
//!   Σ_{j∈L} g_j g_jᵀ`, `σ_min²/σ_max² ≥ det M / (trace M)ⁿ`; the kernel
//!   needs that bound above [`RANK_MARGIN`] (σ ratio `≥ 10⁻⁶`, a thousand
//!   times the SVD's [`super::decomp::RANK_RTOL`]; `det M`'s rounding is
//!   `~ε (trace M)ⁿ`), so both paths see full rank (and every torque in
//!   range);
//! - where a normal is ill-conditioned: `0 < ‖y_F‖ < COND_MIN · Π‖ĝ_j‖`
//!   (nearly parallel columns; both paths skip `‖y_F‖ ≤ 10⁻¹⁰ Π‖ĝ_j‖`, and
//!   between the two the normal's direction carries rounding of `ε/‖y_F‖`);
//! - where some `|o_F|` lies in `[1 −` [`SLACK_BAND`]`, 1 −` [`ZERO_ABOVE`]`)`:
//!   there the factors `1 ± o_F` of α\*'s facet bounds would amplify the
//!   rounding, and near `1 −` [`super::ALPHA_ZERO_TOL`] the zero test of
//!   α\* could go the other way. Above the band (`S∞(0) = 1` to rounding,
//!   a layout that cannot be pretensioned) both paths give α\* = 0: the
//!   offsets of the two differ by `~m ε ≪ 10⁻¹³`.
//!
//! Elsewhere `|o_F| ≤ 1` and every sum has at most 16 terms, so the values
//! differ by a few ulps relative to the point's scale (S∞, worst case) or
//! to `1 − |o_F| ≥ 10⁻⁶` (α\*): the tests in this module measure below
//! 1e-11 relative on random layouts. The bounded search
//! (`taut_rank::search`) uses the kernel only for its coarse bounds, which
//! it widens by [`KERNEL_RTOL`]; every published value comes from the
//! per-layout path, bit-identical to an exhaustive run.

use super::decomp::RANGE_RTOL;
use super::gauge::{Facets, FACET_RTOL};
use super::{small, Method, Prepared};
use crate::model::AnyNetwork;
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// How far apart (relative, `· max(1, |x|)`) a value of the kernel and of
/// the per-layout path may be: what the bounded search widens the
/// kernel's bounds by (module docs: measured differences are below 1e-11).
pub const KERNEL_RTOL: f64 = 1e-6;
/// Smallest `det(G Gᵀ)/trace(G Gᵀ)ⁿ` the kernel takes as full row rank.
pub const RANK_MARGIN: f64 = 1e-12;
/// Smallest `‖y_F‖/Π‖ĝ_j‖` of a normal the kernel uses (below it, but above
/// zero, it hands the layout back).
pub const COND_MIN: f64 = 1e-4;
/// The kernel hands a layout back where some `|o_F|` is in
/// `[1 − SLACK_BAND, 1 − ZERO_ABOVE)`.
pub const SLACK_BAND: f64 = 1e-6;
/// Above `1 − ZERO_ABOVE` an `|o_F|` is 1 for both paths' α\* zero test
/// (`ALPHA_ZERO_TOL` less the offsets' largest rounding difference).
pub const ZERO_ABOVE: f64 = super::ALPHA_ZERO_TOL - 1e-13;
/// Most coordinates (the normals' closed forms).
pub const MAX_N: usize = small::MAX_N;
/// Facet normals summed side by side.
const GROUP: usize = 8;
/// Most bytes of tables one thread keeps before it starts over.
const MAX_TABLE_BYTES: usize = 64 << 20;

/// `C(x, k)` for `x < rows`, `k ≤ MAX_N`, as a table.
#[derive(Clone, Debug)]
struct Binomials {
    t: Vec<[usize; MAX_N + 1]>,
}

impl Binomials {
    fn new(rows: usize) -> Binomials {
        let mut t = vec![[0usize; MAX_N + 1]; rows + 1];
        for x in 0..=rows {
            t[x][0] = 1;
            for k in 1..=MAX_N {
                t[x][k] = if x == 0 {
                    0
                } else {
                    t[x - 1][k - 1] + t[x - 1][k]
                };
            }
        }
        Binomials { t }
    }

    fn c(&self, x: usize, k: usize) -> usize {
        self.t[x][k]
    }

    /// The colex rank of the ascending subset `s` among the `|s|`-subsets.
    fn rank(&self, s: &[usize]) -> usize {
        s.iter().enumerate().map(|(i, &x)| self.t[x][i + 1]).sum()
    }
}

/// Calls `f` with every ascending `k`-subset of `items` (`k ≤ MAX_N`).
fn for_each_subset(items: &[usize], k: usize, mut f: impl FnMut(&[usize])) {
    let m = items.len();
    if k > m {
        return;
    }
    let mut pos = [0usize; MAX_N];
    for (i, p) in pos.iter_mut().enumerate().take(k) {
        *p = i;
    }
    let mut s = [0usize; MAX_N];
    loop {
        for i in 0..k {
            s[i] = items[pos[i]];
        }
        f(&s[..k]);
        // the rightmost position that can still move right
        let Some(i) = (0..k).rev().find(|&i| pos[i] < m - k + i) else {
            return;
        };
        pos[i] += 1;
        for j in i + 1..k {
            pos[j] = pos[j - 1] + 1;
        }
    }
}

fn det2x2(a: &[f64], b: &[f64], r: [usize; 2]) -> f64 {
    a[r[0]] * b[r[1]] - a[r[1]] * b[r[0]]
}

fn det3x3(a: &[f64], b: &[f64], c: &[f64], r: [usize; 3]) -> f64 {
    a[r[0]] * det2x2(b, c, [r[1], r[2]]) - b[r[0]] * det2x2(a, c, [r[1], r[2]])
        + c[r[0]] * det2x2(a, b, [r[1], r[2]])
}

/// `out[..w] = Σ_{c∈cols} rows[c·w..(c+1)·w]`, in `cols` order.
fn sum_rows(rows: &[f64], w: usize, cols: &[usize], out: &mut [f64]) {
    /// A width known to the compiler keeps the sums in registers.
    fn fixed<const W: usize>(rows: &[f64], cols: &[usize], out: &mut [f64]) {
        let mut acc = [0.0; W];
        for &c in cols {
            let r: &[f64; W] = rows[c * W..(c + 1) * W].try_into().expect("W entries");
            for i in 0..W {
                acc[i] += r[i];
            }
        }
        out[..W].copy_from_slice(&acc);
    }
    match w {
        1 => fixed::<1>(rows, cols, out),
        2 => fixed::<2>(rows, cols, out),
        3 => fixed::<3>(rows, cols, out),
        4 => fixed::<4>(rows, cols, out),
        9 => fixed::<9>(rows, cols, out),
        _ => fixed::<16>(rows, cols, out),
    }
}

/// The first three of the rows `0..4` other than `i`, ascending.
fn without(i: usize) -> [usize; 3] {
    let mut r = [0; 3];
    for (slot, x) in r.iter_mut().zip((0..4).filter(|&x| x != i)) {
        *slot = x;
    }
    r
}

/// `det` of the symmetric `n × n` matrix `m` (row-major, n ≤ 4).
fn det_sym(n: usize, m: &[f64]) -> f64 {
    let col = |j: usize| -> [f64; MAX_N] {
        let mut c = [0.0; MAX_N];
        for (i, v) in c.iter_mut().enumerate().take(n) {
            *v = m[i * n + j];
        }
        c
    };
    match n {
        1 => m[0],
        2 => det2x2(&col(0), &col(1), [0, 1]),
        3 => det3x3(&col(0), &col(1), &col(2), [0, 1, 2]),
        _ => {
            let (a, b, c, d) = (col(0), col(1), col(2), col(3));
            let mut det = 0.0;
            for (i, sign) in [(0, 1.0), (1, -1.0), (2, 1.0), (3, -1.0)] {
                det += sign * a[i] * det3x3(&b, &c, &d, without(i));
            }
            det
        }
    }
}

/// The normal of the `n − 1` columns `cols` in `Rⁿ`: the signed cofactors
/// `y_i = (−1)^i det(cols without row i)` (MATH.md §4.1).
fn normal(n: usize, cols: &[&[f64]], y: &mut [f64]) {
    match n {
        1 => y[0] = 1.0,
        2 => {
            y[0] = cols[0][1];
            y[1] = -cols[0][0];
        }
        3 => {
            for (i, sign) in [(0, 1.0), (1, -1.0), (2, 1.0)] {
                let r = without(i);
                y[i] = sign * det2x2(cols[0], cols[1], [r[0], r[1]]);
            }
        }
        _ => {
            for (i, sign) in [(0, 1.0), (1, -1.0), (2, 1.0), (3, -1.0)] {
                y[i] = sign * det3x3(cols[0], cols[1], cols[2], without(i));
            }
        }
    }
}

/// One configuration's facet data for every candidate column (module docs).
#[derive(Clone, Debug)]
pub struct LayoutTable {
    n: usize,
    k: usize,
    bin: Binomials,
    /// `g_j g_jᵀ` per candidate, `n × n` row-major (unscaled `G`: the
    /// SVD's rank test is on `G`).
    outer: Vec<f64>,
    /// Unit normal per `(n−1)`-subset (`n` entries each), colex order.
    normals: Vec<f64>,
    /// `‖y_F‖ / Π_{j∈F} ‖ĝ_j‖` of the unnormalised normal (0: degenerate).
    cond: Vec<f64>,
    /// `y_Fᵀ ĝ_j` per `(n−1)`-subset, `k` entries each.
    proj: Vec<f64>,
    /// `Ĝ` (column-major `n × k`).
    ghat: Vec<f64>,
    fy: Vec<f64>,
}

impl LayoutTable {
    /// The table of the candidate columns `g` (column-major `n × k`) with
    /// yields `fy`; `None` beyond [`MAX_N`] coordinates.
    pub fn new(g: &[f64], n: usize, fy: &[f64]) -> Option<LayoutTable> {
        let k = fy.len();
        if !(1..=MAX_N).contains(&n) || g.len() != n * k {
            return None;
        }
        let bin = Binomials::new(k);
        let col = |j: usize| &g[j * n..(j + 1) * n];
        let ghat: Vec<f64> = (0..k)
            .flat_map(|j| col(j).iter().map(move |x| x * fy[j] / 2.0))
            .collect();
        let hat = |j: usize| &ghat[j * n..(j + 1) * n];
        let outer: Vec<f64> = (0..k)
            .flat_map(|j| {
                let c = col(j);
                (0..n * n).map(move |e| c[e / n] * c[e % n])
            })
            .collect();
        let all: Vec<usize> = (0..k).collect();
        let faces = bin.c(k, n - 1);
        let (mut normals, mut cond, mut proj) =
            (vec![0.0; faces * n], vec![0.0; faces], vec![0.0; faces * k]);
        let mut y = [0.0; MAX_N];
        for_each_subset(&all, n - 1, |f| {
            let i = bin.rank(f);
            let cols: Vec<&[f64]> = f.iter().map(|&j| hat(j)).collect();
            normal(n, &cols, &mut y[..n]);
            let len = y[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            let scale: f64 = f
                .iter()
                .map(|&j| hat(j).iter().map(|v| v * v).sum::<f64>().sqrt())
                .product();
            if !(len > 0.0 && scale > 0.0) {
                return; // degenerate: cond stays 0
            }
            cond[i] = len / scale;
            for (d, v) in normals[i * n..(i + 1) * n].iter_mut().zip(&y[..n]) {
                *d = v / len;
            }
            let u = &normals[i * n..(i + 1) * n];
            for j in 0..k {
                proj[i * k + j] = u.iter().zip(hat(j)).map(|(a, b)| a * b).sum();
            }
        });
        Some(LayoutTable {
            n,
            k,
            bin,
            outer,
            normals,
            cond,
            proj,
            ghat,
            fy: fy.to_vec(),
        })
    }

    fn bytes(&self) -> usize {
        8 * (self.outer.len()
            + self.normals.len()
            + self.cond.len()
            + self.proj.len()
            + self.ghat.len()
            + self.fy.len())
    }

    /// The [`Prepared`] of the layout of columns `cols` (ascending indices
    /// into the candidates), or `None` where the kernel does not answer
    /// (module docs; then prepare the layout's own `G`). It carries the
    /// facets only: `ls_offset`, `ls_matrix` and `perp` are empty (full row
    /// rank), so only metrics that read no least-squares data take it.
    pub fn prepare(&self, cols: &[usize]) -> Option<Prepared> {
        let (n, m, k) = (self.n, cols.len(), self.k);
        if m < n || !small::fits(n, m) || cols.iter().any(|&c| c >= k) {
            return None;
        }
        debug_assert!(cols.windows(2).all(|w| w[0] < w[1]), "ascending columns");
        let mut gram = [0.0; MAX_N * MAX_N];
        sum_rows(&self.outer, n * n, cols, &mut gram);
        let trace: f64 = (0..n).map(|i| gram[i * n + i]).sum();
        // G_L t_d = Σ ĝ_j: each offset is `y_Fᵀ` of it over `h_F`
        let mut gtd = [0.0; MAX_N];
        sum_rows(&self.ghat, n, cols, &mut gtd);
        if !(det_sym(n, &gram[..n * n]) > RANK_MARGIN * trace.powi(n as i32)) {
            return None;
        }
        let mut facets = Facets {
            n,
            normals: Vec::with_capacity(self.bin.c(m, n - 1) * n),
            offsets: Vec::with_capacity(self.bin.c(m, n - 1)),
        };
        // The layout's normals, eight at a time with their sums `h_F` side
        // by side (so the sums do not wait on each other).
        let (mut group, mut len, mut back) = ([0usize; GROUP], 0, false);
        for_each_subset(cols, n - 1, |f| {
            let i = self.bin.rank(f);
            let c = self.cond[i];
            if back || c <= FACET_RTOL {
                return; // degenerate in both paths
            }
            back = c < COND_MIN;
            group[len] = i;
            len += 1;
            if len == GROUP {
                back |= !self.push_facets(cols, &gtd, &group, &mut facets);
                len = 0;
            }
        });
        if back || !self.push_facets(cols, &gtd, &group[..len], &mut facets) {
            return None;
        }
        let fy = cols.iter().map(|&c| self.fy[c]);
        let mean_fy = fy.clone().sum::<f64>() / m as f64;
        Some(Prepared {
            n,
            m,
            rank: n,
            method: Method::Facets,
            facets,
            nullspace: None,
            ls_offset: Vec::new(),
            ls_matrix: Vec::new(),
            perp: Vec::new(),
            // σ_max ≤ √trace; the range test is not taken at full rank
            range_abs_tol: RANGE_RTOL * trace.sqrt() * mean_fy,
            min_yield: fy.fold(f64::INFINITY, f64::min),
        })
    }

    /// Adds the facets of the normals `faces` (table indices) to `facets`:
    /// `c̃ = y/h`, `o = yᵀ(G_L t_d)/h` with `h = Σ_{j∈cols} |yᵀĝ_j|`;
    /// `false` where an offset falls in the band the kernel hands back.
    fn push_facets(
        &self,
        cols: &[usize],
        gtd: &[f64],
        faces: &[usize],
        facets: &mut Facets,
    ) -> bool {
        let (n, k) = (self.n, self.k);
        let mut h = [0.0; GROUP];
        for &j in cols {
            for (h, &i) in h.iter_mut().zip(faces) {
                *h += self.proj[i * k + j].abs();
            }
        }
        for (&i, &h) in faces.iter().zip(&h) {
            if !(h > 0.0) {
                continue;
            }
            let y = &self.normals[i * n..(i + 1) * n];
            let o = y.iter().zip(gtd).map(|(a, b)| a * b).sum::<f64>() / h;
            if (1.0 - SLACK_BAND..1.0 - ZERO_ABOVE).contains(&o.abs()) {
                return false;
            }
            facets.normals.extend(y.iter().map(|v| v / h));
            facets.offsets.push(o);
        }
        true
    }
}

/// The layout kernel of a layout space: the network with every candidate
/// (its columns are each layout's), shared by every window of the space.
#[derive(Debug)]
pub struct LayoutKernel {
    id: u64,
    full: AnyNetwork,
    fy: Vec<f64>,
}

impl LayoutKernel {
    /// The kernel of `full`, the network whose tendons are every layout's
    /// candidates (a layout's columns are indices into them); `None` where
    /// the kernel does not serve it (more than [`MAX_N`] coordinates, or
    /// tendons with a lower force limit).
    pub fn new(full: AnyNetwork) -> Option<LayoutKernel> {
        if !(1..=MAX_N).contains(&full.n()) || full.force_min().iter().any(|&f| f != 0.0) {
            return None;
        }
        static NEXT: AtomicU64 = AtomicU64::new(0);
        Some(LayoutKernel {
            id: NEXT.fetch_add(1, Ordering::Relaxed),
            fy: full.yields(),
            full,
        })
    }

    /// The layout of columns `cols` at configuration `q`, from this thread's
    /// table of `q` (built on first use); `None` where the kernel does not
    /// answer ([`LayoutTable::prepare`]), or the candidates' `G` is not
    /// defined at `q` (a zero-length candidate).
    pub fn prepare(&self, cols: &[usize], q: &[f64]) -> Option<Prepared> {
        let mut key = TableKey([0u64; MAX_N + 1]);
        key.0[0] = self.id;
        for (k, v) in key.0[1..].iter_mut().zip(q) {
            *k = v.to_bits();
        }
        TABLES.with_borrow_mut(|t| {
            if !t.map.contains_key(&key) {
                let table = self
                    .full
                    .coupling(q)
                    .ok()
                    .and_then(|g| LayoutTable::new(g.as_slice(), self.full.n(), &self.fy));
                t.bytes += table.as_ref().map_or(0, LayoutTable::bytes);
                if t.bytes > MAX_TABLE_BYTES {
                    t.map.clear();
                    t.bytes = table.as_ref().map_or(0, LayoutTable::bytes);
                }
                t.map.insert(key, table);
            }
            let p = t.map[&key].as_ref()?.prepare(cols);
            if p.is_some() {
                t.answered(self.id);
            }
            p
        })
    }

    /// How many layouts × configurations the kernel has answered so far,
    /// over this thread and every thread of rayon's pool (where the CPU
    /// engine evaluates).
    pub fn answered(&self) -> u64 {
        let take = || {
            TABLES.with_borrow(|t| {
                t.answered
                    .iter()
                    .find(|(id, _)| *id == self.id)
                    .map_or(0, |(_, c)| *c)
            })
        };
        let pool: u64 = rayon::broadcast(|_| take()).into_iter().sum();
        // the caller's thread, when it is not one of the pool's
        pool + rayon::current_thread_index().map_or_else(take, |_| 0)
    }
}

impl Drop for LayoutKernel {
    /// Frees the tables this kernel's evaluations left in this thread and
    /// in rayon's pool (a long-lived process, the explorer or Python, would
    /// keep them until the next kernel filled the threads' caches).
    fn drop(&mut self) {
        let id = self.id;
        let forget = || {
            TABLES.with_borrow_mut(|t| {
                t.map.retain(|k, table| {
                    let keep = k.0[0] != id;
                    if !keep {
                        t.bytes -= table.as_ref().map_or(0, LayoutTable::bytes);
                    }
                    keep
                });
                t.answered.retain(|(i, _)| *i != id);
            })
        };
        rayon::broadcast(|_| forget());
        if rayon::current_thread_index().is_none() {
            forget();
        }
    }
}

/// A kernel's id and a configuration's bits.
#[derive(Clone, Copy, PartialEq, Eq)]
struct TableKey([u64; MAX_N + 1]);

impl std::hash::Hash for TableKey {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        for w in self.0 {
            h.write_u64(w); // whole words (a slice's Hash writes bytes)
        }
    }
}

/// The tables a thread has built, by kernel and configuration.
#[derive(Default)]
struct Tables {
    map: HashMap<
        TableKey,
        Option<LayoutTable>,
        std::hash::BuildHasherDefault<crate::model::columns::WordHasher>,
    >,
    bytes: usize,
    /// Layouts answered per kernel id.
    answered: Vec<(u64, u64)>,
}

impl Tables {
    fn answered(&mut self, id: u64) {
        match self.answered.iter_mut().find(|(i, _)| *i == id) {
            Some((_, c)) => *c += 1,
            None => self.answered.push((id, 1)),
        }
    }
}

thread_local! {
    static TABLES: RefCell<Tables> = RefCell::default();
}

/// A window of a layout space evaluated through the kernel: the kernel and
/// each network's columns (its tendons' indices among the candidates).
#[derive(Clone, Debug)]
pub struct LayoutColumns {
    pub kernel: Arc<LayoutKernel>,
    pub columns: Vec<Vec<usize>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift), uniform in `[-1, 1)`.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        if a == b {
            0.0
        } else {
            (a - b).abs() / a.abs().max(b.abs()).max(1.0)
        }
    }

    /// The kernel's layouts against each layout's own `G` prepared by the
    /// per-layout path: S∞ at random torques, the worst case and α* over a
    /// random box, on random candidates (n = 1…4, up to 12 of them) and
    /// random subsets; the kernel must answer for most of them.
    #[test]
    fn layouts_from_the_table_match_their_own_prepared() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut answered, mut tried, mut worst) = (0, 0, 0.0f64);
        for case in 0..400 {
            let n = 1 + case % 4;
            let k = n + 2 + case % 9;
            let g: Vec<f64> = (0..n * k).map(|_| rng.next()).collect();
            let fy: Vec<f64> = (0..k).map(|_| 50.0 + 50.0 * rng.next()).collect();
            let table = LayoutTable::new(&g, n, &fy).expect("n ≤ 4");
            for _ in 0..4 {
                let cols: Vec<usize> = (0..k).filter(|_| rng.next() > -0.2).collect();
                tried += 1;
                let Some(p) = table.prepare(&cols) else {
                    continue;
                };
                answered += 1;
                let gl: Vec<f64> = cols
                    .iter()
                    .flat_map(|&c| g[c * n..(c + 1) * n].iter().copied())
                    .collect();
                let fl: Vec<f64> = cols.iter().map(|&c| fy[c]).collect();
                let own = Prepared::from_col_major(&gl, n, cols.len(), &fl);
                assert_eq!(own.rank, n, "the kernel answered a rank-deficient layout");
                let scale = 30.0 * rng.next();
                let tau: Vec<f64> = (0..n).map(|_| scale * rng.next()).collect();
                let half: Vec<f64> = (0..n).map(|_| (scale * rng.next()).abs()).collect();
                let pairs = [
                    (p.s_inf(&tau).unwrap(), own.s_inf(&tau).unwrap()),
                    (
                        p.worst_case(&tau, &half).unwrap(),
                        own.worst_case(&tau, &half).unwrap(),
                    ),
                    (p.alpha(&tau, &half), own.alpha(&tau, &half)),
                    (
                        p.margin(p.s_inf(&tau).unwrap()),
                        own.margin(own.s_inf(&tau).unwrap()),
                    ),
                ];
                for (a, b) in pairs {
                    assert!(
                        rel(a, b) < 1e-11,
                        "n {n}, columns {cols:?}: kernel {a} against {b}"
                    );
                    worst = worst.max(rel(a, b));
                }
            }
        }
        assert!(
            answered * 10 >= tried * 7,
            "the kernel answered {answered} of {tried} layouts"
        );
        eprintln!(
            "layout kernel: {answered}/{tried} answered, largest relative difference {worst:e}"
        );
    }

    /// Where the layout's `G` has lower rank (a repeated column, too few
    /// columns, a zero column only) or cannot be pretensioned near the
    /// zero test's edge, the kernel hands the layout back.
    #[test]
    fn rank_deficient_and_few_columns_are_handed_back() {
        // columns: e1, 2·e1, e2, 0 (n = 2)
        let g = [1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let t = LayoutTable::new(&g, 2, &[10.0; 4]).unwrap();
        assert!(t.prepare(&[0, 1]).is_none(), "parallel columns");
        assert!(t.prepare(&[0, 3]).is_none(), "a zero column");
        assert!(t.prepare(&[2]).is_none(), "fewer columns than n");
        let p = t.prepare(&[0, 2]).expect("e1, e2 have full rank");
        // e1, e2 cannot be pretensioned: S∞(0) = 1 and α* = 0, as on their own G
        assert_eq!(p.alpha(&[1.0, 1.0], &[0.0, 0.0]), 0.0);
        let own = Prepared::from_col_major(&[1.0, 0.0, 0.0, 1.0], 2, 2, &[10.0; 2]);
        assert_eq!(own.alpha(&[1.0, 1.0], &[0.0, 0.0]), 0.0);
        assert!(
            LayoutTable::new(&[0.0; 10], 5, &[1.0; 2]).is_none(),
            "n = 5"
        );
    }

    /// A kernel builds its table per configuration once per thread, counts
    /// what it answered, and takes its tables with it when dropped.
    #[test]
    fn a_kernel_caches_per_configuration_and_frees_its_tables() {
        let net = AnyNetwork::Planar(crate::model::builtin::plant1(0.5, 1.0, 100.0));
        let m = net.m();
        let kernel = LayoutKernel::new(net).expect("4 coordinates");
        let id = kernel.id;
        let held = || TABLES.with_borrow(|t| t.map.keys().filter(|k| k.0[0] == id).count());
        let q = [0.3, -0.4, 2.2, 1.9];
        let all: Vec<usize> = (0..m).collect();
        let answers = (0..3)
            .filter(|_| kernel.prepare(&all, &q).is_some())
            .count() as u64;
        assert_eq!(
            answers, 3,
            "Plant 1's own tendons at a generic configuration"
        );
        assert_eq!(held(), 1, "one table for one configuration");
        assert_eq!(kernel.answered(), answers);
        drop(kernel);
        assert_eq!(held(), 0);
    }

    #[test]
    fn colex_ranks_are_a_bijection() {
        let b = Binomials::new(9);
        for k in 0..=4 {
            let mut seen = vec![false; b.c(9, k)];
            let all: Vec<usize> = (0..9).collect();
            for_each_subset(&all, k, |s| {
                let r = b.rank(s);
                assert!(!seen[r], "{s:?} ranked twice");
                seen[r] = true;
            });
            assert!(seen.iter().all(|&x| x), "k = {k}");
        }
    }
}
