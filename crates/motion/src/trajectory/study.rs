//! The `taut mintime` study file: its serde shape ([`StudyFile`], unknown
//! fields rejected) and the validated [`MinTimeStudy`].
//!
//! ```toml
//! title = "Fig. 7"
//! network = "two-link-pulley"     # a built-in or a network TOML path (relative to the study)
//! method = "lambda2"              # "lambda2" (Corollary 2), "lambda-free" (Theorem 2) or "both"
//! gravity = [0.0, -9.81]          # m/s²: [x, y] in the plane, [x, y, z] for a 3-D network; default 0
//! intervals = 1000                # grid intervals N
//! start_speed = 0.0               # path speed ṡ at the ends; default 0
//! end_speed = 0.0
//! plot_tendons = ["t1", "t3"]     # tendons drawn in the tension plot; default all
//!
//! [tension]                       # default: 0 ≤ t ≤ the network's yields
//! min = 5.0                       # N; one number for every tendon, or a list
//! max = 95.0
//! rate = 2000.0                   # N/s, |ṫ| ≤ rate: adds the smooth solve (one number or a list)
//! smooth_intervals = 100          # grid of the smooth solve (default 100)
//!
//! [path]
//! kind = "paper-cubic"            # x = k (s − s0)³ + x0, y = s + c, s ∈ s_range
//! c = 0.25                        # k = 4, s0 = 0.5, x0 = 0, s_range = [0, 1] by default
//! elbow = "ccw"                   # two bars: sign of θ₂ − θ₁ ("ccw" > 0, "cw" < 0)
//! # kind = "polyline" | "spline", points = [[x, y], ...]    (tip, m)
//! # kind = "joint-spline", waypoints = [[q1, q2, ...], ...], unit = "deg" | "rad"
//! #   (every coordinate, or for a 3-D network a pose: "home", "twist:20deg";
//! #   `unit` scales angles only, never a free 3-D bar's x, y, z in m)
//! # q0 = [...] (rad): start guess of the numeric IK for chains of three or more bars
//!
//! [[sweep]]                       # optional co-design sweep: every combination is a design
//! param = "tendon.t1.radius"      # a model parameter (see `model::params`)
//! values = [0.08, 0.1, 0.12]
//!
//! [[sweep]]                       # the price of smoothness: T(R) over rate limits (needs `rate`)
//! param = "tension.rate"          # N/s, one limit for every tendon
//! values = [500.0, 1000.0, 2000.0, 5000.0]
//! ```

use super::path::{TipCurve, FIG7_CURVE};
use super::{Config, Method, MinTimeError, Path, Problem, TensionBounds};
use serde::Deserialize;
use std::path::{Path as FsPath, PathBuf};
use taut_core::model::file::resolve_any;
use taut_core::model::params::Param;
use taut_core::model::AnyNetwork;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub title: Option<String>,
    pub network: String,
    #[serde(default)]
    pub method: MethodChoice,
    pub gravity: Option<Vec<f64>>,
    pub intervals: Option<usize>,
    pub start_speed: Option<f64>,
    pub end_speed: Option<f64>,
    pub plot_tendons: Option<Vec<String>>,
    pub tension: Option<TensionFile>,
    pub path: PathFile,
    #[serde(default)]
    pub sweep: Vec<SweepFile>,
}

