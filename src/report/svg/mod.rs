//! A small deterministic SVG writer and the report's figure kinds.
//!
//! Output depends only on the input: coordinates are printed with one decimal (paths in
//! relative coordinates on a 0.1 px lattice, so nothing drifts), text is XML-escaped,
//! fonts are generic CSS families (no font is measured: widths are estimated from
//! per-character advances, [`text`]), and palettes are fixed ([`palette`]).
//!
//! - [`axes`]: nice ticks, tick labels, the robust y-range of a chart;
//! - [`line_chart()`]: learning curves in a grid of panels with a legend (the bands and
//!   lines of a panel are drawn by `curves`);
//! - [`q_grid()`]: the Q-value grid of a gridworld;
//! - [`policy_map()`]: the greedy policy as a grid of arrows;
//! - [`policy_panels()`]: the greedy policy of an environment drawn as panels (Taxi,
//!   Blackjack).

pub mod axes;
mod curves;
pub mod line_chart;
pub mod palette;
pub mod policy_map;
pub mod policy_panels;
pub mod q_grid;
pub mod text;

pub use axes::{nice_ticks, tick_label};
pub use line_chart::{Chart, LegendEntry, LineStyle, Panel, Series, line_chart};
pub use policy_map::{PolicyMap, policy_map};
pub use policy_panels::{PolicyPanels, policy_panels};
pub use q_grid::{QGrid, greedy_actions, q_grid};
pub use text::{bold_text_width, text_width};

use std::fmt::Write;

/// The widest figure, in px: GitHub's Markdown view shows images up to about 880 px
/// without scaling, so text drawn at 11 px is displayed at 11 px there and in the HTML.
pub const MAX_WIDTH: f64 = 880.0;

/// The smallest font size any figure uses, in px.
pub const MIN_FONT: f64 = 11.0;
/// The font size of a document's text unless it says otherwise (set once on `<svg>`).
pub const DOC_FONT: f64 = 11.0;

/// Fixed-precision coordinate (one decimal, no negative zero, no trailing `.0`).
pub fn num(x: f64) -> String {
    let t = (x * 10.0).round() as i64;
    fmt_tenths(t)
}

/// `t / 10` as text: `12`, `12.3`, `-0.5`.
fn fmt_tenths(t: i64) -> String {
    let (sign, a) = if t < 0 { ("-", -t) } else { ("", t) };
    if a % 10 == 0 {
        format!("{sign}{}", a / 10)
    } else {
        format!("{sign}{}.{}", a / 10, a % 10)
    }
}

/// Path data of a polyline: an absolute move, then relative line segments, all on a
/// 0.1 px lattice (the relative steps add up exactly to the absolute points).
pub fn path_data(pts: &[(f64, f64)], close: bool) -> String {
    let mut d = String::new();
    let q = |v: f64| (v * 10.0).round() as i64;
    let mut prev: Option<(i64, i64)> = None;
    for &(x, y) in pts {
        let p = (q(x), q(y));
        match prev {
            None => {
                let _ = write!(d, "M{} {}", fmt_tenths(p.0), fmt_tenths(p.1));
                d.push('l');
            }
            Some(o) => {
                if o == p {
                    continue;
                }
                for v in [p.0 - o.0, p.1 - o.1] {
                    let s = fmt_tenths(v);
                    let s = s
                        .strip_prefix("0.")
                        .map(|r| format!(".{r}"))
                        .or_else(|| s.strip_prefix("-0.").map(|r| format!("-.{r}")))
                        .unwrap_or(s);
                    // A separator unless the sign separates, and never after `l`.
                    if !(d.ends_with('l') || s.starts_with('-')) {
                        d.push(' ');
                    }
                    d.push_str(&s);
                }
            }
        }
        prev = Some(p);
    }
    if d.ends_with('l') {
        d.pop();
    }
    if close {
        d.push('z');
    }
    d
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

    /// An open polyline as a `<path>` (relative coordinates).
    pub fn polyline(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.len() < 2 {
            return;
        }
        let d = path_data(pts, false);
        let _ = writeln!(self.body, r#"<path fill="none" d="{d}" {attrs}/>"#);
    }

    /// A closed polygon as a `<path>` (relative coordinates).
    pub fn polygon(&mut self, pts: &[(f64, f64)], attrs: &str) {
        if pts.len() < 3 {
            return;
        }
        let d = path_data(pts, true);
        let _ = writeln!(self.body, r#"<path d="{d}" {attrs}/>"#);
    }

    /// Text at `(x, y)`; `anchor` is `start`, `middle` or `end`. Sizes below
    /// [`MIN_FONT`] are raised to it.
    pub fn text(&mut self, x: f64, y: f64, size: f64, anchor: &str, s: &str, attrs: &str) {
        let anchor = if anchor == "start" {
            String::new()
        } else {
            format!(r#" text-anchor="{anchor}""#)
        };
        // The document's own font size (`finish`) is not repeated on every text.
        let size = size.max(MIN_FONT);
        let size = if size == DOC_FONT {
            String::new()
        } else {
            format!(r#" font-size="{}""#, num(size))
        };
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}"{size}{anchor} {attrs}>{}</text>"#,
            num(x),
            num(y),
            esc(s)
        );
    }

    /// A figure's bold title centred at height `y`: at `size` px when it fits in the
    /// document's width less `margin`, else 2 px smaller and cut to fit.
    pub fn title(&mut self, y: f64, size: f64, margin: f64, title: &str) {
        let avail = self.w - margin;
        let size = if text::bold_text_width(title, size) <= avail {
            size
        } else {
            size - 2.0
        };
        let shown = text::fit(title, size * 1.12, avail);
        self.text(
            self.w / 2.0,
            y,
            size,
            "middle",
            &shown,
            r#"font-weight="bold""#,
        );
    }

    /// A legend's lines, centred, the first at height `y`, 16 px apart.
    pub fn legend_lines(&mut self, y: f64, lines: &[String]) {
        for (k, line) in lines.iter().enumerate() {
            let x = self.w / 2.0;
            self.text(
                x,
                y + 16.0 * k as f64,
                11.0,
                "middle",
                line,
                r##"fill="#444444""##,
            );
        }
    }

    pub fn raw(&mut self, s: &str) {
        self.body.push_str(s);
    }

    /// The elements drawn into `inner` (a buffer made with `Svg::new(0.0, 0.0)`) as one
    /// group sharing `attrs`, so that a figure of many alike elements does not repeat
    /// their styling on each; nothing when `inner` is empty.
    pub fn group(&mut self, attrs: &str, inner: Svg) {
        if !inner.body.is_empty() {
            let _ = write!(self.body, "<g {attrs}>\n{}</g>\n", inner.body);
        }
    }

    /// The finished document, with a title for accessibility.
    pub fn finish(self, title: &str) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"{f}\" role=\"img\">\n<title>{t}</title>\n<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{b}</svg>\n",
            w = num(self.w.ceil()),
            h = num(self.h.ceil()),
            t = esc(title),
            f = num(DOC_FONT),
            b = self.body
        )
    }
}

