//! A 3-D network at configuration `q`, drawn in an axonometric view (the
//! world z axis up, 20° above the x–y plane, from the azimuth of
//! [`best_azimuth`]: −60° unless another keeps the bars further apart):
//! bars, pins, nodes and straight tendons, each tendon coloured by its
//! `S∞`-optimal tension when a torque is given (as [`super::draw`] does for
//! planar networks, with the same colour bar).

use super::colors::ColorMap;
use super::draw::scene_frame;
use super::draw::{
    err, outcome_line, prepare_output, s, scene_chart, tendon_color, tension_bar, Drawn,
};
use super::figure::draw_boxes;
use super::font::ensure_fonts;
use super::layout::Rect;
use super::text::{boxes_centred, fit, line_height, measure, TextBox};
use super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use taut_core::model::interference::Part;
use taut_core::model::spatial::{Mount, SpatialNetwork, SpatialNodeAt};
use taut_core::saturation::{self, Evaluation, Infeasible};

/// The view: the default azimuth and the elevation of the viewer (deg).
pub const AZIMUTH_DEG: f64 = -60.0;
pub const ELEVATION_DEG: f64 = 20.0;

/// Screen coordinates `(right, up)` of a world point (m), seen from the
/// default azimuth.
pub fn project(p: glam::DVec3) -> (f64, f64) {
    project_from(p, AZIMUTH_DEG)
}

/// Screen coordinates `(right, up)` of a world point (m), seen from
/// `azimuth` (deg) at [`ELEVATION_DEG`].
pub fn project_from(p: glam::DVec3, azimuth: f64) -> (f64, f64) {
    let (sa, ca) = azimuth.to_radians().sin_cos();
    let (se, ce) = ELEVATION_DEG.to_radians().sin_cos();
    let right = -sa * p.x + ca * p.y;
    let up = -se * ca * p.x - se * sa * p.y + ce * p.z;
    (right, up)
}

/// Where a bar's label hangs: 70 % along it, away from the crossing of a
/// twisted prism's bars.
fn label_anchor(e: &[(f64, f64); 2]) -> (f64, f64) {
    (0.3 * e[0].0 + 0.7 * e[1].0, 0.3 * e[0].1 + 0.7 * e[1].1)
}

/// The azimuth (deg, in steps of 15°) from which the bars' label anchors
/// and the nodes lie furthest apart on screen (their least distance,
/// relative to the drawing's extent), so bars hide each other least; the
/// default −60° unless another is better by more than 10 %.
pub fn best_azimuth(net: &SpatialNetwork, q: &[f64]) -> f64 {
    let score = |az: f64| {
        let mut pts: Vec<(f64, f64)> = net
            .bar_endpoints(q)
            .iter()
            .map(|e| label_anchor(&[project_from(e[0], az), project_from(e[1], az)]))
            .collect();
        pts.extend(
            net.node_positions(q)
                .into_iter()
                .map(|p| project_from(p, az)),
        );
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &pts {
            (x0, x1, y0, y1) = (x0.min(p.0), x1.max(p.0), y0.min(p.1), y1.max(p.1));
        }
        let ext = (x1 - x0).max(y1 - y0).max(1e-9);
        let mut least = f64::INFINITY;
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                let d = ((pts[i].0 - pts[j].0).powi(2) + (pts[i].1 - pts[j].1).powi(2)).sqrt();
                least = least.min(d / ext);
            }
        }
        least
    };
    let base = score(AZIMUTH_DEG);
    let (mut best, mut best_s) = (AZIMUTH_DEG, base);
    for k in 0..24 {
        let az = -180.0 + 15.0 * k as f64;
        let sc = score(az);
        if sc > best_s {
            (best, best_s) = (az, sc);
        }
    }
    if best_s > 1.1 * base {
        best
    } else {
        AZIMUTH_DEG
    }
}

/// The labels of a drawing: bar names (bold, 13 px) and node names
/// (11 px) placed without overlap, each at the first of a ring of
/// positions around its anchor that is free and inside the plot area; the
/// names with no free place are left out (the drawing lists them).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneLabels {
    pub boxes: Vec<TextBox>,
    /// Whether each box is a bar's (bold) label.
    pub bold: Vec<bool>,
    pub dropped: Vec<String>,
}

