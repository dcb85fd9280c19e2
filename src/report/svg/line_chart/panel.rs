//! One panel of a line chart: its title, plot area, grid lines and ticks, curves and
//! bands (`curves`), the environment's changes and the reference lines with their
//! labels, and the labels at the line ends.

use super::layout::{DirectLabels, FONT, ML, PANEL_TITLE_H, TITLE_H};
use super::{Chart, Panel};
use crate::report::svg::Svg;
use crate::report::svg::axes::{YRange, tick_label};
use crate::report::svg::curves::{Frame, draw_curves};
use crate::report::svg::text::fit;

/// What the panels of a chart share: the grid's geometry, the ranges, the ticks and the
/// chart's id (for the clip-path ids).
pub(super) struct Grid<'a> {
    pub(super) cols: usize,
    pub(super) cell_w: f64,
    pub(super) cell_h: f64,
    pub(super) plot_w: f64,
    pub(super) plot_h: f64,
    pub(super) xmin: f64,
    pub(super) xmax: f64,
    pub(super) yr: YRange,
    pub(super) xt: &'a [(f64, String)],
    pub(super) yt: &'a [f64],
    pub(super) ystep: f64,
    pub(super) id: &'a str,
}

/// Draw panel `pi` of `c` with its direct labels (`None`: none).
pub(super) fn draw_panel(
    s: &mut Svg,
    c: &Chart,
    pi: usize,
    p: &Panel,
    g: &Grid,
    direct: Option<&DirectLabels>,
) {
    let Grid {
        cols,
        cell_w,
        cell_h,
        plot_w,
        plot_h,
        xmin,
        xmax,
        yr,
        xt,
        yt,
        ystep,
        id,
    } = *g;
    let sx = |x: f64| (x - xmin) / (xmax - xmin) * plot_w;
    let sy = |y: f64| plot_h - (y - yr.lo) / (yr.hi - yr.lo) * plot_h;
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
    for (t, label) in xt {
        let x = ox + sx(*t);
        s.line(x, oy, x, oy + plot_h, r##"stroke="#e6e6e6""##);
        s.text(x, oy + plot_h + 16.0, 11.0, "middle", label, "");
    }
    for &t in yt {
        let y = oy + sy(t);
        s.line(ox, y, ox + plot_w, y, r##"stroke="#e6e6e6""##);
        if pi.is_multiple_of(cols) {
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
    draw_curves(s, c, p, &frame, &format!("c-{id}-{pi}"));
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
    if let Some(labels) = direct {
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
