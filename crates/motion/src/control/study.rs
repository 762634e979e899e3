//! The `taut simulate` study file: its serde shape ([`StudyFile`], unknown
//! fields rejected) and the validated [`SimStudy`].
//!
//! ```toml
//! title = "Feedback along Fig. 7"
//! # network = "two-link-pulley"   # the model; not with a mintime reference (it has its own)
//! # gravity = [0.0, 0.0]          # m/s² ([x, y, z] for a 3-D network); default: the mintime study's, else 0
//! plot_tendons = ["t1", "t3"]     # default: all
//!
//! [tension]                       # default: the mintime study's bounds, else 0 ≤ t ≤ yield
//! min = 5.0                       # N; one number or one per tendon
//! max = 95.0
//!
//! [reference]
//! kind = "mintime"                # a `taut mintime` study (relative to this file)
//! study = "paper-fig7.toml"
//! method = "lambda2"              # which of its methods: "lambda2" or "lambda-free"
//! time_scale = 1.0                # < 1 plays the plan faster than minimum time
//! # intervals = 1000              # override the mintime study's grid
//! # kind = "joint-spline", waypoints = [[q1, q2], ...], unit = "deg", duration = 1.5
//! #   (waypoints as in `taut mintime`: coordinates, or poses of a 3-D network)
//! # kind = "sine", center = [...], amplitude = [...], unit = "deg", frequency = 1.0, duration = 2.0
//!
//! [controller]
//! lambda = 20.0                   # Λ (1/s): one number or one per coordinate
//! k_r = 2.0                       # K_r (N·m·s)
//! k_d = 0.5                       # robust gain (N·m)
//! robust = "saturation"           # "sign" or "saturation" (with boundary_layer, rad/s)
//! boundary_layer = 0.02
//! tensions = "min-max"            # λ rule: "min-max" (S∞-optimal) or "least-squares"
//!
//! [plant]                         # the true robot; default: the model
//! mass_scale = 1.1                # every bar, or one per bar (mass and inertia; a 3-D network's bars in file order)
//! length_scale = 1.0              # every bar, or one per bar (length, com; inertia ∝ a²)
//! tendon_scale = [1.05, 0.95, 1.0, 1.0]  # column j of G times this (tendon gain errors)
//! params = { "tendon.t1.radius" = 0.105 } # any model parameter, set on the plant
//! # gravity = [0.0, -9.81]        # default: the model's
//!
//! [disturbance]                   # d_w (N·m); default none
//! kind = "signal"                 # c + a sin(2π f t + phase)
//! constant = [0.1, -0.05]
//! amplitude = [0.2, 0.1]
//! frequency = 2.0                 # Hz
//! # kind = "opposing", magnitude = [...]   # −δ sgn(r): the worst case for the robust term
//!
//! [simulation]
//! integrator = "rk4"              # or "adaptive" (Dormand–Prince 5(4), rtol, atol, output_step, max_step)
//! step = 1e-4                     # s
//! hold = 0.5                      # s simulated after the reference stops
//! initial_error = [0.0, 0.0]      # q(0) − q_d(0): angles in `unit`, lengths in m
//! unit = "rad"                    # "rad" or "deg": the unit of angles (never of a free bar's x, y, z)
//! ```

use super::reference::Reference;
use super::sim::{Integrator, SimConfig};
use super::{Controller, Disturbance, Gains, Model, Plant, Robust, TensionRule};
use crate::trajectory::study::{self as mt, AngleUnit, PerTendon, TensionFile};
use crate::trajectory::{solve, Config, Method, Path, TensionBounds};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path as FsPath, PathBuf};
use taut_core::model::params::Param;
use taut_core::model::AnyNetwork;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub title: Option<String>,
    pub network: Option<String>,
    pub gravity: Option<Vec<f64>>,
    pub plot_tendons: Option<Vec<String>>,
    pub tension: Option<TensionFile>,
    pub reference: ReferenceFile,
    pub controller: ControllerFile,
    #[serde(default)]
    pub plant: PlantFile,
    pub disturbance: Option<DisturbanceFile>,
    #[serde(default)]
    pub simulation: SimulationFile,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum PerCoord {
    One(f64),
    Each(Vec<f64>),
}

