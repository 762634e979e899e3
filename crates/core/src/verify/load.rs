//! Reading a result directory for `taut verify`: its manifest, the study it
//! was made from (pinned by its hash and the bytes of its network files),
//! the checks that the two describe the same grid, and the dense fields.

use super::tolerance::Tolerance;
use super::{VerifyError, MAX_VERTICES};
use crate::output::{npy, Manifest, ManifestError};
use crate::study::{Metric, Study};
use std::path::{Path, PathBuf};

/// A result directory, loaded and checked for `verify`.
pub struct LoadedResult {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub study: Study,
}

/// Reads `DIR/manifest.json` and the study it was made from, with clear
/// errors for directories that are not (finished) taut results.
pub fn load_result(dir: &Path) -> Result<LoadedResult, VerifyError> {
    let manifest = read_manifest(dir)?;
    let study = read_study(dir, &manifest)?;
    check_axes(dir, &manifest, &study)?;
    let names: Vec<String> = study
        .networks
        .iter()
        .map(|n| n.name().to_string())
        .collect();
    if manifest.networks != names {
        return Err(VerifyError::NetworksMismatch {
            dir: dir.to_path_buf(),
            manifest: manifest.networks,
            study: names,
        });
    }
    Ok(LoadedResult {
        dir: dir.to_path_buf(),
        manifest,
        study,
    })
}

/// `DIR/manifest.json`, or why `dir` holds no finished result.
fn read_manifest(dir: &Path) -> Result<Manifest, VerifyError> {
    let dir_buf = || dir.to_path_buf();
    if !dir.is_dir() {
        return Err(VerifyError::NotADirectory { dir: dir_buf() });
    }
    match Manifest::read(dir) {
        Ok(Some(m)) => Ok(m),
        Ok(None) if dir.join("plan.json").exists() => {
            Err(VerifyError::UnfinishedRun { dir: dir_buf() })
        }
        Ok(None) => Err(VerifyError::NotAResult { dir: dir_buf() }),
        Err(ManifestError::Parse { path, source }) => {
            Err(VerifyError::NotAManifest { path, source })
        }
        Err(ManifestError::Read { path, source } | ManifestError::Write { path, source }) => {
            Err(VerifyError::Read { path, source })
        }
    }
}

