//! Runs a [`MinTimeStudy`] and writes its files (what `taut mintime` does):
//! per method `M` (`lambda2`, `lambda-free`):
//! - `M-trajectory.csv`: `time, s, sdot, sddot, phase, q…, qdot…, tension…` per grid point;
//! - `M-mvc.csv`: `s, mvc, sdot, k_lo, k_hi` (speeds, `k` the controllable set's bounds);
//! - `M-switches.csv`: the switching points;
//! - `M-tensions.png|svg` (Fig. 7a) and `M-phase.png|svg` (Fig. 7b);
//! - with `[tension] rate`: `M-smooth.csv`, the smooth motion at its dense
//!   samples (`time, s, sdot, sddot, sdddot, tension…, tension_rate…`),
//!   drawn beside the bang-bang one in both figures;
//!
//! and `summary.json` (with `T_smooth / T_bang`); with a sweep,
//! `ranking.csv` (designs fastest first, infeasible ones last with the
//! reason); with a `tension.rate` sweep, `rate-sweep.csv` and
//! `rate-sweep.png|svg`, the price of smoothness `T(R)`.

use super::metric;
use super::plot::{self, TensionPlot};
use super::replay::{replay, replay_smooth, Replay};
use super::smooth::{self, SmoothConfig, SmoothSolution};
use super::study::MinTimeStudy;
use super::{solve, Config, Method, MinTimeError, Solution};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use taut_core::util::{float_text, push_float, push_floats, sync_files, write_unsynced};

/// RK4 steps per grid step in the verification replay. One: the RK4 error
/// (O(h⁴) on steps of about a millisecond) is far below the plan's own
/// discretisation error the replay measures (on Fig. 7 at N = 1000 the tip
/// error is 1.732e-3 m with 1, 2, 4 or 8 steps; `benches/mintime.rs` prints
/// it), and 8 steps made the replay several times the solve's cost.
pub const REPLAY_SUBSTEPS: usize = 1;

/// What one method gave.
#[derive(Debug)]
pub struct MethodReport {
    pub method: Method,
    pub outcome: Result<(Solution, Replay), MinTimeError>,
    /// The smooth motion under the rate limits and its replay, when asked for.
    pub smooth: Option<Result<(SmoothSolution, Replay), MinTimeError>>,
}

/// Why a study could not be run to the end.
#[derive(Debug, thiserror::Error)]
pub enum MinTimeRunError {
    #[error("cannot write the results: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Problem(#[from] MinTimeError),
}

#[derive(Debug)]
pub struct Report {
    pub methods: Vec<MethodReport>,
    pub files: Vec<PathBuf>,
    /// Plot failures (a file that cannot be written, …): the CSV files are still written.
    pub plot_warnings: Vec<String>,
    /// `(values, time or why not)` per design, fastest first, when the study sweeps.
    pub ranking: Vec<(Vec<f64>, Result<f64, MinTimeError>)>,
    /// `(method, [(R, T_smooth or why not)])` of a `tension.rate` sweep.
    pub rate_sweep: RateSweep,
}

/// `(method, [(R, T_smooth or why not)])` per method of a `tension.rate` sweep.
pub type RateSweep = Vec<(Method, Vec<(f64, Result<f64, MinTimeError>)>)>;

/// Writes one result file whole (renamed into place); [`run`] syncs them
/// all together at the end.
fn write(path: PathBuf, text: String, files: &mut Vec<PathBuf>) -> std::io::Result<()> {
    write_unsynced(&path, text.as_bytes())?;
    files.push(path);
    Ok(())
}