#[derive(Debug, Deserialize, Clone)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ReferenceFile {
    Mintime {
        study: String,
        method: Option<Method>,
        time_scale: Option<f64>,
        intervals: Option<usize>,
    },
    JointSpline {
        waypoints: Vec<mt::Waypoint>,
        #[serde(default)]
        unit: AngleUnit,
        duration: f64,
    },
    Sine {
        center: Vec<f64>,
        amplitude: Vec<f64>,
        #[serde(default)]
        unit: AngleUnit,
        frequency: f64,
        duration: f64,
    },
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RobustChoice {
    Sign,
    Saturation,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    pub lambda: PerCoord,
    pub k_r: PerCoord,
    pub k_d: f64,
    pub robust: Option<RobustChoice>,
    pub boundary_layer: Option<f64>,
    pub tensions: Option<TensionRule>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    pub mass_scale: Option<PerCoord>,
    pub length_scale: Option<PerCoord>,
    pub tendon_scale: Option<PerTendon>,
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    pub gravity: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DisturbanceFile {
    Signal {
        constant: Option<Vec<f64>>,
        amplitude: Option<Vec<f64>>,
        frequency: Option<f64>,
        phase: Option<f64>,
    },
    Opposing {
        magnitude: PerCoord,
    },
}

#[derive(Debug, Deserialize, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorChoice {
    #[default]
    Rk4,
    Adaptive,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SimulationFile {
    #[serde(default)]
    pub integrator: IntegratorChoice,
    pub step: Option<f64>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub output_step: Option<f64>,
    pub max_step: Option<f64>,
    pub hold: Option<f64>,
    pub initial_error: Option<Vec<f64>>,
    #[serde(default)]
    pub unit: AngleUnit,
}

/// A study file that failed to load: the same error as `taut mintime`'s studies.
pub use crate::trajectory::study::MotionStudyError;

/// A validated simulation study, ready to run.
#[derive(Clone, Debug)]
pub struct SimStudy {
    pub title: String,
    pub controller: Controller,
    pub plant: Plant,
    pub reference: Reference,
    /// A short description of the reference (for the summary).
    pub reference_label: String,
    pub config: SimConfig,
    pub plot_tendons: Vec<usize>,
    pub origin: PathBuf,
}

pub fn load(path: &FsPath) -> Result<SimStudy, MotionStudyError> {
    parse(&mt::read(path)?, path)
}

/// `MotionStudyError::Invalid` for the study at `path` (what each step of
/// [`parse`] reports).
fn invalid_at(path: &str) -> impl Fn(String) -> MotionStudyError + '_ {
    move |message| MotionStudyError::Invalid {
        path: path.to_string(),
        message,
    }
}

/// One value per coordinate of `net`: `v` repeated, or `v` itself if it
/// has one per coordinate; `what` names the key.
fn per_coord(
    v: &PerCoord,
    what: &str,
    net: &AnyNetwork,
    p: &str,
) -> Result<Vec<f64>, MotionStudyError> {
    per_item(v, what, net.n(), "coordinates", net.name(), p)
}

/// One value per bar of `net` (its coordinates for a planar network).
fn per_bar(
    v: &PerCoord,
    what: &str,
    net: &AnyNetwork,
    p: &str,
) -> Result<Vec<f64>, MotionStudyError> {
    per_item(v, what, net.bar_count(), "bars", net.name(), p)
}

/// `v` repeated `count` times, or `v` itself if it lists `count` values.
fn per_item(
    v: &PerCoord,
    what: &str,
    count: usize,
    items: &str,
    network: &str,
    p: &str,
) -> Result<Vec<f64>, MotionStudyError> {
    match v {
        PerCoord::One(x) => Ok(vec![*x; count]),
        PerCoord::Each(xs) if xs.len() == count => Ok(xs.clone()),
        PerCoord::Each(xs) => Err(invalid_at(p)(format!(
            "{what} lists {} values, network `{network}` has {count} {items}",
            xs.len(),
        ))),
    }
}

/// What the reference step gives: the model network, its tension bounds and
/// gravity (before `[tension]` and `gravity` apply), the reference and its label.
type ModelAndReference = (
    AnyNetwork,
    TensionBounds,
    Option<Vec<f64>>,
    Reference,
    String,
);

