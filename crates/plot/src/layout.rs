//! The layout of a map or line figure, computed before anything is drawn:
//! the title strip, the panels (caption, chart, plot area, colour bar), the
//! axis and colour-bar captions and the legend row, every text measured in
//! the drawn font and fitted ([`super::text::fit`]) so that it stays on the
//! canvas at every size `taut plot` accepts. [`super::figure`] draws from
//! this layout; [`FigureLayout::text_boxes`] lists what it holds, for tests.

use super::plan::FigurePlan;
use super::text::{box_vertical, boxes_centred, fit, line_height, measure, Fitted, TextBox};

/// A pixel rectangle, `x1`/`y1` exclusive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    pub fn new(x0: i32, y0: i32, x1: i32, y1: i32) -> Rect {
        Rect {
            x0,
            y0,
            x1: x1.max(x0),
            y1: y1.max(y0),
        }
    }
    pub fn w(&self) -> i32 {
        self.x1 - self.x0
    }
    pub fn h(&self) -> i32 {
        self.y1 - self.y0
    }
    pub fn cx(&self) -> i32 {
        (self.x0 + self.x1) / 2
    }
    pub fn cy(&self) -> i32 {
        (self.y0 + self.y1) / 2
    }
}

/// Chart margins and label areas (px) around a panel's plot area.
pub const MARGIN: i32 = 10;
pub const X_LABEL_AREA: i32 = 50;
pub const Y_LABEL_AREA: i32 = 64;
/// Sizes (px) of the texts: wanted and smallest.
pub const TITLE_SIZE: (u32, u32) = (22, 10);
pub const CAPTION_SIZE: (u32, u32) = (17, 9);
pub const DESC_SIZE: (u32, u32) = (16, 9);
pub const LEGEND_SIZE: (u32, u32) = (14, 8);

/// One panel's place in the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelLayout {
    /// The whole panel.
    pub rect: Rect,
    pub caption: Fitted,
    pub caption_boxes: Vec<TextBox>,
    /// The area given to the chart (below the caption, left of the colour bar).
    pub chart: Rect,
    /// The chart's margin on the right (px).
    pub margin_right: i32,
    /// The plot area inside `chart`, as plotters computes it.
    pub plot: Rect,
    pub x_desc: Fitted,
    pub x_desc_boxes: Vec<TextBox>,
    pub y_desc: Fitted,
    pub y_desc_boxes: Vec<TextBox>,
    /// A map's colour bar and its caption, reading upwards.
    pub cbar: Option<Rect>,
    pub cbar_caption: Fitted,
    pub cbar_caption_boxes: Vec<TextBox>,
    /// A line panel's legend box (plotters' series labels, upper middle of
    /// the plot area): its font size and box.
    pub series_legend_size: u32,
    pub series_legend_boxes: Vec<TextBox>,
}

/// One entry of the legend row: the sample's left edge and the text's box.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendItem {
    /// Index into the entries asked for.
    pub entry: usize,
    pub sample_x: i32,
    pub cy: i32,
    pub text: TextBox,
}

/// The legend under the panels (maps only).
#[derive(Clone, Debug, PartialEq)]
pub struct LegendLayout {
    pub rect: Rect,
    pub sample_w: i32,
    pub size: u32,
    pub items: Vec<LegendItem>,
    /// Entries that did not fit and were left out.
    pub dropped: usize,
}

/// Every place of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureLayout {
    pub area: Rect,
    pub title: Fitted,
    pub title_boxes: Vec<TextBox>,
    pub panels: Vec<PanelLayout>,
    pub legend: LegendLayout,
}

impl FigureLayout {
    /// Every text box of the layout.
    pub fn text_boxes(&self) -> Vec<TextBox> {
        let mut v = self.title_boxes.clone();
        for p in &self.panels {
            v.extend(p.caption_boxes.iter().cloned());
            v.extend(p.x_desc_boxes.iter().cloned());
            v.extend(p.y_desc_boxes.iter().cloned());
            v.extend(p.cbar_caption_boxes.iter().cloned());
            v.extend(p.series_legend_boxes.iter().cloned());
        }
        v.extend(self.legend.items.iter().map(|i| i.text.clone()));
        v
    }
}

