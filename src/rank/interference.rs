//! Interference in rankings (`[rank] interference`): the workspace
//! configurations every layout of a `[layouts]` ranking shares, and per
//! layout the fraction of workspace points where a tendon passes through a
//! bar or crosses another tendon ([`crate::model::interference`]).

use crate::engine::point::point_model;
use crate::engine::Odometer;
use crate::model::interference::{interferences, interferes, Clearance, Part};
use crate::model::AnyNetwork;
use crate::study::Study;

/// The configuration of every workspace point, in internal order (points
/// that differ only in torque repeat theirs, so fractions count points).
/// For a layout ranking without design axes, so every layout shares them.
pub fn workspace_configs(study: &Study) -> Vec<Vec<f64>> {
    let per: u64 = study.axes[1..].iter().map(|a| a.len() as u64).product();
    let order = study.internal_order();
    let mut od = Odometer::new(&study.axes, &order, 0);
    let mut out = Vec::with_capacity(per as usize);
    for _ in 0..per {
        out.push(match point_model(study, &od).1 {
            Ok((_, q)) => q,
            // a parameter no layout can take: no configuration (no check)
            Err(_) => Vec::new(),
        });
        od.advance(1);
    }
    out
}

/// The share of `configs` at which `net` interferes.
pub fn fraction(net: &AnyNetwork, configs: &[Vec<f64>], c: &Clearance) -> f64 {
    if configs.is_empty() {
        return 0.0;
    }
    let hits = configs
        .iter()
        .filter(|q| !q.is_empty() && interferes(net, q, c))
        .count();
    hits as f64 / configs.len() as f64
}

/// Whether `net` interferes at any of `configs`.
pub fn any(net: &AnyNetwork, configs: &[Vec<f64>], c: &Clearance) -> bool {
    configs
        .iter()
        .any(|q| !q.is_empty() && interferes(net, q, c))
}

/// The first of `configs` where `net` interferes and the parts involved
/// (what a drawing marks).
pub fn first_hit(
    net: &AnyNetwork,
    configs: &[Vec<f64>],
    c: &Clearance,
) -> Option<(Vec<f64>, Vec<Part>)> {
    configs.iter().filter(|q| !q.is_empty()).find_map(|q| {
        let hits = interferences(net, q, c);
        (!hits.is_empty()).then(|| {
            let mut parts: Vec<Part> = hits.iter().flat_map(|h| [h.a, h.b]).collect();
            parts.sort_unstable();
            parts.dedup();
            (q.clone(), parts)
        })
    })
}
