//! `ratio`: `S₂ / S∞ ≥ 1`, what the least-squares tensions lose against
//! the best ones (1 where both are 0).

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown, TolRule};
use crate::saturation::saturation_of;

/// Below this LP `S∞` the ratio `S₂/S∞` is not checked (ill-conditioned).
pub const RATIO_MIN_S_INF: f64 = 1e-6;

pub struct Ratio;

impl MetricDef for Ratio {
    fn name(&self) -> &'static str {
        "ratio"
    }
    fn summary(&self) -> &'static str {
        "`S₂ / S∞ ≥ 1` (1 where both are 0)"
    }
    fn shown(&self) -> Shown {
        Shown::plain("S₂/S∞", "")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::Never
    }
    fn needs(&self) -> Needs {
        Needs {
            s_inf: true,
            s_ls: true,
            ..Needs::default()
        }
    }
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        for (o, (a, b)) in out.iter_mut().zip(line.s_inf.iter().zip(line.s_ls)) {
            *o = if *a == 0.0 {
                if *b == 0.0 {
                    1.0
                } else {
                    f64::INFINITY
                }
            } else {
                b / a
            };
        }
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        let s2 = point.with_ls(|t2, _| saturation_of(t2, &point.fy));
        match (point.s_inf_lp(), s2) {
            (Ref::Value(a), Ref::Value(_)) if a < RATIO_MIN_S_INF => Ref::Skipped,
            (Ref::Value(a), Ref::Value(b)) => Ref::Value(b / a),
            (Ref::Failed(e), _) | (_, Ref::Failed(e)) => Ref::Failed(e),
            _ => Ref::Infeasible,
        }
    }
    fn reference_method(&self, _nverts: usize) -> String {
        format!("S₂_ref / S∞_LP (skipped where S∞_LP < {RATIO_MIN_S_INF:e})")
    }
    fn tolerance(&self) -> TolRule {
        TolRule::RatioOfSInf
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/ratio.wgsl"))
    }
}