/// Ramer-Douglas-Peucker simplification: the fewest of `pts` that keep the polyline
/// within `tol` px of the original (an explicit stack: no recursion depth to overflow).
pub fn simplify(pts: &[(f64, f64)], tol: f64) -> Vec<(f64, f64)> {
    if pts.len() < 3 {
        return pts.to_vec();
    }
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0usize, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (ax, ay) = pts[a];
        let (bx, by) = pts[b];
        let (dx, dy) = (bx - ax, by - ay);
        let len = (dx * dx + dy * dy).sqrt();
        let mut far = (0.0, a);
        for (i, &(x, y)) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = if len > 0.0 {
                ((x - ax) * dy - (y - ay) * dx).abs() / len
            } else {
                ((x - ax).powi(2) + (y - ay).powi(2)).sqrt()
            };
            if d > far.0 {
                far = (d, i);
            }
        }
        if far.0 > tol {
            keep[far.1] = true;
            stack.push((a, far.1));
            stack.push((far.1, b));
        }
    }
    pts.iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The elements of the groups of `svg` opened with `<g {attrs}>`, concatenated.
    pub(crate) fn group_of(svg: &str, attrs: &str) -> String {
        svg.split(&format!("<g {attrs}>"))
            .skip(1)
            .map(|p| &p[..p.find("</g>").unwrap_or(p.len())])
            .collect()
    }

    /// The arrows drawn in `colour` (their shafts, [`q_grid::arrow_groups`]).
    pub(crate) fn arrow_count(svg: &str, colour: &str) -> usize {
        group_of(svg, &format!(r#"stroke="{colour}" stroke-width="2""#))
            .matches("<line ")
            .count()
    }

    /// A minimal well-formedness check: tags balance and attributes are quoted, no text
    /// below the minimum size, nothing not finite.
    pub(crate) fn well_formed(svg: &str) {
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
            if let Some(fs) = tag.split(" font-size=\"").nth(1) {
                let v: f64 = fs[..fs.find('"').unwrap()].parse().unwrap();
                assert!(v >= MIN_FONT, "font-size {v} in {tag}");
            }
            rest = &rest[j + 1..];
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    /// The `width` of a finished SVG.
    pub(crate) fn svg_width(svg: &str) -> f64 {
        let w = svg.split("width=\"").nth(1).unwrap();
        w[..w.find('"').unwrap()].parse().unwrap()
    }

    #[test]
    fn numbers_and_paths() {
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(12.34), "12.3");
        assert_eq!(num(-0.25), "-0.3");
        assert_eq!(num(3.0), "3");
        assert_eq!(
            path_data(&[(1.0, 2.0), (1.5, 1.0), (3.0, 1.04), (3.0, 1.0)], false),
            "M1 2l.5-1 1.5 0"
        );
        assert_eq!(
            path_data(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], true),
            "M0 0l1 0 0 1z"
        );
        // Relative steps add up exactly: the endpoint of a long walk is where it should be.
        let pts: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64 * 0.37, (i as f64).sin()))
            .collect();
        let d = path_data(&pts, false);
        let mut nums = d[1..].split(['l', ' ']).flat_map(|t| {
            let mut v = Vec::new();
            let mut cur = String::new();
            for ch in t.chars() {
                if ch == '-' && !cur.is_empty() {
                    v.push(std::mem::take(&mut cur));
                }
                cur.push(ch);
            }
            if !cur.is_empty() {
                v.push(cur);
            }
            v
        });
        let (mut x, mut y) = (0.0, 0.0);
        while let (Some(a), Some(b)) = (nums.next(), nums.next()) {
            x += a.parse::<f64>().unwrap();
            y += b.parse::<f64>().unwrap();
        }
        assert!((x - 999.0 * 0.37).abs() < 0.06 && (y - 999f64.sin()).abs() < 0.06);
    }

    #[test]
    fn simplify_keeps_shape_within_tolerance() {
        let line: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, 2.0 * i as f64)).collect();
        assert_eq!(simplify(&line, 0.3), vec![(0.0, 0.0), (99.0, 198.0)]);
        let wave: Vec<(f64, f64)> = (0..400)
            .map(|i| (i as f64, 50.0 * (i as f64 / 40.0).sin()))
            .collect();
        let s = simplify(&wave, 0.3);
        assert!(s.len() < 120 && s.len() > 10, "{}", s.len());
        assert_eq!(simplify(&[], 0.3), vec![]);
    }
}
