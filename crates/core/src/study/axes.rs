//! The axes of a study: the implicit network (or layout) axis, then each
//! `[[axes]]` table with its values, unit, transform and bindings resolved
//! against every network.

use super::file::{AxisFile, BindFile};
use super::{Axis, AxisClass, StudyError, Target, Term, MAX_AXIS_STEPS, MAX_GRID_POINTS};
use crate::model::params::Param;
use crate::model::AnyNetwork;

/// A binding name a network does not have: a parameter, a coordinate
/// (`q.K`, `tau.K` past the last), or a bar of `turn_z.BAR`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct BindingError {
    /// The binding as written.
    pub binding: String,
    /// The network's name.
    pub network: String,
    /// Why, with the names it could have been.
    pub message: String,
}

/// The axes and, per network, each axis's binding resolved against it.
pub(super) struct Axes {
    pub axes: Vec<Axis>,
    /// `terms[network][axis]`.
    pub terms: Vec<Vec<Vec<Term>>>,
}

/// Checks the axis sizes from the file alone, before any axis value is
/// allocated (`steps = 10^12` is refused here, not by running out of memory).
pub(super) fn check_grid_size(
    axes: &[AxisFile],
    networks: usize,
    shown: &str,
) -> Result<(), StudyError> {
    let mut total = networks.max(1) as u64;
    for (ai, a) in axes.iter().enumerate() {
        let len = match (a.steps, &a.values) {
            (Some(s), _) => s.max(1) as u64,
            (None, Some(v)) => v.len().max(1) as u64,
            (None, None) => 1,
        };
        if len > MAX_AXIS_STEPS {
            return Err(StudyError::BadAxis {
                path: shown.to_string(),
                index: ai,
                axis: a.name.clone(),
                message: format!(
                    "{len} steps, more than one axis may have ({MAX_AXIS_STEPS}); \
                     split the sweep over more axes or shards"
                ),
            });
        }
        total = total.saturating_mul(len);
    }
    if total > MAX_GRID_POINTS {
        return Err(StudyError::invalid(
            shown,
            format!(
                "the grid has {total} points (or more), more than taut evaluates ({MAX_GRID_POINTS}); use fewer steps"
            ),
        ));
    }
    Ok(())
}

/// The network axis (`layout` for `[layouts]`, `network` for several
/// networks; none for one network) and every `[[axes]]`.
pub(super) fn axes(
    files: &[AxisFile],
    networks: &[AnyNetwork],
    specs: &[String],
    layout_bind: Option<&str>,
    shown: &str,
) -> Result<Axes, StudyError> {
    let mut axes = Vec::new();
    let mut terms: Vec<Vec<Vec<Term>>> = vec![Vec::new(); networks.len()];
    if networks.len() > 1 || layout_bind.is_some() {
        axes.push(Axis {
            name: if layout_bind.is_some() {
                "layout".into()
            } else {
                "network".into()
            },
            unit: String::new(),
            values: (0..networks.len()).map(|i| i as f64).collect(),
            internal: (0..networks.len()).map(|i| i as f64).collect(),
            class: AxisClass::Network,
            map: super::ValueMap::Index,
            label: None,
            bind: layout_bind
                .map(str::to_string)
                .unwrap_or_else(|| specs.join(", ")),
        });
        for t in &mut terms {
            t.push(Vec::new());
        }
    }
    for (ai, a) in files.iter().enumerate() {
        let (axis, per_net) = axis(ai, a, &axes, networks, shown)?;
        for (t, ts) in terms.iter_mut().zip(per_net) {
            t.push(ts);
        }
        axes.push(axis);
    }
    Ok(Axes { axes, terms })
}

