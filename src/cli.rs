//! The `taut` command line (clap derive). Each subcommand parses its
//! arguments, calls the library and prints; errors go up as `anyhow` and
//! become exit code 2 with one message.

use crate::model::Network;
use crate::saturation::{self, Infeasible};
use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "taut",
    version,
    about = "Percent saturation of tendon-driven robots and tensegrity structures over design grids"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the built-in plants (or print one as a network TOML file).
    Plants {
        /// Print this plant as TOML, a starting point for your own network.
        #[arg(long)]
        toml: Option<String>,
    },
    /// Evaluate one configuration and torque: S∞, S₂, both tension vectors, μ.
    Eval(EvalArgs),
    #[command(flatten)]
    Study(crate::study::cli::StudyCommand),
    /// Re-check a finished result against the Clarabel LP (f64), point by point.
    ///
    /// Exit status: 0 every checked value within tolerance, 1 a value out of
    /// tolerance or an infeasible-mask disagreement, 2 an error, 3 no
    /// disagreement but some points the LP could not solve.
    Verify(VerifyArgs),
    /// Minimum time along a path under tendon saturation (paper §5, Fig. 7).
    Mintime(MintimeArgs),
    /// Feedback along a reference with an uncertain plant (paper §6): tracking
    /// error, tension clipping, S over time and the gain condition (5).
    Simulate(SimulateArgs),
    /// Draw a figure from a result directory: heatmaps with level curves,
    /// difference/ratio maps, the §4 bounds along a line.
    Plot(crate::plot::cli::PlotArgs),
    /// Draw a network at a configuration; with --tau, tendons coloured by tension.
    Draw(crate::plot::cli::DrawArgs),
    /// Compare two networks on the same grid: side-by-side S∞ maps, their
    /// difference, and a table of which sustains more torque where.
    Compare(crate::compare::CompareArgs),
}

#[derive(clap::Args, Debug)]
pub struct MintimeArgs {
    /// The study file (see `studies/paper-fig7.toml`).
    pub study: std::path::PathBuf,
    /// Output folder; default `mintime-<study name>` in the current folder.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Grid intervals N, overriding the study's `intervals`.
    #[arg(long)]
    pub intervals: Option<usize>,
    /// Write the CSV and JSON files only.
    #[arg(long)]
    pub no_plots: bool,
}

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The study file (see `studies/paper-feedback.toml`).
    pub study: std::path::PathBuf,
    /// Output folder; default `simulate-<study name>` in the current folder.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Write the CSV and JSON files only.
    #[arg(long)]
    pub no_plots: bool,
}

#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// A result directory written by `taut run` or `taut merge`.
    pub dir: std::path::PathBuf,
    /// Number of random grid points to check.
    #[arg(long, default_value_t = crate::verify::DEFAULT_SAMPLES, conflicts_with = "all")]
    pub samples: u64,
    /// Seed of the random points (the same points on every machine).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Check every grid point.
    #[arg(long)]
    pub all: bool,
    /// Print the report as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// A built-in plant name or a network TOML file.
    pub network: String,
    /// Bar angles, comma-separated (absolute angles; `60deg`, `1.05rad`, bare = rad).
    /// For a 3-D network: its coordinates (2 angles per pinned bar; x, y, z in
    /// metres and 2 angles per free bar), or `home` (its home pose), or
    /// `twist:<angle>` (the home pose with every free bar turned about the
    /// world z axis: plant2's upper stage).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Generalized forces τ, comma-separated (N·m; N for a free bar's x, y, z),
    /// or `zero`.
    #[arg(long, allow_hyphen_values = true)]
    pub tau: String,
    /// Yield force of every tendon (N); default: the network's own.
    #[arg(long)]
    pub fy: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Plants { toml } => {
            if let Some(name) = toml {
                let net: crate::model::AnyNetwork = match crate::model::builtin::by_name(&name) {
                    Some(n) => n.into(),
                    None => crate::model::spatial::by_name(&name)
                        .with_context(|| format!("no built-in plant `{name}`"))?
                        .into(),
                };
                print!(
                    "{}",
                    crate::model::file::any_to_toml(&net).map_err(anyhow::Error::msg)?
                );
            } else {
                for (name, about) in crate::model::builtin::PLANTS {
                    let net = crate::model::builtin::by_name(name).expect("listed");
                    println!("{name:24} n={} m={}  {about}", net.n(), net.m());
                }
                for (name, about) in crate::model::spatial::SPATIAL_PLANTS {
                    let net = crate::model::spatial::by_name(name).expect("listed");
                    println!("{name:24} n={} m={}  {about}", net.n(), net.m());
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Eval(args) => eval(args),
        Command::Study(cmd) => cmd.run(),
        Command::Mintime(args) => mintime(args),
        Command::Simulate(args) => simulate(args),
        Command::Verify(a) => {
            let opts = crate::verify::VerifyOptions {
                samples: (!a.all).then_some(a.samples),
                seed: a.seed,
            };
            let report = crate::verify::verify_dir(&a.dir, &opts)?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", report.render());
            }
            Ok(ExitCode::from(report.exit_code()))
        }
        Command::Plot(args) => args.run(),
        Command::Draw(args) => args.run(),
        Command::Compare(args) => args.run(),
    }
}

