//! The two plots of the paper's Fig. 7, as PNG and SVG (plotters):
//! (a) tensions against time, (b) `ṡ` against `s` with the MVC and the
//! switching points; each with the smooth (rate-limited) motion beside the
//! bang-bang one when there is one; and the price of smoothness `T(R)`.
//!
//! Text is set in the figures' one embedded font ([`taut_plot::font`]).

use super::smooth::SmoothSolution;
use super::Solution;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use taut_plot::legend::{draw_series_labels, line_sample, LegendStyle};

#[derive(Debug, thiserror::Error)]
pub enum TimePlotError {
    #[error("cannot draw `{file}`: {message}")]
    Draw { file: String, message: String },
}

fn err(file: &Path) -> impl Fn(String) -> TimePlotError + '_ {
    move |message| TimePlotError::Draw {
        file: file.display().to_string(),
        message,
    }
}

/// The line-series palette shared with every figure ([`taut_plot::colors::SERIES`]).
const COLORS: [RGBColor; 6] = taut_plot::colors::SERIES;

/// What the tension plot shows.
pub struct TensionPlot<'a> {
    pub title: &'a str,
    pub names: &'a [String],
    /// Tendon indices to draw.
    pub which: &'a [usize],
    pub min: &'a [f64],
    pub max: &'a [f64],
}

fn tension_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    sol: &Solution,
    smooth: Option<&SmoothSolution>,
    p: &TensionPlot,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let lo = p
        .which
        .iter()
        .map(|&j| p.min[j])
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let hi = p.which.iter().map(|&j| p.max[j]).fold(0.0, f64::max);
    let pad = 0.05 * (hi - lo);
    let t_end = sol
        .total_time
        .max(smooth.map_or(0.0, |sm| sm.total_time))
        .max(1e-12);
    let mut chart = ChartBuilder::on(&root)
        .caption(p.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("tension (N)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for (c, &j) in p.which.iter().enumerate() {
        let color = COLORS[c % COLORS.len()];
        let pts: Vec<(f64, f64)> = sol
            .time
            .iter()
            .zip(&sol.tensions)
            .map(|(&t, ten)| (t, ten[j]))
            .collect();
        let (style, label) = match smooth {
            None => (color.stroke_width(1), p.names[j].clone()),
            Some(_) => (
                color.mix(0.45).stroke_width(1),
                format!("{} bang-bang", p.names[j]),
            ),
        };
        chart
            .draw_series(LineSeries::new(pts, style))
            .map_err(e)?
            .label(label)
            .legend(line_sample(style, 20));
        if let Some(sm) = smooth {
            let pts: Vec<(f64, f64)> = sm
                .time
                .iter()
                .zip(&sm.tensions)
                .map(|(&t, ten)| (t, ten[j]))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(3)))
                .map_err(e)?
                .label(format!("{} smooth", p.names[j]))
                .legend(line_sample(color.stroke_width(3), 20));
        }
        for bound in [p.min[j], p.max[j]] {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, bound), (t_end, bound)],
                    6,
                    4,
                    BLACK.mix(0.5).stroke_width(1),
                ))
                .map_err(e)?;
        }
    }
    for sw in &sol.switches {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(sw.time, lo), (sw.time, hi)],
                3,
                3,
                BLACK.mix(0.3).stroke_width(1),
            ))
            .map_err(e)?;
    }
    draw_series_labels(&mut chart, &LegendStyle::upper_right(15))?;
    root.present().map_err(e)
}

