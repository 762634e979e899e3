//! What can go wrong running, resuming, merging or checking a result
//! directory, as values a caller can match on. Each Display is the whole
//! message (what the command line prints, with the cause after a colon and
//! what to do about it); none of these variants repeats its cause as a
//! [`std::error::Error::source`], except the transparent ones that forward
//! another error unchanged.

use crate::engine::BackendError;
use crate::output::fields::FileError;
use crate::output::{JournalError, PlanError};
use std::path::PathBuf;

/// A study too large for the limits a run accepts ([`super::check_limits`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("the grid has {points} points, more than --max-points {max}; use fewer steps or raise --max-points")]
    TooManyPoints { points: u64, max: u64 },
    /// Dense fields over 16 GiB each.
    #[error("each dense field would take {gib:.1} GiB; set `fields = []` and use [[reduce]] for sweeps this large")]
    FieldTooLarge { gib: f64 },
    #[error(
        "reduction of `{metric}` keeps {cells} cells (more than {max}); reduce over more axes"
    )]
    TooManyCells {
        metric: String,
        cells: u64,
        max: u64,
    },
}

/// What a file operation of a run was doing, for [`RunError::Io`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IoOp {
    /// `reading PATH: …`
    Read,
    /// `writing PATH: …`
    Write,
    /// `opening PATH: …`
    Open,
    /// `appending to PATH: …`
    Append,
    /// `syncing PATH: …`
    Sync,
    /// `cannot create PATH: …`
    Create,
    /// `cannot create output directory PATH: …`
    CreateOutDir,
    /// `output directory PATH is not writable: …`
    NotWritable,
    /// `cannot lock PATH: …`
    Lock,
    /// `PATH: …`
    Access,
}

fn io_message(op: IoOp, path: &std::path::Path, error: &std::io::Error) -> String {
    let p = path.display();
    match op {
        IoOp::Read => format!("reading {p}: {error}"),
        IoOp::Write => format!("writing {p}: {error}"),
        IoOp::Open => format!("opening {p}: {error}"),
        IoOp::Append => format!("appending to {p}: {error}"),
        IoOp::Sync => format!("syncing {p}: {error}"),
        IoOp::Create => format!("cannot create {p}: {error}"),
        IoOp::CreateOutDir => format!("cannot create output directory {p}: {error}"),
        IoOp::NotWritable => format!("output directory {p} is not writable: {error}"),
        IoOp::Lock => format!("cannot lock {p}: {error}"),
        IoOp::Access => format!("{p}: {error}"),
    }
}

fn first_names(names: &[String]) -> String {
    let shown: Vec<String> = names.iter().take(3).map(|n| format!("`{n}`")).collect();
    format!(
        "{}{}",
        shown.join(", "),
        if names.len() > 3 { ", …" } else { "" }
    )
}

fn chunk_list(chunks: &[u64]) -> String {
    let show: Vec<String> = chunks.iter().take(10).map(|c| c.to_string()).collect();
    show.join(", ")
}

/// Why a chunk's journal record cannot be folded ([`super::Fold::add`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FoldProblem {
    /// `folded twice or outside the plan`
    TwiceOrOutside,
    /// `its record does not match the plan (fields or reductions)`
    RecordMismatch,
    /// `reduction cell out of range`
    CellOutOfRange,
}

impl std::fmt::Display for FoldProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FoldProblem::TwiceOrOutside => "folded twice or outside the plan",
            FoldProblem::RecordMismatch => {
                "its record does not match the plan (fields or reductions)"
            }
            FoldProblem::CellOutOfRange => "reduction cell out of range",
        })
    }
}

