//! `alpha`: the sustainable torque scale `α*` of the torque box around the
//! point's torque: the largest `α` with `S∞ ≤ 1` on the whole box scaled
//! by `α` about 0 (MATH.md §6).

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};

pub struct Alpha;

impl MetricDef for Alpha {
    fn name(&self) -> &'static str {
        "alpha"
    }
    fn summary(&self) -> &'static str {
        "the sustainable torque scale `α*` of the torque box around the point's torque"
    }
    fn shown(&self) -> Shown {
        Shown::plain("α*", "")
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
        line.for_each_box(|j, center, half| out[j] = line.p.alpha(center, half));
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        // the box scaled about zero torque
        point.box_scale(&vec![0.0; point.tau.len()])
    }
    fn reference_method(&self, nverts: usize) -> String {
        format!(
            "min over the {nverts} torque-box vertices of the LP max α (0 ≤ α G⁺τ_v + G⊥λ ≤ f_y); 0 when S∞_LP(0) ≥ 1 or the box leaves range G"
        )
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/alpha.wgsl"))
    }
}
