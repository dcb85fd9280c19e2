//! The note under a line chart: the chart's own note, then what a clipped y-axis leaves
//! out, wrapped to the figure's width.

use super::Chart;
use crate::report::svg::axes::YRange;
use crate::report::svg::text::wrap;

/// The note's lines: `c.note` and the clipping of `yr`, wrapped to `width - 40` px.
pub(super) fn note_lines(c: &Chart, yr: &YRange, width: f64) -> Vec<String> {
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
    wrap(&note, 11.0, width - 40.0)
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
