//! Resolving a request against a result's [`Schema`] into a [`FigurePlan`]
//! ([`plan`]): the output file, the plotted axes and the indices the others
//! are held at, the panels (operands × networks), the quantity shown and its
//! unit, the levels and range, the picture size. Nothing is read: once
//! planned, a figure can fail only on I/O.

use super::schema::{Quantity, Schema};
use super::{Operand, PlotError, PlotKind, PlotRequest};
use std::path::PathBuf;

/// One field at fixed indices of every axis but the plotted ones.
#[derive(Clone, Debug, PartialEq)]
pub struct Slice {
    pub field: String,
    /// One index per axis; the entries of plotted axes are unused.
    pub at: Vec<usize>,
}

/// A resolved panel: its title and the slices it combines (one for a heatmap,
/// two for a comparison, one or more curves for a line plot).
#[derive(Clone, Debug, PartialEq)]
pub struct PanelPlan {
    pub title: String,
    pub series: Vec<Slice>,
}

/// A request checked against a schema: nothing left to fail but I/O.
#[derive(Clone, Debug, PartialEq)]
pub struct FigurePlan {
    pub kind: PlotKind,
    pub title: String,
    pub x: usize,
    pub y: Option<usize>,
    /// Values and label of the x axis (for line plots).
    pub x_values: Vec<f64>,
    pub x_label: String,
    /// Label of the y axis of a map (empty for line plots).
    pub y_label: String,
    pub panels: Vec<PanelPlan>,
    pub quantity: Quantity,
    /// The request's label of the values (replaces the quantity's label).
    pub value_label: Option<String>,
    /// Level curves in stored units.
    pub levels: Vec<f64>,
    pub range: Option<[f64; 2]>,
    pub width: u32,
    pub height: u32,
    pub file: PathBuf,
}

impl FigurePlan {
    /// The colour bar caption of map panel `i`: its metric on a heatmap,
    /// else what the figure shows (a ratio, a difference).
    pub fn cbar_label(&self, i: usize) -> String {
        match (self.kind, self.panels.get(i).and_then(|p| p.series.first())) {
            _ if self.value_label.is_some() => self.value_label.clone().unwrap_or_default(),
            (PlotKind::Heatmap, Some(s)) => Quantity::of(&s.field).label(),
            _ => self.quantity.label(),
        }
    }

    pub fn grid_shape(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = n.min(3);
        (n.div_ceil(cols), cols)
    }
}

fn fmt_op(op: &Operand) -> String {
    let mut s = op.metric.clone();
    for f in &op.fix {
        s.push_str(&format!("@{}={}", f.axis, f.value));
    }
    s
}

fn bad(m: String) -> PlotError {
    PlotError::Request(m)
}

/// Checks `req` against `schema` and expands it into panels, in steps: the
/// output file (`check_file`), the plotted axes and the indices the others
/// are held at (`Selection`), the panels (`resolve_panels`), the quantity
/// shown and its unit (`quantity`), the levels and range (`levels`,
/// `check_range`) and the picture size (`size`).
pub fn plan(schema: &Schema, req: &PlotRequest) -> Result<FigurePlan, PlotError> {
    check_file(req)?;
    let sel = Selection::resolve(schema, req)?;
    let panels = resolve_panels(&sel, req)?;
    let quantity = quantity(req, &panels)?;
    let scale = if req.kind == PlotKind::Ratio {
        1.0
    } else {
        quantity.scale
    };
    let levels = levels(req, &quantity, scale)?;
    check_range(req)?;
    let (width, height) = size(req, panels.len())?;
    let x = sel.x;
    Ok(FigurePlan {
        kind: req.kind,
        title: req.title.clone().unwrap_or_else(|| schema.title.clone()),
        x,
        y: sel.y,
        x_values: schema.axes[x].values.clone(),
        x_label: schema.axes[x].label(),
        y_label: sel.y.map(|y| schema.axes[y].label()).unwrap_or_default(),
        panels,
        quantity,
        value_label: req.value_label.clone(),
        levels,
        range: req.range.map(|[a, b]| [a / scale, b / scale]),
        width,
        height,
        file: req.file.clone(),
    })
}

