//! What a figure shows, before it is checked against a result: the shape
//! shared by `taut plot` flags and `[[plot]]` tables of a study file.
//!
//! Selections are strings a user types: `AXIS=VALUE` fixes an axis at the
//! grid value nearest `VALUE` (in the axis unit), `AXIS=#K` at index `K`, and
//! `network=NAME` by label. An operand `METRIC[@AXIS=VALUE…]` is a field with
//! its own selections (they override the figure's `--fix`), so a difference
//! between two networks reads `s_inf@network=A` minus `s_inf@network=B`.

use super::file::{NumberOrText, PlotFile};
use super::StudyError;
use std::path::PathBuf;

/// The kinds of figure (docs/guide/plots.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// A metric over two axes, colour map and level curves.
    Heatmap,
    /// `A − B` over two axes (diverging colour map, level curve at 0).
    Difference,
    /// `A / B` over two axes (e.g. `S₂/S∞`).
    Ratio,
    /// Metrics along one axis.
    Line,
    /// `S∞`, `S₂` and the §4 upper bound `bound_ls` along one axis.
    Bounds,
}

impl PlotKind {
    pub const NAMES: &'static str = "heatmap, difference, ratio, line, bounds";

    pub fn parse(s: &str) -> Result<PlotKind, String> {
        match s {
            "heatmap" => Ok(PlotKind::Heatmap),
            "difference" => Ok(PlotKind::Difference),
            "ratio" => Ok(PlotKind::Ratio),
            "line" => Ok(PlotKind::Line),
            "bounds" => Ok(PlotKind::Bounds),
            _ => Err(format!("unknown plot kind `{s}` ({})", PlotKind::NAMES)),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            PlotKind::Heatmap => "heatmap",
            PlotKind::Difference => "difference",
            PlotKind::Ratio => "ratio",
            PlotKind::Line => "line",
            PlotKind::Bounds => "bounds",
        }
    }

    /// Whether the figure is a map over two axes.
    pub fn is_map(self) -> bool {
        matches!(
            self,
            PlotKind::Heatmap | PlotKind::Difference | PlotKind::Ratio
        )
    }

    /// Whether a panel combines two operands.
    pub fn is_comparison(self) -> bool {
        matches!(self, PlotKind::Difference | PlotKind::Ratio)
    }
}

/// How an axis is held fixed.
#[derive(Clone, Debug, PartialEq)]
pub enum FixValue {
    /// The `K`-th grid value (`#K`).
    Index(usize),
    /// The grid value nearest this one, in the axis unit.
    Value(f64),
    /// A label of the `network` axis.
    Label(String),
}

impl FixValue {
    /// `#K`, a number (a trailing unit such as `deg` or `Nm` is ignored), or a label.
    pub fn parse(s: &str) -> Result<FixValue, String> {
        let s = s.trim();
        if let Some(k) = s.strip_prefix('#') {
            return k
                .parse()
                .map(FixValue::Index)
                .map_err(|_| format!("`{s}`: write #K with K a grid index, e.g. #0"));
        }
        let num = ["deg", "rad", "Nm", "N", "m"]
            .iter()
            .find_map(|u| s.strip_suffix(u))
            .unwrap_or(s);
        if let Ok(v) = num.trim().parse::<f64>() {
            if !v.is_finite() {
                return Err(format!("`{s}` is not a finite number"));
            }
            return Ok(FixValue::Value(v));
        }
        if s.is_empty() {
            return Err("empty value: write AXIS=VALUE, AXIS=#INDEX or network=NAME".into());
        }
        Ok(FixValue::Label(s.to_string()))
    }
}

impl std::fmt::Display for FixValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FixValue::Index(k) => write!(f, "#{k}"),
            FixValue::Value(v) => write!(f, "{v}"),
            FixValue::Label(s) => write!(f, "{s}"),
        }
    }
}

/// `AXIS=VALUE`.
#[derive(Clone, Debug, PartialEq)]
pub struct Fix {
    pub axis: String,
    pub value: FixValue,
}

impl Fix {
    pub fn parse(s: &str) -> Result<Fix, String> {
        let (a, v) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: write AXIS=VALUE, AXIS=#INDEX or network=NAME"))?;
        let axis = a.trim();
        if axis.is_empty() {
            return Err(format!("`{s}`: the axis name is empty"));
        }
        Ok(Fix {
            axis: axis.to_string(),
            value: FixValue::parse(v)?,
        })
    }
}

/// A field with its own selections: `METRIC[@AXIS=VALUE…]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Operand {
    pub metric: String,
    pub fix: Vec<Fix>,
}

impl Operand {
    pub fn parse(s: &str) -> Result<Operand, String> {
        let mut parts = s.split('@');
        let metric = parts.next().unwrap_or("").trim().to_string();
        if metric.is_empty() {
            return Err(format!("`{s}`: write METRIC or METRIC@AXIS=VALUE"));
        }
        let fix = parts.map(Fix::parse).collect::<Result<Vec<_>, _>>()?;
        Ok(Operand { metric, fix })
    }

    pub fn of(metric: &str) -> Operand {
        Operand {
            metric: metric.to_string(),
            fix: Vec::new(),
        }
    }
}

/// One panel named explicitly: an operand (and a second one for comparisons).
#[derive(Clone, Debug, PartialEq)]
pub struct PanelSpec {
    pub a: Operand,
    pub b: Option<Operand>,
    pub label: Option<String>,
}

