//! Why a ranking or its figures could not be made, as values a caller can
//! match on. Each Display is the whole message the command line prints.

use std::path::PathBuf;
use taut_plot::PlotError;

/// A ranking, `ranking.csv` or a ranking figure that could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RankError {
    #[error("reading {}: {error}", path.display())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("writing {}: {error}", path.display())]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A reduction CSV without even a header line.
    #[error("{} is empty", path.display())]
    Empty { path: PathBuf },
    /// A reduction CSV without a column the ranking needs.
    #[error("{} has no column `{column}`", path.display())]
    NoColumn { path: PathBuf, column: String },
    #[error("{}: short row", path.display())]
    ShortRow { path: PathBuf },
    #[error("{}: not a number: {error}", path.display())]
    NotANumber {
        path: PathBuf,
        error: std::num::ParseFloatError,
    },
    /// The reduction CSVs have another number of cells than the study.
    #[error("the reductions in {} do not match the study ({cells} cells expected)", dir.display())]
    Mismatch { dir: PathBuf, cells: usize },
    /// No `map` and fewer than two workspace axes with several values.
    #[error(
        "[rank] top-k figure: the workspace needs two axes with several values (or set `top = 0`)"
    )]
    NoMapAxes,
    /// The top-k figure could not be drawn (a plot or drawing-backend error).
    #[error("drawing {}: {error}", file.display())]
    Draw {
        file: PathBuf,
        error: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A figure of the ranking (the crossover map) could not be made.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file operation whose error names no path.
    #[error(transparent)]
    File(#[from] std::io::Error),
    /// The f64 re-check of a GPU ranking failed (`rank::recheck`).
    #[error("re-checking the ranking in f64: {0}")]
    Recheck(#[from] taut_core::engine::BackendError),
    #[error(transparent)]
    Manifest(#[from] taut_core::output::ManifestError),
}
