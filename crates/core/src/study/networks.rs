//! The networks of a study: `network`, `networks = [...]` or the networks
//! of `[layouts]`, with the `yield` override and the network files read
//! (pinned by their bytes in [`InputFile`]s).

use super::file::StudyFile;
use super::{layouts, InputFile, StudyError};
use crate::model::AnyNetwork;
use std::path::{Path, PathBuf};

/// The networks a study evaluates and what they came from.
pub(super) struct Networks {
    /// The network specs as written, or the layouts' names.
    pub specs: Vec<String>,
    pub networks: Vec<AnyNetwork>,
    /// The binding of the `layout` axis (a description of the layouts), or
    /// `None` for `network`/`networks`.
    pub layout_bind: Option<String>,
    /// Every network file read, once.
    pub inputs: Vec<InputFile>,
    /// Number of generalized coordinates, shared by every network.
    pub n: usize,
    /// Every layout of `[layouts]` (of which `networks` lists all, or the
    /// first when a bounded search streams them).
    pub layouts: Option<layouts::LayoutSpace>,
}

/// Resolves the networks of `file` (files relative to `base_dir`), applies
/// `yield`, and checks that they share their number of coordinates.
pub(super) fn networks(
    file: &StudyFile,
    base_dir: Option<&Path>,
    shown: &str,
) -> Result<Networks, StudyError> {
    let mut inputs = Vec::new();
    let mut layout_space = None;
    let (specs, networks, layout_bind) = if let Some(lay) = &file.layouts {
        from_layouts(file, lay, base_dir, shown, &mut inputs, &mut layout_space)?
    } else {
        let (specs, networks) = from_list(file, base_dir, shown, &mut inputs)?;
        (specs, networks, None)
    };
    let n = networks[0].n();
    if let Some(other) = networks.iter().find(|net| net.n() != n) {
        return Err(StudyError::invalid(
            shown,
            format!(
                "networks must share the number of coordinates: `{}` has {n}, `{}` has {}",
                networks[0].name(),
                other.name(),
                other.n()
            ),
        ));
    }
    Ok(Networks {
        specs,
        networks,
        layout_bind,
        inputs,
        n,
        layouts: layout_space,
    })
}

/// The specs (or layout names), the networks, and the binding of the
/// layout axis.
type Listed = (Vec<String>, Vec<AnyNetwork>, Option<String>);

/// Adds the file `read` (if a network was read from one) to `inputs`.
fn pin(inputs: &mut Vec<InputFile>, read: Option<PathBuf>, shown: &str) -> Result<(), StudyError> {
    if let Some(p) = read {
        let f = InputFile::pin(&p)
            .map_err(|e| StudyError::invalid(shown, format!("reading {}: {e}", p.display())))?;
        if !inputs.contains(&f) {
            inputs.push(f);
        }
    }
    Ok(())
}

/// Resolves one network spec (a built-in or a file relative to `base_dir`).
fn resolve(
    spec: &str,
    base_dir: Option<&Path>,
    cable_set: Option<&str>,
    shown: &str,
    inputs: &mut Vec<InputFile>,
) -> Result<AnyNetwork, StudyError> {
    let (net, read) =
        crate::model::file::resolve_network(spec, base_dir, cable_set).map_err(|source| {
            StudyError::Network {
                path: shown.to_string(),
                source,
            }
        })?;
    for f in read {
        pin(inputs, Some(f), shown)?;
    }
    Ok(net)
}

/// Checks the `yield` override.
fn yield_force(fy: f64, shown: &str) -> Result<f64, StudyError> {
    crate::numeric::positive("`yield`", fy).map_err(|e| StudyError::number(shown, e))
}

/// `[layouts]`: every layout of the candidate tendons on the base network.
fn from_layouts(
    file: &StudyFile,
    lay: &layouts::LayoutsFile,
    base_dir: Option<&Path>,
    shown: &str,
    inputs: &mut Vec<InputFile>,
    layout_space: &mut Option<layouts::LayoutSpace>,
) -> Result<Listed, StudyError> {
    let bad = |message: String| StudyError::invalid(shown, message);
    if file.network.is_some() || file.networks.is_some() {
        return Err(bad(
            "give `[layouts]` or `network`/`networks`, not both (the layouts' base network replaces them)".into(),
        ));
    }
    let mut base = resolve(
        &lay.base,
        base_dir,
        file.cable_set.as_deref(),
        shown,
        inputs,
    )?;
    let default_yield = match file.yield_force {
        Some(fy) => {
            yield_force(fy, shown)?;
            base.set_uniform_yield(fy);
            fy
        }
        None => base
            .yields()
            .first()
            .copied()
            .unwrap_or(crate::model::file::DEFAULT_YIELD),
    };
    let cands = layouts::candidates(&base, lay, default_yield).map_err(bad)?;
    let bounded = super::rank::bounded_requested(file);
    let limit = if bounded {
        layouts::MAX_SEARCH_LAYOUTS
    } else {
        layouts::MAX_LAYOUTS
    };
    let space = layouts::LayoutSpace::new(base.clone(), lay, cands, limit).map_err(bad)?;
    // A bounded search over many layouts streams them: the study lists
    // only the first (its layout axis is a window, see `Study::layouts`).
    let listed = if bounded && space.count > layouts::STREAM_ABOVE {
        1
    } else {
        space.count
    };
    let nets: Vec<AnyNetwork> = space
        .iter_from(0)
        .take(listed as usize)
        .map(|s| space.network_of(&s))
        .collect();
    for net in &nets {
        net.validate()
            .map_err(|e| bad(format!("layout `{}`: {e}", net.name())))?;
    }
    let specs: Vec<String> = nets.iter().map(|n| n.name().to_string()).collect();
    let bind = format!(
        "{} layouts of {} candidate tendons on `{}`{}",
        space.count,
        space.candidates.len(),
        base.name(),
        if lay.with_base_tendons {
            " (with its own tendons)"
        } else {
            ""
        }
    );
    *layout_space = Some(space);
    Ok((specs, nets, Some(bind)))
}

/// `network = "..."` or `networks = [...]`.
fn from_list(
    file: &StudyFile,
    base_dir: Option<&Path>,
    shown: &str,
    inputs: &mut Vec<InputFile>,
) -> Result<(Vec<String>, Vec<AnyNetwork>), StudyError> {
    let missing = |message: &str| StudyError::MissingNetwork {
        path: shown.to_string(),
        message: message.into(),
    };
    let specs: Vec<String> = match (&file.network, &file.networks) {
        (Some(n), None) => vec![n.clone()],
        (None, Some(ns)) if !ns.is_empty() => ns.clone(),
        (None, Some(_)) => return Err(missing("`networks` is empty")),
        (Some(_), Some(_)) => {
            return Err(StudyError::invalid(
                shown,
                "give `network` or `networks`, not both",
            ))
        }
        (None, None) => return Err(missing(
            "missing `network = \"NAME\"` (a built-in, see `taut plants`, or a network TOML file), or a `[layouts]` table",
        )),
    };
    let mut networks = Vec::new();
    for s in &specs {
        let mut net = resolve(s, base_dir, file.cable_set.as_deref(), shown, inputs)?;
        if let Some(fy) = file.yield_force {
            yield_force(fy, shown)?;
            net.set_uniform_yield(fy);
        }
        networks.push(net);
    }
    Ok((specs, networks))
}
