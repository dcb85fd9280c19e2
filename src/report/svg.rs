//! A small deterministic SVG writer: line charts with CI bands and the Q-value grid.
//!
//! Output depends only on the input: coordinates are printed with two decimals, text is
//! XML-escaped, fonts are generic CSS families (no system font is measured: text widths
//! are estimated from character counts), and the palette is fixed (Okabe & Ito's
//! colour-blind-friendly colours, then dashed variants).

use std::fmt::Write;

/// Okabe-Ito palette (black moved last, yellow late: it is faint on white).
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#000000", "#F0E442",
];

/// Colour and dash pattern of the `i`-th series.
pub fn style(i: usize) -> (&'static str, Option<&'static str>) {
    let dashes = [None, Some("6 3"), Some("2 2"), Some("8 3 2 3")];
    (
        PALETTE[i % PALETTE.len()],
        dashes[(i / PALETTE.len()) % dashes.len()],
    )
}

/// Fixed-precision coordinate (two decimals, no negative zero).
pub fn num(x: f64) -> String {
    let s = format!("{x:.2}");
    if s == "-0.00" { "0.00".to_string() } else { s }
}

/// `x,y x,y ...` of an SVG `points` attribute.
fn points(pts: &[(f64, f64)]) -> String {
    let p: Vec<String> = pts
        .iter()
        .map(|&(x, y)| format!("{},{}", num(x), num(y)))
        .collect();
    p.join(" ")
}

/// XML-escape text.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// Advance width, in em, of `c` in DejaVu Sans (the first and widest of the figures'
/// fonts; Helvetica and Arial are narrower), rounded up; other characters count as wide.
fn char_em(c: char) -> f64 {
    match c {
        ' ' | ',' | '.' => 0.32,
        '\'' | 'i' | 'j' | 'l' | '|' => 0.28,
        'I' | 'J' => 0.30,
        ':' | ';' | '/' | '\\' => 0.34,
        'f' => 0.36,
        '-' => 0.37,
        '(' | ')' | '[' | ']' | 't' => 0.40,
        '!' | 'r' => 0.42,
        '"' => 0.46,
        '*' | '_' | '`' => 0.50,
        's' => 0.53,
        'z' | '?' => 0.54,
        'c' | 'L' => 0.56,
        'F' | 'k' => 0.58,
        'v' | 'x' | 'y' => 0.60,
        'P' | 'T' | 'Y' => 0.62,
        'a' | 'e' | 'o' | 'E' => 0.62,
        '0'..='9' | 'b' | 'd' | 'g' | 'h' | 'n' | 'p' | 'q' | 'u' | '$' | '{' | '}' => 0.64,
        'S' => 0.64,
        'K' => 0.66,
        'A' | 'B' | 'R' | 'V' | 'X' | 'Z' => 0.70,
        'C' | 'U' | 'H' | 'N' => 0.76,
        'D' | 'G' | 'O' | 'Q' | '&' => 0.79,
        'w' => 0.82,
        '#' | '+' | '<' | '=' | '>' | '^' | '~' => 0.84,
        'M' => 0.87,
        'm' | '%' => 0.98,
        'W' | '@' => 1.0,
        _ => 0.9,
    }
}

/// Estimated text width in pixels for the figures' sans-serif font of `size` px (no font
/// is measured: per-character widths of DejaVu Sans, the widest of the listed fonts).
pub fn text_width(s: &str, size: f64) -> f64 {
    s.chars().map(char_em).sum::<f64>() * size
}

/// [`text_width`] for bold text (DejaVu Sans Bold is about 12% wider).
pub fn bold_text_width(s: &str, size: f64) -> f64 {
    text_width(s, size) * 1.12
}

/// An SVG document under construction.
pub struct Svg {
    w: f64,
    h: f64,
    body: String,
}

