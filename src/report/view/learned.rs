//! What the report shows of the learned greedy policies: the learned-policy figures (a
//! figure spec with `learned_policy: true`: for each selected configuration, the policy
//! map and the Q-value grid of repetition 1's final table, or its policy as panels for
//! Taxi and Blackjack) and the table of the greedy
//! policies' exact values (`analysis::learned`).

use super::figures::{Figure, FigureKind, Q_GRID_MAX_SIDE};
use super::labels::display_label;
use super::markdown::md_text;
use crate::analysis::ExperimentResult;
use crate::analysis::learned::LearnedTable;
use crate::report::svg::{self, QGrid};
use crate::suite::check_form;
use crate::suite::model::FigureSpec;
use serde_json::{Value, json};

/// The learned-policy figures of figure spec `f` (the `k`-th of experiment `e`).
pub fn learned_figures(e: &ExperimentResult, f: &FigureSpec, k: usize) -> Vec<Figure> {
    let mut figs = Vec::new();
    for (ci, c) in e.configs.iter().enumerate() {
        if !check_form::matches(&c.params, &f.filter) {
            continue;
        }
        let Some(t) = c.learned.as_ref().and_then(|l| l.table.as_ref()) else {
            continue;
        };
        let name = display_label(e, c, &[]);
        let rep = t.repetition + 1;
        let mut push = |suffix: &str, title: String, svg: String, kind| {
            figs.push(Figure {
                path: format!("figures/{}-{}-c{}-{suffix}.svg", e.id, k + 1, ci + 1),
                title,
                svg,
                kind,
                dp_config: None,
                metric: None,
                dp_line: false,
                few_reps: false,
            })
        };
        let title = format!("{name}: greedy policy learned in repetition {rep}");
        if let Some(svg) = policy_svg(t, &title) {
            push("learned-policy", title, svg, FigureKind::Learned);
        }
        let Some(layout) = &t.layout else { continue };
        let side = layout.width.max(layout.height);
        if t.q.len() < layout.cells.len() * t.n_actions {
            continue;
        }
        if side <= Q_GRID_MAX_SIDE {
            let title = format!("{name}: Q-values learned in repetition {rep}");
            let svg = svg::q_grid(&QGrid {
                title: title.clone(),
                layout,
                n_actions: t.n_actions,
                q: &t.q,
            });
            push("learned-q", title, svg, FigureKind::Learned);
        }
    }
    figs
}

/// The drawing of table `t`'s greedy policy titled `title`
/// ([`super::figures::greedy_policy_svg`]); `None` when the environment has none that fits.
pub fn policy_svg(t: &LearnedTable, title: &str) -> Option<String> {
    // A map only for a table that covers its grid's states.
    let layout = t
        .layout
        .as_ref()
        .filter(|l| t.q.len() >= l.cells.len() * t.n_actions);
    super::figures::greedy_policy_svg(title, t.panels.as_ref(), layout, t.n_actions, &t.greedy)
}

/// Rows of the learned greedy policies' table, one per configuration with tables
/// (empty when none has).
pub fn rows(e: &ExperimentResult) -> Vec<Value> {
    let f3 = |v: f64| format!("{v:.3}");
    let ci = |c: Option<[f64; 2]>| {
        c.map(|[a, b]| format!("[{a:.3}, {b:.3}]"))
            .unwrap_or_else(|| "—".into())
    };
    e.configs
        .iter()
        .filter_map(|c| {
            let l = c.learned.as_ref()?;
            let label = display_label(e, c, &[]);
            Some(json!({
                "label": label,
                "label_md": md_text(&label),
                "terminating": format!("{} of {}", l.terminating, l.evaluated),
                "reward_per_step": l.reward_per_step_mean.map(f3).unwrap_or_else(|| "—".into()),
                "reward_per_step_ci": ci(l.reward_per_step_ci95),
                "return": l.return_mean.map(f3).unwrap_or_else(|| "—".into()),
                "length": l.length_mean.map(|v| format!("{v:.1}")).unwrap_or_else(|| "—".into()),
                "optimal": l.optimal_fraction
                    .map(|v| format!("{:.0}%", 100.0 * v))
                    .unwrap_or_else(|| "—".into()),
                "gap": l.gap_to_optimum.map(f3).unwrap_or_else(|| "—".into()),
            }))
        })
        .collect()
}
