//! A study end to end — the one pipeline `taut run` and the Python
//! module's `taut.run` both call (and the SLURM merge job, through
//! `taut run --resume` on the merged result):
//!
//! 1. the study is read (`[rank] search` overridden if asked) and every
//!    `[[plot]]` checked against the result it will have, before anything
//!    runs;
//! 2. the limits, then the backend (`taut_gpu::select`);
//! 3. a bounded `[rank]` runs its search (`taut_rank::search`), anything
//!    else `taut_core::run`;
//! 4. a complete result gets its figures and ranking (`taut_plot::render`,
//!    `taut_rank::finish`/`finish_bounded`);
//! 5. `verify = Some(N)` re-checks N random points and records the report
//!    in the manifest.
//!
//! Progress and what was written go to stderr unless `quiet`, as a run's
//! own progress does. A failure of step 4 leaves a complete, valid numeric
//! result: [`JobError::Outputs`] says so, and `taut run` exits 4.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use taut_core::output::{Manifest, ManifestError};
use taut_core::run::{LimitError, RunError, RunOptions, RunSummary};
use taut_core::study::rank::Search;
use taut_core::study::{Study, StudyError};
use taut_core::verify::{VerifyError, VerifyOptions, VerifyReport};
use taut_gpu::select::{select_backend, BackendChoice};
use taut_gpu::OpenError;
use taut_plot::PlotError;
use taut_rank::search::{Found, SearchError};
use taut_rank::RankError;

/// What a job runs and how.
#[derive(Clone, Debug)]
pub struct JobOptions {
    pub backend: BackendChoice,
    /// Overrides the study's `[rank] search`.
    pub search: Option<Search>,
    /// The result directory, shard, resume, progress, limits and threads
    /// (`threads: None` = all cores).
    pub run: RunOptions,
    /// Re-check this many random points of a complete result against the
    /// LP and record the report in its manifest.
    pub verify: Option<u64>,
}

/// What a job did.
#[derive(Clone, Debug)]
pub struct JobReport {
    /// The study the result holds: the one read, or for a bounded search
    /// the study of its top layouts.
    pub study: Study,
    pub run: RunSummary,
    /// `true` when `cancel` stopped it after a complete run and before the
    /// figures (they wait for a resume).
    pub cancelled: bool,
    /// The `verify` check's report, when one ran.
    pub verify: Option<VerifyReport>,
}

impl JobReport {
    /// The manifest of a complete result (`None` for a shard run).
    pub fn manifest(&self) -> Option<&Manifest> {
        self.run.manifest.as_ref()
    }
}

