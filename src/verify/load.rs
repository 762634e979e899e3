//! Reading a result directory for `taut verify`: its manifest, the study it
//! was made from (pinned by its hash and the bytes of its network files),
//! the checks that the two describe the same grid, and the dense fields.

use super::compare::Tolerance;
use super::MAX_VERTICES;
use crate::output::{npy, Manifest};
use crate::study::{Metric, Study};
use anyhow::{anyhow, bail, Context, Result};
use std::path::{Path, PathBuf};

/// A result directory, loaded and checked for `verify`.
pub struct LoadedResult {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub study: Study,
}

/// Reads `DIR/manifest.json` and the study it was made from, with clear
/// errors for directories that are not (finished) taut results.
pub fn load_result(dir: &Path) -> Result<LoadedResult> {
    let manifest = read_manifest(dir)?;
    let study = read_study(dir, &manifest)?;
    check_axes(dir, &manifest, &study)?;
    let names: Vec<String> = study
        .networks
        .iter()
        .map(|n| n.name().to_string())
        .collect();
    if manifest.networks != names {
        bail!(
            "{}: the manifest names networks {:?}, its study {names:?}",
            dir.display(),
            manifest.networks
        );
    }
    Ok(LoadedResult {
        dir: dir.to_path_buf(),
        manifest,
        study,
    })
}

/// `DIR/manifest.json`, or why `dir` holds no finished result.
fn read_manifest(dir: &Path) -> Result<Manifest> {
    if !dir.is_dir() {
        bail!("{} is not a directory", dir.display());
    }
    let mpath = dir.join("manifest.json");
    if !mpath.exists() {
        if dir.join("plan.json").exists() {
            bail!(
                "{} holds an unfinished taut run (plan.json but no manifest.json): finish it with `taut run --resume`, or join shards with `taut merge`",
                dir.display()
            );
        }
        bail!(
            "{} is not a taut result: no manifest.json (a finished `taut run --out DIR` writes one)",
            dir.display()
        );
    }
    let text =
        std::fs::read_to_string(&mpath).with_context(|| format!("reading {}", mpath.display()))?;
    serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a taut manifest (made by another program or version?)",
            mpath.display()
        )
    })
}

/// The study of the result: `DIR/study.toml` (the copy the run made), else
/// the original file; its text must have the manifest's hash and its
/// network files the bytes the run read.
fn read_study(dir: &Path, manifest: &Manifest) -> Result<Study> {
    let original = manifest.study_path.as_ref().map(PathBuf::from);
    let copy = dir.join("study.toml");
    let (src, read_from) = if copy.exists() {
        (
            std::fs::read_to_string(&copy)
                .with_context(|| format!("reading {}", copy.display()))?,
            copy.clone(),
        )
    } else if let Some(p) = original.as_ref().filter(|p| p.exists()) {
        (
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            p.clone(),
        )
    } else {
        bail!(
            "{}: the result has no study.toml and its study file {} is missing; verify needs the study the result was made from",
            dir.display(),
            original
                .as_ref()
                .map(|p| format!("`{}`", p.display()))
                .unwrap_or_else(|| "(none recorded)".into())
        );
    };
    let hash = {
        use sha2::Digest;
        sha2::Sha256::digest(src.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    if hash != manifest.study_hash {
        bail!(
            "{} does not match the result: its SHA-256 is {hash}, the manifest records {}",
            read_from.display(),
            manifest.study_hash
        );
    }
    // Relative network paths resolve against the original study's directory.
    let base = original.unwrap_or_else(|| copy.clone());
    let study = Study::parse(&src, Some(&base)).with_context(|| {
        let hint = if base.is_relative() && base != copy {
            format!(
                "; the manifest's study_path `{}` is relative to the directory `taut run` ran in: run verify from there",
                base.display()
            )
        } else {
            String::new()
        };
        format!(
            "loading the study of {} (network paths relative to {}{hint})",
            dir.display(),
            base.parent()
                .map(|p| p.display().to_string())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| ".".into())
        )
    })?;
    // The network files must be the bytes the run read.
    if let Some(why) = crate::study::changed_input(&manifest.inputs, &study.inputs) {
        bail!(
            "{}: {why}; verify needs the inputs the result was made from",
            dir.display()
        );
    }
    Ok(study)
}

/// The manifest's axes are the study's: names, sizes, and (the field files
/// carry no coordinates of their own) values, units and bindings.
fn check_axes(dir: &Path, manifest: &Manifest, study: &Study) -> Result<()> {
    let shape = study.shape();
    let names: Vec<&str> = study.axes.iter().map(|a| a.name.as_str()).collect();
    let mnames: Vec<&str> = manifest.axes.iter().map(|a| a.name.as_str()).collect();
    let mshape: Vec<usize> = manifest.axes.iter().map(|a| a.values.len()).collect();
    if names != mnames || shape != mshape {
        bail!(
            "{}: the manifest's axes {mnames:?} {mshape:?} differ from its study's {names:?} {shape:?}",
            dir.display()
        );
    }
    for (ma, sa) in manifest.axes.iter().zip(&study.axes) {
        let differ = |what: &str, m: String, s: String| {
            anyhow!(
                "{}: the manifest's axis `{}` has {what} {m}, its study {s}; the manifest was edited or belongs to another result",
                dir.display(),
                ma.name
            )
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
) -> Result<Vec<Field>> {
    let mut fields = Vec::new();
    for f in &manifest.fields {
        let metric = Metric::parse(&f.name)
            .map_err(|e| anyhow!("{}: manifest field: {e}", dir.display()))?;
        let path = dir.join(&f.file);
        let bytes = std::fs::read(&path).map_err(|e| {
            anyhow!(
                "the manifest lists field `{}` in {}, which cannot be read ({e}); the result is incomplete or was moved",
                f.name,
                path.display()
            )
        })?;
        let (shape, values) = npy::read(&bytes).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        if shape != study.shape() {
            bail!(
                "{}: shape {shape:?}, the study's grid is {:?}",
                path.display(),
                study.shape()
            );
        }
        let not_checkable = match metric {
            Metric::WorstCase | Metric::Alpha if nverts > MAX_VERTICES => Some(format!(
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
