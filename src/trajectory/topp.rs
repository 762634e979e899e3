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

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the polygon's x-extent by scanning x finely.
    #[test]
    fn projection_matches_a_scan() {
        let mut rnd = crate::util::test_rng(11u64);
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
