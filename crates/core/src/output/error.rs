//! Why a result file read back from disk cannot be used: a `.npy` field
//! ([`NpyError`]), the journal ([`JournalError`]), the plan ([`PlanError`]).
//! Each Display is the message the command line prints after the file's path.

/// A `.npy` file that [`super::npy::read`] cannot read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NpyError {
    #[error("not a .npy file")]
    NotNpy,
    #[error("truncated header")]
    TruncatedHeader,
    #[error("header is not text")]
    HeaderNotText,
    /// The header's dtype is neither `<f4` nor `<f8` (the header follows).
    #[error("unsupported dtype in {0}")]
    UnsupportedDtype(String),
    #[error("no shape")]
    NoShape,
    /// The header's shape is not a tuple of counts.
    #[error("bad shape {0}")]
    BadShape(String),
    /// The data after the header is not as long as the shape says.
    #[error("data has {got} bytes, shape {shape:?} needs {need}")]
    WrongSize {
        got: usize,
        shape: Vec<usize>,
        need: usize,
    },
}

/// A journal that [`super::journal::decode`] refuses as a whole (damaged
/// records inside a valid journal are skipped and reported instead).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum JournalError {
    /// A taut journal of a study with another hash.
    #[error("the journal belongs to another study (hash differs)")]
    OtherStudy,
    #[error("not a taut journal (bad header)")]
    BadHeader,
}

/// A `plan.json` that is not consistent in itself ([`super::Plan::check`]):
/// damaged or edited.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    #[error("`internal_order` is not a permutation of the axes")]
    InternalOrder,
    #[error("axis `{0}` has inconsistent values")]
    AxisValues(String),
    #[error("axis `{0}` does not match the networks")]
    AxisNetworks(String),
    #[error("the axes have too many points")]
    TooManyPoints,
    #[error("`points` = {points}, its axes give {axes}")]
    Points { points: u64, axes: u64 },
    #[error("`chunks` and `chunk_points` do not match `points`")]
    Chunks,
    /// A reduction of the named metric over axes the plan does not have.
    #[error("a reduction of `{0}` names axes it does not have")]
    ReductionAxes(String),
}

/// `manifest.json` that [`super::Manifest::read`] cannot read, or
/// [`super::Manifest::write`] cannot write.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    #[error("reading {}: {source}", path.display())]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("{} is not a taut manifest: {source}", path.display())]
    Parse {
        path: std::path::PathBuf,
        source: serde_json::Error,
    },
    #[error("writing {}: {source}", path.display())]
    Write {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}
