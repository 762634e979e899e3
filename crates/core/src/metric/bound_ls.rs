//! `bound_ls`: the paper's §4 upper bound `k₁ + k₂‖τ‖∞` on `S₂`.

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};

pub struct BoundLs;

impl MetricDef for BoundLs {
    fn name(&self) -> &'static str {
        "bound_ls"
    }
    fn summary(&self) -> &'static str {
        "the paper's §4 upper bound `k₁ + k₂‖τ‖∞` on `S₂`"
    }
    fn shown(&self) -> Shown {
        Shown::percent("§4 bound on S₂")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::BelowOne
    }
    fn needs(&self) -> Needs {
        Needs {
            tau_norm: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        line.for_each_tau(|j, tau| out[j] = line.p.ls_bound(tau));
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        point.with_ls(|_, bound| bound)
    }
    fn reference_method(&self, _nverts: usize) -> String {
        "k₁ + k₂‖τ‖∞ with the QR G⁺ (closed form; not an LP quantity)".into()
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/bound_ls.wgsl"))
    }
}
