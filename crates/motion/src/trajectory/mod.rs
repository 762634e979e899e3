//! Minimum time along a path under tendon saturation (MATH.md §8, the
//! paper's §5, Theorem 2 and Corollary 2).
//!
//! **Problem.** Move along `q(s)`, `s ∈ [s_start, s_end]` ([`path`]), from path
//! speed `ṡ = v₀` to `v₁`, in least time, with every tension inside its bounds
//! at every grid point. With `u = s̈`, `x = ṡ²` the tension constraint is a set
//! of linear inequalities `a_i(s) u + b_i(s) x ≤ c_i(s)` ([`constraints`]):
//! exact for `λ` free (Theorem 2) or on the least-squares tensions (Corollary 2).
//!
//! **Solver: TOPP-RA** (reachability analysis; Pham & Pham 2018), chosen over
//! Bobrow-style integration because it needs no switching-point search, has
//! no integration-step failure modes at singular arcs and reports
//! infeasibility exactly. On grid `s_0 < … < s_N` (uniform, plus every stop of
//! the path) with `x_{i+1} = x_i + 2Δ_i u_i` (`u` constant on each interval,
//! which makes `s(t)` exact quadratics):
//! 1. MVC: `x ≤ x_max(s_i) = max{x : ∃u, (u, x) ∈ Ω_i}`; an empty `Ω_i` means no
//!    admissible tension holds the robot at `s_i` at any speed: the path is
//!    infeasible there (the first such `s` is reported);
//! 2. backward: `K_N = {v₁²}`, `K_i = {x : ∃u ∈ Ω_i(x), x + 2Δ_i u ∈ K_{i+1}}`;
//! 3. forward, greedy: `u_i = max{u ∈ Ω_i(x_i) : x_i + 2Δ_i u ∈ K_{i+1}}`.
//!
//! Each step is a two-variable LP solved exactly ([`topp`]). Time is
//! `Σ 2Δ_i / (ṡ_i + ṡ_{i+1})`. The x axis is capped at [`X_CAP`] so a path
//! with no speed-dependent load still has a finite MVC.
//!
//! **Phases and switching points.** Step `i` is *max acceleration* when `u_i`
//! is the largest admissible `u` at `(s_i, x_i)` (the paper's `g`), *max
//! deceleration* when it is the smallest (`f`), and *on the limit* otherwise
//! (riding the controllable set's edge, e.g. the MVC). A switching point is a
//! grid point where the phase changes.

pub mod constraints;
pub mod metric;
pub mod output;
pub mod path;
pub mod plot;
pub mod replay;
pub mod smooth;
pub mod study;
pub mod topp;

pub use constraints::{Method, Station, TensionBounds};
pub use path::{Path, PathError, FIG7_CURVE};
use taut_core::model::{AnyDynamics, AnyNetwork, Degenerate};
use topp::Interval;

/// Upper limit on `x = ṡ²` (the MVC of a path with no speed-dependent load).
pub const X_CAP: f64 = 1e12;

/// Why no trajectory exists (or the input is wrong).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MinTimeError {
    #[error(transparent)]
    Path(#[from] PathError),
    #[error("at s = {s:.6}: {why}; move the path away from that configuration")]
    Degenerate { s: f64, why: Degenerate },
    #[error("infeasible path: at s = {s:.6} (grid point {index}) no admissible tension holds the robot at any speed; lower the load (gravity, masses), widen the tension bounds or change the path")]
    Infeasible { s: f64, index: usize },
    #[error("infeasible path: from s = {s:.6} (grid point {index}) the robot cannot reach the end of the path at end speed {end_speed}; lower the end speed or widen the tension bounds")]
    Uncontrollable {
        s: f64,
        index: usize,
        end_speed: f64,
    },
    #[error("the start speed {start_speed} is too high: at most {max:.6} can still be followed from s = {s:.6}")]
    StartTooFast { s: f64, start_speed: f64, max: f64 },
    #[error("the robot cannot start moving at s = {s:.6} (grid point {index}): no admissible tension accelerates it from rest; widen the tension bounds or start with a speed")]
    Stall { s: f64, index: usize },
    #[error("{0}")]
    Invalid(String),
}

