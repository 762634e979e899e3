//! Paths `q(s)` with `q'(s)`, `q''(s)` (MATH.md §8), from a tip curve and
//! inverse kinematics, or directly in joint space.
//!
//! **Tip curves** `r(s)` of one chain's last bar tip:
//! - [`TipCurve::Cubic`], the paper's Fig. 7 path `x = k(s − s₀)³ + x₀`, `y = s + c`;
//! - [`TipCurve::Polyline`], parametrised by arc length; the tip must stop at
//!   every interior vertex (its direction jumps), so those `s` are *stops*;
//! - [`TipCurve::Spline`], a natural cubic spline through points, parametrised
//!   by cumulative chord length.
//!
//! **Inverse kinematics.** With the tip Jacobian `J = ∂p/∂q` (2 × b):
//! `J q' = r'` and `J q'' + J̇ q' = r''`, `J̇ q' = −Σ a_k e(θ_k) θ_k'²`.
//! - two bars: closed form (`elbow` picks the sign of the relative angle
//!   `φ = θ₂ − θ₁`), `q' = J⁻¹ r'`, `q'' = J⁻¹(r'' − J̇ q')`;
//! - more bars (redundant): the minimum-norm resolved rate `q' = J⁺ r'`,
//!   integrated by RK4 on a fixed table (with a Gauss–Newton correction back
//!   onto `r`), and its exact derivative
//!   `q'' = J⁺(r'' − J̇ q') + (I − J⁺J) J̇ᵀ (J Jᵀ)⁻¹ r'`.
//!
//! Angles are unwrapped to within `π` of the start configuration, so `q(s)` is
//! continuous for paths that turn a bar by less than half a turn.
//!
//! **Joint paths**: a natural cubic spline through waypoints `q_j` at
//! `s_j = j/(K − 1)` (two waypoints give a straight line).

use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use std::f64::consts::PI;
use taut_core::model::{AnyNetwork, Network};

/// `q`, `q'`, `q''` at one `s`.
#[derive(Clone, Debug, PartialEq)]
pub struct PathPoint {
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    pub ddq: Vec<f64>,
}

/// Why a path cannot be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathError {
    #[error("the tip cannot reach ({x:.4}, {y:.4}) at s = {s:.6}: it is {dist:.4} m from the base, the chain reaches [{min:.4}, {max:.4}] m; move or shrink the path")]
    Unreachable {
        s: f64,
        x: f64,
        y: f64,
        dist: f64,
        min: f64,
        max: f64,
    },
    #[error("the path passes through a singular configuration at s = {s:.6} (the tip Jacobian loses rank); keep the path away from full stretch and fold")]
    Singular { s: f64 },
    #[error("numeric inverse kinematics did not converge at s = {s:.6} (residual {residual:.3e} m); give `q0`, a configuration near the path's start")]
    NoConvergence { s: f64, residual: f64 },
    #[error("{0}")]
    Invalid(String),
}

/// A natural cubic spline `y(s)` through `(s_j, y_j)`, `s` strictly increasing.
#[derive(Clone, Debug)]
pub struct Spline {
    s: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl Spline {
    pub fn new(s: Vec<f64>, y: Vec<f64>) -> Result<Self, String> {
        let k = s.len();
        if k < 2 || y.len() != k {
            return Err("a spline needs at least two points".into());
        }
        if s.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err("spline parameters must be strictly increasing (repeated points?)".into());
        }
        let mut m = vec![0.0; k];
        if k > 2 {
            // Tridiagonal system for interior second derivatives (Thomas algorithm).
            let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
            let nint = k - 2;
            let mut diag = vec![0.0; nint];
            let mut rhs = vec![0.0; nint];
            let mut sub = vec![0.0; nint];
            for i in 0..nint {
                diag[i] = 2.0 * (h[i] + h[i + 1]);
                rhs[i] = 6.0 * ((y[i + 2] - y[i + 1]) / h[i + 1] - (y[i + 1] - y[i]) / h[i]);
                sub[i] = h[i];
            }
            for i in 1..nint {
                let w = sub[i] / diag[i - 1];
                diag[i] -= w * h[i];
                rhs[i] -= w * rhs[i - 1];
            }
            for i in (0..nint).rev() {
                let upper = if i + 1 < nint {
                    h[i + 1] * m[i + 2]
                } else {
                    0.0
                };
                m[i + 1] = (rhs[i] - upper) / diag[i];
            }
        }
        Ok(Spline { s, y, m })
    }

