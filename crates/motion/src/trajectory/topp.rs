//! The two-variable LPs of TOPP-RA, solved exactly.
//!
//! Every LP the reachability analysis needs has the form "the smallest and
//! largest `x` such that some `u` satisfies rows `a u + b x ≤ c`" (the MVC and
//! the controllable sets), or "the interval of `u` at a fixed `x`" (the
//! forward pass). The first is the projection of a polygon onto the `x` axis:
//! eliminating `u` by Fourier–Motzkin — every pair of a lower bound
//! (`a_i < 0`) and an upper bound (`a_j > 0`) on `u` gives the 1-D row
//! `(a_j b_i − a_i b_j) x ≤ a_j c_i − a_i c_j`, rows with `a = 0` stay as they
//! are — gives the exact interval, the same as enumerating the polygon's
//! vertices, in `O(k²)` for `k` rows and without a pivoting rule.

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

/// Relative slack that separates rounding from real infeasibility: an
/// interval with `lo > hi` by at most `FEAS_RTOL · (1 + |lo| + |hi|)` is the
/// single point `(lo + hi)/2`.
pub const FEAS_RTOL: f64 = 1e-9;

fn close(lo: f64, hi: f64) -> Option<Interval> {
    if lo <= hi {
        Some(Interval { lo, hi })
    } else if lo - hi <= FEAS_RTOL * (1.0 + lo.abs() + hi.abs()) {
        let mid = 0.5 * (lo + hi);
        Some(Interval { lo: mid, hi: mid })
    } else {
        None
    }
}

/// Folds the 1-D row `k x ≤ r` into `[lo, hi]`; false when it fails for every `x`.
fn fold(k: f64, r: f64, lo: &mut f64, hi: &mut f64, scale: f64) -> bool {
    if k > 0.0 {
        *hi = hi.min(r / k);
    } else if k < 0.0 {
        *lo = lo.max(r / k);
    } else if r < -FEAS_RTOL * scale {
        return false;
    }
    true
}

/// `{x ∈ [x_lo, x_hi] : ∃u, a u + b x ≤ c for all rows}`, or `None` when empty.
pub fn x_interval(rows: &[[f64; 3]], x_lo: f64, x_hi: f64) -> Option<Interval> {
    let (mut lo, mut hi) = (x_lo, x_hi);
    for &[a, b, c] in rows {
        if a == 0.0 && !fold(b, c, &mut lo, &mut hi, c.abs() + b.abs()) {
            return None;
        }
    }
    for &[ai, bi, ci] in rows.iter().filter(|r| r[0] < 0.0) {
        for &[aj, bj, cj] in rows.iter().filter(|r| r[0] > 0.0) {
            let k = aj * bi - ai * bj;
            let r = aj * ci - ai * cj;
            let scale = (aj * ci).abs() + (ai * cj).abs();
            if !fold(k, r, &mut lo, &mut hi, scale) {
                return None;
            }
        }
    }
    close(lo, hi)
}

/// `{u : a u + b x ≤ c for all rows}` at a fixed `x`; `None` when empty.
/// Unbounded sides are `±∞`.
pub fn u_interval(rows: &[[f64; 3]], x: f64) -> Option<Interval> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for &[a, b, c] in rows {
        if !fold(a, c - b * x, &mut lo, &mut hi, c.abs() + (b * x).abs()) {
            return None;
        }
    }
    close(lo, hi)
}

/// The rows of `rows` that bound the polygon `{(u, x) : a u + b x ≤ c,
/// x_lo ≤ x ≤ x_hi}`; the others are redundant, and dropping them changes
/// neither [`x_interval`] nor [`u_interval`] on `[x_lo, x_hi]`.
///
/// Rows with `a > 0` bound `u` from above by the lines `(c − b x)/a`, rows
/// with `a < 0` from below: on `[x_lo, x_hi]` only the lines of the lower
/// (upper) envelope matter, found by walking the envelope from `x_lo`
/// ([`envelope`]); of the rows with `a = 0` (bounds on `x`) the tightest
/// on each side. `O(k·h)` for `k` rows and `h` envelope lines: what keeps the
/// `O(k²)` projection of [`x_interval`] cheap for Plant 2's 21 252 facet
/// rows (MATH.md §8). When the `a = 0` rows leave no `x` at all, every row
/// is kept, so the solver reports the infeasibility itself.
pub fn prune(rows: &[[f64; 3]], x_lo: f64, x_hi: f64) -> Vec<[f64; 3]> {
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return rows.to_vec();
    }
    // the tightest x ≥ … and x ≤ … among the rows with a = 0
    // (bound, row index)
    let mut lo_row: Option<(f64, usize)> = None;
    let mut hi_row: Option<(f64, usize)> = None;
    for (i, &[a, b, c]) in rows.iter().enumerate() {
        if a != 0.0 {
            continue;
        }
        let v = c / b;
        if b > 0.0 && hi_row.is_none_or(|(w, _)| v < w) {
            hi_row = Some((v, i));
        } else if b < 0.0 && lo_row.is_none_or(|(w, _)| v > w) {
            lo_row = Some((v, i));
        } else if b == 0.0 && c < -FEAS_RTOL * c.abs() {
            return rows.to_vec();
        }
    }
    let lo = lo_row.map_or(x_lo, |(v, _)| v.max(x_lo));
    let hi = hi_row.map_or(x_hi, |(v, _)| v.min(x_hi));
    if close(lo, hi).is_none() {
        return rows.to_vec();
    }
    // u ≤ (c − b x)/a for a > 0: line c/a − (b/a) x; the lower envelope.
    let upper: Vec<(f64, f64, usize)> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r[0] > 0.0)
        .map(|(i, &[a, b, c])| (-b / a, c / a, i))
        .collect();
    // u ≥ (c − b x)/a for a < 0: the upper envelope, the lower one of the negated lines.
    let lower: Vec<(f64, f64, usize)> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r[0] < 0.0)
        .map(|(i, &[a, b, c])| (b / a, -c / a, i))
        .collect();
    let mut keep: Vec<usize> = lo_row.into_iter().chain(hi_row).map(|(_, i)| i).collect();
    keep.extend(envelope(&upper, lo, hi));
    keep.extend(envelope(&lower, lo, hi));
    keep.sort_unstable();
    keep.dedup();
    keep.into_iter().map(|i| rows[i]).collect()
}

