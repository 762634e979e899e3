//! Reference trajectories `q_d(t)`, `q̇_d(t)`, `q̈_d(t)` for the feedback loop.
//!
//! - [`Reference::MinTime`]: a minimum-time solution of [`crate::trajectory`]
//!   played back `1/time_scale` times as fast: `q_d(t) = q_plan(t / σ)`, so
//!   `q̇_d` scales by `1/σ` and `q̈_d` by `1/σ²` (`σ < 1` asks more than the
//!   time-optimal plan, whose tensions ride the bounds). On grid step `i` the
//!   plan is `s = s_i + ṡ_i τ + u_i τ²/2` ([`Solution::state_at`]), and
//!   `q̇ = q' ṡ`, `q̈ = q' s̈ + q'' ṡ²` from the path.
//! - [`Reference::Timed`]: any path `q(s)` traversed in a given duration with
//!   the minimum-jerk timing `s = s₀ + (s₁ − s₀)(10σ³ − 15σ⁴ + 6σ⁵)`,
//!   `σ = t/T` (starts and ends at rest, `C²`).
//! - [`Reference::Sine`]: `q_d = c + a ⊙ sin(2π f t)`, smooth for all `t`
//!   (it never rests: its duration only sets the simulated time before `hold`).
//!
//! After its duration a minimum-time or timed reference rests at its last
//! point (`q̇_d = q̈_d = 0`; a minimum-time plan with a non-zero end speed
//! stops abruptly there).

use crate::trajectory::{Path, PathError, Solution};

/// `q_d`, `q̇_d`, `q̈_d` at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct RefPoint {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

#[derive(Clone, Debug)]
pub enum Reference {
    MinTime {
        path: Path,
        solution: Box<Solution>,
        time_scale: f64,
    },
    Timed {
        path: Path,
        duration: f64,
    },
    Sine {
        center: Vec<f64>,
        amplitude: Vec<f64>,
        frequency: f64,
        duration: f64,
    },
}

impl Reference {
    /// Time until the reference comes to rest (s).
    pub fn duration(&self) -> f64 {
        match self {
            Reference::MinTime {
                solution,
                time_scale,
                ..
            } => solution.total_time * time_scale,
            Reference::Timed { duration, .. } | Reference::Sine { duration, .. } => *duration,
        }
    }

    /// Number of coordinates.
    pub fn dim(&self) -> usize {
        match self {
            Reference::MinTime { solution, .. } => solution.q[0].len(),
            Reference::Timed { path, .. } => path.eval(path.domain().0).map_or(0, |p| p.q.len()),
            Reference::Sine { center, .. } => center.len(),
        }
    }

    fn on_path(path: &Path, s: f64, sd: f64, sdd: f64) -> Result<RefPoint, PathError> {
        let p = path.eval(s)?;
        let n = p.q.len();
        Ok(RefPoint {
            qd: (0..n).map(|i| p.dq[i] * sd).collect(),
            qdd: (0..n).map(|i| p.dq[i] * sdd + p.ddq[i] * sd * sd).collect(),
            q: p.q,
        })
    }

    pub fn eval(&self, t: f64) -> Result<RefPoint, PathError> {
        let t = t.max(0.0);
        match self {
            Reference::MinTime {
                path,
                solution,
                time_scale,
            } => {
                let tp = t / time_scale;
                if tp >= solution.total_time {
                    let s = *solution.s.last().expect("non-empty grid");
                    return Self::on_path(path, s, 0.0, 0.0);
                }
                let (s, sd, sdd) = solution.state_at(tp);
                Self::on_path(path, s, sd / time_scale, sdd / (time_scale * time_scale))
            }
            Reference::Timed { path, duration } => {
                let (s0, s1) = path.domain();
                let x = (t / duration).min(1.0);
                let w = s1 - s0;
                let (p, dp, ddp) = if x >= 1.0 {
                    (1.0, 0.0, 0.0)
                } else {
                    (
                        x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
                        30.0 * x * x * (1.0 - x) * (1.0 - x) / duration,
                        60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (duration * duration),
                    )
                };
                Self::on_path(path, s0 + w * p, w * dp, w * ddp)
            }
            Reference::Sine {
                center,
                amplitude,
                frequency,
                ..
            } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                let n = center.len();
                let (s, c) = (w * t).sin_cos();
                Ok(RefPoint {
                    q: (0..n).map(|i| center[i] + amplitude[i] * s).collect(),
                    qd: (0..n).map(|i| amplitude[i] * w * c).collect(),
                    qdd: (0..n).map(|i| -amplitude[i] * w * w * s).collect(),
                })
            }
        }
    }
}