fn trajectory_csv(study: &MinTimeStudy, sol: &Solution) -> String {
    let mut s = String::from("time,s,sdot,sddot,phase");
    let coords = study.net.coordinate_names();
    for pre in ["q", "qdot"] {
        for c in &coords {
            let _ = write!(s, ",{pre}_{c}");
        }
    }
    for t in study.net.tendon_names() {
        let _ = write!(s, ",tension_{t}");
    }
    s.push('\n');
    for i in 0..sol.s.len() {
        let phase = sol.phase.get(i).map(|p| p.name()).unwrap_or("end");
        push_float(&mut s, sol.time[i]);
        push_floats(&mut s, [sol.s[i], sol.sdot[i], sol.u[i]]);
        s.push(',');
        s.push_str(phase);
        push_floats(&mut s, sol.q[i].iter().copied());
        push_floats(&mut s, sol.qdot[i].iter().copied());
        push_floats(&mut s, sol.tensions[i].iter().copied());
        s.push('\n');
    }
    s
}

fn smooth_csv(study: &MinTimeStudy, sm: &SmoothSolution) -> String {
    let mut s = String::from("time,s,sdot,sddot,sdddot");
    for pre in ["tension", "tension_rate"] {
        for t in study.net.tendon_names() {
            let _ = write!(s, ",{pre}_{t}");
        }
    }
    s.push('\n');
    for i in 0..sm.s.len() {
        push_float(&mut s, sm.time[i]);
        push_floats(
            &mut s,
            [sm.s[i], sm.sdot[i], sm.sddot[i], sm.sdddot[i]]
                .into_iter()
                .chain(sm.tensions[i].iter().copied())
                .chain(sm.rates[i].iter().copied()),
        );
        s.push('\n');
    }
    s
}

fn replay_json(rep: &Replay, substeps: usize) -> serde_json::Value {
    serde_json::json!({
        "tip_error_max": rep.tip_error_max,
        "tip_error_end": rep.tip_error_end,
        "q_error_max": rep.q_error_max,
        "path_length": rep.path_length,
        "tension_excess": rep.tension_excess,
        "substeps": substeps,
    })
}

/// The smooth solve's settings for `method` in `study`.
pub fn smooth_config(study: &MinTimeStudy, method: Method) -> SmoothConfig {
    SmoothConfig {
        method,
        intervals: study.smooth_intervals,
        start_speed: study.config.start_speed,
        end_speed: study.config.end_speed,
        ..SmoothConfig::default()
    }
}

/// RK4 steps between two dense samples in the smooth motion's replay.
pub const SMOOTH_REPLAY_SUBSTEPS: usize = 2;

