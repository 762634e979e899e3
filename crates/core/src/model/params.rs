//! Named model parameters a study axis can drive.
//!
//! Paths (names are the network's own):
//! - `bar.NAME.length`, `bar.NAME.com`, `bar.NAME.mass`
//! - `node.NAME.x`, `node.NAME.y`: world coordinates of a base node; for a
//!   node on a bar, `x` is its `along` value (metres, or a fraction of the
//!   length when the node was given by `along_fraction`) and `y` its `across`.
//! - `chain.NAME.x`, `chain.NAME.y`: the chain's base pivot (an anchor).
//! - `tendon.NAME.yield`, and `yield` for every tendon at once.
//! - `tendon.NAME.radius`: every non-zero pulley radius of a pulley tendon
//!   becomes the value times its original sign; `tendon.NAME.radius.J`: the signed radius at joint `J`.
//!
//! 3-D networks ([`SpatialNetwork`]):
//! - `bar.NAME.length`, `bar.NAME.com`, `bar.NAME.mass`;
//! - `bar.NAME.x`, `.y`, `.z`: the pivot of a pinned bar;
//! - `node.NAME.x`, `.y`, `.z`: a base node's coordinates; for a node on a
//!   bar, `x` is its `along` value (as for planar nodes);
//! - `tendon.NAME.yield` and `yield`.
//!
//! Multibody models (CASPR's): `yield` (every cable's `f_max`),
//! `tendon.CABLE.yield` (one cable's `f_max`), `tendon.CABLE.min` (its `f_min`).
//!
//! The `_any` functions take either kind of network ([`AnyNetwork`]).

use super::spatial::{Mount, SpatialNetwork, SpatialNodeAt};
use super::units::Kind;
use super::{Along, AnyNetwork, ModelError, Network, NodeAt, TendonKind};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    BarLength(usize, usize),
    BarCom(usize, usize),
    BarMass(usize, usize),
    NodeX(usize),
    NodeY(usize),
    ChainX(usize),
    ChainY(usize),
    TendonYield(usize),
    AllYields,
    TendonRadius(usize),
    TendonRadiusAt(usize, usize),
    /// 3-D bar `b`'s length, centre of mass, mass.
    Bar3Length(usize),
    Bar3Com(usize),
    Bar3Mass(usize),
    /// Coordinate `c` (0 = x, 1 = y, 2 = z) of pinned 3-D bar `b`'s pivot.
    Pivot(usize, usize),
    /// Coordinate `c` of 3-D base node `i` (for a node on a bar: `c = 0`, its `along`).
    Node3(usize, usize),
    /// The lower end `f_min` of a multibody cable's force range.
    TendonMin(usize),
}

const XYZ: [&str; 3] = ["x", "y", "z"];

/// The error for `path`, naming nothing in `network`, with the nearest of `names`.
fn unknown(path: &str, network: &str, names: Vec<String>) -> ModelError {
    ModelError::UnknownParameter {
        path: path.to_string(),
        network: network.to_string(),
        suggestion: crate::util::nearest(path, names.iter().map(String::as_str))
            .map(|s| s.to_string()),
    }
}

impl Param {
    /// Every parameter path of `net`, in a stable order.
    pub fn all_names(net: &Network) -> Vec<String> {
        let mut v = vec!["yield".to_string()];
        for c in &net.chains {
            v.push(format!("chain.{}.x", c.name));
            v.push(format!("chain.{}.y", c.name));
            for b in &c.bars {
                for f in ["length", "com", "mass"] {
                    v.push(format!("bar.{}.{f}", b.name));
                }
            }
        }
        for nd in &net.nodes {
            v.push(format!("node.{}.x", nd.name));
            v.push(format!("node.{}.y", nd.name));
        }
        for t in &net.tendons {
            v.push(format!("tendon.{}.yield", t.name));
            if let TendonKind::Pulley { radii, .. } = &t.kind {
                v.push(format!("tendon.{}.radius", t.name));
                for j in 0..radii.len() {
                    v.push(format!("tendon.{}.radius.{j}", t.name));
                }
            }
        }
        v
    }

    /// Resolves a path against `net`; the error lists the nearest valid name.
    pub fn resolve(net: &Network, path: &str) -> Result<Param, ModelError> {
        Self::try_resolve(net, path).ok_or_else(|| unknown(path, &net.name, Self::all_names(net)))
    }

