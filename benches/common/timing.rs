//! Timing shared by the per-call benchmarks (`saturation`, `prepare`).

use std::time::Instant;

/// Median seconds per call of `f` over 5 timed batches of `iters` calls.
pub fn time_per_call(iters: usize, mut f: impl FnMut(usize)) -> f64 {
    for i in 0..iters.min(100) {
        f(i);
    }
    let mut v: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            for i in 0..iters {
                f(i);
            }
            t.elapsed().as_secs_f64() / iters as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[2]
}