    /// Value, first and second derivative at `t` (clamped to the knots' span).
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let k = self.s.len();
        let j = match self.s.partition_point(|&v| v <= t) {
            0 => 0,
            p if p >= k => k - 2,
            p => p - 1,
        };
        let (s0, s1) = (self.s[j], self.s[j + 1]);
        let h = s1 - s0;
        let (a, b) = ((s1 - t) / h, (t - s0) / h);
        let (m0, m1) = (self.m[j], self.m[j + 1]);
        let (y0, y1) = (self.y[j], self.y[j + 1]);
        let v = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d = (y1 - y0) / h + (-(3.0 * a * a - 1.0) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let dd = a * m0 + b * m1;
        [v, d, dd]
    }
}

/// A curve `r(s)` in the plane with `r'`, `r''`.
#[derive(Clone, Debug)]
pub enum TipCurve {
    /// `x = k (s − s₀)³ + x₀`, `y = s + c`, `s ∈ [s_start, s_end]`.
    Cubic {
        k: f64,
        s0: f64,
        x0: f64,
        c: f64,
        s_start: f64,
        s_end: f64,
    },
    /// Straight segments; `s` is arc length from the first point.
    Polyline {
        points: Vec<[f64; 2]>,
        cum: Vec<f64>,
    },
    /// Natural cubic splines `x(s)`, `y(s)`, `s` cumulative chord length.
    Spline { x: Spline, y: Spline, end: f64 },
}

/// The path of the paper's Fig. 7 (§5): `x = 4 (s − 0.5)³`, `y = s + 0.25`,
/// `s ∈ [0, 1]`. The paper prints `y = s + 5`, beyond the reach of the
/// two-link arm; `c = 0.25` keeps the whole path in its workspace (see
/// `studies/paper-fig7.toml`). A `paper-cubic` study path takes its `k`,
/// `s0`, `x0` and `s_range` defaults from here.
pub const FIG7_CURVE: TipCurve = TipCurve::Cubic {
    k: 4.0,
    s0: 0.5,
    x0: 0.0,
    c: 0.25,
    s_start: 0.0,
    s_end: 1.0,
};

impl TipCurve {
    pub fn polyline(points: Vec<[f64; 2]>) -> Result<Self, String> {
        if points.len() < 2 {
            return Err("a polyline needs at least two points".into());
        }
        let mut cum = vec![0.0];
        for w in points.windows(2) {
            let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            if l.is_nan() || l <= 0.0 {
                return Err("polyline points must be distinct consecutive points".into());
            }
            cum.push(cum.last().unwrap() + l);
        }
        Ok(TipCurve::Polyline { points, cum })
    }

    pub fn spline(points: Vec<[f64; 2]>) -> Result<Self, String> {
        if points.len() < 2 {
            return Err("a spline needs at least two points".into());
        }
        let mut cum = vec![0.0];
        for w in points.windows(2) {
            cum.push(cum.last().unwrap() + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        let end = *cum.last().unwrap();
        let x = Spline::new(cum.clone(), points.iter().map(|p| p[0]).collect())?;
        let y = Spline::new(cum, points.iter().map(|p| p[1]).collect())?;
        Ok(TipCurve::Spline { x, y, end })
    }

    pub fn domain(&self) -> (f64, f64) {
        match self {
            TipCurve::Cubic { s_start, s_end, .. } => (*s_start, *s_end),
            TipCurve::Polyline { cum, .. } => (0.0, *cum.last().unwrap()),
            TipCurve::Spline { end, .. } => (0.0, *end),
        }
    }

    /// Interior `s` where the tip must be at rest.
    pub fn stops(&self) -> Vec<f64> {
        match self {
            TipCurve::Polyline { points, cum } => (1..points.len() - 1)
                .filter(|&i| {
                    let (a, b, c) = (points[i - 1], points[i], points[i + 1]);
                    let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
                    let dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]);
                    cross.abs() > 1e-12 * (cum[i + 1] - cum[i - 1]).powi(2) || dot < 0.0
                })
                .map(|i| cum[i])
                .collect(),
            _ => Vec::new(),
        }
    }