pub fn parse(src: &str, origin: &FsPath) -> Result<SimStudy, MotionStudyError> {
    let p = origin.display().to_string();
    let (file, base_dir): (StudyFile, _) = mt::open(src, origin)?;
    let invalid = invalid_at(&p);

    // The model network, its bounds and gravity; the reference.
    let (net, bounds, gravity, reference, label) = model_and_reference(&file, base_dir, &p)?;
    let gravity = mt::check_gravity(file.gravity.as_deref().or(gravity.as_deref()), &net)
        .map_err(&invalid)?;
    if let Some(t) = &file.tension {
        if t.rate.is_some() || t.smooth_intervals.is_some() {
            return Err(invalid(
                "[tension]: `rate` and `smooth_intervals` are `taut mintime` keys (the feedback simulation has no tension-rate limit)".into(),
            ));
        }
    }
    let bounds = mt::tension_bounds(bounds, file.tension.as_ref(), &net).map_err(&invalid)?;

    let gains = controller_gains(&file.controller, &net, &p)?;
    let model = Model::new(net.clone(), &gravity, bounds).map_err(|e| invalid(e.to_string()))?;
    let plant = plant(&file.plant, file.disturbance.as_ref(), &net, &gravity, &p)?;
    let config = sim_config(&file.simulation, &net, &p)?;
    let plot_tendons =
        crate::trajectory::study::resolve_plot_tendons(&net, file.plot_tendons.as_deref())
            .map_err(&invalid)?;
    Ok(SimStudy {
        title: file
            .title
            .unwrap_or_else(|| format!("feedback simulation of {}", net.name())),
        controller: Controller { model, gains },
        plant,
        reference,
        reference_label: label,
        config,
        plot_tendons,
        origin: origin.to_path_buf(),
    })
}

/// The model network, its bounds and gravity, and the reference: a mintime
/// study's, or `network` with a joint spline or sine.
fn model_and_reference(
    file: &StudyFile,
    base_dir: Option<&FsPath>,
    p: &str,
) -> Result<ModelAndReference, MotionStudyError> {
    match &file.reference {
        ReferenceFile::Mintime {
            study,
            method,
            time_scale,
            intervals,
        } => {
            if file.network.is_some() {
                return Err(invalid_at(p)(
                    "`network` cannot be set with a mintime reference: the model is the mintime study's network".into(),
                ));
            }
            mintime_reference(study, *method, *time_scale, *intervals, base_dir, p)
        }
        other => network_reference(file.network.as_deref(), other, base_dir, p),
    }
}

/// `[reference] kind = "mintime"`: the mintime study `study` solved with
/// `method`, and its network, bounds and gravity.
fn mintime_reference(
    study: &str,
    method: Option<Method>,
    time_scale: Option<f64>,
    intervals: Option<usize>,
    base_dir: Option<&FsPath>,
    p: &str,
) -> Result<ModelAndReference, MotionStudyError> {
    let invalid = invalid_at(p);
    let sp = taut_core::study::prelude::relative_to(base_dir, study);
    let ms = mt::load(&sp).map_err(|e| invalid(format!("[reference]: {e}")))?;
    let method = method.unwrap_or(ms.methods[0]);
    let scale = time_scale.unwrap_or(1.0);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(invalid(format!(
            "reference.time_scale must be > 0, got {scale}"
        )));
    }
    let cfg = Config {
        method,
        intervals: intervals.unwrap_or(ms.config.intervals),
        ..ms.config
    };
    let problem = ms
        .problem(&ms.net)
        .map_err(|e| invalid(format!("[reference]: {e}")))?;
    let sol = solve(&problem, &cfg).map_err(|e| {
        invalid(format!(
            "[reference]: the mintime study `{}` has no {} trajectory: {e}",
            sp.display(),
            method.name()
        ))
    })?;
    let label = format!(
        "minimum time ({}) of `{}`, T = {:.6} s, played at time scale {scale}",
        method.name(),
        sp.display(),
        sol.total_time
    );
    let r = Reference::MinTime {
        path: problem.path,
        solution: Box::new(sol),
        time_scale: scale,
    };
    Ok((
        ms.net.clone(),
        ms.bounds.clone(),
        Some(ms.gravity),
        r,
        label,
    ))
}

