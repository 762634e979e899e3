//! `s_inf`: `S∞`, the minimal saturation (MATH.md §2; facets §4 or the
//! exchange §4.3).

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};

pub struct SInf;

impl MetricDef for SInf {
    fn name(&self) -> &'static str {
        "s_inf"
    }
    fn summary(&self) -> &'static str {
        "`S∞`, the minimal saturation over all tensions that give the torque"
    }
    fn shown(&self) -> Shown {
        Shown::percent("S∞")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::BelowOne
    }
    fn needs(&self) -> Needs {
        Needs {
            s_inf: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        out.copy_from_slice(line.s_inf);
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        point.s_inf_lp()
    }
    fn reference_method(&self, _nverts: usize) -> String {
        "Clarabel LP S∞ (MATH.md §5), f64".into()
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/s_inf.wgsl"))
    }
}
