//! `taut run` and `taut merge`.

use super::args::parse_shard;
pub use crate::engine::select::select_backend;
use crate::job::{run_job, JobError, JobOptions};
use crate::run::{merge, RunOptions};
use crate::study::rank::Search;
use crate::study::DEFAULT_MAX_POINTS;
use anyhow::{bail, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum StudyCommand {
    /// Run a study file into a result directory (fields, reductions, manifest).
    Run(RunArgs),
    /// Join the directories of sharded runs into one result.
    Merge(MergeArgs),
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The study TOML file.
    pub study: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: super::args::BackendArg,
    /// Evaluate only shard K of N (1 ≤ K ≤ N); join shards with `taut merge`.
    /// `--shard slurm`: K and N from the SLURM array task it runs in
    /// (task id − min + 1 of SLURM_ARRAY_TASK_COUNT).
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// Continue a killed or partial run in --out, keeping its finished chunks.
    #[arg(long)]
    pub resume: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Refuse grids with more points than this.
    #[arg(long, default_value_t = DEFAULT_MAX_POINTS)]
    pub max_points: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// After a complete run, re-check N random points against the Clarabel LP
    /// (as `taut verify --samples N`) and record the result in the manifest's
    /// `verify` section; exit 1 on a disagreement, 3 when points are unverified.
    /// (Exit 4: the result is complete but a `[[plot]]` or the ranking failed.)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub verify: Option<u64>,
    /// How a `[rank]` study finds its rows, overriding its `[rank] search`:
    /// `bounded` (exactly the top rows, by branch and bound) or `exhaustive`
    /// (every layout at every point, the whole ranking).
    #[arg(long, value_enum)]
    pub search: Option<SearchChoice>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SearchChoice {
    Bounded,
    Exhaustive,
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
}

/// Exit status of `taut run` when the numeric result is complete but a
/// `[[plot]]` or the ranking could not be written.
pub const EXIT_OUTPUTS_FAILED: u8 = 4;

impl StudyCommand {
    pub fn run(self) -> Result<ExitCode> {
        match self {
            StudyCommand::Run(a) => {
                let opts = JobOptions {
                    backend: a.backend.into(),
                    search: a.search.map(|s| match s {
                        SearchChoice::Bounded => Search::Bounded,
                        SearchChoice::Exhaustive => Search::Exhaustive,
                    }),
                    run: RunOptions {
                        out: a.out.clone(),
                        shard: a.shard,
                        resume: a.resume,
                        quiet: a.quiet,
                        max_points: a.max_points,
                        threads: a.threads,
                    },
                    verify: a.verify,
                };
                let job = match run_job(&a.study, &opts, None) {
                    Ok(job) => job,
                    // The figures and rankings are drawn from the finished
                    // result before the run reports success; if one fails,
                    // the numeric result stays valid and the message says so.
                    Err(JobError::Outputs { dir, source }) => {
                        eprintln!("error: {:#}", anyhow::Error::from(source));
                        eprintln!(
                            "note: the numeric result in {} is complete and valid (`taut verify {}` checks it); \
                             only the figures or rankings above failed",
                            dir.display(),
                            dir.display()
                        );
                        return Ok(ExitCode::from(EXIT_OUTPUTS_FAILED));
                    }
                    Err(e) => return Err(e.into()),
                };
                let s = &job.run;
                let Some(m) = job.manifest() else {
                    if a.verify.is_some() {
                        eprintln!("note: --verify skipped: the result is not complete yet (a shard run; verify after `taut merge`)");
                    }
                    if !a.quiet {
                        let (k, n) = a.shard.unwrap_or((1, 1));
                        eprintln!(
                            "shard {k}/{n}: {} chunks computed, {} reused in {:.3} s; join the shards with `taut merge DIR... --out OUT`",
                            s.chunks_computed, s.chunks_reused, s.eval_seconds
                        );
                    }
                    return Ok(ExitCode::SUCCESS);
                };
                if !a.quiet {
                    eprintln!(
                        "done: {} points in {:.3} s ({:.3e} points/s), files written in {:.3} s; {} chunks computed, {} reused",
                        m.points, m.eval_seconds, m.points_per_second, m.write_seconds, m.chunks_computed, m.chunks_reused
                    );
                    for f in &m.fields {
                        eprintln!(
                            "  {}  {:?} {}  ({} infeasible)",
                            a.out.join(&f.file).display(),
                            f.shape,
                            f.dtype,
                            f.infeasible
                        );
                    }
                    for r in &m.reductions {
                        eprintln!("  {}", a.out.join(&r.file).display());
                    }
                }
                if let Some(report) = &job.verify {
                    if !a.quiet || !report.passed {
                        eprint!("{}", report.render());
                    }
                    return Ok(ExitCode::from(report.exit_code()));
                }
                Ok(ExitCode::SUCCESS)
            }
            StudyCommand::Merge(a) => {
                if a.dirs.iter().any(|d| d == &a.out) {
                    bail!("--out must differ from the shard directories");
                }
                let m = merge(&a.dirs, &a.out)?;
                eprintln!("merged {} chunks into {}", m.chunks, a.out.display());
                Ok(ExitCode::SUCCESS)
            }
        }
    }
}
