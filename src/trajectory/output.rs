//! Runs a [`MinTimeStudy`] and writes its files (what `taut mintime` does):
//! per method `M` (`lambda2`, `lambda-free`):
//! - `M-trajectory.csv`: `time, s, sdot, sddot, phase, q…, qdot…, tension…` per grid point;
//! - `M-mvc.csv`: `s, mvc, sdot, k_lo, k_hi` (speeds, `k` the controllable set's bounds);
//! - `M-switches.csv`: the switching points;
//! - `M-tensions.png|svg` (Fig. 7a) and `M-phase.png|svg` (Fig. 7b);
//!
//! and `summary.json`; with a sweep, `ranking.csv` (designs fastest first,
//! infeasible ones last with the reason).

use super::metric;
use super::plot::{self, TensionPlot};
use super::replay::{replay, Replay};
use super::study::MinTimeStudy;
use super::{solve, Config, Method, MinTimeError, Solution};
use crate::util::write_atomic;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// RK4 steps per grid step in the verification replay.
pub const REPLAY_SUBSTEPS: usize = 8;

/// What one method gave.
#[derive(Debug)]
pub struct MethodReport {
    pub method: Method,
    pub outcome: Result<(Solution, Replay), MinTimeError>,
}

/// Why a study could not be run to the end.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot write the results: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Problem(#[from] MinTimeError),
}

#[derive(Debug)]
pub struct Report {
    pub methods: Vec<MethodReport>,
    pub files: Vec<PathBuf>,
    /// Plot failures (no font, …): the CSV files are still written.
    pub plot_warnings: Vec<String>,
    /// `(values, time or why not)` per design, fastest first, when the study sweeps.
    pub ranking: Vec<(Vec<f64>, Result<f64, MinTimeError>)>,
}

fn csv_float(v: f64) -> String {
    format!("{v:.9e}")
}

fn write(path: PathBuf, text: String, files: &mut Vec<PathBuf>) -> std::io::Result<()> {
    write_atomic(&path, text.as_bytes())?;
    files.push(path);
    Ok(())
}

fn trajectory_csv(study: &MinTimeStudy, sol: &Solution) -> String {
    let net = &study.net;
    let mut s = String::from("time,s,sdot,sddot,phase");
    for c in &net.chains {
        for b in &c.bars {
            let _ = write!(s, ",q_{}", b.name);
        }
    }
    for c in &net.chains {
        for b in &c.bars {
            let _ = write!(s, ",qdot_{}", b.name);
        }
    }
    for t in &net.tendons {
        let _ = write!(s, ",tension_{}", t.name);
    }
    s.push('\n');
    for i in 0..sol.s.len() {
        let phase = sol.phase.get(i).map(|p| p.name()).unwrap_or("end");
        let mut row = vec![
            csv_float(sol.time[i]),
            csv_float(sol.s[i]),
            csv_float(sol.sdot[i]),
            csv_float(sol.u[i]),
            phase.to_string(),
        ];
        row.extend(sol.q[i].iter().map(|v| csv_float(*v)));
        row.extend(sol.qdot[i].iter().map(|v| csv_float(*v)));
        row.extend(sol.tensions[i].iter().map(|v| csv_float(*v)));
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

fn mvc_csv(sol: &Solution) -> String {
    let mut s = String::from("s,mvc,sdot,k_lo,k_hi\n");
    for i in 0..sol.s.len() {
        let k = sol.controllable[i];
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            csv_float(sol.s[i]),
            csv_float(sol.mvc[i]),
            csv_float(sol.sdot[i]),
            csv_float(k.lo.sqrt()),
            csv_float(k.hi.sqrt())
        );
    }
    s
}

fn switches_csv(sol: &Solution) -> String {
    let mut s = String::from("index,s,sdot,time,from,to\n");
    for w in &sol.switches {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            w.index,
            csv_float(w.s),
            csv_float(w.sdot),
            csv_float(w.time),
            w.from.name(),
            w.to.name()
        );
    }
    s
}

