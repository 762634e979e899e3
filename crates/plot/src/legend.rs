//! The legend box (plotters' series labels) of a chart, one way for every
//! chart with labelled series: the line plots of `taut plot`
//! ([`super::figure`]), the minimum-time plots (`taut_motion::trajectory::plot`)
//! and the feedback time plots (`taut_motion::control::plot`). Depends on plotters
//! only.

use super::font::FONT;
use plotters::element::PathElement;
use plotters::prelude::*;

/// Where and how a chart's legend box is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendStyle {
    pub position: SeriesLabelPosition,
    /// Opacity of the box's white background.
    pub background: f64,
    pub border: RGBColor,
    /// Label font size (px), in the figures' `sans-serif`.
    pub font_size: u32,
}

impl LegendStyle {
    /// In the upper right corner, black border, 85 % opaque.
    pub fn upper_right(font_size: u32) -> LegendStyle {
        LegendStyle {
            position: SeriesLabelPosition::UpperRight,
            background: 0.85,
            border: BLACK,
            font_size,
        }
    }
}

/// Draws the legend of the series drawn on `chart` with `.label(…)`.
pub fn draw_series_labels<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    style: &LegendStyle,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(style.position.clone())
        .background_style(WHITE.mix(style.background))
        .border_style(style.border)
        .label_font((FONT, style.font_size))
        .draw()
        .map_err(|e| e.to_string())
}

/// A legend sample for a line series: a `len` px stroke in `style`
/// (for `.legend(…)`).
pub fn line_sample(style: ShapeStyle, len: i32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + len, y)], style)
}
