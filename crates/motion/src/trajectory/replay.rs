//! Verification by simulation (MATH.md §8): integrate the forward dynamics
//! `M q̈ + V q̇ + g = G(q) t(t)` with RK4 under the computed tensions, open
//! loop, and compare with the planned motion.
//!
//! The tension signal on step `i` is linear in time between the planned
//! tensions at `s_i` and `s_{i+1}`: a convex combination of admissible
//! tensions, so it stays inside the bounds (a box) at every instant. Away from
//! switching points it is an `O(Δ²)` interpolation of what the plan asks for;
//! at a switching point (where `u` jumps) the step that crosses it blends the
//! two phases, an `O(Δ)` error on one step. The smooth motion
//! ([`super::smooth`]) is replayed the same way between its dense samples,
//! with no such step: its tensions are continuous.

use super::smooth::SmoothSolution;
use super::{MinTimeError, Problem, Solution};
use nalgebra::DVector;
use taut_core::model::AnyNetwork;

/// The outcome of a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// Largest distance between the simulated and the planned tracking
    /// points ([`AnyNetwork::tracking_points`]: chain tips, 3-D bar ends) at
    /// the grid points (m).
    pub tip_error_max: f64,
    /// That distance at the end of the path (m).
    pub tip_error_end: f64,
    /// Largest `|q − q_plan|` at the grid points (rad; m for a free 3-D
    /// bar's position).
    pub q_error_max: f64,
    /// Length of the planned trace of the tracking points (m).
    pub path_length: f64,
    /// Largest violation of the tension bounds by the replayed signal (N):
    /// rounding only, since the signal interpolates admissible grid tensions.
    pub tension_excess: f64,
}

/// Largest distance between the tracking points of `a` and `b`.
fn tracking_distance(net: &AnyNetwork, a: &[f64], b: &[f64]) -> f64 {
    net.tracking_points(a)
        .iter()
        .zip(net.tracking_points(b))
        .map(|(p, q)| p.distance(q))
        .fold(0.0, f64::max)
}

/// Replays `sol` with `substeps` RK4 steps per grid step.
pub fn replay(problem: &Problem, sol: &Solution, substeps: usize) -> Result<Replay, MinTimeError> {
    let plan = Plan {
        s: &sol.s,
        time: &sol.time,
        q: &sol.q,
        qdot0: &sol.qdot[0],
        tensions: &sol.tensions,
    };
    replay_plan(problem, &plan, substeps)
}

/// Replays the smooth motion with `substeps` RK4 steps between dense samples.
pub fn replay_smooth(
    problem: &Problem,
    sol: &SmoothSolution,
    substeps: usize,
) -> Result<Replay, MinTimeError> {
    let plan = Plan {
        s: &sol.s,
        time: &sol.time,
        q: &sol.q,
        qdot0: &sol.qdot[0],
        tensions: &sol.tensions,
    };
    replay_plan(problem, &plan, substeps)
}

/// A planned motion at its samples.
struct Plan<'a> {
    s: &'a [f64],
    time: &'a [f64],
    q: &'a [Vec<f64>],
    qdot0: &'a [f64],
    tensions: &'a [Vec<f64>],
}

fn replay_plan(problem: &Problem, sol: &Plan, substeps: usize) -> Result<Replay, MinTimeError> {
    let n = sol.s.len() - 1;
    let mut q = sol.q[0].clone();
    let mut qd = sol.qdot0.to_vec();
    let (mut tip_err, mut q_err, mut excess) = (0.0f64, 0.0f64, 0.0f64);
    let b = &problem.bounds;
    for t in sol.tensions {
        for (j, v) in t.iter().enumerate() {
            excess = excess.max(b.min[j] - v).max(v - b.max[j]);
        }
    }
    let mut tip_end = 0.0;
    for i in 0..n {
        let (t0, dt) = (sol.time[i], sol.time[i + 1] - sol.time[i]);
        let (ta, tb) = (&sol.tensions[i], &sol.tensions[i + 1]);
        let net = &problem.net;
        let signal = |t: f64, q: &[f64], _qd: &[f64]| -> Vec<f64> {
            let w = ((t - t0) / dt).clamp(0.0, 1.0);
            let ten =
                DVector::from_iterator(ta.len(), ta.iter().zip(tb).map(|(a, b)| a + w * (b - a)));
            match net.coupling(q) {
                Ok(g) => (g * ten).iter().copied().collect(),
                Err(_) => vec![f64::NAN; q.len()],
            }
        };
        let h = dt / substeps as f64;
        for k in 0..substeps {
            let (qn, vn) = problem
                .dynamics
                .rk4_step(t0 + k as f64 * h, &q, &qd, h, &signal)
                .ok_or_else(|| {
                    MinTimeError::Invalid(
                        "the mass matrix is singular (a bar with no mass and no inertia)".into(),
                    )
                })?;
            q = qn;
            qd = vn;
        }
        let plan = &sol.q[i + 1];
        q_err = q_err.max(
            q.iter()
                .zip(plan)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
        );
        let d = tracking_distance(&problem.net, &q, plan);
        if !d.is_finite() {
            return Err(MinTimeError::Invalid(format!(
                "the replay diverged at s = {:.6}",
                sol.s[i + 1]
            )));
        }
        tip_err = tip_err.max(d);
        tip_end = d;
    }
    Ok(Replay {
        tip_error_max: tip_err,
        tip_error_end: tip_end,
        q_error_max: q_err,
        path_length: problem.path_length()?,
        tension_excess: excess,
    })
}