impl Svg {
    pub fn new(w: f64, h: f64) -> Self {
        Svg {
            w,
            h,
            body: String::new(),
        }
    }

    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, attrs: &str) {
        let _ = writeln!(
            self.body,
            r#"<rect x="{}" y="{}" width="{}" height="{}" {attrs}/>"#,
            num(x),
            num(y),
            num(w.max(0.0)),
            num(h.max(0.0))
        );
    }

    pub fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, attrs: &str) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {attrs}/>"#,
            num(x1),
            num(y1),
            num(x2),
            num(y2)
        );
    }

    pub fn polyline(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.is_empty() {
            return;
        }
        let p = points(pts);
        let _ = writeln!(self.body, r#"<polyline fill="none" points="{p}" {attrs}/>"#);
    }

    pub fn polygon(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.is_empty() {
            return;
        }
        let p = points(pts);
        let _ = writeln!(self.body, r#"<polygon points="{p}" {attrs}/>"#);
    }

    /// Text at `(x, y)`; `anchor` is `start`, `middle` or `end`.
    pub fn text(&mut self, x: f64, y: f64, size: f64, anchor: &str, s: &str, attrs: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}" font-size="{}" text-anchor="{anchor}" {attrs}>{}</text>"#,
            num(x),
            num(y),
            num(size),
            esc(s)
        );
    }

    pub fn raw(&mut self, s: &str) {
        self.body.push_str(s);
    }

    /// The finished document, with a title for accessibility.
    pub fn finish(self, title: &str) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n<title>{t}</title>\n<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{b}</svg>\n",
            w = num(self.w),
            h = num(self.h),
            t = esc(title),
            b = self.body
        )
    }
}

/// Evenly spaced "nice" ticks (steps of 1, 2 or 5 times a power of ten) covering `[lo, hi]`.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

/// Tick label: integers (with a `k` suffix for thousands), else enough decimals for the step.
pub fn tick_label(v: f64, step: f64) -> String {
    if step >= 1000.0 && (v / 1000.0).fract() == 0.0 && v != 0.0 {
        return format!("{}k", (v / 1000.0) as i64);
    }
    let dec = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    let s = format!("{v:.dec$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

/// One curve of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry (index into the chart's legend).
    pub key: usize,
    pub points: Vec<(f64, f64)>,
    /// `(x, low, high)` of the confidence band.
    pub band: Vec<(f64, f64, f64)>,
}

/// One panel: series plus labelled horizontal reference lines.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub title: String,
    pub series: Vec<Series>,
    /// Dashed horizontal lines `(y, label)`.
    pub hlines: Vec<(f64, String)>,
}

/// A chart of one or more panels sharing a legend.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Legend labels; series refer to them by index (and take their colour).
    pub legend: Vec<String>,
    pub panels: Vec<Panel>,
    /// Note under the legend (e.g. the smoothing).
    pub note: String,
}

const PANEL_W: f64 = 460.0;
const PANEL_H: f64 = 300.0;
const ML: f64 = 62.0;
const MR: f64 = 16.0;
const MT: f64 = 30.0;
const MB: f64 = 46.0;
/// The narrowest chart (one panel is 538 px wide).
const MIN_CHART_W: f64 = 600.0;

