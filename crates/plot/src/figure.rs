//! Drawing a [`FigurePlan`] with plotters onto PNG or SVG.
//!
//! A map panel is a raster of the bilinear interpolant of the grid at the
//! plot area's pixel resolution (embedded as a PNG image in SVG files, so an
//! SVG stays small), infeasible points hatched grey, level curves as vector
//! paths with a white halo and inline labels, and a colour bar whose
//! ticks carry the levels. A line panel draws each metric along one axis,
//! infeasible stretches shaded.

use super::colors::{infeasible_rgb, series_look, ColorMap, SERIES};
use super::font::{ensure_fonts, FONT};
use super::layout::{
    figure_layout, FigureLayout, PanelLayout, Rect, MARGIN, X_LABEL_AREA, Y_LABEL_AREA,
};
use super::legend::{draw_series_labels, line_sample, LegendStyle};
use super::levels::{level_curves, LevelCurve};
use super::plan::{plan, FigurePlan};
use super::schema::Quantity;
use super::slice::{Grid2, ResultSet};
use super::text::TextBox;
use super::PlotError;
use super::{PlotKind, PlotRequest};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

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

/// A map panel to draw, with what every panel of the figure shares.
struct MapPanel<'a> {
    grid: &'a Grid2,
    curves: &'a [LevelCurve],
    scale: &'a Scale,
    plan: &'a FigurePlan,
    levels: &'a [f64],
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

/// A map panel laid out as `pl`: the caption, the raster, the axes and
/// their captions, the level curves and their labels, a frame, and the
/// colour bar on the right.
fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pl: &PanelLayout,
    m: &MapPanel,
) -> Result<(), String> {
    let grid = m.grid;
    let (x0, x1) = (grid.x.values[0], grid.x.values[grid.nx() - 1]);
    let (y0, y1) = (grid.y.values[0], grid.y.values[grid.ny() - 1]);
    draw_boxes(root, &pl.caption_boxes, false)?;
    let area = sub(root, pl.chart);
    let mut chart = panel_chart(&area, pl, x0..x1, y0..y1)?;
    draw_raster(root, &chart, m)?;
    let xfmt = |v: &f64| fmt_tick(*v);
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style((FONT, 13))
        .x_labels(7)
        .y_labels(9)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&xfmt)
        .draw()
        .map_err(s)?;
    draw_boxes(root, &pl.x_desc_boxes, false)?;
    draw_boxes(root, &pl.y_desc_boxes, false)?;
    draw_level_curves(&mut chart, m)?;
    label_level_curves(root, &chart, m)?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    root.draw(&Rectangle::new(
        [(xr.start, yr.start), (xr.end, yr.end)],
        BLACK.stroke_width(1),
    ))
    .map_err(s)?;
    if let Some(cb) = pl.cbar {
        draw_colour_bar(root, &sub(root, cb), yr, m)?;
        draw_boxes(root, &pl.cbar_caption_boxes, false)?;
    }
    Ok(())
}

/// The raster: pixel centres of the plot area mapped to axis coordinates,
/// the grid interpolated there, infeasible points hatched.
fn draw_raster<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &MapChart<DB>,
    m: &MapPanel,
) -> Result<(), String> {
    let grid = m.grid;
    let (x0, x1) = (grid.x.values[0], grid.x.values[grid.nx() - 1]);
    let (y0, y1) = (grid.y.values[0], grid.y.values[grid.ny() - 1]);
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (pw, ph) = ((xr.end - xr.start).max(1), (yr.end - yr.start).max(1));
    let mut buf = Vec::with_capacity((pw * ph * 3) as usize);
    for j in 0..ph {
        let y = y1 - (j as f64 + 0.5) / ph as f64 * (y1 - y0);
        for i in 0..pw {
            let x = x0 + (i as f64 + 0.5) / pw as f64 * (x1 - x0);
            let v = grid.sample(x, y);
            let c = if v.is_finite() {
                m.scale.rgb(v)
            } else {
                infeasible_rgb((xr.start + i) as i64, (yr.start + j) as i64)
            };
            buf.extend_from_slice(&c);
        }
    }
    let bmp = BitMapElement::with_owned_buffer((xr.start, yr.start), (pw as u32, ph as u32), buf)
        .ok_or("raster size mismatch")?;
    root.draw(&bmp).map_err(s)
}