/// A figure request. Without `panels`, every operand of `metrics` makes one
/// panel per network (when the result has a `network` axis that is neither
/// plotted nor fixed).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotRequest {
    pub kind: PlotKind,
    pub metrics: Vec<Operand>,
    /// The second operand of `difference`/`ratio` (`A − vs`, `A / vs`).
    pub vs: Option<Operand>,
    pub panels: Vec<PanelSpec>,
    pub x: Option<String>,
    pub y: Option<String>,
    pub fix: Vec<Fix>,
    /// Level curves in display units (percent for saturations).
    pub levels: Option<Vec<f64>>,
    /// Colour (maps) or value (lines) range in display units.
    pub range: Option<[f64; 2]>,
    pub title: Option<String>,
    /// What the values are, for the colour bar or value axis (default: the
    /// metric's symbol and unit, e.g. `S∞ (%)`).
    pub value_label: Option<String>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    /// Output file, `.png` or `.svg`.
    pub file: PathBuf,
}

impl PlotRequest {
    /// A heatmap of `metrics` with every other choice left to its default.
    pub fn heatmap(metrics: &[&str], file: impl Into<PathBuf>) -> PlotRequest {
        PlotRequest {
            kind: PlotKind::Heatmap,
            metrics: metrics.iter().map(|m| Operand::of(m)).collect(),
            vs: None,
            panels: Vec::new(),
            x: None,
            y: None,
            fix: Vec::new(),
            levels: None,
            range: None,
            title: None,
            value_label: None,
            width: None,
            height: None,
            file: file.into(),
        }
    }
}

/// The `[[plot]]` tables of a study as requests, each writing its own file
/// (whether each fits the result the study will have is checked by
/// `taut_plot::check_study`: plots consume results; the study does not
/// depend on them).
pub(super) fn requests(files: &[PlotFile], shown: &str) -> Result<Vec<PlotRequest>, StudyError> {
    let bad = |message: String| StudyError::invalid(shown, message);
    let mut plots: Vec<PlotRequest> = Vec::new();
    for (i, p) in files.iter().enumerate() {
        let req = request(p, i).map_err(|e| bad(format!("plot[{i}]: {e}")))?;
        plots.push(req);
    }
    if let Some(f) = plots.iter().enumerate().find_map(|(i, p)| {
        plots[..i]
            .iter()
            .any(|q| q.file == p.file)
            .then_some(&p.file)
    }) {
        return Err(bad(format!(
            "two [[plot]]s write `{}`; give each its own `file`",
            f.display()
        )));
    }
    Ok(plots)
}

fn fixes(t: &std::collections::BTreeMap<String, NumberOrText>) -> Result<Vec<Fix>, String> {
    t.iter()
        .map(|(axis, v)| {
            let value = match v {
                NumberOrText::Number(x) => FixValue::Value(*x),
                NumberOrText::Text(s) => FixValue::parse(s)?,
            };
            Ok(Fix {
                axis: axis.clone(),
                value,
            })
        })
        .collect()
}

/// A `[[plot]]` table as a request (checked against the study by the caller).
fn request(p: &PlotFile, i: usize) -> Result<PlotRequest, String> {
    let kind = match &p.kind {
        Some(k) => PlotKind::parse(k)?,
        None => PlotKind::Heatmap,
    };
    let mut metrics: Vec<Operand> = Vec::new();
    match (&p.metric, &p.metrics) {
        (Some(_), Some(_)) => return Err("give `metric` or `metrics`, not both".into()),
        (Some(m), None) => metrics.push(Operand::parse(m)?),
        (None, Some(ms)) => {
            for m in ms {
                metrics.push(Operand::parse(m)?);
            }
        }
        (None, None) => {}
    }
    let panels = p
        .panels
        .iter()
        .map(|q| {
            let mut a = Operand::parse(&q.metric)?;
            a.fix.extend(fixes(&q.fix)?);
            Ok(PanelSpec {
                a,
                b: q.vs.as_deref().map(Operand::parse).transpose()?,
                label: q.label.clone(),
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    if !panels.is_empty() && !metrics.is_empty() {
        return Err("give `metric(s)` or `[[plot.panels]]`, not both".into());
    }
    let range = match &p.range {
        None => None,
        Some(r) if r.len() == 2 => Some([r[0], r[1]]),
        Some(_) => return Err("`range` needs two numbers [low, high]".into()),
    };
    let file = p
        .file
        .clone()
        .unwrap_or_else(|| format!("plot{}-{}.png", i + 1, kind.name()));
    if std::path::Path::new(&file).is_absolute() || file.contains("..") {
        return Err(format!(
            "`file = \"{file}\"` must be a relative path inside the result directory"
        ));
    }
    Ok(PlotRequest {
        kind,
        metrics,
        vs: p.vs.as_deref().map(Operand::parse).transpose()?,
        panels,
        x: p.x.clone(),
        y: p.y.clone(),
        fix: fixes(&p.fix)?,
        levels: p.levels.clone(),
        range,
        title: p.title.clone(),
        value_label: p.label.clone(),
        width: p.width,
        height: p.height,
        file: file.into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selections_parse() {
        assert_eq!(FixValue::parse("#3"), Ok(FixValue::Index(3)));
        assert_eq!(FixValue::parse("90deg"), Ok(FixValue::Value(90.0)));
        assert_eq!(FixValue::parse("-2.5"), Ok(FixValue::Value(-2.5)));
        assert_eq!(
            FixValue::parse("plant1"),
            Ok(FixValue::Label("plant1".into()))
        );
        let op = Operand::parse("s_inf@network=single-link-pulley@theta=#2").unwrap();
        assert_eq!(op.metric, "s_inf");
        assert_eq!(op.fix.len(), 2);
        assert_eq!(op.fix[1].value, FixValue::Index(2));
        assert!(Fix::parse("theta").is_err());
        assert!(Operand::parse("@theta=1").is_err());
    }
}