/// The labels of `net` at `q` from `azimuth` in a scene area `scene`
/// (pixels of the canvas): what [`draw`] places, for tests.
pub fn scene_labels(net: &SpatialNetwork, q: &[f64], azimuth: f64, scene: Rect) -> SceneLabels {
    let ends: Vec<[(f64, f64); 2]> = net
        .bar_endpoints(q)
        .iter()
        .map(|e| [project_from(e[0], azimuth), project_from(e[1], azimuth)])
        .collect();
    let nodes: Vec<(f64, f64)> = net
        .node_positions(q)
        .into_iter()
        .map(|p| project_from(p, azimuth))
        .collect();
    let pts: Vec<(f64, f64)> = ends.iter().flatten().chain(&nodes).copied().collect();
    let [x0, x1, y0, y1] = scene_frame(&pts, 0.08, (scene.w() as u32, scene.h() as u32));
    // the plot area of `scene_chart`: margins 10, label areas 50 (left), 40 (bottom)
    let plot = Rect::new(scene.x0 + 60, scene.y0 + 10, scene.x1 - 10, scene.y1 - 50);
    let to_px = |p: (f64, f64)| {
        (
            plot.x0 as f64 + (p.0 - x0) / (x1 - x0) * plot.w() as f64,
            plot.y1 as f64 - (p.1 - y0) / (y1 - y0) * plot.h() as f64,
        )
    };
    // Node dots are obstacles too.
    let mut taken: Vec<TextBox> = nodes
        .iter()
        .map(|p| {
            let (x, y) = to_px(*p);
            let (x, y) = (x as i32, y as i32);
            TextBox {
                text: String::new(),
                x0: x - 5,
                y0: y - 5,
                x1: x + 6,
                y1: y + 6,
                size: 0,
                vertical: false,
            }
        })
        .collect();
    let dots = taken.len();
    let mut wanted: Vec<(String, (f64, f64), u32, bool)> = net
        .bars
        .iter()
        .zip(&ends)
        .map(|(b, e)| (b.name.clone(), to_px(label_anchor(e)), 13, true))
        .collect();
    wanted.extend(
        net.nodes
            .iter()
            .zip(&nodes)
            .map(|(n, p)| (n.name.clone(), to_px(*p), 11, false)),
    );
    let mut out = SceneLabels {
        boxes: Vec::new(),
        bold: Vec::new(),
        dropped: Vec::new(),
    };
    let dirs = [
        (1.0, 0.0),
        (1.0, -1.0),
        (-1.0, 0.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (-1.0, 1.0),
        (0.0, -1.0),
        (0.0, 1.0),
    ];
    for (text, (ax, ay), size, bold) in wanted {
        let (tw, _) = measure(&text, size, bold);
        let (tw, th) = (tw as i32, line_height(size) as i32);
        let mut placed = None;
        'search: for r in [8.0, 14.0, 22.0, 32.0] {
            for (dx, dy) in dirs {
                // the box's near edge at distance r from the anchor
                let cx = ax + dx * (r + tw as f64 / 2.0);
                let cy = ay + dy * (r + th as f64 / 2.0) * if dx == 0.0 { 1.0 } else { 0.8 };
                let b = TextBox {
                    text: text.clone(),
                    x0: (cx - tw as f64 / 2.0).round() as i32,
                    y0: (cy - th as f64 / 2.0).round() as i32,
                    x1: (cx - tw as f64 / 2.0).round() as i32 + tw,
                    y1: (cy - th as f64 / 2.0).round() as i32 + th,
                    size,
                    vertical: false,
                };
                let inside =
                    b.x0 >= plot.x0 && b.x1 <= plot.x1 && b.y0 >= plot.y0 && b.y1 <= plot.y1;
                if inside && taken.iter().all(|t| !t.overlaps(&b)) {
                    placed = Some(b);
                    break 'search;
                }
            }
        }
        match placed {
            Some(b) => {
                taken.push(b.clone());
                out.boxes.push(b);
                out.bold.push(bold);
            }
            None => out.dropped.push(text),
        }
    }
    debug_assert!(taken.len() >= dots);
    out
}

/// Draws `net` at `q` into `file` (`.png`/`.svg`); with `tau`, tendons
/// coloured by their `S∞`-optimal tensions.
pub fn draw_spatial(
    net: &SpatialNetwork,
    q: &[f64],
    tau: Option<&[f64]>,
    file: &Path,
    size: (u32, u32),
) -> Result<Drawn, PlotError> {
    net.check_q(q)
        .map_err(|e| PlotError::Request(e.to_string()))?;
    if let Some(t) = tau {
        if t.len() != net.n() {
            return Err(PlotError::Request(format!(
                "τ has {} entries, network `{}` has {} coordinates",
                t.len(),
                net.name,
                net.n()
            )));
        }
    }
    let svg = prepare_output(file, size)?;
    let evaluation = evaluate(net, q, tau);
    let res = if svg {
        let root = SVGBackend::new(file, size).into_drawing_area();
        draw(&root, &root, net, q, evaluation.as_ref(), Look::default())
            .and_then(|_| root.present().map_err(s))
    } else {
        let root = BitMapBackend::new(file, size).into_drawing_area();
        draw(&root, &root, net, q, evaluation.as_ref(), Look::default())
            .and_then(|_| root.present().map_err(s))
    };
    res.map_err(err(file))?;
    Ok(Drawn {
        file: file.to_path_buf(),
        evaluation,
    })
}

