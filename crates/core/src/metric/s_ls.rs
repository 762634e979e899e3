//! `s_ls`: `S₂`, the saturation of the least-squares tensions
//! `t₂ = t_d + G⁺(τ − G t_d)` (MATH.md §3).

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};
use crate::saturation::saturation_of;

pub struct SLs;

impl MetricDef for SLs {
    fn name(&self) -> &'static str {
        "s_ls"
    }
    fn summary(&self) -> &'static str {
        "`S₂`, the saturation of the least-squares tensions `t₂`"
    }
    fn shown(&self) -> Shown {
        Shown::percent("S₂")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::BelowOne
    }
    fn needs(&self) -> Needs {
        Needs {
            s_ls: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        out.copy_from_slice(line.s_ls);
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        point.with_ls(|t2, _| saturation_of(t2, &point.fy))
    }
    fn reference_method(&self, _nverts: usize) -> String {
        "S(t₂), t₂ = t_d + G⁺(τ − G t_d), G⁺ from a column-pivoted QR, f64".into()
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/s_ls.wgsl"))
    }
}