/// `axes[ai]` and its terms for each network; `before` are the axes so far.
fn axis(
    ai: usize,
    a: &AxisFile,
    before: &[Axis],
    networks: &[AnyNetwork],
    shown: &str,
) -> Result<(Axis, Vec<Vec<Term>>), StudyError> {
    let bad = |message: String| StudyError::BadAxis {
        path: shown.to_string(),
        index: ai,
        axis: a.name.clone(),
        message,
    };
    let at = format!("axes[{ai}] (`{}`)", a.name);
    if a.name.is_empty() || a.name.contains(['/', '\\', ',']) {
        return Err(bad(
            "a name needs at least one character and no / \\ ,".into()
        ));
    }
    if before.iter().any(|x| x.name == a.name) {
        return Err(bad("duplicate axis name".into()));
    }
    let unit = a.unit.clone().unwrap_or_default();
    // The unit's own factor; whether it fits what the axis drives is
    // checked per binding term (`bindings`).
    let scale = if unit.is_empty() {
        1.0
    } else {
        crate::model::units::Unit::parse(&unit)
            .map(|u| u.factor())
            .ok_or_else(|| {
                bad(format!(
                    "unknown unit `{unit}` ({}, or none)",
                    crate::model::units::UNITS.map(|(w, _)| w).join(", ")
                ))
            })?
    };
    let values = values(a, &at, shown, &bad)?;
    let reciprocal = match a.transform.as_deref() {
        None => false,
        Some("reciprocal") => true,
        Some(other) => {
            return Err(bad(format!(
                "unknown `transform = \"{other}\"` (only \"reciprocal\")"
            )))
        }
    };
    if reciprocal && !unit.is_empty() {
        // The written value is 1/x of what the binding drives: no unit of
        // taut's is that.
        return Err(bad(format!(
            "`transform = \"reciprocal\"` values are plain numbers; remove `unit = \"{unit}\"`"
        )));
    }
    if reciprocal && values.contains(&0.0) {
        return Err(bad(
            "`transform = \"reciprocal\"` needs non-zero values".into()
        ));
    }
    let map = if reciprocal {
        super::ValueMap::Reciprocal(scale)
    } else {
        super::ValueMap::Scale(scale)
    };
    let internal: Vec<f64> = values.iter().map(|&v| map.apply(v)).collect();
    crate::numeric::signed_all(format_args!("{at}: internal value"), &internal)
        .map_err(|e| StudyError::number(shown, e))?;
    let (terms, bind, all_tau) = bindings(ai, a, &unit, &internal, networks, shown)?;
    // An axis that moves one length coordinate is labelled by it (`top.x`,
    // in m), not as an angle θ; so is one moving a multibody network's
    // joint angle (`shoulder.ry`).
    let (label, unit) = match (&a.label, length_coordinate(&terms, networks)) {
        (None, Some(name)) if unit.is_empty() || unit == "m" => (Some(name), "m".to_string()),
        (None, None) => (joint_coordinate(&terms, networks), unit),
        _ => (a.label.clone(), unit),
    };
    let axis = Axis {
        name: a.name.clone(),
        unit,
        map,
        internal,
        values,
        class: if all_tau {
            AxisClass::Torque
        } else {
            AxisClass::Geometry
        },
        bind,
        label,
    };
    Ok((axis, terms))
}

/// The name of the one length coordinate every network's terms move
/// (`q.K` alone, factor 1, the same name in each), if that is what they do.
/// The name of the one coordinate an axis moves (factor 1) in every
/// network, when each is a multibody network (`shoulder.ry`).
fn joint_coordinate(terms: &[Vec<Term>], networks: &[AnyNetwork]) -> Option<String> {
    let mut name = None;
    for (ts, net) in terms.iter().zip(networks) {
        let (
            AnyNetwork::Bodies(_),
            [Term {
                target: Target::Q(k),
                factor,
            }],
        ) = (net, ts.as_slice())
        else {
            return None;
        };
        if *factor != 1.0 {
            return None;
        }
        let this = net.coordinate_names().swap_remove(*k);
        if name.as_ref().is_some_and(|n| *n != this) {
            return None;
        }
        name = Some(this);
    }
    name
}