#[derive(Debug, Default, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub enum MethodChoice {
    #[default]
    Lambda2,
    LambdaFree,
    Both,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum PerTendon {
    One(f64),
    Each(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensionFile {
    pub min: Option<PerTendon>,
    pub max: Option<PerTendon>,
    /// `|ṫ| ≤ rate` (N/s): `taut mintime` only.
    pub rate: Option<PerTendon>,
    /// Grid intervals of the smooth solve: `taut mintime` only.
    pub smooth_intervals: Option<usize>,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub enum Elbow {
    Ccw,
    Cw,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AngleUnit {
    #[default]
    Rad,
    Deg,
}

impl AngleUnit {
    /// The factor to radians.
    pub fn factor(self) -> f64 {
        match self {
            AngleUnit::Rad => taut_core::model::units::Unit::Rad,
            AngleUnit::Deg => taut_core::model::units::Unit::Deg,
        }
        .factor()
    }

    /// Coordinates of `net` as a study writes them (its angles in this
    /// unit; its lengths — a free 3-D bar's x, y, z — in m whatever the
    /// unit, [`AnyNetwork::coordinate_kind`]) in radians and metres. The
    /// one place a waypoint, a sine's centre and amplitude and a
    /// simulation's initial error are converted.
    pub fn coordinates(self, net: &AnyNetwork, values: &[f64]) -> Vec<f64> {
        let f = self.factor();
        values
            .iter()
            .enumerate()
            .map(|(k, v)| {
                if k < net.n() && net.coordinate_kind(k) == taut_core::model::units::Kind::Angle {
                    v * f
                } else {
                    *v
                }
            })
            .collect()
    }
}

#[derive(Debug, Deserialize, Clone)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PathFile {
    PaperCubic {
        c: f64,
        k: Option<f64>,
        s0: Option<f64>,
        x0: Option<f64>,
        s_range: Option<[f64; 2]>,
        elbow: Option<Elbow>,
        q0: Option<Vec<f64>>,
    },
    Polyline {
        points: Vec<[f64; 2]>,
        elbow: Option<Elbow>,
        q0: Option<Vec<f64>>,
    },
    Spline {
        points: Vec<[f64; 2]>,
        elbow: Option<Elbow>,
        q0: Option<Vec<f64>>,
    },
    JointSpline {
        waypoints: Vec<Waypoint>,
        #[serde(default)]
        unit: AngleUnit,
    },
}

/// A waypoint of a joint path: every coordinate, or a named pose of a 3-D
/// network (`home`, `twist:<angle>`: [`taut_core::model::spatial::SpatialNetwork::pose`]).
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum Waypoint {
    Coordinates(Vec<f64>),
    Pose(String),
}

/// The waypoints in radians and metres: numbers scaled by `unit` where they
/// are angles ([`AngleUnit::coordinates`]), poses resolved.
pub fn waypoints(
    net: &AnyNetwork,
    waypoints: &[Waypoint],
    unit: AngleUnit,
) -> Result<Vec<Vec<f64>>, PathError> {
    waypoints
        .iter()
        .map(|w| match w {
            Waypoint::Coordinates(q) => Ok(unit.coordinates(net, q)),
            Waypoint::Pose(spec) => {
                let pose = net.spatial().and_then(|s| s.pose(spec));
                match pose {
                    Some(q) => q.map_err(PathError::Invalid),
                    None => Err(PathError::Invalid(format!(
                        "waypoint `{spec}` is not a pose{}",
                        if net.spatial().is_some() {
                            " (`home` or `twist:<angle>`)"
                        } else {
                            "; a planar network's waypoints list its bar angles"
                        }
                    ))),
                }
            }
        })
        .collect()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    pub param: String,
    pub values: Vec<f64>,
}

/// Indices of the tendons named by `plot_tendons` (all of them by default);
/// the error names the unknown tendon and lists the network's.
pub fn resolve_plot_tendons(
    net: &AnyNetwork,
    names: Option<&[String]>,
) -> Result<Vec<usize>, String> {
    let all = net.tendon_names();
    match names {
        None => Ok((0..net.m()).collect()),
        Some(names) => names
            .iter()
            .map(|n| {
                all.iter().position(|t| t == n).ok_or_else(|| {
                    format!(
                        "plot_tendons: no tendon `{n}` (the network has {})",
                        all.join(", ")
                    )
                })
            })
            .collect(),
    }
}

/// A study file that failed to load.
#[derive(Debug, thiserror::Error)]
pub enum MotionStudyError {
    #[error("cannot read study `{path}`: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("study `{path}`: {message}")]
    Parse { path: String, message: String },
    #[error("study `{path}`: {message}")]
    Invalid { path: String, message: String },
}

/// A validated study.
#[derive(Clone, Debug)]
pub struct MinTimeStudy {
    pub title: String,
    pub net: AnyNetwork,
    /// m/s², two components for a planar network, three for a 3-D one.
    pub gravity: Vec<f64>,
    pub methods: Vec<Method>,
    pub config: Config,
    pub bounds: TensionBounds,
    pub path: PathFile,
    /// Tendon indices drawn in the tension plot.
    pub plot_tendons: Vec<usize>,
    /// `(name, parameter, values)` of each sweep axis.
    pub sweep: Vec<(String, Param, Vec<f64>)>,
    /// Tension-rate limits (N/s) per tendon: the smooth solve, when given.
    pub rate: Option<Vec<f64>>,
    /// Grid intervals of the smooth solve.
    pub smooth_intervals: usize,
    /// Rate limits (N/s, ascending) of a `tension.rate` sweep.
    pub rate_sweep: Vec<f64>,
    pub origin: PathBuf,
}

/// The sweep axis that is the rate limit, not a model parameter.
pub const RATE_AXIS: &str = "tension.rate";

/// Checks rate limits are finite and positive.
pub(crate) fn check_rates(rates: &[f64], what: &str) -> Result<(), String> {
    match rates.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        Some(r) => Err(format!(
            "{what}: tension-rate limits must be finite and > 0 N/s, got {r}"
        )),
        None => Ok(()),
    }
}

pub fn load(path: &FsPath) -> Result<MinTimeStudy, MotionStudyError> {
    parse(&read(path)?, path)
}

/// The text of the `taut mintime` or `taut simulate` study at `path`.
pub(crate) fn read(path: &FsPath) -> Result<String, MotionStudyError> {
    taut_core::study::prelude::read(path).map_err(|source| MotionStudyError::Read {
        path: path.display().to_string(),
        source,
    })
}

/// The prelude of `taut mintime` and `taut simulate` study files: the
/// numbers of `src` guarded, the text parsed into the file's shape `F`, and
/// the directory relative paths start from (that of `origin`).
pub(crate) fn open<'a, F: serde::de::DeserializeOwned>(
    src: &str,
    origin: &'a FsPath,
) -> Result<(F, Option<&'a FsPath>), MotionStudyError> {
    let file = taut_core::study::prelude::parse(src).map_err(|e| MotionStudyError::Parse {
        path: origin.display().to_string(),
        message: e.to_string(),
    })?;
    Ok((file, taut_core::study::prelude::base_dir(origin)))
}

/// The model network `spec` (a built-in or a network file relative to
/// `base_dir`); the error is the study's message.
pub(crate) fn network(spec: &str, base_dir: Option<&FsPath>) -> Result<AnyNetwork, String> {
    resolve_any(spec, base_dir).map_err(|e| e.to_string())
}

/// `bounds` with `[tension]`'s `min` and `max` (one number, or one per
/// tendon of `net`) applied, then checked.
pub(crate) fn tension_bounds(
    mut bounds: TensionBounds,
    tension: Option<&TensionFile>,
    net: &AnyNetwork,
) -> Result<TensionBounds, String> {
    if let Some(t) = tension {
        if let Some(v) = &t.min {
            bounds.min = per_tendon(v, "tension.min", net)?;
        }
        if let Some(v) = &t.max {
            bounds.max = per_tendon(v, "tension.max", net)?;
        }
    }
    bounds
        .validate(net.m())
        .map_err(|e| format!("[tension]: {e}"))?;
    Ok(bounds)
}

/// One value per tendon of `net`: `v` repeated, or `v` itself if it has one
/// per tendon; `what` names the key.
pub(crate) fn per_tendon(v: &PerTendon, what: &str, net: &AnyNetwork) -> Result<Vec<f64>, String> {
    let m = net.m();
    match v {
        PerTendon::One(x) => Ok(vec![*x; m]),
        PerTendon::Each(xs) if xs.len() == m => Ok(xs.clone()),
        PerTendon::Each(xs) => Err(format!(
            "{what} lists {} values, network `{}` has {m} tendons",
            xs.len(),
            net.name()
        )),
    }
}

/// `gravity` (m/s², default none) checked against `net`: finite, two
/// components for a planar network, three for a 3-D one.
pub(crate) fn check_gravity(gravity: Option<&[f64]>, net: &AnyNetwork) -> Result<Vec<f64>, String> {
    let g = gravity.map_or_else(|| vec![0.0; net.space_dim()], <[f64]>::to_vec);
    taut_core::model::AnyDynamics::new(net, &g).map_err(|e| e.to_string())?;
    Ok(g)
}

pub fn parse(src: &str, origin: &FsPath) -> Result<MinTimeStudy, MotionStudyError> {
    let p = origin.display().to_string();
    let (file, base_dir): (StudyFile, _) = open(src, origin)?;
    let invalid = |message: String| MotionStudyError::Invalid {
        path: p.clone(),
        message,
    };
    let net = network(&file.network, base_dir).map_err(invalid)?;
    let bounds = tension_bounds(
        TensionBounds::from_yields(&net),
        file.tension.as_ref(),
        &net,
    )
    .map_err(invalid)?;
    let gravity = check_gravity(file.gravity.as_deref(), &net).map_err(invalid)?;
    let intervals = file.intervals.unwrap_or(1000);
    if !(2..=10_000_000).contains(&intervals) {
        return Err(invalid(format!(
            "intervals must be in 2..=10000000, got {intervals}"
        )));
    }
    let methods = match file.method {
        MethodChoice::Lambda2 => vec![Method::Lambda2],
        MethodChoice::LambdaFree => vec![Method::LambdaFree],
        MethodChoice::Both => vec![Method::Lambda2, Method::LambdaFree],
    };
    let config = Config {
        method: methods[0],
        intervals,
        start_speed: file.start_speed.unwrap_or(0.0),
        end_speed: file.end_speed.unwrap_or(0.0),
    };
    for (what, v) in [
        ("start_speed", config.start_speed),
        ("end_speed", config.end_speed),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(format!("{what} must be ≥ 0, got {v}")));
        }
    }
    let plot_tendons = resolve_plot_tendons(&net, file.plot_tendons.as_deref()).map_err(invalid)?;
    let rate = match file.tension.as_ref().and_then(|t| t.rate.as_ref()) {
        Some(v) => {
            let r = per_tendon(v, "tension.rate", &net).map_err(invalid)?;
            check_rates(&r, "tension.rate").map_err(invalid)?;
            Some(r)
        }
        None => None,
    };
    let smooth_intervals = file
        .tension
        .as_ref()
        .and_then(|t| t.smooth_intervals)
        .unwrap_or(100);
    if !(2..=100_000).contains(&smooth_intervals) {
        return Err(invalid(format!(
            "tension.smooth_intervals must be in 2..=100000, got {smooth_intervals}"
        )));
    }
    let mut sweep = Vec::new();
    let mut rate_sweep = Vec::new();
    for ax in &file.sweep {
        if ax.param == RATE_AXIS {
            if rate.is_none() {
                return Err(invalid(format!(
                    "[[sweep]] `{RATE_AXIS}` needs `[tension] rate` (the limit the single run uses)"
                )));
            }
            if ax.values.is_empty() {
                return Err(invalid(format!("[[sweep]] `{RATE_AXIS}`: no values")));
            }
            check_rates(&ax.values, "[[sweep]] `tension.rate`").map_err(invalid)?;
            rate_sweep = ax.values.clone();
            rate_sweep.sort_by(f64::total_cmp);
            rate_sweep.dedup();
            continue;
        }
        let prm =
            Param::resolve_any(&net, &ax.param).map_err(|e| invalid(format!("[[sweep]]: {e}")))?;
        if ax.values.is_empty() || !ax.values.iter().all(|v| v.is_finite()) {
            return Err(invalid(format!(
                "[[sweep]] `{}`: values must be a non-empty list of numbers",
                ax.param
            )));
        }
        sweep.push((ax.param.clone(), prm, ax.values.clone()));
    }
    let study = MinTimeStudy {
        title: file
            .title
            .unwrap_or_else(|| format!("minimum time of {}", net.name())),
        net,
        gravity,
        methods,
        config,
        bounds,
        path: file.path,
        plot_tendons,
        sweep,
        rate,
        smooth_intervals,
        rate_sweep,
        origin: origin.to_path_buf(),
    };
    // Build the base problem now so path errors name the study.
    study
        .problem(&study.net)
        .map_err(|e| invalid(format!("[path]: {e}")))?;
    Ok(study)
}

