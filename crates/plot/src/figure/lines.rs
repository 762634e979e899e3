//! A line panel: each metric along one axis, infeasible stretches shaded.

use super::*;
use crate::colors::{series_look, SERIES};
use crate::font::FONT;
use crate::layout::PanelLayout;
use crate::legend::{draw_series_labels, line_sample, LegendStyle};
use crate::plan::FigurePlan;
use crate::schema::Quantity;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;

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
pub(super) fn draw_lines<DB: DrawingBackend>(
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