fn length_coordinate(terms: &[Vec<Term>], networks: &[AnyNetwork]) -> Option<String> {
    let mut name = None;
    for (ts, net) in terms.iter().zip(networks) {
        let [Term {
            target: Target::Q(k),
            factor,
        }] = ts.as_slice()
        else {
            return None;
        };
        if *factor != 1.0 || net.coordinate_kind(*k) != crate::model::units::Kind::Length {
            return None;
        }
        let this = net.coordinate_names().swap_remove(*k);
        if name.as_ref().is_some_and(|n| *n != this) {
            return None;
        }
        name = Some(this);
    }
    name
}

/// The values of `a` as written: `range` with `steps`, or `values`.
fn values(
    a: &AxisFile,
    at: &str,
    shown: &str,
    bad: &dyn Fn(String) -> StudyError,
) -> Result<Vec<f64>, StudyError> {
    let number = |e| StudyError::number(shown, e);
    match (&a.range, a.steps, &a.values) {
        (Some(r), Some(steps), None) => {
            if r.len() != 2 {
                return Err(bad("`range` needs two numbers [lo, hi]".into()));
            }
            let (lo, hi) = (r[0], r[1]);
            crate::numeric::signed_all(format_args!("{at}: `range`"), r).map_err(number)?;
            if steps < 1 {
                return Err(bad(format!("`steps` must be ≥ 1, got {steps}")));
            }
            if steps == 1 {
                return Ok(vec![lo]);
            }
            if !(lo < hi) {
                return Err(bad(format!(
                    "`range` = [{lo}, {hi}] is empty or reversed; write [low, high] with low < high"
                )));
            }
            let k = (steps - 1) as f64;
            Ok((0..steps)
                .map(|i| lo + (hi - lo) * (i as f64 / k))
                .collect())
        }
        (None, None, Some(v)) => {
            if v.is_empty() {
                return Err(bad("`values` is empty".into()));
            }
            crate::numeric::signed_all(format_args!("{at}: `values`"), v).map_err(number)?;
            Ok(v.clone())
        }
        (Some(_), None, None) => Err(bad("`range` needs `steps`".into())),
        _ => Err(bad(
            "give either `range = [lo, hi]` with `steps = N`, or `values = [...]`".into(),
        )),
    }
}

/// The `bind` of `axes[ai]` resolved against each network (optional terms a
/// network lacks are skipped), the binding as written for the manifest,
/// and whether every term drives a torque.
fn bindings(
    ai: usize,
    a: &AxisFile,
    unit: &str,
    internal: &[f64],
    networks: &[AnyNetwork],
    shown: &str,
) -> Result<(Vec<Vec<Term>>, String, bool), StudyError> {
    let bad = |message: String| StudyError::BadAxis {
        path: shown.to_string(),
        index: ai,
        axis: a.name.clone(),
        message,
    };
    let at = format!("axes[{ai}] (`{}`)", a.name);
    let max_internal = internal.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let raw_terms: Vec<(String, f64, bool)> = match &a.bind {
        BindFile::One(s) => vec![(s.clone(), 1.0, false)],
        BindFile::Many(v) if !v.is_empty() => v
            .iter()
            .map(|t| (t.param.clone(), t.factor, t.optional))
            .collect(),
        BindFile::Many(_) => return Err(bad("`bind` is empty".into())),
    };
    let mut all_tau = true;
    let mut resolved_any = false;
    let mut terms = Vec::with_capacity(networks.len());
    for net in networks {
        let mut ts = Vec::new();
        for (p, factor, optional) in &raw_terms {
            // The largest value this term adds: factor × the axis's
            // largest internal value, within the guarded range too.
            crate::numeric::signed(format_args!("{at}: factor of `{p}`"), *factor)
                .and_then(|_| {
                    crate::numeric::signed(
                        format_args!("{at}: factor × value of `{p}`"),
                        factor * max_internal,
                    )
                })
                .map_err(|e| StudyError::number(shown, e))?;
            let target = match resolve_target(net, p) {
                Ok(t) => t,
                Err(_) if *optional => continue,
                Err(e) => {
                    return Err(StudyError::UnknownBinding {
                        path: shown.to_string(),
                        index: ai,
                        axis: a.name.clone(),
                        binding: e.binding.clone(),
                        source: Box::new(e),
                    })
                }
            };
            resolved_any = true;
            let kind = target.kind(net);
            crate::model::units::check_unit(unit, kind).map_err(|e| {
                bad(format!(
                    "unit `{unit}` does not fit `{p}` of network `{}`: {e}",
                    net.name()
                ))
            })?;
            all_tau &= matches!(target, Target::Tau(_));
            ts.push(Term {
                target,
                factor: *factor,
            });
        }
        terms.push(ts);
    }
    if !resolved_any {
        return Err(bad(
            "no network has any parameter of `bind` (every term is optional and missing)".into(),
        ));
    }
    let bind = raw_terms
        .iter()
        .map(|(p, f, _)| {
            if *f == 1.0 {
                p.clone()
            } else {
                format!("{f}*{p}")
            }
        })
        .collect::<Vec<_>>()
        .join(" + ");
    Ok((terms, bind, all_tau))
}

