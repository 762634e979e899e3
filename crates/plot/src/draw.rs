//! `taut draw`: a network at configuration `q`, drawn to scale — bars,
//! joints, nodes, straight tendons and pulley-routed tendons (a circle of the
//! pulley radius at each joint it wraps). Given a torque `τ`, each tendon is
//! coloured by its `S∞`-optimal tension `t∞` ([`taut_core::saturation::evaluate`],
//! MATH.md §4), with a colour bar from 0 to the largest yield force.
//! The `_marked` variants also draw given parts — the interfering bars and
//! tendons of [`taut_core::model::interference`] — in a strong red, thicker
//! ([`MARK`]); with nothing marked the figure is the plain one.

use super::colors::ColorMap;
use super::figure::fmt_tick;
use super::font::{ensure_fonts, FONT};
use super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use taut_core::model::interference::Part;
use taut_core::model::{Network, NodeAt, TendonKind};
use taut_core::saturation::{self, Evaluation, Infeasible};

/// What `taut draw` drew.
#[derive(Clone, Debug)]
pub struct Drawn {
    pub file: PathBuf,
    /// The evaluation at `τ`, or why there is none.
    pub evaluation: Option<Result<Evaluation, Infeasible>>,
}

pub(super) fn err(file: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: file.display().to_string(),
        message,
    }
}

pub(super) fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The colour of marked (interfering) parts.
pub const MARK: RGBColor = RGBColor(0xe6, 0x00, 0x00);

/// Draws `net` at `q` (absolute bar angles, rad) into `file` (`.png`/`.svg`);
/// with `tau`, tendons coloured by their `S∞`-optimal tensions.
pub fn draw_network(
    net: &Network,
    q: &[f64],
    tau: Option<&[f64]>,
    file: &Path,
    size: (u32, u32),
) -> Result<Drawn, PlotError> {
    draw_network_marked(net, q, tau, file, size, &[])
}

/// [`draw_network`] with the parts `marked` (e.g. the parts of
/// [`taut_core::model::interference::interferences`]' hits) drawn in [`MARK`]
/// red, thicker; pulley tendons and parts the network lacks may be marked
/// too (the former are drawn red, the latter ignored).
pub fn draw_network_marked(
    net: &Network,
    q: &[f64],
    tau: Option<&[f64]>,
    file: &Path,
    size: (u32, u32),
    marked: &[Part],
) -> Result<Drawn, PlotError> {
    ensure_fonts();
    if q.len() != net.n() {
        return Err(PlotError::Request(format!(
            "q has {} angles, network `{}` has {}",
            q.len(),
            net.name,
            net.n()
        )));
    }
    let svg = prepare_output(file, size)?;
    let evaluation = tau.map(|tau| {
        let g = net.coupling(q).map_err(Infeasible::from)?;
        saturation::evaluate(&g, &net.yields(), tau)
    });
    let sketch = Sketch::new(net, q, tau, evaluation.as_ref(), None, marked);
    let res = if svg {
        let root = SVGBackend::new(file, size).into_drawing_area();
        draw(&root, &root, &sketch).and_then(|_| root.present().map_err(s))
    } else {
        let root = BitMapBackend::new(file, size).into_drawing_area();
        draw(&root, &root, &sketch).and_then(|_| root.present().map_err(s))
    };
    res.map_err(err(file))?;
    Ok(Drawn {
        file: file.to_path_buf(),
        evaluation,
    })
}

/// Checks a drawing's output `file` and `size` and makes its directory;
/// whether it is an SVG (else a PNG).
pub(super) fn prepare_output(file: &Path, size: (u32, u32)) -> Result<bool, PlotError> {
    if size.0 < 200 || size.1 < 150 {
        return Err(err(file)(format!(
            "{}×{} px is too small; use at least 200×150",
            size.0, size.1
        )));
    }
    let svg = is_svg(file)?;
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| err(file)(e.to_string()))?;
    }
    Ok(svg)
}