/// A robot, a path and its tension bounds.
#[derive(Clone, Debug)]
pub struct Problem {
    pub net: AnyNetwork,
    pub dynamics: AnyDynamics,
    pub path: Path,
    pub bounds: TensionBounds,
    /// [`Path::tracking_length`], computed the first time a replay asks.
    path_length: std::sync::OnceLock<f64>,
}

impl Problem {
    /// `net` (planar or 3-D) in the gravity field `gravity` (m/s²: two
    /// components in the plane of a planar network, three for a 3-D one).
    pub fn new(
        net: impl Into<AnyNetwork>,
        gravity: impl AsRef<[f64]>,
        path: Path,
        bounds: TensionBounds,
    ) -> Result<Self, MinTimeError> {
        let net = net.into();
        bounds.validate(net.m()).map_err(MinTimeError::Invalid)?;
        if path.dim() != net.n() {
            return Err(MinTimeError::Invalid(format!(
                "the path has {} coordinates, network `{}` has {}",
                path.dim(),
                net.name(),
                net.n()
            )));
        }
        let dynamics = AnyDynamics::new(&net, gravity.as_ref())
            .map_err(|e| MinTimeError::Invalid(e.to_string()))?;
        Ok(Problem {
            net,
            dynamics,
            path,
            bounds,
            path_length: std::sync::OnceLock::new(),
        })
    }

    pub fn station(&self, s: f64, method: Method) -> Result<Station, MinTimeError> {
        Station::new(
            &self.net,
            &self.dynamics,
            &self.path,
            &self.bounds,
            s,
            method,
        )
    }

    /// The length of the path traced by the network's tracking points
    /// ([`AnyNetwork::tracking_points`]), the scale tracking errors are
    /// compared with; computed once per problem.
    pub fn path_length(&self) -> Result<f64, MinTimeError> {
        if let Some(l) = self.path_length.get() {
            return Ok(*l);
        }
        let l = self.path.tracking_length(&self.net)?;
        Ok(*self.path_length.get_or_init(|| l))
    }
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    pub method: Method,
    /// Grid intervals `N` (the grid has `N + 1` points, plus the path's stops).
    pub intervals: usize,
    /// Path speeds `ṡ` at the start and the end.
    pub start_speed: f64,
    pub end_speed: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            method: Method::Lambda2,
            intervals: 1000,
            start_speed: 0.0,
            end_speed: 0.0,
        }
    }
}

/// What bounds the path acceleration on a step (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    MaxAccel,
    MaxDecel,
    OnLimit,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::MaxAccel => "max-accel",
            Phase::MaxDecel => "max-decel",
            Phase::OnLimit => "on-limit",
        }
    }
}

/// A grid point where the phase changes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Switch {
    pub index: usize,
    pub s: f64,
    pub sdot: f64,
    pub time: f64,
    pub from: Phase,
    pub to: Phase,
}

/// A time-optimal trajectory on the grid.
#[derive(Clone, Debug)]
pub struct Solution {
    pub method: Method,
    pub s: Vec<f64>,
    /// `x = ṡ²` and `ṡ` at the grid points.
    pub x: Vec<f64>,
    pub sdot: Vec<f64>,
    /// `u_i = s̈` on `[s_i, s_{i+1}]` (the last entry: an admissible `u` at `s_N`).
    pub u: Vec<f64>,
    /// The maximum velocity curve `√x_max(s_i)`.
    pub mvc: Vec<f64>,
    /// The controllable sets `K_i` (in `x`).
    pub controllable: Vec<Interval>,
    /// Time at each grid point (s).
    pub time: Vec<f64>,
    pub total_time: f64,
    /// Phase of each step (`N` entries).
    pub phase: Vec<Phase>,
    pub switches: Vec<Switch>,
    /// `q(s_i)` and `q̇ = q' ṡ`.
    pub q: Vec<Vec<f64>>,
    pub qdot: Vec<Vec<f64>>,
    /// Tensions (N) at each grid point, under `(u_i, x_i)`: admissible by
    /// construction, since the constraint holds at every grid point.
    pub tensions: Vec<Vec<f64>>,
}

