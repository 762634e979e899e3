//! Runs a [`SimStudy`] and writes its files (what `taut simulate` does):
//! - `simulation.csv`: per sample `time, q…, q_ref…, z…, r…, tau…,
//!   tension_cmd…, tension…, clipped, s_cmd, dt_norm, e_norm, kd_required,
//!   clip_torque`;
//! - `events.csv`: the saturation events (`start, end, duration, tendons, s_max`);
//! - `summary.json`: the [`Summary`] with the study's settings;
//! - `tracking-error`, `tensions`, `saturation`, `gain` as PNG and SVG.

use super::plot::{self, Series, TimePlot};
use super::sim::{simulate, Sample, SimError, Simulation, Summary};
use super::study::SimStudy;
use super::Robust;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use taut_core::util::{float_text as f, push_float, push_floats, write_atomic};

#[derive(Debug, thiserror::Error)]
pub enum SimRunError {
    #[error("cannot write the results: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Sim(#[from] SimError),
}

#[derive(Debug)]
pub struct Report {
    pub simulation: Simulation,
    pub files: Vec<PathBuf>,
    pub plot_warnings: Vec<String>,
}

fn write(path: PathBuf, text: String, files: &mut Vec<PathBuf>) -> std::io::Result<()> {
    write_atomic(&path, text.as_bytes())?;
    files.push(path);
    Ok(())
}

/// `simulation.csv` (module docs).
pub fn samples_csv(study: &SimStudy, sim: &Simulation) -> String {
    let net = &study.controller.model.net;
    let coords = net.coordinate_names();
    let mut s = String::from("time");
    for pre in ["q", "q_ref", "z", "r", "tau"] {
        for c in &coords {
            let _ = write!(s, ",{pre}_{c}");
        }
    }
    for pre in ["tension_cmd", "tension"] {
        for t in net.tendon_names() {
            let _ = write!(s, ",{pre}_{t}");
        }
    }
    s.push_str(",clipped,s_cmd,dt_norm,e_norm,kd_required,clip_torque\n");
    for x in &sim.samples {
        push_float(&mut s, x.time);
        for v in [&x.q, &x.q_ref, &x.z, &x.r, &x.tau, &x.t_cmd, &x.t_applied] {
            push_floats(&mut s, v.iter().copied());
        }
        let _ = write!(s, ",{}", x.clipped.iter().filter(|c| **c).count());
        push_floats(
            &mut s,
            [
                x.s_cmd,
                x.dt_norm(),
                x.e_norm,
                x.kd_required(),
                x.clip_torque,
            ],
        );
        s.push('\n');
    }
    s
}

fn events_csv(study: &SimStudy, sum: &Summary) -> String {
    let all = study.controller.model.net.tendon_names();
    let mut s = String::from("start,end,duration,tendons,s_max\n");
    for e in &sum.events {
        let names: Vec<&str> = e.tendons.iter().map(|&j| all[j]).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            f(e.start),
            f(e.end),
            f(e.duration),
            names.join(" "),
            f(e.s_max)
        );
    }
    s
}

/// Every `k`-th sample (and the last), at most about `max` of them, for plots.
fn thin<T>(v: &[T], max: usize) -> Vec<&T> {
    let k = v.len().div_ceil(max).max(1);
    let mut out: Vec<&T> = v.iter().step_by(k).collect();
    if !(v.len() - 1).is_multiple_of(k) {
        out.push(v.last().expect("non-empty"));
    }
    out
}

/// One figure of [`plots`]: its title, y-axis label and curves.
struct Figure {
    title: String,
    y_label: &'static str,
    series: Vec<Series>,
}

/// What the figures of [`plots`] share: the study, its summary, the thinned
/// samples and the time span `[t0, t1]`.
struct Frame<'a> {
    study: &'a SimStudy,
    sum: &'a Summary,
    pts: Vec<&'a Sample>,
    t0: f64,
    t1: f64,
}

fn plots(study: &SimStudy, sim: &Simulation, out: &Path) -> Result<Vec<PathBuf>, String> {
    let sum = &sim.summary;
    let fr = Frame {
        study,
        sum,
        pts: thin(&sim.samples, 3000),
        t0: 0.0,
        t1: sum.duration,
    };
    let shade: Vec<(f64, f64)> = sum.events.iter().map(|e| (e.start, e.end)).collect();
    let mut stems = Vec::new();
    let mut emit = |name: &str, fig: Figure| -> Result<(), String> {
        let p = TimePlot {
            title: &fig.title,
            y_label: fig.y_label,
            series: fig.series,
            shade: &shade,
        };
        let stem = out.join(name);
        plot::draw(&stem, &p).map_err(|e| e.to_string())?;
        stems.push(stem);
        Ok(())
    };

    emit("tracking-error", tracking_error_figure(&fr))?;
    emit("tensions", tensions_figure(&fr))?;
    emit("saturation", saturation_figure(&fr))?;
    emit("gain", gain_figure(&fr))?;
    Ok(stems
        .into_iter()
        .flat_map(|s| [s.with_extension("png"), s.with_extension("svg")])
        .collect())
}

/// `tracking-error`: z = q − q_d per coordinate.
fn tracking_error_figure(fr: &Frame) -> Figure {
    let (study, sum, pts) = (fr.study, fr.sum, &fr.pts);
    let net = &study.controller.model.net;
    let coords = net.coordinate_names();
    let title = format!(
        "{}: tracking error z = q − q_d (max {:.3e} rad, end {:.3e} rad)",
        study.title, sum.z_max, sum.z_end
    );
    Figure {
        title,
        y_label: if net.spatial().is_some() {
            "z (rad; m for a free bar's x, y, z)"
        } else {
            "z (rad)"
        },
        series: coords
            .iter()
            .enumerate()
            .map(|(i, c)| Series {
                label: format!("z {c}"),
                points: pts.iter().map(|s| (s.time, s.z[i])).collect(),
                dashed: false,
                faint: false,
                color: Some(i),
            })
            .collect(),
    }
}