/// A joint-spline or sine reference on the network `network` (required),
/// with the yield bounds and no gravity.
fn network_reference(
    network: Option<&str>,
    reference: &ReferenceFile,
    base_dir: Option<&FsPath>,
    p: &str,
) -> Result<ModelAndReference, MotionStudyError> {
    let invalid = invalid_at(p);
    let spec = network.ok_or_else(|| {
        invalid("`network` is required unless the reference is a mintime study".into())
    })?;
    let net = mt::network(spec, base_dir).map_err(&invalid)?;
    let n = net.n();
    let bounds = TensionBounds::from_yields(&net);
    let (r, label) = match reference {
        ReferenceFile::JointSpline {
            waypoints,
            unit,
            duration,
        } => {
            if !(duration.is_finite() && *duration > 0.0) {
                return Err(invalid(format!(
                    "reference.duration must be > 0, got {duration}"
                )));
            }
            let path = mt::waypoints(&net, waypoints, *unit)
                .and_then(|w| Path::joint(n, &w))
                .map_err(|e| invalid(format!("[reference]: {e}")))?;
            (
                Reference::Timed {
                    path,
                    duration: *duration,
                },
                format!(
                    "joint spline through {} waypoints, minimum-jerk timing over {duration} s",
                    waypoints.len()
                ),
            )
        }
        ReferenceFile::Sine {
            center,
            amplitude,
            unit,
            frequency,
            duration,
        } => {
            if center.len() != n || amplitude.len() != n {
                return Err(invalid(format!(
                    "reference.center and reference.amplitude need {n} values each (network `{}`)",
                    net.name()
                )));
            }
            let ok = frequency.is_finite()
                && *frequency >= 0.0
                && duration.is_finite()
                && *duration > 0.0
                && center.iter().chain(amplitude).all(|v| v.is_finite());
            if !ok {
                return Err(invalid(
                    "reference: frequency must be ≥ 0, duration > 0, center and amplitude finite"
                        .into(),
                ));
            }
            // `unit` scales angles only (not a free 3-D bar's x, y, z in m)
            let scale = |v: &[f64]| unit.coordinates(&net, v);
            (
                Reference::Sine {
                    center: scale(center),
                    amplitude: scale(amplitude),
                    frequency: *frequency,
                    duration: *duration,
                },
                format!("sine at {frequency} Hz for {duration} s"),
            )
        }
        ReferenceFile::Mintime { .. } => unreachable!("handled above"),
    };
    Ok((net, bounds, None, r, label))
}

/// `[controller]`: the gains, checked against the `n` coordinates of `net`.
fn controller_gains(
    c: &ControllerFile,
    net: &AnyNetwork,
    p: &str,
) -> Result<Gains, MotionStudyError> {
    let invalid = invalid_at(p);
    let robust = match (c.robust.unwrap_or(RobustChoice::Sign), c.boundary_layer) {
        (RobustChoice::Sign, None) => Robust::Sign,
        (RobustChoice::Sign, Some(_)) => {
            return Err(invalid(
                "controller.boundary_layer needs robust = \"saturation\"".into(),
            ))
        }
        (RobustChoice::Saturation, Some(phi)) => Robust::Saturation {
            boundary_layer: phi,
        },
        (RobustChoice::Saturation, None) => {
            return Err(invalid(
                "controller: robust = \"saturation\" needs boundary_layer (rad/s)".into(),
            ))
        }
    };
    let gains = Gains {
        lambda: per_coord(&c.lambda, "controller.lambda", net, p)?,
        k_r: per_coord(&c.k_r, "controller.k_r", net, p)?,
        k_d: c.k_d,
        robust,
        rule: c.tensions.unwrap_or(TensionRule::MinMax),
    };
    gains.validate(net.n()).map_err(invalid)?;
    Ok(gains)
}

/// `[plant]` and `[disturbance]`: the true robot, `net` perturbed, with its
/// gravity (default: the model's `gravity`), tendon gains and disturbance.
fn plant(
    pf: &PlantFile,
    disturbance: Option<&DisturbanceFile>,
    net: &AnyNetwork,
    gravity: &[f64],
    p: &str,
) -> Result<Plant, MotionStudyError> {
    let invalid = invalid_at(p);
    let mut true_net = net.clone();
    let positive = |v: &[f64], what: &str| -> Result<(), MotionStudyError> {
        match v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            Some(x) => Err(invalid(format!("plant.{what} must be > 0, got {x}"))),
            None => Ok(()),
        }
    };
    let bars = net.bar_count();
    let scales = |v: &Option<PerCoord>, what: &str| -> Result<Vec<f64>, MotionStudyError> {
        match v {
            Some(v) => {
                let s = per_bar(v, &format!("plant.{what}"), net, p)?;
                positive(&s, what)?;
                Ok(s)
            }
            None => Ok(vec![1.0; bars]),
        }
    };
    let mass = scales(&pf.mass_scale, "mass_scale")?;
    let length = scales(&pf.length_scale, "length_scale")?;
    for k in 0..bars {
        true_net.scale_bar(k, mass[k], length[k]);
    }
    for (name, v) in &pf.params {
        let prm =
            Param::resolve_any(&true_net, name).map_err(|e| invalid(format!("[plant]: {e}")))?;
        if !v.is_finite() {
            return Err(invalid(format!("plant.params.{name} must be finite")));
        }
        prm.apply_any(&mut true_net, *v);
    }
    true_net
        .validate()
        .map_err(|e| invalid(format!("[plant]: the perturbed robot is invalid: {e}")))?;
    let tendon_scale = match &pf.tendon_scale {
        Some(v) => {
            let s = mt::per_tendon(v, "plant.tendon_scale", net).map_err(&invalid)?;
            positive(&s, "tendon_scale")?;
            s
        }
        None => vec![1.0; net.m()],
    };
    let plant_gravity = pf.gravity.as_deref().unwrap_or(gravity);
    let disturbance = disturbance_of(disturbance, net, p)?;
    Plant::new(true_net, plant_gravity, tendon_scale, disturbance)
        .map_err(|e| invalid(format!("plant.{e}")))
}