    /// `[r, r', r'']` at `s` (on a polyline vertex, the segment that starts there).
    pub fn eval(&self, s: f64) -> [[f64; 2]; 3] {
        match self {
            TipCurve::Cubic { k, s0, x0, c, .. } => {
                let d = s - s0;
                [
                    [k * d * d * d + x0, s + c],
                    [3.0 * k * d * d, 1.0],
                    [6.0 * k * d, 0.0],
                ]
            }
            TipCurve::Polyline { points, cum } => {
                let nseg = points.len() - 1;
                let j = cum.partition_point(|&v| v <= s).clamp(1, nseg) - 1;
                let (a, b) = (points[j], points[j + 1]);
                let l = cum[j + 1] - cum[j];
                let u = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
                let t = s - cum[j];
                [[a[0] + u[0] * t, a[1] + u[1] * t], u, [0.0, 0.0]]
            }
            TipCurve::Spline { x, y, .. } => {
                let (xv, yv) = (x.eval(s), y.eval(s));
                [[xv[0], yv[0]], [xv[1], yv[1]], [xv[2], yv[2]]]
            }
        }
    }
}

/// How the tip's chain is inverted.
#[derive(Clone, Debug)]
enum Ik {
    /// Two bars, closed form; `elbow` = ±1 is the sign of `φ = θ₂ − θ₁`.
    TwoBar { elbow: f64 },
    /// Redundant chain: table of `q` at `s_start + j·h` (resolved rate).
    Numeric { table: Vec<Vec<f64>>, h: f64 },
}

/// A path of the whole network's configuration.
#[derive(Clone, Debug)]
pub enum Path {
    Tip(Box<TipPath>),
    Joint(JointPath),
}

#[derive(Clone, Debug)]
pub struct TipPath {
    pub curve: TipCurve,
    base: [f64; 2],
    lengths: Vec<f64>,
    ik: Ik,
    /// `q` at the start, for unwrapping.
    q_ref: Vec<f64>,
}

#[derive(Clone, Debug)]
pub struct JointPath {
    splines: Vec<Spline>,
}

/// Rows of the tip Jacobian of a chain: tip `p`, `J` (2 × b, as columns), at `q`.
fn tip_kinematics(base: [f64; 2], lengths: &[f64], q: &[f64]) -> ([f64; 2], DMatrix<f64>) {
    let b = lengths.len();
    let mut p = base;
    let mut j = DMatrix::zeros(2, b);
    for k in 0..b {
        let (s, c) = q[k].sin_cos();
        p[0] += lengths[k] * c;
        p[1] += lengths[k] * s;
        j[(0, k)] = -lengths[k] * s;
        j[(1, k)] = lengths[k] * c;
    }
    (p, j)
}

fn wrap_near(v: f64, reference: f64) -> f64 {
    let d = (v - reference + PI).rem_euclid(2.0 * PI) - PI;
    reference + d
}

/// Number of table intervals of the numeric inverse kinematics.
pub const IK_TABLE: usize = 4096;
/// Largest tip residual (relative to the chain's reach) accepted from the numeric IK.
pub const IK_RTOL: f64 = 1e-10;