/// Whether `file` names an SVG (else a PNG; other extensions are refused).
fn is_svg(file: &Path) -> Result<bool, PlotError> {
    match file.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") => Ok(true),
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(false),
        _ => Err(PlotError::Request(format!(
            "output `{}`: name a .png or .svg file",
            file.display()
        ))),
    }
}

/// Draws `net` at `q` into `area`, a part of the figure `root` (as [`draw_network`]).
/// `emphasis` (one flag per tendon) colours the flagged tendons red and the
/// others grey when no torque is given.
pub fn draw_network_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    net: &Network,
    q: &[f64],
    tau: Option<&[f64]>,
    emphasis: Option<&[bool]>,
) -> Result<(), PlotError> {
    draw_network_on_marked(root, area, net, q, tau, emphasis, &[])
}

/// [`draw_network_on`] with the parts `marked` drawn in [`MARK`] red,
/// thicker (as [`draw_network_marked`]).
pub fn draw_network_on_marked<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    net: &Network,
    q: &[f64],
    tau: Option<&[f64]>,
    emphasis: Option<&[bool]>,
    marked: &[Part],
) -> Result<(), PlotError> {
    ensure_fonts();
    let evaluation = tau.map(|tau| {
        let g = net.coupling(q).map_err(Infeasible::from)?;
        saturation::evaluate(&g, &net.yields(), tau)
    });
    let sketch = Sketch::new(net, q, tau, evaluation.as_ref(), emphasis, marked);
    draw(root, area, &sketch).map_err(|message| PlotError::Draw {
        path: net.name.clone(),
        message,
    })
}

fn list(v: &[f64], f: impl Fn(f64) -> String) -> String {
    v.iter().map(|x| f(*x)).collect::<Vec<_>>().join(", ")
}

/// What one drawing of a planar network shows: the network at `q`, the
/// torque `tau` and its evaluation, the tendon colouring.
struct Sketch<'a> {
    net: &'a Network,
    q: &'a [f64],
    tau: Option<&'a [f64]>,
    outcome: Option<&'a Result<Evaluation, Infeasible>>,
    ev: Option<&'a Evaluation>,
    emphasis: Option<&'a [bool]>,
    /// Parts drawn in [`MARK`] red, thicker.
    marked: &'a [Part],
    /// The largest yield force, the top of the tension colour bar (N).
    fmax: f64,
    cmap: ColorMap,
}

impl<'a> Sketch<'a> {
    fn new(
        net: &'a Network,
        q: &'a [f64],
        tau: Option<&'a [f64]>,
        outcome: Option<&'a Result<Evaluation, Infeasible>>,
        emphasis: Option<&'a [bool]>,
        marked: &'a [Part],
    ) -> Self {
        Sketch {
            net,
            q,
            tau,
            outcome,
            ev: outcome.and_then(|e| e.as_ref().ok()),
            emphasis,
            marked,
            fmax: net.yields().iter().copied().fold(0.0, f64::max),
            cmap: ColorMap::Viridis,
        }
    }

    /// Tendon `j`'s colour (see [`tendon_color`]), [`MARK`] when marked.
    fn color(&self, j: usize) -> RGBColor {
        if self.marked.contains(&Part::Tendon(j)) {
            return MARK;
        }
        tendon_color(j, self.ev, self.emphasis, self.fmax, self.cmap)
    }

    /// Tendon `j`'s stroke width: `width`, 3 px more when marked.
    fn width(&self, j: usize, width: u32) -> u32 {
        if self.marked.contains(&Part::Tendon(j)) {
            width + 3
        } else {
            width
        }
    }
}

/// Tendon labels to draw last: where (m) and what.
type Labels = Vec<((f64, f64), String)>;

