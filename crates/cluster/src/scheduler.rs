//! The scheduler as taut sees it: submit a batch script, ask what became of
//! a job's tasks, cancel a job. [`Slurm`] runs `sbatch`, `squeue`, `sacct`
//! and `scancel`; tests of the bookkeeping may put another in its place.

use super::ClusterError;
use std::path::Path;
use std::process::Command;

/// One task of a job as the scheduler reports it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TaskState {
    /// The array index (`None` for a job that is not an array).
    pub index: Option<u64>,
    /// SLURM's state name: `PENDING`, `RUNNING`, `COMPLETED`, `CANCELLED`, …
    pub state: String,
}

/// Where a task stands, from its SLURM state name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Waiting to start (pending, held, requeued, suspended).
    Waiting,
    /// Running or finishing.
    Running,
    /// Ended with exit status 0.
    Succeeded,
    /// Ended otherwise: failed, cancelled, out of time or memory, node lost.
    Failed,
}

impl Phase {
    pub fn of(state: &str) -> Phase {
        // `sacct` writes "CANCELLED by 0"; `squeue` long names.
        match state.split_whitespace().next().unwrap_or("") {
            "RUNNING" | "COMPLETING" | "STAGE_OUT" | "SIGNALING" | "CONFIGURING" => Phase::Running,
            "COMPLETED" => Phase::Succeeded,
            "PENDING" | "REQUEUED" | "REQUEUE_HOLD" | "REQUEUE_FED" | "RESIZING" | "SUSPENDED"
            | "STOPPED" | "RESV_DEL_HOLD" => Phase::Waiting,
            _ => Phase::Failed,
        }
    }

    pub fn live(self) -> bool {
        matches!(self, Phase::Waiting | Phase::Running)
    }
}

pub trait Scheduler {
    /// Submits `script` with the options `args` before it; the job id.
    fn submit(&self, args: &[String], script: &Path) -> Result<String, ClusterError>;
    /// What the scheduler knows of the tasks of job `id`; `None` when it
    /// no longer knows the job (purged, and no accounting to ask).
    fn tasks(&self, id: &str) -> Result<Option<Vec<TaskState>>, ClusterError>;
    /// Cancels job `id` (all its tasks).
    fn cancel(&self, id: &str) -> Result<(), ClusterError>;
}

/// The SLURM command-line tools, found on `PATH` (with `SLURM_CONF` and
/// the rest of the environment passed through).
pub struct Slurm;

fn run(program: &str, args: &[String]) -> Result<std::process::Output, ClusterError> {
    Command::new(program)
        .args(args)
        .output()
        .map_err(|source| ClusterError::NoScheduler {
            program: program.into(),
            source,
        })
}

fn failed(program: &str, args: &[String], out: &std::process::Output) -> ClusterError {
    ClusterError::Command {
        command: format!("{program} {}", args.join(" ")),
        status: out.status.to_string(),
        stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
    }
}

impl Scheduler for Slurm {
    fn submit(&self, args: &[String], script: &Path) -> Result<String, ClusterError> {
        let mut all = vec!["--parsable".to_string()];
        all.extend(args.iter().cloned());
        all.push(script.display().to_string());
        let out = run("sbatch", &all)?;
        if !out.status.success() {
            return Err(failed("sbatch", &all, &out));
        }
        parse_job_id(&String::from_utf8_lossy(&out.stdout))
    }

    fn tasks(&self, id: &str) -> Result<Option<Vec<TaskState>>, ClusterError> {
        // `squeue -t all` knows running jobs and those ended within
        // MinJobAge (5 min by default); `sacct` the older ones, where
        // accounting is enabled.
        let args: Vec<String> = ["-h", "-r", "-t", "all", "-j", id, "-o", "%K|%T"]
            .map(String::from)
            .to_vec();
        let out = run("squeue", &args)?;
        if out.status.success() {
            let text = String::from_utf8_lossy(&out.stdout);
            let tasks = parse_squeue(&text);
            if !tasks.is_empty() {
                return Ok(Some(tasks));
            }
        }
        let args: Vec<String> = ["-n", "-P", "-X", "-j", id, "-o", "JobID,State"]
            .map(String::from)
            .to_vec();
        match run("sacct", &args) {
            Ok(out) if out.status.success() => {
                let tasks = parse_sacct(&String::from_utf8_lossy(&out.stdout), id);
                Ok((!tasks.is_empty()).then_some(tasks))
            }
            _ => Ok(None),
        }
    }