impl TipPath {
    /// `q` for a two-bar chain, closed form.
    fn two_bar_q(&self, s: f64, r: [f64; 2], elbow: f64) -> Result<[f64; 2], PathError> {
        let (a1, a2) = (self.lengths[0], self.lengths[1]);
        let (x, y) = (r[0] - self.base[0], r[1] - self.base[1]);
        let d2 = x * x + y * y;
        let cphi = (d2 - a1 * a1 - a2 * a2) / (2.0 * a1 * a2);
        if cphi.is_nan() || cphi.abs() > 1.0 {
            return Err(PathError::Unreachable {
                s,
                x: r[0],
                y: r[1],
                dist: d2.sqrt(),
                min: (a1 - a2).abs(),
                max: a1 + a2,
            });
        }
        let phi = elbow * cphi.acos();
        let t1 = y.atan2(x) - (a2 * phi.sin()).atan2(a1 + a2 * phi.cos());
        Ok([t1, t1 + phi])
    }

    fn jacobian_solve(
        &self,
        s: f64,
        q: &[f64],
        r1: [f64; 2],
        r2: [f64; 2],
    ) -> Result<PathPoint, PathError> {
        let (_, j) = tip_kinematics(self.base, &self.lengths, q);
        let b = self.lengths.len();
        let jjt = &j * j.transpose();
        let scale: f64 = self.lengths.iter().map(|a| a * a).sum();
        let det = jjt.determinant();
        if det.is_nan() || det.abs() <= 1e-9 * scale * scale {
            return Err(PathError::Singular { s });
        }
        let w = Matrix2::new(jjt[(0, 0)], jjt[(0, 1)], jjt[(1, 0)], jjt[(1, 1)])
            .try_inverse()
            .ok_or(PathError::Singular { s })?;
        let y = w * Vector2::new(r1[0], r1[1]);
        let dq: Vec<f64> = (0..b)
            .map(|k| j[(0, k)] * y[0] + j[(1, k)] * y[1])
            .collect();
        // J̇ q' = −Σ a_k e(θ_k) θ_k'²
        let mut jdqd = [0.0, 0.0];
        for k in 0..b {
            let (sn, cs) = q[k].sin_cos();
            jdqd[0] -= self.lengths[k] * cs * dq[k] * dq[k];
            jdqd[1] -= self.lengths[k] * sn * dq[k] * dq[k];
        }
        let z = w * Vector2::new(r2[0] - jdqd[0], r2[1] - jdqd[1]);
        let mut ddq: Vec<f64> = (0..b)
            .map(|k| j[(0, k)] * z[0] + j[(1, k)] * z[1])
            .collect();
        if b > 2 {
            // (I − J⁺J) J̇ᵀ y, with J̇ column k = −a_k e(θ_k) θ_k'.
            let jd_t_y: DVector<f64> = DVector::from_fn(b, |k, _| {
                let (sn, cs) = q[k].sin_cos();
                -self.lengths[k] * dq[k] * (cs * y[0] + sn * y[1])
            });
            let jv = &j * &jd_t_y;
            let back = w * Vector2::new(jv[0], jv[1]);
            for (k, v) in ddq.iter_mut().enumerate() {
                *v += jd_t_y[k] - (j[(0, k)] * back[0] + j[(1, k)] * back[1]);
            }
        }
        Ok(PathPoint {
            q: q.to_vec(),
            dq,
            ddq,
        })
    }

    /// Resolved-rate velocity `q' = J⁺ r'(s)` at `q`.
    fn rate(&self, s: f64, q: &[f64]) -> Result<Vec<f64>, PathError> {
        let [_, r1, _] = self.curve.eval(s);
        Ok(self.jacobian_solve(s, q, r1, [0.0, 0.0])?.dq)
    }

    /// Gauss–Newton (minimum-norm steps) towards `r(s)`.
    fn correct(&self, s: f64, q: &mut [f64], iters: usize) -> Result<f64, PathError> {
        let [r, _, _] = self.curve.eval(s);
        let mut res = f64::INFINITY;
        for _ in 0..iters {
            let (p, _) = tip_kinematics(self.base, &self.lengths, q);
            let e = [r[0] - p[0], r[1] - p[1]];
            res = e[0].hypot(e[1]);
            if res <= IK_RTOL * self.reach() {
                break;
            }
            let step = self.jacobian_solve(s, q, e, [0.0, 0.0])?.dq;
            q.iter_mut().zip(&step).for_each(|(a, d)| *a += d);
        }
        Ok(res)
    }

