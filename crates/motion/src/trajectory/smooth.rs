//! Smooth minimum time under tension-rate limits `|ṫᵢ| ≤ Rᵢ` (the paper's
//! §8, eq. 9; MATH.md §8.1).
//!
//! **Tension law along the path.** With `u = s̈`, `x = ṡ²` and `τ = m u + c x + g`
//! ([`super::constraints`]), every law this module uses is
//! `t = G⁺τ + N μ`, `N = I − G⁺G` (the projector onto `null G`, smooth in
//! `s` where the rank is constant, unlike a basis `G⊥`):
//! - least squares (Corollary 2): `μ = t_mid = (t_min + t_max)/2`, i.e. the
//!   paper's `λ₂ = (f_y/2) G⊥ᵀ e` in the shifted bounds;
//! - `λ` free (Theorem 2): `μ(s)` is a decision variable, piecewise linear
//!   in `s` on the grid, optimised with the motion; at grid point `i`,
//!   `μ_i = t_mid + B_i ν_i` with `B_i` a basis of `null G(s_i)`, so `k_i`
//!   variables instead of `m` ([`null_bases`]).
//!
//! So `t = a_u(s) u + a_x(s) x + a_0(s) + N(s) μ(s)` ([`Law`]) and, along a
//! motion (`u̇ = s⃛`, `ẋ = 2ṡs̈`), eq. 9:
//! `ṫ = Γ s⃛ + Δ`, `Γ = a_u = G⁺ m`,
//! `Δ = ṡ (a_u' u + a_x' x + a_0' + (Nμ)' + 2 u a_x)` ([`gamma_delta`]).
//! `Γ` does not depend on `s⃛` because `μ` depends on `s` only. The
//! `s`-derivatives of the coefficients are second-order differences of the
//! exact coefficients with step [`DIFF_STEP`] × the path's length (one-sided
//! at the ends of an interval, so a polyline corner is never straddled).
//!
//! **Method: a sequence of convex problems (Clarabel SOCPs)**, chosen over
//! the paper's reference (Constantinescu & Croft, cubic-spline `ṡ(s)` fitted
//! by a nonlinear search) because every constraint but one is convex in the
//! profile, the one that is not has a convex *inner* approximation, and so
//! each iterate is feasible, the time never increases from one iterate to
//! the next, and a warm start from a feasible motion can only improve on it
//! (which is what makes `T(R)` non-increasing and `λ` free no slower than
//! least squares, by construction). Reachability analysis (TOPP-RA) does not
//! extend: a rate bound couples three consecutive grid points.
//!
//! *Profile.* `x(s)` is C¹ and piecewise quadratic on the grid: variables
//! `x_i`, `u_i` at the grid points, `u(s)` linear on each interval,
//! `x_{i+1} = x_i + Δ_i (u_i + u_{i+1})`. So tensions are continuous, `ṫ`
//! exists between grid points and has one-sided limits at them (both are
//! bounded). An end at rest uses `x = α σ^{4/3} + β σ²` (`σ` the distance to
//! the end) on its interval: the shape of a jerk-limited start
//! (`s ∝ t³`), with `u = 0` at the end — the holding tension — and the
//! finite limit `ṡ u' → (2/9) α^{3/2}`, so `ṫ → Γ (2/9) α^{3/2}`, bounded by a
//! linear bound on `α`. The grid is graded towards an end at rest
//! ([`SmoothConfig::grading`] extra points at `Δ/4, Δ/16, …`) so the start ramp can be as
//! short as a large `R` allows.
//!
//! *Constraints* at [`SAMPLES`] + 1 points per interval (the dense sampling,
//! 10× the grid): the tension bounds (linear in the variables), the range
//! rows when `rank G < n`, and `|ṫ_r| = √x |D_r| ≤ R_r` with `D = dt/ds`
//! linear in the variables. `|D| ≤ R/√x` is not convex, but `R/√x` is convex
//! in `x`, so its tangent at the previous iterate `x̄`,
//! `R (3/2 − x/(2x̄))/√x̄ ≤ R/√x`, gives linear rows that imply the true
//! bound (and equal it at `x = x̄`).
//!
//! *Objective.* Time over each sub-interval `h` between samples,
//! `2h/(√x_k + √x_{k+1})` (exact for `x` linear in `s`; `3h/√x` on the one
//! next to a rest end, exact for `x ∝ σ^{4/3}`), convex through
//! `w_k ≤ √x_k` and `e_k (w_k + w_{k+1}) ≥ 2h` (rotated second-order cones).
//!
//! *Iteration.* Start from the bang-bang (TOPP-RA) profile on the same grid
//! as `x̄`, scaled by 10⁻ᵏ until the first restricted problem is feasible (a
//! slow enough motion always is when the holding tensions are admissible);
//! or from a given feasible motion. Stop when the time improves by less than
//! [`SmoothConfig::rtol`], or after [`SmoothConfig::max_iterations`]. The
//! result is a local optimum of the (non-convex) rate-limited problem.
//! Every bound is checked afterwards with the exact `√x` at every sample.

