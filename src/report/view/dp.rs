//! Dynamic-programming results for the templates: the quantities table, the greedy
//! policy as text (small grids only), and the size note for grids too large to draw.

use super::f3;
use super::figures::{Figure, FigureKind, POLICY_MAX_SIDE, Q_GRID_MAX_SIDE};
use super::labels::display_label;
use super::markdown::md_text;
use crate::analysis::INLINE_TABLE_ENTRIES;
use crate::analysis::{ConfigResult, DpSummary, ExperimentResult};
use serde_json::{Value, json};

/// `3.22e-4`; `0` for zero.
pub fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.2e}")
    }
}

pub fn action_name(d: (i32, i32)) -> (&'static str, &'static str) {
    match d {
        (0, 1) => ("up", "↑"),
        (1, 0) => ("right", "→"),
        (0, -1) => ("down", "↓"),
        (-1, 0) => ("left", "←"),
        (1, 1) => ("up-right", "↗"),
        (1, -1) => ("down-right", "↘"),
        (-1, -1) => ("down-left", "↙"),
        (-1, 1) => ("up-left", "↖"),
        (0, 0) => ("stay", "•"),
        _ => ("move", "?"),
    }
}

/// The greedy policy as rows of arrows (top row first).
pub fn policy_grid(dp: &DpSummary) -> Option<String> {
    let l = dp.layout.as_ref()?;
    let mut grid = vec![vec![String::from("#"); l.width]; l.height];
    for (s, &(x, y)) in l.cells.iter().enumerate() {
        let g = dp.greedy.get(s).cloned().unwrap_or_default();
        let mut cell: String = g
            .iter()
            .map(|&a| action_name(l.actions.get(a).copied().unwrap_or((9, 9))).1)
            .collect();
        if g.len() == dp.n_actions && dp.n_actions > 1 {
            cell = "*".into();
        }
        if l.goals.iter().any(|(p, _)| *p == (x, y)) {
            cell = "G".into();
        } else if l.walls.contains(&(x, y)) {
            // Walls are states the agent never enters.
            cell = "#".into();
        } else if l.cliffs.contains(&(x, y)) {
            // The agent never stands on a cliff cell: entering one sends it to the start
            // (or, a hole, ends the episode).
            cell = if l.holes { "H" } else { "C" }.into();
        }
        if y < l.height && x < l.width {
            grid[l.height - 1 - y][x] = cell;
        }
    }
    let w = grid
        .iter()
        .flatten()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(1);
    let lines: Vec<String> = grid
        .iter()
        .map(|row| {
            row.iter()
                .map(|c| format!("{c:<w$}"))
                .collect::<Vec<_>>()
                .join(" ")
                .trim_end()
                .to_string()
        })
        .collect();
    Some(lines.join("\n"))
}

/// The template view of one DP configuration `c` (index `ci`) of `e`.
pub fn dp_view(
    e: &ExperimentResult,
    c: &ConfigResult,
    ci: usize,
    dp: &DpSummary,
    figs: &[Figure],
) -> Value {
    let actions: Vec<(i32, i32)> = dp
        .layout
        .as_ref()
        .map(|l| l.actions.clone())
        .unwrap_or_default();
    let q_start: Vec<Value> = dp
        .q_start
        .iter()
        .enumerate()
        .map(|(a, v)| {
            let name = actions
                .get(a)
                .map(|&d| action_name(d).0.to_string())
                .unwrap_or_else(|| format!("a={a}"));
            json!({"action": a, "name": name, "value": f3(*v)})
        })
        .collect();
    let [rm, rlo, rhi] = dp.avg_reward_per_step_rollouts;
    let fig = |f: &Figure| json!({"path": f.path, "title": f.title, "title_md": md_text(&f.title), "svg": f.svg});
    let mine = |k: FigureKind| -> Vec<Value> {
        figs.iter()
            .filter(|f| f.dp_config == Some(ci) && f.kind == k)
            .map(fig)
            .collect()
    };
    let side = dp
        .layout
        .as_ref()
        .map(|l| l.width.max(l.height))
        .unwrap_or(0);
    let size_note = dp.layout.as_ref().and_then(|l| {
        if side > POLICY_MAX_SIDE {
            Some(format!(
                "The grid is {} x {} ({} states): the greedy policy and the Q-values are drawn only for grids up to {POLICY_MAX_SIDE} and {Q_GRID_MAX_SIDE} cells a side; see results.json.",
                l.width, l.height, l.cells.len()
            ))
        } else if side > Q_GRID_MAX_SIDE {
            Some(format!(
                "The grid is {} x {} ({} states): Q-value grids are drawn only for grids up to {Q_GRID_MAX_SIDE} cells a side; see results.json.",
                l.width, l.height, l.cells.len()
            ))
        } else {
            None
        }
    });
    let size_note = size_note.or_else(|| {
        dp.tables.as_ref().map(|t| {
            format!(
                "The model has {} states x {} actions, more than the {INLINE_TABLE_ENTRIES} Q-values results.json keeps inline: the recorded Q-tables (after sweeps {}) are in `{}` (NumPy, shape [tables, states, actions]), and the greedy policy and the grid drawing are not kept.",
                t.shape[1],
                t.shape[2],
                t.sweeps.iter().map(u32::to_string).collect::<Vec<_>>().join(", "),
                t.file
            )
        })
    });
    let label = display_label(e, c, &[]);
    json!({
        "label": label,
        "display": label,
        "display_md": md_text(&label),
        "v_start": f3(dp.v_start),
        "q_start": q_start,
        "sweeps": dp.sweeps,
        "converged": dp.converged,
        "final_delta": sci(dp.final_delta),
        "exact": dp.avg_reward_per_step.map(f3).unwrap_or_else(|| "— (the greedy policy does not terminate)".into()),
        "expected_return": dp.expected_return.map(f3).unwrap_or_else(|| "—".into()),
        "expected_length": dp.expected_length.map(f3).unwrap_or_else(|| "—".into()),
        "rollouts": f3(rm),
        "rollouts_ci": format!("[{}, {}]", f3(rlo), f3(rhi)),
        "rollout_episodes": dp.rollout_episodes,
        "rollout_steps": dp.rollout_steps,
        "agree": dp.rollouts_agree.map(|a| if a { "yes" } else { "no" }).unwrap_or("—"),
        "policy": if side <= POLICY_MAX_SIDE { policy_grid(dp) } else { None },
        "holes": dp.layout.as_ref().is_some_and(|l| l.holes),
        "policy_figures": mine(FigureKind::Policy),
        "figures": mine(FigureKind::QGrid),
        "size_note": size_note,
    })
}
