//! Drawing a [`FigurePlan`] with plotters onto PNG or SVG.
//!
//! A map panel is a raster of the bilinear interpolant of the grid at the
//! plot area's pixel resolution (embedded as a PNG image in SVG files, so an
//! SVG stays small), infeasible points hatched grey, level curves as vector
//! paths with a white halo and inline labels, and a colour bar whose
//! ticks carry the levels. A line panel draws each metric along one axis,
//! infeasible stretches shaded.

use super::colors::ColorMap;
use super::font::ensure_fonts;
use super::layout::{
    figure_layout, FigureLayout, PanelLayout, Rect, MARGIN, X_LABEL_AREA, Y_LABEL_AREA,
};
use super::levels::{level_curves, LevelCurve};
use super::plan::{plan, FigurePlan};
use super::schema::Quantity;
use super::slice::{Grid2, ResultSet};
use super::text::TextBox;
use super::PlotError;
use super::{PlotKind, PlotRequest};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

mod lines;
mod map;

use lines::draw_lines;
use map::{draw_legend, draw_map, MapPanel};

/// What a render wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Rendered {
    pub file: PathBuf,
    pub width: u32,
    pub height: u32,
    pub panels: usize,
    /// Grid points without a value over all panels.
    pub infeasible: usize,
    /// The text boxes drawn (the layout's, in canvas pixels).
    pub text: Vec<TextBox>,
}

impl Rendered {
    /// One line saying what the render wrote.
    pub fn describe(&self) -> String {
        format!(
            "wrote {} ({}×{} px, {} panel{}{})",
            self.file.display(),
            self.width,
            self.height,
            self.panels,
            if self.panels == 1 { "" } else { "s" },
            if self.infeasible > 0 {
                format!(", {} infeasible points hatched", self.infeasible)
            } else {
                String::new()
            }
        )
    }
}

/// Short tick text: no trailing zeros.
pub fn fmt_tick(v: f64) -> String {
    // Ticks computed as sums of steps land at 1e-16 instead of 0.
    if v.abs() < 1e-12 {
        return "0".into();
    }
    let a = v.abs();
    let s = if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The data of one panel, in display units.
enum PanelData {
    Map {
        grid: Box<Grid2>,
        curves: Vec<LevelCurve>,
    },
    Lines {
        series: Vec<(String, Vec<f64>)>,
    },
}

/// Plans and draws `req` from the result `rs`.
pub fn render(rs: &ResultSet, req: &PlotRequest) -> Result<Rendered, PlotError> {
    let p = plan(&rs.schema, req)?;
    render_plan(rs, &p)
}

fn draw_err(file: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: file.display().to_string(),
        message,
    }
}

/// The panels' data in display units, the levels and the infeasible count.
fn panel_data(
    rs: &ResultSet,
    p: &FigurePlan,
) -> Result<(Vec<PanelData>, Vec<f64>, usize), PlotError> {
    let scale = if p.kind == PlotKind::Ratio {
        1.0
    } else {
        p.quantity.scale
    };
    let levels: Vec<f64> = p.levels.iter().map(|l| l * scale).collect();
    let mut data = Vec::new();
    let mut infeasible = 0;
    for panel in &p.panels {
        if let Some(y) = p.y {
            let mut g = rs.grid(&panel.series[0], p.x, y)?;
            if let Some(b) = panel.series.get(1) {
                let gb = rs.grid(b, p.x, y)?;
                for (a, b) in g.z.iter_mut().zip(&gb.z) {
                    *a = match p.kind {
                        PlotKind::Ratio if *a == 0.0 && *b == 0.0 => 1.0,
                        PlotKind::Ratio if *b == 0.0 => f64::NAN,
                        PlotKind::Ratio => *a / *b,
                        _ => *a - *b,
                    };
                }
            }
            g.z.iter_mut().for_each(|v| *v *= scale);
            infeasible += g.z.iter().filter(|v| !v.is_finite()).count();
            let curves = level_curves(&g, &levels);
            data.push(PanelData::Map {
                grid: Box::new(g),
                curves,
            });
        } else {
            let mut series = Vec::new();
            for s in &panel.series {
                let mut v = rs.line(s, p.x)?;
                v.iter_mut().for_each(|v| *v *= scale);
                infeasible += v.iter().filter(|v| !v.is_finite()).count();
                series.push((s.field.clone(), v));
            }
            data.push(PanelData::Lines { series });
        }
    }
    Ok((data, levels, infeasible))
}