use super::{grid, solve as solve_bang, Config, Method, MinTimeError, Problem, TensionBounds};
use clarabel::solver::{DefaultSettingsBuilder, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use taut_core::lp;
use taut_core::saturation::{decomp::RANGE_RTOL, Decomposition};

/// Samples per grid interval (the dense sampling is 10× the grid).
pub const SAMPLES: usize = 10;
/// Step of the coefficient differences, relative to the path's length.
pub const DIFF_STEP: f64 = 1e-5;
/// Relative margin kept from every bound, so the solver's tolerance never
/// turns into a violation.
pub const MARGIN: f64 = 1e-6;

/// The coefficients of `t = a_u u + a_x x + a_0 + N μ` at one `s`, and the
/// range rows `P τ = 0` when `rank G < n` (MATH.md §8.1).
#[derive(Clone, Debug)]
pub struct Law {
    pub s: f64,
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    /// `Γ(s) = G⁺ m(s)`.
    pub a_u: Vec<f64>,
    /// `G⁺ c(s)`.
    pub a_x: Vec<f64>,
    /// `G⁺ g(s)`.
    pub a_0: Vec<f64>,
    /// `N = I − G⁺G` (m × m, row-major).
    pub null: Vec<f64>,
    /// `N t_mid`: the least-squares law's null-space part.
    pub n_mid: Vec<f64>,
    /// `P m`, `P c`, `P g` (n rows each, `P = I − U_r U_rᵀ`), empty at full rank.
    pub perp: Vec<[f64; 3]>,
    pub perp_tol: f64,
}

impl Law {
    fn flat(&self) -> Vec<f64> {
        let mut v = Vec::new();
        v.extend_from_slice(&self.a_u);
        v.extend_from_slice(&self.a_x);
        v.extend_from_slice(&self.a_0);
        v.extend_from_slice(&self.null);
        v.extend_from_slice(&self.n_mid);
        v
    }

    fn slope_from(&self, v: &[f64]) -> Slope {
        let m = self.a_u.len();
        Slope {
            a_u: v[..m].to_vec(),
            a_x: v[m..2 * m].to_vec(),
            a_0: v[2 * m..3 * m].to_vec(),
            null: v[3 * m..3 * m + m * m].to_vec(),
            n_mid: v[3 * m + m * m..].to_vec(),
        }
    }

    /// Tensions (N) at `(u, x)` with null-space part `μ` (`None`: least squares).
    pub fn tensions(&self, u: f64, x: f64, mu: Option<&[f64]>) -> Vec<f64> {
        let m = self.a_u.len();
        (0..m)
            .map(|r| {
                let nm = match mu {
                    None => self.n_mid[r],
                    Some(mu) => (0..m).map(|j| self.null[r * m + j] * mu[j]).sum(),
                };
                self.a_u[r] * u + self.a_x[r] * x + self.a_0[r] + nm
            })
            .collect()
    }
}

/// `d/ds` of a [`Law`]'s coefficients.
#[derive(Clone, Debug)]
pub struct Slope {
    pub a_u: Vec<f64>,
    pub a_x: Vec<f64>,
    pub a_0: Vec<f64>,
    pub null: Vec<f64>,
    pub n_mid: Vec<f64>,
}

/// The law at `s`.
pub fn law(problem: &Problem, s: f64) -> Result<Law, MinTimeError> {
    let point = problem.path.eval(s)?;
    let g = problem
        .net
        .coupling(&point.q)
        .map_err(|e| MinTimeError::Degenerate { s, why: e })?;
    let (n, m) = g.shape();
    let mass = problem.dynamics.mass_matrix(&point.q);
    let dq = DVector::from_column_slice(&point.dq);
    let ddq = DVector::from_column_slice(&point.ddq);
    let mv = &mass * &dq;
    let cv = &mass * &ddq + problem.dynamics.coriolis_times(&point.q, &point.dq);
    let gv = problem.dynamics.gravity_torque(&point.q);
    let dec = Decomposition::without_null(&g);
    let null = DMatrix::identity(m, m) - &dec.pinv * &g;
    let b = &problem.bounds;
    let mid = DVector::from_vec(b.mid());
    let col = |v: DVector<f64>| -> Vec<f64> { v.iter().copied().collect() };
    let perp = if dec.rank < n {
        let p = DMatrix::identity(n, n) - &dec.range * dec.range.transpose();
        let (pm, pc, pg) = (&p * &mv, &p * &cv, &p * &gv);
        (0..n).map(|k| [pm[k], pc[k], pg[k]]).collect()
    } else {
        Vec::new()
    };
    let fy = b.shifted_yields();
    Ok(Law {
        s,
        a_u: col(&dec.pinv * &mv),
        a_x: col(&dec.pinv * &cv),
        a_0: col(&dec.pinv * &gv),
        n_mid: col(&null * &mid),
        null: (0..m * m).map(|k| null[(k / m, k % m)]).collect(),
        perp,
        perp_tol: RANGE_RTOL * dec.sigma_max * fy.iter().sum::<f64>() / m as f64,
        q: point.q,
        dq: point.dq,
    })
}

/// The law at `s` and its slope, by differences that stay in `[lo, hi]`.
pub fn law_and_slope(
    problem: &Problem,
    s: f64,
    lo: f64,
    hi: f64,
) -> Result<(Law, Slope), MinTimeError> {
    let (s0, s1) = problem.path.domain();
    let h = (DIFF_STEP * (s1 - s0)).min(0.25 * (hi - lo));
    let here = law(problem, s)?;
    let f = |v: f64| law(problem, v).map(|l| l.flat());
    let d: Vec<f64> = if s - h >= lo && s + h <= hi {
        let (a, b) = (f(s - h)?, f(s + h)?);
        a.iter().zip(&b).map(|(a, b)| (b - a) / (2.0 * h)).collect()
    } else {
        // second order, one-sided, towards the inside of [lo, hi]
        let sg = if s + 2.0 * h <= hi { 1.0 } else { -1.0 };
        let (f0, f1, f2) = (here.flat(), f(s + sg * h)?, f(s + 2.0 * sg * h)?);
        (0..f0.len())
            .map(|k| sg * (-3.0 * f0[k] + 4.0 * f1[k] - f2[k]) / (2.0 * h))
            .collect()
    };
    let slope = here.slope_from(&d);
    Ok((here, slope))
}

/// Eq. 9 at one state: `(Γ, Δ)` with `ṫ = Γ s⃛ + Δ`, for the least-squares
/// law (`mu = None`) or a null-space part `μ(s)` with `μ' = dμ/ds`.
pub fn gamma_delta(
    law: &Law,
    slope: &Slope,
    sdot: f64,
    sddot: f64,
    mu: Option<(&[f64], &[f64])>,
) -> (Vec<f64>, Vec<f64>) {
    let m = law.a_u.len();
    let x = sdot * sdot;
    let delta = (0..m)
        .map(|r| {
            let nm = match mu {
                None => slope.n_mid[r],
                Some((mu, dmu)) => (0..m)
                    .map(|j| slope.null[r * m + j] * mu[j] + law.null[r * m + j] * dmu[j])
                    .sum(),
            };
            sdot * (slope.a_u[r] * sddot
                + slope.a_x[r] * x
                + slope.a_0[r]
                + nm
                + 2.0 * sddot * law.a_x[r])
        })
        .collect();
    (law.a_u.clone(), delta)
}

/// Settings of the smooth solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothConfig {
    pub method: Method,
    /// Uniform grid intervals (before grading).
    pub intervals: usize,
    pub start_speed: f64,
    pub end_speed: f64,
    /// Extra grid points towards an end at rest, at `Δ/4, Δ/16, …`.
    pub grading: usize,
    pub max_iterations: usize,
    /// Stop when an iteration improves the time by less than this fraction.
    pub rtol: f64,
}

impl Default for SmoothConfig {
    fn default() -> Self {
        SmoothConfig {
            method: Method::Lambda2,
            intervals: 100,
            start_speed: 0.0,
            end_speed: 0.0,
            grading: 4,
            max_iterations: 60,
            rtol: 1e-7,
        }
    }
}

/// A smooth time-optimal motion, on the grid and at the dense samples.
#[derive(Clone, Debug)]
pub struct SmoothSolution {
    pub method: Method,
    /// The rate limits `R` (N/s).
    pub rate: Vec<f64>,
    /// The grid and the profile's knots `x_i`, `u_i` (and `μ_i`, λ free).
    pub grid: Vec<f64>,
    pub x_grid: Vec<f64>,
    pub u_grid: Vec<f64>,
    pub mu_grid: Option<Vec<Vec<f64>>>,
    /// Dense samples: [`SAMPLES`] per interval and the end.
    pub s: Vec<f64>,
    pub time: Vec<f64>,
    pub sdot: Vec<f64>,
    pub sddot: Vec<f64>,
    /// `s⃛` on the interval ahead (the last sample: the one behind).
    pub sdddot: Vec<f64>,
    pub tensions: Vec<Vec<f64>>,
    /// `ṫ` on the interval ahead (the last sample: the one behind).
    pub rates: Vec<Vec<f64>>,
    pub q: Vec<Vec<f64>>,
    pub qdot: Vec<Vec<f64>>,
    pub total_time: f64,
    /// Convex problems solved at the final limit (a cold solve's
    /// continuation stages at `R/8, R/4, R/2` not counted).
    pub iterations: usize,
    /// Largest `|ṫ_r|/R_r` over every sample, both sides of every grid point.
    pub rate_ratio_max: f64,
    /// Largest excess of a tension over its bounds (N, ≤ 0 when inside).
    pub tension_excess: f64,
    /// The time's last relative improvement.
    pub last_improvement: f64,
}

/// Which profile an interval uses.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Regular,
    /// `x = α τ^{4/3} + β τ²` from a start at rest.
    RestStart,
    /// The same towards an end at rest.
    RestEnd,
}

