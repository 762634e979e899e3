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
        (false, true) => planar(file, &ctx, default_name, default_yield).map(AnyNetwork::Planar),
        (true, false) => spatial(file, &ctx, default_name, default_yield).map(AnyNetwork::Spatial),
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

/// The planar side of [`parse_any`]: `[[chains]]` of bars, nodes on the
/// base (`[x, y]`) or on a bar, straight or pulley tendons.
fn planar(
    file: NetworkFile,
    ctx: &Ctx,
    default_name: &str,
    default_yield: f64,
) -> Result<Network, NetworkError> {
    let mut unique = Unique::default();
    let chains = planar_chains(&file.chains, ctx, &mut unique)?;
    let nodes = planar_nodes(&file.nodes, &chains, ctx, &mut unique)?;
    let tendons = planar_tendons(&file, &chains, &nodes, ctx, &mut unique, default_yield)?;
    let net = Network {
        name: network_name(file.name, default_name),
        chains,
        nodes,
        tendons,
    };
    net.validate()
        .map_err(|m| ctx.invalid(None, m.to_string()))?;
    Ok(net)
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

/// The planar chains and their bars, in file order.
fn planar_chains(
    files: &[ChainFile],
    ctx: &Ctx,
    unique: &mut Unique,
) -> Result<Vec<Chain>, NetworkError> {
    let mut chains = Vec::new();
    for (ci, c) in files.iter().enumerate() {
        unique.check(ctx, "chain", &c.name)?;
        let mut bars = Vec::new();
        for (bi, b) in c.bars.iter().enumerate() {
            unique.check(ctx, "bar", &b.name)?;
            if !(b.length.is_finite() && b.length > 0.0) {
                return Err(ctx.invalid(
                    None,
                    format!(
                        "chains[{ci}].bars[{bi}].length: must be > 0, got {}",
                        b.length
                    ),
                ));
            }
            let (com, mass, inertia) = inertials(b.length, b.com, b.mass, b.inertia);
            bars.push(Bar {
                name: b.name.clone(),
                length: b.length,
                com,
                mass,
                inertia,
            });
        }
        chains.push(Chain {
            name: c.name.clone(),
            base: c.base,
            bars,
            layer: c.layer.unwrap_or(0),
        });
    }
    Ok(chains)
}

/// The planar nodes, in file order.
fn planar_nodes(
    files: &[NodeFile],
    chains: &[Chain],
    ctx: &Ctx,
    unique: &mut Unique,
) -> Result<Vec<Node>, NetworkError> {
    let mut nodes = Vec::new();
    for (i, nd) in files.iter().enumerate() {
        unique.check(ctx, "node", &nd.name)?;
        nodes.push(Node {
            name: nd.name.clone(),
            at: planar_node_at(ctx, i, nd, chains)?,
        });
    }
    Ok(nodes)
}

/// Where planar node `i` sits: on the base or on a bar of `chains`.
fn planar_node_at(
    ctx: &Ctx,
    i: usize,
    nd: &NodeFile,
    chains: &[Chain],
) -> Result<NodeAt, NetworkError> {
    match (&nd.base, &nd.bar) {
        (Some(p), None) => {
            if p.get_ref().len() != 2 {
                return Err(ctx.invalid(
                    ctx.at(p),
                    format!(
                        "nodes[{i}].base: a planar node has [x, y], got {} numbers",
                        p.get_ref().len()
                    ),
                ));
            }
            let p = p.get_ref();
            if nd.along.is_some() || nd.along_fraction.is_some() || nd.across.is_some() {
                return Err(ctx.invalid(
                    None,
                    format!("nodes[{i}] (`{}`): `along`/`across` belong to nodes on a bar, not base nodes", nd.name),
                ));
            }
            Ok(NodeAt::Base { x: p[0], y: p[1] })
        }
        (None, Some(bar)) => {
            let found = chains.iter().enumerate().find_map(|(ci, c)| {
                c.bars
                    .iter()
                    .position(|b| b.name == *bar.get_ref())
                    .map(|bi| (ci, bi))
            });
            let (chain, bi) = found.ok_or_else(|| {
                let names = chains
                    .iter()
                    .flat_map(|c| c.bars.iter().map(|b| b.name.as_str()));
                no_bar(ctx, i, bar, names)
            })?;
            let along = along_of(ctx, i, nd, bar)?;
            Ok(NodeAt::Bar {
                chain,
                bar: bi,
                along,
                across: nd.across.unwrap_or(0.0),
            })
        }
        _ => Err(ctx.invalid(
            None,
            format!(
                "nodes[{i}] (`{}`): give exactly one of `base = [x, y]` or `bar = \"NAME\"`",
                nd.name
            ),
        )),
    }
}

/// `nodes[i].bar` names no bar of `names`.
fn no_bar<'a>(
    ctx: &Ctx,
    i: usize,
    bar: &Spanned<String>,
    names: impl Iterator<Item = &'a str>,
) -> NetworkError {
    let names: Vec<&str> = names.collect();
    ctx.invalid(
        ctx.at(bar),
        format!(
            "nodes[{i}].bar: no bar named `{}` (bars: {})",
            bar.get_ref(),
            names.join(", ")
        ),
    )
}

