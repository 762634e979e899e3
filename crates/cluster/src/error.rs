//! What can go wrong preparing, submitting and following a cluster run.

use std::path::PathBuf;
use taut_core::run::RunError;
use taut_core::study::StudyError;

#[derive(Debug, thiserror::Error)]
pub enum ClusterError {
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Run(#[from] RunError),
    /// `--tasks 0`.
    #[error("--tasks must be at least 1")]
    NoTasks,
    /// More tasks than chunks: some tasks would have nothing to do.
    #[error("--tasks {tasks}: the study has only {chunks} chunks (a task evaluates whole chunks); use at most {chunks} tasks")]
    TooManyTasks { tasks: u64, chunks: u64 },
    /// A path SLURM's `#SBATCH` lines cannot carry.
    #[error("{}: {why}", path.display())]
    BadPath { path: PathBuf, why: &'static str },
    /// A string a generated batch script would carry that could leave its
    /// token or comment (a newline in the study's file name, say).
    #[error("{what} `{text}`: {why}; rename it (taut writes it into the batch scripts)")]
    BadScriptText {
        what: String,
        text: String,
        why: String,
    },
    /// `--out` already holds a cluster run.
    #[error("{} already holds a cluster run ({}); follow it with `taut slurm --status {0}`, continue it with `taut slurm --resume {0}`, or choose a new --out", dir.display(), job.display())]
    AlreadyPrepared { dir: PathBuf, job: PathBuf },
    /// `--out` holds something that is not a cluster run.
    #[error("{} is not empty (it has {}); choose an empty or new --out", dir.display(), names.join(", "))]
    NotEmpty { dir: PathBuf, names: Vec<String> },
    /// `--status`/`--resume` on a directory `taut slurm` did not prepare.
    #[error("{} is not a cluster run of taut (no {}); start one with `taut slurm STUDY --out DIR --tasks N`", dir.display(), job.display())]
    NotACluster { dir: PathBuf, job: PathBuf },
    /// `job.json` that does not parse.
    #[error("{}: not a taut cluster job record: {error}", path.display())]
    BadJobFile {
        path: PathBuf,
        error: serde_json::Error,
    },
    /// A SLURM command that could not be started at all.
    #[error("could not run `{program}` ({source}); is this a SLURM login node? (`--dry-run` writes the scripts without submitting)")]
    NoScheduler {
        program: String,
        source: std::io::Error,
    },
    /// A SLURM command that failed.
    #[error("`{command}` failed ({status}): {stderr}")]
    Command {
        command: String,
        status: String,
        stderr: String,
    },
    /// `sbatch --parsable` printed no job id.
    #[error("`sbatch` printed no job id (it printed `{output}`)")]
    NoJobId { output: String },
    /// `--shard slurm` outside an array task, or in one taut cannot map to K/N.
    #[error("--shard slurm: {why}")]
    NotAnArrayTask { why: String },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl ClusterError {
    pub(super) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> ClusterError + '_ {
        move |source| ClusterError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