/// A linear expression in the variables.
#[derive(Clone, Debug, Default)]
struct Lin {
    terms: Vec<(usize, f64)>,
    c: f64,
}

impl Lin {
    fn add(&mut self, other: &Lin, f: f64) {
        for &(k, v) in &other.terms {
            self.terms.push((k, v * f));
        }
        self.c += other.c * f;
    }
    fn value(&self, z: &[f64]) -> f64 {
        self.c + self.terms.iter().map(|&(k, v)| v * z[k]).sum::<f64>()
    }
}

/// Variable layout.
struct Layout {
    n: usize,
    m: usize,
    free: bool,
    samples: usize,
    /// λ free: at grid point `i`, `μ_i = t_mid + B_i ν_i` with `ν_i` the
    /// variables and `B_i` (m × dim_i, row-major) an orthonormal basis of
    /// `null G(s_i)` ([`null_bases`]).
    basis: Vec<Vec<f64>>,
    /// Index of `ν_i`'s first value among the `ν` variables.
    offsets: Vec<usize>,
    mid: Vec<f64>,
}

impl Layout {
    fn x(&self, i: usize) -> usize {
        i
    }
    fn u(&self, i: usize) -> usize {
        self.n + 1 + i
    }
    /// `dim_i`, the number of `ν` values at grid point `i`.
    fn dim(&self, i: usize) -> usize {
        self.basis[i].len() / self.m
    }
    /// The variable `ν_l` of grid point `i`.
    fn mu(&self, i: usize, l: usize) -> usize {
        2 * (self.n + 1) + self.offsets[i] + l
    }
    fn w(&self, k: usize) -> usize {
        2 * (self.n + 1) + self.offsets.last().copied().unwrap_or(0) + k
    }
    /// `μ_i = t_mid + B_i ν_i` of `z`.
    fn mu_at(&self, z: &[f64], i: usize) -> Vec<f64> {
        let (b, dim) = (&self.basis[i], self.dim(i));
        (0..self.m)
            .map(|r| {
                self.mid[r]
                    + (0..dim)
                        .map(|l| b[r * dim + l] * z[self.mu(i, l)])
                        .sum::<f64>()
            })
            .collect()
    }
    /// `ν_i` of `μ_i`: `B_iᵀ(μ_i − t_mid)`, exact for every `μ_i` this
    /// module makes (and `0` for the least-squares `μ = t_mid`).
    fn nu_of(&self, mu: &[f64], i: usize) -> Vec<f64> {
        let (b, dim) = (&self.basis[i], self.dim(i));
        (0..dim)
            .map(|l| {
                (0..self.m)
                    .map(|r| b[r * dim + l] * (mu[r] - self.mid[r]))
                    .sum()
            })
            .collect()
    }
    /// Row `r` of `coef · B_i` for an m × m row-major `coef` (`N` or `N'`).
    fn through_basis(&self, coef: &[f64], r: usize, i: usize) -> Vec<f64> {
        let (m, b, dim) = (self.m, &self.basis[i], self.dim(i));
        (0..dim)
            .map(|l| (0..m).map(|j| coef[r * m + j] * b[j * dim + l]).sum())
            .collect()
    }
    fn e(&self, k: usize) -> usize {
        self.w(self.samples) + k
    }
    fn count(&self) -> usize {
        self.e(self.samples - 1)
    }
}

/// One dense sample: where, on which interval, and its data.
struct Sample {
    interval: usize,
    tau: f64,
    law: Law,
    slope: Slope,
}

/// `x`, `u` and `u' = du/ds` (None where it is infinite: a rest end) on
/// interval `i` at `τ` from its start, in the variables.
fn profile(lay: &Layout, kinds: &[Kind], d: &[f64], i: usize, tau: f64) -> (Lin, Lin, Option<Lin>) {
    let di = d[i];
    let lin = |t: Vec<(usize, f64)>| Lin { terms: t, c: 0.0 };
    match kinds[i] {
        Kind::Regular => {
            let th = tau / di;
            (
                lin(vec![
                    (lay.x(i), 1.0),
                    (lay.u(i), di * (2.0 * th - th * th)),
                    (lay.u(i + 1), di * th * th),
                ]),
                lin(vec![(lay.u(i), 1.0 - th), (lay.u(i + 1), th)]),
                Some(lin(vec![(lay.u(i), -1.0 / di), (lay.u(i + 1), 1.0 / di)])),
            )
        }
        Kind::RestStart | Kind::RestEnd => {
            // α = a₁ x_k + a₂ u_k, β = b₁ x_k + b₂ u_k at the far knot k.
            let (k, sg, sigma) = if kinds[i] == Kind::RestStart {
                (i + 1, 1.0, tau)
            } else {
                (i, -1.0, di - tau)
            };
            let (al, be) = rest_coefficients(di, sg);
            let comb = |fa: f64, fb: f64| {
                lin(vec![
                    (lay.x(k), fa * al[0] + fb * be[0]),
                    (lay.u(k), fa * al[1] + fb * be[1]),
                ])
            };
            let x = comb(sigma.powf(4.0 / 3.0), sigma * sigma);
            let u = comb(sg * (2.0 / 3.0) * sigma.powf(1.0 / 3.0), sg * sigma);
            let up = (sigma > 0.0).then(|| comb((2.0 / 9.0) * sigma.powf(-2.0 / 3.0), 1.0));
            (x, u, up)
        }
    }
}

/// `α`, `β` of a rest interval of length `d` in terms of `(x_k, u_k)` at its
/// far knot; `sg = +1` for a start (`dx/ds = dx/dσ`), `−1` for an end.
fn rest_coefficients(d: f64, sg: f64) -> ([f64; 2], [f64; 2]) {
    // x_k = α d^{4/3} + β d², 2 sg u_k = (4/3) α d^{1/3} + 2 β d
    let d13 = d.powf(1.0 / 3.0);
    (
        [3.0 / (d * d13), -3.0 * sg / d13],
        [-2.0 / (d * d), 3.0 * sg / d],
    )
}

/// The grid with [`SmoothConfig::grading`] points towards each end at rest.
fn smooth_grid(problem: &Problem, cfg: &SmoothConfig) -> Vec<f64> {
    let mut s = grid(&problem.path, cfg.intervals);
    let n = s.len() - 1;
    let (d0, d1) = (s[1] - s[0], s[n] - s[n - 1]);
    let mut extra = Vec::new();
    for g in 1..=cfg.grading {
        let f = 0.25f64.powi(g as i32);
        if cfg.start_speed == 0.0 {
            extra.push(s[0] + d0 * f);
        }
        if cfg.end_speed == 0.0 {
            extra.push(s[n] - d1 * f);
        }
    }
    s.extend(extra);
    s.sort_by(f64::total_cmp);
    s
}

/// Solves the smooth problem (module docs); `warm` is a feasible motion of
/// the same problem and grid to start from (a lower rate's solution).
/// Without one, a continuation: the limits `R/8, R/4, R/2` first, each
/// starting from the one before, then `R` from the last of them that
/// succeeded (a cold start at `R` itself can settle on a slower fixed
/// point; the lower limits' motions grow into the faster one).
pub fn solve(
    problem: &Problem,
    cfg: &SmoothConfig,
    rate: &[f64],
    warm: Option<&SmoothSolution>,
) -> Result<SmoothSolution, MinTimeError> {
    if warm.is_some() {
        return solve_from(problem, cfg, rate, warm);
    }
    let mut start: Option<SmoothSolution> = None;
    for f in CONTINUATION {
        let r: Vec<f64> = rate.iter().map(|v| v * f).collect();
        if let Ok(s) = solve_from(problem, cfg, &r, start.as_ref()) {
            start = Some(s);
        }
    }
    solve_from(problem, cfg, rate, start.as_ref())
}