/// Solves every method of `study` (with `intervals` overriding the file's),
/// replays each solution, writes the files into `out` and ranks the sweep.
pub fn run(
    study: &MinTimeStudy,
    out: &Path,
    intervals: Option<usize>,
    plots: bool,
) -> Result<Report, RunError> {
    std::fs::create_dir_all(out)?;
    let problem = study.problem(&study.net)?;
    let mut files = Vec::new();
    let mut plot_warnings = Vec::new();
    let mut methods = Vec::new();
    let mut summary = serde_json::Map::new();
    summary.insert("title".into(), study.title.clone().into());
    summary.insert("network".into(), study.net.name.clone().into());
    summary.insert("tension_min".into(), serde_json::json!(study.bounds.min));
    summary.insert("tension_max".into(), serde_json::json!(study.bounds.max));
    summary.insert("gravity".into(), serde_json::json!(study.gravity));
    let base_cfg = Config {
        intervals: intervals.unwrap_or(study.config.intervals),
        ..study.config
    };
    for &method in &study.methods {
        let cfg = Config { method, ..base_cfg };
        let outcome = solve(&problem, &cfg).and_then(|sol| {
            let r = replay(&problem, &sol, REPLAY_SUBSTEPS)?;
            Ok((sol, r))
        });
        let key = method.name();
        match &outcome {
            Ok((sol, rep)) => {
                write(
                    out.join(format!("{key}-trajectory.csv")),
                    trajectory_csv(study, sol),
                    &mut files,
                )?;
                write(out.join(format!("{key}-mvc.csv")), mvc_csv(sol), &mut files)?;
                write(
                    out.join(format!("{key}-switches.csv")),
                    switches_csv(sol),
                    &mut files,
                )?;
                summary.insert(
                    key.into(),
                    serde_json::json!({
                        "total_time": sol.total_time,
                        "intervals": sol.s.len() - 1,
                        "switches": sol.switches,
                        "replay": {
                            "tip_error_max": rep.tip_error_max,
                            "tip_error_end": rep.tip_error_end,
                            "q_error_max": rep.q_error_max,
                            "path_length": rep.path_length,
                            "tension_excess": rep.tension_excess,
                            "substeps": REPLAY_SUBSTEPS,
                        },
                    }),
                );
                if plots {
                    if let Err(e) = method_plots(study, sol, method, out, &mut files) {
                        plot_warnings.push(e);
                    }
                }
            }
            Err(e) => {
                summary.insert(
                    key.into(),
                    serde_json::json!({ "infeasible": e.to_string() }),
                );
            }
        }
        methods.push(MethodReport { method, outcome });
    }
    let ranking = if study.sweep.is_empty() {
        Vec::new()
    } else {
        write_sweep(study, base_cfg, out, &mut files, &mut summary)?
    };
    write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&serde_json::Value::Object(summary))
            .map_err(std::io::Error::other)?
            + "\n",
        &mut files,
    )?;
    Ok(Report {
        methods,
        files,
        plot_warnings,
        ranking,
    })
}

/// The tension and phase-plane figures of one method's solution (their
/// files appended to `files`); the error is a warning for the report.
fn method_plots(
    study: &MinTimeStudy,
    sol: &Solution,
    method: Method,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let names: Vec<String> = study.net.tendons.iter().map(|t| t.name.clone()).collect();
    let label = match method {
        Method::Lambda2 => "Corollary 2 (λ₂)",
        Method::LambdaFree => "Theorem 2 (λ free)",
    };
    let ta = format!(
        "{}: tensions, {label}, T = {:.4} s",
        study.title, sol.total_time
    );
    let tp = TensionPlot {
        title: &ta,
        names: &names,
        which: &study.plot_tendons,
        min: &study.bounds.min,
        max: &study.bounds.max,
    };
    let tb = format!("{}: phase plane, {label}", study.title);
    let stem_a = out.join(format!("{}-tensions", method.name()));
    let stem_b = out.join(format!("{}-phase", method.name()));
    plot::tensions(&stem_a, sol, &tp)
        .and_then(|_| plot::phase_plane(&stem_b, sol, &tb))
        .map_err(|e| e.to_string())?;
    for st in [stem_a, stem_b] {
        files.push(st.with_extension("png"));
        files.push(st.with_extension("svg"));
    }
    Ok(())
}

/// The sweep of `study` ranked by minimum time: `ranking.csv` and the
/// summary's counts.
#[allow(clippy::type_complexity)]
fn write_sweep(
    study: &MinTimeStudy,
    base_cfg: Config,
    out: &Path,
    files: &mut Vec<PathBuf>,
    summary: &mut serde_json::Map<String, serde_json::Value>,
) -> Result<Vec<(Vec<f64>, Result<f64, MinTimeError>)>, RunError> {
    let mut ranking = Vec::new();
    let designs = study.designs();
    let cfg = base_cfg;
    let times = metric::min_times_with(&designs, &cfg, |(_, net)| {
        net.validate()
            .map_err(|e| MinTimeError::Invalid(e.to_string()))?;
        study.problem(net)
    });
    let order = metric::rank(&times);
    let mut csv = String::from("rank");
    for (name, _, _) in &study.sweep {
        let _ = write!(csv, ",{name}");
    }
    let _ = writeln!(csv, ",time_{},infeasible", cfg.method.name());
    let mut rest: Vec<usize> = (0..designs.len()).filter(|i| times[*i].is_err()).collect();
    let mut all = order.clone();
    all.append(&mut rest);
    for (r, &i) in all.iter().enumerate() {
        let vals: Vec<String> = designs[i].0.iter().map(|v| format!("{v}")).collect();
        let (t, why) = match &times[i] {
            Ok(t) => (csv_float(*t), String::new()),
            Err(e) => (
                String::new(),
                format!("\"{}\"", e.to_string().replace('"', "'")),
            ),
        };
        let rank = if times[i].is_ok() {
            (r + 1).to_string()
        } else {
            String::new()
        };
        let _ = writeln!(csv, "{rank},{},{t},{why}", vals.join(","));
        ranking.push((designs[i].0.clone(), times[i].clone()));
    }
    write(out.join("ranking.csv"), csv, files)?;
    summary.insert("sweep_designs".into(), designs.len().into());
    summary.insert("sweep_feasible".into(), order.len().into());
    Ok(ranking)
}