fn phase_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    sol: &Solution,
    smooth: Option<&SmoothSolution>,
    title: &str,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let vmax = sol.sdot.iter().copied().fold(0.0, f64::max);
    // The MVC can be far above the trajectory (or capped at √X_CAP): show 2.5× ṡ_max.
    let mvc_top = sol
        .mvc
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let top = (2.5 * vmax).min(1.05 * mvc_top).max(1.05 * vmax).max(1e-9);
    let (s0, s1) = (sol.s[0], *sol.s.last().unwrap());
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(s0..s1, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("s")
        .y_desc("ds/dt (1/s)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    let mvc: Vec<(f64, f64)> = sol
        .s
        .iter()
        .zip(&sol.mvc)
        .map(|(&s, &v)| (s, v.min(top)))
        .collect();
    chart
        .draw_series(LineSeries::new(mvc, COLORS[1].stroke_width(2)))
        .map_err(e)?
        .label("MVC")
        .legend(line_sample(COLORS[1].stroke_width(2), 20));
    let traj: Vec<(f64, f64)> = sol
        .s
        .iter()
        .copied()
        .zip(sol.sdot.iter().copied())
        .collect();
    chart
        .draw_series(LineSeries::new(traj, COLORS[0].stroke_width(2)))
        .map_err(e)?
        .label("ds/dt (time-optimal, bang-bang)")
        .legend(line_sample(COLORS[0].stroke_width(2), 20));
    if let Some(sm) = smooth {
        let traj: Vec<(f64, f64)> = sm.s.iter().copied().zip(sm.sdot.iter().copied()).collect();
        chart
            .draw_series(LineSeries::new(traj, COLORS[2].stroke_width(2)))
            .map_err(e)?
            .label("ds/dt (smooth, |dt/dt| ≤ R)")
            .legend(line_sample(COLORS[2].stroke_width(2), 20));
    }
    chart
        .draw_series(
            sol.switches
                .iter()
                .map(|sw| Circle::new((sw.s, sw.sdot), 6, BLACK.stroke_width(2))),
        )
        .map_err(e)?
        .label("switching point")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
    draw_series_labels(&mut chart, &LegendStyle::upper_right(15))?;
    root.present().map_err(e)
}

const SIZE: (u32, u32) = (900, 600);

/// Fig. 7a to `stem.png` and `stem.svg` (with the smooth motion, if any).
pub fn tensions(
    stem: &Path,
    sol: &Solution,
    smooth: Option<&SmoothSolution>,
    p: &TensionPlot,
) -> Result<(), TimePlotError> {
    taut_plot::font::ensure_fonts();
    let png = stem.with_extension("png");
    tension_chart(
        BitMapBackend::new(&png, SIZE).into_drawing_area(),
        sol,
        smooth,
        p,
    )
    .map_err(err(&png))?;
    let svg = stem.with_extension("svg");
    tension_chart(
        SVGBackend::new(&svg, SIZE).into_drawing_area(),
        sol,
        smooth,
        p,
    )
    .map_err(err(&svg))
}

/// Fig. 7b to `stem.png` and `stem.svg` (with the smooth motion, if any).
pub fn phase_plane(
    stem: &Path,
    sol: &Solution,
    smooth: Option<&SmoothSolution>,
    title: &str,
) -> Result<(), TimePlotError> {
    taut_plot::font::ensure_fonts();
    let png = stem.with_extension("png");
    phase_chart(
        BitMapBackend::new(&png, SIZE).into_drawing_area(),
        sol,
        smooth,
        title,
    )
    .map_err(err(&png))?;
    let svg = stem.with_extension("svg");
    phase_chart(
        SVGBackend::new(&svg, SIZE).into_drawing_area(),
        sol,
        smooth,
        title,
    )
    .map_err(err(&svg))
}

/// One curve of the price-of-smoothness plot: a label, `(R, T)` points and
/// the bang-bang time it tends to.
pub struct PriceCurve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub bang: f64,
}

fn price_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    curves: &[PriceCurve],
    title: &str,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let r0 = all().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let r1 = all().map(|p| p.0).fold(0.0, f64::max);
    let t_hi = all().map(|p| p.1).fold(0.0, f64::max);
    let t_lo = curves
        .iter()
        .map(|c| c.bang)
        .chain(all().map(|p| p.1))
        .fold(f64::INFINITY, f64::min);
    let pad = 0.05 * (t_hi - t_lo).max(1e-9);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(
            ((r0 / 1.2)..(r1 * 1.2)).log_scale(),
            (t_lo - pad)..(t_hi + pad),
        )
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("tension-rate limit R (N/s)")
        .y_desc("minimum time T (s)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for (c, curve) in curves.iter().enumerate() {
        let color = COLORS[c % COLORS.len()];
        chart
            .draw_series(LineSeries::new(curve.points.clone(), color.stroke_width(2)))
            .map_err(e)?
            .label(format!("{} smooth", curve.label))
            .legend(line_sample(color.stroke_width(2), 20));
        chart
            .draw_series(
                curve
                    .points
                    .iter()
                    .map(|&p| Circle::new(p, 4, color.filled())),
            )
            .map_err(e)?;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(r0 / 1.2, curve.bang), (r1 * 1.2, curve.bang)],
                6,
                4,
                color.mix(0.6).stroke_width(1),
            ))
            .map_err(e)?
            .label(format!("{} bang-bang (R = ∞)", curve.label))
            .legend(line_sample(color.mix(0.6).stroke_width(1), 20));
    }
    draw_series_labels(&mut chart, &LegendStyle::upper_right(15))?;
    root.present().map_err(e)
}

/// `T(R)` to `stem.png` and `stem.svg`.
pub fn price_of_smoothness(
    stem: &Path,
    curves: &[PriceCurve],
    title: &str,
) -> Result<(), TimePlotError> {
    taut_plot::font::ensure_fonts();
    let png = stem.with_extension("png");
    price_chart(
        BitMapBackend::new(&png, SIZE).into_drawing_area(),
        curves,
        title,
    )
    .map_err(err(&png))?;
    let svg = stem.with_extension("svg");
    price_chart(
        SVGBackend::new(&svg, SIZE).into_drawing_area(),
        curves,
        title,
    )
    .map_err(err(&svg))
}
