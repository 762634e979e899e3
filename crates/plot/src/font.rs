//! The one font of every figure (maps, lines, 3-D views, the minimum-time
//! and feedback plots): DejaVu Sans, regular and bold, embedded in the
//! binary (`assets/fonts/`, its licence beside it) and registered as
//! plotters' `sans-serif`. No figure reads a system font, so none needs one
//! installed, and every machine draws the same bytes.

use plotters::style::FontStyle;

/// The family every figure's text is set in.
pub(crate) const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans as [`FONT`] (once per process).
pub fn ensure_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../../../assets/fonts/DejaVuSans.ttf"),
        );
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Bold,
            include_bytes!("../../../assets/fonts/DejaVuSans-Bold.ttf"),
        );
    });
}