fn read_text(path: &Path) -> Result<String, VerifyError> {
    std::fs::read_to_string(path).map_err(|source| VerifyError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// The study of the result: `DIR/study.toml` (the copy the run made), else
/// the original file; its text must have the manifest's hash and its
/// network files the bytes the run read.
fn read_study(dir: &Path, manifest: &Manifest) -> Result<Study, VerifyError> {
    let original = manifest.study_path.as_ref().map(PathBuf::from);
    let copy = dir.join("study.toml");
    let (src, read_from) = if copy.exists() {
        (read_text(&copy)?, copy.clone())
    } else if let Some(p) = original.as_ref().filter(|p| p.exists()) {
        (read_text(p)?, p.clone())
    } else {
        return Err(VerifyError::StudyMissing {
            dir: dir.to_path_buf(),
            study_path: original
                .as_ref()
                .map(|p| format!("`{}`", p.display()))
                .unwrap_or_else(|| "(none recorded)".into()),
        });
    };
    let hash = {
        use sha2::Digest;
        sha2::Sha256::digest(src.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    if hash != manifest.study_hash {
        return Err(VerifyError::StudyHashMismatch {
            path: read_from,
            hash,
            recorded: manifest.study_hash.clone(),
        });
    }
    // Relative network paths resolve against the original study's directory.
    let base = original.unwrap_or_else(|| copy.clone());
    let study = Study::parse(&src, Some(&base)).map_err(|source| VerifyError::Study {
        dir: dir.to_path_buf(),
        relative_to: base
            .parent()
            .map(|p| p.display().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| ".".into()),
        hint: if base.is_relative() && base != copy {
            format!(
                "; the manifest's study_path `{}` is relative to the directory `taut run` ran in: run verify from there",
                base.display()
            )
        } else {
            String::new()
        },
        source: Box::new(source),
    })?;
    // The network files must be the bytes the run read.
    if let Some(why) = crate::study::changed_input(&manifest.inputs, &study.inputs) {
        return Err(VerifyError::ChangedInput {
            dir: dir.to_path_buf(),
            why,
        });
    }
    Ok(study)
}

/// The manifest's axes are the study's: names, sizes, and (the field files
/// carry no coordinates of their own) values, units and bindings.
fn check_axes(dir: &Path, manifest: &Manifest, study: &Study) -> Result<(), VerifyError> {
    let shape = study.shape();
    let names: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    let mnames: Vec<String> = manifest.axes.iter().map(|a| a.name.clone()).collect();
    let mshape: Vec<usize> = manifest.axes.iter().map(|a| a.values.len()).collect();
    if names != mnames || shape != mshape {
        return Err(VerifyError::AxesMismatch {
            dir: dir.to_path_buf(),
            manifest_axes: mnames,
            manifest_shape: mshape,
            study_axes: names,
            study_shape: shape,
        });
    }
    for (ma, sa) in manifest.axes.iter().zip(&study.axes) {
        let differ = |what: &str, m: String, s: String| VerifyError::AxisMismatch {
            dir: dir.to_path_buf(),
            axis: ma.name.clone(),
            what: what.to_string(),
            manifest: m,
            study: s,
        };
        if let Some(i) =
            (0..ma.values.len()).find(|&i| ma.values[i].to_bits() != sa.values[i].to_bits())
        {
            return Err(differ(
                &format!("value [{i}] ="),
                format!("{}", ma.values[i]),
                format!("{}", sa.values[i]),
            ));
        }
        if ma.unit != sa.unit {
            return Err(differ(
                "unit",
                format!("`{}`", ma.unit),
                format!("`{}`", sa.unit),
            ));
        }
        if ma.bind != sa.bind {
            return Err(differ(
                "binding",
                format!("`{}`", ma.bind),
                format!("`{}`", sa.bind),
            ));
        }
    }
    Ok(())
}

/// A dense field of the result, read, with how it is checked.
pub(super) struct Field {
    pub(super) metric: Metric,
    pub(super) values: Vec<f64>,
    pub(super) tol: Tolerance,
    /// Why the field cannot be checked by LP (`None`: it is checked).
    pub(super) not_checkable: Option<String>,
}

/// Reads every field the manifest lists (in its order) and decides how it
/// is checked; `nverts` is the number of torque-box vertices.
pub(super) fn read_fields(
    dir: &Path,
    study: &Study,
    manifest: &Manifest,
    nverts: usize,
) -> Result<Vec<Field>, VerifyError> {
    let mut fields = Vec::new();
    for f in &manifest.fields {
        let metric = Metric::parse(&f.name).map_err(|message| VerifyError::UnknownField {
            dir: dir.to_path_buf(),
            message,
        })?;
        let path = dir.join(&f.file);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(cause) => {
                return Err(VerifyError::UnreadableField {
                    field: f.name.clone(),
                    path,
                    cause,
                })
            }
        };
        let (shape, values) = match npy::read(&bytes) {
            Ok(v) => v,
            Err(e) => {
                return Err(VerifyError::DamagedField {
                    path,
                    message: e.to_string(),
                })
            }
        };
        if shape != study.shape() {
            return Err(VerifyError::FieldShape {
                path,
                shape,
                grid: study.shape(),
            });
        }
        let not_checkable = match metric {
            _ if metric.needs().torque_box && nverts > MAX_VERTICES => Some(format!(
                "the torque box has {} vertices, more than {MAX_VERTICES} LPs per point",
                if nverts == usize::MAX {
                    "≥ 2³²".to_string()
                } else {
                    nverts.to_string()
                }
            )),
            _ => None,
        };
        fields.push(Field {
            metric,
            values,
            tol: Tolerance::for_field(&manifest.backend, &f.dtype),
            not_checkable,
        });
    }
    Ok(fields)
}