/// Parses `--q` for a network with `n` coordinates.
pub fn parse_q(s: &str, net: &Network) -> Result<Vec<f64>> {
    let q = crate::util::parse_list(s, crate::util::parse_angle).map_err(anyhow::Error::msg)?;
    if q.len() != net.n() {
        bail!(
            "--q has {} angles, network `{}` has {} bar angles",
            q.len(),
            net.name,
            net.n()
        );
    }
    Ok(q)
}

pub fn parse_tau(s: &str, net: &Network) -> Result<Vec<f64>> {
    parse_tau_n(s, net.n(), &net.name, false)
}

/// `--tau` for a network `name` with `n` generalized forces; `zero` (all
/// zeros) where `allow_zero`.
fn parse_tau_n(s: &str, n: usize, name: &str, allow_zero: bool) -> Result<Vec<f64>> {
    if allow_zero && s.trim() == "zero" {
        return Ok(vec![0.0; n]);
    }
    let tau = parse_numbers(s)?;
    if tau.len() != n {
        bail!(
            "--tau has {} entries, network `{name}` has {n} generalized forces{}",
            tau.len(),
            if allow_zero { " (or pass `zero`)" } else { "" }
        );
    }
    Ok(tau)
}

fn eval(args: EvalArgs) -> Result<ExitCode> {
    let mut net = match crate::model::file::resolve_any(&args.network, None)? {
        crate::model::AnyNetwork::Planar(n) => n,
        crate::model::AnyNetwork::Spatial(n) => return eval_spatial(args, n),
    };
    if let Some(fy) = args.fy {
        crate::numeric::positive("--fy", fy)?;
        net.set_uniform_yield(fy);
    }
    let q = parse_q(&args.q, &net)?;
    let tau = parse_tau(&args.tau, &net)?;
    let fy = net.yields();
    let g = net.coupling(&q).map_err(Infeasible::from);
    let outcome = g.clone().and_then(|g| saturation::evaluate(&g, &fy, &tau));
    let rows: Option<Vec<Vec<f64>>> = g.as_ref().ok().map(|g| {
        (0..g.nrows())
            .map(|i| g.row(i).iter().copied().collect())
            .collect()
    });
    if args.json {
        let v = match &outcome {
            Ok(e) => serde_json::json!({
                "network": net.name, "q": q, "tau": tau, "fy": fy,
                "G": rows, "rank": e.rank,
                "s_inf": e.s_inf, "s_ls": e.s_ls, "t_inf": e.t_inf, "t_ls": e.t_ls,
                "margin": e.margin, "feasible": e.feasible, "infeasible": null,
            }),
            Err(why) => serde_json::json!({
                "network": net.name, "q": q, "tau": tau, "fy": fy,
                "G": rows, "s_inf": null, "s_ls": null, "t_inf": null, "t_ls": null,
                "margin": null, "feasible": false, "infeasible": why.to_string(),
            }),
        };
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("network {}  (n={}, m={})", net.name, net.n(), net.m());
    if let Some(rows) = &rows {
        println!("G =");
        for r in rows {
            let cells: Vec<String> = r.iter().map(|v| format!("{v:>10.6}")).collect();
            println!("  [{}]", cells.join(" "));
        }
    }
    match outcome {
        Ok(e) => {
            println!("rank G      {}", e.rank);
            print_evaluation(&e);
        }
        Err(why) => println!("infeasible  {why}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// The saturation lines of `taut eval` (planar and 3-D).
fn print_evaluation(e: &saturation::Evaluation) {
    let fmt = |t: &[f64]| {
        t.iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("S∞          {:.6}  ({:.2} %)", e.s_inf, 100.0 * e.s_inf);
    println!("S₂          {:.6}  ({:.2} %)", e.s_ls, 100.0 * e.s_ls);
    println!("t∞ (N)      [{}]", fmt(&e.t_inf));
    println!("t₂ (N)      [{}]", fmt(&e.t_ls));
    println!("margin μ    {:.4} N", e.margin);
    println!(
        "feasible    {}",
        if e.feasible {
            "yes (S∞ < 1: every tendon can stay taut and below yield)"
        } else {
            "no (S∞ ≥ 1: some tendon slackens or yields)"
        }
    );
}

/// Parses `--q` for a 3-D network: `home` (its home pose), `twist:<angle>`
/// (the home pose with every free bar turned about the world z axis, as
/// the study binding `turn_z.BAR` does: plant2's upper stage), or its `n`
/// coordinates.
pub fn parse_q_spatial(s: &str, net: &crate::model::spatial::SpatialNetwork) -> Result<Vec<f64>> {
    let qs = s.trim();
    let home = || {
        net.home
            .clone()
            .with_context(|| format!("--q: network `{}` has no home configuration", net.name))
    };
    let q = if qs == "home" {
        home()?
    } else if let Some(a) = qs.strip_prefix("twist:") {
        let angle = crate::util::parse_angle(a).map_err(anyhow::Error::msg)?;
        let mut q = home()?;
        for b in 0..net.bars.len() {
            if net.bars[b].mount == crate::model::spatial::Mount::Free {
                net.turn_z(&mut q, b, angle);
            }
        }
        q
    } else {
        crate::util::parse_list(qs, crate::util::parse_angle).map_err(anyhow::Error::msg)?
    };
    net.check_q(&q)
        .map_err(|e| anyhow::anyhow!("--q: {e} (or pass `home`)"))?;
    Ok(q)
}

/// Parses `--tau` for a 3-D network: `zero` or its `n` generalized forces.
pub fn parse_tau_spatial(s: &str, net: &crate::model::spatial::SpatialNetwork) -> Result<Vec<f64>> {
    parse_tau_n(s, net.n(), &net.name, true)
}

/// A comma-separated list of finite numbers (a trailing `Nm` allowed).
fn parse_numbers(s: &str) -> Result<Vec<f64>> {
    crate::util::parse_list(s, |p| {
        let p = p.trim().trim_end_matches("Nm");
        let v = p
            .parse::<f64>()
            .map_err(|_| format!("`{p}` is not a number"))?;
        crate::numeric::signed("--tau entry", v).map_err(|e| e.to_string())
    })
    .map_err(anyhow::Error::msg)
}

/// `taut eval` for a 3-D network: rank and nullspace of `G`, the solver
/// used, `S∞`, `S₂` and both tension vectors.
fn eval_spatial(
    args: EvalArgs,
    mut net: crate::model::spatial::SpatialNetwork,
) -> Result<ExitCode> {
    if let Some(fy) = args.fy {
        crate::numeric::positive("--fy", fy)?;
        net.set_uniform_yield(fy);
    }
    let n = net.n();
    let q = parse_q_spatial(&args.q, &net)?;
    let tau = parse_tau_spatial(&args.tau, &net)?;
    let fy = net.yields();
    let g = net.coupling(&q).map_err(Infeasible::from);
    let dec = g.as_ref().ok().map(saturation::Decomposition::new);
    let method = dec
        .as_ref()
        .map(|d| saturation::choose_method(net.m(), d.rank));
    let outcome = g.clone().and_then(|g| saturation::evaluate(&g, &fy, &tau));
    let method_name = |m: saturation::Method| match m {
        saturation::Method::Facets => "facets",
        saturation::Method::Chebyshev => "chebyshev",
    };
    if args.json {
        let rows: Option<Vec<Vec<f64>>> = g.as_ref().ok().map(|g| {
            (0..g.nrows())
                .map(|i| g.row(i).iter().copied().collect())
                .collect()
        });
        let mut v = serde_json::json!({
            "network": net.name, "q": q, "tau": tau, "fy": fy, "G": rows,
            "rank": dec.as_ref().map(|d| d.rank),
            "nullspace_dim": dec.as_ref().map(|d| d.null.ncols()),
            "solver": method.map(method_name),
        });
        let extra = match &outcome {
            Ok(e) => serde_json::json!({
                "s_inf": e.s_inf, "s_ls": e.s_ls, "t_inf": e.t_inf, "t_ls": e.t_ls,
                "margin": e.margin, "feasible": e.feasible, "infeasible": null,
            }),
            Err(why) => serde_json::json!({
                "s_inf": null, "s_ls": null, "t_inf": null, "t_ls": null,
                "margin": null, "feasible": false, "infeasible": why.to_string(),
            }),
        };
        if let (Some(o), Some(x)) = (v.as_object_mut(), extra.as_object()) {
            o.extend(x.clone());
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "network {}  (3-D, n={n}, m={}, {} bars)",
        net.name,
        net.m(),
        net.bars.len()
    );
    if let (Some(d), Some(m)) = (&dec, method) {
        println!("rank G      {}", d.rank);
        println!("null(G)     dimension k = {}", d.null.ncols());
        println!("S∞ solver   {}", method_name(m));
    }
    match outcome {
        Ok(e) => {
            print_evaluation(&e);
        }
        Err(why) => println!("infeasible  {why}"),
    }
    Ok(ExitCode::SUCCESS)
}

fn mintime(args: MintimeArgs) -> Result<ExitCode> {
    use crate::trajectory::{output, study};
    let st = study::load(&args.study)?;
    if let Some(n) = args.intervals {
        if n < 2 {
            bail!("--intervals must be at least 2, got {n}");
        }
    }
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .study
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        std::path::PathBuf::from(format!("mintime-{stem}"))
    });
    let rep = output::run(&st, &out, args.intervals, !args.no_plots)?;
    println!(
        "{}  (network {}, n={}, m={})",
        st.title,
        st.net.name,
        st.net.n(),
        st.net.m()
    );
    let mut any_ok = false;
    for m in &rep.methods {
        match &m.outcome {
            Ok((sol, r)) => {
                any_ok = true;
                println!(
                    "{:12} T = {:.6} s  ({} intervals, {} switching points)",
                    m.method.name(),
                    sol.total_time,
                    sol.s.len() - 1,
                    sol.switches.len()
                );
                for w in &sol.switches {
                    println!(
                        "{:12}   switch at s = {:.4}, t = {:.4} s, ṡ = {:.4}: {} → {}",
                        "",
                        w.s,
                        w.time,
                        w.sdot,
                        w.from.name(),
                        w.to.name()
                    );
                }
                println!(
                    "{:12}   replay (RK4, open loop): tip error ≤ {:.3e} m over a {:.4} m path; tensions outside bounds by ≤ {:.3e} N",
                    "", r.tip_error_max, r.path_length, r.tension_excess
                );
            }
            Err(e) => println!("{:12} {e}", m.method.name()),
        }
    }
    if !rep.ranking.is_empty() {
        let ok = rep.ranking.iter().filter(|(_, t)| t.is_ok()).count();
        println!(
            "sweep: {} designs, {ok} feasible; fastest first in ranking.csv",
            rep.ranking.len()
        );
        for (vals, t) in rep.ranking.iter().take(3) {
            if let Ok(t) = t {
                println!("  {vals:?}  T = {t:.6} s");
            }
        }
    }
    for w in &rep.plot_warnings {
        eprintln!("warning: plots not written: {w}");
    }
    println!("wrote {} files to {}", rep.files.len(), out.display());
    // An infeasible path is an answer, not a failure of the command: exit 1 so scripts can tell.
    Ok(if any_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn simulate(args: SimulateArgs) -> Result<ExitCode> {
    use crate::control::{output, study};
    let st = study::load(&args.study)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .study
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        std::path::PathBuf::from(format!("simulate-{stem}"))
    });
    let rep = output::run(&st, &out, !args.no_plots)?;
    let s = &rep.simulation.summary;
    let net = &st.controller.model.net;
    println!(
        "{}  (network {}, n={}, m={})",
        st.title,
        net.name,
        net.n(),
        net.m()
    );
    println!("reference   {}", st.reference_label);
    println!(
        "simulated   {:.6} s, {} samples, {} steps ({} rejected), {} law evaluations",
        s.duration, s.samples, s.steps, s.rejected_steps, s.rhs_evaluations
    );
    println!(
        "tracking    max ‖z‖∞ = {:.4e} rad, end ‖z‖∞ = {:.4e} rad, RMS ‖z‖₂ = {:.4e} rad, end ‖r‖∞ = {:.4e} rad/s",
        s.z_max, s.z_end, s.z_rms, s.r_end
    );
    println!(
        "saturation  max S = {:.2} %, {} clips in {} samples, {} events, {:.6} s clipped, max clipped torque {:.4e} N·m",
        100.0 * s.s_max,
        s.clips,
        s.clipped_samples,
        s.events.len(),
        s.saturated_time,
        s.clip_torque_max
    );
    match s.k_required {
        Some(k) => {
            println!(
            "gain (5)    ḡ = {:.4e}, max ‖d_t‖∞ = {:.4e} N·m, required k_d ≥ {:.4e}, k_d = {}: {}",
            s.g_bar,
            s.dt_max,
            k,
            s.k_d,
            if s.condition_holds { "holds" } else { "does NOT hold" }
        )
        }
        None => println!(
            "gain (5)    ḡ = {:.4e} ≥ 1: no robust gain satisfies (5) for this Ĝ⁺ error",
            s.g_bar
        ),
    }
    if s.clipped_samples > 0 {
        println!("            (the Lyapunov argument of (5) assumes no clipping; {} samples were clipped)", s.clipped_samples);
    }
    if s.out_of_range_samples > 0 {
        println!(
            "warning: at {} samples τ_c was outside range(Ĝ)",
            s.out_of_range_samples
        );
    }
    for w in &rep.plot_warnings {
        eprintln!("warning: plots skipped: {w}");
    }
    println!("wrote {} files to {}", rep.files.len(), out.display());
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    #[test]
    fn clap_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
