//! A line chart's legend: in the panel grid's empty slot when it fits there, else in
//! centred rows below the x-axis label; each entry a swatch of its line and its label.

use super::layout::{FONT, LEGEND_ROW, ML, PANEL_TITLE_H, TICKS_H, TITLE_H};
use super::{Chart, LegendEntry};
use crate::report::svg::Svg;
use crate::report::svg::curves::dash_attr;
use crate::report::svg::text::text_width;

/// Where a legend goes: each entry's width, whether in the empty slot, else its rows of
/// entries, and the height it adds below the panels.
pub(super) struct LegendLayout {
    entry_w: Vec<f64>,
    slot: bool,
    legend_rows: Vec<Vec<usize>>,
    pub(super) height: f64,
}

/// The legend's place in a chart of `n` panels in `rows` x `cols`, panels `plot_w` x
/// `plot_h` with the right margin `mr`, on a figure `width` wide.
#[allow(clippy::too_many_arguments)]
pub(super) fn legend_layout(
    c: &Chart,
    n: usize,
    rows: usize,
    cols: usize,
    plot_w: f64,
    plot_h: f64,
    mr: f64,
    width: f64,
) -> LegendLayout {
    use super::layout::GAP;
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
    LegendLayout {
        entry_w,
        slot,
        legend_rows,
        height: legend_h,
    }
}

/// Draw the legend laid out by [`legend_layout`]: in the slot after panel `n`, or in rows
/// from `xl_y + 22`.
#[allow(clippy::too_many_arguments)]
pub(super) fn draw_legend(
    s: &mut Svg,
    c: &Chart,
    l: &LegendLayout,
    n: usize,
    rows: usize,
    cols: usize,
    cell_w: f64,
    cell_h: f64,
    xl_y: f64,
    width: f64,
) {
    let (entry_w, slot, legend_rows) = (&l.entry_w, l.slot, &l.legend_rows);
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
            swatch(s, ox + 8.0, oy + 14.0 + i as f64 * LEGEND_ROW, e);
        }
    } else if !c.legend.is_empty() {
        let mut ly = xl_y + 22.0;
        for row in legend_rows {
            let row_w: f64 = row.iter().map(|&i| entry_w[i]).sum();
            let mut lx = (width - row_w) / 2.0;
            for &i in row {
                swatch(s, lx, ly, &c.legend[i]);
                lx += entry_w[i];
            }
            ly += LEGEND_ROW;
        }
    }
}