/// `[disturbance]` (default none), checked against the coordinates of `net`.
fn disturbance_of(
    file: Option<&DisturbanceFile>,
    net: &AnyNetwork,
    p: &str,
) -> Result<Disturbance, MotionStudyError> {
    let n = net.n();
    let disturbance = match file {
        None => Disturbance::None,
        Some(DisturbanceFile::Signal {
            constant,
            amplitude,
            frequency,
            phase,
        }) => Disturbance::Signal {
            constant: constant.clone().unwrap_or_else(|| vec![0.0; n]),
            amplitude: amplitude.clone().unwrap_or_else(|| vec![0.0; n]),
            frequency: frequency.unwrap_or(0.0),
            phase: phase.unwrap_or(0.0),
        },
        Some(DisturbanceFile::Opposing { magnitude }) => Disturbance::Opposing {
            magnitude: per_coord(magnitude, "disturbance.magnitude", net, p)?,
        },
    };
    disturbance.validate(n).map_err(invalid_at(p))?;
    Ok(disturbance)
}

/// `[simulation]`: the integrator, hold and initial error of `net`.
fn sim_config(
    sf: &SimulationFile,
    net: &AnyNetwork,
    p: &str,
) -> Result<SimConfig, MotionStudyError> {
    let invalid = invalid_at(p);
    let n = net.n();
    let integrator = match sf.integrator {
        IntegratorChoice::Rk4 => {
            if sf.rtol.is_some()
                || sf.atol.is_some()
                || sf.output_step.is_some()
                || sf.max_step.is_some()
            {
                return Err(invalid(
                    "simulation: rtol, atol, output_step and max_step belong to integrator = \"adaptive\"".into(),
                ));
            }
            Integrator::Rk4 {
                step: sf.step.unwrap_or(1e-4),
            }
        }
        IntegratorChoice::Adaptive => {
            if sf.step.is_some() {
                return Err(invalid(
                    "simulation.step belongs to integrator = \"rk4\"; the adaptive one takes output_step and max_step".into(),
                ));
            }
            let output_step = sf.output_step.unwrap_or(1e-3);
            Integrator::Adaptive {
                rtol: sf.rtol.unwrap_or(1e-8),
                atol: sf.atol.unwrap_or(1e-10),
                output_step,
                max_step: sf.max_step.unwrap_or(output_step),
            }
        }
    };
    let initial_error = match &sf.initial_error {
        None => vec![0.0; n],
        // in `unit` for angles, m for lengths (it was every entry in `unit`)
        Some(v) if v.len() == n => sf.unit.coordinates(net, v),
        Some(v) => {
            return Err(invalid(format!(
                "simulation.initial_error lists {} values, the robot has {n} coordinates",
                v.len()
            )))
        }
    };
    let config = SimConfig {
        integrator,
        hold: sf.hold.unwrap_or(0.5),
        initial_error,
    };
    if !(config.hold.is_finite() && config.hold >= 0.0) {
        return Err(invalid(format!(
            "simulation.hold must be ≥ 0, got {}",
            config.hold
        )));
    }
    match config.integrator {
        Integrator::Rk4 { step } if !(step.is_finite() && step > 0.0) => {
            return Err(invalid(format!("simulation.step must be > 0, got {step}")))
        }
        Integrator::Adaptive {
            rtol,
            atol,
            output_step,
            max_step,
        } if ![rtol, atol, output_step, max_step]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0) =>
        {
            return Err(invalid(
                "simulation: rtol, atol, output_step and max_step must be > 0".into(),
            ))
        }
        _ => {}
    }
    Ok(config)
}
