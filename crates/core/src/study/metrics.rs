//! What a study computes and writes: `metrics`, `fields`, `dtype`,
//! `[[reduce]]` and `chunk_points`.

use super::file::{ReduceFile, StudyFile};
use super::{default_chunk_points, Axis, Dtype, FeasibleRule, Metric, Op, Reduction, StudyError};

/// `what` (`metrics` or `fields`): each a known metric, none twice.
fn metric_list(what: &str, v: &[String], shown: &str) -> Result<Vec<Metric>, StudyError> {
    let mut out = Vec::new();
    for s in v {
        let m = Metric::parse(s).map_err(|message| StudyError::UnknownMetric {
            path: shown.to_string(),
            context: format!("`{what}`"),
            metric: s.clone(),
            message,
        })?;
        if out.contains(&m) {
            return Err(StudyError::invalid(
                shown,
                format!("`{what}`: `{s}` is listed twice"),
            ));
        }
        out.push(m);
    }
    Ok(out)
}

/// `metrics` (not empty) and `fields` (by default the metrics; each one of them).
pub(super) fn metrics_and_fields(
    file: &StudyFile,
    shown: &str,
) -> Result<(Vec<Metric>, Vec<Metric>), StudyError> {
    let metrics = metric_list("metrics", &file.metrics, shown)?;
    if metrics.is_empty() {
        return Err(StudyError::invalid(
            shown,
            "`metrics` is empty (e.g. metrics = [\"s_inf\", \"s_ls\"])",
        ));
    }
    let fields = match &file.fields {
        Some(f) => metric_list("fields", f, shown)?,
        None => metrics.clone(),
    };
    if let Some(m) = fields.iter().find(|m| !metrics.contains(m)) {
        return Err(StudyError::invalid(
            shown,
            format!("`fields`: `{}` is not in `metrics`", m.name()),
        ));
    }
    Ok((metrics, fields))
}

/// `dtype`: `"f32"` (the default) or `"f64"`.
pub(super) fn dtype(file: &StudyFile, shown: &str) -> Result<Dtype, StudyError> {
    match file.dtype.as_deref() {
        None | Some("f32") => Ok(Dtype::F32),
        Some("f64") => Ok(Dtype::F64),
        Some(other) => Err(StudyError::invalid(
            shown,
            format!("`dtype` must be \"f32\" or \"f64\", got \"{other}\""),
        )),
    }
}

/// Every `[[reduce]]`, checked against the metrics and the axes.
pub(super) fn reductions(
    reduce: &[ReduceFile],
    metrics: &[Metric],
    axes: &[Axis],
    shown: &str,
) -> Result<Vec<Reduction>, StudyError> {
    reduce
        .iter()
        .enumerate()
        .map(|(ri, r)| reduction(ri, r, metrics, axes, shown))
        .collect()
}

/// `reduce[ri]`: its metric, the axes it reduces (sorted) and its operations.
fn reduction(
    ri: usize,
    r: &ReduceFile,
    metrics: &[Metric],
    axes: &[Axis],
    shown: &str,
) -> Result<Reduction, StudyError> {
    let bad = |message: String| StudyError::invalid(shown, message);
    let at = format!("reduce[{ri}]");
    let metric = Metric::parse(&r.metric).map_err(|message| StudyError::UnknownMetric {
        path: shown.to_string(),
        context: format!("{at}.metric"),
        metric: r.metric.clone(),
        message,
    })?;
    if !metrics.contains(&metric) {
        return Err(bad(format!(
            "{at}.metric: `{}` is not in `metrics`",
            r.metric
        )));
    }
    let mut over = Vec::new();
    for o in &r.over {
        let i = axes.iter().position(|a| a.name == *o).ok_or_else(|| {
            let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
            bad(format!(
                "{at}.over: no axis `{o}` (axes: {})",
                names.join(", ")
            ))
        })?;
        if over.contains(&i) {
            return Err(bad(format!("{at}.over: `{o}` listed twice")));
        }
        over.push(i);
    }
    over.sort_unstable();
    if over.is_empty() {
        return Err(bad(format!("{at}.over is empty: name the axes to reduce")));
    }
    let ops = r
        .ops
        .iter()
        .map(|o| Op::parse(o).map_err(|e| bad(format!("{at}.ops: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    if ops.is_empty() {
        return Err(bad(format!(
            "{at}.ops is empty (max, min, mean, feasible_fraction)"
        )));
    }
    if metric.feasible_rule() == FeasibleRule::Never && ops.contains(&Op::FeasibleFraction) {
        return Err(bad(format!(
            "{at}: feasible_fraction has no meaning for `{}` (not a saturation)",
            metric.name()
        )));
    }
    Ok(Reduction { metric, over, ops })
}

/// `chunk_points` (≥ 1), by default [`default_chunk_points`] of the grid.
pub(super) fn chunk_points(
    file: &StudyFile,
    axes: &[Axis],
    shown: &str,
) -> Result<u64, StudyError> {
    let total: u64 = axes.iter().map(|a| a.len() as u64).product();
    match file.chunk_points {
        Some(0) => Err(StudyError::invalid(shown, "`chunk_points` must be ≥ 1")),
        Some(c) => Ok(c),
        None => Ok(default_chunk_points(total)),
    }
}