/// Level curves: a white halo under a black line, dashed below the top level.
fn draw_level_curves<DB: DrawingBackend>(
    chart: &mut MapChart<DB>,
    m: &MapPanel,
) -> Result<(), String> {
    let n = m.levels.len();
    for (k, c) in m.curves.iter().enumerate() {
        for path in &c.paths {
            let pts: Vec<(f64, f64)> = path.iter().map(|q| (q[0], q[1])).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts.clone(),
                    WHITE.mix(0.75).stroke_width(4),
                )))
                .map_err(s)?;
            let style = BLACK.stroke_width(2);
            match level_dash(k, n) {
                None => chart
                    .draw_series(std::iter::once(PathElement::new(pts, style)))
                    .map(|_| ())
                    .map_err(s)?,
                Some((on, off)) => chart
                    .draw_series(std::iter::once(DashedPathElement::new(pts, on, off, style)))
                    .map(|_| ())
                    .map_err(s)?,
            }
        }
    }
    Ok(())
}

/// Pixel length of a polyline.
fn pixel_length(px: &[(i32, i32)]) -> f64 {
    px.windows(2)
        .map(|w| (((w[1].0 - w[0].0).pow(2) + (w[1].1 - w[0].1).pow(2)) as f64).sqrt())
        .sum::<f64>()
}

/// Inline labels of the level curves, at most two per level (on its
/// longest paths), kept apart from each other and from the frame.
fn label_level_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &MapChart<DB>,
    m: &MapPanel,
) -> Result<(), String> {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let mut placed: Vec<(i32, i32)> = Vec::new();
    let font = (FONT, 13).into_font().color(&BLACK);
    for (k, c) in m.curves.iter().enumerate() {
        let mut paths: Vec<(f64, Vec<(i32, i32)>)> = c
            .paths
            .iter()
            .map(|path| {
                let px: Vec<(i32, i32)> = path
                    .iter()
                    .map(|q| chart.backend_coord(&(q[0], q[1])))
                    .collect();
                (pixel_length(&px), px)
            })
            .filter(|(len, _)| *len > 70.0)
            .collect();
        paths.sort_by(|a, b| b.0.total_cmp(&a.0));
        let text = level_text(c.level, m.plan);
        for (len, px) in paths.iter().take(2) {
            // Try a few positions along the path; take the first far from others.
            for frac in [0.5, 0.3, 0.7, 0.15, 0.85] {
                let target = len * (frac + 0.07 * k as f64).min(0.95);
                let mut acc = 0.0;
                let mut at = px[0];
                for w in px.windows(2) {
                    let d = (((w[1].0 - w[0].0).pow(2) + (w[1].1 - w[0].1).pow(2)) as f64).sqrt();
                    if acc + d >= target {
                        at = w[0];
                        break;
                    }
                    acc += d;
                }
                let inside = at.0 > xr.start + 22
                    && at.0 < xr.end - 22
                    && at.1 > yr.start + 10
                    && at.1 < yr.end - 10;
                if inside
                    && placed
                        .iter()
                        .all(|q| (q.0 - at.0).pow(2) + (q.1 - at.1).pow(2) > 55 * 55)
                {
                    let (tw, th) = root.estimate_text_size(&text, &font).map_err(s)?;
                    let (tw, th) = (tw as i32, th as i32);
                    root.draw(&Rectangle::new(
                        [
                            (at.0 - tw / 2 - 3, at.1 - th / 2 - 2),
                            (at.0 + tw / 2 + 3, at.1 + th / 2 + 2),
                        ],
                        WHITE.mix(0.9).filled(),
                    ))
                    .map_err(s)?;
                    root.draw(&Text::new(
                        text.clone(),
                        at,
                        font.clone().pos(Pos::new(HPos::Center, VPos::Center)),
                    ))
                    .map_err(s)?;
                    placed.push(at);
                    break;
                }
            }
        }
    }
    Ok(())
}

