//! The curves of one line-chart panel: 95% bands (lighter when many overlap or when
//! wider than a fifth of the axis), mean lines and (when asked) point markers, clipped to
//! the plot area and thinned to a fraction of a pixel.

use super::line_chart::{Chart, Panel};
use super::{Svg, num, simplify};

/// Where a panel's plot area lies and what it shows.
pub struct Frame {
    /// Top-left corner and size of the plot area, px.
    pub ox: f64,
    pub oy: f64,
    pub w: f64,
    pub h: f64,
    /// Data ranges `(min, max)` shown along x and y.
    pub x: (f64, f64),
    pub y: (f64, f64),
}

/// ` stroke-dasharray="..."` for a dash pattern, or nothing for a solid line.
pub fn dash_attr(d: Option<&str>) -> String {
    d.map(|d| format!(r#" stroke-dasharray="{d}""#))
        .unwrap_or_default()
}

/// Bands and lines of `p`, inside a clip path with id `clip`.
pub fn draw_curves(s: &mut Svg, c: &Chart, p: &Panel, f: &Frame, clip: &str) {
    let (ox, oy) = (f.ox, f.oy);
    let (xmin, xmax) = f.x;
    let (lo, hi) = f.y;
    let sx = |x: f64| (x - xmin) / (xmax - xmin) * f.w;
    let sy = |y: f64| f.h - (y - lo) / (hi - lo) * f.h;
    s.raw(&format!(
        "<clipPath id=\"{clip}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n<g clip-path=\"url(#{clip})\">\n",
        num(ox),
        num(oy),
        num(f.w),
        num(f.h)
    ));
    let to_px = |x: f64, y: f64| (ox + sx(x), oy + sy(y.clamp(lo - (hi - lo), hi + (hi - lo))));
    // Bands: lighter when many overlap; very wide ones (few repetitions) as outlines.
    let n_series = p.series.len().max(1) as f64;
    for se in &p.series {
        if se.band.len() < 2 {
            continue;
        }
        let Some(entry) = c.legend.get(se.key) else {
            continue;
        };
        let col = &entry.style.colour;
        let upper: Vec<(f64, f64)> = se.band.iter().map(|&(x, _, hi)| to_px(x, hi)).collect();
        let lower: Vec<(f64, f64)> = se.band.iter().map(|&(x, lo, _)| to_px(x, lo)).collect();
        let mut widths: Vec<f64> = upper.iter().zip(&lower).map(|(u, l)| l.1 - u.1).collect();
        widths.sort_by(f64::total_cmp);
        let wide = widths[widths.len() / 2] > 0.2 * f.h;
        let upper = simplify(&upper, 0.4);
        let mut lower = simplify(&lower, 0.4);
        lower.reverse();
        let mut pts = upper;
        pts.extend(lower);
        let op = if wide {
            0.045
        } else {
            (0.5 / n_series).clamp(0.07, 0.16)
        };
        s.polygon(&pts, &format!(r#"fill="{col}" fill-opacity="{op:.2}""#));
    }
    for se in &p.series {
        let Some(entry) = c.legend.get(se.key) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = se
            .points
            .iter()
            .filter(|q| q.1.is_finite())
            .map(|&(x, y)| to_px(x, y))
            .collect();
        s.polyline(
            &simplify(&pts, 0.25),
            &format!(
                r#"stroke="{}" stroke-width="1.8" stroke-linejoin="round"{}"#,
                entry.style.colour,
                dash_attr(entry.style.dash)
            ),
        );
    }
    if c.markers {
        for se in &p.series {
            let Some(entry) = c.legend.get(se.key) else {
                continue;
            };
            for &(x, y) in se.points.iter().filter(|q| q.1.is_finite()) {
                let (px, py) = to_px(x, y);
                s.raw(&format!(
                    "<circle cx=\"{}\" cy=\"{}\" r=\"3.5\" fill=\"{}\" stroke=\"#ffffff\" stroke-width=\"1\"/>\n",
                    num(px),
                    num(py),
                    entry.style.colour
                ));
            }
        }
    }
    s.raw("</g>\n");
}
