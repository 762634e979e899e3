//! `alpha`: the sustainable torque scale `α*` of the torque box around the
//! point's torque: the largest `α` with `S∞ ≤ 1` on the whole box scaled
//! by `α` about 0 (MATH.md §6).

use super::reference::alpha_lp_from;
use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};
use nalgebra::DVector;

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
        if !point.own_in_range() {
            return Ref::Infeasible;
        }
        let verts = point.box_vertices();
        // A box leaving range(G) cannot be sustained at any scale > 0: α* = 0.
        if verts.iter().any(|v| !point.in_range(v)) {
            return Ref::Value(0.0);
        }
        // Zero torque already saturated (no strictly admissible prestress): α* = 0.
        match point.s_inf_lp_at(&vec![0.0; point.tau.len()]) {
            Ref::Value(s0) if s0 >= 1.0 - 1e-9 => return Ref::Value(0.0),
            Ref::Value(_) => {}
            other => return other,
        }
        let dec = point.dec();
        // the tensions above f_min at zero torque (0 for ranges [0, f_y])
        let p0 = point.base_tensions(&vec![0.0; point.tau.len()]);
        let mut a = f64::INFINITY;
        for v in verts {
            let p = &dec.pinv * DVector::from_column_slice(&v);
            match alpha_lp_from(&p0, &p, &dec.null, &point.fy) {
                Ok(av) => a = a.min(av),
                Err(e) => return Ref::Failed(e),
            }
        }
        Ref::Value(a)
    }
    fn reference_method(&self, nverts: usize) -> String {
        format!(
            "min over the {nverts} torque-box vertices of the LP max α (0 ≤ α G⁺τ_v + G⊥λ ≤ f_y); 0 when S∞_LP(0) ≥ 1 or the box leaves range G"
        )
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../shaders/metrics/alpha.wgsl"))
    }
}
