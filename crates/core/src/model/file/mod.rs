//! The network TOML file: its serde shape and its validation into a [`Network`].
//!
//! ```toml
//! name = "my-arm"
//! yield = 100.0                 # N, default for every tendon
//!
//! [[chains]]
//! name = "arm"
//! base = [0.0, 0.0]             # pivot of the first bar (m)
//! [[chains.bars]]
//! name = "link"
//! length = 0.866                # m; com (default length/2), mass (1 kg), inertia (m a²/12) optional
//!
//! [[nodes]]
//! name = "left"
//! base = [-0.5, 0.0]            # a fixed anchor
//! [[nodes]]
//! name = "tip"
//! bar = "link"
//! along_fraction = 1.0          # or `along = 0.866` (m); `across = 0.0` (m) optional
//!
//! [[tendons]]
//! name = "t1"
//! from = "left"
//! to = "tip"                    # straight tendon; or `chain = "arm"` + `radii = [0.1]` for a pulley
//! ```
//!
//! Planar chains and tendons take an optional `layer = K` (default 0): parts
//! on different layers never interfere ([`super::interference`]). 3-D
//! networks have no layers (their interference check uses distances).

use super::any::AnyNetwork;
use super::spatial::{
    Mount, SpatialBar, SpatialNetwork, SpatialNode, SpatialNodeAt, SpatialTendon,
};
use super::{Along, Bar, Chain, ModelError, Network, Node, NodeAt, Tendon, TendonKind};
use crate::util::toml_string;
use serde::Deserialize;
use toml::Spanned;

mod read_planar;
mod read_spatial;
mod write;

use read_planar::planar_network;
use read_spatial::spatial_network;
pub use write::{any_to_toml, spatial_to_toml, to_toml};

