//! `taut simulate`: feedback along a reference with an uncertain plant.

use anyhow::Result;
use std::process::ExitCode;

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

pub fn run(args: SimulateArgs) -> Result<ExitCode> {
    use crate::control::{output, study};
    let st = study::load(&args.study)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| super::args::default_out("simulate", &args.study));
    let rep = output::run(&st, &out, !args.no_plots)?;
    let s = &rep.simulation.summary;
    let net = &st.controller.model.net;
    println!(
        "{}  (network {}, n={}, m={})",
        st.title,
        net.name(),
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
