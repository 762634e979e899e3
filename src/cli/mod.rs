//! The `taut` command line (clap derive): one file per subcommand, the
//! argument parsers they share in [`args`]. Each subcommand parses its
//! arguments, calls the library and prints; errors go up as `anyhow` and
//! become exit code 2 with one message.

mod args;
mod compare;
mod draw;
mod eval;
#[cfg(feature = "server")]
mod explore;
mod import;
mod mintime;
mod plot;
mod run;
mod simulate;
mod slurm;
mod verify;

pub use args::{parse_q, parse_q_spatial, parse_tau, parse_tau_spatial};
pub use run::EXIT_OUTPUTS_FAILED;

use anyhow::{Context, Result};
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
    Eval(eval::EvalArgs),
    #[command(flatten)]
    Study(run::StudyCommand),
    /// Re-check a finished result against the Clarabel LP (f64), point by point.
    ///
    /// Besides the values: every chunk against its checksum, the manifest's
    /// axes against the study, each reduction CSV against the journal and
    /// against the field it reduces.
    ///
    /// Exit status: 0 every checked value within tolerance, 1 a value out of
    /// tolerance, an infeasible-mask disagreement or a reduction that differs,
    /// 2 an error, 3 no disagreement but some points unverified (the LP could
    /// not solve them, or a field is not checkable).
    Verify(verify::VerifyArgs),
    /// Minimum time along a path under tendon saturation (paper §5, Fig. 7).
    Mintime(mintime::MintimeArgs),
    /// Feedback along a reference with an uncertain plant (paper §6): tracking
    /// error, tension clipping, S over time and the gain condition (5).
    Simulate(simulate::SimulateArgs),
    /// Draw a figure from a result directory: heatmaps with level curves,
    /// difference/ratio maps, the §4 bounds along a line.
    Plot(plot::PlotArgs),
    /// Draw a network at a configuration; with --tau, tendons coloured by tension.
    Draw(draw::DrawArgs),
    /// Write a model of another tool as taut network TOML (CASPR's XML models).
    #[command(subcommand)]
    Import(import::ImportCommand),
    /// Compare two networks on the same grid: side-by-side S∞ maps, their
    /// difference, and a table of which sustains more torque where.
    Compare(compare::CompareArgs),
    /// Run a study as a SLURM job array: one task per shard, then a merge job
    /// (`--dependency=afterok`) into --out; `--status DIR` and `--resume DIR`
    /// follow and recover it.
    Slurm(slurm::SlurmArgs),
    /// Explore a study (or a network) in the browser: maps over two chosen
    /// axes, sliders for the others, the point under the cursor in detail.
    /// Prints a URL with a token; serves 127.0.0.1 unless --host says otherwise.
    #[cfg(feature = "server")]
    Explore(explore::ExploreArgs),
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
        Command::Plants { toml } => plants(toml),
        Command::Eval(args) => eval::run(args),
        Command::Study(cmd) => cmd.run(),
        Command::Mintime(args) => mintime::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Verify(a) => verify::run(a),
        Command::Plot(args) => args.run(),
        Command::Draw(args) => args.run(),
        Command::Import(cmd) => import::run(cmd),
        Command::Compare(args) => args.run(),
        Command::Slurm(args) => slurm::run(args),
        #[cfg(feature = "server")]
        Command::Explore(args) => explore::run(args),
    }
}

/// `taut plants`: the built-in plants, or one as network TOML.
fn plants(toml: Option<String>) -> Result<ExitCode> {
    if let Some(name) = toml {
        let net: crate::model::AnyNetwork = match crate::model::builtin::by_name(&name) {
            Some(n) => n.into(),
            None => crate::model::spatial::by_name(&name)
                .with_context(|| format!("no built-in plant `{name}`"))?
                .into(),
        };
        print!("{}", crate::model::file::any_to_toml(&net)?);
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

#[cfg(test)]
mod tests {
    #[test]
    fn clap_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