/// The lines `(slope, intercept, id)` of the lower envelope
/// `min_l (intercept_l + slope_l x)` on `[x_lo, x_hi]`, by their ids: from the
/// lowest line at `x_lo` (on a tie the one of least slope, which stays lowest
/// to the right), each next line is the one of smaller slope that crosses the
/// current one first. Slopes fall at every step, so at most one step per line.
fn envelope(lines: &[(f64, f64, usize)], x_lo: f64, x_hi: f64) -> Vec<usize> {
    let value = |l: &(f64, f64, usize), x: f64| l.1 + l.0 * x;
    let Some(mut cur) = lines.iter().min_by(|p, q| {
        value(p, x_lo)
            .total_cmp(&value(q, x_lo))
            .then(p.0.total_cmp(&q.0))
    }) else {
        return Vec::new();
    };
    let mut x = x_lo;
    let mut out = vec![cur.2];
    loop {
        let mut next: Option<(f64, &(f64, f64, usize))> = None;
        for l in lines.iter().filter(|l| l.0 < cur.0) {
            // where l meets cur; before x only by rounding (cur is lowest at x)
            let xs = ((l.1 - cur.1) / (cur.0 - l.0)).max(x);
            if xs.is_nan() {
                continue;
            }
            let better = match next {
                None => true,
                Some((bx, b)) => xs < bx || (xs == bx && l.0 < b.0),
            };
            if better {
                next = Some((xs, l));
            }
        }
        match next {
            Some((xs, l)) if xs <= x_hi => {
                x = xs;
                cur = l;
                out.push(l.2);
            }
            _ => return out,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pruning keeps the polygon: the same x-extent and the same u-interval
    /// at many x, on random row sets with many redundant rows.
    #[test]
    fn pruned_rows_give_the_same_intervals() {
        let mut rnd = taut_core::util::test_rng(5u64);
        let mut dropped = 0;
        for case in 0..300 {
            let k = 4 + case % 60;
            let mut rows: Vec<[f64; 3]> = (0..k).map(|_| [rnd(), rnd(), rnd() + 0.9]).collect();
            if case % 7 == 0 {
                rows.push([0.0, 1.0, 3.0 + rnd()]); // x ≤ …
                rows.push([0.0, -1.0, 0.5 + rnd()]); // x ≥ …
            }
            let kept = prune(&rows, -10.0, 10.0);
            dropped += rows.len() - kept.len();
            let a = x_interval(&rows, -10.0, 10.0);
            let b = x_interval(&kept, -10.0, 10.0);
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert!(
                        (a.lo - b.lo).abs() < 1e-9 && (a.hi - b.hi).abs() < 1e-9,
                        "{a:?} {b:?}"
                    );
                }
                other => panic!("case {case}: {other:?}"),
            }
            for j in 0..=200 {
                let x = -10.0 + 0.1 * j as f64;
                let (p, q) = (u_interval(&rows, x), u_interval(&kept, x));
                match (p, q) {
                    (None, None) => {}
                    (Some(p), Some(q)) => {
                        let same =
                            |v: f64, w: f64| v == w || (v - w).abs() < 1e-9 * (1.0 + v.abs());
                        assert!(
                            same(p.lo, q.lo) && same(p.hi, q.hi),
                            "case {case} x {x}: {p:?} {q:?}"
                        );
                    }
                    other => panic!("case {case} x {x}: {other:?}"),
                }
            }
        }
        assert!(
            dropped > 1000,
            "the random sets have redundant rows: {dropped}"
        );
    }

    /// Brute force: the polygon's x-extent by scanning x finely.
    #[test]
    fn projection_matches_a_scan() {
        let mut rnd = taut_core::util::test_rng(11u64);
        for _ in 0..200 {
            let rows: Vec<[f64; 3]> = (0..6).map(|_| [rnd(), rnd(), rnd() + 0.8]).collect();
            let exact = x_interval(&rows, -10.0, 10.0);
            let k = 20000;
            let feasible: Vec<f64> = (0..=k)
                .map(|i| -10.0 + 20.0 * i as f64 / k as f64)
                .filter(|&x| u_interval(&rows, x).is_some_and(|iv| iv.lo <= iv.hi))
                .collect();
            match exact {
                None => assert!(feasible.is_empty()),
                Some(iv) if feasible.is_empty() => {
                    assert!(iv.hi - iv.lo < 2e-3, "{iv:?} missed by the scan")
                }
                Some(iv) => {
                    let (lo, hi) = (feasible[0], *feasible.last().unwrap());
                    assert!(
                        (lo - iv.lo).abs() < 2e-3 && (hi - iv.hi).abs() < 2e-3,
                        "{iv:?} vs [{lo}, {hi}]"
                    );
                }
            }
        }
    }
}
