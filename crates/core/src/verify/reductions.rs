//! `taut verify`'s check of the reduction CSVs.
//!
//! Each CSV the manifest lists is checked twice:
//! - **against the journal**: the run folded every chunk's partials (count,
//!   sum, min, max, feasible count) into the CSV; the same fold of the
//!   journal's records must give the same bytes, so an edited or truncated
//!   CSV is found exactly;
//! - **against the field it reduces**, where that metric is stored as a
//!   dense field: the reduction is recomputed from the stored values. The
//!   stored values are rounded (float32 fields), so max and min must agree
//!   after rounding the CSV's value to the field's type, the mean within
//!   the rounding and summation error, and the feasible count within the
//!   number of values that lie within rounding of the metric's threshold.

use super::VerifyError;
use crate::engine::{kept_of, Agg};
use crate::output::Manifest;
use crate::study::{FeasibleRule, Metric, Op};

pub use crate::output::report::ReductionReport;

/// A stored dense field, as read by `verify`.
pub struct StoredField<'a> {
    pub metric: Metric,
    pub values: &'a [f64],
    /// Stored as float32 (rounded), else float64.
    pub f32: bool,
}

/// Checks every reduction of `manifest`; `csv_of(file)` reads a CSV from
/// the result, `expected` are the CSVs regenerated from the journal, in the
/// manifest's order.
pub fn check(
    manifest: &Manifest,
    expected: &[(String, String)],
    fields: &[StoredField],
    csv_of: impl Fn(&str) -> Result<String, VerifyError>,
) -> Result<Vec<ReductionReport>, VerifyError> {
    let shape: Vec<usize> = manifest.axes.iter().map(|a| a.values.len()).collect();
    let mut out = Vec::new();
    for (ri, r) in manifest.reductions.iter().enumerate() {
        let text = csv_of(&r.file)?;
        let mut rep = ReductionReport {
            file: r.file.clone(),
            metric: r.metric.clone(),
            over: r.over.clone(),
            cells: 0,
            matches_journal: expected
                .get(ri)
                .is_some_and(|(f, t)| *f == r.file && *t == text),
            recomputed_from_field: false,
            disagreements: 0,
            first_problem: None,
            passed: true,
        };
        if !rep.matches_journal {
            rep.first_problem = Some(match expected.get(ri) {
                Some((f, t)) if *f == r.file => first_difference(t, &text),
                _ => "the journal's plan has no such reduction".into(),
            });
        }
        let bad = |message: String| VerifyError::BadReduction {
            file: r.file.clone(),
            message,
        };
        let metric = Metric::parse(&r.metric).map_err(bad)?;
        let ops: Vec<Op> = r
            .ops
            .iter()
            .map(|o| Op::parse(o).map_err(bad))
            .collect::<Result<_, _>>()?;
        let over: Vec<usize> = r
            .over
            .iter()
            .map(|name| {
                manifest
                    .axes
                    .iter()
                    .position(|a| a.name == *name)
                    .ok_or_else(|| bad(format!("no axis `{name}`")))
            })
            .collect::<Result<_, _>>()?;
        let kept = kept_of(shape.len(), &over);
        let rows: Vec<&str> = text.lines().skip(1).collect();
        rep.cells = rows.len() as u64;
        if let Some(f) = fields.iter().find(|f| f.metric == metric) {
            rep.recomputed_from_field = true;
            let cells = fold_field(f, &shape, &kept);
            if cells.len() != rows.len() {
                rep.disagreements += 1;
                rep.first_problem.get_or_insert(format!(
                    "{} rows, the field gives {} cells",
                    rows.len(),
                    cells.len()
                ));
            }
            for (ci, (row, cell)) in rows.iter().zip(&cells).enumerate() {
                let labels = cell_labels(manifest, &kept, &shape, ci);
                if let Some(why) = compare_row(row, &labels, &ops, cell, f) {
                    rep.disagreements += 1;
                    rep.first_problem.get_or_insert(format!(
                        "row {} ({}): {why}",
                        ci + 1,
                        labels.join(",")
                    ));
                }
            }
        }
        rep.passed = rep.matches_journal && rep.disagreements == 0;
        out.push(rep);
    }
    Ok(out)
}

/// The first line where `want` and `got` differ, in words.
fn first_difference(want: &str, got: &str) -> String {
    let (w, g): (Vec<&str>, Vec<&str>) = (want.lines().collect(), got.lines().collect());
    for i in 0..w.len().max(g.len()) {
        match (w.get(i), g.get(i)) {
            (Some(a), Some(b)) if a == b => continue,
            (Some(a), Some(b)) => {
                return format!("line {}: `{b}`, the journal gives `{a}`", i + 1);
            }
            (Some(a), None) => {
                return format!("line {} is missing (the journal gives `{a}`)", i + 1)
            }
            (None, Some(b)) => return format!("line {} (`{b}`) is not in the journal's", i + 1),
            (None, None) => break,
        }
    }
    "the bytes differ (line endings or a trailing newline)".into()
}