/// A run, resume, merge or completeness check that could not be done.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The study is larger than a run accepts.
    #[error(transparent)]
    Limits(#[from] LimitError),
    /// A study whose layouts a bounded search streams (more than
    /// `study::layouts::STREAM_ABOVE`): only the search evaluates it.
    #[error("the study has {count} layouts, streamed by the bounded search (`[rank] search = \"bounded\"`): only `taut run` ranks it (it runs the study of the top layouts), nothing evaluates every layout")]
    Streamed { count: u64 },
    /// `--shard K/N` with K outside `1..=N`.
    #[error("--shard {k}/{n}: K must be in 1..=N")]
    BadShard { k: u64, n: u64 },
    /// Another taut process holds the directory's lock.
    #[error("{} is in use by process {pid} (another taut run, --resume or merge); wait for it or choose another --out", dir.display())]
    InUse { dir: PathBuf, pid: String },
    /// `dir` holds the result of a study other than this one.
    #[error("{} holds a result of another study ({why}); choose a new --out", dir.display())]
    OtherStudy { dir: PathBuf, why: String },
    /// `dir` holds files but no taut result (the first few are named).
    #[error("{} is not empty and holds no taut result (it has {}); choose an empty or new --out", dir.display(), first_names(files))]
    NotEmpty { dir: PathBuf, files: Vec<String> },
    /// `dir` holds a run of this very study and `--resume` was not given.
    #[error("{} already holds a run of this study; pass --resume to continue it, or choose a new --out", dir.display())]
    AlreadyRun { dir: PathBuf },
    /// `dir` has no `plan.json`.
    #[error("{} is not a taut result (no plan.json)", dir.display())]
    NotATautResult { dir: PathBuf },
    /// `plan.json` is not JSON of a plan.
    #[error("{} is not a taut plan: {error}", path.display())]
    NotAPlan {
        path: PathBuf,
        error: serde_json::Error,
    },
    /// `plan.json` is a plan, but not consistent in itself.
    #[error("{} is damaged or was edited: {why}", path.display())]
    PlanDamaged { path: PathBuf, why: PlanError },
    /// The journal is of another study or not a journal at all.
    #[error("{}: {why}", path.display())]
    Journal { path: PathBuf, why: JournalError },
    /// `taut verify`: chunks whose bytes fail their journal checksums.
    #[error("{}: {count} chunks fail their checksums (chunk {first}: {why}); rerun with `taut run --resume` to recompute them", dir.display())]
    Damaged {
        dir: PathBuf,
        count: usize,
        first: u64,
        why: String,
    },
    /// `taut verify`: chunks the journal does not record.
    #[error("{}: {missing} of {total} chunks are not in the journal (chunk {first} is the first); rerun with `taut run --resume`", dir.display())]
    MissingChunks {
        dir: PathBuf,
        missing: u64,
        total: u64,
        first: u64,
    },
    /// `taut merge` without directories.
    #[error("taut merge needs at least one directory")]
    NoDirectories,
    /// `taut merge`: a directory of another study than the first.
    #[error("{} holds another study than {} ({why})", dir.display(), first.display())]
    MergeOtherStudy {
        dir: PathBuf,
        first: PathBuf,
        why: String,
    },
    /// `taut merge`: chunks no shard directory holds (up to 10 are named).
    #[error("{} of {total} chunks are missing (e.g. {}); run the remaining shards first", missing.len(), chunk_list(missing))]
    ShardsMissing { missing: Vec<u64>, total: u64 },
    /// `taut merge`: a shard's journal record of a chunk that does not fit the plan.
    #[error("{}: chunk {chunk}'s journal record does not match the plan", dir.display())]
    RecordMismatch { dir: PathBuf, chunk: u64 },
    /// `taut merge`: a shard's chunk whose bytes fail their checksum.
    #[error("{}: chunk {chunk} does not match its checksum in {}; rerun that shard with `--resume`", file.display(), journal.display())]
    ChunkChecksum {
        file: PathBuf,
        journal: PathBuf,
        chunk: u64,
    },
    /// A chunk's record that cannot be folded into the reductions.
    #[error("chunk {chunk}: {problem}")]
    Fold { chunk: u64, problem: FoldProblem },
    /// The backend returned fields of another length than the chunk's.
    #[error("chunk {chunk}: the backend returned fields of the wrong size")]
    WrongFieldSize { chunk: u64 },
    /// A chunk whose values could not be stored (an output failure, or the
    /// CPU fallback failing).
    #[error("writing chunk {chunk}: {error}")]
    Backend { chunk: u64, error: BackendError },
    /// The run was cancelled ([`super::run_study_cancellable`]) before every
    /// chunk was evaluated. The chunks finished before it are written and
    /// recorded in the journal, so `--resume` completes the result; no
    /// manifest (or shard report) was written.
    #[error("interrupted: the chunks finished so far are kept; resume the run (taut run --resume) to complete it")]
    Interrupted,
    /// The worker thread pool could not start.
    #[error("cannot start worker threads: {error}")]
    Threads { error: rayon::ThreadPoolBuildError },
    /// A file operation on `path` failed.
    #[error("{}", io_message(*op, path, error))]
    Io {
        op: IoOp,
        path: PathBuf,
        error: std::io::Error,
    },
    /// A field file operation failed (the error names the file).
    #[error(transparent)]
    Field(#[from] FileError),
    /// A file operation whose error names no path.
    #[error(transparent)]
    File(#[from] std::io::Error),
    /// JSON that could not be written or read (plan, shard summary).
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The manifest could not be written (the error names the file).
    #[error(transparent)]
    Manifest(#[from] crate::output::ManifestError),
}

impl RunError {
    /// [`RunError::Io`] of `op` on `path`, for `map_err`.
    pub(crate) fn io(
        op: IoOp,
        path: &std::path::Path,
    ) -> impl FnOnce(std::io::Error) -> RunError + '_ {
        move |error| RunError::Io {
            op,
            path: path.to_path_buf(),
            error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_read_as_the_old_context_chains() {
        let e = RunError::NotEmpty {
            dir: "out".into(),
            files: ["a", "b", "c", "d"].map(String::from).to_vec(),
        };
        assert_eq!(
            e.to_string(),
            "out is not empty and holds no taut result (it has `a`, `b`, `c`, …); choose an empty or new --out"
        );
        let e = RunError::ShardsMissing {
            missing: (0..12).collect(),
            total: 40,
        };
        assert_eq!(
            e.to_string(),
            "12 of 40 chunks are missing (e.g. 0, 1, 2, 3, 4, 5, 6, 7, 8, 9); run the remaining shards first"
        );
        // What `.with_context("writing P")` printed with `{:#}`, once: the
        // cause is in the message and not repeated as a source (which the
        // command line's `{:#}` would print a second time).
        let io = || std::io::Error::other("disk full");
        let e = RunError::io(IoOp::Write, std::path::Path::new("o/j.bin"))(io());
        assert_eq!(e.to_string(), "writing o/j.bin: disk full");
        assert!(std::error::Error::source(&e).is_none());
        let e = RunError::io(IoOp::NotWritable, std::path::Path::new("o"))(io());
        assert_eq!(
            e.to_string(),
            "output directory o is not writable: disk full"
        );
        assert_eq!(
            LimitError::TooManyPoints { points: 9, max: 4 }.to_string(),
            "the grid has 9 points, more than --max-points 4; use fewer steps or raise --max-points"
        );
    }
}
