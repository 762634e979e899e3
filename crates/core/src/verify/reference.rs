//! The references of one sampled point: each wanted metric's own
//! ([`crate::metric::MetricDef::reference`], in the metric's file), all
//! sharing one [`RefPoint`], so the LP `S∞` and the QR least-squares
//! tensions are computed once per point whatever asks for them.

use crate::engine::point::point_inputs;
use crate::metric::{BoxRef, Ref, RefPoint};
use crate::study::{Metric, Study};

/// References of the `wanted` metrics at one point.
pub(super) fn references(study: &Study, flat: u64, wanted: &[Metric]) -> Vec<Ref> {
    let Ok(p) = point_inputs(study, flat) else {
        return vec![Ref::Infeasible; wanted.len()];
    };
    let torque_box = study.torque_box.as_ref().map(|b| BoxRef {
        center: &b.center,
        half: &b.half,
    });
    let point = RefPoint::with_range(&p.g, &p.f_min, &p.f_max, &p.tau, torque_box);
    wanted.iter().map(|m| m.def().reference(&point)).collect()
}

/// The torque box's vertex count (1 without a box).
pub(super) fn vertex_count(study: &Study) -> usize {
    crate::metric::reference::vertex_count(study.torque_box.as_ref().map(|b| b.half.as_slice()))
}
