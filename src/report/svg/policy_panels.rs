//! The greedy policy of an environment drawn as panels ([`Panels`]: Taxi's map once per
//! passenger location and destination, Blackjack's table once per usable ace): in each
//! cell the greedy action(s) of the state the panel puts there, as arrows or letters
//! (a letter's cell tinted in its action's colour), walls between cells as thick lines.
//! The legend names only what the figure contains.

use super::q_grid::{arrow_groups, arrows};
use super::text::wrap;
use super::{MAX_WIDTH, Svg};
use crate::run::env::panels::{PanelAction, Panels};

/// Input of the panels figure.
#[derive(Clone, Debug)]
pub struct PolicyPanels<'a> {
    pub title: String,
    pub panels: &'a Panels,
    pub n_actions: usize,
    /// The greedy actions of each state.
    pub greedy: &'a [Vec<usize>],
}

/// The tints of letter actions, in the order of the letter actions.
const TINTS: [&str; 3] = ["#56B4E9", "#CC79A7", "#F0E442"];
/// Room left of a panel for its row labels, and below it for its column labels.
const TICKS_LEFT: f64 = 26.0;
const TICKS_BELOW: f64 = 16.0;
/// Room above a panel for its title, and between panels.
const PANEL_TITLE: f64 = 18.0;
const GAP: f64 = 14.0;