/// Fits `text` into `max_w` × `max_h`: in up to 3 lines, else 2, else 1,
/// whichever first fits the height (see [`fit`]), else one line at the
/// size the height allows (nothing when even that is too tall).
pub fn fit_box(text: &str, max_w: i32, max_h: i32, size: (u32, u32), bold: bool) -> Fitted {
    let (max_w, max_h) = (max_w.max(0) as u32, max_h.max(0) as u32);
    for lines in (1..=3).rev() {
        let f = fit(text, max_w, size.0, size.1, lines, bold);
        if f.height() <= max_h {
            return f;
        }
    }
    // One line, at most as tall as the room allows.
    let s = (max_h * 5 / 6).min(size.1).max(1);
    let f = fit(text, max_w, s, s, 1, bold);
    if f.height() <= max_h {
        f
    } else {
        Fitted {
            lines: Vec::new(),
            size: s,
            bold,
        }
    }
}

/// The layout of plan `p` drawn into `area` whose legend lists `legend`
/// (the texts of its entries, longest wording first: each entry a list of
/// wordings, e.g. `["S∞ = 20 %", "20 %"]`).
pub fn figure_layout(p: &FigurePlan, area: Rect, legend: &[Vec<String>]) -> FigureLayout {
    let (w, h) = (area.w(), area.h());
    let is_map = p.kind.is_map();
    // Title: up to two lines, at most a fifth of the height.
    let title = fit_box(&p.title, w - 20, h / 5 - 6, TITLE_SIZE, true);
    let title_h = (title.height() as i32 + 12).min(h / 5).max(0);
    let title_boxes = boxes_centred(
        &title,
        area.cx(),
        area.y0 + (title_h - title.height() as i32) / 2,
    );
    let legend_h = if is_map { 44.min(h / 6) } else { 0 };
    let body = Rect::new(area.x0, area.y0 + title_h, area.x1, area.y1 - legend_h);
    let (rows, cols) = p.grid_shape();
    let mut panels = Vec::new();
    for (i, panel) in p.panels.iter().enumerate() {
        let (r, c) = ((i / cols) as i32, (i % cols) as i32);
        let (rows, cols) = (rows as i32, cols as i32);
        let rect = Rect::new(
            body.x0 + body.w() * c / cols,
            body.y0 + body.h() * r / rows,
            body.x0 + body.w() * (c + 1) / cols,
            body.y0 + body.h() * (r + 1) / rows,
        );
        let y_desc = if is_map {
            p.y.map(|_| p.y_label.clone()).unwrap_or_default()
        } else {
            p.value_label.clone().unwrap_or_else(|| p.quantity.label())
        };
        let cbar_caption = if is_map {
            p.cbar_label(i)
        } else {
            String::new()
        };
        let mut pl = panel_layout(
            rect,
            &panel.title,
            &p.x_label,
            &y_desc,
            is_map.then_some(cbar_caption.as_str()),
        );
        if !is_map {
            let mut names: Vec<String> = panel
                .series
                .iter()
                .map(|s| super::schema::Quantity::of(&s.field).symbol)
                .collect();
            if p.quantity.unit == "%" {
                names.push("100 % (saturated)".into());
            }
            names.push("infeasible".into());
            series_legend(&mut pl, &names);
        }
        panels.push(pl);
    }
    let legend_rect = Rect::new(area.x0, area.y1 - legend_h, area.x1, area.y1);
    let legend = legend_layout(legend_rect, legend);
    FigureLayout {
        area,
        title,
        title_boxes,
        panels,
        legend,
    }
}