/// Draws into `area`, a part of `root` (the whole backend: absolute pixel
/// coordinates from the chart refer to its origin): the heading, then the
/// scene (ground, tendons, bars, nodes, labels), then the colour bar.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    sk: &Sketch,
) -> Result<(), String> {
    area.fill(&WHITE).map_err(s)?;
    let (w, _) = area.dim_in_pixel();
    let (top, rest) = area.split_vertically(64);
    draw_heading(&top, w, sk)?;
    let cbar_w = if sk.ev.is_some() { 110 } else { 0 };
    let (scene, cbar) = rest.split_horizontally(w - cbar_w);

    // Geometry.
    let net = sk.net;
    let chains = net.bar_endpoints(sk.q);
    let nodes = net.node_positions(sk.q);
    let pts = scene_points(net, &chains, &nodes);
    let (mut chart, per_px, ext) = scene_chart(&scene, &pts, 0.14, "x (m)", "y (m)")?;
    let px_per_m = 1.0 / per_px;

    draw_grounds(root, &chart, net, &nodes)?;
    let mut labels = draw_pulleys(&mut chart, sk, &chains)?;
    labels.extend(draw_straight(&mut chart, sk, &nodes)?);
    let bar_w = (0.035 * ext * px_per_m).clamp(4.0, 14.0) as u32;
    draw_bars(root, &mut chart, &chains, bar_w, sk.marked)?;
    draw_nodes(root, &chart, net, &nodes)?;
    draw_labels(root, &chart, labels)?;

    if sk.ev.is_some() {
        let (_, yr) = chart.plotting_area().get_pixel_range();
        tension_bar(root, &cbar, yr, sk.fmax, sk.cmap)?;
    }
    Ok(())
}

/// The title (network, `q`, `τ`) and the subtitle (the evaluation) in `top`,
/// `w` pixels wide.
fn draw_heading<DB: DrawingBackend>(
    top: &DrawingArea<DB, Shift>,
    w: u32,
    sk: &Sketch,
) -> Result<(), String> {
    let mut title = format!(
        "{}  at  q = ({})",
        sk.net.name,
        list(sk.q, |a| format!("{}°", fmt_tick(a.to_degrees())))
    );
    if let Some(t) = sk.tau {
        title.push_str(&format!("   τ = ({}) N·m", list(t, fmt_tick)));
    }
    let subtitle = match sk.outcome {
        None if sk.emphasis.is_some_and(|e| e.iter().any(|f| *f)) => {
            "no torque given, so no tensions: the layout's own tendons red, the shared ones grey"
                .to_string()
        }
        None if sk.emphasis.is_some() => {
            "no torque given, so no tensions: every tendon (grey) is in every layout".to_string()
        }
        None => "no torque given, so no tensions: tendons in brown".to_string(),
        Some(o) => outcome_line(o, ", tensions t∞ minimise the saturation"),
    };
    let subtitle = if sk.marked.is_empty() {
        subtitle
    } else {
        format!("{subtitle}; interfering parts in red")
    };
    // Both measured and fitted to the width (shrunk, then shortened); the
    // boxes in `top`'s own pixels.
    use super::text::{boxes_centred, fit, line_height};
    let cx = w as i32 / 2;
    let t = fit(&title, w.saturating_sub(12), 19, 9, 1, true);
    let st = fit(&subtitle, w.saturating_sub(12), 14, 8, 1, false);
    let tb = boxes_centred(&t, cx, 22 - line_height(t.size) as i32 / 2);
    let sb = boxes_centred(&st, cx, 48 - line_height(st.size) as i32 / 2);
    super::figure::draw_boxes(top, &tb, true)?;
    super::figure::draw_boxes(top, &sb, false)?;
    Ok(())
}

/// Every point the scene must hold: the joints, the nodes and the boxes
/// of the pulley circles (m).
fn scene_points(net: &Network, chains: &[Vec<[f64; 2]>], nodes: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut pts: Vec<[f64; 2]> = chains.iter().flatten().copied().collect();
    pts.extend(nodes.iter().copied());
    for t in &net.tendons {
        if let TendonKind::Pulley { chain, radii } = &t.kind {
            for (k, r) in radii.iter().enumerate() {
                let c = chains[*chain][k];
                pts.push([c[0] - r.abs(), c[1] - r.abs()]);
                pts.push([c[0] + r.abs(), c[1] + r.abs()]);
            }
        }
    }
    pts.iter().map(|p| (p[0], p[1])).collect()
}

