//! Time plots of a feedback run (plotters, PNG and SVG): tracking error,
//! tensions with their bounds, `S` over time, and the gain condition (5).
//! Text is set in the figures' one embedded font ([`taut_plot::font`]).

use crate::trajectory::plot::TimePlotError;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;
use taut_plot::legend::{draw_series_labels, line_sample, LegendStyle};

/// The line-series palette shared with every figure ([`taut_plot::colors::SERIES`]).
const COLORS: [RGBColor; 6] = taut_plot::colors::SERIES;

/// A curve of a time plot.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (bounds, thresholds: straight lines only, since plotters'
    /// dashes overshoot on steep jumps).
    pub dashed: bool,
    /// Drawn thin and half transparent with a round marker every few
    /// samples (commanded beside applied values); the legend shows both.
    pub faint: bool,
    /// Colour index; `None` for grey.
    pub color: Option<usize>,
}

/// One time plot.
pub struct TimePlot<'a> {
    pub title: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
    /// Shaded time intervals (saturation events).
    pub shade: &'a [(f64, f64)],
}

fn chart<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, p: &TimePlot) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let pts = || p.series.iter().flat_map(|s| s.points.iter());
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(t, y) in pts() {
        if t.is_finite() && y.is_finite() {
            t0 = t0.min(t);
            t1 = t1.max(t);
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if !(t0 < t1) {
        t1 = t0 + 1.0;
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if !(lo < hi) {
        let d = lo.abs().max(1e-12);
        (lo, hi) = (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    let mut c = ChartBuilder::on(&root)
        .caption(p.title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(e)?;
    c.configure_mesh()
        .x_desc("time (s)")
        .y_desc(p.y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for &(a, b) in p.shade {
        c.draw_series(std::iter::once(Rectangle::new(
            [(a, lo - pad), (b.max(a), hi + pad)],
            RGBColor(0xff, 0xd0, 0xd0).mix(0.6).filled(),
        )))
        .map_err(e)?;
    }
    for s in &p.series {
        let color = s
            .color
            .map_or(RGBColor(0x70, 0x70, 0x70), |i| COLORS[i % COLORS.len()]);
        // Width 1 throughout: plotters draws wider lines past the plot area
        // on near-vertical segments (the one-sample spikes at switching points).
        let style = if s.faint {
            color.mix(0.45).stroke_width(1)
        } else {
            color.stroke_width(1)
        };
        let anno = if s.dashed {
            c.draw_series(DashedLineSeries::new(s.points.clone(), 6, 4, style))
                .map_err(e)?
        } else {
            c.draw_series(LineSeries::new(s.points.clone(), style))
                .map_err(e)?
        };
        if !s.label.is_empty() {
            let anno = anno.label(s.label.clone());
            if s.faint {
                anno.legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (20, 0)], color.mix(0.45).stroke_width(1))
                        + Circle::new((10, 0), 3, color.mix(0.8).stroke_width(1))
                });
            } else if s.dashed {
                anno.legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 20, y)], 6, 4, color.stroke_width(2))
                });
            } else {
                anno.legend(line_sample(color.stroke_width(2), 20));
            }
        }
        if s.faint {
            // markers tell a commanded series from the applied one of its colour
            let every = (s.points.len() / 24).max(1);
            c.draw_series(
                s.points
                    .iter()
                    .step_by(every)
                    .map(|&p| Circle::new(p, 3, color.mix(0.8).stroke_width(1))),
            )
            .map_err(e)?;
        }
    }
    draw_series_labels(&mut c, &LegendStyle::upper_right(14))?;
    root.present().map_err(e)
}

const SIZE: (u32, u32) = (900, 560);

/// Draws `p` to `stem.png` and `stem.svg`.
pub fn draw(stem: &Path, p: &TimePlot) -> Result<(), TimePlotError> {
    taut_plot::font::ensure_fonts();
    let err = |file: &Path| {
        let f = file.display().to_string();
        move |message| TimePlotError::Draw {
            file: f.clone(),
            message,
        }
    };
    let png = stem.with_extension("png");
    chart(BitMapBackend::new(&png, SIZE).into_drawing_area(), p).map_err(err(&png))?;
    let svg = stem.with_extension("svg");
    chart(SVGBackend::new(&svg, SIZE).into_drawing_area(), p).map_err(err(&svg))
}
