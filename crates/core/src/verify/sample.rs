//! Which points `taut verify` checks: a sample drawn with a small generator
//! of its own, so the same seed gives the same points on every machine.

/// SplitMix64: a small deterministic generator (the same points for the
/// same seed on every machine).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0), without modulo bias.
    fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let v = self.next();
            if v < zone {
                return v % n;
            }
        }
    }
}

/// `count` distinct points of `0..total`, sorted (all of them when `count ≥ total`).
pub fn sample_points(total: u64, count: u64, seed: u64) -> Vec<u64> {
    if count >= total {
        return (0..total).collect();
    }
    let mut rng = SplitMix(seed);
    // Floyd's algorithm: exactly `count` distinct values.
    let mut set = std::collections::BTreeSet::new();
    for j in total - count..total {
        let t = rng.below(j + 1);
        if !set.insert(t) {
            set.insert(j);
        }
    }
    set.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_distinct_sorted_and_reproducible() {
        let a = sample_points(1000, 100, 7);
        assert_eq!(a.len(), 100);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        assert!(a.iter().all(|&p| p < 1000));
        assert_eq!(a, sample_points(1000, 100, 7));
        assert_ne!(a, sample_points(1000, 100, 8));
        assert_eq!(sample_points(5, 10, 1), vec![0, 1, 2, 3, 4]);
    }
}