/// Ground: a hatched triangle under each chain base and fixed node.
fn draw_grounds<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &SceneChart<DB>,
    net: &Network,
    nodes: &[[f64; 2]],
) -> Result<(), String> {
    let ground = RGBColor(0x60, 0x60, 0x60);
    let mut grounds: Vec<[f64; 2]> = net.chains.iter().map(|c| c.base).collect();
    for (i, nd) in net.nodes.iter().enumerate() {
        if let NodeAt::Base { .. } = nd.at {
            grounds.push(nodes[i]);
        }
    }
    for g in &grounds {
        let c = chart.backend_coord(&(g[0], g[1]));
        let tri = vec![(c.0, c.1), (c.0 - 11, c.1 + 16), (c.0 + 11, c.1 + 16)];
        root.draw(&Polygon::new(tri, RGBColor(0xe0, 0xe0, 0xe0).filled()))
            .map_err(s)?;
        root.draw(&PathElement::new(
            vec![
                (c.0, c.1),
                (c.0 - 11, c.1 + 16),
                (c.0 + 11, c.1 + 16),
                (c.0, c.1),
            ],
            ground.stroke_width(1),
        ))
        .map_err(s)?;
        for k in 0..5 {
            let x = c.0 - 14 + 7 * k;
            root.draw(&PathElement::new(
                vec![(x, c.1 + 16), (x - 6, c.1 + 23)],
                ground.stroke_width(1),
            ))
            .map_err(s)?;
        }
    }
    Ok(())
}

/// Pulley tendons: arcs of their radius around each joint they wrap; with
/// the label of each at its first arc.
fn draw_pulleys<DB: DrawingBackend>(
    chart: &mut SceneChart<DB>,
    sk: &Sketch,
    chains: &[Vec<[f64; 2]>],
) -> Result<Labels, String> {
    let offs = sk.net.chain_offsets();
    let mut labels = Labels::new();
    for (j, t) in sk.net.tendons.iter().enumerate() {
        if let TendonKind::Pulley { chain, radii } = &t.kind {
            for (k, r) in radii.iter().enumerate() {
                if *r == 0.0 {
                    continue;
                }
                let c = chains[*chain][k];
                // A positive radius winds on one side of the joint: draw the
                // half circle on that side of the bar (left of it for r > 0).
                let th = sk.q[offs[*chain] + k];
                let start = th + if *r > 0.0 { 0.0 } else { std::f64::consts::PI };
                let arc: Vec<(f64, f64)> = (0..=48)
                    .map(|i| {
                        let a = start + std::f64::consts::PI * i as f64 / 48.0;
                        (c[0] + r.abs() * a.cos(), c[1] + r.abs() * a.sin())
                    })
                    .collect();
                let mid = arc[24];
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        arc,
                        sk.color(j).stroke_width(sk.width(j, 4)),
                    )))
                    .map_err(s)?;
                if radii[..k].iter().all(|r| *r == 0.0) {
                    labels.push((mid, tendon_label(&t.name, j, sk.ev)));
                }
            }
        }
    }
    Ok(labels)
}

/// Straight tendons, each labelled at its middle.
fn draw_straight<DB: DrawingBackend>(
    chart: &mut SceneChart<DB>,
    sk: &Sketch,
    nodes: &[[f64; 2]],
) -> Result<Labels, String> {
    let mut labels = Labels::new();
    for (j, t) in sk.net.tendons.iter().enumerate() {
        if let TendonKind::Straight { from, to } = t.kind {
            let (a, b) = (nodes[from], nodes[to]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(a[0], a[1]), (b[0], b[1])],
                    sk.color(j).stroke_width(sk.width(j, 3)),
                )))
                .map_err(s)?;
            labels.push((
                ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0),
                tendon_label(&t.name, j, sk.ev),
            ));
        }
    }
    Ok(labels)
}

