//! Line charts: learning curves in a grid of panels that share one x- and one y-range,
//! with 95% bands, reference lines, a legend (in an empty panel slot when the grid has
//! one) and labels at the line ends where they fit.
//!
//! The figure is at most [`MAX_WIDTH`] wide, so it is shown unscaled in GitHub's
//! Markdown view and in the HTML report, and its text is displayed at its drawn size.
//!
//! This module owns the chart's types and puts the figure together; its parts are the
//! geometry and the direct labels' places (`layout`), one panel drawn (`panel`), the
//! legend (`legend`) and the note under the chart (`note`).

mod layout;
mod legend;
mod note;
mod panel;

use super::axes::{YRange, nice_ticks, tick_label, y_range};
use super::{MAX_WIDTH, Svg, num};
use layout::{GAP, ML, PANEL_TITLE_H, ROW_GAP, TICKS_H, TITLE_H};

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

/// Render a line chart.
pub fn line_chart(c: &Chart) -> String {
    let n = c.panels.len().max(1);
    let cols = layout::columns(n);
    let rows = n.div_ceil(cols);
    let width = MAX_WIDTH;

    // Shared ranges.
    let (xmin, xmax, yr) = layout::shared_ranges(c, cols);

    // Direct labels: in the right margin of the last column, where they fit.
    let plot_h = if cols == 1 { 300.0 } else { 220.0 };
    let plot_width = |mr: f64| (width - ML - mr - (cols - 1) as f64 * GAP) / cols as f64;
    let (direct, mr) = layout::panel_direct_labels(c, cols, plot_h, &yr);
    let plot_w = plot_width(mr);
    let cell_w = plot_w + GAP;
    let cell_h = PANEL_TITLE_H + plot_h + TICKS_H + ROW_GAP;

    let legend = legend::legend_layout(c, n, rows, cols, plot_w, plot_h, mr, width);
    let legend_h = legend.height;
    let note_lines = note::note_lines(c, &yr, width);
    let xlabel_h = 22.0;
    let height =
        TITLE_H + rows as f64 * cell_h + xlabel_h + legend_h + note_lines.len() as f64 * 16.0 + 8.0;
    let mut s = Svg::new(width, height);
    s.title(22.0, 15.0, 30.0, &c.title);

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

    let grid = panel::Grid {
        cols,
        cell_w,
        cell_h,
        plot_w,
        plot_h,
        xmin,
        xmax,
        yr,
        xt: &xt,
        yt: &yt,
        ystep,
        id: &id,
    };
    for (pi, p) in c.panels.iter().enumerate() {
        let labels = direct.get(pi).and_then(Option::as_ref);
        panel::draw_panel(&mut s, c, pi, p, &grid, labels);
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

    legend::draw_legend(
        &mut s, c, &legend, n, rows, cols, cell_w, cell_h, xl_y, width,
    );
    let mut ny = xl_y + legend_h + 18.0;
    for l in &note_lines {
        s.text(width / 2.0, ny, 11.0, "middle", l, r##"fill="#444444""##);
        ny += 16.0;
    }
    s.finish(&c.title)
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