/// The output is a `.png` or `.svg` file.
fn check_file(req: &PlotRequest) -> Result<(), PlotError> {
    let ext = req
        .file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png") | Some("svg")) {
        return Err(bad(format!(
            "output `{}`: name a .png or .svg file",
            req.file.display()
        )));
    }
    Ok(())
}

/// The plotted axes: `x`, and `y` for a map; by default the first axes with
/// more than one value, networks last. Each has several increasing values.
fn plot_axes(schema: &Schema, req: &PlotRequest) -> Result<(usize, Option<usize>), PlotError> {
    let is_network = |i: usize| schema.axes[i].labels.is_some();
    let mut candidates: Vec<usize> = (0..schema.axes.len())
        .filter(|&i| schema.axes[i].len() > 1 && !is_network(i))
        .collect();
    candidates
        .extend((0..schema.axes.len()).filter(|&i| schema.axes[i].len() > 1 && is_network(i)));
    let x = match &req.x {
        Some(n) => schema.axis(n)?,
        None => *candidates.first().ok_or_else(|| {
            bad(format!(
                "the result has no axis with more than one value to plot (axes: {})",
                schema.axis_names()
            ))
        })?,
    };
    let y = if req.kind.is_map() {
        let y = match &req.y {
            Some(n) => schema.axis(n)?,
            None => *candidates.iter().find(|&&i| i != x).ok_or_else(|| {
                bad(format!(
                    "a {} needs two axes with several values; the result has {} (use kind = \"line\")",
                    req.kind.name(),
                    schema.axis_names()
                ))
            })?,
        };
        if y == x {
            return Err(bad(format!(
                "x and y are both `{}`; pick two different axes ({})",
                schema.axes[x].name,
                schema.axis_names()
            )));
        }
        Some(y)
    } else {
        None
    };
    for &a in std::iter::once(&x).chain(y.iter()) {
        let ax = &schema.axes[a];
        if ax.len() < 2 {
            return Err(bad(format!(
                "axis `{}` has a single value; plot axes need several ({})",
                ax.name,
                schema.axis_names()
            )));
        }
        if !ax.is_increasing() {
            return Err(bad(format!(
                "axis `{}`: its values must increase to be plotted",
                ax.name
            )));
        }
    }
    Ok((x, y))
}

/// The plotted axes of a request and the indices the other axes are held at.
struct Selection<'a> {
    schema: &'a Schema,
    x: usize,
    y: Option<usize>,
    /// The request's `fix`: an index per axis, `None` where it is free.
    global: Vec<Option<usize>>,
    /// The network axis when it is not plotted (expanded into panels).
    net_axis: Option<usize>,
}

