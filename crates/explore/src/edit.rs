//! Editing the network of a view without writing a study: its model
//! parameters set to values ([`Edit::params`], the paths of
//! [`taut_core::model::params`]), tendons taken out ([`Edit::off`]) and straight
//! tendons added between two nodes ([`Edit::add`]). A map or point request
//! carries an [`Edit`]; [`apply`] makes the edited networks of the cut-down
//! study, so the map of an edited network is evaluated exactly as `taut run`
//! evaluates that network (its TOML, [`super::point::PointInfo::network_toml`],
//! gives the same bits).
//!
//! [`parameters`] lists what the page offers as sliders: every parameter
//! of the network no study axis drives, grouped by part, with its unit and a
//! range by kind.

use super::ExploreError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use taut_core::model::params::Param;
use taut_core::model::units::Kind;
use taut_core::model::AnyNetwork;
use taut_core::study::{Study, Target, Term};

/// Edits a request may carry at most (parameters, tendons off, added).
pub const MAX_EDITS: usize = 512;

/// The edit of a view's network (empty: the study's own).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Edit {
    /// Parameter path → value, in SI units (m, kg, N; a plain number for a
    /// node given by `along_fraction`). `yield` is applied first, so a
    /// tendon's own yield given with it wins.
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// Tendons taken out, by name.
    #[serde(default)]
    pub off: Vec<String>,
    /// Straight tendons added, each between two nodes (by name), named
    /// `NODE-NODE` and yielding at the network's largest yield.
    #[serde(default)]
    pub add: Vec<[String; 2]>,
}

impl Edit {
    pub fn is_empty(&self) -> bool {
        self.params.is_empty() && self.off.is_empty() && self.add.is_empty()
    }

    /// Every list and name within its cap, before any work.
    pub fn check(&self) -> Result<(), ExploreError> {
        use super::error::{cap, MAX_NAME};
        cap("edit.params", self.params.len(), MAX_EDITS)?;
        cap("edit.off", self.off.len(), MAX_EDITS)?;
        cap("edit.add", self.add.len(), MAX_EDITS)?;
        let names = self
            .params
            .keys()
            .chain(&self.off)
            .chain(self.add.iter().flatten());
        for n in names {
            cap("edit: name length", n.len(), MAX_NAME)?;
        }
        Ok(())
    }
}

fn bad(message: String) -> ExploreError {
    ExploreError::BadEdit(message)
}

/// The tendon a parameter target acts on, if it acts on one.
fn tendon_of(t: &Target) -> Option<usize> {
    match t {
        Target::Param(
            Param::TendonYield(j) | Param::TendonRadius(j) | Param::TendonRadiusAt(j, _),
        ) => Some(*j),
        _ => None,
    }
}

/// The same target with its tendon index `j` renumbered to `to`.
fn retarget(t: Target, to: usize) -> Target {
    match t {
        Target::Param(Param::TendonYield(_)) => Target::Param(Param::TendonYield(to)),
        Target::Param(Param::TendonRadius(_)) => Target::Param(Param::TendonRadius(to)),
        Target::Param(Param::TendonRadiusAt(_, k)) => Target::Param(Param::TendonRadiusAt(to, k)),
        other => other,
    }
}

/// Whether an axis term of `terms` drives `p` (for `yield`: also every
/// tendon's own yield, which it overrides; for a tendon's `radius`, its
/// radius at each joint).
fn bound(terms: &[Vec<Term>], p: Param) -> bool {
    terms.iter().flatten().any(|t| match t.target {
        Target::Param(q) => {
            q == p
                || (q == Param::AllYields && matches!(p, Param::TendonYield(_)))
                || matches!((q, p), (Param::TendonRadius(a), Param::TendonRadiusAt(b, _)) if a == b)
        }
        _ => false,
    })
}