    /// Resolves a path, `None` when it names nothing in `net`.
    pub fn try_resolve(net: &Network, path: &str) -> Option<Param> {
        if path == "yield" {
            return Some(Param::AllYields);
        }
        let (kind, rest) = path.split_once('.')?;
        // Names may contain dots; the field is the last component (or the
        // last two for `radius.J`).
        let (name, field) = rest.rsplit_once('.')?;
        match kind {
            "bar" => {
                let (c, b) = net.find_bar(name)?;
                match field {
                    "length" => Some(Param::BarLength(c, b)),
                    "com" => Some(Param::BarCom(c, b)),
                    "mass" => Some(Param::BarMass(c, b)),
                    _ => None,
                }
            }
            "node" => {
                let i = net.find_node(name)?;
                match field {
                    "x" => Some(Param::NodeX(i)),
                    "y" => Some(Param::NodeY(i)),
                    _ => None,
                }
            }
            "chain" => {
                let c = net.find_chain(name)?;
                match field {
                    "x" => Some(Param::ChainX(c)),
                    "y" => Some(Param::ChainY(c)),
                    _ => None,
                }
            }
            "tendon" => {
                if let Some(j) = net.find_tendon(name) {
                    return match (field, &net.tendons[j].kind) {
                        ("yield", _) => Some(Param::TendonYield(j)),
                        ("radius", TendonKind::Pulley { .. }) => Some(Param::TendonRadius(j)),
                        _ => None,
                    };
                }
                // tendon.NAME.radius.J
                let (name, radius) = name.rsplit_once('.')?;
                let j = net.find_tendon(name)?;
                let k: usize = field.parse().ok()?;
                match (&net.tendons[j].kind, radius) {
                    (TendonKind::Pulley { radii, .. }, "radius") if k < radii.len() => {
                        Some(Param::TendonRadiusAt(j, k))
                    }
                    _ => None,
                }
            }
            _ => None,
        }
    }

    /// Sets the parameter to `v` in `net`.
    pub fn apply(self, net: &mut Network, v: f64) {
        match self {
            Param::BarLength(c, b) => net.chains[c].bars[b].length = v,
            Param::BarCom(c, b) => net.chains[c].bars[b].com = v,
            Param::BarMass(c, b) => net.chains[c].bars[b].mass = v,
            Param::NodeX(i) => match &mut net.nodes[i].at {
                NodeAt::Base { x, .. } => *x = v,
                NodeAt::Bar { along, .. } => match along {
                    Along::Metres(a) | Along::Fraction(a) => *a = v,
                },
            },
            Param::NodeY(i) => match &mut net.nodes[i].at {
                NodeAt::Base { y, .. } => *y = v,
                NodeAt::Bar { across, .. } => *across = v,
            },
            Param::ChainX(c) => net.chains[c].base[0] = v,
            Param::ChainY(c) => net.chains[c].base[1] = v,
            Param::TendonYield(j) => net.tendons[j].yield_force = v,
            Param::AllYields => net.set_uniform_yield(v),
            Param::TendonRadius(j) => {
                if let TendonKind::Pulley { radii, .. } = &mut net.tendons[j].kind {
                    for r in radii.iter_mut().filter(|r| **r != 0.0) {
                        *r = v * r.signum();
                    }
                }
            }
            Param::TendonRadiusAt(j, k) => {
                if let TendonKind::Pulley { radii, .. } = &mut net.tendons[j].kind {
                    radii[k] = v;
                }
            }
            Param::Bar3Length(_)
            | Param::Bar3Com(_)
            | Param::Bar3Mass(_)
            | Param::Pivot(..)
            | Param::Node3(..) => unreachable!("{self:?} is a 3-D parameter"),
            Param::TendonMin(_) => unreachable!("{self:?} is a multibody parameter"),
        }
    }
}

impl Param {
    /// Every parameter path of a 3-D network, in a stable order.
    pub fn all_names_spatial(net: &SpatialNetwork) -> Vec<String> {
        let mut v = vec!["yield".to_string()];
        for b in &net.bars {
            for f in ["length", "com", "mass"] {
                v.push(format!("bar.{}.{f}", b.name));
            }
            if matches!(b.mount, Mount::Pinned { .. }) {
                v.extend(XYZ.iter().map(|c| format!("bar.{}.{c}", b.name)));
            }
        }
        for nd in &net.nodes {
            match nd.at {
                SpatialNodeAt::Base(_) => {
                    v.extend(XYZ.iter().map(|c| format!("node.{}.{c}", nd.name)))
                }
                SpatialNodeAt::Bar { .. } => v.push(format!("node.{}.x", nd.name)),
            }
        }
        v.extend(
            net.tendons
                .iter()
                .map(|t| format!("tendon.{}.yield", t.name)),
        );
        v
    }