/// The fractions of `R` a cold solve passes through first.
pub const CONTINUATION: [f64; 3] = [0.125, 0.25, 0.5];

fn solve_from(
    problem: &Problem,
    cfg: &SmoothConfig,
    rate: &[f64],
    warm: Option<&SmoothSolution>,
) -> Result<SmoothSolution, MinTimeError> {
    let m = problem.net.m();
    if rate.len() != m {
        return Err(MinTimeError::Invalid(format!(
            "tension rates list {} values, the network has {m} tendons",
            rate.len()
        )));
    }
    if let Some(r) = rate.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return Err(MinTimeError::Invalid(format!(
            "tension rate limits must be finite and > 0 N/s, got {r}"
        )));
    }
    if cfg.intervals < 2 {
        return Err(MinTimeError::Invalid(format!(
            "the smooth grid needs at least 2 intervals, got {}",
            cfg.intervals
        )));
    }
    if !problem.path.stops().is_empty() {
        return Err(MinTimeError::Invalid(
            "tension-rate limits need a path without stops: at a polyline corner the tip must stop with s̈ = 0 for the tensions to be continuous, which takes infinite time; use a spline path".into(),
        ));
    }
    let s_grid = smooth_grid(problem, cfg);
    let n = s_grid.len() - 1;
    let d: Vec<f64> = s_grid.windows(2).map(|w| w[1] - w[0]).collect();
    let mut kinds = vec![Kind::Regular; n];
    if cfg.start_speed == 0.0 {
        kinds[0] = Kind::RestStart;
    }
    if cfg.end_speed == 0.0 {
        kinds[n - 1] = Kind::RestEnd;
    }
    let free = cfg.method == Method::LambdaFree;
    // Samples: SAMPLES per interval, both ends of each interval (the shared
    // grid points twice, once per side, for the one-sided rates).
    let mut samples = Vec::with_capacity(n * (SAMPLES + 1));
    for i in 0..n {
        for j in 0..=SAMPLES {
            let tau = d[i] * j as f64 / SAMPLES as f64;
            let s = if j == SAMPLES {
                s_grid[i + 1]
            } else {
                s_grid[i] + tau
            };
            let (law, slope) = law_and_slope(problem, s, s_grid[i], s_grid[i + 1])?;
            samples.push(Sample {
                interval: i,
                tau,
                law,
                slope,
            });
        }
    }

    let basis = if free {
        null_bases(&samples, n, m)
    } else {
        Vec::new()
    };
    let mut offsets = vec![0];
    for b in &basis {
        offsets.push(offsets.last().unwrap() + b.len() / m);
    }
    let lay = Layout {
        n,
        m,
        free,
        samples: n * SAMPLES + 1,
        basis,
        offsets,
        mid: problem.bounds.mid(),
    };

    // The starting x̄: a warm start within the bounds, else the bang-bang
    // profile on this grid.
    let mut current: Option<Iterate> = None;
    if let Some(w) = warm {
        if w.grid != s_grid || w.method != cfg.method {
            return Err(MinTimeError::Invalid(
                "a warm start must come from the same grid and method".into(),
            ));
        }
        let z = warm_vector(&lay, w);
        let it = evaluate(&lay, &kinds, &d, &samples, &z, rate, &problem.bounds);
        if it.feasible {
            current = Some(it);
        }
    }
    let mut xbar: Vec<f64> = match &current {
        Some(it) => it.x_sample.clone(),
        None => {
            let bang = solve_bang(
                problem,
                &Config {
                    method: cfg.method,
                    intervals: cfg.intervals,
                    start_speed: cfg.start_speed,
                    end_speed: cfg.end_speed,
                },
            )?;
            samples
                .iter()
                .map(|sm| interp(&bang.s, &bang.x, sm.law.s))
                .collect()
        }
    };
    let mut iterations = 0;
    let mut last_improvement = f64::INFINITY;
    let mut scale = 1.0;
    while iterations < cfg.max_iterations {
        let top = xbar.iter().copied().fold(0.0, f64::max).max(1e-300);
        let bar: Vec<f64> = xbar
            .iter()
            .map(|v| (v * scale).max(1e-12 * top * scale))
            .collect();
        iterations += 1;
        let restricted = Restricted {
            lay: &lay,
            kinds: &kinds,
            d: &d,
            samples: &samples,
            xbar: &bar,
            rate,
            cfg,
            problem,
        };
        let z = match restricted.solve() {
            Some(z) => z,
            None if current.is_none() && scale > 1e-8 => {
                scale *= 0.1;
                continue;
            }
            None => break,
        };
        let it = evaluate(&lay, &kinds, &d, &samples, &z, rate, &problem.bounds);
        if !(it.time.is_finite() && it.feasible) {
            // the solver's answer is not a motion within the bounds
            if current.is_none() && scale > 1e-8 {
                scale *= 0.1;
                continue;
            }
            break;
        }
        if let Some(c) = &current {
            if it.time >= c.time * (1.0 - 1e-12) {
                last_improvement = (c.time - it.time) / c.time;
                break;
            }
            last_improvement = (c.time - it.time) / it.time;
        }
        scale = 1.0;
        xbar = it.x_sample.clone();
        let done = last_improvement < cfg.rtol;
        current = Some(it);
        if done {
            break;
        }
    }
    let it = current.ok_or_else(|| {
        MinTimeError::Invalid(format!(
            "no motion meets the tension-rate limits {rate:?} N/s even at a crawl: the holding tensions are not admissible along the path, or the rates are too low for the path's own changes of tension"
        ))
    })?;
    let sol = finish(
        problem,
        cfg,
        rate,
        &lay,
        &kinds,
        &s_grid,
        &samples,
        it,
        iterations,
        last_improvement,
    );
    let tmax = problem.bounds.max.iter().copied().fold(1.0, f64::max);
    if sol.rate_ratio_max > 1.0 + 1e-6 || sol.tension_excess > 1e-6 * tmax {
        return Err(MinTimeError::Invalid(format!(
            "the smooth solve ended outside the bounds (|ṫ|/R up to {:.9}, tensions {:.3e} N beyond): the convex solver failed",
            sol.rate_ratio_max, sol.tension_excess
        )));
    }
    Ok(sol)
}

impl SmoothSolution {
    /// The same motion as a λ-free one with `μ = t_mid` (the least-squares
    /// tensions): a feasible warm start for [`Method::LambdaFree`].
    pub fn as_lambda_free(&self, problem: &Problem) -> SmoothSolution {
        SmoothSolution {
            method: Method::LambdaFree,
            mu_grid: Some(vec![problem.bounds.mid(); self.grid.len()]),
            ..self.clone()
        }
    }
}

