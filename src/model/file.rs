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

use super::{Along, Bar, Chain, Network, Node, NodeAt, Tendon, TendonKind};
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
    pub chains: Vec<ChainFile>,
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeFile {
    pub name: String,
    pub base: Option<[f64; 2]>,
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

/// Reads and validates a network TOML file.
pub fn load_network(path: &std::path::Path) -> Result<Network, NetworkError> {
    let src = std::fs::read_to_string(path).map_err(|source| NetworkError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let default_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "network".into());
    parse_network(&src, &path.display().to_string(), &default_name)
}

/// Parses network TOML text; `origin` names it in messages.
pub fn parse_network(src: &str, origin: &str, default_name: &str) -> Result<Network, NetworkError> {
    let file: NetworkFile = toml::from_str(src).map_err(|e| NetworkError::Parse {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    let invalid = |line: Option<usize>, message: String| NetworkError::Invalid {
        path: origin.to_string(),
        line,
        message,
    };
    let default_yield = file.yield_force.unwrap_or(DEFAULT_YIELD);
    if !(default_yield.is_finite() && default_yield > 0.0) {
        return Err(invalid(
            None,
            format!("`yield` must be > 0, got {default_yield}"),
        ));
    }

    let mut seen = std::collections::HashSet::new();
    let mut unique = |kind: &str, name: &str| -> Result<(), NetworkError> {
        if !seen.insert(format!("{kind}:{name}")) {
            return Err(invalid(None, format!("duplicate {kind} name `{name}`")));
        }
        Ok(())
    };

    let mut chains = Vec::new();
    for (ci, c) in file.chains.iter().enumerate() {
        unique("chain", &c.name)?;
        let mut bars = Vec::new();
        for (bi, b) in c.bars.iter().enumerate() {
            unique("bar", &b.name)?;
            if !(b.length.is_finite() && b.length > 0.0) {
                return Err(invalid(
                    None,
                    format!(
                        "chains[{ci}].bars[{bi}].length: must be > 0, got {}",
                        b.length
                    ),
                ));
            }
            let mass = b.mass.unwrap_or(1.0);
            bars.push(Bar {
                name: b.name.clone(),
                length: b.length,
                com: b.com.unwrap_or(b.length / 2.0),
                mass,
                inertia: b.inertia.unwrap_or(mass * b.length * b.length / 12.0),
            });
        }
        chains.push(Chain {
            name: c.name.clone(),
            base: c.base,
            bars,
        });
    }
    let find_bar = |name: &str| {
        chains.iter().enumerate().find_map(|(ci, c)| {
            c.bars
                .iter()
                .position(|b| b.name == name)
                .map(|bi| (ci, bi))
        })
    };

    let mut nodes = Vec::new();
    for (i, nd) in file.nodes.iter().enumerate() {
        unique("node", &nd.name)?;
        let at = match (&nd.base, &nd.bar) {
            (Some(p), None) => {
                if nd.along.is_some() || nd.along_fraction.is_some() || nd.across.is_some() {
                    return Err(invalid(
                        None,
                        format!("nodes[{i}] (`{}`): `along`/`across` belong to nodes on a bar, not base nodes", nd.name),
                    ));
                }
                NodeAt::Base { x: p[0], y: p[1] }
            }
            (None, Some(bar)) => {
                let (chain, bi) = find_bar(bar.get_ref()).ok_or_else(|| {
                    let names: Vec<&str> = chains
                        .iter()
                        .flat_map(|c| c.bars.iter().map(|b| b.name.as_str()))
                        .collect();
                    invalid(
                        Some(line_of(src, bar.span().start)),
                        format!(
                            "nodes[{i}].bar: no bar named `{}` (bars: {})",
                            bar.get_ref(),
                            names.join(", ")
                        ),
                    )
                })?;
                let along = match (nd.along, nd.along_fraction) {
                    (Some(v), None) => Along::Metres(v),
                    (None, Some(f)) => Along::Fraction(f),
                    (None, None) => {
                        return Err(invalid(
                            Some(line_of(src, bar.span().start)),
                            format!("nodes[{i}] (`{}`): a node on a bar needs `along` (m) or `along_fraction`", nd.name),
                        ))
                    }
                    (Some(_), Some(_)) => {
                        return Err(invalid(
                            Some(line_of(src, bar.span().start)),
                            format!("nodes[{i}] (`{}`): give `along` or `along_fraction`, not both", nd.name),
                        ))
                    }
                };
                NodeAt::Bar {
                    chain,
                    bar: bi,
                    along,
                    across: nd.across.unwrap_or(0.0),
                }
            }
            _ => {
                return Err(invalid(
                    None,
                    format!(
                    "nodes[{i}] (`{}`): give exactly one of `base = [x, y]` or `bar = \"NAME\"`",
                    nd.name
                ),
                ))
            }
        };
        nodes.push(Node {
            name: nd.name.clone(),
            at,
        });
    }

    let node_index = |field: &str, i: usize, s: &Spanned<String>| {
        nodes
            .iter()
            .position(|n| n.name == *s.get_ref())
            .ok_or_else(|| {
                let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
                let hint = crate::util::nearest(s.get_ref(), names.iter().copied())
                    .map(|n| format!("; did you mean `{n}`?"))
                    .unwrap_or_default();
                invalid(
                    Some(line_of(src, s.span().start)),
                    format!(
                        "tendons[{i}].{field}: no node named `{}` (nodes: {}){hint}",
                        s.get_ref(),
                        names.join(", ")
                    ),
                )
            })
    };

    let mut tendons = Vec::new();
    for (i, t) in file.tendons.iter().enumerate() {
        unique("tendon", &t.name)?;
        let kind = match (&t.from, &t.to, &t.chain, &t.radii) {
            (Some(a), Some(b), None, None) => {
                let from = node_index("from", i, a)?;
                let to = node_index("to", i, b)?;
                if from == to {
                    return Err(invalid(
                        Some(line_of(src, b.span().start)),
                        format!("tendons[{i}].to: same node as `from` (`{}`), a zero-length tendon", b.get_ref()),
                    ));
                }
                TendonKind::Straight { from, to }
            }
            (None, None, Some(c), Some(radii)) => {
                let chain = chains.iter().position(|ch| ch.name == *c.get_ref()).ok_or_else(|| {
                    invalid(
                        Some(line_of(src, c.span().start)),
                        format!("tendons[{i}].chain: no chain named `{}`", c.get_ref()),
                    )
                })?;
                if radii.len() != chains[chain].bars.len() {
                    return Err(invalid(
                        Some(line_of(src, c.span().start)),
                        format!(
                            "tendons[{i}].radii: {} entries, chain `{}` has {} joints",
                            radii.len(),
                            c.get_ref(),
                            chains[chain].bars.len()
                        ),
                    ));
                }
                TendonKind::Pulley {
                    chain,
                    radii: radii.clone(),
                }
            }
            _ => {
                return Err(invalid(
                    None,
                    format!(
                        "tendons[{i}] (`{}`): a tendon is either straight (`from` and `to`) or a pulley (`chain` and `radii`)",
                        t.name
                    ),
                ))
            }
        };
        let yield_force = match &t.yield_force {
            Some(y) => {
                let v = *y.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(invalid(
                        Some(line_of(src, y.span().start)),
                        format!("tendons[{i}].yield: must be > 0, got {v}"),
                    ));
                }
                v
            }
            None => default_yield,
        };
        tendons.push(Tendon {
            name: t.name.clone(),
            kind,
            yield_force,
        });
    }

    let net = Network {
        name: file.name.unwrap_or_else(|| default_name.to_string()),
        chains,
        nodes,
        tendons,
    };
    net.validate().map_err(|m| invalid(None, m))?;
    Ok(net)
}

/// Writes a network back as TOML in the file shape above (for `taut plants --toml`).
pub fn to_toml(net: &Network) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let fy = net
        .tendons
        .first()
        .map(|t| t.yield_force)
        .unwrap_or(DEFAULT_YIELD);
    let _ = writeln!(s, "name = {:?}\nyield = {fy:?}\n", net.name);
    for c in &net.chains {
        let _ = writeln!(
            s,
            "[[chains]]\nname = {:?}\nbase = [{:?}, {:?}]",
            c.name, c.base[0], c.base[1]
        );
        for b in &c.bars {
            let _ = writeln!(
                s,
                "[[chains.bars]]\nname = {:?}\nlength = {:?}\ncom = {:?}\nmass = {:?}\ninertia = {:?}",
                b.name, b.length, b.com, b.mass, b.inertia
            );
        }
        s.push('\n');
    }
    for nd in &net.nodes {
        let _ = writeln!(s, "[[nodes]]\nname = {:?}", nd.name);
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
                let _ = writeln!(s, "bar = {:?}", net.chains[*chain].bars[*bar].name);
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
        let _ = writeln!(s, "[[tendons]]\nname = {:?}", t.name);
        match &t.kind {
            TendonKind::Straight { from, to } => {
                let _ = writeln!(
                    s,
                    "from = {:?}\nto = {:?}",
                    net.nodes[*from].name, net.nodes[*to].name
                );
            }
            TendonKind::Pulley { chain, radii } => {
                let r: Vec<String> = radii.iter().map(|r| format!("{r:?}")).collect();
                let _ = writeln!(
                    s,
                    "chain = {:?}\nradii = [{}]",
                    net.chains[*chain].name,
                    r.join(", ")
                );
            }
        }
        let _ = writeln!(s, "yield = {:?}\n", t.yield_force);
    }
    s
}

/// Resolves a network argument: a built-in name or a path to a TOML file.
pub fn resolve_network(
    spec: &str,
    base_dir: Option<&std::path::Path>,
) -> Result<Network, NetworkError> {
    if let Some(net) = super::builtin::by_name(spec) {
        return Ok(net);
    }
    if super::spatial::by_name(spec).is_some() {
        return Err(NetworkError::Parse {
            path: spec.to_string(),
            message: "a 3-D network: only `taut eval` and `taut plants` take 3-D networks so far \
                      (studies, plots and mintime are planar)"
                .into(),
        });
    }
    let p = std::path::Path::new(spec);
    let p = match base_dir {
        Some(d) if p.is_relative() && !p.exists() => d.join(p),
        _ => p.to_path_buf(),
    };
    if !p.exists() && !spec.ends_with(".toml") {
        let names = super::builtin::names();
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
    load_network(&p)
}
