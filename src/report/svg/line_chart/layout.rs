//! The geometry of a line chart: its fixed sizes, the columns of the panel grid, the
//! x- and y-ranges all panels share, and where the labels at the line ends go.

use super::{Chart, Panel};
use crate::report::svg::axes::{YRange, nice_ticks, y_range};
use crate::report::svg::text::text_width;

pub(super) const TITLE_H: f64 = 34.0;
pub(super) const ML: f64 = 64.0;
pub(super) const GAP: f64 = 16.0;
pub(super) const PANEL_TITLE_H: f64 = 24.0;
pub(super) const TICKS_H: f64 = 24.0;
pub(super) const ROW_GAP: f64 = 10.0;
pub(super) const LEGEND_ROW: f64 = 20.0;
pub(super) const FONT: f64 = 12.0;

/// Columns of the panel grid: one row up to 2 panels, then 2 or 3 columns (3 panels
/// as 2 x 2 leave a slot for the legend).
pub(super) fn columns(n: usize) -> usize {
    match n {
        0 | 1 => 1,
        2..=4 => 2,
        _ => 3,
    }
}

/// The x-range `(min, max)` and the y-range shared by all panels of a chart with `cols`
/// columns.
pub(super) fn shared_ranges(c: &Chart, cols: usize) -> (f64, f64, YRange) {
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
    (xmin, xmax, yr)
}

/// A panel's direct labels: `(y in px, legend entry)`.
pub(super) type DirectLabels = Vec<(f64, usize)>;

/// The direct labels of each panel, in the right margin of the last column where they
/// fit (`None` elsewhere), and the right margin they take.
pub(super) fn panel_direct_labels(
    c: &Chart,
    cols: usize,
    plot_h: f64,
    yr: &YRange,
) -> (Vec<Option<DirectLabels>>, f64) {
    let direct_w = c
        .legend
        .iter()
        .map(|e| text_width(&e.direct, FONT))
        .fold(0.0, f64::max);
    let want_direct = c.legend.iter().all(|e| !e.direct.is_empty()) && direct_w <= 110.0;
    let mr_direct = direct_w + 14.0;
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
    (direct, mr)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_labels_spread_or_give_up() {
        let l = direct_labels(&[(100.0, 0), (102.0, 1), (104.0, 2)], 0.0, 300.0).unwrap();
        assert!(l.windows(2).all(|w| w[1].0 - w[0].0 >= 14.0 - 1e-9));
        assert!(direct_labels(&[(100.0, 0); 8], 0.0, 300.0).is_none());
    }
}