/// The cells a panel spans: `(x0, x1, y0, y1)`, inclusive, clipped to the grid.
fn span(cells: &[((usize, usize), usize)], w: usize, h: usize) -> (usize, usize, usize, usize) {
    let inside = cells.iter().filter(|((x, y), _)| *x < w && *y < h);
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    for &((x, y), _) in inside {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0 == usize::MAX {
        (0, 0, 0, 0)
    } else {
        (x0, x1, y0, y1)
    }
}

/// The figure.
pub fn policy_panels(p: &PolicyPanels) -> String {
    let d = p.panels;
    let (w, h) = (d.width.max(1), d.height.max(1));
    let spans: Vec<_> = d.panels.iter().map(|q| span(&q.cells, w, h)).collect();
    let pw = spans.iter().map(|s| s.1 - s.0 + 1).max().unwrap_or(1);
    let ph = spans.iter().map(|s| s.3 - s.2 + 1).max().unwrap_or(1);
    let cols = d.columns.clamp(1, d.panels.len().max(1));
    let rows = d.panels.len().div_ceil(cols).max(1);
    let slot_extra = TICKS_LEFT + GAP;
    let cell = ((MAX_WIDTH - 20.0 - cols as f64 * slot_extra) / (cols * pw) as f64)
        .floor()
        .clamp(12.0, 30.0);
    let slot_w = slot_extra + pw as f64 * cell;
    let slot_h = PANEL_TITLE + ph as f64 * cell + TICKS_BELOW + GAP;
    let axis_titles = !d.x_title.is_empty() || !d.y_title.is_empty();
    let width = (cols as f64 * slot_w + 20.0).max(320.0).ceil();
    let letters: Vec<usize> = (0..d.actions.len())
        .filter(|&a| matches!(d.actions[a], PanelAction::Letter { .. }))
        .collect();
    let tint = |a: usize| {
        letters
            .iter()
            .position(|&l| l == a)
            .map(|i| TINTS[i % TINTS.len()])
    };

    // What the figure holds, for the legend.
    let greedy_of = |s: usize| p.greedy.get(s).map(Vec::as_slice).unwrap_or(&[]);
    let ties = |g: &[usize]| p.n_actions > 1 && g.len() == p.n_actions;
    let states = || d.panels.iter().flat_map(|q| q.cells.iter().map(|c| c.1));
    let any_tie = states().any(|s| ties(greedy_of(s)));
    let shown = |a: usize| states().any(|s| !ties(greedy_of(s)) && greedy_of(s).contains(&a));
    let any_gap = d
        .panels
        .iter()
        .zip(&spans)
        .any(|(q, s)| q.cells.len() < (s.1 - s.0 + 1) * (s.3 - s.2 + 1));
    let mut parts = Vec::new();
    let moves: Vec<&str> = (0..d.actions.len())
        .filter(|&a| matches!(d.actions[a], PanelAction::Arrow { .. }) && shown(a))
        .map(|a| d.actions[a].name())
        .collect();
    if !moves.is_empty() {
        parts.push(format!("arrows: greedy move ({})", moves.join(", ")));
    }
    for &a in letters.iter().filter(|&&a| shown(a)) {
        if let PanelAction::Letter { name, letter } = &d.actions[a] {
            parts.push(format!("{letter}: {name}"));
        }
    }
    if any_tie {
        parts.push("dot: all actions tie".into());
    }
    if !d.fences.is_empty() {
        parts.push("thick lines: walls".into());
    }
    if !d.labels.is_empty() && !d.labels_mean.is_empty() {
        parts.push(d.labels_mean.clone());
    }
    let outlined = d.panels.iter().any(|q| !q.outlined.is_empty());
    if outlined && !d.outlined_means.is_empty() {
        parts.push(format!("orange outline: {}", d.outlined_means));
    }
    if d.panels.iter().any(|q| !q.filled.is_empty()) && !d.filled_means.is_empty() {
        parts.push(format!("green: {}", d.filled_means));
    }
    if any_gap {
        parts.push("grey: no state".into());
    }
    if axis_titles {
        parts.push(format!("across: {}; up: {}", d.x_title, d.y_title));
    }
    let legend = wrap(&parts.join("; "), 11.0, width - 20.0);
    let top = 40.0;
    let height = top + rows as f64 * slot_h + legend.len() as f64 * 16.0 + 6.0;
    let mut s = Svg::new(width, height);
    s.title(24.0, 14.0, 20.0, &p.title);
    let left = (width - cols as f64 * slot_w) / 2.0;
    let (mut shafts, mut heads) = (Svg::new(0.0, 0.0), Svg::new(0.0, 0.0));
    for (k, (q, &(x0, x1, y0, y1))) in d.panels.iter().zip(&spans).enumerate() {
        let (ox, oy) = (
            left + (k % cols) as f64 * slot_w + TICKS_LEFT,
            top + (k / cols) as f64 * slot_h + PANEL_TITLE,
        );
        let (nw, nh) = (x1 - x0 + 1, y1 - y0 + 1);
        let (gw, gh) = (nw as f64 * cell, nh as f64 * cell);
        // Panels of one row share their top: the highest rows line up.
        let cx = |x: usize| ox + (x - x0) as f64 * cell;
        let cy = |y: usize| oy + (y1 - y) as f64 * cell;
        s.text(
            ox + gw / 2.0,
            oy - 6.0,
            11.0,
            "middle",
            &q.title,
            r#"font-weight="bold""#,
        );
        s.rect(ox, oy, gw, gh, r##"fill="#eeeeee" stroke="#999999""##);
        let inside = |&(x, y): &(usize, usize)| (x0..=x1).contains(&x) && (y0..=y1).contains(&y);
        for &((x, y), st) in q.cells.iter().filter(|c| inside(&c.0)) {
            let g = greedy_of(st);
            let fill = match g {
                [a] => tint(*a).unwrap_or("#ffffff"),
                _ => "#ffffff",
            };
            let attrs = if fill == "#ffffff" {
                r##"fill="#ffffff""##.to_string()
            } else {
                format!(r#"fill="{fill}" fill-opacity="0.35""#)
            };
            s.rect(cx(x), cy(y), cell, cell, &attrs);
        }
        for c in q.filled.iter().filter(|c| inside(c)) {
            s.rect(
                cx(c.0),
                cy(c.1),
                cell,
                cell,
                r##"fill="#009E73" fill-opacity="0.35""##,
            );
        }
        if cell >= 16.0 {
            for x in 1..nw {
                let xx = ox + x as f64 * cell;
                s.line(xx, oy, xx, oy + gh, r##"stroke="#dddddd""##);
            }
            for y in 1..nh {
                let yy = oy + y as f64 * cell;
                s.line(ox, yy, ox + gw, yy, r##"stroke="#dddddd""##);
            }
        }
        for c in q.outlined.iter().filter(|c| inside(c)) {
            s.rect(
                cx(c.0) + 1.5,
                cy(c.1) + 1.5,
                cell - 3.0,
                cell - 3.0,
                r##"fill="none" stroke="#E69F00" stroke-width="2.5""##,
            );
        }
        for f in &d.fences {
            let [(ax, ay), (bx, by)] = *f;
            if !inside(&(ax, ay)) || !inside(&(bx, by)) {
                continue;
            }
            if ay == by && ax.abs_diff(bx) == 1 {
                let xx = cx(ax.max(bx));
                s.line(
                    xx,
                    cy(ay),
                    xx,
                    cy(ay) + cell,
                    r##"stroke="#333333" stroke-width="3""##,
                );
            } else if ax == bx && ay.abs_diff(by) == 1 {
                let yy = cy(ay.max(by)) + cell;
                s.line(
                    cx(ax),
                    yy,
                    cx(ax) + cell,
                    yy,
                    r##"stroke="#333333" stroke-width="3""##,
                );
            }
        }
        for ((x, y), text) in d.labels.iter().filter(|l| inside(&l.0)) {
            s.text(
                cx(*x) + 3.0,
                cy(*y) + 11.0,
                11.0,
                "start",
                text,
                r##"fill="#555555""##,
            );
        }
        for &((x, y), st) in q.cells.iter().filter(|c| inside(&c.0)) {
            let g = greedy_of(st);
            let (mx, my) = (cx(x) + cell / 2.0, cy(y) + cell / 2.0);
            if ties(g) {
                s.rect(mx - 2.5, my - 2.5, 5.0, 5.0, r##"fill="#0072B2""##);
                continue;
            }
            let mut dirs = Vec::new();
            let mut text = Vec::new();
            for &a in g {
                match d.actions.get(a) {
                    Some(PanelAction::Arrow { dx, dy, .. }) => dirs.push((*dx, *dy)),
                    Some(PanelAction::Letter { letter, .. }) => text.push(letter.as_str()),
                    None => {}
                }
            }
            if !text.is_empty() {
                let t = text.join("/");
                s.text(mx, my + 4.5, 12.0, "middle", &t, r#"font-weight="bold""#);
            }
            let len = if dirs.len() == 1 {
                cell * 0.6
            } else {
                cell * 0.4
            };
            arrows(&mut shafts, &mut heads, mx, my, &dirs, len);
        }
        let every = (24.0 / cell).ceil().max(1.0) as usize;
        let label =
            |labels: &[String], i: usize| labels.get(i).cloned().unwrap_or_else(|| i.to_string());
        for x in (x0..=x1).step_by(every) {
            let t = label(&d.x_labels, x);
            s.text(
                cx(x) + cell / 2.0,
                oy + gh + 13.0,
                11.0,
                "middle",
                &t,
                r##"fill="#555555""##,
            );
        }
        for y in (y0..=y1).step_by(every) {
            let t = label(&d.y_labels, y);
            s.text(
                ox - 4.0,
                cy(y) + cell / 2.0 + 4.0,
                11.0,
                "end",
                &t,
                r##"fill="#555555""##,
            );
        }
    }
    arrow_groups(&mut s, shafts, heads, "#0072B2");
    s.legend_lines(top + rows as f64 * slot_h + 6.0, &legend);
    s.finish(&p.title)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{arrow_count, svg_width, well_formed};
    use super::*;
    use crate::run::env::panels::Panel;

    /// The legend's lines joined by spaces.
    fn legend(svg: &str) -> String {
        svg.lines()
            .filter(|l| l.contains(r##"fill="#444444""##))
            .filter_map(|l| l.split('>').nth(1)?.split('<').next())
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn two_panels() -> Panels {
        let arrow = |name: &str, dx, dy| PanelAction::Arrow {
            name: name.into(),
            dx,
            dy,
        };
        Panels {
            width: 2,
            height: 2,
            x_labels: vec!["a".into(), "b".into()],
            y_labels: vec![],
            x_title: "col".into(),
            y_title: "row".into(),
            fences: vec![[(0, 0), (1, 0)]],
            labels: vec![((0, 1), "R".into())],
            labels_mean: "R: a depot".into(),
            actions: vec![
                arrow("up", 0, 1),
                arrow("right", 1, 0),
                PanelAction::Letter {
                    name: "pick".into(),
                    letter: "P".into(),
                },
            ],
            outlined_means: "the passenger".into(),
            filled_means: "the destination".into(),
            columns: 2,
            panels: vec![
                Panel {
                    title: "first".into(),
                    cells: vec![((0, 0), 0), ((1, 0), 1), ((0, 1), 2), ((1, 1), 3)],
                    outlined: vec![(0, 1)],
                    filled: vec![(1, 1)],
                },
                // Only the top row: drawn one row high, its top beside the first's.
                Panel {
                    title: "second".into(),
                    cells: vec![((0, 1), 4), ((1, 1), 5)],
                    outlined: vec![],
                    filled: vec![],
                },
            ],
        }
    }

    #[test]
    fn arrows_letters_walls_and_a_legend_of_what_is_there() {
        let d = two_panels();
        // State 0: up; 1: up and right; 2: pick; 3: every action ties; 4: right; 5: pick.
        let greedy = vec![
            vec![0],
            vec![0, 1],
            vec![2],
            vec![0, 1, 2],
            vec![1],
            vec![2],
        ];
        let svg = policy_panels(&PolicyPanels {
            title: "t".into(),
            panels: &d,
            n_actions: 3,
            greedy: &greedy,
        });
        well_formed(&svg);
        assert!(svg_width(&svg) <= MAX_WIDTH);
        // Four arrows (states 0, 1 twice, 4); two letters, their cells tinted.
        assert_eq!(arrow_count(&svg, "#0072B2"), 4);
        assert_eq!(svg.matches(">P</text>").count(), 2);
        assert_eq!(svg.matches(r##"fill="#56B4E9""##).count(), 2);
        // One wall, between the first panel's bottom cells.
        assert_eq!(svg.matches(r#"stroke-width="3""#).count(), 1);
        for part in [
            "arrows: greedy move (up, right)",
            "P: pick",
            "dot: all actions tie",
            "thick lines: walls",
            "R: a depot",
            "orange outline: the passenger",
            "green: the destination",
            "across: col; up: row",
        ] {
            assert!(legend(&svg).contains(part), "{part} in {}", legend(&svg));
        }
        assert!(!legend(&svg).contains("no state"));
        assert!(svg.contains(">first</text>") && svg.contains(">second</text>"));
        // Column labels from the list, row labels numbered.
        assert!(
            svg.contains(">a</text>") && svg.contains(">b</text>") && svg.contains(">1</text>")
        );
    }

    #[test]
    fn the_legend_leaves_out_what_no_cell_shows() {
        let mut d = two_panels();
        d.fences.clear();
        d.panels[0].cells.pop();
        let greedy = vec![vec![0]; 6];
        let svg = policy_panels(&PolicyPanels {
            title: "t".into(),
            panels: &d,
            n_actions: 3,
            greedy: &greedy,
        });
        well_formed(&svg);
        let l = legend(&svg);
        assert!(l.contains("arrows: greedy move (up);"), "{l}");
        assert!(!l.contains("P: pick") && !l.contains("walls") && !l.contains("tie"));
        // The first panel lacks a cell of its span.
        assert!(l.contains("grey: no state"), "{l}");
    }
}