/// The node indices of straight tendon `i` from `a` to `b`, two distinct
/// nodes of `names`.
fn straight_ends(
    ctx: &Ctx,
    names: &[&str],
    i: usize,
    a: &Spanned<String>,
    b: &Spanned<String>,
) -> Result<(usize, usize), NetworkError> {
    let from = ctx.node(names, "from", i, a)?;
    let to = ctx.node(names, "to", i, b)?;
    if from == to {
        return Err(ctx.invalid(
            ctx.at(b),
            format!(
                "tendons[{i}].to: same node as `from` (`{}`), a zero-length tendon",
                b.get_ref()
            ),
        ));
    }
    Ok((from, to))
}

/// The planar tendons, in file order.
fn planar_tendons(
    file: &NetworkFile,
    chains: &[Chain],
    nodes: &[Node],
    ctx: &Ctx,
    unique: &mut Unique,
    default_yield: f64,
) -> Result<Vec<Tendon>, NetworkError> {
    let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
    let mut tendons = Vec::new();
    for (i, t) in file.tendons.iter().enumerate() {
        unique.check(ctx, "tendon", &t.name)?;
        let kind = planar_tendon_kind(ctx, i, t, chains, &names)?;
        let yield_force = ctx.tendon_yield(i, t, default_yield)?;
        tendons.push(Tendon {
            name: t.name.clone(),
            kind,
            yield_force,
            layer: t.layer.as_ref().map_or(0, |l| *l.get_ref()),
        });
    }
    Ok(tendons)
}

/// Planar tendon `i`: straight between two of the nodes `names`, or a
/// pulley routing along one of `chains`.
fn planar_tendon_kind(
    ctx: &Ctx,
    i: usize,
    t: &TendonFile,
    chains: &[Chain],
    names: &[&str],
) -> Result<TendonKind, NetworkError> {
    match (&t.from, &t.to, &t.chain, &t.radii) {
        (Some(a), Some(b), None, None) => {
            let (from, to) = straight_ends(ctx, names, i, a, b)?;
            Ok(TendonKind::Straight { from, to })
        }
        (None, None, Some(c), Some(radii)) => {
            let chain = chains
                .iter()
                .position(|ch| ch.name == *c.get_ref())
                .ok_or_else(|| {
                    ctx.invalid(
                        ctx.at(c),
                        format!("tendons[{i}].chain: no chain named `{}`", c.get_ref()),
                    )
                })?;
            if radii.len() != chains[chain].bars.len() {
                return Err(ctx.invalid(
                    ctx.at(c),
                    format!(
                        "tendons[{i}].radii: {} entries, chain `{}` has {} joints",
                        radii.len(),
                        c.get_ref(),
                        chains[chain].bars.len()
                    ),
                ));
            }
            Ok(TendonKind::Pulley {
                chain,
                radii: radii.clone(),
            })
        }
        _ => Err(ctx.invalid(
            None,
            format!(
                "tendons[{i}] (`{}`): a tendon is either straight (`from` and `to`) or a pulley (`chain` and `radii`)",
                t.name
            ),
        )),
    }
}

