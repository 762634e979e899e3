//! `taut run` and `taut merge`.

use super::args::parse_shard;
pub use crate::engine::select::{select_backend, BackendChoice};
use crate::run::{merge, run_study, RunOptions};
use crate::study::{Study, DEFAULT_MAX_POINTS};
use anyhow::{bail, Context, Result};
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
    pub backend: BackendChoice,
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

/// `taut run --verify N`: checks `N` random points of the finished result in
/// `out` and writes the report into its manifest.
fn verify_into_manifest(out: &std::path::Path, n: u64, quiet: bool) -> Result<ExitCode> {
    let opts = crate::verify::VerifyOptions {
        samples: Some(n),
        seed: 1,
    };
    let report = crate::verify::verify_dir(out, &opts)?;
    if !quiet || !report.passed {
        eprint!("{}", report.render());
    }
    let code = report.exit_code();
    crate::output::Manifest::update(out, |m| m.verify = Some(report))?
        .with_context(|| format!("{}: no manifest to record the check in", out.display()))?;
    Ok(ExitCode::from(code))
}

/// Exit status of `taut run` when the numeric result is complete but a
/// `[[plot]]` or the ranking could not be written.
pub const EXIT_OUTPUTS_FAILED: u8 = 4;

/// Draws the study's `[[plot]]`s and writes its ranking from the finished
/// result in `out` (also what the Python module's `taut.run` does after a
/// complete run).
pub fn draw_outputs(
    study: &Study,
    out: &std::path::Path,
    m: &crate::output::Manifest,
    quiet: bool,
) -> Result<()> {
    draw_outputs_ranked(study, out, m, None, quiet)
}

/// [`draw_outputs`], with the ranking of a bounded search (`found`, and the
/// tendons every layout of its space has) in place of one read from the
/// result.
fn draw_outputs_ranked(
    study: &Study,
    out: &std::path::Path,
    m: &crate::output::Manifest,
    found: Option<(&crate::rank::search::Found, &[String])>,
    quiet: bool,
) -> Result<()> {
    if !study.plots.is_empty() {
        let rs = crate::plot::ResultSet::with_manifest(out, m.clone());
        for p in &study.plots {
            let mut req = p.clone();
            req.file = out.join(&p.file);
            let r = crate::plot::render(&rs, &req)
                .with_context(|| format!("drawing [[plot]] `{}`", p.file.display()))?;
            if !quiet {
                eprintln!("  {}", super::plot::describe(&r));
            }
        }
    }
    match (found, &study.rank) {
        (Some((f, shared)), _) => {
            crate::rank::finish_bounded(study, out, f, shared, quiet)?;
        }
        (None, Some(spec)) => {
            crate::rank::finish(study, spec, out, quiet)?;
        }
        (None, None) => {}
    }
    Ok(())
}

impl StudyCommand {
    pub fn run(self) -> Result<ExitCode> {
        match self {
            StudyCommand::Run(a) => {
                let study = match a.search {
                    None => Study::load(&a.study)?,
                    Some(SearchChoice::Bounded) => {
                        Study::load_with_search(&a.study, crate::study::rank::Search::Bounded)?
                    }
                    Some(SearchChoice::Exhaustive) => {
                        Study::load_with_search(&a.study, crate::study::rank::Search::Exhaustive)?
                    }
                };
                crate::plot::check_study(&study)
                    .map_err(|e| anyhow::anyhow!("study {}: {e}", a.study.display()))?;
                let threads = a.threads.unwrap_or_else(rayon::current_num_threads).max(1);
                crate::run::check_limits(&study, a.max_points)?;
                let backend = select_backend(a.backend, &study, threads, a.quiet)
                    .map_err(|e| anyhow::anyhow!("--backend gpu: {e}"))?;
                let opts = RunOptions {
                    out: a.out.clone(),
                    shard: a.shard,
                    resume: a.resume,
                    quiet: a.quiet,
                    max_points: a.max_points,
                    threads: Some(threads),
                };
                let bounded = study
                    .rank
                    .as_ref()
                    .is_some_and(|r| r.search == crate::study::rank::Search::Bounded);
                let (study, s, found) = if bounded {
                    if !a.quiet {
                        eprintln!(
                            "ranking: bounded search over {} layouts (exact top {}; `[rank] search = \"exhaustive\"` ranks every layout)",
                            study.layouts.as_ref().map_or(0, |l| l.count),
                            crate::rank::recheck::recheck_k(study.rank.as_ref().unwrap())
                        );
                    }
                    let shared = study
                        .layouts
                        .as_ref()
                        .map(|l| l.shared_tendons())
                        .unwrap_or_default();
                    let (w, s, f) =
                        crate::rank::search::run_bounded(&study, backend.as_ref(), &opts)?;
                    (w, s, Some((f, shared)))
                } else {
                    if let Some(r) = study.rank.as_ref().filter(|r| !r.objective.is_extreme()) {
                        if !a.quiet {
                            eprintln!(
                                "ranking: exhaustive (objective {} is not an extreme over the workspace, so no subset bounds it)",
                                r.objective.name()
                            );
                        }
                    }
                    if !a.quiet {
                        eprintln!(
                            "{}: {} points, {} chunks, backend {}",
                            study.title,
                            study.points(),
                            study.points().div_ceil(study.chunk_points),
                            backend.describe()
                        );
                    }
                    let s = run_study(&study, backend.as_ref(), &opts)?;
                    (study, s, None)
                };
                let Some(m) = &s.manifest else {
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
                // The figures and rankings are drawn from the finished result
                // before the run reports success; if one fails, the numeric
                // result stays valid and the message says so.
                let ranked = found.as_ref().map(|(f, sh)| (f, sh.as_slice()));
                if let Err(e) = draw_outputs_ranked(&study, &a.out, m, ranked, a.quiet) {
                    eprintln!("error: {e:#}");
                    eprintln!(
                        "note: the numeric result in {} is complete and valid (`taut verify {}` checks it); \
                         only the figures or rankings above failed",
                        a.out.display(),
                        a.out.display()
                    );
                    return Ok(ExitCode::from(EXIT_OUTPUTS_FAILED));
                }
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
                if let Some(n) = a.verify {
                    return verify_into_manifest(&a.out, n, a.quiet);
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
