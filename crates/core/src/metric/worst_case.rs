//! `worst_case`: `max S∞` over the torque box around the point's torque
//! (MATH.md §6: the box's vertices suffice).

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};

pub struct WorstCase;

impl MetricDef for WorstCase {
    fn name(&self) -> &'static str {
        "worst_case"
    }
    fn summary(&self) -> &'static str {
        "`max S∞` over the torque box around the point's torque"
    }
    fn shown(&self) -> Shown {
        Shown::percent("max S∞ over T")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::BelowOne
    }
    fn needs(&self) -> Needs {
        Needs {
            torque_box: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        line.for_each_box(|j, center, half| {
            out[j] = line.p.worst_case(center, half).unwrap_or(f64::NAN);
        });
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        if !point.own_in_range() {
            return Ref::Infeasible;
        }
        let mut worst = 0.0f64;
        for v in point.box_vertices() {
            match point.s_inf_lp_at(&v) {
                Ref::Value(s) => worst = worst.max(s),
                other => return other,
            }
        }
        Ref::Value(worst)
    }
    fn reference_method(&self, nverts: usize) -> String {
        format!("max of the LP S∞ over the {nverts} torque-box vertices")
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/worst_case.wgsl"))
    }
}
