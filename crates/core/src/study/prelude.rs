//! The first steps every study file takes, whatever it describes (a grid
//! study, a `taut mintime` or a `taut simulate` study): read the text,
//! guard every number in it ([`crate::numeric::check_toml`]), parse it into
//! its serde shape, and find the directory its relative paths start from.
//! Each caller wraps the failures in its own error, with its own wording.

use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// Study text that is not a valid file of its kind.
#[derive(Debug, thiserror::Error)]
pub enum PreludeError {
    /// A number outside the range taut accepts, named by its key.
    #[error("{0}")]
    Number(#[from] crate::numeric::NumberError),
    /// Not TOML, or not the expected shape (unknown or missing fields).
    #[error("{0}")]
    Toml(#[from] toml::de::Error),
}

/// Reads a study file's text.
pub fn read(path: &Path) -> Result<String, std::io::Error> {
    std::fs::read_to_string(path)
}

/// Guards the numbers of `src`, then parses it into `F`.
pub fn parse<F: DeserializeOwned>(src: &str) -> Result<F, PreludeError> {
    crate::numeric::check_toml(src)?;
    Ok(toml::from_str(src)?)
}

/// The directory paths in the study at `origin` are relative to (`None`
/// for a bare file name: the current directory).
pub fn base_dir(origin: &Path) -> Option<&Path> {
    origin.parent().filter(|d| !d.as_os_str().is_empty())
}

/// `p` as written in a study whose relative paths start at `base_dir`.
pub fn relative_to(base_dir: Option<&Path>, p: &str) -> PathBuf {
    match base_dir {
        Some(d) if Path::new(p).is_relative() => d.join(p),
        _ => PathBuf::from(p),
    }
}
