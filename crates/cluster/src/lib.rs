//! A study as a SLURM job array (`taut slurm`): the array of shard tasks
//! and the merge after them written as batch scripts, submitted, followed
//! and recovered.
//!
//! Shard `K/N` of a study owns the chunks with `index mod N = K − 1`
//! (`run`); array task `K` runs `taut run --shard K/N --resume` into
//! `DIR/shards/K`, and a merge job, started by SLURM only after every task
//! succeeded (`--dependency=afterok`), joins them into `DIR` byte for byte
//! as an unsharded run writes it. What a shard holds is read from its
//! directory (journal against field files), never trusted from the
//! scheduler: a task the scheduler calls COMPLETED whose chunks are not all
//! intact is failed. `--resume` resubmits exactly the failed and missing
//! shards (their finished chunks kept) and a new merge after them and after
//! the tasks still live. The layout of `DIR` is in [`script`].

mod env;
mod error;
pub mod scheduler;
pub mod script;
mod status;

pub use env::shard_from_env;
pub use error::ClusterError;
pub use scheduler::{Scheduler, Slurm};
pub use script::{Job, Layout, SlurmOptions, Submission};
pub use status::{status, ClusterStatus, MergeState, ShardState, ShardStatus};

use std::path::{Path, PathBuf};
use taut_core::output::Plan;
use taut_core::study::Study;
use taut_core::util::write_atomic;

type Result<T, E = ClusterError> = std::result::Result<T, E>;

/// Reads `DIR/slurm/job.json`.
pub fn load_job(out: &Path) -> Result<Job> {
    let lay = Layout::new(out);
    let path = lay.job_file();
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ClusterError::NotACluster {
                dir: out.to_path_buf(),
                job: path,
            })
        }
        Err(e) => return Err(ClusterError::io(&path)(e)),
    };
    serde_json::from_str(&text).map_err(|error| ClusterError::BadJobFile { path, error })
}

fn save_job(job: &Job) -> Result<()> {
    let path = Layout::new(&job.out).job_file();
    let text = serde_json::to_string_pretty(job).expect("a job record serializes");
    write_atomic(&path, text.as_bytes()).map_err(ClusterError::io(&path))
}

fn write_script(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, text.as_bytes()).map_err(ClusterError::io(path))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .map_err(ClusterError::io(path))?;
    }
    Ok(())
}

/// (Re)writes `array.sh` and `merge.sh` from the job record.
fn write_job_scripts(job: &Job) -> Result<()> {
    let lay = Layout::new(&job.out);
    write_script(&lay.array_script(), &script::array_script(job)?)?;
    write_script(&lay.merge_script(), &script::merge_script(job)?)
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::fs::canonicalize(p).map_err(ClusterError::io(p))
}

/// Prepares a cluster run of the study at `study_path` into `out` with
/// `tasks` shards: checks the study, creates `out` (which must be new or
/// empty), writes the job record and the scripts. Nothing is submitted.
pub fn prepare(
    study_path: &Path,
    study: &Study,
    out: &Path,
    tasks: u64,
    options: SlurmOptions,
    taut: &Path,
) -> Result<Job> {
    let plan = Plan::of(study);
    if tasks == 0 {
        return Err(ClusterError::NoTasks);
    }
    if tasks > plan.chunks {
        return Err(ClusterError::TooManyTasks {
            tasks,
            chunks: plan.chunks,
        });
    }
    let lay = Layout::new(out);
    if lay.job_file().exists() {
        return Err(ClusterError::AlreadyPrepared {
            dir: out.to_path_buf(),
            job: lay.job_file(),
        });
    }
    if out.is_dir() {
        let mut names: Vec<String> = std::fs::read_dir(out)
            .map_err(ClusterError::io(out))?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        if !names.is_empty() {
            names.sort();
            names.truncate(3);
            return Err(ClusterError::NotEmpty {
                dir: out.to_path_buf(),
                names,
            });
        }
    }
    let mut job = Job {
        study: absolute(study_path)?,
        out: out.to_path_buf(),
        tasks,
        chunks: plan.chunks,
        taut: taut.to_path_buf(),
        options,
        submissions: Vec::new(),
    };
    // Refused before anything is created (the scripts' writers check again).
    script::check_job(&job)?;
    job.out = {
        std::fs::create_dir_all(out).map_err(ClusterError::io(out))?;
        absolute(out)?
    };
    script::check_directive_path(&job.out)?;
    let lay = Layout::new(&job.out);
    for d in [lay.dir(), lay.logs(), lay.shards()] {
        std::fs::create_dir_all(&d).map_err(ClusterError::io(&d))?;
    }
    write_job_scripts(&job)?;
    write_script(
        &lay.submit_script(0),
        &script::submit_script(&job, &all_shards(&job), &[])?,
    )?;
    save_job(&job)?;
    Ok(job)
}