/// A panel in `rect`: the caption on top, the chart, a colour bar on the
/// right when `cbar` (its caption) is given.
pub fn panel_layout(
    rect: Rect,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    cbar: Option<&str>,
) -> PanelLayout {
    let caption = fit_box(title, rect.w() - 12, rect.h() / 5, CAPTION_SIZE, false);
    let caption_h = if caption.lines.is_empty() {
        0
    } else {
        caption.height() as i32 + 6
    };
    let cbar_w = if cbar.is_some() {
        104.min(rect.w() / 4)
    } else {
        0
    };
    let margin_right = if cbar.is_some() { 6 } else { 18 };
    let chart = Rect::new(rect.x0, rect.y0 + caption_h, rect.x1 - cbar_w, rect.y1);
    // As plotters computes it: where the label areas and margins leave no
    // room, the plot area collapses onto its right (bottom) edge.
    let (px1, py1) = (chart.x1 - margin_right, chart.y1 - MARGIN - X_LABEL_AREA);
    let plot = Rect::new(
        (chart.x0 + MARGIN + Y_LABEL_AREA).min(px1),
        (chart.y0 + MARGIN).min(py1),
        px1,
        py1,
    );
    let caption_boxes = boxes_centred(&caption, rect.cx() - cbar_w / 2, rect.y0 + 3);
    let caption_boxes = keep_inside(caption_boxes, rect);
    // The axis captions: under the tick labels, and left of them reading upwards.
    let x_room = Rect::new(chart.x0 + MARGIN, plot.y1 + 22, chart.x1, chart.y1 - 2);
    let x_desc_f = fit_box(x_desc, x_room.w(), x_room.h(), DESC_SIZE, false);
    let x_desc_boxes = keep_inside(
        boxes_centred(&x_desc_f, plot.cx(), x_room.y0)
            .into_iter()
            .take(1)
            .collect(),
        x_room,
    );
    let y_desc_f = fit_box(y_desc, plot.h(), 22, DESC_SIZE, false);
    let y_desc_f = one_line(y_desc_f);
    let y_desc_boxes = box_vertical(&y_desc_f, chart.x0 + MARGIN + 10, plot.cy());
    let (cbar_rect, cbar_caption, cbar_caption_boxes) = match cbar {
        Some(text) => {
            let r = Rect::new(rect.x1 - cbar_w, chart.y0, rect.x1, rect.y1);
            let f = one_line(fit_box(text, plot.h(), 20, (15, 8), false));
            let b = box_vertical(&f, r.x1 - 12, plot.cy());
            (Some(r), f, b)
        }
        None => (None, fit_box("", 0, 0, (15, 8), false), Vec::new()),
    };
    PanelLayout {
        rect,
        caption,
        caption_boxes,
        chart,
        margin_right,
        plot,
        x_desc: x_desc_f,
        x_desc_boxes,
        y_desc: y_desc_f,
        y_desc_boxes,
        cbar: cbar_rect,
        cbar_caption,
        cbar_caption_boxes,
        series_legend_size: LEGEND_SIZE.0,
        series_legend_boxes: Vec::new(),
    }
}

/// The series legend of a line panel as plotters draws it (lines of 1.25
/// × the size, a 30 px sample column, 10 px margins, 5 px from the top of
/// the plot area, centred): the largest size whose box fits the plot area.
fn series_legend(pl: &mut PanelLayout, names: &[String]) {
    let plot = pl.plot;
    for size in (LEGEND_SIZE.1..=LEGEND_SIZE.0).rev() {
        let tw = names
            .iter()
            .map(|n| measure(n, size, false).0)
            .max()
            .unwrap_or(0) as i32;
        let w = tw + 30 + 20;
        let h = (names.len() as f64 * size as f64 * 1.25).ceil() as i32 + 20;
        let x0 = plot.x0 + (plot.w() - w) / 2;
        if w <= plot.w() - 4 && h <= plot.h() - 8 || size == LEGEND_SIZE.1 {
            pl.series_legend_size = size;
            pl.series_legend_boxes = vec![TextBox {
                text: names.join(" / "),
                x0,
                y0: plot.y0 + 5,
                x1: x0 + w,
                y1: plot.y0 + 5 + h,
                size,
                vertical: false,
            }];
            if w > plot.w() || h > plot.h() {
                // no room at all: no legend
                pl.series_legend_boxes.clear();
                pl.series_legend_size = 0;
            }
            return;
        }
    }
}

/// At most one line (a vertical caption is drawn on one line).
fn one_line(mut f: Fitted) -> Fitted {
    if f.lines.len() > 1 {
        let all = f.lines.join(" ");
        let w: u32 = f
            .lines
            .iter()
            .map(|l| measure(l, f.size, f.bold).0)
            .max()
            .unwrap_or(0);
        f = fit(&all, w, f.size, f.size, 1, f.bold);
    }
    f
}