    fn cancel(&self, id: &str) -> Result<(), ClusterError> {
        let args = vec![id.to_string()];
        let out = run("scancel", &args)?;
        if !out.status.success() {
            return Err(failed("scancel", &args, &out));
        }
        Ok(())
    }
}

/// `sbatch --parsable` prints `ID` or `ID;CLUSTER`.
pub fn parse_job_id(stdout: &str) -> Result<String, ClusterError> {
    let id = stdout.trim().split(';').next().unwrap_or("").trim();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(ClusterError::NoJobId {
            output: stdout.trim().to_string(),
        });
    }
    Ok(id.to_string())
}

/// Lines `INDEX|STATE` of `squeue -r -o %K|%T` (`N/A` for a plain job).
fn parse_squeue(text: &str) -> Vec<TaskState> {
    text.lines()
        .filter_map(|l| {
            let (k, s) = l.trim().split_once('|')?;
            Some(TaskState {
                index: k.trim().parse().ok(),
                state: s.trim().to_string(),
            })
        })
        .collect()
}

/// Lines `JOBID|STATE` of `sacct -P -o JobID,State`: `12`, `12_3` or
/// `12_[3-5,7%2]` for tasks never started.
fn parse_sacct(text: &str, id: &str) -> Vec<TaskState> {
    let mut out = Vec::new();
    for l in text.lines() {
        let Some((job, state)) = l.trim().split_once('|') else {
            continue;
        };
        let state = state.trim().to_string();
        let Some(rest) = job.strip_prefix(id) else {
            continue;
        };
        match rest.strip_prefix('_') {
            None if rest.is_empty() => out.push(TaskState { index: None, state }),
            None => {}
            Some(idx) => {
                let idx = idx.trim_start_matches('[').trim_end_matches(']');
                let idx = idx.split('%').next().unwrap_or("");
                if let Some(list) = parse_index_list(idx) {
                    out.extend(list.into_iter().map(|i| TaskState {
                        index: Some(i),
                        state: state.clone(),
                    }));
                }
            }
        }
    }
    out
}

/// `1-4,7,9-10` → `[1, 2, 3, 4, 7, 9, 10]`; `None` if it is not such a list.
pub fn parse_index_list(s: &str) -> Option<Vec<u64>> {
    let mut out = Vec::new();
    for part in s.split(',') {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (a.trim().parse().ok()?, b.trim().parse().ok()?);
                if b < a || b - a > 1 << 20 {
                    return None;
                }
                out.extend(a..=b);
            }
            None => out.push(part.trim().parse().ok()?),
        }
    }
    Some(out)
}

/// `[1, 2, 3, 4, 7, 9, 10]` → `1-4,7,9-10`, as `sbatch --array` takes it.
pub fn index_list(indices: &[u64]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}-{}", indices[i], indices[j])
        } else {
            indices[i].to_string()
        });
        i = j + 1;
    }
    parts.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn job_ids_and_index_lists() {
        assert_eq!(parse_job_id("123\n").unwrap(), "123");
        assert_eq!(parse_job_id("77;cluster\n").unwrap(), "77");
        assert!(parse_job_id("Submitted batch job 5").is_err());
        assert_eq!(
            parse_index_list("1-4,7,9-10").unwrap(),
            vec![1, 2, 3, 4, 7, 9, 10]
        );
        assert_eq!(index_list(&[1, 2, 3, 4, 7, 9, 10]), "1-4,7,9-10");
        assert_eq!(index_list(&[3]), "3");
        assert!(parse_index_list("4-1").is_none());
    }

    #[test]
    fn squeue_and_sacct_lines() {
        let q = parse_squeue("3|CANCELLED\n1|COMPLETED\nN/A|PENDING\n");
        assert_eq!(
            q[0],
            TaskState {
                index: Some(3),
                state: "CANCELLED".into()
            }
        );
        assert_eq!(q[2].index, None);
        let a = parse_sacct(
            "12_1|COMPLETED\n12_[3-4%2]|CANCELLED by 0\n120_1|FAILED\n12|FAILED\n",
            "12",
        );
        let idx: Vec<_> = a.iter().map(|t| t.index).collect();
        assert_eq!(idx, vec![Some(1), Some(3), Some(4), None]);
        assert_eq!(Phase::of(&a[1].state), Phase::Failed);
        assert_eq!(Phase::of("PENDING"), Phase::Waiting);
        assert_eq!(Phase::of("COMPLETING"), Phase::Running);
        assert_eq!(Phase::of("TIMEOUT"), Phase::Failed);
    }
}
