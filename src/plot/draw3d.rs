//! A 3-D network at configuration `q`, drawn in an axonometric view (the
//! world z axis up, seen from azimuth −60° and 20° above the x–y plane):
//! bars, pins, nodes and straight tendons, each tendon coloured by its
//! `S∞`-optimal tension when a torque is given (as [`super::draw`] does for
//! planar networks, with the same colour bar).

use super::colors::ColorMap;
use super::draw::{
    err, outcome_line, prepare_output, s, scene_chart, tendon_color, tension_bar, Drawn,
};
use super::figure::{ensure_fonts, FONT};
use super::PlotError;
use crate::model::spatial::{Mount, SpatialNetwork, SpatialNodeAt};
use crate::saturation::{self, Evaluation, Infeasible};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// The view: azimuth and elevation of the viewer (deg).
const AZIMUTH_DEG: f64 = -60.0;
const ELEVATION_DEG: f64 = 20.0;

/// Screen coordinates `(right, up)` of a world point (m).
pub fn project(p: glam::DVec3) -> (f64, f64) {
    let (sa, ca) = AZIMUTH_DEG.to_radians().sin_cos();
    let (se, ce) = ELEVATION_DEG.to_radians().sin_cos();
    let right = -sa * p.x + ca * p.y;
    let up = -se * ca * p.x - se * sa * p.y + ce * p.z;
    (right, up)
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
        draw(&root, &root, net, q, evaluation.as_ref(), None)
            .and_then(|_| root.present().map_err(s))
    } else {
        let root = BitMapBackend::new(file, size).into_drawing_area();
        draw(&root, &root, net, q, evaluation.as_ref(), None)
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
    ensure_fonts();
    net.check_q(q)
        .map_err(|e| PlotError::Request(e.to_string()))?;
    let evaluation = evaluate(net, q, tau);
    draw(root, area, net, q, evaluation.as_ref(), emphasis).map_err(err(Path::new(&net.name)))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    net: &SpatialNetwork,
    q: &[f64],
    outcome: Option<&Result<Evaluation, Infeasible>>,
    emphasis: Option<&[bool]>,
) -> Result<(), String> {
    ensure_fonts();
    area.fill(&WHITE).map_err(s)?;
    let ev = outcome.and_then(|o| o.as_ref().ok());
    let (w, _) = area.dim_in_pixel();
    let title = net.name.clone();
    let subtitle = match outcome {
        None => format!(
            "3-D, n = {}, m = {}; seen from azimuth {AZIMUTH_DEG}°, elevation {ELEVATION_DEG}°",
            net.n(),
            net.m()
        ),
        Some(o) => outcome_line(o, "; colours: tensions t∞"),
    };
    let (top, rest) = area.split_vertically(64);
    for (text, y, size, bold) in [(title, 22, 17, true), (subtitle, 48, 14, false)] {
        let mut font = (FONT, size).into_font();
        if bold {
            font = font.style(FontStyle::Bold);
        }
        top.draw(&Text::new(
            text,
            (w as i32 / 2, y),
            font.color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(s)?;
    }
    let cbar_w = if ev.is_some() { 110 } else { 0 };
    let (scene, cbar) = rest.split_horizontally(w - cbar_w);

    let ends: Vec<[(f64, f64); 2]> = net
        .bar_endpoints(q)
        .iter()
        .map(|e| [project(e[0]), project(e[1])])
        .collect();
    let nodes: Vec<(f64, f64)> = net.node_positions(q).into_iter().map(project).collect();
    let pts: Vec<(f64, f64)> = ends.iter().flatten().chain(&nodes).copied().collect();
    let (mut chart, per_px, ext) =
        scene_chart(&scene, &pts, 0.08, "across the view (m)", "up the view (m)")?;

    let fmax = net.yields().iter().copied().fold(0.0, f64::max);
    let cmap = ColorMap::Viridis;
    // Tendons first, bars over them.
    for (j, t) in net.tendons.iter().enumerate() {
        let color = tendon_color(j, ev, emphasis, fmax, cmap);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![nodes[t.from], nodes[t.to]],
                color.stroke_width(3),
            )))
            .map_err(s)?;
    }
    let bar_w = (0.012 * ext / per_px).clamp(3.0, 7.0) as u32;
    for (b, e) in ends.iter().enumerate() {
        chart
            .draw_series(std::iter::once(PathElement::new(
                e.to_vec(),
                RGBColor(0x3a, 0x3a, 0x3a).stroke_width(bar_w),
            )))
            .map_err(s)?;
        // Labels at 70 % along, away from the crossing of a twisted prism's bars.
        let mid = (0.3 * e[0].0 + 0.7 * e[1].0, 0.3 * e[0].1 + 0.7 * e[1].1);
        let c = chart.backend_coord(&mid);
        root.draw(&Text::new(
            net.bars[b].name.clone(),
            (c.0 + 8, c.1),
            (FONT, 13)
                .into_font()
                .style(FontStyle::Bold)
                .color(&RGBColor(0x20, 0x20, 0x20))
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))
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
        root.draw(&Text::new(
            net.nodes[i].name.clone(),
            (c.0 + 7, c.1 - 7),
            (FONT, 11)
                .into_font()
                .color(&RGBColor(0x50, 0x50, 0x50))
                .pos(Pos::new(HPos::Left, VPos::Bottom)),
        ))
        .map_err(s)?;
    }
    if ev.is_some() {
        let (_, yr) = chart.plotting_area().get_pixel_range();
        tension_bar(root, &cbar, yr, fmax, cmap)?;
    }
    Ok(())
}
