//! Colour maps: viridis (sequential, perceptually uniform, readable in grey)
//! for saturations and ratios, a red–blue diverging map centred on 0 for
//! differences, and the hatched grey of infeasible points.

use plotters::style::RGBColor;

/// Eleven samples of matplotlib's viridis, interpolated linearly.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x24, 0x75),
    (0x41, 0x44, 0x87),
    (0x35, 0x5f, 0x8d),
    (0x2a, 0x78, 0x8e),
    (0x21, 0x91, 0x8c),
    (0x22, 0xa8, 0x84),
    (0x44, 0xbf, 0x70),
    (0x7a, 0xd1, 0x51),
    (0xbd, 0xdf, 0x26),
    (0xfd, 0xe7, 0x25),
];

/// ColorBrewer RdBu reversed: blue below 0, red above.
const DIVERGING: [(u8, u8, u8); 9] = [
    (0x05, 0x30, 0x61),
    (0x21, 0x66, 0xac),
    (0x43, 0x93, 0xc3),
    (0x92, 0xc5, 0xde),
    (0xf7, 0xf7, 0xf7),
    (0xf4, 0xa5, 0x82),
    (0xd6, 0x60, 0x4d),
    (0xb2, 0x18, 0x2b),
    (0x67, 0x00, 0x1f),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorMap {
    Viridis,
    Diverging,
}

fn lerp(table: &[(u8, u8, u8)], t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let u = t * (table.len() - 1) as f64;
    let i = (u.floor() as usize).min(table.len() - 2);
    let f = u - i as f64;
    let (a, b) = (table[i], table[i + 1]);
    let mix = |x: u8, y: u8| (x as f64 + f * (y as f64 - x as f64)).round() as u8;
    [mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2)]
}

impl ColorMap {
    /// The colour of `t ∈ [0, 1]` (clamped).
    pub fn rgb(self, t: f64) -> [u8; 3] {
        match self {
            ColorMap::Viridis => lerp(&VIRIDIS, t),
            ColorMap::Diverging => lerp(&DIVERGING, t),
        }
    }

    pub fn color(self, t: f64) -> RGBColor {
        let [r, g, b] = self.rgb(t);
        RGBColor(r, g, b)
    }
}

/// Infeasible points: light grey with dark diagonal hatching, a pattern no
/// colour map produces. `(px, py)` are absolute pixel coordinates, so the
/// hatching is continuous across the picture.
pub fn infeasible_rgb(px: i64, py: i64) -> [u8; 3] {
    if (px + py).rem_euclid(8) < 2 {
        [0x70, 0x70, 0x70]
    } else {
        [0xd0, 0xd0, 0xd0]
    }
}

/// The colours of line series (matplotlib's tab10 order), shared by every
/// line plot: `taut plot`'s line panels, the minimum-time and the feedback
/// plots.
pub const SERIES: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// Dash patterns `(on, off)` px of line series, solid first.
pub const DASHES: [Option<(i32, i32)>; 4] = [None, Some((10, 5)), Some((3, 4)), Some((12, 4))];

/// Series `k`'s colour and dash: colours cycle through [`SERIES`] and
/// dashes through [`DASHES`] out of step (6 and 4 entries), so no two of
/// the first 12 series look the same.
pub fn series_look(k: usize) -> (RGBColor, Option<(i32, i32)>) {
    (SERIES[k % SERIES.len()], DASHES[k % DASHES.len()])
}