/// `tensions`: applied and commanded tensions of the plotted tendons, with
/// their bounds dashed.
fn tensions_figure(fr: &Frame) -> Figure {
    let (study, sum, pts) = (fr.study, fr.sum, &fr.pts);
    let names = study.controller.model.net.tendon_names();
    let b = &study.controller.model.bounds;
    let mut series = Vec::new();
    for (c, &j) in study.plot_tendons.iter().enumerate() {
        let name = names[j];
        series.push(Series {
            label: format!("{name} applied"),
            points: pts.iter().map(|s| (s.time, s.t_applied[j])).collect(),
            dashed: false,
            faint: false,
            color: Some(c),
        });
        series.push(Series {
            label: format!("{name} commanded"),
            points: pts.iter().map(|s| (s.time, s.t_cmd[j])).collect(),
            dashed: false,
            faint: true,
            color: Some(c),
        });
    }
    let mut bound_values: Vec<f64> = study
        .plot_tendons
        .iter()
        .flat_map(|&j| [b.min[j], b.max[j]])
        .collect();
    bound_values.sort_by(f64::total_cmp);
    bound_values.dedup();
    for v in bound_values {
        series.push(Series {
            label: String::new(),
            points: vec![(fr.t0, v), (fr.t1, v)],
            dashed: true,
            faint: false,
            color: None,
        });
    }
    let title = format!(
        "{}: tensions (bounds dashed, clipping shaded; {} clips, {} events)",
        study.title,
        sum.clips,
        sum.events.len()
    );
    Figure {
        title,
        y_label: "tension (N)",
        series,
    }
}

/// `saturation`: S of the commanded tensions, in percent.
fn saturation_figure(fr: &Frame) -> Figure {
    let (study, sum, pts) = (fr.study, fr.sum, &fr.pts);
    let title = format!(
        "{}: saturation S of the commanded tensions (max {:.1} %)",
        study.title,
        100.0 * sum.s_max
    );
    Figure {
        title,
        y_label: "S (%)",
        series: vec![
            Series {
                label: "100·S(t_cmd)".into(),
                points: pts.iter().map(|s| (s.time, 100.0 * s.s_cmd)).collect(),
                dashed: false,
                faint: false,
                color: Some(0),
            },
            Series {
                label: "100 % (a tendon at a bound)".into(),
                points: vec![(fr.t0, 100.0), (fr.t1, 100.0)],
                dashed: true,
                faint: false,
                color: None,
            },
        ],
    }
}

/// `gain`: the gain condition (5), ‖d_t‖∞ against k_d (1 − ‖E‖∞).
fn gain_figure(fr: &Frame) -> Figure {
    let (study, sum, pts) = (fr.study, fr.sum, &fr.pts);
    let g = &study.controller.gains;
    let title = format!(
        "{}: gain condition (5), k_d = {} vs required {}",
        study.title,
        g.k_d,
        sum.k_required
            .map_or("∞ (ḡ ≥ 1)".to_string(), |k| format!("{k:.4}"))
    );
    Figure {
        title,
        y_label: "N·m",
        series: vec![
            Series {
                label: "‖d_t‖∞".into(),
                points: pts.iter().map(|s| (s.time, s.dt_norm())).collect(),
                dashed: false,
                faint: false,
                color: Some(1),
            },
            Series {
                label: "k_d (1 − ‖E‖∞)".into(),
                points: pts
                    .iter()
                    .map(|s| (s.time, g.k_d * (1.0 - s.e_norm)))
                    .collect(),
                dashed: false,
                faint: false,
                color: Some(0),
            },
        ],
    }
}

/// Simulates `study` and writes its files into `out`.
pub fn run(study: &SimStudy, out: &Path, draw: bool) -> Result<Report, SimRunError> {
    std::fs::create_dir_all(out)?;
    let sim = simulate(
        &study.plant,
        &study.controller,
        &study.reference,
        &study.config,
    )?;
    let mut files = Vec::new();
    write(
        out.join("simulation.csv"),
        samples_csv(study, &sim),
        &mut files,
    )?;
    write(
        out.join("events.csv"),
        events_csv(study, &sim.summary),
        &mut files,
    )?;
    let g = &study.controller.gains;
    let b = &study.controller.model.bounds;
    let summary = serde_json::json!({
        "title": study.title,
        "network": study.controller.model.net.name(),
        "reference": study.reference_label,
        "controller": {
            "lambda": g.lambda, "k_r": g.k_r, "k_d": g.k_d,
            "robust": match g.robust { Robust::Sign => "sign", Robust::Saturation { .. } => "saturation" },
            "boundary_layer": match g.robust { Robust::Sign => None, Robust::Saturation { boundary_layer } => Some(boundary_layer) },
            "tensions": g.rule.name(),
        },
        "tension_min": b.min, "tension_max": b.max,
        "integrator": study.config.integrator,
        "hold": study.config.hold,
        "result": sim.summary,
    });
    write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary).map_err(std::io::Error::other)? + "\n",
        &mut files,
    )?;
    let mut plot_warnings = Vec::new();
    if draw {
        match plots(study, &sim, out) {
            Ok(p) => files.extend(p),
            Err(e) => plot_warnings.push(e),
        }
    }
    Ok(Report {
        simulation: sim,
        files,
        plot_warnings,
    })
}