/// The boxes that lie inside `r` (a text with no room is left out).
fn keep_inside(b: Vec<TextBox>, r: Rect) -> Vec<TextBox> {
    b.into_iter()
        .filter(|t| t.x0 >= r.x0 && t.x1 <= r.x1 && t.y0 >= r.y0 && t.y1 <= r.y1)
        .collect()
}

/// The legend row(s) in `rect`: the longest wordings at the largest size
/// that fit, flowing into a second row if need be; what still does not fit
/// is left out (counted in `dropped`).
pub fn legend_layout(rect: Rect, entries: &[Vec<String>]) -> LegendLayout {
    let empty = LegendLayout {
        rect,
        sample_w: 0,
        size: LEGEND_SIZE.0,
        items: Vec::new(),
        dropped: entries.len(),
    };
    if entries.is_empty() || rect.h() < 8 || rect.w() < 20 {
        return empty;
    }
    let words = entries.iter().map(|e| e.len()).max().unwrap_or(1);
    let mut best: Option<LegendLayout> = None;
    for wording in 0..words {
        for (size, gap, sample_w) in [
            (14, 28, 36),
            (12, 16, 30),
            (11, 10, 26),
            (9, 8, 22),
            (8, 6, 18),
        ] {
            let texts: Vec<&str> = entries
                .iter()
                .map(|e| {
                    e.get(wording)
                        .or(e.last())
                        .map(String::as_str)
                        .unwrap_or("")
                })
                .collect();
            let l = flow(rect, &texts, size, gap, sample_w);
            if l.dropped == 0 {
                return l;
            }
            if best.as_ref().is_none_or(|b| l.dropped < b.dropped) {
                best = Some(l);
            }
        }
    }
    best.unwrap_or(empty)
}

/// Entries left to right in rows of `rect`, each row centred.
fn flow(rect: Rect, texts: &[&str], size: u32, gap: i32, sample_w: i32) -> LegendLayout {
    let lh = line_height(size) as i32 + 4;
    let max_rows = (rect.h() / lh).max(0) as usize;
    let room = rect.w() - 10;
    let widths: Vec<i32> = texts
        .iter()
        .map(|t| measure(t, size, false).0 as i32)
        .collect();
    let item_w = |k: usize| sample_w + 8 + widths[k];
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut cur: Vec<usize> = Vec::new();
    let mut cur_w = 0;
    let mut dropped = 0;
    for k in 0..texts.len() {
        if item_w(k) > room {
            dropped += 1;
            continue;
        }
        let add = if cur.is_empty() {
            item_w(k)
        } else {
            gap + item_w(k)
        };
        if cur_w + add > room {
            rows.push(std::mem::take(&mut cur));
            cur_w = item_w(k);
        } else {
            cur_w += add;
        }
        cur.push(k);
    }
    if !cur.is_empty() {
        rows.push(cur);
    }
    if rows.len() > max_rows {
        dropped += rows[max_rows..].iter().map(|r| r.len()).sum::<usize>();
        rows.truncate(max_rows);
    }
    let top = rect.y0 + (rect.h() - rows.len() as i32 * lh) / 2;
    let mut items = Vec::new();
    for (ri, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|&k| item_w(k)).sum::<i32>() + gap * (row.len() as i32 - 1);
        let mut x = rect.x0 + (rect.w() - total) / 2;
        let cy = top + ri as i32 * lh + lh / 2;
        for &k in row {
            let tx = x + sample_w + 8;
            let th = line_height(size) as i32;
            items.push(LegendItem {
                entry: k,
                sample_x: x,
                cy,
                text: TextBox {
                    text: texts[k].to_string(),
                    x0: tx,
                    y0: cy - th / 2,
                    x1: tx + widths[k],
                    y1: cy - th / 2 + th,
                    size,
                    vertical: false,
                },
            });
            x += item_w(k) + gap;
        }
    }
    LegendLayout {
        rect,
        sample_w,
        size,
        items,
        dropped,
    }
}
