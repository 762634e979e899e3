//! Co-design metric: the minimum traversal time of a path, per design, so a
//! sweep over designs ranks them by how fast they move (CPU, rayon over
//! designs; each design is independent, so the parallel result equals the
//! serial one element by element).

use super::{solve, Config, MinTimeError, Problem};
use rayon::prelude::*;

/// Minimum traversal time (s) of every problem, in order; an infeasible
/// design is an `Err` naming why, never a number.
pub fn min_times(problems: &[Problem], cfg: &Config) -> Vec<Result<f64, MinTimeError>> {
    problems
        .par_iter()
        .map(|p| solve(p, cfg).map(|s| s.total_time))
        .collect()
}

/// Builds each problem with `build` and returns its minimum time: for sweeps
/// where the path depends on the design (inverse kinematics of new lengths).
pub fn min_times_with<D: Sync>(
    designs: &[D],
    cfg: &Config,
    build: impl Fn(&D) -> Result<Problem, MinTimeError> + Sync,
) -> Vec<Result<f64, MinTimeError>> {
    designs
        .par_iter()
        .map(|d| build(d).and_then(|p| solve(&p, cfg)).map(|s| s.total_time))
        .collect()
}

/// Indices of the feasible designs, fastest first (ties keep input order).
pub fn rank(times: &[Result<f64, MinTimeError>]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..times.len()).filter(|&i| times[i].is_ok()).collect();
    idx.sort_by(|&a, &b| {
        let (ta, tb) = (times[a].as_ref().unwrap(), times[b].as_ref().unwrap());
        ta.total_cmp(tb)
    });
    idx
}
