//! Text that fits: measuring a string in the figures' font (the same
//! ab_glyph font plotters draws with, so what is measured is what is drawn),
//! fitting it into a width (shrinking, then wrapping at spaces, then
//! shortening with an ellipsis), and the boxes a figure's layout puts its
//! texts in ([`TextBox`]), which tests check against the canvas.

use super::font::{ensure_fonts, FONT};
use plotters::style::{FontDesc, FontStyle, IntoFont};

/// A text of a figure's layout: where it is drawn (pixels, the canvas's
/// origin at the top left, `x1`/`y1` exclusive) and at which size.
#[derive(Clone, Debug, PartialEq)]
pub struct TextBox {
    /// What the box holds (for messages; one line per box).
    pub text: String,
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
    /// Font size (px).
    pub size: u32,
    /// Drawn reading upwards (the box is already turned).
    pub vertical: bool,
}

impl TextBox {
    /// Whether the box lies inside `0..w × 0..h`.
    pub fn inside(&self, w: u32, h: u32) -> bool {
        self.x0 >= 0 && self.y0 >= 0 && self.x1 <= w as i32 && self.y1 <= h as i32
    }

    /// Whether two boxes share a pixel.
    pub fn overlaps(&self, o: &TextBox) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// The font of a text at `size` px.
pub fn font(size: u32, bold: bool) -> FontDesc<'static> {
    ensure_fonts();
    let f = (FONT, size).into_font();
    if bold {
        f.style(FontStyle::Bold)
    } else {
        f
    }
}

/// Width of `text` at `size` px (as drawn), and the height of a line of
/// that size (the size itself or the glyphs' extent, whichever is larger).
pub fn measure(text: &str, size: u32, bold: bool) -> (u32, u32) {
    if text.is_empty() {
        return (0, size);
    }
    let (w, h) = font(size, bold)
        .box_size(text)
        .unwrap_or(((text.chars().count() as u32) * size * 6 / 10, size));
    (w, h.max(size))
}

/// A text fitted into a width: its lines (none when nothing fits) and size.
#[derive(Clone, Debug, PartialEq)]
pub struct Fitted {
    pub lines: Vec<String>,
    pub size: u32,
    pub bold: bool,
}

impl Fitted {
    /// Height of the lines (px), line spacing 1.2.
    pub fn height(&self) -> u32 {
        line_height(self.size) * self.lines.len() as u32
    }

    /// Width of the widest line (px).
    pub fn width(&self) -> u32 {
        self.lines
            .iter()
            .map(|l| measure(l, self.size, self.bold).0)
            .max()
            .unwrap_or(0)
    }
}

/// The distance of two lines of `size` px.
pub fn line_height(size: u32) -> u32 {
    (size * 6).div_ceil(5)
}

/// Fits `text` into `max_w` px: at `size` if it fits, else at the largest
/// size down to `min` that does, else wrapped at spaces into at most
/// `max_lines` lines at `min`, the last one shortened with "…" if need be.
pub fn fit(text: &str, max_w: u32, size: u32, min: u32, max_lines: usize, bold: bool) -> Fitted {
    let min = min.min(size).max(1);
    let done = |lines: Vec<String>, size| Fitted { lines, size, bold };
    if text.is_empty() || max_lines == 0 {
        return done(Vec::new(), size);
    }
    // One line down to three quarters of the size, then two or more lines
    // (no smaller than that) before one line at a smaller size.
    let soft = (size * 3 / 4).max(min);
    for s in (min..=size).rev() {
        if measure(text, s, bold).0 <= max_w {
            return done(vec![text.to_string()], s);
        }
        if s <= soft && max_lines > 1 {
            let lines = wrap(text, max_w, s, bold);
            if lines.len() <= max_lines && lines.iter().all(|l| measure(l, s, bold).0 <= max_w) {
                return done(lines, s);
            }
        }
    }
    // Wrap greedily at spaces, at the smallest size.
    let fits = |t: &str| measure(t, min, bold).0 <= max_w;
    let mut lines = wrap(text, max_w, min, bold);
    if lines.len() > max_lines {
        let rest = lines[max_lines - 1..].join(" ");
        lines.truncate(max_lines - 1);
        lines.push(rest);
    }
    // Shorten what is still too wide.
    for l in &mut lines {
        if !fits(l) {
            *l = ellipsize(l, |t| fits(t));
        }
    }
    lines.retain(|l| !l.is_empty());
    done(lines, min)
}

/// `text` broken greedily at spaces into lines of at most `max_w` px at
/// `size` (a word wider than that makes a line of its own).
fn wrap(text: &str, max_w: u32, size: u32, bold: bool) -> Vec<String> {
    let fits = |t: &str| measure(t, size, bold).0 <= max_w;
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        let cand = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if fits(&cand) || cur.is_empty() {
            cur = cand;
        } else {
            lines.push(std::mem::take(&mut cur));
            cur = word.to_string();
        }
    }
    lines.push(cur);
    lines
}

/// The longest prefix of `text` followed by "…" that `fits` (empty if none).
fn ellipsize(text: &str, fits: impl Fn(&str) -> bool) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut lo = 0;
    let mut hi = chars.len();
    // largest n with fits(prefix(n) + "…"), by bisection (monotone in n)
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        let t: String = chars[..mid].iter().collect::<String>() + "…";
        if fits(&t) {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    if lo == 0 {
        return if fits("…") {
            "…".into()
        } else {
            String::new()
        };
    }
    chars[..lo]
        .iter()
        .collect::<String>()
        .trim_end()
        .to_string()
        + "…"
}

/// The boxes of `f`'s lines, centred on `cx`, from `top` down.
pub fn boxes_centred(f: &Fitted, cx: i32, top: i32) -> Vec<TextBox> {
    let lh = line_height(f.size) as i32;
    f.lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let w = measure(l, f.size, f.bold).0 as i32;
            let y0 = top + i as i32 * lh;
            TextBox {
                text: l.clone(),
                x0: cx - w / 2,
                y0,
                x1: cx - w / 2 + w,
                y1: y0 + lh,
                size: f.size,
                vertical: false,
            }
        })
        .collect()
}

/// The box of a one-line text reading upwards, centred on `(cx, cy)`.
pub fn box_vertical(f: &Fitted, cx: i32, cy: i32) -> Vec<TextBox> {
    let lh = line_height(f.size) as i32;
    f.lines
        .iter()
        .take(1)
        .map(|l| {
            let w = measure(l, f.size, f.bold).0 as i32;
            TextBox {
                text: l.clone(),
                x0: cx - lh / 2,
                y0: cy - w / 2,
                x1: cx - lh / 2 + lh,
                y1: cy - w / 2 + w,
                size: f.size,
                vertical: true,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_text_is_no_wider_than_asked() {
        let t = "log₂ advantage of single-link-tensegrity over single-link-pulley (alpha ratio); crossover curve at 0";
        for w in [40, 120, 300, 900] {
            let f = fit(t, w, 22, 11, 2, true);
            assert!(f.lines.len() <= 2);
            for l in &f.lines {
                assert!(measure(l, f.size, true).0 <= w, "{l} at {w}");
            }
        }
        let f = fit("short", 900, 22, 11, 2, true);
        assert_eq!((f.lines.len(), f.size), (1, 22));
        // too wide for one line at 3/4 of the size: two whole lines
        let f = fit(t, 500, 22, 11, 2, true);
        assert!(f.lines.len() == 2 && !f.lines.iter().any(|l| l.contains('…')));
        assert!(f.size >= 16, "{f:?}");
    }
}
