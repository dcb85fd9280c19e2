//! The Q-value grid's legend: only what the figure shows.

use super::values::greedy_actions;
use super::{QGrid, shows_values};

/// The Q-grid's legend: only what the figure shows (ties, walls, cliffs, wind).
pub(super) fn q_grid_legend(g: &QGrid, values: bool) -> String {
    let l = g.layout;
    let mut parts: Vec<&str> = if values {
        vec!["bold: greedy value", "arrows: greedy action(s)"]
    } else {
        vec![
            "shade and number: state value max Q",
            "arrows: greedy action(s)",
        ]
    };
    let tie = (0..l.cells.len())
        .filter(|&st| shows_values(g, st))
        .any(|st| g.n_actions > 1 && greedy_actions(g.q, g.n_actions, st).len() == g.n_actions);
    if tie {
        parts.push("centre square: all actions tie");
    }
    parts.push(if l.goals.is_empty() {
        "S start"
    } else {
        "S start, G goal"
    });
    let holes = l.width.saturating_mul(l.height) > l.cells.len();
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
    if l.wind.iter().any(|&w| w != 0) {
        parts.push("blue shade: wind strength");
    }
    parts.join("; ")
}