fn mvc_csv(sol: &Solution) -> String {
    let mut s = String::from("s,mvc,sdot,k_lo,k_hi\n");
    for i in 0..sol.s.len() {
        let k = sol.controllable[i];
        push_float(&mut s, sol.s[i]);
        push_floats(&mut s, [sol.mvc[i], sol.sdot[i], k.lo.sqrt(), k.hi.sqrt()]);
        s.push('\n');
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
            float_text(w.s),
            float_text(w.sdot),
            float_text(w.time),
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
) -> Result<Report, MinTimeRunError> {
    std::fs::create_dir_all(out)?;
    let problem = study.problem(&study.net)?;
    let mut files = Vec::new();
    let mut plot_warnings = Vec::new();
    let mut methods = Vec::new();
    let mut summary = serde_json::Map::new();
    summary.insert("title".into(), study.title.clone().into());
    summary.insert("network".into(), study.net.name().into());
    summary.insert("tension_min".into(), serde_json::json!(study.bounds.min));
    summary.insert("tension_max".into(), serde_json::json!(study.bounds.max));
    summary.insert("gravity".into(), serde_json::json!(study.gravity));
    let base_cfg = Config {
        intervals: intervals.unwrap_or(study.config.intervals),
        ..study.config
    };
    // The methods' bang-bang solves and replays are independent: one core each.
    let mut outcomes = study
        .methods
        .par_iter()
        .map(|&method| {
            let cfg = Config { method, ..base_cfg };
            solve(&problem, &cfg).and_then(|sol| {
                let r = replay(&problem, &sol, REPLAY_SUBSTEPS)?;
                Ok((sol, r))
            })
        })
        .collect::<Vec<_>>()
        .into_iter();
    let mut ls_smooth: Option<SmoothSolution> = None;
    for &method in &study.methods {
        let outcome = outcomes.next().expect("one outcome per method");
        // λ free starts from the least-squares motion (a feasible λ-free
        // motion with μ = t_mid), so it is never slower.
        let smooth = study.rate.as_ref().map(|rate| {
            let warm = match method {
                Method::LambdaFree => ls_smooth.as_ref().map(|s| s.as_lambda_free(&problem)),
                Method::Lambda2 => None,
            };
            smooth::solve(&problem, &smooth_config(study, method), rate, warm.as_ref()).and_then(
                |sm| {
                    let r = replay_smooth(&problem, &sm, SMOOTH_REPLAY_SUBSTEPS)?;
                    Ok((sm, r))
                },
            )
        });
        if let (Method::Lambda2, Some(Ok((sm, _)))) = (method, &smooth) {
            ls_smooth = Some(sm.clone());
        }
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
                let mut entry = serde_json::json!({
                    "total_time": sol.total_time,
                    "intervals": sol.s.len() - 1,
                    "switches": sol.switches,
                    "replay": replay_json(rep, REPLAY_SUBSTEPS),
                });
                match &smooth {
                    Some(Ok((sm, srep))) => {
                        write(
                            out.join(format!("{key}-smooth.csv")),
                            smooth_csv(study, sm),
                            &mut files,
                        )?;
                        entry["smooth"] = serde_json::json!({
                            "total_time": sm.total_time,
                            "T_smooth_over_T_bang": sm.total_time / sol.total_time,
                            "rate": sm.rate,
                            "intervals": sm.grid.len() - 1,
                            "samples": sm.s.len(),
                            "iterations": sm.iterations,
                            "last_improvement": sm.last_improvement,
                            "rate_ratio_max": sm.rate_ratio_max,
                            "tension_excess": sm.tension_excess,
                            "replay": replay_json(srep, SMOOTH_REPLAY_SUBSTEPS),
                        });
                    }
                    Some(Err(e)) => {
                        entry["smooth"] = serde_json::json!({ "infeasible": e.to_string() });
                    }
                    None => {}
                }
                summary.insert(key.into(), entry);
                if plots {
                    let sm = smooth
                        .as_ref()
                        .and_then(|r| r.as_ref().ok())
                        .map(|(s, _)| s);
                    if let Err(e) = method_plots(study, sol, sm, method, out, &mut files) {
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
        methods.push(MethodReport {
            method,
            outcome,
            smooth,
        });
    }
    let rate_sweep = if study.rate_sweep.is_empty() {
        Vec::new()
    } else {
        write_rate_sweep(
            study,
            &problem,
            &methods,
            out,
            plots,
            &mut files,
            &mut plot_warnings,
        )?
    };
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
    // every file on disk before the command says it is written
    sync_files(&files)?;
    Ok(Report {
        methods,
        files,
        plot_warnings,
        ranking,
        rate_sweep,
    })
}

/// The price of smoothness: the smooth time at every rate of the sweep, per
/// method, ascending in `R`, each solve warm-started from the one before (a
/// feasible motion for the higher limit), so `T(R)` never increases.
fn write_rate_sweep(
    study: &MinTimeStudy,
    problem: &super::Problem,
    methods: &[MethodReport],
    out: &Path,
    plots: bool,
    files: &mut Vec<PathBuf>,
    plot_warnings: &mut Vec<String>,
) -> Result<RateSweep, MinTimeRunError> {
    let m = study.net.m();
    let mut all = Vec::new();
    let mut ls_chain: Vec<Option<SmoothSolution>> = vec![None; study.rate_sweep.len()];
    for &method in &study.methods {
        let cfg = smooth_config(study, method);
        let mut prev: Option<SmoothSolution> = None;
        let mut row = Vec::new();
        for (k, &r) in study.rate_sweep.iter().enumerate() {
            let ls_warm = match method {
                Method::LambdaFree => ls_chain[k].as_ref().map(|s| s.as_lambda_free(problem)),
                Method::Lambda2 => None,
            };
            // the better of the two feasible starts
            let warm = match (prev.as_ref(), ls_warm) {
                (Some(p), Some(l)) => Some(if l.total_time < p.total_time {
                    l
                } else {
                    p.clone()
                }),
                (Some(p), None) => Some(p.clone()),
                (None, l) => l,
            };
            let res = smooth::solve(problem, &cfg, &vec![r; m], warm.as_ref());
            if let Ok(sm) = &res {
                if method == Method::Lambda2 {
                    ls_chain[k] = Some(sm.clone());
                }
                prev = Some(sm.clone());
            }
            row.push((r, res.map(|s| s.total_time)));
        }
        all.push((method, row));
    }
    let mut csv = String::from("rate");
    for (method, _) in &all {
        let _ = write!(csv, ",time_smooth_{}", method.name());
    }
    for r in methods {
        let _ = write!(csv, ",time_bang_{}", r.method.name());
    }
    csv.push('\n');
    let bang: Vec<Option<f64>> = methods
        .iter()
        .map(|r| r.outcome.as_ref().ok().map(|(s, _)| s.total_time))
        .collect();
    for (k, &r) in study.rate_sweep.iter().enumerate() {
        let mut line = vec![format!("{r}")];
        for (_, row) in &all {
            line.push(match &row[k].1 {
                Ok(t) => float_text(*t),
                Err(_) => String::new(),
            });
        }
        for b in &bang {
            line.push(b.map(float_text).unwrap_or_default());
        }
        csv.push_str(&line.join(","));
        csv.push('\n');
    }
    write(out.join("rate-sweep.csv"), csv, files)?;
    if plots {
        let curves: Vec<plot::PriceCurve> = all
            .iter()
            .zip(&bang)
            .filter_map(|((method, row), b)| {
                let points: Vec<(f64, f64)> = row
                    .iter()
                    .filter_map(|(r, t)| t.as_ref().ok().map(|t| (*r, *t)))
                    .collect();
                (!points.is_empty()).then(|| plot::PriceCurve {
                    label: method.name().to_string(),
                    points,
                    bang: b.unwrap_or(f64::NAN),
                })
            })
            .collect();
        if !curves.is_empty() {
            let stem = out.join("rate-sweep");
            let title = format!("{}: price of smoothness T(R)", study.title);
            match plot::price_of_smoothness(&stem, &curves, &title) {
                Ok(()) => {
                    files.push(stem.with_extension("png"));
                    files.push(stem.with_extension("svg"));
                }
                Err(e) => plot_warnings.push(e.to_string()),
            }
        }
    }
    Ok(all)
}

/// The tension and phase-plane figures of one method's solution (their
/// files appended to `files`); the error is a warning for the report.
fn method_plots(
    study: &MinTimeStudy,
    sol: &Solution,
    smooth: Option<&SmoothSolution>,
    method: Method,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let names: Vec<String> = study
        .net
        .tendon_names()
        .into_iter()
        .map(String::from)
        .collect();
    let label = match method {
        Method::Lambda2 => "Corollary 2 (λ₂)",
        Method::LambdaFree => "Theorem 2 (λ free)",
    };
    let ta = match smooth {
        None => format!(
            "{}: tensions, {label}, T = {:.4} s",
            study.title, sol.total_time
        ),
        Some(sm) => format!(
            "{}: tensions, {label}, T = {:.4} s, smooth {:.4} s",
            study.title, sol.total_time, sm.total_time
        ),
    };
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
    plot::tensions(&stem_a, sol, smooth, &tp)
        .and_then(|_| plot::phase_plane(&stem_b, sol, smooth, &tb))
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
) -> Result<Vec<(Vec<f64>, Result<f64, MinTimeError>)>, MinTimeRunError> {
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
            Ok(t) => (float_text(*t), String::new()),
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
