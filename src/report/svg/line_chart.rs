//! Line charts: learning curves in a grid of panels that share one x- and one y-range,
//! with 95% bands, reference lines, a legend (in an empty panel slot when the grid has
//! one) and labels at the line ends where they fit.
//!
//! The figure is at most [`MAX_WIDTH`] wide, so it is shown unscaled in GitHub's
//! Markdown view and in the HTML report, and its text is displayed at its drawn size.

use super::axes::{YRange, nice_ticks, tick_label, y_range};
use super::text::{bold_text_width, fit, text_width, wrap};
use super::{MAX_WIDTH, Svg, num, simplify};

/// How a curve is drawn: its colour and dash pattern (`None`: solid).
#[derive(Clone, Debug, PartialEq)]
pub struct LineStyle {
    pub colour: String,
    pub dash: Option<&'static str>,
}

/// One legend entry; series refer to entries by index and take their style.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    pub label: String,
    pub style: LineStyle,
    /// A short label drawn at the line's end where it fits (empty: none).
    pub direct: String,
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

/// A chart of one or more panels sharing axes and a legend.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Unique among the figures of a report (it prefixes the clip-path ids).
    pub id: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub legend: Vec<LegendEntry>,
    pub panels: Vec<Panel>,
    /// Note under the legend (only what the report's text does not say already).
    pub note: String,
}

const TITLE_H: f64 = 34.0;
const ML: f64 = 64.0;
const GAP: f64 = 16.0;
const PANEL_TITLE_H: f64 = 24.0;
const TICKS_H: f64 = 24.0;
const ROW_GAP: f64 = 10.0;
const LEGEND_ROW: f64 = 20.0;
const FONT: f64 = 12.0;

/// Columns of the panel grid: one row up to 2 panels, then 2 or 3 columns (3 panels
/// as 2 x 2 leave a slot for the legend).
fn columns(n: usize) -> usize {
    match n {
        0 | 1 => 1,
        2..=4 => 2,
        _ => 3,
    }
}

/// Where direct labels go: `(y in px, entry)` spread at least 14 px apart, or `None`
/// when that moves a label more than 30 px from its line's end.
fn direct_labels(ends: &[(f64, usize)], top: f64, bottom: f64) -> Option<Vec<(f64, usize)>> {
    let mut v: Vec<(f64, usize)> = ends.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gap = 14.0;
    let mut pos: Vec<f64> = v.iter().map(|e| e.0.clamp(top + 6.0, bottom)).collect();
    for i in 1..pos.len() {
        pos[i] = pos[i].max(pos[i - 1] + gap);
    }
    if let Some(&last) = pos.last()
        && last > bottom
    {
        let shift = last - bottom;
        for p in pos.iter_mut() {
            *p -= shift;
        }
        for i in (0..pos.len().saturating_sub(1)).rev() {
            pos[i] = pos[i].min(pos[i + 1] - gap);
        }
    }
    let ok = pos.first().is_none_or(|&p| p >= top)
        && v.iter().zip(&pos).all(|(e, p)| (e.0 - p).abs() <= 30.0);
    ok.then(|| pos.into_iter().zip(v.iter().map(|e| e.1)).collect())
}