/// Applies `edit` to every network of `study` (a view's cut-down study),
/// renumbering the axis terms of tendons that move. A parameter or tendon a
/// network lacks is skipped there; one that no network has, one an axis
/// drives, or an edited network that is not valid is an error.
pub fn apply(study: &mut Study, edit: &Edit) -> Result<(), ExploreError> {
    if edit.is_empty() {
        return Ok(());
    }
    edit.check()?;
    for v in edit.params.values() {
        if !v.is_finite() {
            return Err(bad(format!("a parameter value must be finite, not {v}")));
        }
    }
    let mut found = vec![false; edit.params.len()];
    let mut found_off = vec![false; edit.off.len()];
    // `yield` first, then the rest in path order.
    let mut order: Vec<(usize, &String, f64)> = edit
        .params
        .iter()
        .enumerate()
        .map(|(i, (k, v))| (i, k, *v))
        .collect();
    order.sort_by_key(|(_, k, _)| k.as_str() != "yield");
    for (net, terms) in study.networks.iter_mut().zip(study.terms.iter_mut()) {
        if matches!(net, AnyNetwork::Bodies(_)) && !(edit.off.is_empty() && edit.add.is_empty()) {
            return Err(bad(format!(
                "`{}` is a multibody network: its cables are edited in its file",
                net.name()
            )));
        }
        for &(i, path, v) in &order {
            let Some(p) = Param::try_resolve_any(net, path) else {
                continue;
            };
            found[i] = true;
            if bound(terms, p) {
                return Err(bad(format!(
                    "`{path}` is driven by an axis of the study: move that axis instead"
                )));
            }
            p.apply_any(net, v);
        }
        // Tendons out: the rest renumbered, in the terms too.
        let names: Vec<String> = net.tendon_names().into_iter().map(String::from).collect();
        let out: Vec<bool> = names
            .iter()
            .map(|n| {
                let hit = edit.off.iter().position(|o| o == n);
                if let Some(k) = hit {
                    found_off[k] = true;
                }
                hit.is_some()
            })
            .collect();
        if out.iter().any(|&o| o) {
            let mut new_index = vec![None; names.len()];
            let mut next = 0;
            for (j, &o) in out.iter().enumerate() {
                if !o {
                    new_index[j] = Some(next);
                    next += 1;
                }
            }
            for t in terms.iter_mut().flatten() {
                if let Some(j) = tendon_of(&t.target) {
                    match new_index[j] {
                        Some(to) => t.target = retarget(t.target, to),
                        None => {
                            return Err(bad(format!(
                            "tendon `{}` is driven by an axis of the study and cannot be taken out",
                            names[j]
                        )))
                        }
                    }
                }
            }
            remove_tendons(net, &out);
        }
        for [a, b] in &edit.add {
            add_tendon(net, a, b)?;
        }
        net.validate()
            .map_err(|e| bad(format!("the edited network `{}`: {e}", net.name())))?;
    }
    if let Some((path, _)) = edit
        .params
        .iter()
        .zip(&found)
        .find(|(_, f)| !**f)
        .map(|(p, _)| p)
    {
        let net = &study.networks[0];
        let names = Param::all_names_any(net);
        let near = taut_core::util::nearest(path, names.iter().map(String::as_str));
        return Err(bad(format!(
            "no parameter `{path}` in network `{}`{}",
            net.name(),
            near.map(|n| format!(" (did you mean `{n}`?)"))
                .unwrap_or_default()
        )));
    }
    if let Some((name, _)) = edit.off.iter().zip(&found_off).find(|(_, f)| !**f) {
        return Err(bad(format!("no tendon `{name}` to take out")));
    }
    // The file hashes describe the unedited networks.
    study.inputs.clear();
    Ok(())
}

fn remove_tendons(net: &mut AnyNetwork, out: &[bool]) {
    let mut k = 0;
    let mut keep = || {
        k += 1;
        !out[k - 1]
    };
    match net {
        AnyNetwork::Planar(n) => n.tendons.retain(|_| keep()),
        AnyNetwork::Spatial(n) => n.tendons.retain(|_| keep()),
        AnyNetwork::Bodies(_) => unreachable!("refused above"),
    }
}

/// Adds a straight tendon `a-b` between nodes `a` and `b`.
fn add_tendon(net: &mut AnyNetwork, a: &str, b: &str) -> Result<(), ExploreError> {
    let node = |n: &str| {
        net.find_node(n).ok_or_else(|| {
            bad(format!(
                "no node `{n}` in network `{}`; its nodes are {}",
                net.name(),
                net.node_names().join(", ")
            ))
        })
    };
    let (from, to) = (node(a)?, node(b)?);
    if from == to {
        return Err(bad(format!(
            "a tendon needs two different nodes (both `{a}`)"
        )));
    }
    let name = format!("{a}-{b}");
    if net.tendon_names().contains(&name.as_str()) {
        return Err(bad(format!(
            "network `{}` already has a tendon `{name}`",
            net.name()
        )));
    }
    let fy = net.yields().into_iter().fold(0.0, f64::max);
    let fy = if fy > 0.0 {
        fy
    } else {
        taut_core::model::builtin::FY
    };
    match net {
        AnyNetwork::Planar(n) => n.tendons.push(taut_core::model::Tendon {
            name,
            kind: taut_core::model::TendonKind::Straight { from, to },
            yield_force: fy,
            layer: 0,
        }),
        AnyNetwork::Spatial(n) => n.tendons.push(taut_core::model::spatial::SpatialTendon {
            name,
            from,
            to,
            yield_force: fy,
        }),
        AnyNetwork::Bodies(_) => unreachable!("refused above"),
    }
    Ok(())
}