impl MinTimeStudy {
    /// The path of the study for `net` (a design of the sweep, or the base network).
    pub fn build_path(&self, net: &AnyNetwork) -> Result<Path, MinTimeError> {
        let elbow_sign = |e: &Option<Elbow>| match e {
            Some(Elbow::Cw) => -1.0,
            _ => 1.0,
        };
        // a tip path's inverse kinematics is planar
        let planar = || {
            net.planar().ok_or_else(|| {
                PathError::Invalid(format!(
                    "a tip path needs a planar network; `{}` is 3-D: give a joint path (`kind = \"joint-spline\"`)",
                    net.name()
                ))
            })
        };
        let path = match &self.path {
            PathFile::PaperCubic {
                c,
                k,
                s0,
                x0,
                s_range,
                elbow,
                q0,
            } => {
                // Defaults from the paper's curve; `c` is always given.
                let TipCurve::Cubic {
                    k: k_fig7,
                    s0: s0_fig7,
                    x0: x0_fig7,
                    s_start,
                    s_end,
                    ..
                } = FIG7_CURVE
                else {
                    unreachable!("FIG7_CURVE is a cubic")
                };
                let [a, b] = s_range.unwrap_or([s_start, s_end]);
                let curve = TipCurve::Cubic {
                    k: k.unwrap_or(k_fig7),
                    s0: s0.unwrap_or(s0_fig7),
                    x0: x0.unwrap_or(x0_fig7),
                    c: *c,
                    s_start: a,
                    s_end: b,
                };
                Path::tip(planar()?, curve, elbow_sign(elbow), q0.clone())?
            }
            PathFile::Polyline { points, elbow, q0 } => {
                let curve = TipCurve::polyline(points.clone()).map_err(PathError::Invalid)?;
                Path::tip(planar()?, curve, elbow_sign(elbow), q0.clone())?
            }
            PathFile::Spline { points, elbow, q0 } => {
                let curve = TipCurve::spline(points.clone()).map_err(PathError::Invalid)?;
                Path::tip(planar()?, curve, elbow_sign(elbow), q0.clone())?
            }
            PathFile::JointSpline { waypoints: w, unit } => {
                Path::joint(net.n(), &waypoints(net, w, *unit)?)?
            }
        };
        Ok(path)
    }

    pub fn problem(&self, net: &AnyNetwork) -> Result<Problem, MinTimeError> {
        let path = self.build_path(net)?;
        Problem::new(net.clone(), &self.gravity, path, self.bounds.clone())
    }

    /// Every design of the sweep: the parameter values and the network.
    pub fn designs(&self) -> Vec<(Vec<f64>, AnyNetwork)> {
        let mut out = vec![(Vec::new(), self.net.clone())];
        for (_, prm, values) in &self.sweep {
            let mut next = Vec::with_capacity(out.len() * values.len());
            for (vals, net) in &out {
                for &v in values {
                    let mut n2 = net.clone();
                    prm.apply_any(&mut n2, v);
                    let mut vv = vals.clone();
                    vv.push(v);
                    next.push((vv, n2));
                }
            }
            out = next;
        }
        out
    }
}

use super::PathError;
