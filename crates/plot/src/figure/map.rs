//! A map panel: the raster, the hatching of infeasible points, level
//! curves and their labels, the colour bar; and the map figure's legend row.

use super::*;
use crate::colors::infeasible_rgb;
use crate::font::FONT;
use crate::layout::PanelLayout;
use crate::levels::LevelCurve;
use crate::plan::FigurePlan;
use crate::slice::Grid2;
use crate::text::TextBox;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A map panel to draw, with what every panel of the figure shares.
pub(super) struct MapPanel<'a> {
    pub(super) grid: &'a Grid2,
    pub(super) curves: &'a [LevelCurve],
    pub(super) scale: &'a Scale,
    pub(super) plan: &'a FigurePlan,
    pub(super) levels: &'a [f64],
}

/// A map panel laid out as `pl`: the caption, the raster, the axes and
/// their captions, the level curves and their labels, a frame, and the
/// colour bar on the right.
pub(super) fn draw_map<DB: DrawingBackend>(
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

/// The legend row of a map figure, laid out as `lay`.
pub(super) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lay: &crate::layout::LegendLayout,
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
