//! The arrows of the grid figures (the Q-value grid, the policy map, the policy panels):
//! shafts and heads drawn unstyled into two documents, then grouped with their style.

use crate::report::svg::Svg;

/// Arrows from `(mx, my)` in the directions of `dirs`, `len` px long.
/// A single arrow is centred on `(mx, my)` instead.
///
/// Shafts go to `lines`, heads to `heads`, both unstyled: the caller groups them
/// (`Svg::group`) with the shafts' stroke and the heads' fill ([`arrow_groups`]).
pub(crate) fn arrows(
    lines: &mut Svg,
    heads: &mut Svg,
    mx: f64,
    my: f64,
    dirs: &[(i32, i32)],
    len: f64,
) {
    let single = dirs.iter().filter(|d| **d != (0, 0)).count() == 1;
    for &(dx, dy) in dirs {
        if (dx, dy) == (0, 0) {
            continue;
        }
        let norm = ((dx * dx + dy * dy) as f64).sqrt();
        let (ux, uy) = (dx as f64 / norm, -(dy as f64) / norm);
        let (mx, my) = if single {
            (mx - ux * len / 2.0, my - uy * len / 2.0)
        } else {
            (mx, my)
        };
        let (ex, ey) = (mx + ux * len, my + uy * len);
        lines.line(mx, my, ex - ux * 3.0, ey - uy * 3.0, "");
        let head = (len * 0.45).clamp(4.0, 7.0);
        let (px, py) = (-uy, ux);
        let hb = (ex - ux * head, ey - uy * head);
        heads.polygon(
            &[
                (ex, ey),
                (hb.0 + px * head * 0.55, hb.1 + py * head * 0.55),
                (hb.0 - px * head * 0.55, hb.1 - py * head * 0.55),
            ],
            "",
        );
    }
}

/// The arrows drawn into `lines` and `heads` ([`arrows`]) in `colour`, as two groups.
pub(crate) fn arrow_groups(s: &mut Svg, lines: Svg, heads: Svg, colour: &str) {
    s.group(&format!(r#"stroke="{colour}" stroke-width="2""#), lines);
    s.group(&format!(r#"fill="{colour}""#), heads);
}