/// The colour bar in `cbar`, aligned with the plot area's pixel rows `yr`:
/// the colours, tick labels, a caption reading upwards, the levels as
/// lines, and triangles for values beyond the range.
fn draw_colour_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cbar: &DrawingArea<DB, Shift>,
    yr: std::ops::Range<i32>,
    m: &MapPanel,
) -> Result<(), String> {
    let sc = m.scale;
    let (_, cy) = cbar.get_pixel_range();
    let mut bar = ChartBuilder::on(cbar)
        .margin_top((yr.start - cy.start).max(0) as u32)
        .margin_bottom((cy.end - yr.end).max(0) as u32)
        .margin_left(8)
        .margin_right(2)
        .right_y_label_area_size(62)
        .build_cartesian_2d(0.0..1.0, sc.lo..sc.hi)
        .map_err(s)?;
    let (bx, by) = bar.plotting_area().get_pixel_range();
    let (bw, bh) = ((bx.end - bx.start).max(1), (by.end - by.start).max(1));
    let mut buf = Vec::with_capacity((bw * bh * 3) as usize);
    for j in 0..bh {
        let v = sc.hi - (j as f64 + 0.5) / bh as f64 * (sc.hi - sc.lo);
        let c = sc.rgb(v);
        for _ in 0..bw {
            buf.extend_from_slice(&c);
        }
    }
    root.draw(
        &BitMapElement::with_owned_buffer((bx.start, by.start), (bw as u32, bh as u32), buf)
            .ok_or("colour bar size mismatch")?,
    )
    .map_err(s)?;
    let xfmt = |v: &f64| fmt_tick(*v);
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FONT, 13))
        .y_labels(8)
        .y_label_formatter(&xfmt)
        .draw()
        .map_err(s)?;
    if let Some(v) = sc.mark {
        // 100 %: a white line across the bar and a notch on each side.
        let y = bar.backend_coord(&(0.0, v)).1;
        root.draw(&Rectangle::new(
            [(bx.start - 5, y - 2), (bx.end + 1, y + 2)],
            WHITE.filled(),
        ))
        .map_err(s)?;
        root.draw(&PathElement::new(
            vec![(bx.start - 5, y), (bx.end, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(s)?;
    }
    for &l in m.levels {
        if l >= sc.lo && l <= sc.hi {
            let y = bar.backend_coord(&(0.0, l)).1;
            let style = BLACK.stroke_width(2);
            root.draw(&PathElement::new(vec![(bx.start, y), (bx.end, y)], style))
                .map_err(s)?;
        }
    }
    root.draw(&Rectangle::new(
        [(bx.start, by.start), (bx.end, by.end)],
        BLACK.stroke_width(1),
    ))
    .map_err(s)?;
    // Triangles for values beyond the range ("extend" in matplotlib).
    let mid = (bx.start + bx.end) / 2;
    if sc.over {
        let tri = vec![
            (bx.start, by.start - 2),
            (bx.end, by.start - 2),
            (mid, by.start - 14),
        ];
        draw_extend(root, tri, sc.cmap.color(1.0))?;
    }
    if sc.under {
        let tri = vec![
            (bx.start, by.end + 2),
            (bx.end, by.end + 2),
            (mid, by.end + 14),
        ];
        draw_extend(root, tri, sc.cmap.color(0.0))?;
    }
    Ok(())
}

/// A filled, outlined triangle at an end of the colour bar.
fn draw_extend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    tri: Vec<(i32, i32)>,
    c: RGBColor,
) -> Result<(), String> {
    root.draw(&Polygon::new(tri.clone(), c.filled()))
        .map_err(s)?;
    let mut t = tri;
    t.push(t[0]);
    root.draw(&PathElement::new(t, BLACK.stroke_width(1)))
        .map_err(s)?;
    Ok(())
}

fn series_style(field: &str, k: usize) -> (RGBColor, Option<(i32, i32)>, u32) {
    match field {
        "s_inf" => (RGBColor(0, 0, 0), None, 2),
        "s_ls" => (SERIES[0], Some((10, 5)), 2),
        "bound_ls" => (SERIES[1], Some((4, 4)), 2),
        _ => {
            let (c, d) = series_look(k + 2);
            (c, d, 2)
        }
    }
}

/// A line panel laid out as `pl`: the caption, the axes, grey bands
/// where a point is infeasible, the 100 % line of a saturation, each
/// series, the legend.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pl: &PanelLayout,
    series: &[(String, Vec<f64>)],
    p: &FigurePlan,
) -> Result<(), String> {
    let xs = &p.x_values;
    let (x0, x1) = (xs[0], xs[xs.len() - 1]);
    let sat = p.quantity.unit == "%";
    let (lo, hi) = line_range(series, p, sat);
    draw_boxes(root, &pl.caption_boxes, false)?;
    let area = sub(root, pl.chart);
    let mut chart = panel_chart(&area, pl, x0..x1, lo..hi)?;
    let fmt = |v: &f64| fmt_tick(*v);
    chart
        .configure_mesh()
        .max_light_lines(1)
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .label_style((FONT, 13))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .draw()
        .map_err(s)?;
    draw_boxes(root, &pl.x_desc_boxes, false)?;
    draw_boxes(root, &pl.y_desc_boxes, false)?;
    let any_nan = draw_infeasible_bands(&mut chart, xs, series, (lo, hi))?;
    if sat && hi >= 100.0 {
        let grey = RGBColor(0x80, 0x80, 0x80);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(x0, 100.0), (x1, 100.0)],
                6,
                6,
                grey.stroke_width(1),
            )))
            .map_err(s)?
            .label("100 % (saturated)")
            .legend(line_sample(grey.stroke_width(1), 24));
    }
    for (k, (field, v)) in series.iter().enumerate() {
        draw_curve(&mut chart, xs, field, k, v)?;
    }
    if any_nan {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(s)?
            .label("infeasible")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 6), (x + 24, y + 6)],
                    RGBColor(0xd0, 0xd0, 0xd0).filled(),
                )
            });
    }
    let legend = LegendStyle {
        position: SeriesLabelPosition::UpperMiddle,
        background: 0.9,
        border: RGBColor(0x90, 0x90, 0x90),
        font_size: pl.series_legend_size,
    };
    draw_series_labels(&mut chart, &legend)
}