/// The 3-D side of [`parse_any`]: `[[bars]]` with their home-pose ends,
/// nodes on the base (`[x, y, z]`) or on a bar's axis, straight tendons.
fn spatial(
    file: NetworkFile,
    ctx: &Ctx,
    default_name: &str,
    default_yield: f64,
) -> Result<SpatialNetwork, NetworkError> {
    let mut unique = Unique::default();
    let mut bars = Vec::new();
    let mut home = Vec::new();
    for (bi, b) in file.bars.iter().enumerate() {
        unique.check(ctx, "bar", &b.name)?;
        bars.push(spatial_bar(ctx, bi, b, &mut home)?);
    }
    let nodes = spatial_nodes(&file.nodes, &bars, ctx, &mut unique)?;
    let tendons = spatial_tendons(&file, &nodes, ctx, &mut unique, default_yield)?;
    let net = SpatialNetwork {
        name: network_name(file.name, default_name),
        bars,
        nodes,
        tendons,
        home: Some(home),
    };
    net.validate()
        .map_err(|m| ctx.invalid(None, m.to_string()))?;
    Ok(net)
}

/// 3-D bar `bi` from its home-pose ends; appends its home coordinates
/// (`θ, φ` for a pinned bar, its centre of mass and `θ, φ` for a free one)
/// to `home`.
fn spatial_bar(
    ctx: &Ctx,
    bi: usize,
    b: &Bar3File,
    home: &mut Vec<f64>,
) -> Result<SpatialBar, NetworkError> {
    let [e0, e1] = *b.ends.get_ref();
    if !e0.iter().chain(&e1).all(|v| v.is_finite()) {
        return Err(ctx.invalid(ctx.at(&b.ends), format!("bars[{bi}].ends: must be finite")));
    }
    let d = [e1[0] - e0[0], e1[1] - e0[1], e1[2] - e0[2]];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !(len > 0.0) {
        return Err(ctx.invalid(
            ctx.at(&b.ends),
            format!("bars[{bi}].ends: the two ends of `{}` coincide", b.name),
        ));
    }
    let length = match b.length {
        Some(l) if (l - len).abs() > 1e-6 * len => {
            return Err(ctx.invalid(
                ctx.at(&b.ends),
                format!("bars[{bi}].length = {l} but its ends are {len} apart"),
            ))
        }
        Some(l) => l,
        None => len,
    };
    let (com, mass, inertia) = inertials(length, b.com, b.mass, b.inertia);
    let (theta, phi) =
        super::spatial::angles(glam::DVec3::from_array(e0), glam::DVec3::from_array(e1));
    let mount = match b.mount.get_ref().as_str() {
        "pinned" => {
            home.extend([theta, phi]);
            Mount::Pinned { pivot: e0 }
        }
        "free" => {
            let c: Vec<f64> = (0..3).map(|k| e0[k] + com * d[k] / len).collect();
            home.extend([c[0], c[1], c[2], theta, phi]);
            Mount::Free
        }
        other => {
            return Err(ctx.invalid(
                ctx.at(&b.mount),
                format!("bars[{bi}].mount: `{other}` is not `pinned` or `free`"),
            ))
        }
    };
    Ok(SpatialBar {
        name: b.name.clone(),
        mount,
        length,
        com,
        mass,
        inertia,
    })
}

/// The 3-D nodes, in file order.
fn spatial_nodes(
    files: &[NodeFile],
    bars: &[SpatialBar],
    ctx: &Ctx,
    unique: &mut Unique,
) -> Result<Vec<SpatialNode>, NetworkError> {
    let mut nodes = Vec::new();
    for (i, nd) in files.iter().enumerate() {
        unique.check(ctx, "node", &nd.name)?;
        nodes.push(SpatialNode {
            name: nd.name.clone(),
            at: spatial_node_at(ctx, i, nd, bars)?,
        });
    }
    Ok(nodes)
}

