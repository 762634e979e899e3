//! Interference in rankings (`[rank] interference`): the workspace
//! configurations every layout of a `[layouts]` ranking shares, and per
//! layout the fraction of workspace points where a tendon passes through a
//! bar or crosses another tendon ([`taut_core::model::interference`]).

use taut_core::engine::point::point_model;
use taut_core::engine::Odometer;
use taut_core::model::interference::{interferences, interferes, Clearance, Part};
use taut_core::model::AnyNetwork;
use taut_core::study::Study;

/// The configurations of the workspace points, each once with the number of
/// points that share it (points that differ only in torque are consecutive
/// in internal order), so fractions count points and each configuration is
/// checked once.
#[derive(Clone, Debug, Default)]
pub struct Configs {
    /// A configuration (empty: a parameter no layout can take, not checked)
    /// and how many consecutive workspace points have it.
    pub runs: Vec<(Vec<f64>, u64)>,
    /// Workspace points.
    pub points: u64,
}

/// The workspace configurations of a layout ranking without design axes,
/// which every layout shares.
pub fn workspace_configs(study: &Study) -> Configs {
    let per: u64 = study.axes[1..].iter().map(|a| a.len() as u64).product();
    let order = study.internal_order();
    let mut od = Odometer::new(&study.axes, &order, 0);
    let mut runs: Vec<(Vec<f64>, u64)> = Vec::new();
    for _ in 0..per {
        let q = match point_model(study, &od).1 {
            Ok((_, q)) => q,
            Err(_) => Vec::new(),
        };
        match runs.last_mut() {
            Some((last, n)) if *last == q => *n += 1,
            _ => runs.push((q, 1)),
        }
        od.advance(1);
    }
    Configs { runs, points: per }
}

/// The configurations that are checked, with their point counts.
fn checked(configs: &Configs) -> impl Iterator<Item = (&Vec<f64>, u64)> {
    configs
        .runs
        .iter()
        .filter(|(q, _)| !q.is_empty())
        .map(|(q, n)| (q, *n))
}

/// The share of workspace points at which `net` interferes.
pub fn fraction(net: &AnyNetwork, configs: &Configs, c: &Clearance) -> f64 {
    if configs.points == 0 {
        return 0.0;
    }
    let hits: u64 = checked(configs)
        .filter(|(q, _)| interferes(net, q, c))
        .map(|(_, n)| n)
        .sum();
    hits as f64 / configs.points as f64
}

/// Whether `net` interferes at any of `configs`.
pub fn any(net: &AnyNetwork, configs: &Configs, c: &Clearance) -> bool {
    checked(configs).any(|(q, _)| interferes(net, q, c))
}

/// The first of `configs` where `net` interferes and the parts involved
/// (what a drawing marks).
pub fn first_hit(
    net: &AnyNetwork,
    configs: &Configs,
    c: &Clearance,
) -> Option<(Vec<f64>, Vec<Part>)> {
    checked(configs).find_map(|(q, _)| {
        let hits = interferences(net, q, c);
        (!hits.is_empty()).then(|| {
            let mut parts: Vec<Part> = hits.iter().flat_map(|h| [h.a, h.b]).collect();
            parts.sort_unstable();
            parts.dedup();
            (q.clone(), parts)
        })
    })
}
