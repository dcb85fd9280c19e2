//! The Q-value grid of a gridworld: per cell, the Q-values at the sides their actions
//! point to (up to four actions), or, with more actions (king's moves) or small cells, a
//! heatmap of the state value with the greedy value; greedy arrows, start, goals, walls,
//! cliffs and wind marked. The legend names only what the figure contains.
//!
//! This module owns the figure's input and its drawing; its parts are the greedy actions
//! and the values as text (`values`), the arrows every grid figure draws (`arrows`), the
//! grid's positions and marked cells (`marks`) and the legend (`legend`).

mod arrows;
mod legend;
mod marks;
mod values;

pub(crate) use arrows::{arrow_groups, arrows};
pub(in crate::report::svg) use marks::cell_marks;
pub use values::greedy_actions;

use super::{MAX_WIDTH, Svg};
use crate::analysis::GridLayout;
use legend::q_grid_legend;
use marks::{Cell, cell_index};
use values::value_text;

/// Input of the Q-value grid figure.
#[derive(Clone, Debug)]
pub struct QGrid<'a> {
    pub title: String,
    pub layout: &'a GridLayout,
    pub n_actions: usize,
    /// `q[s * n_actions + a]`.
    pub q: &'a [f64],
}

/// The Q-value grid.
pub fn q_grid(g: &QGrid) -> String {
    let l = g.layout;
    let (w, h) = (l.width.max(1), l.height.max(1));
    let cell = ((MAX_WIDTH - 70.0) / w as f64).floor().clamp(14.0, 84.0);
    let values = g.n_actions <= 4 && cell >= 64.0;
    let gw = w as f64 * cell;
    let gh = h as f64 * cell;
    let has_wind = l.wind.iter().any(|&x| x != 0);
    let legend = q_grid_legend(g, values);
    let width = (gw + 70.0).max(360.0).min(MAX_WIDTH.max(gw + 70.0)).ceil();
    let legend_lines = super::text::wrap(&legend, 11.0, width - 20.0);
    let (ml, mt) = (((width - gw) / 2.0).max(40.0), 44.0);
    let below = 22.0 + if has_wind { 16.0 } else { 0.0 };
    let height = mt + gh + below + legend_lines.len() as f64 * 16.0 + 8.0;
    let mut s = Svg::new(width, height);
    s.title(24.0, 14.0, 20.0, &g.title);
    let cx = |x: usize| ml + x as f64 * cell;
    let cy = |y: usize| mt + (h - 1 - y.min(h - 1)) as f64 * cell;
    let max_w = l
        .wind
        .iter()
        .map(|x| x.unsigned_abs())
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    for x in 0..w {
        let wv = l.wind.get(x).copied().unwrap_or(0);
        if wv != 0 {
            let op = 0.28 * wv.unsigned_abs() as f64 / max_w;
            s.rect(
                cx(x),
                mt,
                cell,
                gh,
                &format!(r##"fill="#56B4E9" fill-opacity="{op:.3}""##),
            );
        }
    }
    let idx = cell_index(l);
    // Heatmap of the state value (max over actions) when the values are not printed.
    let v_of = |st: usize| {
        g.q.get(st * g.n_actions..(st + 1) * g.n_actions)
            .map(|r| r.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
            .filter(|v| v.is_finite())
    };
    if !values {
        let vs: Vec<f64> = (0..l.cells.len())
            .filter(|&st| shows_values(g, st))
            .filter_map(v_of)
            .collect();
        let lo = vs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = vs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        for (st, &(x, y)) in l.cells.iter().enumerate() {
            if !shows_values(g, st) || x >= w || y >= h {
                continue;
            }
            if let Some(v) = v_of(st) {
                let t = if hi > lo { (v - lo) / (hi - lo) } else { 1.0 };
                s.rect(
                    cx(x),
                    cy(y),
                    cell,
                    cell,
                    &format!(
                        r##"fill="{}" fill-opacity="0.55""##,
                        super::palette::ordered(3, (t * 100.0) as usize, 101)
                    ),
                );
            }
        }
    }
    for y in 0..h {
        for x in 0..w {
            if idx[y * w + x] == Cell::None {
                s.rect(cx(x), cy(y), cell, cell, r##"fill="#555555""##);
            }
        }
    }
    cell_marks(&mut s, l, cell, cx, cy);
    for x in 0..=w {
        let xx = cx(0) + x as f64 * cell;
        s.line(xx, mt, xx, mt + gh, r##"stroke="#999999""##);
    }
    for y in 0..=h {
        let yy = mt + y as f64 * cell;
        s.line(ml, yy, ml + gw, yy, r##"stroke="#999999""##);
    }
    let goal_at = |p: (usize, usize)| l.goals.iter().find(|(q, _)| *q == p).map(|q| q.1);
    // Values, arrows and tie dots are grouped by style (`Svg::group`): a grid has
    // hundreds of each.
    let mut bold = Svg::new(0.0, 0.0);
    let mut grey = Svg::new(0.0, 0.0);
    let (mut shafts, mut heads) = (Svg::new(0.0, 0.0), Svg::new(0.0, 0.0));
    let mut dots = Svg::new(0.0, 0.0);
    for (st, &(x, y)) in l.cells.iter().enumerate() {
        if x >= w || y >= h {
            continue;
        }
        let (x0, y0) = (cx(x), cy(y));
        let (mx, my) = (x0 + cell / 2.0, y0 + cell / 2.0);
        if let Some(r) = goal_at((x, y)) {
            if cell >= 30.0 {
                s.text(mx, my + 1.0, 14.0, "middle", "G", r#"font-weight="bold""#);
                s.text(
                    mx,
                    my + 16.0,
                    11.0,
                    "middle",
                    &if r.is_finite() {
                        format!("{r:+}")
                    } else {
                        "—".into()
                    },
                    "",
                );
            }
            continue;
        }
        if !shows_values(g, st) {
            continue;
        }
        if (x, y) == l.start {
            s.rect(
                x0 + 2.0,
                y0 + 2.0,
                cell - 4.0,
                cell - 4.0,
                r##"fill="none" stroke="#E69F00" stroke-width="3""##,
            );
            if cell >= 30.0 {
                s.text(
                    x0 + 6.0,
                    y0 + 14.0,
                    11.0,
                    "start",
                    "S",
                    r#"font-weight="bold""#,
                );
            }
        }
        let greedy = greedy_actions(g.q, g.n_actions, st);
        let dirs: Vec<(i32, i32)> = greedy
            .iter()
            .map(|&a| l.actions.get(a).copied().unwrap_or((0, 0)))
            .collect();
        if values {
            for a in 0..g.n_actions {
                let (dx, dy) = l.actions.get(a).copied().unwrap_or((0, 0));
                // The value sits at the side the action points to; left and right values
                // anchored at the cell's edges, never spilling into the neighbour.
                let (tx, anchor) = match dx.signum() {
                    1 => (x0 + cell - 3.0, "end"),
                    -1 => (x0 + 3.0, "start"),
                    _ => (mx, "middle"),
                };
                let ty = match dy.signum() {
                    1 => y0 + 13.0,
                    -1 => y0 + cell - 5.0,
                    _ if dx == 0 => my + 18.0,
                    _ => my + 4.0,
                };
                let to = if greedy.contains(&a) {
                    &mut bold
                } else {
                    &mut grey
                };
                to.text(
                    tx,
                    ty,
                    11.0,
                    anchor,
                    &value_text(g.q[st * g.n_actions + a]),
                    "",
                );
            }
            arrows(&mut shafts, &mut heads, mx, my, &dirs, cell * 0.15);
        } else {
            arrows(&mut shafts, &mut heads, mx, my, &dirs, cell * 0.38);
            if cell >= 60.0
                && let Some(v) = v_of(st)
            {
                bold.text(mx, y0 + cell - 5.0, 11.0, "middle", &value_text(v), "");
            }
        }
        if g.n_actions > 1 && greedy.len() == g.n_actions {
            dots.rect(mx - 2.5, my - 2.5, 5.0, 5.0, "");
        }
    }
    s.group(r#"font-weight="bold""#, bold);
    s.group(r##"fill="#555555""##, grey);
    arrow_groups(&mut s, shafts, heads, "#D55E00");
    s.group(r##"fill="#D55E00""##, dots);
    // Column and row indices (every k-th when cells are small), wind strengths.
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
        if has_wind && cell >= 40.0 {
            let wv = l.wind.get(x).copied().unwrap_or(0);
            s.text(
                cx(x) + cell / 2.0,
                mt + gh + 31.0,
                11.0,
                "middle",
                &format!("wind {wv}"),
                "",
            );
        }
    }
    for y in (0..h).step_by(every) {
        s.text(
            ml - 6.0,
            cy(y) + cell / 2.0 + 4.0,
            11.0,
            "end",
            &format!("{y}"),
            r##"fill="#555555""##,
        );
    }
    let mut ly = mt + gh + below + 12.0;
    for line in &legend_lines {
        s.text(width / 2.0, ly, 11.0, "middle", line, r##"fill="#444444""##);
        ly += 16.0;
    }
    s.finish(&g.title)
}

/// Whether state `st` is drawn with Q-values (not a goal, not a wall, values present).
fn shows_values(g: &QGrid, st: usize) -> bool {
    let l = g.layout;
    let Some(&p) = l.cells.get(st) else {
        return false;
    };
    !l.goals.iter().any(|(q, _)| *q == p)
        && !l.walls.contains(&p)
        && (st + 1) * g.n_actions <= g.q.len()
}

#[cfg(test)]
mod tests {
    use super::super::tests::{arrow_count, group_of, svg_width, well_formed};
    use super::*;

    fn corridor() -> GridLayout {
        GridLayout {
            width: 3,
            height: 1,
            cells: vec![(0, 0), (1, 0), (2, 0)],
            start: (0, 0),
            goals: vec![((2, 0), 1.0)],
            walls: vec![(1, 0)],
            cliffs: vec![],
            holes: false,
            wind: vec![0, 0, 0],
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        }
    }

    #[test]
    fn q_grid_legend_lists_only_what_is_drawn() {
        let layout = corridor();
        let q = vec![0.0; 12];
        let g = QGrid {
            title: "a rather long title for so small a grid".into(),
            layout: &layout,
            n_actions: 4,
            q: &q,
        };
        let svg = q_grid(&g);
        well_formed(&svg);
        // The legend, wrapped to the figure's width.
        let legend = q_grid_legend(&g, true);
        assert_eq!(
            legend,
            "bold: greedy value; arrows: greedy action(s); centre square: all actions tie; S start, G goal; dark grey: wall"
        );
        let lines: Vec<&str> = svg
            .lines()
            .filter(|l| l.contains(r##"fill="#444444""##))
            .map(|l| &l[l.find('>').unwrap() + 1..l.rfind("</text>").unwrap()])
            .collect();
        assert_eq!(lines.join(" "), legend);
        assert!(!svg.contains("wind") && !svg.contains("cliff"));
        assert!(svg_width(&svg) >= super::super::bold_text_width(&g.title, 14.0) + 20.0);
        // No Q-values are drawn in the wall: one tie square (the start), none in the wall.
        assert_eq!(
            group_of(&svg, r##"fill="#D55E00""##)
                .matches(r#"width="5" height="5" />"#)
                .count(),
            1
        );
    }

    #[test]
    fn q_grid_marks_start_goal_greedy_and_wind() {
        let layout = GridLayout {
            width: 2,
            height: 2,
            cells: vec![(0, 0), (0, 1), (1, 0), (1, 1)],
            start: (0, 0),
            goals: vec![((1, 1), 10.0)],
            walls: vec![],
            cliffs: vec![],
            holes: false,
            wind: vec![0, 1],
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        };
        // State 0 (0,0): greedy up (0) and right (1) tie.
        let q = vec![
            5.0, 5.0, 1.0, 1.0, //
            2.0, 9.0, 0.0, 0.0, //
            9.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 0.0,
        ];
        let g = QGrid {
            title: "Q at sweep 3".into(),
            layout: &layout,
            n_actions: 4,
            q: &q,
        };
        let svg = q_grid(&g);
        well_formed(&svg);
        assert_eq!(svg, q_grid(&g));
        assert!(
            svg.contains(">S</text>") && svg.contains(">G</text>") && svg.contains(">+10</text>")
        );
        assert!(svg.contains(">wind 1</text>"));
        assert!(
            svg.contains(r#"fill-opacity="0.280""#),
            "windiest column shaded"
        );
        // Greedy arrows: 2 in state 0, 1 in state 1, 1 in state 2; none in the goal.
        assert_eq!(arrow_count(&svg, "#D55E00"), 4);
        assert_eq!(greedy_actions(&q, 4, 0), vec![0, 1]);
        assert!(greedy_actions(&q, 4, 9).is_empty());
        assert!(group_of(&svg, r#"font-weight="bold""#).contains(">9.0</text>"));
    }

    #[test]
    fn kings_moves_draw_a_heatmap_with_arrows() {
        let mut layout = corridor();
        layout.walls.clear();
        layout.actions = vec![
            (0, 1),
            (1, 1),
            (1, 0),
            (1, -1),
            (0, -1),
            (-1, -1),
            (-1, 0),
            (-1, 1),
        ];
        let q: Vec<f64> = (0..24).map(|i| i as f64).collect();
        let g = QGrid {
            title: "kings".into(),
            layout: &layout,
            n_actions: 8,
            q: &q,
        };
        let svg = q_grid(&g);
        well_formed(&svg);
        assert!(svg.contains("shade and number: state value max Q"));
        // Values 7 and 15 (the maxima of states 0 and 1) only, not all 8 per cell.
        assert!(svg.contains(">7.0</text>") && svg.contains(">15.0</text>"));
        assert!(!svg.contains(">3.0</text>"));
    }

    #[test]
    fn non_finite_values_draw_as_dashes() {
        let mut layout = corridor();
        layout.goals = vec![((2, 0), f64::NAN)];
        let q = vec![
            f64::NAN,
            f64::INFINITY,
            1.0,
            2.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        let svg = q_grid(&QGrid {
            title: "nan".into(),
            layout: &layout,
            n_actions: 4,
            q: &q,
        });
        well_formed(&svg);
        assert!(svg.contains(">—</text>"));
    }

    #[test]
    fn wide_grids_stay_within_the_width() {
        let (w, h) = (30usize, 20usize);
        let cells: Vec<(usize, usize)> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
        let layout = GridLayout {
            width: w,
            height: h,
            cells,
            start: (0, 0),
            goals: vec![((29, 19), 1.0)],
            walls: vec![],
            cliffs: vec![],
            holes: false,
            wind: vec![],
            actions: vec![(0, 1), (1, 0), (0, -1), (-1, 0)],
        };
        let q = vec![0.5; w * h * 4];
        let svg = q_grid(&QGrid {
            title: "big".into(),
            layout: &layout,
            n_actions: 4,
            q: &q,
        });
        well_formed(&svg);
        assert!(svg_width(&svg) <= MAX_WIDTH, "{}", svg_width(&svg));
        assert!(!svg.contains("dark grey"));
    }
}