/// Default yield force when neither the file nor the caller gives one (N).
pub const DEFAULT_YIELD: f64 = 100.0;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkFile {
    pub name: Option<String>,
    #[serde(rename = "yield")]
    pub yield_force: Option<f64>,
    /// Planar serial chains; a network has `chains` or 3-D `bars`, not both.
    #[serde(default)]
    pub chains: Vec<ChainFile>,
    /// 3-D bars (pinned or free), see [`Bar3File`].
    #[serde(default)]
    pub bars: Vec<Bar3File>,
    #[serde(default)]
    pub nodes: Vec<NodeFile>,
    pub tendons: Vec<TendonFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainFile {
    pub name: String,
    #[serde(default)]
    pub base: [f64; 2],
    pub bars: Vec<BarFile>,
    /// Interference layer of the chain's bars (default 0).
    pub layer: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarFile {
    pub name: String,
    pub length: f64,
    pub com: Option<f64>,
    pub mass: Option<f64>,
    pub inertia: Option<f64>,
}

/// A 3-D bar, described by where its two ends are in the network's home
/// pose: a `pinned` bar turns about a ball joint at `ends[0]`; a `free` bar
/// floats. Its length is `|ends[1] − ends[0]|` (or `length`, which must agree).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bar3File {
    pub name: String,
    pub mount: Spanned<String>,
    pub ends: Spanned<[[f64; 3]; 2]>,
    pub length: Option<f64>,
    pub com: Option<f64>,
    pub mass: Option<f64>,
    pub inertia: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeFile {
    pub name: String,
    /// `[x, y]` for a planar network, `[x, y, z]` for a 3-D one (m).
    pub base: Option<Spanned<Vec<f64>>>,
    pub bar: Option<Spanned<String>>,
    pub along: Option<f64>,
    pub along_fraction: Option<f64>,
    pub across: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonFile {
    pub name: String,
    pub from: Option<Spanned<String>>,
    pub to: Option<Spanned<String>>,
    pub chain: Option<Spanned<String>>,
    pub radii: Option<Vec<f64>>,
    #[serde(rename = "yield")]
    pub yield_force: Option<Spanned<f64>>,
    /// Interference layer (planar tendons, default 0).
    pub layer: Option<Spanned<u32>>,
}

/// A network file that could not be read or is inconsistent.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    #[error("cannot read network file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("network file {path}: {message}")]
    Parse { path: String, message: String },
    /// A network of the kind a command does not take (a 3-D one for a planar command).
    #[error("{0}")]
    WrongKind(String),
    /// A CASPR model that cannot be read or evaluated: the message names
    /// the file, the element and the line (from `taut_multibody`).
    #[error("CASPR model: {message}")]
    Caspr { path: String, message: String },
    #[error("network file {path}{line}: {message}", line = line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Invalid {
        path: String,
        line: Option<usize>,
        message: String,
    },
}

fn line_of(src: &str, offset: usize) -> usize {
    src[..offset.min(src.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// Reads and validates a network TOML file (planar or 3-D).
pub fn load_any(path: &std::path::Path) -> Result<AnyNetwork, NetworkError> {
    let src = std::fs::read_to_string(path).map_err(|source| NetworkError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let default_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "network".into());
    if super::bodies_file::is_bodies_toml(&src) {
        // a multibody network (`[[links]]`, what `taut import caspr` writes)
        crate::numeric::check_toml(&src).map_err(|e| NetworkError::Parse {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        return super::bodies_file::parse(&src, path, &default_name)
            .map(AnyNetwork::Bodies)
            .map_err(|message| NetworkError::Parse {
                path: path.display().to_string(),
                message,
            });
    }
    parse_any(&src, &path.display().to_string(), &default_name)
}

fn planar_only(net: AnyNetwork) -> Result<Network, NetworkError> {
    net.into_planar("this command")
        .map_err(|e| NetworkError::WrongKind(e.to_string()))
}

/// Parses planar network TOML text; `origin` names it in messages.
pub fn parse_network(src: &str, origin: &str, default_name: &str) -> Result<Network, NetworkError> {
    planar_only(parse_any(src, origin, default_name)?)
}

/// Parses network TOML text of either kind: `[[chains]]` make a planar
/// network, `[[bars]]` a 3-D one.
pub fn parse_any(src: &str, origin: &str, default_name: &str) -> Result<AnyNetwork, NetworkError> {
    crate::numeric::check_toml(src).map_err(|e| NetworkError::Parse {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    let file: NetworkFile = toml::from_str(src).map_err(|e| NetworkError::Parse {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    let ctx = Ctx { src, origin };
    let default_yield = file.yield_force.unwrap_or(DEFAULT_YIELD);
    if !(default_yield.is_finite() && default_yield > 0.0) {
        return Err(ctx.invalid(None, format!("`yield` must be > 0, got {default_yield}")));
    }
    match (file.chains.is_empty(), file.bars.is_empty()) {
        (false, true) => {
            planar_network(file, &ctx, default_name, default_yield).map(AnyNetwork::Planar)
        }
        (true, false) => {
            spatial_network(file, &ctx, default_name, default_yield).map(AnyNetwork::Spatial)
        }
        (false, false) => Err(ctx.invalid(
            None,
            "give planar `[[chains]]` or 3-D `[[bars]]`, not both".into(),
        )),
        (true, true) => Err(ctx.invalid(
            None,
            "the network has no bars: give planar `[[chains]]` or 3-D `[[bars]]`".into(),
        )),
    }
}

/// Where a network text came from, for messages with line numbers.
struct Ctx<'a> {
    src: &'a str,
    origin: &'a str,
}

impl Ctx<'_> {
    fn invalid(&self, line: Option<usize>, message: String) -> NetworkError {
        NetworkError::Invalid {
            path: self.origin.to_string(),
            line,
            message,
        }
    }

    fn at<T>(&self, s: &Spanned<T>) -> Option<usize> {
        Some(line_of(self.src, s.span().start))
    }

    /// The index of the node `s` names, for `tendons[i].FIELD`.
    fn node(
        &self,
        names: &[&str],
        field: &str,
        i: usize,
        s: &Spanned<String>,
    ) -> Result<usize, NetworkError> {
        names.iter().position(|n| *n == s.get_ref()).ok_or_else(|| {
            let hint = crate::util::nearest(s.get_ref(), names.iter().copied())
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
            self.invalid(
                self.at(s),
                format!(
                    "tendons[{i}].{field}: no node named `{}` (nodes: {}){hint}",
                    s.get_ref(),
                    names.join(", ")
                ),
            )
        })
    }

    /// Tendon `i`'s yield: its own or the file's default.
    fn tendon_yield(&self, i: usize, t: &TendonFile, default: f64) -> Result<f64, NetworkError> {
        match &t.yield_force {
            Some(y) => {
                let v = *y.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.invalid(
                        self.at(y),
                        format!("tendons[{i}].yield: must be > 0, got {v}"),
                    ));
                }
                Ok(v)
            }
            None => Ok(default),
        }
    }
}

/// Rejects a second item of the same kind and name.
#[derive(Default)]
struct Unique(std::collections::HashSet<String>);

impl Unique {
    fn check(&mut self, ctx: &Ctx, kind: &str, name: &str) -> Result<(), NetworkError> {
        if !self.0.insert(format!("{kind}:{name}")) {
            return Err(ctx.invalid(None, format!("duplicate {kind} name `{name}`")));
        }
        Ok(())
    }
}

/// The network's name: the file's, else `default_name`.
fn network_name(name: Option<String>, default_name: &str) -> String {
    name.unwrap_or_else(|| default_name.to_string())
}

/// A bar's `(com, mass, inertia)`, each the file's or its default for a
/// bar of `length`: com at the middle, 1 kg, inertia `m a²/12`.
fn inertials(
    length: f64,
    com: Option<f64>,
    mass: Option<f64>,
    inertia: Option<f64>,
) -> (f64, f64, f64) {
    let mass = mass.unwrap_or(1.0);
    (
        com.unwrap_or(length / 2.0),
        mass,
        inertia.unwrap_or(mass * length * length / 12.0),
    )
}

/// `along` / `along_fraction` of a node on a bar (exactly one of them).
fn along_of(
    ctx: &Ctx,
    i: usize,
    nd: &NodeFile,
    bar: &Spanned<String>,
) -> Result<Along, NetworkError> {
    match (nd.along, nd.along_fraction) {
        (Some(v), None) => Ok(Along::Metres(v)),
        (None, Some(f)) => Ok(Along::Fraction(f)),
        (None, None) => Err(ctx.invalid(
            ctx.at(bar),
            format!(
                "nodes[{i}] (`{}`): a node on a bar needs `along` (m) or `along_fraction`",
                nd.name
            ),
        )),
        (Some(_), Some(_)) => Err(ctx.invalid(
            ctx.at(bar),
            format!(
                "nodes[{i}] (`{}`): give `along` or `along_fraction`, not both",
                nd.name
            ),
        )),
    }
}

/// Resolves a network argument of either kind: a built-in name (planar or
/// 3-D) or a path to a TOML file. A relative path is relative to `base_dir`
/// when one is given (a study's directory: the same study reads the same
/// file wherever it is run), else to the current directory.
pub fn resolve_any(
    spec: &str,
    base_dir: Option<&std::path::Path>,
) -> Result<AnyNetwork, NetworkError> {
    resolve_any_file(spec, base_dir).map(|(net, _)| net)
}

/// Whether `p` names a CASPR model: a folder (holding `NAME_bodies.xml`
/// and `NAME_cables.xml`) or a `*_bodies.xml` file.
pub fn is_caspr(p: &std::path::Path) -> bool {
    p.is_dir()
        || p.file_name()
            .is_some_and(|n| n.to_string_lossy().ends_with("_bodies.xml"))
}

/// A network argument of any kind, with the files it was read from (none
/// for a built-in; the bodies and cables files of a CASPR model):
/// [`resolve_any_file`], and for a CASPR model (a folder or a
/// `*_bodies.xml` file, [`is_caspr`]) its cable set `cable_set` (`None`:
/// the cables file's default). A cable set for another kind of network is
/// an error.
pub fn resolve_network(
    spec: &str,
    base_dir: Option<&std::path::Path>,
    cable_set: Option<&str>,
) -> Result<(AnyNetwork, Vec<std::path::PathBuf>), NetworkError> {
    let builtin =
        super::builtin::by_name(spec).is_some() || super::spatial::by_name(spec).is_some();
    let p = std::path::Path::new(spec);
    let p = match base_dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    };
    if !builtin && is_caspr(&p) {
        let net =
            super::bodies::BodyNetwork::load(&p, cable_set).map_err(|e| NetworkError::Caspr {
                path: p.display().to_string(),
                message: e.to_string(),
            })?;
        let cables =
            taut_multibody::cables_beside(&net.source).map_err(|e| NetworkError::Caspr {
                path: p.display().to_string(),
                message: e.to_string(),
            })?;
        let files = vec![net.source.clone(), cables];
        return Ok((net.into(), files));
    }
    if let Some(set) = cable_set {
        return Err(NetworkError::WrongKind(format!(
            "cable set `{set}` given for `{spec}`, which is not a CASPR model (a folder with NAME_bodies.xml and NAME_cables.xml, or a *_bodies.xml file)"
        )));
    }
    resolve_any_file(spec, base_dir).map(|(net, read)| (net, read.into_iter().collect()))
}

/// [`resolve_any`], also returning the file it read (`None` for a built-in).
/// A CASPR model is read with its default cable set ([`resolve_network`]).
pub fn resolve_any_file(
    spec: &str,
    base_dir: Option<&std::path::Path>,
) -> Result<(AnyNetwork, Option<std::path::PathBuf>), NetworkError> {
    if let Some(net) = super::builtin::by_name(spec) {
        return Ok((net.into(), None));
    }
    if let Some(net) = super::spatial::by_name(spec) {
        return Ok((net.into(), None));
    }
    let p = std::path::Path::new(spec);
    let p = match base_dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    };
    if is_caspr(&p) {
        return resolve_network(spec, base_dir, None)
            .map(|(net, files)| (net, files.into_iter().next()));
    }
    if !p.exists() && !spec.ends_with(".toml") {
        let mut names = super::builtin::names();
        names.extend(super::spatial::SPATIAL_PLANTS.iter().map(|(n, _)| *n));
        let hint = crate::util::nearest(spec, names.iter().copied())
            .map(|n| format!("; did you mean `{n}`?"))
            .unwrap_or_default();
        return Err(NetworkError::Parse {
            path: spec.to_string(),
            message: format!(
                "not a built-in network ({}) and not a file{hint}",
                names.join(", ")
            ),
        });
    }
    load_any(&p).map(|n| (n, Some(p)))
}