/// An orthonormal basis `B_i` (m × k_i, row-major) of `null G(s_i)` at
/// every grid point: the eigenvectors of the projector `N(s_i)` with
/// eigenvalue 1 (above ½). With `μ_i = t_mid + B_i ν_i` the null-space part
/// `N(s_i)μ_i` at a grid point is any vector of `null G(s_i)`, as with a free
/// `μ_i ∈ R^m`, and the motion in between is `N(s)` of the linear
/// interpolation (MATH.md §8.1): `k_i` variables per grid point instead of
/// `m` (Plant 2: 3 instead of 24). The components a free `μ_i` has across
/// `null G(s_i)` are invisible at `s_i` and only shape `N(s)μ(s)` between
/// grid points.
fn null_bases(samples: &[Sample], n: usize, m: usize) -> Vec<Vec<f64>> {
    // grid point i < n: interval i's first sample; n: the last interval's end
    let at = |i: usize| {
        if i < n {
            i * (SAMPLES + 1)
        } else {
            (n - 1) * (SAMPLES + 1) + SAMPLES
        }
    };
    (0..=n)
        .map(|i| {
            let eig = nalgebra::SymmetricEigen::new(DMatrix::from_row_slice(
                m,
                m,
                &samples[at(i)].law.null,
            ));
            let keep: Vec<usize> = (0..m).filter(|&l| eig.eigenvalues[l] > 0.5).collect();
            let dim = keep.len();
            let mut b = vec![0.0; m * dim];
            for (l, &c) in keep.iter().enumerate() {
                for r in 0..m {
                    b[r * dim + l] = eig.eigenvectors[(r, c)];
                }
            }
            b
        })
        .collect()
}

fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let j = xs.partition_point(|&v| v <= x).clamp(1, xs.len() - 1);
    let (a, b) = (xs[j - 1], xs[j]);
    let w = ((x - a) / (b - a)).clamp(0.0, 1.0);
    ys[j - 1] + w * (ys[j] - ys[j - 1])
}

fn warm_vector(lay: &Layout, w: &SmoothSolution) -> Vec<f64> {
    let mut z = vec![0.0; lay.count()];
    for i in 0..=lay.n {
        z[lay.x(i)] = w.x_grid[i];
        z[lay.u(i)] = w.u_grid[i];
        if let Some(mu) = &w.mu_grid {
            for (l, v) in lay.nu_of(&mu[i], i).into_iter().enumerate() {
                z[lay.mu(i, l)] = v;
            }
        }
    }
    z
}

/// A motion's values at the samples (exact `√x`).
struct Iterate {
    z: Vec<f64>,
    x_sample: Vec<f64>,
    time: f64,
    rate_ratio_max: f64,
    /// Within every bound: `|ṫ| ≤ R (1 + 5·10⁻⁷)` (half the promised 10⁻⁶:
    /// the convex solver's reduced accuracy can eat the 10⁻⁶ margin) and
    /// tensions to `10⁻⁷ t_max`.
    feasible: bool,
}

/// `x`, `u`, `u'` (None at a rest end), `(μ, μ')` (λ free) at one sample.
type State = (f64, f64, Option<f64>, Option<(Vec<f64>, Vec<f64>)>);

/// The [`State`] of sample `sm` for the variables `z`.
fn sample_state(lay: &Layout, kinds: &[Kind], d: &[f64], sm: &Sample, z: &[f64]) -> State {
    let (x, u, up) = profile(lay, kinds, d, sm.interval, sm.tau);
    let mu = lay.free.then(|| {
        let i = sm.interval;
        let th = sm.tau / d[i];
        let (m0, m1) = (lay.mu_at(z, i), lay.mu_at(z, i + 1));
        let a: Vec<f64> = (0..lay.m)
            .map(|j| (1.0 - th) * m0[j] + th * m1[j])
            .collect();
        let b: Vec<f64> = (0..lay.m).map(|j| (m1[j] - m0[j]) / d[i]).collect();
        (a, b)
    });
    (x.value(z).max(0.0), u.value(z), up.map(|l| l.value(z)), mu)
}

