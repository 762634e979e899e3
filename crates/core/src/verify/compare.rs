//! Stored values against their references: the report of one field and
//! the point-by-point comparison that fills it in (by [`Tolerance`]).

use super::load::Field;
use super::tolerance::Tolerance;
use crate::metric::{Ref, TolRule};
use crate::output::report::{Coord, FieldReport, PointReport};
use crate::output::{FieldEntry, Manifest};
use crate::study::{Metric, Study};

/// The report of field `f` (stored as `entry`) before any point is compared:
/// how its reference is computed, or why it is not checked, and its tolerance.
pub(super) fn describe(f: &Field, entry: &FieldEntry, nverts: usize) -> FieldReport {
    let rule = f.metric.def().tolerance();
    let scale_name = match rule {
        TolRule::HalfMinYield => "min f_y/2",
        TolRule::Unit | TolRule::RatioOfSInf => "1",
    };
    let method = f.metric.def().reference_method(nverts);
    FieldReport::new(
        entry.name.clone(),
        entry.file.clone(),
        match &f.not_checkable {
            Some(why) => format!("not checkable by LP: {why}"),
            None => method,
        },
        f.not_checkable.is_none(),
        if rule == TolRule::RatioOfSInf {
            format!(
                "propagated from S₂ and S∞: (tol(S₂) + r·tol(S∞))/S∞ + rounding·r, tol(S) = {}",
                f.tol.describe("1")
            )
        } else {
            f.tol.describe(scale_name)
        },
    )
}

/// What [`compare_field`] compares: the sampled points (flat indices), the
/// stored field, and per sample index the reference (and the LP `S∞`, for the
/// ratio's tolerance); per flat index the tolerance scale and the coordinates.
pub(super) struct Inputs<'a> {
    pub(super) points: &'a [u64],
    pub(super) stored: &'a [f64],
    pub(super) reference: &'a (dyn Fn(usize) -> &'a Ref + Sync),
    pub(super) s_inf: &'a (dyn Fn(usize) -> Option<&'a Ref> + Sync),
    pub(super) scale: &'a (dyn Fn(u64) -> f64 + Sync),
    pub(super) coords: &'a (dyn Fn(u64) -> Vec<Coord> + Sync),
}

/// Compares one field with its references into `rep`.
pub(super) fn compare_field(
    rep: &mut FieldReport,
    metric: Metric,
    tolerance: Tolerance,
    inp: &Inputs,
) {
    let mut worst_key = -1.0f64;
    for (pi, &flat) in inp.points.iter().enumerate() {
        rep.points += 1;
        let stored = inp.stored[flat as usize];
        let reference = (inp.reference)(pi);
        let point = |err: Option<f64>, tol: Option<f64>, reference: String| PointReport {
            flat,
            coords: (inp.coords)(flat),
            stored: fmt_value(stored),
            reference,
            error: err,
            tolerance: tol,
        };
        match reference {
            Ref::Failed(why) => {
                rep.unverified += 1;
                if rep.unverified_points.len() < 5 {
                    rep.unverified_points.push(format!(
                        "{}: {why}",
                        point(None, None, String::new()).place()
                    ));
                }
            }
            Ref::Skipped => rep.skipped += 1,
            Ref::Infeasible if stored.is_nan() => rep.both_infeasible += 1,
            Ref::Infeasible => {
                rep.mask_disagreements += 1;
                let p = point(None, None, "infeasible".into());
                if worst_key < f64::INFINITY {
                    worst_key = f64::INFINITY;
                    rep.worst = Some(p.clone());
                }
                if rep.failures.len() < 10 {
                    rep.failures.push(p);
                }
            }
            Ref::Value(v) if stored.is_nan() => {
                rep.mask_disagreements += 1;
                let p = point(None, None, fmt_value(*v));
                if worst_key < f64::INFINITY {
                    worst_key = f64::INFINITY;
                    rep.worst = Some(p.clone());
                }
                if rep.failures.len() < 10 {
                    rep.failures.push(p);
                }
            }
            Ref::Value(v) => {
                rep.compared += 1;
                let v = *v;
                let scale = (inp.scale)(flat);
                let err = if stored == v {
                    0.0 // equal infinities included
                } else {
                    (stored - v).abs()
                };
                let tol = if metric.def().tolerance() == TolRule::RatioOfSInf {
                    // The ratio's references always include the LP S∞.
                    let sref = match (inp.s_inf)(pi) {
                        Some(Ref::Value(s)) => *s,
                        _ => f64::NAN,
                    };
                    let s2 = v * sref;
                    (tolerance.at(s2, 1.0) + v * tolerance.at(sref, 1.0)) / sref
                        + tolerance.rounding * v.abs()
                } else {
                    tolerance.at(v, scale)
                };
                let rel = err / scale.max(v.abs());
                rep.max_abs_error = rep.max_abs_error.max(err);
                rep.max_rel_error =
                    rep.max_rel_error
                        .max(if rel.is_nan() { f64::INFINITY } else { rel });
                let key = if err == 0.0 { 0.0 } else { err / tol };
                let key = if key.is_nan() { f64::INFINITY } else { key };
                rep.max_error_over_tolerance = rep.max_error_over_tolerance.max(key);
                let over = key > 1.0;
                if key > worst_key || rep.worst.is_none() {
                    worst_key = key;
                    rep.worst = Some(point(Some(err), Some(tol), fmt_value(v)));
                }
                if over {
                    rep.over_tolerance += 1;
                    if rep.failures.len() < 10 {
                        rep.failures.push(point(Some(err), Some(tol), fmt_value(v)));
                    }
                }
            }
        }
    }
    rep.passed = rep.mask_disagreements == 0 && rep.over_tolerance == 0;
}

fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        "infeasible".into()
    } else {
        format!("{v:.9}")
    }
}

pub(super) fn coords(study: &Study, m: &Manifest, flat: u64) -> Vec<Coord> {
    let mut r = flat;
    let mut idx = vec![0usize; study.axes.len()];
    for k in (0..study.axes.len()).rev() {
        let len = study.axes[k].len() as u64;
        idx[k] = (r % len) as usize;
        r /= len;
    }
    study
        .axes
        .iter()
        .zip(&idx)
        .enumerate()
        .map(|(a, (ax, &i))| Coord {
            axis: ax.name.clone(),
            index: i,
            value: m.axes[a]
                .labels
                .as_ref()
                .and_then(|l| l.get(i).cloned())
                .unwrap_or_else(|| format!("{}", ax.values[i])),
            unit: ax.unit.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::report::VerifyReport;

    #[test]
    fn tolerances_follow_backend_and_dtype() {
        let c32 = Tolerance::for_field("cpu", "float32");
        assert_eq!(c32.rel, 1e-6);
        assert!((c32.at(2.0, 1.0) - (2e-6 + 2.0 * f32::EPSILON as f64)).abs() < 1e-18);
        assert!((Tolerance::for_field("cpu", "float64").at(0.5, 1.0) - 1e-7).abs() < 1e-20);
        assert!((Tolerance::for_field("gpu", "float64").at(3.0, 1.0) - 3e-4).abs() < 1e-18);
        assert_eq!(Tolerance::for_field("cpu+gpu", "float64").rel, 1e-4);
    }

    fn blank(metric: Metric) -> FieldReport {
        FieldReport::new(
            metric.name().into(),
            String::new(),
            String::new(),
            true,
            String::new(),
        )
    }

    #[test]
    fn lp_failures_are_unverified_never_agreement() {
        let refs = [
            Ref::Value(0.5),
            Ref::Failed("MaxIterations".into()),
            Ref::Infeasible,
            Ref::Skipped,
        ];
        let stored = [0.5, 0.25, f64::NAN, 7.0];
        let points = [0u64, 1, 2, 3];
        let mut rep = blank(Metric::S_INF);
        compare_field(
            &mut rep,
            Metric::S_INF,
            Tolerance::for_field("cpu", "float64"),
            &Inputs {
                points: &points,
                stored: &stored,
                reference: &|i| &refs[i],
                s_inf: &|i| Some(&refs[i]),
                scale: &|_| 1.0,
                coords: &|_| Vec::new(),
            },
        );
        assert_eq!(
            (
                rep.points,
                rep.compared,
                rep.unverified,
                rep.both_infeasible,
                rep.skipped
            ),
            (4, 1, 1, 1, 1)
        );
        assert!(rep.passed, "no disagreement among the verified points");
        assert_eq!(rep.unverified_points.len(), 1);
        assert!(rep.unverified_points[0].contains("MaxIterations"));
        let report = VerifyReport {
            dir: "d".into(),
            backend: "cpu".into(),
            samples: Some(4),
            seed: 1,
            points_total: 4,
            points_checked: 4,
            seconds: 0.0,
            passed: true,
            complete: rep.unverified == 0,
            fields: vec![rep],
            reductions: Vec::new(),
        };
        assert_eq!(report.exit_code(), 3, "unverified points do not pass");
        assert!(report.render().contains("INCOMPLETE"));
    }

    #[test]
    fn infinite_errors_survive_a_json_round_trip() {
        let refs = [Ref::Value(0.5)];
        let stored = [f64::INFINITY];
        let mut rep = blank(Metric::ALPHA);
        compare_field(
            &mut rep,
            Metric::ALPHA,
            Tolerance::for_field("gpu", "float32"),
            &Inputs {
                points: &[0],
                stored: &stored,
                reference: &|i| &refs[i],
                s_inf: &|_| None,
                scale: &|_| 1.0,
                coords: &|_| Vec::new(),
            },
        );
        assert!(!rep.passed);
        assert_eq!(rep.max_abs_error, f64::INFINITY);
        let text = serde_json::to_string(&rep).unwrap();
        let back: FieldReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back.max_abs_error, f64::INFINITY);
        assert_eq!(back.worst.unwrap().error, Some(f64::INFINITY));
    }
}
