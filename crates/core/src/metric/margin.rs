//! `margin`: `μ = (1 − S∞)·min f_y / 2` (N), how far the worst tendon is
//! from slack or yield at the best tensions.

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown, TolRule};

pub struct Margin;

impl MetricDef for Margin {
    fn name(&self) -> &'static str {
        "margin"
    }
    fn summary(&self) -> &'static str {
        "`μ = (1 − S∞)·min f_y / 2` (N)"
    }
    fn shown(&self) -> Shown {
        Shown::plain("μ", "N")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::Positive
    }
    fn needs(&self) -> Needs {
        Needs {
            s_inf: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        for (o, a) in out.iter_mut().zip(line.s_inf) {
            *o = line.p.margin(*a);
        }
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        let min_fy = point.min_fy();
        point.s_inf_lp().map(|s| (1.0 - s) * min_fy / 2.0)
    }
    fn reference_method(&self, _nverts: usize) -> String {
        "(1 − S∞_LP)·min f_y / 2, f64".into()
    }
    fn tolerance(&self) -> TolRule {
        TolRule::HalfMinYield
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/margin.wgsl"))
    }
}