/// Bars `bar_w` pixels wide and their joints; the `marked` bars over them
/// in [`MARK`] red, 4 px wider.
fn draw_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut SceneChart<DB>,
    chains: &[Vec<[f64; 2]>],
    bar_w: u32,
    marked: &[Part],
) -> Result<(), String> {
    for (ci, ch) in chains.iter().enumerate() {
        let line: Vec<(f64, f64)> = ch.iter().map(|p| (p[0], p[1])).collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                line,
                RGBColor(0x3a, 0x3a, 0x3a).stroke_width(bar_w),
            )))
            .map_err(s)?;
        for (bi, w) in ch.windows(2).enumerate() {
            if marked.contains(&Part::Bar { chain: ci, bar: bi }) {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(w[0][0], w[0][1]), (w[1][0], w[1][1])],
                        MARK.stroke_width(bar_w + 4),
                    )))
                    .map_err(s)?;
            }
        }
        for p in ch {
            let c = chart.backend_coord(&(p[0], p[1]));
            root.draw(&Circle::new(c, bar_w as i32 / 2 + 3, WHITE.filled()))
                .map_err(s)?;
            root.draw(&Circle::new(c, bar_w as i32 / 2 + 3, BLACK.stroke_width(2)))
                .map_err(s)?;
        }
    }
    Ok(())
}

/// Nodes: a dot and the node's name.
fn draw_nodes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &SceneChart<DB>,
    net: &Network,
    nodes: &[[f64; 2]],
) -> Result<(), String> {
    for (i, p) in nodes.iter().enumerate() {
        let c = chart.backend_coord(&(p[0], p[1]));
        root.draw(&Circle::new(c, 4, BLACK.filled())).map_err(s)?;
        root.draw(&Text::new(
            net.nodes[i].name.clone(),
            (c.0 + 7, c.1 - 7),
            (FONT, 12)
                .into_font()
                .color(&RGBColor(0x50, 0x50, 0x50))
                .pos(Pos::new(HPos::Left, VPos::Bottom)),
        ))
        .map_err(s)?;
    }
    Ok(())
}