    fn reach(&self) -> f64 {
        self.lengths.iter().sum()
    }

    fn rk4(&self, s: f64, q: &[f64], h: f64) -> Result<Vec<f64>, PathError> {
        let add = |x: &[f64], k: &[f64], f: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + f * b).collect()
        };
        let k1 = self.rate(s, q)?;
        let k2 = self.rate(s + h / 2.0, &add(q, &k1, h / 2.0))?;
        let k3 = self.rate(s + h / 2.0, &add(q, &k2, h / 2.0))?;
        let k4 = self.rate(s + h, &add(q, &k3, h))?;
        Ok((0..q.len())
            .map(|i| q[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect())
    }

    pub fn eval(&self, s: f64) -> Result<PathPoint, PathError> {
        let [r, r1, r2] = self.curve.eval(s);
        let q = match &self.ik {
            Ik::TwoBar { elbow } => {
                let q = self.two_bar_q(s, r, *elbow)?;
                vec![
                    wrap_near(q[0], self.q_ref[0]),
                    wrap_near(q[1], self.q_ref[1]),
                ]
            }
            Ik::Numeric { table, h } => {
                let (s0, _) = self.curve.domain();
                let j = (((s - s0) / h).floor().max(0.0) as usize).min(table.len() - 1);
                let sj = s0 + j as f64 * h;
                let mut q = if s - sj > 0.0 {
                    self.rk4(sj, &table[j], s - sj)?
                } else {
                    table[j].clone()
                };
                let res = self.correct(s, &mut q, 3)?;
                if res > 1e-6 * self.reach() {
                    return Err(PathError::NoConvergence { s, residual: res });
                }
                q
            }
        };
        self.jacobian_solve(s, &q, r1, r2)
    }
}

impl Path {
    /// A tip path for `net`, whose bars must form one chain of ≥ 2 bars.
    /// `elbow` (two bars) is `+1` or `−1`; `q0` (more bars) a configuration
    /// near the start, else a bent guess pointing at the start.
    pub fn tip(
        net: &Network,
        curve: TipCurve,
        elbow: f64,
        q0: Option<Vec<f64>>,
    ) -> Result<Path, PathError> {
        let chains: Vec<_> = net.chains.iter().filter(|c| !c.bars.is_empty()).collect();
        if chains.len() != 1 || chains[0].bars.len() < 2 {
            return Err(PathError::Invalid(format!(
                "a tip path needs a network with one chain of at least two bars (`{}` has {} chains with bars); give a joint path (`kind = \"joint-spline\"`) instead",
                net.name,
                chains.len()
            )));
        }
        let ch = chains[0];
        let lengths: Vec<f64> = ch.bars.iter().map(|b| b.length).collect();
        let (s0, s1) = curve.domain();
        if s0.is_nan() || s1.is_nan() || s1 <= s0 {
            return Err(PathError::Invalid(
                "the path's parameter range is empty".into(),
            ));
        }
        let mut tp = TipPath {
            curve,
            base: ch.base,
            lengths,
            ik: Ik::TwoBar { elbow },
            q_ref: vec![0.0; ch.bars.len()],
        };
        let [r, _, _] = tp.curve.eval(s0);
        if ch.bars.len() == 2 {
            let q = tp.two_bar_q(s0, r, elbow)?;
            tp.q_ref = q.to_vec();
            return Ok(Path::Tip(Box::new(tp)));
        }
        let b = ch.bars.len();
        let mut q = q0.unwrap_or_else(|| {
            let dir = (r[1] - ch.base[1]).atan2(r[0] - ch.base[0]);
            (0..b)
                .map(|k| dir + if k % 2 == 0 { 0.4 } else { -0.4 })
                .collect()
        });
        if q.len() != b {
            return Err(PathError::Invalid(format!(
                "q0 has {} angles, the chain has {b} bars",
                q.len()
            )));
        }
        let res = tp.correct(s0, &mut q, 50)?;
        if res > 1e-6 * tp.reach() {
            return Err(PathError::NoConvergence {
                s: s0,
                residual: res,
            });
        }
        let h = (s1 - s0) / IK_TABLE as f64;
        let mut table = vec![q.clone()];
        for j in 0..IK_TABLE {
            let s = s0 + j as f64 * h;
            let mut next = tp.rk4(s, table.last().unwrap(), h)?;
            tp.correct(s + h, &mut next, 2)?;
            table.push(next);
        }
        tp.q_ref = q;
        tp.ik = Ik::Numeric { table, h };
        Ok(Path::Tip(Box::new(tp)))
    }