/// `ṫ` at a sample (the limit at a rest end).
fn sample_rate(
    kinds: &[Kind],
    d: &[f64],
    sm: &Sample,
    z: &[f64],
    lay: &Layout,
    state: &State,
) -> (Vec<f64>, f64) {
    let (x, u, up, mu) = state;
    let sdot = x.sqrt();
    match up {
        Some(up) => {
            let (gamma, delta) = gamma_delta(
                &sm.law,
                &sm.slope,
                sdot,
                *u,
                mu.as_ref().map(|(a, b)| (a.as_slice(), b.as_slice())),
            );
            let jerk = up * sdot;
            (
                gamma
                    .iter()
                    .zip(&delta)
                    .map(|(g, dl)| g * jerk + dl)
                    .collect(),
                jerk,
            )
        }
        None => {
            // a rest end: ṡ u' → (2/9) α^{3/2}
            let i = sm.interval;
            let (k, sg) = if kinds[i] == Kind::RestStart {
                (i + 1, 1.0)
            } else {
                (i, -1.0)
            };
            let (al, _) = rest_coefficients(d[i], sg);
            let alpha = (al[0] * z[lay.x(k)] + al[1] * z[lay.u(k)]).max(0.0);
            let jerk = (2.0 / 9.0) * alpha.powf(1.5);
            (sm.law.a_u.iter().map(|g| g * jerk).collect(), jerk)
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn evaluate(
    lay: &Layout,
    kinds: &[Kind],
    d: &[f64],
    samples: &[Sample],
    z: &[f64],
    rate: &[f64],
    bounds: &TensionBounds,
) -> Iterate {
    let mut x_sample = Vec::with_capacity(samples.len());
    let mut ratio = 0.0f64;
    let mut excess = f64::NEG_INFINITY;
    for sm in samples {
        let st = sample_state(lay, kinds, d, sm, z);
        let (r, _) = sample_rate(kinds, d, sm, z, lay, &st);
        for (v, lim) in r.iter().zip(rate) {
            ratio = ratio.max(v.abs() / lim);
        }
        let ten = sm
            .law
            .tensions(st.1, st.0, st.3.as_ref().map(|(a, _)| a.as_slice()));
        for (j, v) in ten.iter().enumerate() {
            excess = excess.max(v - bounds.max[j]).max(bounds.min[j] - v);
        }
        x_sample.push(st.0);
    }
    let tmax = bounds.max.iter().copied().fold(1.0, f64::max);
    Iterate {
        z: z.to_vec(),
        time: time_of(kinds, d, &x_sample, Some((lay, z)))
            .last()
            .copied()
            .unwrap_or(0.0),
        feasible: ratio <= 1.0 + 5e-7 && excess <= 1e-7 * tmax,
        x_sample,
        rate_ratio_max: ratio,
    }
}

/// Times at the samples (per interval, `SAMPLES + 1` samples with shared
/// ends): `2h/(√x_k + √x_{k+1})` (exact for `x` linear in `s`); on a
/// rest interval, with the variables `z`, exact differences of
/// `∫₀^σ dσ/√(ασ^{4/3} + βσ²)` ([`rest_time`]); without `z` (the objective's
/// form) `3h/√x` on the sub-interval at the rest end.
fn time_of(kinds: &[Kind], d: &[f64], x: &[f64], z: Option<(&Layout, &[f64])>) -> Vec<f64> {
    let k1 = SAMPLES + 1;
    let mut t = vec![0.0];
    for (i, kind) in kinds.iter().enumerate() {
        let h = d[i] / SAMPLES as f64;
        // time from the rest end to σ on a rest interval
        let from_rest = |k: usize, sg: f64, sigma: f64| -> Option<f64> {
            let (lay, z) = z?;
            if sigma <= 0.0 {
                return Some(0.0);
            }
            let (al, be) = rest_coefficients(d[i], sg);
            let (xk, uk) = (z[lay.x(k)], z[lay.u(k)]);
            rest_time(al[0] * xk + al[1] * uk, be[0] * xk + be[1] * uk, sigma)
        };
        for j in 0..SAMPLES {
            let (a, b) = (x[i * k1 + j].sqrt(), x[i * k1 + j + 1].sqrt());
            let (ta, tb) = (h * j as f64, h * (j + 1) as f64);
            let exact = match kind {
                Kind::RestStart => from_rest(i + 1, 1.0, tb)
                    .zip(from_rest(i + 1, 1.0, ta))
                    .map(|(p, q)| p - q),
                Kind::RestEnd => from_rest(i, -1.0, d[i] - ta)
                    .zip(from_rest(i, -1.0, d[i] - tb))
                    .map(|(p, q)| p - q),
                Kind::Regular => None,
            };
            let dt = match kind {
                _ if exact.is_some() => exact.unwrap_or_default(),
                Kind::RestStart if j == 0 => 3.0 * h / b,
                Kind::RestEnd if j == SAMPLES - 1 => 3.0 * h / a,
                _ => 2.0 * h / (a + b),
            };
            t.push(t.last().unwrap() + dt);
        }
    }
    t
}

/// `∫₀ʰ dσ/√(ασ^{4/3} + βσ²)`: with `σ = r³`, `∫₀^{h^{1/3}} 3 dr/√(α + βr²)`,
/// in closed form; `None` unless `α > 0` and the integrand stays finite.
pub fn rest_time(alpha: f64, beta: f64, h: f64) -> Option<f64> {
    let c = h.cbrt();
    if !(alpha > 0.0) || alpha + beta * c * c <= 0.0 {
        return None;
    }
    let k = (beta.abs() / alpha).sqrt() * c;
    Some(if beta > 0.0 {
        3.0 / beta.sqrt() * k.asinh()
    } else if beta < 0.0 {
        3.0 / (-beta).sqrt() * k.asin()
    } else {
        3.0 * c / alpha.sqrt()
    })
}

/// The convex problem restricted at `x̄` (per sample): what
/// [`Restricted::solve`] builds its program from.
#[derive(Clone, Copy)]
struct Restricted<'a> {
    lay: &'a Layout,
    kinds: &'a [Kind],
    d: &'a [f64],
    samples: &'a [Sample],
    xbar: &'a [f64],
    rate: &'a [f64],
    cfg: &'a SmoothConfig,
    problem: &'a Problem,
}

/// Appends the row `lin.terms·z + s = b − lin.c`.
fn push(prog: &mut lp::Program, lin: &Lin, b: f64) {
    prog.row(lin.terms.iter().copied(), b - lin.c);
}

/// The linear form `v·z_k`.
fn var(k: usize, v: f64) -> Lin {
    Lin {
        terms: vec![(k, v)],
        c: 0.0,
    }
}

/// Dense index of sample `k` (interval `k / (SAMPLES + 1)`, position
/// `k % (SAMPLES + 1)`): the last sample of an interval is the next one's first.
fn distinct(k: usize) -> usize {
    let k1 = SAMPLES + 1;
    let (i, j) = (k / k1, k % k1);
    i * SAMPLES + j
}

impl Restricted<'_> {
    /// The program: its equalities, its inequalities (the tension bounds
    /// and rate limits at each sample), its cones, columns scaled to `x̄`;
    /// `None` when infeasible or the solver fails.
    fn solve(&self) -> Option<Vec<f64>> {
        let Restricted {
            lay,
            kinds,
            d,
            samples,
            xbar,
            ..
        } = *self;
        let n = lay.n;
        let nv = lay.count();
        let mut prog = lp::Program::new(nv);
        let eq = self.equalities();
        let n_eq = eq.len();
        for (l, b) in &eq {
            push(&mut prog, l, *b);
        }
        let ineq = self.inequalities();
        let n_ineq = ineq.len();
        for (l, b) in &ineq {
            push(&mut prog, l, *b);
        }
        let socs = self.cones(&mut prog);
        let k1 = SAMPLES + 1;
        let t_ref: f64;
        {
            // objective scale: the time of x̄
            let tx = time_of(kinds, d, xbar, None);
            t_ref = tx.last().copied().unwrap_or(1.0).max(1e-9);
        }
        // Columns scaled to the variables' sizes at x̄ (z = scale ∘ z̃): the
        // graded intervals near a rest end have x ~ 10⁻⁶, next to x ~ 1 elsewhere.
        let top = xbar.iter().copied().fold(0.0, f64::max).max(1e-300);
        let floor = 1e-9 * top;
        let dt_ref = {
            let t = time_of(
                kinds,
                d,
                &xbar.iter().map(|v| v.max(floor)).collect::<Vec<_>>(),
                None,
            );
            t.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>()
        };
        let mut col = vec![1.0; nv];
        for i in 0..=n {
            let k = if i < n {
                i * (SAMPLES + 1)
            } else {
                n * (SAMPLES + 1) - 1
            };
            col[lay.x(i)] = xbar[k].max(floor);
        }
        for (k, sm) in samples.iter().enumerate() {
            if k % k1 == SAMPLES && sm.interval + 1 < n {
                continue;
            }
            col[lay.w(distinct(k))] = xbar[k].max(floor).sqrt();
        }
        for (k, dt) in dt_ref.iter().enumerate() {
            col[lay.e(k)] = *dt;
        }
        prog.scale_columns(&col);
        let mut qv = vec![0.0; nv];
        for k in 0..lay.samples - 1 {
            qv[lay.e(k)] = col[lay.e(k)] / t_ref;
        }
        let mut cones = vec![
            SupportedConeT::ZeroConeT(n_eq),
            SupportedConeT::NonnegativeConeT(n_ineq),
        ];
        cones.extend((0..socs).map(|_| SupportedConeT::SecondOrderConeT(3)));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-9)
            .tol_gap_rel(1e-9)
            .tol_feas(1e-9)
            .max_iter(300)
            .build()
            .ok()?;
        let solution = prog.solve(&qv, &cones, settings).ok()?;
        match solution.status {
            SolverStatus::Solved
            | SolverStatus::AlmostSolved
            | SolverStatus::InsufficientProgress => {
                Some(solution.x.iter().zip(&col).map(|(z, c)| z * c).collect())
            }
            _ => None,
        }
    }

    /// The rest and boundary conditions and the discretised dynamics
    /// `x_{i+1} − x_i = d_i (u_i + u_{i+1})` of each interval.
    fn equalities(&self) -> Vec<(Lin, f64)> {
        let Restricted {
            lay, kinds, d, cfg, ..
        } = *self;
        let n = lay.n;
        let mut eq = Vec::new();
        let x0 = cfg.start_speed * cfg.start_speed;
        let x1 = cfg.end_speed * cfg.end_speed;
        eq.push((var(lay.x(0), 1.0), x0));
        eq.push((var(lay.x(n), 1.0), x1));
        for (i, kind) in kinds.iter().enumerate() {
            match kind {
                Kind::Regular => eq.push((
                    Lin {
                        terms: vec![
                            (lay.x(i + 1), 1.0),
                            (lay.x(i), -1.0),
                            (lay.u(i), -d[i]),
                            (lay.u(i + 1), -d[i]),
                        ],
                        c: 0.0,
                    },
                    0.0,
                )),
                Kind::RestStart => eq.push((var(lay.u(i), 1.0), 0.0)),
                Kind::RestEnd => eq.push((var(lay.u(i + 1), 1.0), 0.0)),
            }
        }
        eq
    }

    /// The tension bounds and rate limits at each sample, each row scaled
    /// to a largest coefficient of 1.
    // `r` is a tendon: it indexes the bounds, their margins and the rates alike.
    #[allow(clippy::needless_range_loop)]
    fn inequalities(&self) -> Vec<(Lin, f64)> {
        let Restricted {
            lay,
            kinds,
            d,
            samples,
            xbar,
            rate,
            problem,
            ..
        } = *self;
        let m = lay.m;
        let b = &problem.bounds;
        let scale_t: Vec<f64> = b.max.iter().map(|v| MARGIN * v.abs().max(1.0)).collect();
        let mut ineq: Vec<(Lin, f64)> = Vec::new();
        for (k, sm) in samples.iter().enumerate() {
            let i = sm.interval;
            let (x, u, up) = profile(lay, kinds, d, i, sm.tau);
            let th = sm.tau / d[i];
            let law = &sm.law;
            // the ν terms of row r of coef·μ + dcoef·μ' (μ = t_mid + Bν, whose
            // t_mid part is the law's n_mid, added as a constant by the caller)
            let mu_terms = |r: usize, coef: &[f64], dcoef: Option<&[f64]>| -> Vec<(usize, f64)> {
                let mut t = Vec::new();
                for (g, w0, w1) in [(i, 1.0 - th, -1.0 / d[i]), (i + 1, th, 1.0 / d[i])] {
                    let cb = lay.through_basis(coef, r, g);
                    let db = dcoef.map(|dc| lay.through_basis(dc, r, g));
                    for l in 0..lay.dim(g) {
                        let v = cb[l] * w0 + db.as_ref().map_or(0.0, |db| db[l] * w1);
                        t.push((lay.mu(g, l), v));
                    }
                }
                t
            };
            for r in 0..m {
                // tension
                let mut t = Lin::default();
                t.add(&u, law.a_u[r]);
                t.add(&x, law.a_x[r]);
                t.c += law.a_0[r];
                t.c += law.n_mid[r];
                if lay.free {
                    t.terms.extend(mu_terms(r, &law.null, None));
                }
                ineq.push((t.clone(), b.max[r] - scale_t[r]));
                let mut neg = Lin::default();
                neg.add(&t, -1.0);
                ineq.push((neg, -b.min[r] - scale_t[r]));
            }
            for p in &law.perp {
                let mut t = Lin::default();
                t.add(&u, p[0]);
                t.add(&x, p[1]);
                t.c += p[2];
                ineq.push((t.clone(), law.perp_tol));
                let mut neg = Lin::default();
                neg.add(&t, -1.0);
                ineq.push((neg, law.perp_tol));
            }
            match up {
                Some(up) => {
                    let xb = xbar[k];
                    for r in 0..m {
                        // D_r = a_u' u + a_x' x + a_0' + (Nμ)' + a_u u' + 2 a_x u
                        let sl = &sm.slope;
                        let mut dr = Lin::default();
                        dr.add(&u, sl.a_u[r] + 2.0 * law.a_x[r]);
                        dr.add(&x, sl.a_x[r]);
                        dr.add(&up, law.a_u[r]);
                        dr.c += sl.a_0[r];
                        dr.c += sl.n_mid[r];
                        if lay.free {
                            dr.terms.extend(mu_terms(r, &sl.null, Some(&law.null)));
                        }
                        // ±D_r + R x/(2 x̄^{3/2}) ≤ 3R/(2√x̄), times 2x̄^{3/2}/R
                        let rr = rate[r] * (1.0 - MARGIN);
                        let f = 2.0 * xb * xb.sqrt() / rr;
                        for sg in [1.0, -1.0] {
                            let mut l = Lin::default();
                            l.add(&dr, sg * f);
                            l.add(&x, 1.0);
                            ineq.push((l, 3.0 * xb));
                        }
                    }
                }
                None => {
                    // a rest end (σ = 0): 0 ≤ α ≤ (9R/(2|Γ|))^{2/3}
                    let (kk, sg) = if kinds[i] == Kind::RestStart {
                        (i + 1, 1.0)
                    } else {
                        (i, -1.0)
                    };
                    let (al, _) = rest_coefficients(d[i], sg);
                    let alpha = Lin {
                        terms: vec![(lay.x(kk), al[0]), (lay.u(kk), al[1])],
                        c: 0.0,
                    };
                    let mut neg = Lin::default();
                    neg.add(&alpha, -1.0);
                    ineq.push((neg, 0.0));
                    for r in 0..m {
                        let g = law.a_u[r].abs();
                        if g > 0.0 {
                            let cap = (9.0 * rate[r] * (1.0 - MARGIN) / (2.0 * g)).powf(2.0 / 3.0);
                            ineq.push((alpha.clone(), cap));
                        }
                    }
                }
            }
        }
        for (l, bnd) in &mut ineq {
            // rows scaled to a largest coefficient of 1
            let big = l.terms.iter().map(|t| t.1.abs()).fold(0.0, f64::max);
            if big > 0.0 {
                l.terms.iter_mut().for_each(|t| t.1 /= big);
                l.c /= big;
                *bnd /= big;
            }
        }
        ineq
    }

    /// The second-order cones: `w_k² ≤ x_k` at each distinct sample, and the
    /// time per sub-interval; returns how many.
    fn cones(&self, prog: &mut lp::Program) -> usize {
        let Restricted {
            lay,
            kinds,
            d,
            samples,
            ..
        } = *self;
        let n = lay.n;
        // Cones: w_k² ≤ x_k at each distinct sample, time per sub-interval.
        let k1 = SAMPLES + 1;
        let mut socs = 0;
        for (k, sm) in samples.iter().enumerate() {
            if k % k1 == SAMPLES && sm.interval + 1 < n {
                continue; // the next interval's first sample is the same point
            }
            let (x, _, _) = profile(lay, kinds, d, sm.interval, sm.tau);
            let w = lay.w(distinct(k));
            // s = (x + 1, 2w, x − 1) ∈ SOC
            let mut a = Lin::default();
            a.add(&x, -1.0);
            push(prog, &a, 1.0);
            push(prog, &var(w, -2.0), 0.0);
            push(prog, &a, -1.0);
            socs += 1;
        }
        for (i, kind) in kinds.iter().enumerate() {
            let h = d[i] / SAMPLES as f64;
            for j in 0..SAMPLES {
                let (ka, kb) = (i * SAMPLES + j, i * SAMPLES + j + 1);
                let e = lay.e(ka);
                // e·q ≥ r², q = w_a + w_b (or the one nonzero w next to a rest end)
                let (q, r2) = match kind {
                    Kind::RestStart if j == 0 => (var(lay.w(kb), 1.0), 3.0 * h),
                    Kind::RestEnd if j == SAMPLES - 1 => (var(lay.w(ka), 1.0), 3.0 * h),
                    _ => (
                        Lin {
                            terms: vec![(lay.w(ka), 1.0), (lay.w(kb), 1.0)],
                            c: 0.0,
                        },
                        2.0 * h,
                    ),
                };
                // s = (e + q, 2r, e − q)
                let mut p1 = var(e, -1.0);
                p1.add(&q, -1.0);
                push(prog, &p1, 0.0);
                push(prog, &Lin::default(), 2.0 * r2.sqrt());
                let mut p3 = var(e, -1.0);
                p3.add(&q, 1.0);
                push(prog, &p3, 0.0);
                socs += 1;
            }
        }
        socs
    }
}