/// The value axis `(lo, hi)` of a line panel: the plan's range, else the
/// finite values padded by 5 % (a saturation, `sat`, from 0 and up to at
/// least 100 %).
fn line_range(series: &[(String, Vec<f64>)], p: &FigurePlan, sat: bool) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (_, v) in series {
        for x in v.iter().filter(|x| x.is_finite()) {
            lo = lo.min(*x);
            hi = hi.max(*x);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if sat {
        lo = lo.min(0.0);
        hi = hi.max(100.0 * 1.05_f64.min(hi / 100.0 + 0.05));
    }
    if let Some([a, b]) = p.range {
        let sc = p.quantity.scale;
        (lo, hi) = (a * sc, b * sc);
    } else {
        let pad = 0.05 * (hi - lo).max(1e-12);
        hi += pad;
        if lo != 0.0 {
            lo -= pad;
        }
    }
    if !(hi > lo) {
        hi = lo + 1.0;
    }
    (lo, hi)
}

/// Infeasible stretches: grey bands between the neighbouring midpoints of
/// the points `xs` where some series is not finite, `lo..hi` high; whether
/// there was any.
fn draw_infeasible_bands<DB: DrawingBackend>(
    chart: &mut MapChart<DB>,
    xs: &[f64],
    series: &[(String, Vec<f64>)],
    (lo, hi): (f64, f64),
) -> Result<bool, String> {
    let nan_at: Vec<bool> = (0..xs.len())
        .map(|i| series.iter().any(|(_, v)| !v[i].is_finite()))
        .collect();
    let mut bands = Vec::new();
    for i in 0..xs.len() {
        if nan_at[i] {
            let a = if i == 0 {
                xs[0]
            } else {
                (xs[i - 1] + xs[i]) / 2.0
            };
            let b = if i + 1 == xs.len() {
                xs[i]
            } else {
                (xs[i] + xs[i + 1]) / 2.0
            };
            bands.push(Rectangle::new(
                [(a, lo), (b, hi)],
                RGBColor(0xd0, 0xd0, 0xd0).filled(),
            ));
        }
    }
    let any_nan = !bands.is_empty();
    chart.draw_series(bands).map_err(s)?;
    Ok(any_nan)
}

/// Series `k`, `field`'s values `v` at `xs`, in its style, broken where a
/// point is infeasible; its legend entry on its first piece.
fn draw_curve<'a, DB: DrawingBackend + 'a>(
    chart: &mut MapChart<'a, DB>,
    xs: &[f64],
    field: &str,
    k: usize,
    v: &[f64],
) -> Result<(), String> {
    let (color, dash, width) = series_style(field, k);
    let style = color.stroke_width(width);
    // Break the curve where a point is infeasible.
    let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (x, y) in xs.iter().zip(v) {
        if y.is_finite() {
            pieces.last_mut().expect("one").push((*x, *y));
        } else if !pieces.last().expect("one").is_empty() {
            pieces.push(Vec::new());
        }
    }
    let name = Quantity::of(field).symbol;
    let mut first = true;
    for piece in pieces.into_iter().filter(|p| p.len() > 1) {
        let anno = match dash {
            None => chart
                .draw_series(std::iter::once(PathElement::new(piece, style)))
                .map_err(s)?,
            Some((on, off)) => chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    piece, on, off, style,
                )))
                .map_err(s)?,
        };
        if first {
            anno.label(name.clone()).legend(move |(x, y)| match dash {
                None => PathElement::new(vec![(x, y), (x + 24, y)], style).into_dyn(),
                Some((on, off)) => {
                    DashedPathElement::new(vec![(x, y), (x + 24, y)], on, off, style).into_dyn()
                }
            });
            first = false;
        }
    }
    Ok(())
}