impl Solution {
    /// `(s, ṡ, s̈)` at time `t` (clamped to `[0, T]`): on step `i`,
    /// `s = s_i + ṡ_i τ + u_i τ²/2`.
    pub fn state_at(&self, t: f64) -> (f64, f64, f64) {
        let n = self.s.len() - 1;
        let t = t.clamp(0.0, self.total_time);
        let i = self.time.partition_point(|&v| v <= t).clamp(1, n) - 1;
        let tau = t - self.time[i];
        let u = self.u[i];
        (
            self.s[i] + self.sdot[i] * tau + 0.5 * u * tau * tau,
            self.sdot[i] + u * tau,
            u,
        )
    }
}

/// The grid: `N` uniform intervals with every stop inserted.
pub fn grid(path: &Path, intervals: usize) -> Vec<f64> {
    let (s0, s1) = path.domain();
    let mut s: Vec<f64> = (0..=intervals)
        .map(|i| s0 + (s1 - s0) * i as f64 / intervals as f64)
        .collect();
    let h = (s1 - s0) / intervals as f64;
    for stop in path.stops() {
        let j = s.partition_point(|&v| v < stop);
        if (s[j] - stop).abs() <= 1e-9 * h {
            s[j] = stop;
        } else if j > 0 && (s[j - 1] - stop).abs() <= 1e-9 * h {
            s[j - 1] = stop;
        } else {
            s.insert(j, stop);
        }
    }
    s
}