fn evaluate(
    net: &SpatialNetwork,
    q: &[f64],
    tau: Option<&[f64]>,
) -> Option<Result<Evaluation, Infeasible>> {
    tau.map(|tau| {
        let g = net.coupling(q).map_err(Infeasible::from)?;
        saturation::evaluate(&g, &net.yields(), tau)
    })
}

/// Draws `net` at `q` into `area`, a part of the figure `root`; `emphasis`
/// as for [`super::draw::draw_network_on`].
pub fn draw_spatial_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    net: &SpatialNetwork,
    q: &[f64],
    tau: Option<&[f64]>,
    emphasis: Option<&[bool]>,
) -> Result<(), PlotError> {
    draw_spatial_on_marked(root, area, net, q, tau, emphasis, &[])
}

/// [`draw_spatial_on`] with the parts `marked` (the bars `Part::Bar {
/// chain: 0, bar }` and tendons of
/// [`taut_core::model::interference::interferences`]' hits) drawn in
/// [`super::draw::MARK`] red, thicker, as the planar drawing marks them.
pub fn draw_spatial_on_marked<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    net: &SpatialNetwork,
    q: &[f64],
    tau: Option<&[f64]>,
    emphasis: Option<&[bool]>,
    marked: &[Part],
) -> Result<(), PlotError> {
    ensure_fonts();
    net.check_q(q)
        .map_err(|e| PlotError::Request(e.to_string()))?;
    let evaluation = evaluate(net, q, tau);
    let look = Look { emphasis, marked };
    draw(root, area, net, q, evaluation.as_ref(), look).map_err(err(Path::new(&net.name)))
}

