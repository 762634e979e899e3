//! `alpha_box`: the box scale `α*_box`, how far the torque box may grow
//! around the point's own (fixed) torque `τ + c` (MATH.md §6).

use super::reference::alpha_lp_from;
use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};
use nalgebra::DVector;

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
        if !point.own_in_range() {
            return Ref::Infeasible;
        }
        let center = point.box_center();
        let verts = point.box_vertices();
        if verts.iter().any(|v| !point.in_range(v)) {
            return Ref::Value(0.0);
        }
        match point.s_inf_lp_at(&center) {
            Ref::Value(s) if s >= 1.0 - 1e-9 => return Ref::Value(0.0),
            Ref::Value(_) => {}
            other => return other,
        }
        let dec = point.dec();
        let p0 = point.base_tensions(&center);
        let mut a = f64::INFINITY;
        for v in verts {
            let delta: Vec<f64> = v.iter().zip(&center).map(|(x, c)| x - c).collect();
            let p = &dec.pinv * DVector::from_column_slice(&delta);
            match alpha_lp_from(&p0, &p, &dec.null, &point.fy) {
                Ok(av) => a = a.min(av),
                Err(e) => return Ref::Failed(e),
            }
        }
        Ref::Value(a)
    }
    fn reference_method(&self, nverts: usize) -> String {
        format!(
            "min over the {nverts} vertices δ_v of ±h of the LP max α (0 ≤ G⁺(τ + c) + α G⁺δ_v + G⊥λ ≤ f_y); 0 when S∞_LP(τ + c) ≥ 1 or the box leaves range G"
        )
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../shaders/metrics/alpha_box.wgsl"))
    }
}
