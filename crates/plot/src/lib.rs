//! Figures: heatmaps of any metric over two axes of a result, with
//! a colour bar, labelled level curves and infeasible points hatched;
//! difference and ratio maps; the §4 upper bound (`bound_ls`, MATH.md §6)
//! beside the exact `S∞`, `S₂` along a line of the grid; drawings of a
//! network at a configuration with tendons coloured by their `S∞`-optimal
//! tensions.
//!
//! - the request, what a figure shows ([`PlotRequest`]), as typed on the command line or in `[[plot]]`, is part of the study vocabulary (`taut_core::study::plot`);
//! - [`schema`]: what a result holds, its axes and fields ([`Schema`]), and how a metric is shown ([`Quantity`]);
//! - [`plan`](mod@plan): a request checked against a schema and resolved into panels ([`plan()`], [`FigurePlan`]);
//! - [`slice`](mod@slice): a result directory read ([`ResultSet`]) and sliced into 2-D grids ([`Grid2`]) and 1-D lines;
//! - [`levels`]: level curves in axis units ([`level_curves`]), testable without images;
//! - [`figure`]: drawing with plotters onto PNG or SVG;
//! - [`legend`]: the legend box of a chart, shared with the minimum-time and feedback plots;
//! - [`draw`]: the network drawing of `taut draw`;
//! - [`crate::cli`]: `taut plot` and `taut draw`.

pub mod colors;
pub mod draw;
pub mod draw3d;
pub mod figure;
pub mod font;
pub mod layout;
pub mod legend;
pub mod levels;
pub mod plan;
pub mod schema;
pub mod slice;
pub mod text;

pub use figure::{render, Rendered};
pub use levels::{level_curves, LevelCurve};
pub use plan::{plan, FigurePlan};
pub use schema::{AxisView, Quantity, Schema};
pub use slice::{Grid2, ResultSet};
pub use taut_core::study::plot::{Fix, FixValue, Operand, PanelSpec, PlotKind, PlotRequest};

/// Largest side of a picture (px).
pub const MAX_SIDE: u32 = 16384;
/// Most pixels of a picture (64 Mpx: 192 MiB of RGB while it is drawn).
pub const MAX_PIXELS: u64 = 1 << 26;

/// Checks a picture size before anything is allocated or drawn: at least
/// 200 × 150 px (room for axes and labels), at most [`MAX_SIDE`] per side
/// and [`MAX_PIXELS`] in all ([`PlotError::Request`] saying which).
pub fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    if width < 200 || height < 150 {
        return Err(PlotError::Request(format!(
            "{width}×{height} px is too small for a figure; use at least 200×150"
        )));
    }
    if width > MAX_SIDE || height > MAX_SIDE || u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(PlotError::Request(format!(
            "{width}×{height} px is too large; at most {MAX_SIDE} px per side and {} Mpx in all",
            MAX_PIXELS >> 20
        )));
    }
    Ok(())
}

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The request does not fit the result (a missing field or axis, a bad
    /// selection); the message lists what exists.
    #[error("{0}")]
    Request(String),
    #[error("cannot read result {path}: {message}")]
    Result { path: String, message: String },
    #[error("cannot draw {path}: {message}")]
    Draw { path: String, message: String },
    /// `[[plot]]` number `index` of a study does not fit its result.
    #[error("plot[{index}]: {error}")]
    Study { index: usize, error: Box<PlotError> },
}

/// Checks every `[[plot]]` of a study against the result it will have
/// (its axes and fields), before anything runs: `plot[i]: why` for the
/// first that does not fit ([`PlotError::Study`]).
pub fn check_study(study: &taut_core::study::Study) -> Result<(), PlotError> {
    let schema = Schema::of_study(study);
    for (i, req) in study.plots.iter().enumerate() {
        plan(&schema, req).map_err(|e| PlotError::Study {
            index: i,
            error: Box::new(e),
        })?;
    }
    Ok(())
}

/// Draws a network of either kind into `area`: planar as [`draw::draw_network_on`],
/// 3-D as [`draw3d::draw_spatial_on`] (here, above both, so neither
/// drawing module depends on the other's dispatcher).
pub fn draw_any_on<DB: plotters::prelude::DrawingBackend>(
    root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    area: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    net: &taut_core::model::AnyNetwork,
    q: &[f64],
    tau: Option<&[f64]>,
    emphasis: Option<&[bool]>,
) -> Result<(), PlotError> {
    draw_any_on_marked(root, area, net, q, tau, emphasis, &[])
}

/// [`draw_any_on`] with the parts `marked` (interfering bars and tendons)
/// drawn in [`draw::MARK`] red, thicker.
pub fn draw_any_on_marked<DB: plotters::prelude::DrawingBackend>(
    root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    area: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    net: &taut_core::model::AnyNetwork,
    q: &[f64],
    tau: Option<&[f64]>,
    emphasis: Option<&[bool]>,
    marked: &[taut_core::model::interference::Part],
) -> Result<(), PlotError> {
    match net {
        taut_core::model::AnyNetwork::Planar(n) => {
            draw::draw_network_on_marked(root, area, n, q, tau, emphasis, marked)
        }
        taut_core::model::AnyNetwork::Spatial(n) => {
            draw3d::draw_spatial_on_marked(root, area, n, q, tau, emphasis, marked)
        }
        taut_core::model::AnyNetwork::Bodies(b) => Err(PlotError::Request(format!(
            "`{}` is a multibody network; networks drawn in figures are planar or 3-D bars",
            b.name
        ))),
    }
}
