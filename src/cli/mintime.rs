//! `taut mintime`: minimum time along a path under tendon saturation.

use anyhow::{bail, Result};
use std::process::ExitCode;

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

pub fn run(args: MintimeArgs) -> Result<ExitCode> {
    use crate::trajectory::{output, study};
    let st = study::load(&args.study)?;
    if let Some(n) = args.intervals {
        if n < 2 {
            bail!("--intervals must be at least 2, got {n}");
        }
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| super::args::default_out("mintime", &args.study));
    let rep = output::run(&st, &out, args.intervals, !args.no_plots)?;
    println!(
        "{}  (network {}, n={}, m={})",
        st.title,
        st.net.name(),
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
        match (&m.smooth, &m.outcome) {
            (Some(Ok((sm, r))), Ok((sol, _))) => println!(
                "{:12}   smooth (|ṫ| ≤ R): T = {:.6} s = {:.4} × bang-bang ({} intervals, {} convex solves, |ṫ|/R ≤ {:.6}); replay tip error ≤ {:.3e} m",
                "",
                sm.total_time,
                sm.total_time / sol.total_time,
                sm.grid.len() - 1,
                sm.iterations,
                sm.rate_ratio_max,
                r.tip_error_max
            ),
            (Some(Err(e)), _) => println!("{:12}   smooth: {e}", ""),
            _ => {}
        }
    }
    for (method, row) in &rep.rate_sweep {
        let cells: Vec<String> = row
            .iter()
            .map(|(r, t)| match t {
                Ok(t) => format!("R = {r}: {t:.6} s"),
                Err(_) => format!("R = {r}: infeasible"),
            })
            .collect();
        println!("T(R) {:12} {}", method.name(), cells.join(", "));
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
