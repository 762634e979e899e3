//! Where a cluster run stands: per shard from its directory (the journal
//! against the field files) and from the scheduler; the merge likewise.

use super::scheduler::{Phase, Scheduler, TaskState};
use super::script::{Job, Layout};
use super::{load_job, ClusterError};
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use taut_core::output::Plan;
use taut_core::study::Study;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShardState {
    /// Every chunk the shard owns is finished and intact in its directory.
    Done,
    /// Its task runs now.
    Running,
    /// Its task waits to start.
    Pending,
    /// Its task ended (failed, cancelled, out of time, node lost) or is gone
    /// with the shard incomplete.
    Failed,
    /// Never started: no task of it is known and its directory holds nothing.
    Missing,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MergeState {
    /// The result in `DIR` is complete.
    Merged,
    Running,
    /// Waiting for the shards (or for a node).
    Pending,
    /// The merge job ended without a complete result, or waits for shards
    /// that failed (it can never start).
    Failed,
    /// No merge job was submitted (a `--dry-run`), or the scheduler forgot it.
    Missing,
}

#[derive(Clone, Debug, Serialize)]
pub struct ShardStatus {
    pub shard: u64,
    pub state: ShardState,
    pub chunks_done: u64,
    pub chunks: u64,
    /// The task that last ran it, `ARRAYJOB_K`.
    pub job: Option<String>,
    /// The scheduler's word for that task (`CANCELLED`, `TIMEOUT`, …).
    pub scheduler: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ClusterStatus {
    pub out: PathBuf,
    pub study: PathBuf,
    pub tasks: u64,
    pub chunks: u64,
    pub shards: Vec<ShardStatus>,
    pub merge: MergeState,
    pub merge_job: Option<String>,
    pub merge_scheduler: Option<String>,
}

impl ClusterStatus {
    pub fn count(&self, s: ShardState) -> usize {
        self.shards.iter().filter(|x| x.state == s).count()
    }

    /// One line per shard, then the merge.
    pub fn render(&self) -> String {
        let mut s = format!(
            "{}: {} shards of {} chunks ({})\n",
            self.out.display(),
            self.tasks,
            self.chunks,
            self.study.display()
        );
        for x in &self.shards {
            let word = serde_json::to_value(x.state).unwrap_or_default();
            let mut line = format!(
                "  shard {:>4}/{}  {:<8} {}/{} chunks",
                x.shard,
                self.tasks,
                word.as_str().unwrap_or(""),
                x.chunks_done,
                x.chunks
            );
            if let Some(j) = &x.job {
                line.push_str(&format!("  task {j}"));
            }
            if let Some(w) = &x.scheduler {
                line.push_str(&format!(" ({w})"));
            }
            s.push_str(&line);
            s.push('\n');
        }
        let word = serde_json::to_value(self.merge).unwrap_or_default();
        s.push_str(&format!("  merge        {}", word.as_str().unwrap_or("")));
        if let Some(j) = &self.merge_job {
            s.push_str(&format!("  job {j}"));
        }
        if let Some(w) = &self.merge_scheduler {
            s.push_str(&format!(" ({w})"));
        }
        s.push('\n');
        let (done, failed, missing) = (
            self.count(ShardState::Done),
            self.count(ShardState::Failed),
            self.count(ShardState::Missing),
        );
        s.push_str(&format!(
            "{done} of {} shards done, {} running, {} pending, {failed} failed, {missing} missing\n",
            self.tasks,
            self.count(ShardState::Running),
            self.count(ShardState::Pending),
        ));
        if self.merge != MergeState::Merged && failed + missing > 0 {
            s.push_str(&format!(
                "resubmit the failed and missing shards and the merge: taut slurm --resume {}\n",
                self.out.display()
            ));
        }
        s
    }
}

/// The scheduler's tasks of each job, asked once per job.
struct Jobs<'a> {
    sched: &'a dyn Scheduler,
    known: HashMap<String, Option<Vec<TaskState>>>,
}

impl Jobs<'_> {
    fn task(&mut self, id: &str, index: Option<u64>) -> Result<Option<String>, ClusterError> {
        if !self.known.contains_key(id) {
            let t = self.sched.tasks(id)?;
            self.known.insert(id.to_string(), t);
        }
        Ok(self.known[id].as_ref().and_then(|ts| {
            ts.iter()
                .find(|t| t.index == index || index.is_none())
                .map(|t| t.state.clone())
        }))
    }
}

/// Where the cluster run in `out` stands.
pub fn status(out: &Path, sched: &dyn Scheduler) -> Result<ClusterStatus, ClusterError> {
    let job = load_job(out)?;
    let study = Study::load(&job.study)?;
    let plan = Plan::of(&study);
    status_of(&job, &plan, sched)
}

pub(super) fn status_of(
    job: &Job,
    plan: &Plan,
    sched: &dyn Scheduler,
) -> Result<ClusterStatus, ClusterError> {
    let lay = Layout::new(&job.out);
    let mut jobs = Jobs {
        sched,
        known: HashMap::new(),
    };
    let mut shards = Vec::new();
    for k in 1..=job.tasks {
        let progress = taut_core::run::shard_progress(&lay.shard(k), plan, k, job.tasks)?;
        let owned = taut_core::run::shard_chunks(plan.chunks, k, job.tasks);
        let done = progress.map_or(0, |p| p.done);
        let array = job
            .submissions
            .iter()
            .rev()
            .find(|s| s.shards.contains(&k))
            .and_then(|s| s.array_job.clone());
        let word = match &array {
            Some(id) => jobs.task(id, Some(k))?,
            None => None,
        };
        let state = if progress.is_some_and(|p| p.complete()) {
            ShardState::Done
        } else {
            match word.as_deref().map(Phase::of) {
                Some(Phase::Running) => ShardState::Running,
                Some(Phase::Waiting) => ShardState::Pending,
                // Ended (even "COMPLETED": the shard is not) or unknown to the
                // scheduler: failed if it started, missing if it never did.
                Some(_) => ShardState::Failed,
                None if progress.is_some() => ShardState::Failed,
                None => ShardState::Missing,
            }
        };
        shards.push(ShardStatus {
            shard: k,
            state,
            chunks_done: done,
            chunks: owned,
            job: array.map(|a| format!("{a}_{k}")),
            scheduler: word,
        });
    }
    let merge_job = job.submissions.last().and_then(|s| s.merge_job.clone());
    let merge_word = match &merge_job {
        Some(id) => jobs.task(id, None)?,
        None => None,
    };
    let merged = job.out.join(taut_core::output::Manifest::FILE).is_file()
        && taut_core::run::check_complete(&job.out).is_ok();
    let any_failed = shards.iter().any(|s| s.state == ShardState::Failed);
    let merge = if merged {
        MergeState::Merged
    } else {
        match merge_word.as_deref().map(Phase::of) {
            // A merge that waits on a failed shard never starts (afterok).
            Some(Phase::Waiting) if any_failed => MergeState::Failed,
            Some(Phase::Waiting) => MergeState::Pending,
            Some(Phase::Running) => MergeState::Running,
            Some(_) => MergeState::Failed,
            None => MergeState::Missing,
        }
    };
    Ok(ClusterStatus {
        out: job.out.clone(),
        study: job.study.clone(),
        tasks: job.tasks,
        chunks: plan.chunks,
        shards,
        merge,
        merge_job,
        merge_scheduler: merge_word,
    })
}