    /// A joint path through `waypoints` (each `n` coordinates: angles in
    /// rad, a free 3-D bar's position in m).
    pub fn joint(n: usize, waypoints: &[Vec<f64>]) -> Result<Path, PathError> {
        if waypoints.len() < 2 {
            return Err(PathError::Invalid(
                "a joint path needs at least two waypoints".into(),
            ));
        }
        if let Some(w) = waypoints.iter().find(|w| w.len() != n) {
            return Err(PathError::Invalid(format!(
                "a waypoint has {} coordinates, the network has {n}",
                w.len(),
            )));
        }
        if let Some(v) = waypoints.iter().flatten().find(|v| !v.is_finite()) {
            return Err(PathError::Invalid(format!(
                "a waypoint coordinate is not finite: {v}"
            )));
        }
        let k = waypoints.len();
        let s: Vec<f64> = (0..k).map(|j| j as f64 / (k - 1) as f64).collect();
        let splines = (0..n)
            .map(|i| Spline::new(s.clone(), waypoints.iter().map(|w| w[i]).collect()))
            .collect::<Result<_, _>>()
            .map_err(PathError::Invalid)?;
        Ok(Path::Joint(JointPath { splines }))
    }

    /// The number of coordinates `q(s)` has.
    pub fn dim(&self) -> usize {
        match self {
            Path::Tip(t) => t.lengths.len(),
            Path::Joint(j) => j.splines.len(),
        }
    }

    pub fn domain(&self) -> (f64, f64) {
        match self {
            Path::Tip(t) => t.curve.domain(),
            Path::Joint(_) => (0.0, 1.0),
        }
    }

    pub fn stops(&self) -> Vec<f64> {
        match self {
            Path::Tip(t) => t.curve.stops(),
            Path::Joint(_) => Vec::new(),
        }
    }

    pub fn eval(&self, s: f64) -> Result<PathPoint, PathError> {
        match self {
            Path::Tip(t) => t.eval(s),
            Path::Joint(j) => {
                let v: Vec<[f64; 3]> = j.splines.iter().map(|sp| sp.eval(s)).collect();
                Ok(PathPoint {
                    q: v.iter().map(|a| a[0]).collect(),
                    dq: v.iter().map(|a| a[1]).collect(),
                    ddq: v.iter().map(|a| a[2]).collect(),
                })
            }
        }
    }