/// Draws an already checked plan into `area`, a part of a larger figure
/// `root` (e.g. beside a network drawing); `p.width` and `p.height` are unused.
pub fn render_plan_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    rs: &ResultSet,
    p: &FigurePlan,
) -> Result<(), PlotError> {
    ensure_fonts();
    let (data, levels, _) = panel_data(rs, p)?;
    draw_figure(root, area, p, &data, &levels)
        .map(|_| ())
        .map_err(draw_err(&p.file))
}

/// Draws an already checked plan.
pub fn render_plan(rs: &ResultSet, p: &FigurePlan) -> Result<Rendered, PlotError> {
    ensure_fonts();
    let (data, levels, infeasible) = panel_data(rs, p)?;
    if let Some(dir) = p.file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| draw_err(&p.file)(format!("cannot create {}: {e}", dir.display())))?;
    }
    let svg = p
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let size = (p.width, p.height);
    super::check_size(p.width, p.height).map_err(|e| draw_err(&p.file)(e.to_string()))?;
    let res = if svg {
        let root = SVGBackend::new(&p.file, size).into_drawing_area();
        draw_figure(&root, &root, p, &data, &levels)
            .and_then(|t| root.present().map(|_| t).map_err(|e| e.to_string()))
    } else {
        let root = BitMapBackend::new(&p.file, size).into_drawing_area();
        draw_figure(&root, &root, p, &data, &levels)
            .and_then(|t| root.present().map(|_| t).map_err(|e| e.to_string()))
    };
    let text = res.map_err(draw_err(&p.file))?;
    Ok(Rendered {
        file: p.file.clone(),
        width: p.width,
        height: p.height,
        panels: p.panels.len(),
        infeasible,
        text,
    })
}

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The robust range of `values` (display units): the 1st and 99th
/// percentiles of the finite ones (their minimum and maximum when those
/// coincide); `None` when none is finite. A figure comparing panels (a
/// ranking's maps) passes the range over all of them as its `range`.
pub fn data_range(values: impl IntoIterator<Item = f64>) -> Option<[f64; 2]> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| {
        let u = q * (v.len() - 1) as f64;
        let i = u.floor() as usize;
        let j = (i + 1).min(v.len() - 1);
        v[i] + (u - i as f64) * (v[j] - v[i])
    };
    let (lo, hi) = (at(0.01), at(0.99));
    if hi > lo {
        Some([lo, hi])
    } else {
        Some([v[0], v[v.len() - 1]])
    }
}

