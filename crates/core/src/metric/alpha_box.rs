//! `alpha_box`: the box scale `α*_box`, how far the torque box may grow
//! around the point's own (fixed) torque `τ + c` (MATH.md §6).

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};

pub struct AlphaBox;

impl MetricDef for AlphaBox {
    fn name(&self) -> &'static str {
        "alpha_box"
    }
    fn summary(&self) -> &'static str {
        "the box scale `α*_box`: how far the torque box may grow around the point's own torque"
    }
    fn shown(&self) -> Shown {
        Shown::plain("α*box", "")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::AtLeastOne
    }
    fn needs(&self) -> Needs {
        Needs {
            torque_box: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        line.for_each_box(|j, center, half| out[j] = line.p.alpha_box(center, half));
    }
    /// Per vertex `δ_v` of `±h`, the LP's largest step from the point's own
    /// torque `τ + c` (its tensions `G⁺(τ + c)`) along `G⁺δ_v`.
    fn reference(&self, point: &RefPoint) -> Ref {
        // the box grown about the point's own torque τ + c
        point.box_scale(&point.box_center())
    }
    fn reference_method(&self, nverts: usize) -> String {
        format!(
            "min over the {nverts} vertices δ_v of ±h of the LP max α (0 ≤ G⁺(τ + c) + α G⁺δ_v + G⊥λ ≤ f_y); 0 when S∞_LP(τ + c) ≥ 1 or the box leaves range G"
        )
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/alpha_box.wgsl"))
    }
}