    /// Resolves a path against a 3-D network, `None` when it names nothing.
    pub fn try_resolve_spatial(net: &SpatialNetwork, path: &str) -> Option<Param> {
        if path == "yield" {
            return Some(Param::AllYields);
        }
        let (kind, rest) = path.split_once('.')?;
        let (name, field) = rest.rsplit_once('.')?;
        let axis = XYZ.iter().position(|c| *c == field);
        match kind {
            "bar" => {
                let b = net.find_bar(name)?;
                match (field, axis, &net.bars[b].mount) {
                    ("length", ..) => Some(Param::Bar3Length(b)),
                    ("com", ..) => Some(Param::Bar3Com(b)),
                    ("mass", ..) => Some(Param::Bar3Mass(b)),
                    (_, Some(c), Mount::Pinned { .. }) => Some(Param::Pivot(b, c)),
                    _ => None,
                }
            }
            "node" => {
                let i = net.find_node(name)?;
                match (&net.nodes[i].at, axis) {
                    (SpatialNodeAt::Base(_), Some(c))
                    | (SpatialNodeAt::Bar { .. }, Some(c @ 0)) => Some(Param::Node3(i, c)),
                    _ => None,
                }
            }
            "tendon" if field == "yield" => net.find_tendon(name).map(Param::TendonYield),
            _ => None,
        }
    }

    /// Sets the parameter to `v` in a 3-D network (one it was resolved against).
    pub fn apply_spatial(self, net: &mut SpatialNetwork, v: f64) {
        match self {
            Param::Bar3Length(b) => net.bars[b].length = v,
            Param::Bar3Com(b) => net.bars[b].com = v,
            Param::Bar3Mass(b) => net.bars[b].mass = v,
            Param::Pivot(b, c) => {
                if let Mount::Pinned { pivot } = &mut net.bars[b].mount {
                    pivot[c] = v;
                }
            }
            Param::Node3(i, c) => match &mut net.nodes[i].at {
                SpatialNodeAt::Base(p) => p[c] = v,
                SpatialNodeAt::Bar { along, .. } => match along {
                    Along::Metres(a) | Along::Fraction(a) => *a = v,
                },
            },
            Param::TendonYield(j) => net.tendons[j].yield_force = v,
            Param::AllYields => net.set_uniform_yield(v),
            other => unreachable!("{other:?} is a planar parameter"),
        }
    }

    pub fn all_names_any(net: &AnyNetwork) -> Vec<String> {
        match net {
            AnyNetwork::Planar(n) => Self::all_names(n),
            AnyNetwork::Spatial(n) => Self::all_names_spatial(n),
            AnyNetwork::Bodies(n) => std::iter::once("yield".to_string())
                .chain(
                    n.tendon_names()
                        .iter()
                        .flat_map(|c| [format!("tendon.{c}.yield"), format!("tendon.{c}.min")]),
                )
                .collect(),
        }
    }

    /// A multibody network's parameters: `yield` (every cable's `f_max`),
    /// `tendon.CABLE.yield` (one cable's) and `tendon.CABLE.min` (its `f_min`).
    fn try_resolve_bodies(net: &crate::model::bodies::BodyNetwork, path: &str) -> Option<Param> {
        if path == "yield" {
            return Some(Param::AllYields);
        }
        let rest = path.strip_prefix("tendon.")?;
        let (name, field) = rest.rsplit_once('.')?;
        let j = net.tendon_names().iter().position(|c| *c == name)?;
        match field {
            "yield" => Some(Param::TendonYield(j)),
            "min" => Some(Param::TendonMin(j)),
            _ => None,
        }
    }

    /// [`Param::resolve`] for either kind of network.
    pub fn resolve_any(net: &AnyNetwork, path: &str) -> Result<Param, ModelError> {
        Self::try_resolve_any(net, path)
            .ok_or_else(|| unknown(path, net.name(), Self::all_names_any(net)))
    }

    pub fn try_resolve_any(net: &AnyNetwork, path: &str) -> Option<Param> {
        match net {
            AnyNetwork::Planar(n) => Self::try_resolve(n, path),
            AnyNetwork::Spatial(n) => Self::try_resolve_spatial(n, path),
            AnyNetwork::Bodies(n) => Self::try_resolve_bodies(n, path),
        }
    }