/// Where 3-D node `i` sits: on the base or on the axis of one of `bars`.
fn spatial_node_at(
    ctx: &Ctx,
    i: usize,
    nd: &NodeFile,
    bars: &[SpatialBar],
) -> Result<SpatialNodeAt, NetworkError> {
    if nd.across.is_some() {
        return Err(ctx.invalid(
            None,
            format!(
                "nodes[{i}] (`{}`): 3-D nodes sit on a bar's axis; `across` is planar only",
                nd.name
            ),
        ));
    }
    match (&nd.base, &nd.bar) {
        (Some(p), None) => {
            let v = p.get_ref();
            if v.len() != 3 {
                return Err(ctx.invalid(
                    ctx.at(p),
                    format!(
                        "nodes[{i}].base: a 3-D node has [x, y, z], got {} numbers",
                        v.len()
                    ),
                ));
            }
            if nd.along.is_some() || nd.along_fraction.is_some() {
                return Err(ctx.invalid(
                    ctx.at(p),
                    format!(
                        "nodes[{i}] (`{}`): `along` belongs to nodes on a bar, not base nodes",
                        nd.name
                    ),
                ));
            }
            Ok(SpatialNodeAt::Base([v[0], v[1], v[2]]))
        }
        (None, Some(bar)) => {
            let b = bars
                .iter()
                .position(|b| b.name == *bar.get_ref())
                .ok_or_else(|| no_bar(ctx, i, bar, bars.iter().map(|b| b.name.as_str())))?;
            Ok(SpatialNodeAt::Bar {
                bar: b,
                along: along_of(ctx, i, nd, bar)?,
            })
        }
        _ => Err(ctx.invalid(
            None,
            format!(
                "nodes[{i}] (`{}`): give exactly one of `base = [x, y, z]` or `bar = \"NAME\"`",
                nd.name
            ),
        )),
    }
}

/// The 3-D tendons (straight only), in file order.
fn spatial_tendons(
    file: &NetworkFile,
    nodes: &[SpatialNode],
    ctx: &Ctx,
    unique: &mut Unique,
    default_yield: f64,
) -> Result<Vec<SpatialTendon>, NetworkError> {
    let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
    let mut tendons = Vec::new();
    for (i, t) in file.tendons.iter().enumerate() {
        unique.check(ctx, "tendon", &t.name)?;
        if let Some(l) = &t.layer {
            return Err(ctx.invalid(
                ctx.at(l),
                format!("tendons[{i}] (`{}`): `layer` is for planar networks; 3-D interference is decided by distances", t.name),
            ));
        }
        let (Some(a), Some(b), None, None) = (&t.from, &t.to, &t.chain, &t.radii) else {
            return Err(ctx.invalid(
                None,
                format!("tendons[{i}] (`{}`): a 3-D tendon is straight, `from` and `to` (pulley routings are planar)", t.name),
            ));
        };
        let (from, to) = straight_ends(ctx, &names, i, a, b)?;
        tendons.push(SpatialTendon {
            name: t.name.clone(),
            from,
            to,
            yield_force: ctx.tendon_yield(i, t, default_yield)?,
        });
    }
    Ok(tendons)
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

/// Writes a network back as TOML in the file shape above (for `taut plants --toml`).
/// Names are written by [`toml_string`] (Rust's `{:?}` escapes some
/// characters in a form TOML does not read, e.g. `\u{301}`).
pub fn to_toml(net: &Network) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let fy = net
        .tendons
        .first()
        .map(|t| t.yield_force)
        .unwrap_or(DEFAULT_YIELD);
    let _ = writeln!(s, "name = {}\nyield = {fy:?}\n", toml_string(&net.name));
    for c in &net.chains {
        let _ = writeln!(
            s,
            "[[chains]]\nname = {}\nbase = [{:?}, {:?}]",
            toml_string(&c.name),
            c.base[0],
            c.base[1]
        );
        if c.layer != 0 {
            let _ = writeln!(s, "layer = {}", c.layer);
        }
        for b in &c.bars {
            let _ = writeln!(
                s,
                "[[chains.bars]]\nname = {}\nlength = {:?}\ncom = {:?}\nmass = {:?}\ninertia = {:?}",
                toml_string(&b.name), b.length, b.com, b.mass, b.inertia
            );
        }
        s.push('\n');
    }
    for nd in &net.nodes {
        let _ = writeln!(s, "[[nodes]]\nname = {}", toml_string(&nd.name));
        match &nd.at {
            NodeAt::Base { x, y } => {
                let _ = writeln!(s, "base = [{x:?}, {y:?}]");
            }
            NodeAt::Bar {
                chain,
                bar,
                along,
                across,
            } => {
                let _ = writeln!(
                    s,
                    "bar = {}",
                    toml_string(&net.chains[*chain].bars[*bar].name)
                );
                let _ = match along {
                    Along::Metres(v) => writeln!(s, "along = {v:?}"),
                    Along::Fraction(f) => writeln!(s, "along_fraction = {f:?}"),
                };
                let _ = writeln!(s, "across = {across:?}");
            }
        }
        s.push('\n');
    }
    for t in &net.tendons {
        let _ = writeln!(s, "[[tendons]]\nname = {}", toml_string(&t.name));
        match &t.kind {
            TendonKind::Straight { from, to } => {
                let _ = writeln!(
                    s,
                    "from = {}\nto = {}",
                    toml_string(&net.nodes[*from].name),
                    toml_string(&net.nodes[*to].name)
                );
            }
            TendonKind::Pulley { chain, radii } => {
                let r: Vec<String> = radii.iter().map(|r| format!("{r:?}")).collect();
                let _ = writeln!(
                    s,
                    "chain = {}\nradii = [{}]",
                    toml_string(&net.chains[*chain].name),
                    r.join(", ")
                );
            }
        }
        if t.layer != 0 {
            let _ = writeln!(s, "layer = {}", t.layer);
        }
        let _ = writeln!(s, "yield = {:?}\n", t.yield_force);
    }
    s
}

