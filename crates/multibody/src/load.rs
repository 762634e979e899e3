//! Loading a [`Model`] from CASPR files.

use crate::error::ModelError;
use crate::model::{Link, Model};
use crate::xml::{read_bodies_str, read_cables_str};
use std::path::{Path, PathBuf};

fn read(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        file: path.to_path_buf(),
        source,
    })
}

/// The model name of a bodies file: its file name without `_bodies.xml`
/// (or without its extension).
fn model_name(bodies: &Path) -> String {
    let f = bodies
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    match f.strip_suffix("_bodies.xml") {
        Some(n) => n.to_string(),
        None => f.rsplit_once('.').map_or(f.clone(), |(n, _)| n.to_string()),
    }
}

/// Read only a bodies file (links and joints, no cables).
pub fn read_bodies(path: impl AsRef<Path>) -> Result<Vec<Link>, ModelError> {
    let path = path.as_ref();
    read_bodies_str(&read(path)?, path)
}

impl Model {
    /// Load a model from a CASPR bodies file and cables file, with the cable
    /// set `cable_set` (`None`: the file's `default_cable_set`).
    pub fn from_caspr(
        bodies_path: impl AsRef<Path>,
        cables_path: impl AsRef<Path>,
        cable_set: Option<&str>,
    ) -> Result<Model, ModelError> {
        let (b, c) = (bodies_path.as_ref(), cables_path.as_ref());
        let (bt, ct) = (read(b)?, read(c)?);
        let mut m = Model::from_caspr_str(&bt, b, &ct, c, cable_set)?;
        m.name = model_name(b);
        Ok(m)
    }

    /// Load a model from the texts of a bodies and a cables file; the paths
    /// only name the files in errors (and the bodies path gives the name).
    pub fn from_caspr_str(
        bodies_xml: &str,
        bodies_path: impl AsRef<Path>,
        cables_xml: &str,
        cables_path: impl AsRef<Path>,
        cable_set: Option<&str>,
    ) -> Result<Model, ModelError> {
        let links = read_bodies_str(bodies_xml, bodies_path.as_ref())?;
        let cables = read_cables_str(cables_xml, cables_path.as_ref(), &links, cable_set)?;
        Ok(Model::assemble(
            model_name(bodies_path.as_ref()),
            links,
            cables.set,
            cables.ids,
            cables.default,
        ))
    }

    /// Load the model whose bodies file is `bodies_path`
    /// (`.../NAME_bodies.xml`), with the cables file beside it
    /// (`.../NAME_cables.xml`).
    pub fn from_caspr_bodies(
        bodies_path: impl AsRef<Path>,
        cable_set: Option<&str>,
    ) -> Result<Model, ModelError> {
        let b = bodies_path.as_ref();
        let cables = cables_beside(b)?;
        Model::from_caspr(b, cables, cable_set)
    }

    /// Load the model in a CASPR model folder: the one `*_bodies.xml` in
    /// `dir` and the `*_cables.xml` of the same name. (CASPR's folder and
    /// file names can differ, e.g. `NIST_ROBOCRANE/NIST_RoboCrane_bodies.xml`,
    /// so the folder's name is not used.)
    pub fn from_caspr_dir(
        dir: impl AsRef<Path>,
        cable_set: Option<&str>,
    ) -> Result<Model, ModelError> {
        let b = bodies_in(dir.as_ref())?;
        Model::from_caspr_bodies(b, cable_set)
    }
}

/// The `NAME_cables.xml` beside `NAME_bodies.xml`.
pub fn cables_beside(bodies: &Path) -> Result<PathBuf, ModelError> {
    let name = bodies
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let Some(stem) = name.strip_suffix("_bodies.xml") else {
        return Err(ModelError::NotFound {
            path: bodies.to_path_buf(),
            message: "a bodies file's name must end in _bodies.xml to find its cables file"
                .to_string(),
        });
    };
    let c = bodies.with_file_name(format!("{stem}_cables.xml"));
    if !c.is_file() {
        return Err(ModelError::NotFound {
            path: c,
            message: "no cables file beside the bodies file".to_string(),
        });
    }
    Ok(c)
}

/// The one `*_bodies.xml` file in `dir`.
pub fn bodies_in(dir: &Path) -> Result<PathBuf, ModelError> {
    let entries = std::fs::read_dir(dir).map_err(|source| ModelError::Io {
        file: dir.to_path_buf(),
        source,
    })?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.file_name()
                    .is_some_and(|f| f.to_string_lossy().ends_with("_bodies.xml"))
        })
        .collect();
    found.sort();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(ModelError::NotFound {
            path: dir.to_path_buf(),
            message: "no *_bodies.xml file in the folder".to_string(),
        }),
        n => Err(ModelError::NotFound {
            path: dir.to_path_buf(),
            message: format!("{n} *_bodies.xml files in the folder: {found:?}"),
        }),
    }
}