    pub fn apply_any(self, net: &mut AnyNetwork, v: f64) {
        match net {
            AnyNetwork::Planar(n) => self.apply(n, v),
            AnyNetwork::Spatial(n) => self.apply_spatial(n, v),
            AnyNetwork::Bodies(n) => match self {
                Param::TendonYield(j) => n.model.cable_set.cables[j].f_max = v,
                Param::TendonMin(j) => n.model.cable_set.cables[j].f_min = v,
                Param::AllYields => n.set_uniform_yield(v),
                other => unreachable!("{other:?} is not a multibody parameter"),
            },
        }
    }

    /// The parameter's value in `net` (one it was resolved against): what
    /// [`Param::apply_any`] of that value leaves unchanged. `yield` is the
    /// largest tendon yield; `tendon.NAME.radius` the magnitude of its first
    /// non-zero pulley radius.
    pub fn value_any(self, net: &AnyNetwork) -> f64 {
        let along = |a: &Along| match a {
            Along::Metres(v) | Along::Fraction(v) => *v,
        };
        let largest = |v: Vec<f64>| v.into_iter().fold(0.0, f64::max);
        match (self, net) {
            (Param::AllYields, n) => largest(n.yields()),
            (Param::TendonYield(j), n) => n.yields()[j],
            (Param::TendonMin(j), n) => n.force_min()[j],
            (p, AnyNetwork::Planar(n)) => match p {
                Param::BarLength(c, b) => n.chains[c].bars[b].length,
                Param::BarCom(c, b) => n.chains[c].bars[b].com,
                Param::BarMass(c, b) => n.chains[c].bars[b].mass,
                Param::NodeX(i) => match &n.nodes[i].at {
                    NodeAt::Base { x, .. } => *x,
                    NodeAt::Bar { along: a, .. } => along(a),
                },
                Param::NodeY(i) => match &n.nodes[i].at {
                    NodeAt::Base { y, .. } => *y,
                    NodeAt::Bar { across, .. } => *across,
                },
                Param::ChainX(c) => n.chains[c].base[0],
                Param::ChainY(c) => n.chains[c].base[1],
                Param::TendonRadius(j) => match &n.tendons[j].kind {
                    TendonKind::Pulley { radii, .. } => {
                        radii.iter().find(|r| **r != 0.0).map_or(0.0, |r| r.abs())
                    }
                    TendonKind::Straight { .. } => 0.0,
                },
                Param::TendonRadiusAt(j, k) => match &n.tendons[j].kind {
                    TendonKind::Pulley { radii, .. } => radii[k],
                    TendonKind::Straight { .. } => 0.0,
                },
                other => unreachable!("{other:?} is not a planar parameter"),
            },
            (p, AnyNetwork::Spatial(n)) => match p {
                Param::Bar3Length(b) => n.bars[b].length,
                Param::Bar3Com(b) => n.bars[b].com,
                Param::Bar3Mass(b) => n.bars[b].mass,
                Param::Pivot(b, c) => match &n.bars[b].mount {
                    Mount::Pinned { pivot } => pivot[c],
                    Mount::Free => 0.0,
                },
                Param::Node3(i, c) => match &n.nodes[i].at {
                    SpatialNodeAt::Base(p) => p[c],
                    SpatialNodeAt::Bar { along: a, .. } => along(a),
                },
                other => unreachable!("{other:?} is not a 3-D parameter"),
            },
            (other, AnyNetwork::Bodies(_)) => {
                unreachable!("{other:?} is not a multibody parameter")
            }
        }
    }

    /// What the parameter's value is in `net` (a node on a bar given by
    /// `along_fraction` has a plain number as its `x`).
    pub fn kind(self, net: &AnyNetwork) -> Kind {
        let along = |a: &Along| match a {
            Along::Metres(_) => Kind::Length,
            Along::Fraction(_) => Kind::Plain,
        };
        match (self, net) {
            (Param::BarMass(..) | Param::Bar3Mass(_), _) => Kind::Mass,
            (Param::TendonYield(_) | Param::AllYields | Param::TendonMin(_), _) => Kind::Force,
            (Param::NodeX(i), AnyNetwork::Planar(n)) => match &n.nodes[i].at {
                NodeAt::Bar { along: a, .. } => along(a),
                NodeAt::Base { .. } => Kind::Length,
            },
            (Param::Node3(i, 0), AnyNetwork::Spatial(n)) => match &n.nodes[i].at {
                SpatialNodeAt::Bar { along: a, .. } => along(a),
                SpatialNodeAt::Base(_) => Kind::Length,
            },
            _ => Kind::Length,
        }
    }
}