/// How parts are coloured besides their tensions.
#[derive(Clone, Copy, Default)]
struct Look<'a> {
    emphasis: Option<&'a [bool]>,
    marked: &'a [Part],
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    net: &SpatialNetwork,
    q: &[f64],
    outcome: Option<&Result<Evaluation, Infeasible>>,
    look: Look,
) -> Result<(), String> {
    let Look { emphasis, marked } = look;
    ensure_fonts();
    area.fill(&WHITE).map_err(s)?;
    let ev = outcome.and_then(|o| o.as_ref().ok());
    let (w, _) = area.dim_in_pixel();
    let az = best_azimuth(net, q);
    let title = net.name.clone();
    let subtitle = match outcome {
        None => format!(
            "3-D, n = {}, m = {}; seen from azimuth {az}°, elevation {ELEVATION_DEG}°",
            net.n(),
            net.m()
        ),
        Some(o) => outcome_line(o, "; colours: tensions t∞"),
    };
    let (top, rest) = area.split_vertically(64);
    let cbar_w = if ev.is_some() { 110 } else { 0 };
    let (scene, cbar) = rest.split_horizontally(w - cbar_w);
    let (sx, sy) = scene.get_pixel_range();
    let labels = scene_labels(net, q, az, Rect::new(sx.start, sy.start, sx.end, sy.end));
    let (tx, ty) = top.get_pixel_range();
    let head = Rect::new(tx.start, ty.start, tx.end, ty.end);
    let mut sub = subtitle;
    if !marked.is_empty() {
        sub.push_str("; interfering parts in red");
    }
    if !labels.dropped.is_empty() {
        sub.push_str(&format!("; not labelled: {}", labels.dropped.join(", ")));
    }
    let t = fit(&title, (head.w() - 12).max(0) as u32, 17, 9, 1, true);
    let st = fit(&sub, (head.w() - 12).max(0) as u32, 14, 8, 2, false);
    draw_boxes(root, &boxes_centred(&t, head.cx(), head.y0 + 6), true)?;
    draw_boxes(root, &boxes_centred(&st, head.cx(), head.y0 + 30), false)?;

    let ends: Vec<[(f64, f64); 2]> = net
        .bar_endpoints(q)
        .iter()
        .map(|e| [project_from(e[0], az), project_from(e[1], az)])
        .collect();
    let nodes: Vec<(f64, f64)> = net
        .node_positions(q)
        .into_iter()
        .map(|p| project_from(p, az))
        .collect();
    let pts: Vec<(f64, f64)> = ends.iter().flatten().chain(&nodes).copied().collect();
    let (mut chart, per_px, ext) =
        scene_chart(&scene, &pts, 0.08, "across the view (m)", "up the view (m)")?;

    let fmax = net.yields().iter().copied().fold(0.0, f64::max);
    let cmap = ColorMap::Viridis;
    // Tendons first, bars over them.
    for (j, t) in net.tendons.iter().enumerate() {
        let (color, width) = if marked.contains(&Part::Tendon(j)) {
            (super::draw::MARK, 6)
        } else {
            (tendon_color(j, ev, emphasis, fmax, cmap), 3)
        };
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![nodes[t.from], nodes[t.to]],
                color.stroke_width(width),
            )))
            .map_err(s)?;
    }
    let bar_w = (0.012 * ext / per_px).clamp(3.0, 7.0) as u32;
    for (b, e) in ends.iter().enumerate() {
        let color = if marked.contains(&Part::Bar { chain: 0, bar: b }) {
            super::draw::MARK
        } else {
            RGBColor(0x3a, 0x3a, 0x3a)
        };
        chart
            .draw_series(std::iter::once(PathElement::new(
                e.to_vec(),
                color.stroke_width(bar_w),
            )))
            .map_err(s)?;
        if let Mount::Pinned { .. } = net.bars[b].mount {
            // A pin: a grey triangle under the bar's fixed end.
            let c = chart.backend_coord(&e[0]);
            let tri = vec![(c.0, c.1), (c.0 - 10, c.1 + 14), (c.0 + 10, c.1 + 14)];
            root.draw(&Polygon::new(tri, RGBColor(0xc8, 0xc8, 0xc8).filled()))
                .map_err(s)?;
        }
    }
    for (i, p) in nodes.iter().enumerate() {
        let c = chart.backend_coord(p);
        let base = matches!(net.nodes[i].at, SpatialNodeAt::Base(_));
        let r = if base { 5 } else { 4 };
        root.draw(&Circle::new(c, r, BLACK.filled())).map_err(s)?;
    }
    for (b, bold) in labels.boxes.iter().zip(&labels.bold) {
        let color = if *bold {
            RGBColor(0x20, 0x20, 0x20)
        } else {
            RGBColor(0x50, 0x50, 0x50)
        };
        let font = super::text::font(b.size, *bold);
        root.draw(&Rectangle::new(
            [(b.x0, b.y0 + 1), (b.x1, b.y1 - 1)],
            WHITE.mix(0.7).filled(),
        ))
        .map_err(s)?;
        root.draw(&Text::new(
            b.text.clone(),
            (b.x0, (b.y0 + b.y1) / 2),
            font.color(&color).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(s)?;
    }
    if ev.is_some() {
        let (_, yr) = chart.plotting_area().get_pixel_range();
        tension_bar(root, &cbar, yr, fmax, cmap)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use taut_core::model::interference::{interferences, Clearance};
    use taut_core::model::AnyNetwork;

    fn svg(net: &SpatialNetwork, q: &[f64], marked: &[Part]) -> String {
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, (640, 480)).into_drawing_area();
            draw_spatial_on_marked(&root, &root, net, q, None, None, marked).unwrap();
            root.present().unwrap();
        }
        out
    }

    /// The interfering parts of a 3-D network (Plant 2 with thick bars)
    /// are drawn in `MARK` red, and named in the subtitle; nothing marked is
    /// the plain drawing, byte for byte.
    #[test]
    fn interference_marks_are_drawn_red_in_3d() {
        let net = taut_core::model::spatial::plant2(100.0);
        let q = vec![0.0; net.n()];
        let hits = interferences(
            &AnyNetwork::Spatial(net.clone()),
            &q,
            &Clearance {
                bar_radius: 0.05,
                tendon_radius: 0.01,
            },
        );
        let marked: Vec<Part> = hits.iter().flat_map(|h| [h.a, h.b]).collect();
        assert!(
            marked.iter().any(|p| matches!(p, Part::Bar { .. }))
                && marked.iter().any(|p| matches!(p, Part::Tendon(_))),
            "{hits:?}"
        );
        let mut plain = String::new();
        {
            let root = SVGBackend::with_string(&mut plain, (640, 480)).into_drawing_area();
            draw_spatial_on(&root, &root, &net, &q, None, None).unwrap();
            root.present().unwrap();
        }
        assert_eq!(svg(&net, &q, &[]), plain);
        let m = super::super::draw::MARK;
        let red = format!("#{:02X}{:02X}{:02X}", m.0, m.1, m.2);
        assert!(!plain.contains(&red));
        let drawn = svg(&net, &q, &marked);
        assert!(drawn.contains(&red), "no {red} in the marked drawing");
        assert!(drawn.contains("interfering parts in red"));
    }
}