/// The tendon labels, each on a white box.
fn draw_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &SceneChart<DB>,
    labels: Labels,
) -> Result<(), String> {
    let label_font = (FONT, 13).into_font().color(&BLACK);
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    // Each label at its anchor, or the nearest of a few shifted places that
    // overlaps no label placed before it (and stays in the plot area).
    let mut taken: Vec<[i32; 4]> = Vec::new();
    let shifts = [
        (0, 0),
        (0, -16),
        (0, 16),
        (-24, 0),
        (24, 0),
        (0, -30),
        (0, 30),
        (-40, -14),
        (40, 14),
        (-40, 14),
        (40, -14),
    ];
    for (at, text) in labels {
        let a = chart.backend_coord(&at);
        let (tw, th) = root.estimate_text_size(&text, &label_font).map_err(s)?;
        let (tw, th) = (tw as i32, th as i32);
        let rect = |c: (i32, i32)| {
            [
                c.0 - tw / 2 - 3,
                c.1 - th / 2 - 2,
                c.0 + tw / 2 + 3,
                c.1 + th / 2 + 2,
            ]
        };
        let free = |r: &[i32; 4]| {
            r[0] >= xr.start
                && r[2] <= xr.end
                && r[1] >= yr.start
                && r[3] <= yr.end
                && taken
                    .iter()
                    .all(|t| r[2] <= t[0] || t[2] <= r[0] || r[3] <= t[1] || t[3] <= r[1])
        };
        let c = shifts
            .iter()
            .map(|(dx, dy)| (a.0 + dx, a.1 + dy))
            .find(|&c| free(&rect(c)))
            .unwrap_or(a);
        let r = rect(c);
        taken.push(r);
        root.draw(&Rectangle::new(
            [(r[0], r[1]), (r[2], r[3])],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(s)?;
        root.draw(&Text::new(
            text,
            c,
            label_font.clone().pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(s)?;
    }
    Ok(())
}

/// A chart on `scene` holding every point of `pts` (m) with `pad` × their
/// extent around them, equal scales on both axes (the shorter range widened
/// to the area's aspect), light grid, axes `x_desc`, `y_desc`; with its
/// metres per pixel and the points' extent (m).
pub(super) type SceneChart<'a, DB> = ChartContext<
    'a,
    DB,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// The axis ranges `(x0, x1, y0, y1)` (m) of a scene of `pts` in a
/// `sw` × `sh` px area: the points' extent padded by `pad` of it, equal
/// scales, the shorter range widened to the plot area's aspect.
pub(super) fn scene_frame(pts: &[(f64, f64)], pad: f64, (sw, sh): (u32, u32)) -> [f64; 4] {
    let (mut x0, mut x1, mut y0, mut y1) = pts.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    let ext = (x1 - x0).max(y1 - y0).max(1e-3);
    let pad = pad * ext;
    (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let (pw, ph) = ((sw as f64 - 80.0).max(50.0), (sh as f64 - 70.0).max(50.0));
    let per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    [
        cx - per_px * pw / 2.0,
        cx + per_px * pw / 2.0,
        cy - per_px * ph / 2.0,
        cy + per_px * ph / 2.0,
    ]
}

pub(super) fn scene_chart<'a, DB: DrawingBackend>(
    scene: &'a DrawingArea<DB, Shift>,
    pts: &[(f64, f64)],
    pad: f64,
    x_desc: &str,
    y_desc: &str,
) -> Result<(SceneChart<'a, DB>, f64, f64), String> {
    let [x0, x1, y0, y1] = scene_frame(pts, pad, scene.dim_in_pixel());
    let ext = {
        let (a, b, c, d) = pts.iter().fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
        );
        (b - a).max(d - c).max(1e-3)
    };
    let (sw, sh) = scene.dim_in_pixel();
    let (pw, ph) = ((sw as f64 - 80.0).max(50.0), (sh as f64 - 70.0).max(50.0));
    let per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let mut chart = ChartBuilder::on(scene)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(s)?;
    let fmt = |v: &f64| fmt_tick(*v);
    chart
        .configure_mesh()
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(225, 225, 225))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 12))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .draw()
        .map_err(s)?;
    Ok((chart, per_px, ext))
}

/// The evaluation for a drawing's subtitle: `S∞ = 12.3 %  (verdict)` and
/// `tail`, or why there is no value.
pub(super) fn outcome_line(outcome: &Result<Evaluation, Infeasible>, tail: &str) -> String {
    match outcome {
        Ok(e) => format!(
            "S∞ = {:.1} %  ({}){tail}",
            100.0 * e.s_inf,
            if e.feasible {
                "every tendon taut and below yield"
            } else {
                "saturated: some tendon slackens or yields"
            }
        ),
        Err(why) => format!("infeasible: {why}"),
    }
}

/// Tendon `j`'s colour: its tension `t∞` on `cmap` when evaluated; else
/// brown, or with `emphasis` red for the emphasised tendons and light grey
/// for the others (the ranking figure: what a layout adds to the tendons
/// every layout shares).
pub(super) fn tendon_color(
    j: usize,
    ev: Option<&Evaluation>,
    emphasis: Option<&[bool]>,
    fmax: f64,
    cmap: ColorMap,
) -> RGBColor {
    match (ev, emphasis) {
        (Some(e), _) => cmap.color(e.t_inf[j] / fmax),
        (None, Some(em)) if em.get(j).copied().unwrap_or(false) => RGBColor(0xd6, 0x27, 0x28),
        (None, Some(_)) => RGBColor(0xc4, 0xc4, 0xc4),
        (None, None) => RGBColor(0x9c, 0x5b, 0x2e),
    }
}