/// Up to `n` round values inside `[lo, hi]` (level curves where the
/// requested ones all lie outside the range).
pub fn levels_inside(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(hi > lo) || n == 0 {
        return Vec::new();
    }
    let raw = (hi - lo) / (n + 1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut out = Vec::new();
    let mut x = (lo / step).floor() * step + step;
    while x < hi && out.len() < n {
        if x > lo {
            out.push(if x.abs() < 1e-12 * step { 0.0 } else { x });
        }
        x += step;
    }
    out
}

/// Colour range of the maps: shared by every panel of the figure.
struct Scale {
    cmap: ColorMap,
    lo: f64,
    hi: f64,
    /// Values beyond the range exist (drawn in the end colours).
    over: bool,
    under: bool,
    /// The level curves drawn (display units): the plan's, or levels inside
    /// the range when the plan's all lie outside it (`levels_moved`).
    levels: Vec<f64>,
    levels_moved: bool,
    /// Where 100 % is marked on the colour bar (a saturation, inside the range).
    mark: Option<f64>,
}

impl Scale {
    fn of(p: &FigurePlan, data: &[PanelData], levels: &[f64]) -> Scale {
        let values = data.iter().flat_map(|d| match d {
            PanelData::Map { grid, .. } => grid.z.as_slice(),
            PanelData::Lines { .. } => &[],
        });
        let (mut dlo, mut dhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.clone().filter(|v| v.is_finite()) {
            dlo = dlo.min(*v);
            dhi = dhi.max(*v);
        }
        let [mut lo, mut hi] = data_range(values.copied()).unwrap_or([0.0, 1.0]);
        let cmap = if p.kind == PlotKind::Difference {
            let m = lo.abs().max(hi.abs()).max(1e-12);
            (lo, hi) = (-m, m);
            ColorMap::Diverging
        } else {
            ColorMap::Viridis
        };
        let scale = if p.kind == PlotKind::Ratio {
            1.0
        } else {
            p.quantity.scale
        };
        if let Some([a, b]) = p.range {
            (lo, hi) = (a * scale, b * scale);
        }
        if !(hi > lo) {
            let d = lo.abs().max(1.0) * 0.05;
            (lo, hi) = (lo - d, hi + d);
        }
        let inside = |l: &f64| *l >= lo && *l <= hi;
        let (levels, levels_moved) = if !levels.is_empty() && !levels.iter().any(inside) {
            (levels_inside(lo, hi, 3), true)
        } else {
            (levels.to_vec(), false)
        };
        let sat = p.kind == PlotKind::Heatmap && p.quantity.is_saturation();
        Scale {
            cmap,
            lo,
            hi,
            over: dhi > hi + 1e-9 * (hi - lo),
            under: dlo < lo - 1e-9 * (hi - lo),
            levels,
            levels_moved,
            mark: (sat && inside(&100.0)).then_some(100.0),
        }
    }

    fn rgb(&self, v: f64) -> [u8; 3] {
        self.cmap.rgb((v - self.lo) / (self.hi - self.lo))
    }
}

/// What a legend entry shows beside its text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendKind {
    /// Level curve `k` (its dash).
    Level(usize),
    /// The hatched swatch of infeasible points.
    Infeasible,
    /// Text only (the levels were moved into the range).
    Note,
}

/// The legend entries of a map figure: per entry what it shows and its
/// wordings, longest first. `asked`: the requested levels when they all lay
/// outside the colour range and `levels` were chosen inside it instead.
pub fn legend_entries(
    p: &FigurePlan,
    levels: &[f64],
    any_nan: bool,
    asked: Option<&[f64]>,
) -> Vec<(LegendKind, Vec<String>)> {
    if !p.kind.is_map() {
        return Vec::new();
    }
    let sym = level_symbol(p);
    let mut e: Vec<(LegendKind, Vec<String>)> = levels
        .iter()
        .enumerate()
        .map(|(k, &l)| {
            let v = level_text(l, p);
            (LegendKind::Level(k), vec![format!("{sym} = {v}"), v])
        })
        .collect();
    if let Some(asked) = asked {
        let list: Vec<String> = asked.iter().map(|l| level_text(*l, p)).collect();
        e.push((
            LegendKind::Note,
            vec![
                format!("(levels {} lie outside the colour range)", list.join(", ")),
                "(levels asked for lie outside)".into(),
                "(levels moved)".into(),
            ],
        ));
    }
    if any_nan {
        e.push((
            LegendKind::Infeasible,
            vec![
                "infeasible: τ ∉ range G(q) or a zero-length tendon".into(),
                "infeasible".into(),
            ],
        ));
    }
    e
}

/// The layout of plan `p` on its own canvas, with the legend at its
/// longest (every level and the infeasible entry): what tests check.
pub fn plan_layout(p: &FigurePlan) -> FigureLayout {
    let scale = if p.kind == PlotKind::Ratio {
        1.0
    } else {
        p.quantity.scale
    };
    let levels: Vec<f64> = p.levels.iter().map(|l| l * scale).collect();
    let entries: Vec<Vec<String>> = legend_entries(p, &levels, true, None)
        .into_iter()
        .map(|e| e.1)
        .collect();
    figure_layout(
        p,
        Rect::new(0, 0, p.width as i32, p.height as i32),
        &entries,
    )
}

/// The part of `root` (whose base pixel is its origin) covering `r`.
pub(crate) fn sub<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: Rect,
) -> DrawingArea<DB, Shift> {
    let (bx, by) = root.get_base_pixel();
    root.clone().shrink(
        (r.x0 - bx, r.y0 - by),
        (r.w().max(1) as u32, r.h().max(1) as u32),
    )
}