/// Writes a network of either kind as TOML ([`to_toml`], [`spatial_to_toml`]).
pub fn any_to_toml(net: &AnyNetwork) -> Result<String, ModelError> {
    match net {
        AnyNetwork::Planar(n) => Ok(to_toml(n)),
        AnyNetwork::Spatial(n) => spatial_to_toml(n),
        AnyNetwork::Bodies(n) => super::bodies_file::to_toml(n)
            .map_err(|e| ModelError::Bodies(format!("`{}`: {e}", n.name))),
    }
}

/// Writes a 3-D network as TOML: bars by their ends in the home pose (an
/// error when the network has none), base nodes, nodes on bars, tendons.
pub fn spatial_to_toml(net: &SpatialNetwork) -> Result<String, ModelError> {
    use std::fmt::Write;
    let home = net
        .home
        .as_ref()
        .ok_or_else(|| ModelError::NoHomePose(net.name.clone()))?;
    let ends = net.bar_endpoints(home);
    let fy = net
        .tendons
        .first()
        .map(|t| t.yield_force)
        .unwrap_or(DEFAULT_YIELD);
    let mut s = String::new();
    let _ = writeln!(s, "name = {}\nyield = {fy:?}\n", toml_string(&net.name));
    let p = |v: glam::DVec3| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z);
    for (b, e) in net.bars.iter().zip(&ends) {
        let mount = match b.mount {
            Mount::Pinned { .. } => "pinned",
            Mount::Free => "free",
        };
        let _ = writeln!(
            s,
            "[[bars]]\nname = {}\nmount = {mount:?}\nends = [{}, {}]\nlength = {:?}\ncom = {:?}\nmass = {:?}\ninertia = {:?}\n",
            toml_string(&b.name),
            p(e[0]),
            p(e[1]),
            b.length,
            b.com,
            b.mass,
            b.inertia
        );
    }
    for nd in &net.nodes {
        let _ = writeln!(s, "[[nodes]]\nname = {}", toml_string(&nd.name));
        let _ = match nd.at {
            SpatialNodeAt::Base(v) => writeln!(s, "base = {}", p(glam::DVec3::from_array(v))),
            SpatialNodeAt::Bar { bar, along } => {
                let _ = writeln!(s, "bar = {}", toml_string(&net.bars[bar].name));
                match along {
                    Along::Metres(v) => writeln!(s, "along = {v:?}"),
                    Along::Fraction(f) => writeln!(s, "along_fraction = {f:?}"),
                }
            }
        };
        s.push('\n');
    }
    for t in &net.tendons {
        let _ = writeln!(
            s,
            "[[tendons]]\nname = {}\nfrom = {}\nto = {}\nyield = {:?}\n",
            toml_string(&t.name),
            toml_string(&net.nodes[t.from].name),
            toml_string(&net.nodes[t.to].name),
            t.yield_force
        );
    }
    Ok(s)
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