/// The colour bar of tendon tensions, 0..`fmax` N, in `cbar`, its height
/// matching the pixel rows `yr` of the scene's plotting area.
pub(super) fn tension_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cbar: &DrawingArea<DB, Shift>,
    yr: std::ops::Range<i32>,
    fmax: f64,
    cmap: ColorMap,
) -> Result<(), String> {
    let fmt = |v: &f64| fmt_tick(*v);
    let (_, cy) = cbar.get_pixel_range();
    let mut bar = ChartBuilder::on(cbar)
        .margin_top((yr.start - cy.start).max(0) as u32)
        .margin_bottom((cy.end - yr.end).max(0) as u32)
        .margin_left(10)
        .margin_right(4)
        .right_y_label_area_size(66)
        .build_cartesian_2d(0.0..1.0, 0.0..fmax)
        .map_err(s)?;
    let (bx, by) = bar.plotting_area().get_pixel_range();
    let (bw, bh) = ((bx.end - bx.start).max(1), (by.end - by.start).max(1));
    let mut buf = Vec::with_capacity((bw * bh * 3) as usize);
    for j in 0..bh {
        let c = cmap.rgb(1.0 - (j as f64 + 0.5) / bh as f64);
        for _ in 0..bw {
            buf.extend_from_slice(&c);
        }
    }
    root.draw(
        &BitMapElement::with_owned_buffer((bx.start, by.start), (bw as u32, bh as u32), buf)
            .ok_or("colour bar size")?,
    )
    .map_err(s)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("tension t∞ (N)")
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 13))
        .y_label_formatter(&fmt)
        .draw()
        .map_err(s)?;
    root.draw(&Rectangle::new(
        [(bx.start, by.start), (bx.end, by.end)],
        BLACK.stroke_width(1),
    ))
    .map_err(s)?;
    Ok(())
}

pub(super) fn tendon_label(name: &str, j: usize, ev: Option<&Evaluation>) -> String {
    match ev {
        Some(e) => format!("{name}: {} N", fmt_tick((e.t_inf[j] * 10.0).round() / 10.0)),
        None => name.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use taut_core::model::interference::{interferences, Clearance};
    use taut_core::model::AnyNetwork;

    fn svg(net: &Network, q: &[f64], marked: Option<&[Part]>) -> String {
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, (640, 480)).into_drawing_area();
            match marked {
                None => draw_network_on(&root, &root, net, q, None, None),
                Some(m) => draw_network_on_marked(&root, &root, net, q, None, None, m),
            }
            .unwrap();
            root.present().unwrap();
        }
        out
    }

    /// Marked (interfering) parts are drawn in [`MARK`] red; nothing marked
    /// is the plain drawing, byte for byte.
    #[test]
    fn interference_marks_are_drawn_red() {
        let net = taut_core::model::builtin::plant1(0.5, 1.0, 100.0);
        // the left arm folded across the right one's tendons
        let q = [0.3, -0.4, 2.2, 1.9];
        let hits = interferences(
            &AnyNetwork::Planar(net.clone()),
            &q,
            &Clearance {
                bar_radius: 0.02,
                tendon_radius: 0.005,
            },
        );
        let marked: Vec<Part> = hits.iter().flat_map(|h| [h.a, h.b]).collect();
        assert!(
            marked.iter().any(|p| matches!(p, Part::Bar { .. })),
            "{hits:?}"
        );
        let plain = svg(&net, &q, None);
        assert_eq!(svg(&net, &q, Some(&[])), plain);
        let red = format!("#{:02X}{:02X}{:02X}", MARK.0, MARK.1, MARK.2);
        assert!(!plain.contains(&red));
        let drawn = svg(&net, &q, Some(&marked));
        assert!(drawn.contains(&red), "no {red} in the marked drawing");
        assert!(drawn.contains("interfering parts in red"));
    }
}