/// Solves the minimum-time problem on a grid (module docs).
pub fn solve(problem: &Problem, cfg: &Config) -> Result<Solution, MinTimeError> {
    if cfg.intervals < 2 {
        return Err(MinTimeError::Invalid(format!(
            "the grid needs at least 2 intervals, got {}",
            cfg.intervals
        )));
    }
    for (what, v) in [
        ("start speed", cfg.start_speed),
        ("end speed", cfg.end_speed),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(MinTimeError::Invalid(format!(
                "the {what} must be ≥ 0, got {v}"
            )));
        }
    }
    let s = grid(&problem.path, cfg.intervals);
    let stops = problem.path.stops();
    let n = s.len() - 1;
    let stations: Vec<Station> = s
        .iter()
        .map(|&si| problem.station(si, cfg.method))
        .collect::<Result<_, _>>()?;
    let omega: Vec<Vec<[f64; 3]>> = stations
        .iter()
        .map(|st| {
            let mut rows = st.rows.clone();
            if stops.contains(&st.s) {
                rows.push([0.0, 1.0, 0.0]); // at rest at a stop
            }
            rows
        })
        .collect();

    // 1. MVC
    let mut mvc_x = Vec::with_capacity(n + 1);
    for (i, rows) in omega.iter().enumerate() {
        match topp::x_interval(rows, 0.0, X_CAP) {
            Some(iv) => mvc_x.push(iv),
            None => return Err(MinTimeError::Infeasible { s: s[i], index: i }),
        }
    }

    // 2. backward pass
    let x_end = cfg.end_speed * cfg.end_speed;
    let mut k = vec![Interval { lo: 0.0, hi: 0.0 }; n + 1];
    let uncontrollable = |i: usize| MinTimeError::Uncontrollable {
        s: s[i],
        index: i,
        end_speed: cfg.end_speed,
    };
    k[n] = topp::x_interval(&omega[n], x_end, x_end).ok_or_else(|| uncontrollable(n))?;
    let mut rows = Vec::new();
    for i in (0..n).rev() {
        let d2 = 2.0 * (s[i + 1] - s[i]);
        rows.clear();
        rows.extend_from_slice(&omega[i]);
        rows.push([d2, 1.0, k[i + 1].hi]);
        rows.push([-d2, -1.0, -k[i + 1].lo]);
        k[i] = topp::x_interval(&rows, 0.0, X_CAP).ok_or_else(|| uncontrollable(i))?;
    }

    // 3. forward pass
    let x0 = cfg.start_speed * cfg.start_speed;
    if x0 > k[0].hi * (1.0 + 1e-9) + 1e-12 || x0 < k[0].lo * (1.0 - 1e-9) - 1e-12 {
        return Err(MinTimeError::StartTooFast {
            s: s[0],
            start_speed: cfg.start_speed,
            max: k[0].hi.sqrt(),
        });
    }
    let mut x = vec![0.0; n + 1];
    let mut u = vec![0.0; n + 1];
    let mut phase = Vec::with_capacity(n);
    x[0] = x0.clamp(k[0].lo, k[0].hi);
    for i in 0..n {
        let d2 = 2.0 * (s[i + 1] - s[i]);
        rows.clear();
        rows.extend_from_slice(&omega[i]);
        rows.push([d2, 1.0, k[i + 1].hi]);
        rows.push([-d2, -1.0, -k[i + 1].lo]);
        let iv = topp::u_interval(&rows, x[i]).ok_or_else(|| uncontrollable(i))?;
        u[i] = iv.hi;
        x[i + 1] = (x[i] + d2 * u[i]).clamp(k[i + 1].lo, k[i + 1].hi).max(0.0);
        let free = topp::u_interval(&omega[i], x[i]).unwrap_or(iv);
        let tol = 1e-7 * (1.0 + u[i].abs() + (free.hi - free.lo).abs().min(1e300));
        phase.push(if u[i] >= free.hi - tol {
            Phase::MaxAccel
        } else if u[i] <= free.lo + tol {
            Phase::MaxDecel
        } else {
            Phase::OnLimit
        });
    }
    // An admissible u at the last point, nearest the last step's.
    u[n] = match topp::u_interval(&omega[n], x[n]) {
        Some(iv) => u[n - 1].clamp(iv.lo, iv.hi),
        None => u[n - 1],
    };
    let sdot: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let mut time = vec![0.0; n + 1];
    for i in 0..n {
        let v = sdot[i] + sdot[i + 1];
        if v.is_nan() || v <= 0.0 {
            return Err(MinTimeError::Stall { s: s[i], index: i });
        }
        time[i + 1] = time[i] + 2.0 * (s[i + 1] - s[i]) / v;
    }
    let switches = switching_points(&phase, &s, &sdot, &time);
    let tension = |st: &Station, uu: f64, xx: f64| -> Result<Vec<f64>, MinTimeError> {
        st.tensions(cfg.method, &problem.bounds, uu, xx)
            .ok_or(MinTimeError::Infeasible { s: st.s, index: 0 })
    };
    let tensions = (0..=n)
        .map(|i| tension(&stations[i], u[i], x[i]))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Solution {
        method: cfg.method,
        q: stations.iter().map(|st| st.point.q.clone()).collect(),
        qdot: stations
            .iter()
            .zip(&sdot)
            .map(|(st, v)| st.point.dq.iter().map(|d| d * v).collect())
            .collect(),
        mvc: mvc_x.iter().map(|iv| iv.hi.sqrt()).collect(),
        controllable: k,
        total_time: time[n],
        s,
        x,
        sdot,
        u,
        time,
        phase,
        switches,
        tensions,
    })
}

/// Grid points where the phase changes. A single on-limit step between two
/// other phases is the grid's version of a jump in `u` (the step that
/// crosses the switching point), so it is reported as one switch there.
fn switching_points(phase: &[Phase], s: &[f64], sdot: &[f64], time: &[f64]) -> Vec<Switch> {
    let n = phase.len();
    let mut out = Vec::new();
    let mut i = 1;
    while i < n {
        if phase[i] != phase[i - 1] {
            let mut to = phase[i];
            if to == Phase::OnLimit && i + 1 < n && phase[i + 1] != Phase::OnLimit {
                to = phase[i + 1];
            }
            if to != phase[i - 1] {
                out.push(Switch {
                    index: i,
                    s: s[i],
                    sdot: sdot[i],
                    time: time[i],
                    from: phase[i - 1],
                    to,
                });
            }
            if to != phase[i] {
                i += 1; // the on-limit step was absorbed
            }
        }
        i += 1;
    }
    out
}