/// Draws the texts of `boxes` (horizontal ones from their left edge,
/// vertical ones reading upwards about their centre).
pub(crate) fn draw_boxes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    boxes: &[TextBox],
    bold: bool,
) -> Result<(), String> {
    for b in boxes {
        let f = super::text::font(b.size, bold).color(&BLACK);
        if b.vertical {
            root.draw(&Text::new(
                b.text.clone(),
                ((b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2),
                f.transform(FontTransform::Rotate270)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(s)?;
        } else {
            root.draw(&Text::new(
                b.text.clone(),
                (b.x0, (b.y0 + b.y1) / 2),
                f.pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(s)?;
        }
    }
    Ok(())
}

/// Draws the figure into `area`, a part of `root` (the whole backend, whose
/// origin the absolute pixel coordinates of the rasters refer to); the text
/// boxes it drew.
fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    p: &FigurePlan,
    data: &[PanelData],
    levels: &[f64],
) -> Result<Vec<TextBox>, String> {
    area.fill(&WHITE).map_err(s)?;
    let any_nan = data.iter().any(|d| match d {
        PanelData::Map { grid, .. } => grid.z.iter().any(|v| !v.is_finite()),
        PanelData::Lines { .. } => false,
    });
    let scale = Scale::of(p, data, levels);
    let asked: Vec<f64> = levels.to_vec();
    let entries = legend_entries(
        p,
        &scale.levels,
        any_nan,
        scale.levels_moved.then_some(asked.as_slice()),
    );
    let (xr, yr) = area.get_pixel_range();
    let lay = figure_layout(
        p,
        Rect::new(xr.start, yr.start, xr.end, yr.end),
        &entries.iter().map(|e| e.1.clone()).collect::<Vec<_>>(),
    );
    draw_boxes(root, &lay.title_boxes, true)?;
    for (i, d) in data.iter().enumerate() {
        let pl = &lay.panels[i];
        match d {
            PanelData::Map { grid, curves } => {
                let curves_own;
                let curves = if scale.levels_moved {
                    curves_own = level_curves(grid, &scale.levels);
                    &curves_own
                } else {
                    curves
                };
                let panel = MapPanel {
                    grid,
                    curves,
                    scale: &scale,
                    plan: p,
                    levels: &scale.levels,
                };
                draw_map(root, pl, &panel)?;
            }
            PanelData::Lines { series } => {
                draw_lines(root, pl, series, p)?;
            }
        }
    }
    draw_legend(root, &lay.legend, &entries, &scale)?;
    Ok(lay.text_boxes())
}

/// Dash pattern of level `k` of `n` (the highest level solid).
fn level_dash(k: usize, n: usize) -> Option<(i32, i32)> {
    match n - 1 - k {
        0 => None,
        1 => Some((9, 5)),
        2 => Some((3, 4)),
        _ => Some((12, 4)),
    }
}

fn level_text(v: f64, p: &FigurePlan) -> String {
    let u = &p.quantity.unit;
    if u.is_empty() {
        fmt_tick(v)
    } else if u.starts_with('%') {
        format!("{} %", fmt_tick(v))
    } else {
        format!("{} {u}", fmt_tick(v))
    }
}

fn level_symbol(p: &FigurePlan) -> String {
    if let Some(l) = &p.value_label {
        return l.clone();
    }
    match p.kind {
        PlotKind::Heatmap => {
            let syms: Vec<String> = p
                .panels
                .iter()
                .map(|q| Quantity::of(&q.series[0].field).symbol)
                .collect();
            if syms.iter().all(|x| *x == syms[0]) {
                syms[0].clone()
            } else if p.quantity.is_saturation() {
                "S".into()
            } else {
                "level".into()
            }
        }
        PlotKind::Difference => "difference".into(),
        PlotKind::Ratio => "ratio".into(),
        _ => "level".into(),
    }
}

/// The chart of a panel (a map or a line panel).
type MapChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The chart of panel layout `pl` over `x` × `y`: margins and label areas
/// as the layout computed them, the plot area where it said.
fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    pl: &PanelLayout,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> Result<MapChart<'a, DB>, String> {
    let chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(pl.margin_right)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x, y)
        .map_err(s)?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    debug_assert_eq!(
        (xr.start, yr.start, xr.end, yr.end),
        (pl.plot.x0, pl.plot.y0, pl.plot.x1, pl.plot.y1),
        "the layout's plot area is the chart's"
    );
    Ok(chart)
}