/// One cell of a reduction recomputed from the stored field.
struct Cell {
    agg: Agg,
    /// Its stored values close enough to the metric's feasibility threshold
    /// that rounding to float32 may have moved them across it.
    ambiguous: u64,
}

/// Per cell of the kept axes (row-major, as the engine numbers them), the
/// aggregate of the stored values.
fn fold_field(f: &StoredField, shape: &[usize], kept: &[usize]) -> Vec<Cell> {
    let ncells: usize = kept.iter().map(|&a| shape[a]).product();
    let mut cells: Vec<Cell> = (0..ncells as u64)
        .map(|c| Cell {
            agg: Agg::new(c),
            ambiguous: 0,
        })
        .collect();
    let threshold = f32_threshold(f);
    let mut idx = vec![0usize; shape.len()];
    for &v in f.values {
        let cell = &mut cells[kept.iter().fold(0usize, |c, &a| c * shape[a] + idx[a])];
        cell.agg.push(f.metric, v);
        if let Some(t) = threshold {
            cell.ambiguous +=
                u64::from((v - t).abs() <= 2.0 * f64::from(f32::EPSILON) * t.abs().max(1e-30));
        }
        // advance the row-major multi-index
        for a in (0..shape.len()).rev() {
            idx[a] += 1;
            if idx[a] < shape[a] {
                break;
            }
            idx[a] = 0;
        }
    }
    cells
}

/// The label columns of cell `ci`, as the engine writes them.
fn cell_labels(m: &Manifest, kept: &[usize], shape: &[usize], ci: usize) -> Vec<String> {
    let mut r = ci;
    let mut idx = vec![0; kept.len()];
    for k in (0..kept.len()).rev() {
        idx[k] = r % shape[kept[k]];
        r /= shape[kept[k]];
    }
    kept.iter()
        .zip(&idx)
        .map(|(&a, &i)| match &m.axes[a].labels {
            Some(names) => names.get(i).cloned().unwrap_or_default(),
            None => format!("{}", m.axes[a].values[i]),
        })
        .collect()
}

/// Why one CSV row disagrees with the aggregate recomputed from the field
/// (None: it agrees within the tolerance of the module docs).
fn compare_row(
    row: &str,
    labels: &[String],
    ops: &[Op],
    cell: &Cell,
    f: &StoredField,
) -> Option<String> {
    let agg = &cell.agg;
    let cols: Vec<&str> = row.split(',').collect();
    if cols.len() != labels.len() + ops.len() + 2 {
        return Some(format!(
            "{} columns, expected {}",
            cols.len(),
            labels.len() + ops.len() + 2
        ));
    }
    if cols[..labels.len()] != labels.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        return Some("the axis values differ from the manifest's".into());
    }
    let num = |s: &str| s.parse::<f64>().ok();
    let tail = &cols[labels.len()..];
    let (points, infeasible) = (num(tail[ops.len()]), num(tail[ops.len() + 1]));
    if points != Some(agg.points as f64) || infeasible != Some((agg.points - agg.numeric) as f64) {
        return Some(format!(
            "points/infeasible {}/{}, the field has {}/{}",
            tail[ops.len()],
            tail[ops.len() + 1],
            agg.points,
            agg.points - agg.numeric
        ));
    }
    let round = if f.f32 {
        f64::from(f32::EPSILON)
    } else {
        f64::EPSILON
    };
    let scale = agg.max.abs().max(agg.min.abs());
    for (o, s) in ops.iter().zip(tail) {
        let Some(v) = num(s) else {
            return Some(format!("`{s}` is not a number"));
        };
        let (want, ok) = match o {
            Op::Max | Op::Min | Op::Mean if agg.numeric == 0 => (f64::NAN, v.is_nan()),
            // Rounding is monotonic: the rounded max is the max of the rounded values.
            Op::Max => (agg.max, as_stored(v, f.f32) == agg.max),
            Op::Min => (agg.min, as_stored(v, f.f32) == agg.min),
            Op::Mean => {
                let want = agg.sum / agg.numeric as f64;
                let tol = (round + agg.numeric as f64 * f64::EPSILON) * scale;
                (want, (v - want).abs() <= tol)
            }
            Op::FeasibleFraction => {
                let want = agg.feasible as f64 / agg.points.max(1) as f64;
                let slack = cell.ambiguous as f64 / agg.points.max(1) as f64;
                (want, (v - want).abs() <= slack + 1e-15)
            }
        };
        if !ok {
            return Some(format!("{} = {v}, the field gives {want}", o.name()));
        }
    }
    None
}

fn as_stored(v: f64, f32: bool) -> f64 {
    if f32 {
        f64::from(v as f32)
    } else {
        v
    }
}

/// The feasibility threshold of the field's metric when its values are
/// rounded to float32 (so rounding may move a value across it); `None` for
/// float64 fields and metrics with no threshold.
fn f32_threshold(f: &StoredField) -> Option<f64> {
    if !f.f32 {
        return None;
    }
    match f.metric.feasible_rule() {
        FeasibleRule::BelowOne | FeasibleRule::AtLeastOne => Some(1.0),
        FeasibleRule::Positive => Some(0.0),
        FeasibleRule::Never => None,
    }
}