/// One slider of the page: a parameter of the network.
#[derive(Clone, Debug, Serialize)]
pub struct ParamInfo {
    /// The parameter path (`bar.L1.length`).
    pub path: String,
    /// The part it belongs to (`bar L1`, `node p1`, `tendon t1`, `network`).
    pub group: String,
    /// What of the part it is (`length`, `x`, `yield`).
    pub label: String,
    pub unit: &'static str,
    /// Its value in the network (SI).
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
    /// Mass and centre of mass change a map only through gravity.
    pub needs_gravity: bool,
}

/// The range a slider of `p` (value `v`) spans: ±50 % for sizes, masses
/// and forces; for coordinates ±50 % or, near 0, ±¼ of the longest bar;
/// a cable's `f_min` from 0 to half the largest `f_max`.
fn range(p: Param, v: f64, kind: Kind, size: f64, fmax: f64) -> (f64, f64) {
    if let Param::TendonMin(_) = p {
        // A cable's f_min: from 0 to half the largest f_max.
        return (0.0, (2.0 * v).max(0.5 * fmax));
    }
    let coordinate = matches!(
        p,
        Param::NodeX(_)
            | Param::NodeY(_)
            | Param::ChainX(_)
            | Param::ChainY(_)
            | Param::Pivot(..)
            | Param::Node3(..)
            | Param::TendonRadiusAt(..)
    );
    if coordinate && kind != Kind::Plain {
        let h = (0.5 * v.abs()).max(0.25 * size.max(1e-3));
        return (v - h, v + h);
    }
    if v == 0.0 {
        return (
            0.0,
            if kind == Kind::Plain {
                1.0
            } else {
                0.25 * size.max(1e-3)
            },
        );
    }
    let h = 0.5 * v.abs();
    (v - h, v + h)
}

/// The length that scales a network's coordinate sliders: its longest bar
/// (its size when it has none).
fn reach(net: &AnyNetwork) -> f64 {
    let longest = match net {
        AnyNetwork::Planar(n) => n
            .chains
            .iter()
            .flat_map(|c| &c.bars)
            .map(|b| b.length)
            .fold(0.0, f64::max),
        AnyNetwork::Spatial(n) => n.bars.iter().map(|b| b.length).fold(0.0, f64::max),
        AnyNetwork::Bodies(_) => 0.0,
    };
    if longest > 0.0 {
        longest
    } else {
        net.size()
    }
}

/// The sliders for the networks of `study`: the parameters of its first
/// network that no axis drives, in the network's order.
pub fn parameters(study: &Study) -> Vec<ParamInfo> {
    let Some(net) = study.networks.first() else {
        return Vec::new();
    };
    let terms = &study.terms[0];
    let size = reach(net);
    let fmax = net.yields().into_iter().fold(0.0, f64::max);
    Param::all_names_any(net)
        .into_iter()
        .filter_map(|path| {
            let p = Param::try_resolve_any(net, &path)?;
            if bound(terms, p) {
                return None;
            }
            let kind = p.kind(net);
            let value = p.value_any(net);
            let (lo, hi) = range(p, value, kind, size, fmax);
            let (group, label) = match path.split_once('.') {
                None => ("network".to_string(), path.clone()),
                Some((part, rest)) => {
                    // `tendon.NAME.radius.J` keeps `radius.J` as its label.
                    let (name, field) = match p {
                        Param::TendonRadiusAt(..) => {
                            let (a, j) = rest.rsplit_once('.').unwrap_or((rest, ""));
                            let (n, r) = a.rsplit_once('.').unwrap_or((a, ""));
                            (n.to_string(), format!("{r}.{j}"))
                        }
                        _ => {
                            let (n, f) = rest.rsplit_once('.').unwrap_or((rest, ""));
                            (n.to_string(), f.to_string())
                        }
                    };
                    (format!("{part} {name}"), field)
                }
            };
            let needs_gravity = matches!(
                p,
                Param::BarMass(..) | Param::BarCom(..) | Param::Bar3Mass(_) | Param::Bar3Com(_)
            );
            Some(ParamInfo {
                path,
                group,
                label,
                unit: kind.si(),
                value,
                lo,
                hi,
                needs_gravity,
            })
        })
        .collect()
}
