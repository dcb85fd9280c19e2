//! Line charts: learning curves in a grid of panels that share one x- and one y-range,
//! with 95% bands, reference lines, a legend (in an empty panel slot when the grid has
//! one) and labels at the line ends where they fit.
//!
//! The figure is at most [`MAX_WIDTH`] wide, so it is shown unscaled in GitHub's
//! Markdown view and in the HTML report, and its text is displayed at its drawn size.

use super::axes::{YRange, nice_ticks, tick_label, y_range};
use super::curves::{Frame, dash_attr, draw_curves};
use super::text::{fit, text_width, wrap};
use super::{MAX_WIDTH, Svg, num};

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
    /// Dotted vertical lines `(x, label)`: the steps at which the environment changes.
    pub vlines: Vec<(f64, String)>,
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
    /// Ticks of the x axis `(position, label)` replacing the automatic ones (say, the
    /// swept values of a parameter on a log axis); the axis then spans them with a margin.
    pub x_ticks: Vec<(f64, String)>,
    /// Mark every point of every series (a sensitivity figure's measured values).
    pub markers: bool,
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
    for &(t, _) in c.x_ticks.iter().filter(|t| t.0.is_finite()) {
        xmin = xmin.min(t);
        xmax = xmax.max(t);
    }
    if !xmin.is_finite() {
        (xmin, xmax) = (0.0, 1.0);
    }
    if !c.x_ticks.is_empty() {
        // Given ticks: span them with a margin, so points at the ends stay visible.
        let pad = 0.04 * (xmax - xmin).max(1e-9);
        (xmin, xmax) = (xmin - pad, xmax + pad);
    } else if (0.0..=1.0).contains(&xmin) {
        xmin = 0.0;
    }
    if xmax <= xmin {
        xmax = xmin + 1.0;
    }
    // End the axis at a tick when one lies just beyond the data.
    if c.x_ticks.is_empty()
        && let Some(&t) = nice_ticks(xmin, xmax * 1.03, if cols == 1 { 8 } else { 4 }).last()
        && t > xmax
        && t <= xmax * 1.03
    {
        xmax = t;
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
    let height =
        TITLE_H + rows as f64 * cell_h + xlabel_h + legend_h + note_lines.len() as f64 * 16.0 + 8.0;
    let mut s = Svg::new(width, height);
    s.title(22.0, 15.0, 30.0, &c.title);

    let sx = |x: f64| (x - xmin) / (xmax - xmin) * plot_w;
    let sy = |y: f64| plot_h - (y - yr.lo) / (yr.hi - yr.lo) * plot_h;
    let xt: Vec<(f64, String)> = if c.x_ticks.is_empty() {
        let xt = nice_ticks(xmin, xmax, if cols == 1 { 8 } else { 4 });
        let xstep = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
        xt.iter().map(|&t| (t, tick_label(t, xstep))).collect()
    } else {
        c.x_ticks.clone()
    };
    let yt = nice_ticks(yr.lo, yr.hi, 6);
    let ystep = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    let id: String =
        c.id.chars()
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
        s.rect(
            ox,
            oy,
            plot_w,
            plot_h,
            r##"fill="#fbfbfb" stroke="#888888""##,
        );
        for (t, label) in &xt {
            let x = ox + sx(*t);
            s.line(x, oy, x, oy + plot_h, r##"stroke="#e6e6e6""##);
            s.text(x, oy + plot_h + 16.0, 11.0, "middle", label, "");
        }
        for &t in &yt {
            let y = oy + sy(t);
            s.line(ox, y, ox + plot_w, y, r##"stroke="#e6e6e6""##);
            if pi % cols == 0 {
                s.line(ox - 4.0, y, ox, y, r##"stroke="#555555""##);
                s.text(ox - 7.0, y + 4.0, 11.0, "end", &tick_label(t, ystep), "");
            }
        }
        let frame = Frame {
            ox,
            oy,
            w: plot_w,
            h: plot_h,
            x: (xmin, xmax),
            y: (yr.lo, yr.hi),
        };
        draw_curves(&mut s, c, p, &frame, &format!("c-{id}-{pi}"));
        for (x, label) in &p.vlines {
            if *x < xmin || *x > xmax {
                continue;
            }
            let xx = ox + sx(*x);
            s.line(
                xx,
                oy,
                xx,
                oy + plot_h,
                r##"stroke="#333333" stroke-width="1.2" stroke-dasharray="2 3""##,
            );
            s.text(
                xx + 4.0,
                oy + 14.0,
                11.0,
                "start",
                label,
                r##"fill="#333333" stroke="#fbfbfb" stroke-width="3" paint-order="stroke""##,
            );
        }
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
            // Above the line, or below it when the line is near the top.
            let ty = if yy - oy < 16.0 { yy + 14.0 } else { yy - 5.0 };
            s.text(
                ox + 6.0,
                ty,
                11.0,
                "start",
                label,
                r##"fill="#333333" stroke="#fbfbfb" stroke-width="3" paint-order="stroke""##,
            );
        }
        if let Some(Some(labels)) = direct.get(pi) {
            for &(y, k) in labels {
                let Some(entry) = c.legend.get(k) else {
                    continue;
                };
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

#[cfg(test)]
mod tests {
    use super::super::tests::{svg_width, well_formed};
    use super::*;

    fn entry(label: &str, colour: &str, dash: Option<&'static str>) -> LegendEntry {
        LegendEntry {
            label: label.into(),
            style: LineStyle {
                colour: colour.into(),
                dash,
            },
            direct: label.into(),
        }
    }

    pub(crate) fn chart() -> Chart {
        Chart {
            id: "t-1".into(),
            title: "Curves <&>".into(),
            x_label: "timestep".into(),
            y_label: "reward".into(),
            legend: vec![
                entry("α = 0.1", "#0072B2", None),
                entry("α = 0.2", "#E69F00", Some("7 3")),
            ],
            panels: vec![
                Panel {
                    title: "2 repetitions".into(),
                    series: vec![Series {
                        key: 0,
                        points: vec![(1.0, -1.0), (500.0, 0.2), (1000.0, 0.5)],
                        band: vec![(1.0, -1.2, -0.8), (500.0, 0.0, 0.4), (1000.0, 0.4, 0.6)],
                    }],
                    hlines: vec![(1.3, "DP optimum 1.300".into())],
                    vlines: vec![],
                },
                Panel {
                    title: "50 repetitions".into(),
                    series: vec![Series {
                        key: 1,
                        points: vec![(1.0, -1.0), (1000.0, 0.4)],
                        band: vec![],
                    }],
                    hlines: vec![],
                    vlines: vec![],
                },
            ],
            ..Chart::default()
        }
    }

    #[test]
    fn given_ticks_replace_the_automatic_ones_and_markers_mark_every_point() {
        let mut c = chart();
        c.panels.truncate(1);
        c.x_ticks = vec![(0.0, "1".into()), (1.0, "10".into()), (2.0, "100".into())];
        for p in &mut c.panels {
            for se in &mut p.series {
                se.points = vec![(0.0, 0.1), (1.0, 0.3), (2.0, 0.2)];
                se.band.clear();
            }
        }
        let plain = line_chart(&c);
        c.markers = true;
        let marked = line_chart(&c);
        assert_eq!(plain.matches("<circle").count(), 0);
        assert_eq!(marked.matches("<circle").count(), 3);
        for label in [">1<", ">10<", ">100<"] {
            assert!(marked.contains(label), "{label}");
        }
        // the automatic tick labels of 0..2 are gone
        assert!(!marked.contains(">0.5<"));
    }

    #[test]
    fn chart_is_well_formed_deterministic_with_legend_axes() {
        let a = line_chart(&chart());
        assert_eq!(a, line_chart(&chart()));
        well_formed(&a);
        assert!(a.contains("Curves &lt;&amp;&gt;"));
        assert!(a.contains(">α = 0.1</text>") && a.contains(">α = 0.2</text>"));
        // Axis labels once each, shared by the panels.
        assert_eq!(a.matches(">timestep</text>").count(), 1);
        assert_eq!(a.matches(">reward</text>").count(), 1);
        assert!(a.contains(">50 repetitions</text>"));
        assert!(a.contains("stroke-dasharray=\"7 4\""), "DP dashed line");
        assert!(a.contains("DP optimum 1.300"));
        assert!(
            a.contains("stroke-dasharray=\"7 3\""),
            "second family dashed"
        );
        assert!(
            a.contains(r##"fill="#0072B2" fill-opacity="0.16""##),
            "CI band"
        );
        assert!(
            a.contains(">1000</text>") || a.contains(">1k</text>"),
            "x ticks"
        );
        // Curves are paths in relative coordinates.
        assert_eq!(a.matches("<path fill=\"none\"").count(), 2);
        assert!(svg_width(&a) <= MAX_WIDTH);
    }

    #[test]
    fn panels_share_one_y_range_and_tick_labels() {
        let a = line_chart(&chart());
        // y tick labels on the first column only: "1.0" once, not per panel.
        assert_eq!(a.matches(">1.0</text>").count(), 1, "{a}");
    }

    #[test]
    fn very_wide_bands_do_not_stretch_the_axis() {
        let mut c = chart();
        c.panels.truncate(1);
        c.panels[0].hlines.clear();
        c.panels[0].series[0].band = vec![(1.0, -100.0, 100.0), (1000.0, -100.0, 100.0)];
        let svg = line_chart(&c);
        well_formed(&svg);
        assert!(
            !svg.contains(">−2</text>") && !svg.contains(">2</text>"),
            "{svg}"
        );
        assert!(
            svg.contains(r#"fill-opacity="0.04""#) || svg.contains(r#"fill-opacity="0.05""#),
            "light band"
        );
    }

    #[test]
    fn a_clipped_axis_says_so() {
        let mut c = chart();
        c.panels.truncate(1);
        let mut pts: Vec<(f64, f64)> = vec![(1.0, -470.0)];
        pts.extend((2..400).map(|i| (i as f64, -25.0 - (i % 5) as f64)));
        c.panels[0].series[0].points = pts;
        c.panels[0].series[0].band.clear();
        c.panels[0].hlines.clear();
        let svg = line_chart(&c);
        well_formed(&svg);
        assert!(
            svg.contains("y-axis clipped: means down to −470")
                || svg.contains("y-axis clipped: means down to -470"),
            "{svg}"
        );
        assert!(!svg.contains(">−400</text>"));
    }

    #[test]
    fn legend_goes_into_an_empty_slot_and_direct_labels_where_they_fit() {
        let mut c = chart();
        c.panels.push(c.panels[1].clone());
        let svg = line_chart(&c);
        well_formed(&svg);
        // Three panels as 2 x 2: the legend sits in the fourth slot, not below the axes.
        let y_of = |needle: &str| -> f64 {
            let line = svg.lines().find(|l| l.contains(needle)).unwrap();
            let y = line.split(" y=\"").nth(1).unwrap();
            y[..y.find('"').unwrap()].parse().unwrap()
        };
        assert!(y_of(">α = 0.1</text>") < y_of(">timestep</text>"));
        // Direct labels at the line ends of the right column (panel 2), in its colour.
        assert!(svg.contains(r##"fill="#E69F00">α = 0.2</text>"##), "{svg}");
        for n in 1..=7 {
            let mut c = chart();
            c.title = "Example 6.6: Cliff Walking, SARSA against Q-learning: return per episode, a rather long title indeed".into();
            c.panels = (0..n).map(|_| chart().panels[0].clone()).collect();
            let svg = line_chart(&c);
            well_formed(&svg);
            assert!(svg_width(&svg) <= MAX_WIDTH, "{n}");
        }
    }

    #[test]
    fn direct_labels_spread_or_give_up() {
        let l = direct_labels(&[(100.0, 0), (102.0, 1), (104.0, 2)], 0.0, 300.0).unwrap();
        assert!(l.windows(2).all(|w| w[1].0 - w[0].0 >= 14.0 - 1e-9));
        assert!(direct_labels(&[(100.0, 0); 8], 0.0, 300.0).is_none());
    }
}

#[cfg(test)]
mod degenerate {
    use super::super::tests::well_formed;
    use super::*;

    #[test]
    fn degenerate_and_extreme_data_draw_without_panics() {
        let base = super::tests::chart();
        let cases: Vec<Vec<(f64, f64)>> = vec![
            vec![],
            vec![(1.0, f64::NAN)],
            vec![(1.0, f64::INFINITY), (2.0, f64::NEG_INFINITY)],
            vec![(1.0, 1e308), (2.0, -1e308)],
            vec![(1.0, 5.0), (1.0, 5.0)],
            vec![(0.0, 0.0), (1e18, 1e-300)],
        ];
        for pts in cases {
            let mut c = base.clone();
            c.panels[0].series[0].points = pts.clone();
            c.panels[0].series[0].band = pts.iter().map(|&(x, y)| (x, y - 1.0, y + 1.0)).collect();
            c.panels[1].series.clear();
            let svg = line_chart(&c);
            well_formed(&svg);
        }
        let mut c = base;
        c.panels.clear();
        c.legend.clear();
        well_formed(&line_chart(&c));
    }
}
