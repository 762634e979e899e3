//! Why an explorer request cannot be answered; each maps to an HTTP status.

use taut_core::engine::BackendError;

/// Longest axis, metric, parameter, tendon or node name in a request (a
/// study's own names are shorter).
pub const MAX_NAME: usize = 256;

/// `Err` naming `field` when `got` exceeds `max` (the caps every request
/// obeys before any work).
pub(super) fn cap(field: &'static str, got: usize, max: usize) -> Result<(), ExploreError> {
    if got > max {
        return Err(ExploreError::TooMany { field, got, max });
    }
    Ok(())
}

#[derive(Debug, thiserror::Error)]
pub enum ExploreError {
    /// An axis name the study does not have (the message names its axes).
    #[error("no axis `{name}`; the axes are {}", axes.join(", "))]
    UnknownAxis { name: String, axes: Vec<String> },
    #[error("x and y must be two different axes (both are `{0}`)")]
    SameAxis(String),
    #[error("no metric `{name}` in this study; its metrics are {}", metrics.join(", "))]
    UnknownMetric { name: String, metrics: Vec<String> },
    #[error("axis `{axis}`: index {index} is outside 0..{len}")]
    BadIndex {
        axis: String,
        index: usize,
        len: usize,
    },
    #[error("axis `{axis}`: {value} lies outside its range [{lo}, {hi}]")]
    OutOfRange {
        axis: String,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("axis `{axis}` selects a network: give it by index, not by value")]
    DiscreteValue { axis: String },
    #[error("axis `{axis}` selects a network: its resolution is its {len} networks")]
    DiscreteResolution { axis: String, len: usize },
    #[error("axis `{axis}`: resolution {n} must lie in 2..={max}")]
    BadResolution { axis: String, n: usize, max: usize },
    /// A request field beyond its cap (checked before any work).
    #[error("`{field}`: {got} given, at most {max} allowed")]
    TooMany {
        field: &'static str,
        got: usize,
        max: usize,
    },
    #[error("{points} grid points requested; this explorer serves at most {max} per map (taut explore --max-points)")]
    TooLarge { points: u64, max: u64 },
    #[error("plane [{i}, {j}]: the torque has {n} components (give two different ones)")]
    BadPlane { i: usize, j: usize, n: usize },
    /// A newer request of the same panel arrived; this one was dropped.
    #[error("superseded by a newer request of the same panel")]
    Stale,
    #[error("too many requests in flight; try again")]
    Busy,
    #[error("evaluation failed: {0}")]
    Eval(#[from] BackendError),
    /// The requested drawing size is outside what `taut` draws.
    #[error("draw: {0}")]
    BadSize(String),
    #[error("drawing failed: {0}")]
    Draw(String),
    /// An `edit` the network cannot take (an unknown parameter or node, a
    /// parameter an axis drives, an edited network that is not valid).
    #[error("edit: {0}")]
    BadEdit(String),
    /// Not the request's fault (the study text no longer parses, an
    /// evaluation thread panicked).
    #[error("internal error: {0}")]
    Internal(String),
}

impl ExploreError {
    /// The HTTP status of the answer.
    pub fn status(&self) -> u16 {
        match self {
            ExploreError::TooLarge { .. } => 413,
            ExploreError::Stale => 409,
            ExploreError::Busy => 429,
            ExploreError::Eval(_) | ExploreError::Draw(_) | ExploreError::Internal(_) => 500,
            _ => 400,
        }
    }
}