fn all_shards(job: &Job) -> Vec<u64> {
    (1..=job.tasks).collect()
}

/// Submits the array of `shards` (none: only the merge) and the merge after
/// it and after `also_after`; records the submission in the job record.
fn submit_round(
    job: &mut Job,
    sched: &dyn Scheduler,
    shards: &[u64],
    also_after: &[String],
) -> Result<Submission> {
    let lay = Layout::new(&job.out);
    let array_job = if shards.is_empty() {
        None
    } else {
        Some(sched.submit(&script::array_args(job, shards), &lay.array_script())?)
    };
    let merge_args = script::merge_args(job, array_job.as_deref(), also_after);
    let merge_job = match sched.submit(&merge_args, &lay.merge_script()) {
        Ok(id) => id,
        Err(e) => {
            // Record the array anyway: its tasks run, and --resume finds them.
            if let Some(a) = &array_job {
                job.submissions.push(Submission {
                    array_job: Some(a.clone()),
                    shards: shards.to_vec(),
                    merge_job: None,
                    also_after: also_after.to_vec(),
                    at: now(),
                });
                save_job(job)?;
            }
            return Err(e);
        }
    };
    let sub = Submission {
        array_job,
        shards: shards.to_vec(),
        merge_job: Some(merge_job),
        also_after: also_after.to_vec(),
        at: now(),
    };
    job.submissions.push(sub.clone());
    save_job(job)?;
    Ok(sub)
}

fn now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Submits a prepared cluster run: every shard, then the merge.
pub fn submit(job: &mut Job, sched: &dyn Scheduler) -> Result<Submission> {
    let shards = all_shards(job);
    submit_round(job, sched, &shards, &[])
}

/// What `taut slurm --resume` did.
#[derive(Debug)]
pub enum Resumed {
    /// The merged result is complete; nothing was submitted.
    Complete,
    /// No shard needs resubmitting and the merge job is live: wait for it.
    StillRunning { status: ClusterStatus },
    /// Resubmitted (or, with `dry_run`, wrote the lines that would).
    Submitted {
        status: ClusterStatus,
        /// The earlier merge job cancelled (it waited on a failed shard).
        cancelled_merge: Option<String>,
        shards: Vec<u64>,
        also_after: Vec<String>,
        /// `None` with `dry_run`.
        submission: Option<Submission>,
        script: PathBuf,
    },
}

/// Resubmits the failed and missing shards of the cluster run in `out`
/// (each task resumes its shard, keeping its finished chunks) and a merge
/// after them and after the shards still running. A merge job still
/// waiting on a failed shard is cancelled first. `taut` is the binary the
/// rewritten scripts run.
pub fn resume(out: &Path, sched: &dyn Scheduler, taut: &Path, dry_run: bool) -> Result<Resumed> {
    let mut job = load_job(out)?;
    let study = Study::load(&job.study)?;
    let plan = Plan::of(&study);
    let status = status::status_of(&job, &plan, sched)?;
    if status.merge == MergeState::Merged {
        return Ok(Resumed::Complete);
    }
    let shards: Vec<u64> = status
        .shards
        .iter()
        .filter(|s| matches!(s.state, ShardState::Failed | ShardState::Missing))
        .map(|s| s.shard)
        .collect();
    let also_after: Vec<String> = status
        .shards
        .iter()
        .filter(|s| matches!(s.state, ShardState::Running | ShardState::Pending))
        .filter_map(|s| s.job.clone())
        .collect();
    let merge_live = matches!(status.merge, MergeState::Running | MergeState::Pending);
    if shards.is_empty() && merge_live {
        return Ok(Resumed::StillRunning { status });
    }
    let round = job.submissions.len().max(1);
    let lay = Layout::new(&job.out);
    let script_path = lay.submit_script(round);
    job.taut = taut.to_path_buf();
    if !dry_run {
        write_job_scripts(&job)?;
    }
    write_script(
        &script_path,
        &script::submit_script(&job, &shards, &also_after)?,
    )?;
    if dry_run {
        return Ok(Resumed::Submitted {
            status,
            cancelled_merge: None,
            shards,
            also_after,
            submission: None,
            script: script_path,
        });
    }
    // The old merge waits (afterok) on a task that failed: it would never start.
    let mut cancelled_merge = None;
    if let (Some(id), Some(word)) = (&status.merge_job, &status.merge_scheduler) {
        if scheduler::Phase::of(word) == scheduler::Phase::Waiting {
            sched.cancel(id)?;
            cancelled_merge = Some(id.clone());
        }
    }
    let sub = submit_round(&mut job, sched, &shards, &also_after)?;
    Ok(Resumed::Submitted {
        status,
        cancelled_merge,
        shards,
        also_after,
        submission: Some(sub),
        script: script_path,
    })
}