fn dash_attr(d: Option<&str>) -> String {
    d.map(|d| format!(r#" stroke-dasharray="{d}""#))
        .unwrap_or_default()
}

/// Render a line chart.
pub fn line_chart(c: &Chart) -> String {
    let n = c.panels.len().max(1);
    let cols = columns(n);
    let rows = n.div_ceil(cols);
    let width = MAX_WIDTH;

    // Shared ranges.
    let (mut xmin, mut xmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = Vec::new();
    let mut bands = Vec::new();
    let mut refs = Vec::new();
    for p in &c.panels {
        for se in &p.series {
            for &(x, y) in &se.points {
                if x.is_finite() {
                    xmin = xmin.min(x);
                    xmax = xmax.max(x);
                }
                ys.push(y);
            }
            bands.extend(se.band.iter().map(|&(_, lo, hi)| (lo, hi)));
        }
        refs.extend(p.hlines.iter().map(|h| h.0));
    }
    if !xmin.is_finite() {
        (xmin, xmax) = (0.0, 1.0);
    }
    if xmin <= 1.0 && xmin >= 0.0 {
        xmin = 0.0;
    }
    if xmax <= xmin {
        xmax = xmin + 1.0;
    }
    let yr = y_range(&ys, &bands, &refs);

    // Direct labels: in the right margin of the last column, where they fit.
    let direct_w = c
        .legend
        .iter()
        .map(|e| text_width(&e.direct, FONT))
        .fold(0.0, f64::max);
    let want_direct = c.legend.iter().all(|e| !e.direct.is_empty()) && direct_w <= 110.0;
    let mr_direct = direct_w + 14.0;
    let plot_h = if cols == 1 { 300.0 } else { 220.0 };
    let layout = |mr: f64| (width - ML - mr - (cols - 1) as f64 * GAP) / cols as f64;
    let ends_px = |p: &Panel, plot_h: f64| -> Vec<(f64, usize)> {
        p.series
            .iter()
            .filter_map(|se| {
                let &(_, y) = se.points.iter().rev().find(|q| q.1.is_finite())?;
                Some((plot_h - (y - yr.lo) / (yr.hi - yr.lo) * plot_h, se.key))
            })
            .collect()
    };
    // Only the last column has a free margin to its right (a short last row has the
    // legend or nothing there, and the margin is shared by all rows).
    let direct: Vec<Option<Vec<(f64, usize)>>> = c
        .panels
        .iter()
        .enumerate()
        .map(|(pi, p)| {
            (want_direct && pi % cols == cols - 1)
                .then(|| direct_labels(&ends_px(p, plot_h), 0.0, plot_h))
                .flatten()
        })
        .collect();
    let any_direct = direct.iter().any(Option::is_some);
    let mr = if any_direct { mr_direct } else { 14.0 };
    let plot_w = layout(mr);
    let cell_w = plot_w + GAP;
    let cell_h = PANEL_TITLE_H + plot_h + TICKS_H + ROW_GAP;

    // Legend: in the empty slot when it fits there, else in rows below.
    let entry_w: Vec<f64> = c
        .legend
        .iter()
        .map(|l| 40.0 + text_width(&l.label, FONT) + 16.0)
        .collect();
    let slot = rows * cols > n && {
        let h = c.legend.len() as f64 * LEGEND_ROW;
        h <= plot_h + TICKS_H && entry_w.iter().all(|w| *w <= plot_w + GAP + mr - 8.0)
    };
    let mut legend_rows: Vec<Vec<usize>> = vec![Vec::new()];
    if !slot {
        let mut used = 0.0;
        for (i, w) in entry_w.iter().enumerate() {
            if used + w > width - 40.0 && !legend_rows.last().unwrap().is_empty() {
                legend_rows.push(Vec::new());
                used = 0.0;
            }
            legend_rows.last_mut().unwrap().push(i);
            used += w;
        }
    }
    let legend_h = if slot || c.legend.is_empty() {
        0.0
    } else {
        LEGEND_ROW * legend_rows.len() as f64 + 6.0
    };
    let mut note = c.note.clone();
    let clip_note = match (yr.clipped_low, yr.clipped_high) {
        (Some(l), Some(h)) => format!(
            "y-axis clipped: means from {} and up to {} lie outside it.",
            short(l),
            short(h)
        ),
        (Some(l), None) => format!("y-axis clipped: means down to {} lie below it.", short(l)),
        (None, Some(h)) => format!("y-axis clipped: means up to {} lie above it.", short(h)),
        (None, None) => String::new(),
    };
    if !clip_note.is_empty() {
        if !note.is_empty() {
            note.push(' ');
        }
        note.push_str(&clip_note);
    }
    let note_lines = wrap(&note, 11.0, width - 40.0);
    let xlabel_h = 22.0;
    let height = TITLE_H
        + rows as f64 * cell_h
        + xlabel_h
        + legend_h
        + note_lines.len() as f64 * 16.0
        + 8.0;
    let mut s = Svg::new(width, height);
    let tsize = if bold_text_width(&c.title, 15.0) <= width - 30.0 {
        15.0
    } else {
        13.0
    };
    s.text(
        width / 2.0,
        22.0,
        tsize,
        "middle",
        &fit(&c.title, tsize * 1.12, width - 30.0),
        r#"font-weight="bold""#,
    );

    let sx = |x: f64| (x - xmin) / (xmax - xmin) * plot_w;
    let sy = |y: f64| plot_h - (y - yr.lo) / (yr.hi - yr.lo) * plot_h;
    let xt = nice_ticks(xmin, xmax, if cols == 1 { 8 } else { 4 });
    let xstep = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
    let yt = nice_ticks(yr.lo, yr.hi, 6);
    let ystep = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    let id: String = c
        .id
        .chars()
        .map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '-' })
        .collect();

    for (pi, p) in c.panels.iter().enumerate() {
        let ox = ML + (pi % cols) as f64 * cell_w;
        let oy = TITLE_H + (pi / cols) as f64 * cell_h + PANEL_TITLE_H;
        s.text(
            ox + plot_w / 2.0,
            oy - 8.0,
            13.0,
            "middle",
            &fit(&p.title, 13.0 * 1.12, plot_w),
            r#"font-weight="bold""#,
        );
        s.rect(ox, oy, plot_w, plot_h, r##"fill="#fbfbfb" stroke="#888888""##);
        for &t in &xt {
            let x = ox + sx(t);
            s.line(x, oy, x, oy + plot_h, r##"stroke="#e6e6e6""##);
            s.text(x, oy + plot_h + 16.0, 11.0, "middle", &tick_label(t, xstep), "");
        }
        for &t in &yt {
            let y = oy + sy(t);
            s.line(ox, y, ox + plot_w, y, r##"stroke="#e6e6e6""##);
            if pi % cols == 0 {
                s.line(ox - 4.0, y, ox, y, r##"stroke="#555555""##);
                s.text(ox - 7.0, y + 4.0, 11.0, "end", &tick_label(t, ystep), "");
            }
        }
        let clip = format!("c-{id}-{pi}");
        s.raw(&format!(
            "<clipPath id=\"{clip}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n<g clip-path=\"url(#{clip})\">\n",
            num(ox),
            num(oy),
            num(plot_w),
            num(plot_h)
        ));
        let to_px = |x: f64, y: f64| {
            (
                ox + sx(x),
                oy + sy(y.clamp(yr.lo - (yr.hi - yr.lo), yr.hi + (yr.hi - yr.lo))),
            )
        };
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
            let wide = widths[widths.len() / 2] > 0.2 * plot_h;
            let upper = simplify(&upper, 0.4);
            let mut lower = simplify(&lower, 0.4);
            if wide {
                let attrs = format!(
                    r#"stroke="{col}" stroke-width="0.8" stroke-opacity="0.7" stroke-dasharray="1 2""#
                );
                s.polyline(&upper, &attrs);
                s.polyline(&lower, &attrs);
            }
            lower.reverse();
            let mut pts = upper;
            pts.extend(lower);
            let op = if wide {
                0.05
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
        s.raw("</g>\n");
        for (y, label) in &p.hlines {
            if *y < yr.lo || *y > yr.hi {
                continue;
            }
            let yy = oy + sy(*y);
            s.line(
                ox,
                yy,
                ox + plot_w,
                yy,
                r##"stroke="#333333" stroke-width="1.4" stroke-dasharray="7 4""##,
            );
            s.text(
                ox + 6.0,
                yy - 5.0,
                11.0,
                "start",
                label,
                r##"fill="#333333" stroke="#fbfbfb" stroke-width="3" paint-order="stroke""##,
            );
        }
        if let Some(Some(labels)) = direct.get(pi) {
            for &(y, k) in labels {
                let Some(entry) = c.legend.get(k) else { continue };
                s.text(
                    ox + plot_w + 5.0,
                    oy + y + 4.0,
                    FONT,
                    "start",
                    &entry.direct,
                    &format!(r#"fill="{}""#, entry.style.colour),
                );
            }
        }
    }
    // Shared axis labels: y once at the left of all rows, x once below them.
    let grid_h = rows as f64 * cell_h;
    let (yx, yy) = (16.0, TITLE_H + grid_h / 2.0);
    s.text(
        yx,
        yy,
        13.0,
        "middle",
        &c.y_label,
        &format!(r#"transform="rotate(-90 {} {})""#, num(yx), num(yy)),
    );
    let xl_y = TITLE_H + grid_h + 8.0;
    s.text(
        ML + (cols as f64 * cell_w - GAP) / 2.0,
        xl_y,
        13.0,
        "middle",
        &c.x_label,
        "",
    );

    let swatch = |s: &mut Svg, x: f64, y: f64, e: &LegendEntry| {
        s.line(
            x,
            y - 4.0,
            x + 32.0,
            y - 4.0,
            &format!(
                r#"stroke="{}" stroke-width="2.5"{}"#,
                e.style.colour,
                dash_attr(e.style.dash)
            ),
        );
        s.text(x + 38.0, y, FONT, "start", &e.label, "");
    };
    if slot {
        let ox = ML + ((n % cols) as f64) * cell_w;
        let oy = TITLE_H + (rows - 1) as f64 * cell_h + PANEL_TITLE_H;
        for (i, e) in c.legend.iter().enumerate() {
            swatch(&mut s, ox + 8.0, oy + 14.0 + i as f64 * LEGEND_ROW, e);
        }
    } else if !c.legend.is_empty() {
        let mut ly = xl_y + 22.0;
        for row in &legend_rows {
            let row_w: f64 = row.iter().map(|&i| entry_w[i]).sum();
            let mut lx = (width - row_w) / 2.0;
            for &i in row {
                swatch(&mut s, lx, ly, &c.legend[i]);
                lx += entry_w[i];
            }
            ly += LEGEND_ROW;
        }
    }
    let mut ny = xl_y + legend_h + 18.0;
    for l in &note_lines {
        s.text(width / 2.0, ny, 11.0, "middle", l, r##"fill="#444444""##);
        ny += 16.0;
    }
    s.finish(&c.title)
}

/// A value for a note: three significant digits.
fn short(v: f64) -> String {
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// The chart's y-range (for tests and callers that label it).
pub fn chart_y_range(c: &Chart) -> YRange {
    let mut ys = Vec::new();
    let mut bands = Vec::new();
    let mut refs = Vec::new();
    for p in &c.panels {
        for se in &p.series {
            ys.extend(se.points.iter().map(|q| q.1));
            bands.extend(se.band.iter().map(|&(_, lo, hi)| (lo, hi)));
        }
        refs.extend(p.hlines.iter().map(|h| h.0));
    }
    y_range(&ys, &bands, &refs)
}
