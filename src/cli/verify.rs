//! `taut verify`: a finished result re-checked against the Clarabel LP.

use anyhow::Result;
use std::process::ExitCode;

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

/// Runs `taut verify`; the exit status is the report's.
pub fn run(a: VerifyArgs) -> Result<ExitCode> {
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
