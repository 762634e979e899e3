//! Why `taut verify` could not check a result at all (a disagreement found
//! by the check is not an error: it is in the report).
//!
//! Each variant says what is wrong with the directory and, in its message,
//! what to do about it. A variant holding an I/O, JSON or study error keeps
//! it as its [`source`](std::error::Error::source), so `{:#}` through
//! `anyhow` prints `message: cause` as before.

use crate::study::StudyError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The path given is not a directory: pass the `--out` directory of a run.
    #[error("{dir} is not a directory")]
    NotADirectory { dir: PathBuf },

    /// A run that has not finished (or shards not merged yet): it has a plan
    /// but no manifest. Finish it with `taut run --resume`, or `taut merge`.
    #[error(
        "{dir} holds an unfinished taut run (plan.json but no manifest.json): finish it with `taut run --resume`, or join shards with `taut merge`"
    )]
    UnfinishedRun { dir: PathBuf },

    /// No manifest and no plan: the directory is not a taut result.
    #[error(
        "{dir} is not a taut result: no manifest.json (a finished `taut run --out DIR` writes one)"
    )]
    NotAResult { dir: PathBuf },

    /// A file of the result (the manifest, the study) cannot be read.
    #[error("reading {path}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },

    /// `manifest.json` is not JSON of a taut manifest (damaged, or written
    /// by another program or version).
    #[error("{path} is not a taut manifest (made by another program or version?)")]
    NotAManifest {
        path: PathBuf,
        source: serde_json::Error,
    },

    /// Neither `DIR/study.toml` nor the study file the manifest records
    /// exists: restore one of them. `study_path` is the recorded path in
    /// backquotes, or `(none recorded)`.
    #[error(
        "{dir}: the result has no study.toml and its study file {study_path} is missing; verify needs the study the result was made from"
    )]
    StudyMissing { dir: PathBuf, study_path: String },

    /// The study text is not the one the result was made from (its SHA-256
    /// differs from the manifest's `study_hash`): it was edited or replaced.
    #[error(
        "{path} does not match the result: its SHA-256 is {hash}, the manifest records {recorded}"
    )]
    StudyHashMismatch {
        path: PathBuf,
        hash: String,
        recorded: String,
    },

    /// The study does not load (e.g. a network file is not found from here);
    /// `relative_to` is the directory network paths resolve against, `hint`
    /// says where to run verify from when the recorded study path is relative.
    #[error("loading the study of {dir} (network paths relative to {relative_to}{hint})")]
    Study {
        dir: PathBuf,
        relative_to: String,
        hint: String,
        source: Box<StudyError>,
    },

    /// A network file the run read has changed (or is no longer read): the
    /// result was made from other inputs. Restore the file, or rerun.
    #[error("{dir}: {why}; verify needs the inputs the result was made from")]
    ChangedInput { dir: PathBuf, why: String },

    /// The manifest's axis names or sizes are not its study's.
    #[error(
        "{dir}: the manifest's axes {manifest_axes:?} {manifest_shape:?} differ from its study's {study_axes:?} {study_shape:?}"
    )]
    AxesMismatch {
        dir: PathBuf,
        manifest_axes: Vec<String>,
        manifest_shape: Vec<usize>,
        study_axes: Vec<String>,
        study_shape: Vec<usize>,
    },

    /// An axis of the manifest has a value, unit or binding (`what`) its
    /// study does not: the manifest was edited or belongs to another result.
    #[error(
        "{dir}: the manifest's axis `{axis}` has {what} {manifest}, its study {study}; the manifest was edited or belongs to another result"
    )]
    AxisMismatch {
        dir: PathBuf,
        axis: String,
        what: String,
        manifest: String,
        study: String,
    },

    /// The manifest's networks are not its study's.
    #[error("{dir}: the manifest names networks {manifest:?}, its study {study:?}")]
    NetworksMismatch {
        dir: PathBuf,
        manifest: Vec<String>,
        study: Vec<String>,
    },

    /// The result stores no dense field (only reductions): nothing to
    /// compare point by point. Add `fields` to the study and rerun.
    #[error("{dir} has no dense fields (`fields = []`): there is nothing to verify")]
    NoFields { dir: PathBuf },

    /// The manifest's point count is not its study's grid size.
    #[error("{dir}: the manifest counts {manifest} points, its study {study}")]
    PointsMismatch {
        dir: PathBuf,
        manifest: u64,
        study: u64,
    },

    /// `--samples 0`: check at least one point (or `--all`).
    #[error("--samples must be ≥ 1")]
    NoSamples,

    /// The manifest names a field that is not a metric taut knows.
    #[error("{dir}: manifest field: {message}")]
    UnknownField { dir: PathBuf, message: String },

    /// A field file the manifest lists is missing or unreadable: the result
    /// is incomplete or was moved (`taut run --resume` restores it).
    #[error(
        "the manifest lists field `{field}` in {path}, which cannot be read ({cause}); the result is incomplete or was moved"
    )]
    UnreadableField {
        field: String,
        path: PathBuf,
        cause: std::io::Error,
    },

    /// A field file is not a valid `.npy` file (damaged or truncated).
    #[error("{path}: {message}")]
    DamagedField { path: PathBuf, message: String },

    /// A field file's shape is not the study's grid.
    #[error("{path}: shape {shape:?}, the study's grid is {grid:?}")]
    FieldShape {
        path: PathBuf,
        shape: Vec<usize>,
        grid: Vec<usize>,
    },

    /// The chunk check of the result failed (no plan, chunks that fail their
    /// checksums or are not in the journal, a damaged journal); the message,
    /// from [`crate::run::check_complete`], says which and how to fix it
    /// (mostly `taut run --resume`).
    #[error("{0}")]
    Chunks(String),

    /// A reduction CSV the manifest lists is missing or unreadable.
    #[error(
        "the manifest lists reduction {path}, which cannot be read ({cause}); the result is incomplete or was moved"
    )]
    UnreadableReduction {
        path: PathBuf,
        cause: std::io::Error,
    },

    /// The manifest describes a reduction taut cannot read (unknown metric,
    /// operation or axis): the manifest was edited or damaged.
    #[error("manifest.json: reduction {file}: {message}")]
    BadReduction { file: String, message: String },
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Error, ErrorKind};

    /// Through `anyhow` (as `taut verify` prints it), a cause kept as the
    /// source follows its message once; one written into the message is not
    /// repeated.
    #[test]
    fn causes_are_printed_once() {
        let gone = || Error::new(ErrorKind::NotFound, "gone");
        let e = VerifyError::Read {
            path: "d/manifest.json".into(),
            source: gone(),
        };
        assert_eq!(
            format!("{:#}", anyhow::Error::from(e)),
            "reading d/manifest.json: gone"
        );
        let e = VerifyError::UnreadableField {
            field: "s_ls".into(),
            path: "d/s_ls.npy".into(),
            cause: gone(),
        };
        assert_eq!(
            format!("{:#}", anyhow::Error::from(e)),
            "the manifest lists field `s_ls` in d/s_ls.npy, which cannot be read (gone); the result is incomplete or was moved"
        );
    }
}
