//! The greedy policy as a grid of arrows: one arrow per greedy action from the cell's
//! centre (ties show several; a dot when all actions tie), start, goals, walls and
//! cliffs marked. The legend names only what the map contains.

use super::q_grid::{arrows, cell_marks};
use super::text::wrap;
use super::{MAX_WIDTH, Svg};
use crate::analysis::GridLayout;

/// Input of the policy map.
#[derive(Clone, Debug)]
pub struct PolicyMap<'a> {
    pub title: String,
    pub layout: &'a GridLayout,
    pub n_actions: usize,
    /// The greedy actions of each state.
    pub greedy: &'a [Vec<usize>],
}

/// Cell size in px of a map `width` cells wide: at most 44, at least 12.
pub fn cell_size(width: usize) -> f64 {
    ((MAX_WIDTH - 60.0) / width.max(1) as f64)
        .floor()
        .clamp(12.0, 44.0)
}

/// The policy map.
pub fn policy_map(p: &PolicyMap) -> String {
    let l = p.layout;
    let (w, h) = (l.width.max(1), l.height.max(1));
    let cell = cell_size(w);
    let (gw, gh) = (w as f64 * cell, h as f64 * cell);
    let mut present = vec![false; w * h];
    for &(x, y) in &l.cells {
        if x < w && y < h {
            present[y * w + x] = true;
        }
    }
    let holes = present.iter().any(|b| !b);
    let is_goal = |q: (usize, usize)| l.goals.iter().any(|(g, _)| *g == q);
    let mut tie = false;
    for (st, &(x, y)) in l.cells.iter().enumerate() {
        let g = p.greedy.get(st).map(Vec::len).unwrap_or(0);
        if p.n_actions > 1
            && g == p.n_actions
            && !is_goal((x, y))
            && !l.walls.contains(&(x, y))
            && !l.cliffs.contains(&(x, y))
        {
            tie = true;
        }
    }
    let mut parts = vec!["arrows: greedy action(s)"];
    if tie {
        parts.push("dot: all actions tie");
    }
    parts.push(if l.goals.is_empty() {
        "S start"
    } else {
        "S start, G goal"
    });
    if !l.walls.is_empty() || holes {
        parts.push("dark grey: wall");
    }
    if !l.cliffs.is_empty() {
        parts.push(if l.holes {
            "orange: hole"
        } else {
            "orange: cliff"
        });
    }
    let width = (gw + 60.0).max(320.0).ceil();
    let legend = wrap(&parts.join("; "), 11.0, width - 20.0);
    let (ml, mt) = ((width - gw) / 2.0, 40.0);
    let height = mt + gh + 22.0 + legend.len() as f64 * 16.0 + 6.0;
    let mut s = Svg::new(width, height);
    s.title(24.0, 14.0, 20.0, &p.title);
    let cx = |x: usize| ml + x as f64 * cell;
    let cy = |y: usize| mt + (h - 1 - y.min(h - 1)) as f64 * cell;
    s.rect(ml, mt, gw, gh, r##"fill="#ffffff" stroke="#999999""##);
    for y in 0..h {
        for x in 0..w {
            if !present[y * w + x] {
                s.rect(cx(x), cy(y), cell, cell, r##"fill="#555555""##);
            }
        }
    }
    cell_marks(&mut s, l, cell, cx, cy);
    if cell >= 16.0 {
        for x in 1..w {
            let xx = cx(x);
            s.line(xx, mt, xx, mt + gh, r##"stroke="#dddddd""##);
        }
        for y in 1..h {
            let yy = mt + y as f64 * cell;
            s.line(ml, yy, ml + gw, yy, r##"stroke="#dddddd""##);
        }
    }
    let (mut shafts, mut heads) = (Svg::new(0.0, 0.0), Svg::new(0.0, 0.0));
    for (st, &(x, y)) in l.cells.iter().enumerate() {
        if x >= w || y >= h || l.walls.contains(&(x, y)) || l.cliffs.contains(&(x, y)) {
            continue;
        }
        let (mx, my) = (cx(x) + cell / 2.0, cy(y) + cell / 2.0);
        if is_goal((x, y)) {
            if cell >= 16.0 {
                s.text(mx, my + 4.5, 13.0, "middle", "G", r#"font-weight="bold""#);
            }
            continue;
        }
        if (x, y) == l.start {
            s.rect(
                cx(x) + 1.5,
                cy(y) + 1.5,
                cell - 3.0,
                cell - 3.0,
                r##"fill="none" stroke="#E69F00" stroke-width="2.5""##,
            );
            if cell >= 36.0 {
                s.text(
                    cx(x) + 4.0,
                    cy(y) + 13.0,
                    11.0,
                    "start",
                    "S",
                    r#"font-weight="bold""#,
                );
            }
        }
        let g = p.greedy.get(st).cloned().unwrap_or_default();
        if p.n_actions > 1 && g.len() == p.n_actions {
            s.rect(mx - 2.5, my - 2.5, 5.0, 5.0, r##"fill="#0072B2""##);
            continue;
        }
        let dirs: Vec<(i32, i32)> = g
            .iter()
            .filter_map(|&a| l.actions.get(a).copied())
            .collect();
        let len = if dirs.len() == 1 {
            cell * 0.6
        } else {
            cell * 0.4
        };
        arrows(&mut shafts, &mut heads, mx, my, &dirs, len);
    }
    super::q_grid::arrow_groups(&mut s, shafts, heads, "#0072B2");
    let every = (30.0 / cell).ceil().max(1.0) as usize;
    for x in (0..w).step_by(every) {
        s.text(
            cx(x) + cell / 2.0,
            mt + gh + 15.0,
            11.0,
            "middle",
            &format!("{x}"),
            r##"fill="#555555""##,
        );
    }
    for y in (0..h).step_by(every) {
        s.text(
            ml - 5.0,
            cy(y) + cell / 2.0 + 4.0,
            11.0,
            "end",
            &format!("{y}"),
            r##"fill="#555555""##,
        );
    }
    s.legend_lines(mt + gh + 22.0 + 12.0, &legend);
    s.finish(&p.title)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{svg_width, well_formed};
    use super::*;

    #[test]
    fn arrows_per_greedy_action_and_legend_of_what_is_there() {
        let layout = GridLayout {
            width: 3,
            height: 2,
            cells: vec![(0, 0), (1, 0), (2, 0), (0, 1), (1, 1)],
            start: (0, 0),
            goals: vec![((2, 0), 1.0)],
            walls: vec![],
            cliffs: vec![(1, 0)],
            holes: false,
            wind: vec![],
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        };
        let greedy = vec![vec![0, 1], vec![1], vec![0], vec![1], vec![0, 1, 2, 3]];
        let svg = policy_map(&PolicyMap {
            title: "policy".into(),
            layout: &layout,
            n_actions: 4,
            greedy: &greedy,
        });
        well_formed(&svg);
        // Two arrows at the start, one at (0, 1); none on the cliff or the goal.
        assert_eq!(super::super::tests::arrow_count(&svg, "#0072B2"), 3);
        assert!(svg.contains("dot: all actions tie") && svg.contains("orange: cliff"));
        // (2, 1) holds no state: drawn as a wall.
        assert!(svg.contains("dark grey: wall"));
        assert!(svg_width(&svg) <= MAX_WIDTH);
        // FrozenLake's holes are the same cells, and named as what they are.
        let lake = GridLayout {
            holes: true,
            ..layout.clone()
        };
        let svg = policy_map(&PolicyMap {
            title: "policy".into(),
            layout: &lake,
            n_actions: 4,
            greedy: &greedy,
        });
        assert!(svg.contains("orange: hole") && !svg.contains("cliff"));
    }
}