/// Resolves a binding name: `q.K`, `tau.K`, `turn_z.BAR` (3-D) or a model
/// parameter path.
pub fn resolve_target(net: &AnyNetwork, p: &str) -> Result<Target, BindingError> {
    let name = net.name();
    resolve_target_message(net, p).map_err(|message| BindingError {
        binding: p.to_string(),
        network: name.to_string(),
        message,
    })
}

fn resolve_target_message(net: &AnyNetwork, p: &str) -> Result<Target, String> {
    let n = net.n();
    let name = net.name();
    let index = |k: usize, what: &str| -> Result<usize, String> {
        if k >= n {
            return Err(format!(
                "`{what}.{k}`: network `{name}` has coordinates 0..{}",
                n - 1
            ));
        }
        Ok(k)
    };
    if let Some(k) = p.strip_prefix("q.").and_then(|r| r.parse::<usize>().ok()) {
        return index(k, "q").map(Target::Q);
    }
    if let Some(k) = p.strip_prefix("tau.").and_then(|r| r.parse::<usize>().ok()) {
        return index(k, "tau").map(Target::Tau);
    }
    if let Some(bar) = p.strip_prefix("turn_z.") {
        let Some(sn) = net.spatial() else {
            return Err(format!(
                "`{p}`: `turn_z.BAR` turns a 3-D bar; network `{name}` is planar (bind `q.K`)"
            ));
        };
        return sn.find_bar(bar).map(Target::TurnZ).ok_or_else(|| {
            let bars: Vec<&str> = sn.bars.iter().map(|b| b.name.as_str()).collect();
            format!(
                "`{p}`: network `{name}` has no bar `{bar}` (bars: {})",
                bars.join(", ")
            )
        });
    }
    Param::try_resolve_any(net, p)
        .map(Target::Param)
        .ok_or_else(|| {
            let mut names: Vec<String> = (0..n).map(|k| format!("q.{k}")).collect();
            names.extend((0..n).map(|k| format!("tau.{k}")));
            if let Some(sn) = net.spatial() {
                names.extend(sn.bars.iter().map(|b| format!("turn_z.{}", b.name)));
            }
            names.extend(Param::all_names_any(net));
            match crate::util::nearest(p, names.iter().map(String::as_str)) {
                Some(s) => format!(
                    "unknown binding `{p}` for network `{name}`; did you mean `{s}`?"
                ),
                None => format!(
                "unknown binding `{p}` for network `{name}` (q.K, tau.K, or a parameter such as {})",
                names.iter().skip(2 * n).take(4).cloned().collect::<Vec<_>>().join(", ")
            ),
            }
        })
}