/// The legend row of a map figure, laid out as `lay`.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lay: &super::layout::LegendLayout,
    entries: &[(LegendKind, Vec<String>)],
    scale: &Scale,
) -> Result<(), String> {
    let n = scale.levels.len();
    let sample_w = lay.sample_w;
    for item in &lay.items {
        let (x, cy) = (item.sample_x, item.cy);
        match entries[item.entry].0 {
            LegendKind::Level(k) => {
                let pts = vec![(x, cy), (x + sample_w, cy)];
                let style = BLACK.stroke_width(2);
                match level_dash(k, n) {
                    None => root.draw(&PathElement::new(pts, style)).map_err(s)?,
                    Some((on, off)) => root
                        .draw(&DashedPathElement::new(pts, on, off, style))
                        .map_err(s)?,
                }
            }
            LegendKind::Infeasible => {
                let (w, h) = (sample_w, (item.text.y1 - item.text.y0).min(16));
                let mut buf = Vec::with_capacity((w * h * 3) as usize);
                for j in 0..h {
                    for i in 0..w {
                        buf.extend_from_slice(&infeasible_rgb(
                            (x + i) as i64,
                            (cy - h / 2 + j) as i64,
                        ));
                    }
                }
                root.draw(
                    &BitMapElement::with_owned_buffer((x, cy - h / 2), (w as u32, h as u32), buf)
                        .ok_or("legend swatch")?,
                )
                .map_err(s)?;
                root.draw(&Rectangle::new(
                    [(x, cy - h / 2), (x + w, cy + h / 2)],
                    BLACK.stroke_width(1),
                ))
                .map_err(s)?;
            }
            LegendKind::Note => {}
        }
    }
    let boxes: Vec<TextBox> = lay.items.iter().map(|i| i.text.clone()).collect();
    draw_boxes(root, &boxes, false)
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