impl<'a> Selection<'a> {
    /// The plotted axes ([`plot_axes`]) and the request's fixed axes.
    fn resolve(schema: &'a Schema, req: &PlotRequest) -> Result<Selection<'a>, PlotError> {
        let (x, y) = plot_axes(schema, req)?;
        let mut sel = Selection {
            schema,
            x,
            y,
            global: vec![None; schema.axes.len()],
            net_axis: None,
        };
        for f in &req.fix {
            let a = schema.axis(&f.axis)?;
            if sel.plotted(a) {
                return Err(bad(format!(
                    "`--fix {}={}`: axis `{}` is plotted; fix another axis",
                    f.axis, f.value, f.axis
                )));
            }
            sel.global[a] = Some(schema.fix_index(a, &f.value)?);
        }
        sel.net_axis = (0..schema.axes.len()).find(|&i| sel.is_network(i) && !sel.plotted(i));
        Ok(sel)
    }

    fn is_network(&self, i: usize) -> bool {
        self.schema.axes[i].labels.is_some()
    }

    fn plotted(&self, a: usize) -> bool {
        a == self.x || Some(a) == self.y
    }

    /// The indices of an operand: the request's, then its own `@axis=value`.
    fn select(&self, op: &Operand) -> Result<Vec<Option<usize>>, PlotError> {
        self.schema.field(&op.metric)?;
        let mut at = self.global.clone();
        for f in &op.fix {
            let a = self.schema.axis(&f.axis)?;
            if self.plotted(a) {
                return Err(bad(format!(
                    "`{}`: axis `{}` is plotted; fix another axis",
                    fmt_op(op),
                    f.axis
                )));
            }
            at[a] = Some(self.schema.fix_index(a, &f.value)?);
        }
        Ok(at)
    }

    /// The network indices a panel is drawn for: every network when neither
    /// operand pins the network axis, else one panel (`None`).
    fn networks(&self, a: &[Option<usize>], b: Option<&[Option<usize>]>) -> Vec<Option<usize>> {
        match self.net_axis {
            Some(na) if a[na].is_none() && b.is_none_or(|b| b[na].is_none()) => {
                (0..self.schema.axes[na].len()).map(Some).collect()
            }
            _ => vec![None],
        }
    }

    /// Every axis's index: `at` with the network `net` pinned, the free axes
    /// (not plotted, not fixed) held at their middle index.
    fn pin(&self, at: &[Option<usize>], net: Option<usize>) -> Vec<usize> {
        let mut at = at.to_vec();
        if let (Some(na), Some(k)) = (self.net_axis, net) {
            at[na] = Some(k);
        }
        at.iter()
            .enumerate()
            .map(|(i, v)| v.unwrap_or(self.schema.axes[i].len() / 2))
            .collect()
    }

    /// `θ = 30°`-style texts of the axes held fixed (with several values).
    fn describe(&self, at: &[usize]) -> Vec<String> {
        (0..self.schema.axes.len())
            .filter(|&i| !self.plotted(i) && self.schema.axes[i].len() > 1)
            .map(|i| self.schema.axes[i].value_text(at[i]))
            .collect()
    }
}

/// A panel as requested, before the network axis is expanded: an operand,
/// the second of a comparison, and an explicit title.
struct Raw {
    a: Operand,
    b: Option<Operand>,
    label: Option<String>,
}

/// Explicit panels, or one per operand (one holding every metric for a
/// line plot); a comparison needs a second operand.
fn operands(schema: &Schema, req: &PlotRequest) -> Result<Vec<Raw>, PlotError> {
    let raws: Vec<Raw> = if !req.panels.is_empty() {
        req.panels
            .iter()
            .map(|p| Raw {
                a: p.a.clone(),
                b: p.b.clone().or_else(|| req.vs.clone()),
                label: p.label.clone(),
            })
            .collect()
    } else {
        let mut ms = req.metrics.clone();
        if ms.is_empty() {
            ms = match req.kind {
                PlotKind::Bounds => Vec::new(),
                PlotKind::Ratio if req.vs.is_none() => vec![Operand::of("s_ls")],
                _ => schema
                    .fields
                    .iter()
                    .filter(|f| f.as_str() != "bound_ls")
                    .take(1)
                    .map(|f| Operand::of(f))
                    .collect(),
            };
        }
        if req.kind == PlotKind::Bounds {
            // One panel per network; the curves are chosen below.
            vec![Raw {
                a: Operand::of("bound_ls"),
                b: None,
                label: None,
            }]
        } else if req.kind == PlotKind::Line {
            // One panel per network holding every metric.
            vec![Raw {
                a: ms
                    .first()
                    .cloned()
                    .ok_or_else(|| bad("name a metric to plot".into()))?,
                b: None,
                label: None,
            }]
        } else {
            ms.into_iter()
                .map(|a| Raw {
                    a,
                    b: req.vs.clone(),
                    label: None,
                })
                .collect()
        }
    };
    if req.kind.is_comparison() && raws.iter().any(|r| r.b.is_none()) {
        let default_vs = if req.kind == PlotKind::Ratio {
            "s_inf"
        } else {
            "METRIC"
        };
        return Err(bad(format!(
                "a {} needs a second operand: `--vs {default_vs}` (or `vs = \"{default_vs}\"` in [[plot]]); \
                 for two networks write e.g. `--metric s_inf@network=A --vs s_inf@network=B`",
                req.kind.name()
            )));
    }
    Ok(raws)
}

/// The panels: each operand (pair) per network, titled `(a) …`, `(b) …` when
/// there are several.
fn resolve_panels(sel: &Selection, req: &PlotRequest) -> Result<Vec<PanelPlan>, PlotError> {
    let mut panels = Vec::new();
    for r in &operands(sel.schema, req)? {
        let a_at = sel.select(&r.a)?;
        let b_at = r.b.as_ref().map(|b| sel.select(b)).transpose()?;
        for net in sel.networks(&a_at, b_at.as_deref()) {
            let a = sel.pin(&a_at, net);
            let (auto, series) = match (&r.b, &b_at) {
                (Some(bo), Some(b_at)) => {
                    comparison_panel(sel, req.kind, &r.a, a, bo, sel.pin(b_at, net))
                }
                _ => single_panel(sel, req, &r.a, a)?,
            };
            panels.push((r.label.clone(), auto, series));
        }
    }
    let letters = "abcdefghijklmnopqrstuvwxyz";
    let many = panels.len() > 1;
    Ok(panels
        .into_iter()
        .enumerate()
        .map(|(i, (label, auto, series))| PanelPlan {
            title: match label {
                Some(l) => l,
                None if many => format!("({}) {auto}", &letters[i % 26..i % 26 + 1]),
                None => auto,
            },
            series,
        })
        .collect())
}

/// A difference or ratio of two selections: its automatic title and the
/// two slices.
fn comparison_panel(
    sel: &Selection,
    kind: PlotKind,
    ao: &Operand,
    a: Vec<usize>,
    bo: &Operand,
    b: Vec<usize>,
) -> (String, Vec<Slice>) {
    let mut what = Quantity::of(&ao.metric).symbol;
    let op = if kind == PlotKind::Ratio { "/" } else { "−" };
    let (da, db) = (sel.describe(&a), sel.describe(&b));
    if da == db {
        what = format!("{what} {op} {}", Quantity::of(&bo.metric).symbol);
    } else {
        // Different selections: say which side is which.
        let side = |q: &str, d: &[String], o: &[String]| {
            let own: Vec<&String> = d.iter().filter(|s| !o.contains(s)).collect();
            format!(
                "{q}[{}]",
                own.iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        what = format!(
            "{} {op} {}",
            side(&what, &da, &db),
            side(&Quantity::of(&bo.metric).symbol, &db, &da)
        );
    }
    let mut ctx: Vec<String> = da.into_iter().filter(|s| db.contains(s)).collect();
    ctx.insert(0, what);
    let series = vec![
        Slice {
            field: ao.metric.clone(),
            at: a,
        },
        Slice {
            field: bo.metric.clone(),
            at: b,
        },
    ];
    (ctx.join(" · "), series)
}

/// One selection: a heatmap of its metric, or the curves of a line or
/// bounds plot (every requested metric; `s_inf`, `s_ls` and the §4 bound).
fn single_panel(
    sel: &Selection,
    req: &PlotRequest,
    ao: &Operand,
    a: Vec<usize>,
) -> Result<(String, Vec<Slice>), PlotError> {
    let schema = sel.schema;
    let mut ctx = sel.describe(&a);
    if req.kind != PlotKind::Line && req.kind != PlotKind::Bounds {
        let what = Quantity::of(&ao.metric).symbol;
        if !what.is_empty() {
            ctx.insert(0, what);
        }
        let series = vec![Slice {
            field: ao.metric.clone(),
            at: a,
        }];
        return Ok((ctx.join(" · "), series));
    }
    let mut wanted: Vec<String> = if req.kind == PlotKind::Bounds {
        schema
            .field("bound_ls")
            .map_err(|e| bad(format!("a bounds plot draws the §4 bound: {e}")))?;
        let mut w: Vec<String> = if req.metrics.is_empty() {
            ["s_inf", "s_ls"]
                .iter()
                .filter(|m| schema.fields.iter().any(|f| f == *m))
                .map(|m| m.to_string())
                .collect()
        } else {
            req.metrics.iter().map(|o| o.metric.clone()).collect()
        };
        w.push("bound_ls".into());
        w
    } else {
        req.metrics.iter().map(|o| o.metric.clone()).collect()
    };
    if wanted.is_empty() {
        wanted.push(ao.metric.clone());
    }
    let mut series = Vec::new();
    for w in &wanted {
        schema.field(w)?;
        series.push(Slice {
            field: w.clone(),
            at: a.clone(),
        });
    }
    Ok((ctx.join(" · "), series))
}

/// What the values are (the colour bar's or value axis's label): a ratio,
/// a difference, the saturations of a line plot, or the first panel's
/// metric; every panel of a figure shares one unit.
fn quantity(req: &PlotRequest, panels: &[PanelPlan]) -> Result<Quantity, PlotError> {
    let Some(first) = panels
        .first()
        .and_then(|p| p.series.first())
        .map(|s| &s.field)
    else {
        return Err(PlotError::Request(
            "the plot has no panels (`panels = []`)".into(),
        ));
    };
    let mut quantity = Quantity::of(first);
    if req.kind == PlotKind::Ratio {
        quantity = Quantity {
            symbol: "ratio".into(),
            unit: String::new(),
            scale: 1.0,
        };
    } else if req.kind == PlotKind::Difference && quantity.unit == "%" {
        quantity.unit = "% points".into();
        quantity.symbol = "difference".into();
    } else if req.kind == PlotKind::Difference {
        quantity.symbol = "difference".into();
    } else if matches!(req.kind, PlotKind::Line | PlotKind::Bounds) {
        let units: Vec<String> = panels[0]
            .series
            .iter()
            .map(|s| Quantity::of(&s.field).unit)
            .collect();
        if units.iter().any(|u| *u != units[0]) {
            return Err(bad(format!(
                "a line plot shares one value axis; these metrics have different units ({})",
                panels[0]
                    .series
                    .iter()
                    .map(|s| s.field.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        quantity.symbol = if quantity.unit == "%" {
            "saturation".into()
        } else {
            panels[0]
                .series
                .iter()
                .map(|s| Quantity::of(&s.field).symbol)
                .collect::<Vec<_>>()
                .join(", ")
        };
    } else if let Some(p) = panels
        .iter()
        .flat_map(|p| &p.series)
        .find(|s| Quantity::of(&s.field).unit != quantity.unit)
    {
        return Err(bad(format!(
            "panels of one figure share a colour bar; `{}` ({}) and `{}` ({}) differ: make two [[plot]]s",
            first,
            quantity.unit,
            p.field,
            Quantity::of(&p.field).unit
        )));
    }
    Ok(quantity)
}

/// Level curves in stored units (`scale` from display units): the
/// request's, or 20, 60, 100 % on a saturation heatmap, 0 on a difference.
fn levels(req: &PlotRequest, quantity: &Quantity, scale: f64) -> Result<Vec<f64>, PlotError> {
    Ok(match &req.levels {
        Some(l) => {
            if let Some(v) = l.iter().find(|v| !v.is_finite()) {
                return Err(bad(format!("level {v} is not a finite number")));
            }
            l.iter().map(|v| v / scale).collect()
        }
        None if req.kind == PlotKind::Heatmap && quantity.is_saturation() => vec![0.2, 0.6, 1.0],
        None if req.kind == PlotKind::Difference => vec![0.0],
        None => Vec::new(),
    })
}

/// A colour or value range is `[low, high]` with `low < high`.
fn check_range(req: &PlotRequest) -> Result<(), PlotError> {
    if let Some([lo, hi]) = req.range {
        if !(lo < hi) {
            return Err(bad(format!(
                "range [{lo}, {hi}]: write [low, high] with low < high"
            )));
        }
    }
    Ok(())
}

/// The picture size: the request's, or 600 px per panel column and
/// 520 (a map) or 440 px per row, plus the title and legend.
fn size(req: &PlotRequest, panels: usize) -> Result<(u32, u32), PlotError> {
    let (rows, cols) = {
        let c = panels.min(3);
        (panels.div_ceil(c), c)
    };
    let (pw, ph) = if req.kind.is_map() {
        (600, 520)
    } else {
        (600, 440)
    };
    let width = req
        .width
        .unwrap_or_else(|| (pw * cols).min(u32::MAX as usize) as u32);
    let height = req
        .height
        .unwrap_or_else(|| (ph * rows + 110).min(u32::MAX as usize) as u32);
    super::check_size(width, height)?;
    Ok((width, height))
}