    /// Length of the trace of every tracking point of `net` (m; the chain
    /// tips of a planar network, the bar ends of a 3-D one:
    /// [`AnyNetwork::tracking_points`]), by 2048 chords: the scale tracking
    /// errors are compared with.
    pub fn tracking_length(&self, net: &AnyNetwork) -> Result<f64, PathError> {
        let (s0, s1) = self.domain();
        let k = 2048;
        let mut len = 0.0;
        let mut prev: Option<Vec<glam::DVec3>> = None;
        for j in 0..=k {
            let s = s0 + (s1 - s0) * j as f64 / k as f64;
            let points = net.tracking_points(&self.eval(s)?.q);
            if let Some(p) = &prev {
                len += p
                    .iter()
                    .zip(&points)
                    .map(|(a, b)| a.distance(*b))
                    .sum::<f64>();
            }
            prev = Some(points);
        }
        Ok(len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use taut_core::model::builtin;

    /// q' and q'' against central differences of q(s), and the tip on r(s).
    fn check_derivatives(net: &Network, path: &Path, tip_curve: Option<&TipCurve>) {
        let (s0, s1) = path.domain();
        for j in 1..10 {
            let s = s0 + (s1 - s0) * j as f64 / 10.0 + 1e-3;
            let h = 1e-4;
            let (p, a, b) = (
                path.eval(s).unwrap(),
                path.eval(s - h).unwrap(),
                path.eval(s + h).unwrap(),
            );
            for i in 0..p.q.len() {
                let d1 = (b.q[i] - a.q[i]) / (2.0 * h);
                let d2 = (b.q[i] - 2.0 * p.q[i] + a.q[i]) / (h * h);
                assert!(
                    (d1 - p.dq[i]).abs() < 1e-6 * (1.0 + d1.abs()),
                    "q' {d1} vs {}",
                    p.dq[i]
                );
                assert!(
                    (d2 - p.ddq[i]).abs() < 1e-3 * (1.0 + d2.abs()),
                    "q'' {d2} vs {}",
                    p.ddq[i]
                );
            }
            if let Some(c) = tip_curve {
                let tip = *net.bar_endpoints(&p.q)[0].last().unwrap();
                let [r, _, _] = c.eval(s);
                assert!((tip[0] - r[0]).hypot(tip[1] - r[1]) < 1e-9);
            }
        }
    }

    #[test]
    fn two_bar_closed_form_derivatives() {
        let net = builtin::by_name("two-link-pulley").unwrap();
        let curve = FIG7_CURVE;
        for elbow in [1.0, -1.0] {
            let p = Path::tip(&net, curve.clone(), elbow, None).unwrap();
            check_derivatives(&net, &p, Some(&curve));
        }
    }

    #[test]
    fn three_bar_numeric_derivatives() {
        let mut net = builtin::by_name("two-link-pulley").unwrap();
        let mut b = net.chains[0].bars[1].clone();
        b.name = "link3".into();
        b.length = 0.5;
        net.chains[0].bars.push(b);
        let curve =
            TipCurve::spline(vec![[0.9, 0.4], [0.6, 1.0], [-0.2, 1.3], [-0.6, 0.9]]).unwrap();
        let p = Path::tip(&net, curve.clone(), 1.0, None).unwrap();
        check_derivatives(&net, &p, Some(&curve));
    }

    #[test]
    fn spline_interpolates_and_is_smooth() {
        let sp = Spline::new(vec![0.0, 0.5, 1.5, 2.0], vec![1.0, -1.0, 2.0, 0.0]).unwrap();
        assert!((sp.eval(0.5)[0] + 1.0).abs() < 1e-14);
        assert!((sp.eval(1.5)[0] - 2.0).abs() < 1e-14);
        let e = 1e-9;
        let (l, r) = (sp.eval(0.5 - e), sp.eval(0.5 + e));
        assert!((l[1] - r[1]).abs() < 1e-6 && (l[2] - r[2]).abs() < 1e-6);
        assert!(sp.eval(0.0)[2].abs() < 1e-14 && sp.eval(2.0)[2].abs() < 1e-12);
    }

    #[test]
    fn unreachable_is_reported_with_s() {
        let net = builtin::by_name("two-link-pulley").unwrap();
        // The paper's printed `y = s + 5`.
        let mut curve = FIG7_CURVE;
        if let TipCurve::Cubic { c, .. } = &mut curve {
            *c = 5.0;
        }
        match Path::tip(&net, curve, 1.0, None) {
            Err(PathError::Unreachable { s, .. }) => assert_eq!(s, 0.0),
            other => panic!("{other:?}"),
        }
    }
}