#[allow(clippy::too_many_arguments)]
fn finish(
    problem: &Problem,
    cfg: &SmoothConfig,
    rate: &[f64],
    lay: &Layout,
    kinds: &[Kind],
    s_grid: &[f64],
    samples: &[Sample],
    it: Iterate,
    iterations: usize,
    last_improvement: f64,
) -> SmoothSolution {
    let n = lay.n;
    let d: Vec<f64> = s_grid.windows(2).map(|w| w[1] - w[0]).collect();
    let z = &it.z;
    let times = time_of(kinds, &d, &it.x_sample, Some((lay, z)));
    let k1 = SAMPLES + 1;
    let mut out = SmoothSolution {
        method: cfg.method,
        rate: rate.to_vec(),
        grid: s_grid.to_vec(),
        x_grid: (0..=n).map(|i| z[lay.x(i)]).collect(),
        u_grid: (0..=n).map(|i| z[lay.u(i)]).collect(),
        mu_grid: lay.free.then(|| (0..=n).map(|i| lay.mu_at(z, i)).collect()),
        s: Vec::new(),
        time: Vec::new(),
        sdot: Vec::new(),
        sddot: Vec::new(),
        sdddot: Vec::new(),
        tensions: Vec::new(),
        rates: Vec::new(),
        q: Vec::new(),
        qdot: Vec::new(),
        total_time: it.time,
        iterations,
        rate_ratio_max: it.rate_ratio_max,
        tension_excess: f64::NEG_INFINITY,
        last_improvement,
    };
    let b = &problem.bounds;
    for (k, sm) in samples.iter().enumerate() {
        let st = sample_state(lay, kinds, &d, sm, z);
        let ten = sm
            .law
            .tensions(st.1, st.0, st.3.as_ref().map(|(a, _)| a.as_slice()));
        for (j, v) in ten.iter().enumerate() {
            out.tension_excess = out.tension_excess.max(v - b.max[j]).max(b.min[j] - v);
        }
        let last = k == samples.len() - 1;
        if k % k1 == SAMPLES && !last {
            continue;
        }
        let (r, jerk) = sample_rate(kinds, &d, sm, z, lay, &st);
        let sdot = st.0.sqrt();
        out.s.push(sm.law.s);
        out.time.push(times[sm.interval * SAMPLES + k % k1]);
        out.sdot.push(sdot);
        out.sddot.push(st.1);
        out.sdddot.push(jerk);
        out.tensions.push(ten);
        out.rates.push(r);
        out.q.push(sm.law.q.clone());
        out.qdot.push(sm.law.dq.iter().map(|v| v * sdot).collect());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Path, TensionBounds, FIG7_CURVE};
    use taut_core::model::builtin;

    fn fig7() -> Problem {
        let net = builtin::by_name("two-link-pulley").unwrap();
        let path = Path::tip(&net, FIG7_CURVE, 1.0, None).unwrap();
        let m = net.m();
        Problem::new(net, [0.0, 0.0], path, TensionBounds::uniform(m, 5.0, 95.0)).unwrap()
    }

    /// The law's least-squares tensions are the constraint module's `t₂`
    /// (computed from `ls_matrix`, `ls_offset` in the shifted bounds).
    #[test]
    fn least_squares_law_matches_the_station() {
        let p = fig7();
        for &(s, u, x) in &[(0.1, 3.0, 2.0), (0.5, -7.0, 11.0), (0.93, 1.0, 0.0)] {
            let l = law(&p, s).unwrap();
            let st = p.station(s, Method::Lambda2).unwrap();
            let a = l.tensions(u, x, None);
            let b = st.tensions(Method::Lambda2, &p.bounds, u, x).unwrap();
            for (a, b) in a.iter().zip(&b) {
                assert!((a - b).abs() < 1e-10 * (1.0 + b.abs()), "{a} vs {b}");
            }
        }
    }

    /// Eq. 9: `Γ s⃛ + Δ` equals central differences in time of the tensions
    /// along `s(t) = 0.2 + 0.3t + 0.4t² − 0.5t³`, for the least-squares law
    /// and for a null-space part `μ(s)`.
    #[test]
    fn gamma_delta_match_finite_differences_in_time() {
        let p = fig7();
        let st = |t: f64| {
            (
                0.2 + 0.3 * t + 0.4 * t * t - 0.5 * t * t * t,
                0.3 + 0.8 * t - 1.5 * t * t,
                0.8 - 3.0 * t,
                -3.0,
            )
        };
        let mu = |s: f64| -> (Vec<f64>, Vec<f64>) {
            (
                vec![40.0 + 10.0 * s, 50.0 - 5.0 * s * s, 30.0, 60.0 + s],
                vec![10.0, -10.0 * s, 0.0, 1.0],
            )
        };
        let tension = |t: f64, free: bool| -> Vec<f64> {
            let (s, sd, sdd, _) = st(t);
            let l = law(&p, s).unwrap();
            let m = free.then(|| mu(s).0);
            l.tensions(sdd, sd * sd, m.as_deref())
        };
        for free in [false, true] {
            for &t in &[0.1, 0.4, 0.7] {
                let (s, sd, sdd, sddd) = st(t);
                let (l, sl) = law_and_slope(&p, s, 0.0, 1.0).unwrap();
                let (mv, dmv) = mu(s);
                let (g, dl) = gamma_delta(
                    &l,
                    &sl,
                    sd,
                    sdd,
                    free.then_some((mv.as_slice(), dmv.as_slice())),
                );
                let h = 1e-5;
                let (a, b) = (tension(t - h, free), tension(t + h, free));
                for r in 0..4 {
                    let fd = (b[r] - a[r]) / (2.0 * h);
                    let v = g[r] * sddd + dl[r];
                    assert!(
                        (fd - v).abs() < 1e-6 * (1.0 + fd.abs()),
                        "free {free}, t {t}, tendon {r}: {v} vs finite difference {fd}"
                    );
                }
            }
        }
    }

    /// The rest-end time in closed form against a fine midpoint sum (in
    /// `r = σ^{1/3}`, where the integrand is smooth).
    #[test]
    fn rest_time_matches_quadrature() {
        for &(a, b, h) in &[
            (3.0f64, 2.0f64, 0.01f64),
            (3.0, -50.0, 0.01),
            (1.0, 0.0, 0.2),
        ] {
            let c: f64 = h.cbrt();
            let k = 200_000;
            let q: f64 = (0..k)
                .map(|i| {
                    let r = (i as f64 + 0.5) * c / k as f64;
                    3.0 / (a + b * r * r).sqrt() * c / k as f64
                })
                .sum();
            let t = rest_time(a, b, h).unwrap();
            assert!((t - q).abs() < 1e-9 * q, "{t} vs {q}");
        }
        assert!(rest_time(0.0, 1.0, 0.1).is_none());
    }

    #[test]
    fn bad_rates_are_refused() {
        let p = fig7();
        let cfg = SmoothConfig::default();
        for r in [
            vec![100.0; 3],
            vec![0.0; 4],
            vec![-1.0; 4],
            vec![f64::NAN; 4],
        ] {
            match solve(&p, &cfg, &r, None) {
                Err(MinTimeError::Invalid(_)) => {}
                other => panic!("{r:?}: {other:?}"),
            }
        }
    }
}