/// Render a line chart: panels in a grid (up to 3 per row; 4 panels as 2 x 2),
/// shared y-label and legend below.
pub fn line_chart(c: &Chart) -> String {
    let n = c.panels.len().max(1);
    let cols = match n {
        1..=3 => n,
        4 => 2,
        _ => 3,
    };
    let rows = n.div_ceil(cols);
    let title_h = 34.0;
    let cell_w = PANEL_W + ML + MR;
    let cell_h = PANEL_H + MT + MB;
    // Legend layout: entries in rows fitting the width.
    let entry_w: Vec<f64> = c
        .legend
        .iter()
        .map(|l| 36.0 + text_width(l, 12.0) + 18.0)
        .collect();
    // Wide enough for the panels, the title, the note and the widest legend entry.
    let width = (cols as f64 * cell_w + 20.0)
        .max(MIN_CHART_W)
        .max(text_width(&c.note, 11.0) + 40.0)
        .max(bold_text_width(&c.title, 16.0) + 40.0)
        .max(entry_w.iter().cloned().fold(0.0, f64::max) + 40.0)
        .ceil();
    let left = (width - cols as f64 * cell_w) / 2.0;
    let mut legend_rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0.0;
    for (i, w) in entry_w.iter().enumerate() {
        if used + w > width - 40.0 && !legend_rows.last().unwrap().is_empty() {
            legend_rows.push(Vec::new());
            used = 0.0;
        }
        legend_rows.last_mut().unwrap().push(i);
        used += w;
    }
    let legend_h = 22.0 * legend_rows.len() as f64 + 10.0;
    let note_h = if c.note.is_empty() { 0.0 } else { 20.0 };
    let height = title_h + rows as f64 * cell_h + legend_h + note_h + 10.0;
    let mut s = Svg::new(width, height);
    s.text(
        width / 2.0,
        22.0,
        16.0,
        "middle",
        &c.title,
        r#"font-weight="bold""#,
    );

    for (pi, p) in c.panels.iter().enumerate() {
        let ox = left + (pi % cols) as f64 * cell_w + ML;
        let oy = title_h + (pi / cols) as f64 * cell_h + MT;
        panel(&mut s, c, p, ox, oy);
    }

    // Legend.
    let mut ly = title_h + rows as f64 * cell_h + 14.0;
    for row in &legend_rows {
        let row_w: f64 = row.iter().map(|&i| entry_w[i]).sum();
        let mut lx = (width - row_w) / 2.0;
        for &i in row {
            let (col, dash) = style(i);
            let dash = dash
                .map(|d| format!(r#" stroke-dasharray="{d}""#))
                .unwrap_or_default();
            s.rect(
                lx,
                ly - 9.0,
                28.0,
                12.0,
                &format!(r#"fill="{col}" fill-opacity="0.2""#),
            );
            s.line(
                lx,
                ly - 3.0,
                lx + 28.0,
                ly - 3.0,
                &format!(r#"stroke="{col}" stroke-width="2.5"{dash}"#),
            );
            s.text(lx + 34.0, ly + 1.0, 12.0, "start", &c.legend[i], "");
            lx += entry_w[i];
        }
        ly += 22.0;
    }
    if !c.note.is_empty() {
        s.text(
            width / 2.0,
            ly + 4.0,
            11.0,
            "middle",
            &c.note,
            r##"fill="#444444""##,
        );
    }
    s.finish(&c.title)
}

fn panel(s: &mut Svg, c: &Chart, p: &Panel, ox: f64, oy: f64) {
    // Data ranges.
    let mut xmin = f64::INFINITY;
    let mut xmax = f64::NEG_INFINITY;
    let mut ymin = f64::INFINITY;
    let mut ymax = f64::NEG_INFINITY;
    for se in &p.series {
        for &(x, y) in &se.points {
            xmin = xmin.min(x);
            xmax = xmax.max(x);
            ymin = ymin.min(y);
            ymax = ymax.max(y);
        }
    }
    for (y, _) in &p.hlines {
        ymin = ymin.min(*y);
        ymax = ymax.max(*y);
    }
    // Bands may widen the range by at most half the span of the lines (very wide bands,
    // e.g. with two repetitions, are clipped to the plot area instead).
    let span = (ymax - ymin).max(1e-9);
    let (mut bmin, mut bmax) = (ymin, ymax);
    for se in &p.series {
        for &(_, lo, hi) in &se.band {
            bmin = bmin.min(lo);
            bmax = bmax.max(hi);
        }
    }
    let mut ymin = bmin.max(ymin - 0.5 * span);
    let mut ymax = bmax.min(ymax + 0.5 * span);
    if !xmin.is_finite() {
        (xmin, xmax, ymin, ymax) = (0.0, 1.0, 0.0, 1.0);
    }
    if xmax <= xmin {
        xmax = xmin + 1.0;
    }
    if ymax <= ymin {
        ymin -= 0.5;
        ymax += 0.5;
    }
    let pad = (ymax - ymin) * 0.05;
    let (ymin, ymax) = (ymin - pad, ymax + pad);
    // Axes of counts start at 0; an axis with negative values starts at its minimum.
    let xmin = if (0.0..=1.0).contains(&xmin) {
        0.0
    } else {
        xmin
    };
    let sx = |x: f64| ox + (x - xmin) / (xmax - xmin) * PANEL_W;
    let sy = |y: f64| oy + PANEL_H - (y - ymin) / (ymax - ymin) * PANEL_H;

    s.rect(
        ox,
        oy,
        PANEL_W,
        PANEL_H,
        r##"fill="#fbfbfb" stroke="#888888""##,
    );
    s.text(
        ox + PANEL_W / 2.0,
        oy - 10.0,
        13.0,
        "middle",
        &p.title,
        r#"font-weight="bold""#,
    );

    // Ticks and grid.
    let xt = nice_ticks(xmin, xmax, 5);
    let xstep = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
    for &t in &xt {
        let x = sx(t);
        s.line(x, oy, x, oy + PANEL_H, r##"stroke="#e4e4e4""##);
        s.line(
            x,
            oy + PANEL_H,
            x,
            oy + PANEL_H + 5.0,
            r##"stroke="#555555""##,
        );
        s.text(
            x,
            oy + PANEL_H + 18.0,
            11.0,
            "middle",
            &tick_label(t, xstep),
            "",
        );
    }
    let yt = nice_ticks(ymin, ymax, 6);
    let ystep = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    for &t in &yt {
        let y = sy(t);
        s.line(ox, y, ox + PANEL_W, y, r##"stroke="#e4e4e4""##);
        s.line(ox - 5.0, y, ox, y, r##"stroke="#555555""##);
        s.text(ox - 8.0, y + 4.0, 11.0, "end", &tick_label(t, ystep), "");
    }
    s.text(
        ox + PANEL_W / 2.0,
        oy + PANEL_H + 36.0,
        12.0,
        "middle",
        &c.x_label,
        "",
    );
    let (yx, yy) = (ox - 46.0, oy + PANEL_H / 2.0);
    s.text(
        yx,
        yy,
        12.0,
        "middle",
        &c.y_label,
        &format!(r#"transform="rotate(-90 {} {})""#, num(yx), num(yy)),
    );

    // Bands (lighter when many overlap), then lines, then reference lines on top.
    let band_opacity = (0.6 / p.series.len().max(1) as f64).clamp(0.08, 0.18);
    for se in &p.series {
        if se.band.len() < 2 {
            continue;
        }
        let (col, _) = style(se.key);
        let clip = |y: f64| sy(y.clamp(ymin, ymax));
        let mut pts: Vec<(f64, f64)> = se
            .band
            .iter()
            .map(|&(x, _, hi)| (sx(x), clip(hi)))
            .collect();
        pts.extend(se.band.iter().rev().map(|&(x, lo, _)| (sx(x), clip(lo))));
        s.polygon(
            &pts,
            &format!(r#"fill="{col}" fill-opacity="{band_opacity:.2}" stroke="none""#),
        );
    }
    for se in &p.series {
        let (col, dash) = style(se.key);
        let dash = dash
            .map(|d| format!(r#" stroke-dasharray="{d}""#))
            .unwrap_or_default();
        let pts: Vec<(f64, f64)> = se.points.iter().map(|&(x, y)| (sx(x), sy(y))).collect();
        s.polyline(
            &pts,
            &format!(r#"stroke="{col}" stroke-width="1.8" stroke-linejoin="round"{dash}"#),
        );
    }
    for (y, label) in &p.hlines {
        let yy = sy(*y);
        s.line(
            ox,
            yy,
            ox + PANEL_W,
            yy,
            r##"stroke="#333333" stroke-width="1.5" stroke-dasharray="7 4""##,
        );
        s.text(
            ox + PANEL_W - 4.0,
            yy - 5.0,
            11.0,
            "end",
            label,
            r##"fill="#333333""##,
        );
    }
}

/// Input of the Q-value grid figure.
#[derive(Clone, Debug)]
pub struct QGrid<'a> {
    pub title: String,
    pub layout: &'a crate::analysis::GridLayout,
    pub n_actions: usize,
    /// `q[s * n_actions + a]`.
    pub q: &'a [f64],
}

/// The greedy actions of state `s` (all within 1e-9 of the maximum).
pub fn greedy_actions(q: &[f64], n_actions: usize, s: usize) -> Vec<usize> {
    let row = &q[s * n_actions..(s + 1) * n_actions];
    let m = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (0..n_actions)
        .filter(|&a| row[a] >= m - 1e-9 * m.abs().max(1.0))
        .collect()
}

/// The Q-value grid: each cell shows its Q-values at the sides the actions point to,
/// arrows for the greedy action(s), start and goal marked, wind per column shaded.
pub fn q_grid(g: &QGrid) -> String {
    let l = g.layout;
    let cell = 84.0;
    let gw = l.width as f64 * cell;
    let gh = l.height as f64 * cell;
    let has_wind = l.wind.iter().any(|&w| w != 0);
    let legend = q_grid_legend(g);
    let width = (gw + 50.0)
        .max(bold_text_width(&g.title, 15.0) + 40.0)
        .max(text_width(&legend, 10.0) + 30.0)
        .ceil();
    let (ml, mt) = (((width - gw) / 2.0).max(30.0), 44.0);
    // Below the grid: the column indices, the wind strengths, then the legend.
    let height = mt + gh + if has_wind { 56.0 } else { 42.0 };
    let mut s = Svg::new(width, height);
    s.text(
        width / 2.0,
        24.0,
        15.0,
        "middle",
        &g.title,
        r#"font-weight="bold""#,
    );
    let cx = |x: usize| ml + x as f64 * cell;
    let cy = |y: usize| mt + (l.height - 1 - y) as f64 * cell;
    // Wind shading per column.
    let max_w = l
        .wind
        .iter()
        .map(|w| w.unsigned_abs())
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    for x in 0..l.width {
        let w = l.wind.get(x).copied().unwrap_or(0);
        let op = 0.28 * w.unsigned_abs() as f64 / max_w;
        s.rect(
            cx(x),
            mt,
            cell,
            gh,
            &format!(r##"fill="#56B4E9" fill-opacity="{:.3}""##, op),
        );
    }
    for &(x, y) in &l.walls {
        s.rect(cx(x), cy(y), cell, cell, r##"fill="#555555""##);
    }
    for &(x, y) in &l.cliffs {
        s.rect(
            cx(x),
            cy(y),
            cell,
            cell,
            r##"fill="#D55E00" fill-opacity="0.35""##,
        );
    }
    for &((x, y), _) in &l.goals {
        s.rect(
            cx(x),
            cy(y),
            cell,
            cell,
            r##"fill="#009E73" fill-opacity="0.35""##,
        );
    }
    // Grid lines.
    for x in 0..=l.width {
        s.line(
            cx(0) + x as f64 * cell,
            mt,
            cx(0) + x as f64 * cell,
            mt + gh,
            r##"stroke="#999999""##,
        );
    }
    for y in 0..=l.height {
        s.line(
            ml,
            mt + y as f64 * cell,
            ml + gw,
            mt + y as f64 * cell,
            r##"stroke="#999999""##,
        );
    }
    let goal_at = |p: (usize, usize)| l.goals.iter().find(|(g, _)| *g == p).map(|g| g.1);
    for (st, &(x, y)) in l.cells.iter().enumerate() {
        let (x0, y0) = (cx(x), cy(y));
        let (mx, my) = (x0 + cell / 2.0, y0 + cell / 2.0);
        if let Some(r) = goal_at((x, y)) {
            s.text(mx, my - 2.0, 16.0, "middle", "G", r#"font-weight="bold""#);
            s.text(mx, my + 16.0, 11.0, "middle", &format!("{r:+}"), "");
            continue;
        }
        if !shows_values(g, st) {
            continue;
        }
        if (x, y) == l.start {
            s.rect(
                x0 + 2.0,
                y0 + 2.0,
                cell - 4.0,
                cell - 4.0,
                r##"fill="none" stroke="#E69F00" stroke-width="3""##,
            );
            s.text(
                x0 + 5.0,
                my - 10.0,
                11.0,
                "start",
                "S",
                r#"font-weight="bold""#,
            );
        }
        let greedy = greedy_actions(g.q, g.n_actions, st);
        let font = if g.n_actions > 4 { 8.0 } else { 9.0 };
        for a in 0..g.n_actions {
            let (dx, dy) = l.actions.get(a).copied().unwrap_or((0, 0));
            let norm = ((dx * dx + dy * dy) as f64).sqrt().max(1.0);
            let (ux, uy) = (dx as f64 / norm, -(dy as f64) / norm);
            // The value sits in the slot of a 3 x 3 layout the action points to: left and
            // right columns anchored at the cell's edges (never spilling into the
            // neighbour), top, middle and bottom rows; "stay" just below the centre.
            let (tx, anchor) = match dx.signum() {
                1 => (x0 + cell - 3.0, "end"),
                -1 => (x0 + 3.0, "start"),
                _ => (mx, "middle"),
            };
            let ty = match dy.signum() {
                1 => y0 + 16.0,
                -1 => y0 + cell - 8.0,
                _ if dx == 0 => my + 18.0,
                _ => my + 3.5,
            };
            let v = g.q[st * g.n_actions + a];
            let is_g = greedy.contains(&a);
            s.text(
                tx,
                ty,
                font,
                anchor,
                &format!("{v:.1}"),
                if is_g {
                    r##"font-weight="bold" fill="#000000""##
                } else {
                    r##"fill="#555555""##
                },
            );
            if is_g && (dx, dy) != (0, 0) {
                let (ex, ey) = (mx + ux * cell * 0.14, my + uy * cell * 0.14);
                s.line(mx, my, ex, ey, r##"stroke="#D55E00" stroke-width="2""##);
                // Arrow head.
                let (px, py) = (-uy, ux);
                let hb = (ex - ux * 6.0, ey - uy * 6.0);
                s.polygon(
                    &[
                        (ex, ey),
                        (hb.0 + px * 3.5, hb.1 + py * 3.5),
                        (hb.0 - px * 3.5, hb.1 - py * 3.5),
                    ],
                    r##"fill="#D55E00""##,
                );
            }
        }
        if g.n_actions > 1 && greedy.len() == g.n_actions {
            s.rect(mx - 2.0, my - 2.0, 4.0, 4.0, r##"fill="#D55E00""##);
        }
    }
    // Column and row indices, wind strengths.
    for x in 0..l.width {
        s.text(
            cx(x) + cell / 2.0,
            mt + gh + 14.0,
            10.0,
            "middle",
            &format!("x={x}"),
            r##"fill="#555555""##,
        );
        if has_wind {
            let w = l.wind.get(x).copied().unwrap_or(0);
            s.text(
                cx(x) + cell / 2.0,
                mt + gh + 30.0,
                11.0,
                "middle",
                &format!("wind {w}"),
                "",
            );
        }
    }
    for y in 0..l.height {
        s.text(
            ml - 6.0,
            cy(y) + cell / 2.0 + 4.0,
            10.0,
            "end",
            &format!("{y}"),
            r##"fill="#555555""##,
        );
    }
    s.text(
        width / 2.0,
        height - 8.0,
        10.0,
        "middle",
        &legend,
        r##"fill="#444444""##,
    );
    s.finish(&g.title)
}

/// Whether state `st` is drawn with Q-values (not a goal, not a wall, values present).
fn shows_values(g: &QGrid, st: usize) -> bool {
    let l = g.layout;
    let p = l.cells[st];
    !l.goals.iter().any(|(q, _)| *q == p)
        && !l.walls.contains(&p)
        && (st + 1) * g.n_actions <= g.q.len()
}

/// The Q-grid's legend: only what the figure shows (ties, walls, cliffs, wind).
fn q_grid_legend(g: &QGrid) -> String {
    let l = g.layout;
    let mut parts = vec!["bold: greedy value", "arrows: greedy action(s)"];
    let tie = (0..l.cells.len())
        .filter(|&st| shows_values(g, st))
        .any(|st| g.n_actions > 1 && greedy_actions(g.q, g.n_actions, st).len() == g.n_actions);
    if tie {
        parts.push("centre square: all actions tie");
    }
    parts.push("S start, G goal");
    if !l.walls.is_empty() {
        parts.push("dark grey: wall");
    }
    if !l.cliffs.is_empty() {
        parts.push("orange: cliff");
    }
    if l.wind.iter().any(|&w| w != 0) {
        parts.push("blue shade: wind strength");
    }
    parts.join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::GridLayout;

    fn chart() -> Chart {
        Chart {
            title: "Curves <&>".into(),
            x_label: "timestep".into(),
            y_label: "reward".into(),
            legend: vec!["alpha=0.1".into(), "alpha=0.2".into()],
            panels: vec![
                Panel {
                    title: "reps = 2".into(),
                    series: vec![Series {
                        key: 0,
                        points: vec![(1.0, -1.0), (500.0, 0.2), (1000.0, 0.5)],
                        band: vec![(1.0, -1.2, -0.8), (500.0, 0.0, 0.4), (1000.0, 0.4, 0.6)],
                    }],
                    hlines: vec![(1.3, "DP optimum 1.300".into())],
                },
                Panel {
                    title: "reps = 50".into(),
                    series: vec![Series {
                        key: 1,
                        points: vec![(1.0, -1.0), (1000.0, 0.4)],
                        band: vec![],
                    }],
                    hlines: vec![],
                },
            ],
            note: "smoothing: none".into(),
        }
    }

    /// A minimal well-formedness check: tags balance and attributes are quoted.
    fn well_formed(svg: &str) {
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(svg.trim_end().ends_with("</svg>"));
        let mut stack: Vec<String> = Vec::new();
        let mut rest = svg;
        while let Some(i) = rest.find('<') {
            rest = &rest[i + 1..];
            let j = rest.find('>').expect("unclosed tag");
            let tag = &rest[..j];
            assert!(!tag.contains('<'), "nested < in {tag}");
            assert_eq!(
                tag.matches('"').count() % 2,
                0,
                "unbalanced quotes in {tag}"
            );
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
            } else if !tag.ends_with('/') {
                stack.push(tag.split_whitespace().next().unwrap().to_string());
            }
            rest = &rest[j + 1..];
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn chart_is_well_formed_deterministic_with_legend_axes() {
        let a = line_chart(&chart());
        let b = line_chart(&chart());
        assert_eq!(a, b);
        well_formed(&a);
        assert!(a.contains("Curves &lt;&amp;&gt;"));
        assert!(a.contains(">alpha=0.1</text>") && a.contains(">alpha=0.2</text>"));
        assert!(a.contains(">timestep</text>") && a.contains(">reward</text>"));
        assert!(a.contains(">reps = 50</text>"));
        assert!(a.contains("stroke-dasharray=\"7 4\""), "DP dashed line");
        assert!(a.contains("DP optimum 1.300"));
        assert!(
            a.contains("fill-opacity=\"0.18\" stroke=\"none\""),
            "CI band"
        );
        assert!(
            a.contains(">800</text>") && a.contains(">1000</text>"),
            "x ticks"
        );
        assert_eq!(a.matches("<polyline").count(), 2);
    }

    #[test]
    fn very_wide_bands_are_clipped() {
        let mut c = chart();
        c.panels.truncate(1);
        c.panels[0].hlines.clear();
        c.panels[0].series[0].band = vec![(1.0, -100.0, 100.0), (1000.0, -100.0, 100.0)];
        let svg = line_chart(&c);
        well_formed(&svg);
        // Lines span [-1, 0.5], so the axis is [-1.75, 1.25] plus padding: ticks -1, 0, 1.
        assert!(svg.contains(">-1</text>") && svg.contains(">1</text>"));
        assert!(!svg.contains(">-2</text>") && !svg.contains(">2</text>"));
    }

    /// The `width` of a finished SVG.
    fn svg_width(svg: &str) -> f64 {
        let w = svg.split("width=\"").nth(1).unwrap();
        w[..w.find('"').unwrap()].parse().unwrap()
    }

    #[test]
    fn charts_are_wide_enough_for_their_texts() {
        // Widths are estimated for DejaVu Sans: a bold title of this length is ~760 px.
        assert!((bold_text_width("One learner with a rather long experiment title to test clipping: episodes completed", 16.0) - 762.0).abs() < 10.0);
        assert!(text_width("Wm", 10.0) > text_width("il", 10.0) * 3.0);
        for n in 1..=5 {
            for (title, note, legend) in [
                ("Short", "", "a"),
                (
                    "Example 6.6: Cliff Walking, SARSA against Q-learning: return per episode",
                    "mean over repetitions, smoothed: Savitzky-Golay (window 101, polynomial order 1); band: 95% CI of the smoothed repetitions",
                    "sarsa, epsilon_greedy epsilon=0.1, alpha=0.5, gamma=1.0, T=10000, repetitions=50",
                ),
            ] {
                let mut c = chart();
                c.title = title.into();
                c.note = note.into();
                c.legend = vec![legend.into(), "b".into()];
                c.panels = (0..n).map(|_| chart().panels[0].clone()).collect();
                let svg = line_chart(&c);
                well_formed(&svg);
                let w = svg_width(&svg);
                assert!(w >= 600.0, "{n} panels: {w}");
                assert!(w >= bold_text_width(title, 16.0) + 40.0, "{n}: title");
                assert!(w >= text_width(note, 11.0) + 40.0, "{n}: note");
                assert!(w >= text_width(legend, 12.0) + 94.0, "{n}: legend");
            }
        }
    }

    #[test]
    fn q_grid_legend_lists_only_what_is_drawn() {
        let layout = GridLayout {
            width: 3,
            height: 1,
            cells: vec![(0, 0), (1, 0), (2, 0)],
            start: (0, 0),
            goals: vec![((2, 0), 1.0)],
            walls: vec![(1, 0)],
            cliffs: vec![],
            wind: vec![0, 0, 0],
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        };
        let q = vec![0.0; 12];
        let g = QGrid {
            title: "a rather long title for so small a grid".into(),
            layout: &layout,
            n_actions: 4,
            q: &q,
        };
        let svg = q_grid(&g);
        well_formed(&svg);
        let legend = "bold: greedy value; arrows: greedy action(s); centre square: all actions tie; S start, G goal; dark grey: wall";
        assert!(svg.contains(&format!(">{legend}</text>")), "{svg}");
        assert!(!svg.contains("wind") && !svg.contains("cliff"));
        assert!(svg_width(&svg) >= text_width(legend, 10.0) + 30.0);
        assert!(svg_width(&svg) >= bold_text_width(&g.title, 15.0) + 40.0);
        // No Q-values are drawn in the wall: one tie square (the start), none in the wall.
        assert_eq!(
            svg.matches(r##"width="4.00" height="4.00" fill="#D55E00""##)
                .count(),
            1
        );
        // The legend sits well below the column indices (baselines 22 px apart).
        let y_of = |needle: &str| -> f64 {
            let line = svg.lines().find(|l| l.contains(needle)).unwrap();
            let y = line.split(" y=\"").nth(1).unwrap();
            y[..y.find('"').unwrap()].parse().unwrap()
        };
        assert!(y_of(&format!(">{legend}<")) - y_of(">x=0<") >= 20.0);
    }

    #[test]
    fn ticks_and_labels() {
        assert_eq!(
            nice_ticks(0.0, 50_000.0, 5),
            vec![0.0, 10_000.0, 20_000.0, 30_000.0, 40_000.0, 50_000.0]
        );
        assert_eq!(nice_ticks(-1.1, 0.6, 6), vec![-1.0, -0.5, 0.0, 0.5]);
        assert_eq!(tick_label(20_000.0, 10_000.0), "20k");
        assert_eq!(tick_label(-0.0, 0.2), "0.0");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(num(-0.001), "0.00");
    }

    #[test]
    fn q_grid_marks_start_goal_greedy_and_wind() {
        let layout = GridLayout {
            width: 2,
            height: 2,
            cells: vec![(0, 0), (0, 1), (1, 0), (1, 1)],
            start: (0, 0),
            goals: vec![((1, 1), 10.0)],
            walls: vec![],
            cliffs: vec![],
            wind: vec![0, 1],
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        };
        // State 0 (0,0): greedy up (0) and right (1) tie.
        let q = vec![
            5.0, 5.0, 1.0, 1.0, //
            2.0, 9.0, 0.0, 0.0, //
            9.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 0.0,
        ];
        let g = QGrid {
            title: "Q at sweep 3".into(),
            layout: &layout,
            n_actions: 4,
            q: &q,
        };
        let svg = q_grid(&g);
        well_formed(&svg);
        assert_eq!(svg, q_grid(&g));
        assert!(
            svg.contains(">S</text>") && svg.contains(">G</text>") && svg.contains(">+10</text>")
        );
        assert!(svg.contains(">wind 1</text>"));
        assert!(
            svg.contains(r#"fill-opacity="0.280""#),
            "windiest column shaded"
        );
        // Greedy arrows: 2 in state 0, 1 in state 1, 1 in state 2; none in the goal.
        assert_eq!(
            svg.matches(r##"stroke="#D55E00" stroke-width="2""##)
                .count(),
            4
        );
        assert_eq!(greedy_actions(&q, 4, 0), vec![0, 1]);
        // Values shown with one decimal, greedy ones in bold.
        assert!(svg.contains(r##"font-weight="bold" fill="#000000">9.0</text>"##));
    }
}