/// Why a job failed, by step.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A `[[plot]]` does not fit the result the study will have.
    #[error("study {path}: {source}")]
    PlotRequest { path: String, source: PlotError },
    #[error(transparent)]
    Limits(#[from] LimitError),
    /// `backend = gpu` and no usable adapter.
    #[error("--backend gpu: {0}")]
    Backend(#[from] OpenError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Search(#[from] SearchError),
    /// The numeric result in `dir` is complete and valid; a figure or the
    /// ranking could not be written.
    #[error("{source}")]
    Outputs { dir: PathBuf, source: OutputError },
    #[error(transparent)]
    Verify(#[from] VerifyError),
    #[error(transparent)]
    Manifest(#[from] ManifestError),
}

/// Which output of a complete result failed.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("drawing [[plot]] `{}`: {source}", file.display())]
    Plot { file: PathBuf, source: PlotError },
    #[error("{0}")]
    Rank(#[from] RankError),
}

/// Runs the study at `path` as `opts` asks; `cancel`, once set, stops the
/// run before its next chunk (`RunError::Interrupted`, resumable) or, after
/// a complete run, before its figures (`cancelled`).
// One error per job: its size costs nothing (the step errors are kept
// whole so that callers can match them).
#[allow(clippy::result_large_err)]
pub fn run_job(
    path: &Path,
    opts: &JobOptions,
    cancel: Option<&AtomicBool>,
) -> Result<JobReport, JobError> {
    let study = match opts.search {
        None => Study::load(path)?,
        Some(s) => Study::load_with_search(path, s)?,
    };
    taut_plot::check_study(&study).map_err(|source| JobError::PlotRequest {
        path: path.display().to_string(),
        source,
    })?;
    let quiet = opts.run.quiet;
    let threads = opts
        .run
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .max(1);
    let run_opts = RunOptions {
        threads: Some(threads),
        ..opts.run.clone()
    };
    taut_core::run::check_limits(&study, run_opts.max_points)?;
    let backend = select_backend(opts.backend, &study, threads, quiet)?;
    let bounded = study
        .rank
        .as_ref()
        .is_some_and(|r| r.search == Search::Bounded);
    let (study, run, found) = if bounded {
        if !quiet {
            eprintln!(
                "ranking: bounded search over {} layouts (exact top {}; `[rank] search = \"exhaustive\"` ranks every layout)",
                study.layouts.as_ref().map_or(0, |l| l.count),
                taut_rank::recheck::recheck_k(study.rank.as_ref().unwrap())
            );
        }
        let shared = study
            .layouts
            .as_ref()
            .map(|l| l.shared_tendons())
            .unwrap_or_default();
        let (window, s, f) =
            taut_rank::search::run_bounded(&study, backend.as_ref(), &run_opts, cancel)?;
        (window, s, Some((f, shared)))
    } else {
        if let Some(r) = study.rank.as_ref().filter(|r| !r.objective.is_extreme()) {
            if !quiet {
                eprintln!(
                    "ranking: exhaustive (objective {} is not an extreme over the workspace, so no subset bounds it)",
                    r.objective.name()
                );
            }
        }
        if !quiet {
            eprintln!(
                "{}: {} points, {} chunks, backend {}",
                study.title,
                study.points(),
                study.points().div_ceil(study.chunk_points),
                backend.describe()
            );
        }
        let s = taut_core::run::run_study_cancellable(&study, backend.as_ref(), &run_opts, cancel)?;
        (study, s, None)
    };
    let mut report = JobReport {
        study,
        run,
        cancelled: false,
        verify: None,
    };
    let Some(m) = &report.run.manifest else {
        return Ok(report);
    };
    if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
        report.cancelled = true;
        return Ok(report);
    }
    let ranked = found.as_ref().map(|(f, sh)| (f, sh.as_slice()));
    draw_outputs(&report.study, &run_opts.out, m, ranked, quiet).map_err(|source| {
        JobError::Outputs {
            dir: run_opts.out.clone(),
            source,
        }
    })?;
    if let Some(n) = opts.verify {
        let v = taut_core::verify::verify_dir(
            &run_opts.out,
            &VerifyOptions {
                samples: Some(n),
                seed: 1,
            },
        )?;
        Manifest::update(&run_opts.out, |m| m.verify = Some(v.clone()))?;
        report.verify = Some(v);
    }
    Ok(report)
}

/// Draws the study's `[[plot]]`s and writes its ranking from the finished
/// result in `out`; a bounded search's ranking (`found`, and the tendons
/// every layout of its space has) replaces one read from the result.
pub fn draw_outputs(
    study: &Study,
    out: &Path,
    m: &Manifest,
    found: Option<(&Found, &[String])>,
    quiet: bool,
) -> Result<(), OutputError> {
    if !study.plots.is_empty() {
        let rs = taut_plot::ResultSet::with_manifest(out, m.clone());
        for p in &study.plots {
            let mut req = p.clone();
            req.file = out.join(&p.file);
            let r = taut_plot::render(&rs, &req).map_err(|source| OutputError::Plot {
                file: p.file.clone(),
                source,
            })?;
            if !quiet {
                eprintln!("  {}", r.describe());
            }
        }
    }
    match (found, &study.rank) {
        (Some((f, shared)), _) => {
            taut_rank::finish_bounded(study, out, f, shared, quiet)?;
        }
        (None, Some(spec)) => {
            taut_rank::finish(study, spec, out, quiet)?;
        }
        (None, None) => {}
    }
    Ok(())
}
