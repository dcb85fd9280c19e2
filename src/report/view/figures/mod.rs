//! The report's figures: which figures each experiment gets ([`build_figures`]), the
//! [`Figure`] record the templates read, and the size limit of the Q-value grids. The
//! learning-curve charts are built in `curves` (their styles in `legend`), the drawings
//! of greedy policies and their size limits in `policy`.

mod curves;
mod legend;
mod policy;

pub(crate) use curves::{series_of, wide_bands};
pub use policy::{POLICY_MAX_SIDE, greedy_policy_svg};

use super::labels::display_label;
use crate::analysis::Results;
use crate::report::svg::{self, QGrid};
use crate::suite::model::CurveMetric;
use curves::curve_chart;
use policy::dp_policy_svg;

/// Grids up to this many columns and rows get Q-value grid figures.
pub const Q_GRID_MAX_SIDE: usize = 30;

/// What a figure shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FigureKind {
    Curves,
    Policy,
    QGrid,
    /// A learned policy or Q-table (shown with the experiment's curves).
    Learned,
    /// The selected configuration on its tuning and fresh repetitions (shown in the
    /// Evaluation section).
    Evaluation,
}

/// A figure: its file (relative to the report) and SVG text.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// `figures/<name>.svg`.
    pub path: String,
    pub title: String,
    pub svg: String,
    pub kind: FigureKind,
    /// Which DP configuration it belongs to (policy and Q-grid figures), by index.
    pub dp_config: Option<usize>,
    /// The metric of a learning-curve figure (`None` for the others).
    pub metric: Option<CurveMetric>,
    /// Whether the figure draws a dashed DP-optimum reference line.
    pub dp_line: bool,
    /// Whether the figure has wide bands drawn as outlines (few repetitions).
    pub few_reps: bool,
}

/// Every figure of every experiment (outer index: experiment).
pub fn build_figures(results: &Results) -> Vec<Vec<Figure>> {
    results
        .experiments
        .iter()
        .map(|e| {
            let mut figs = Vec::new();
            for (k, f) in e.figures.iter().enumerate() {
                if f.learned_policy {
                    figs.extend(super::learned::learned_figures(e, f, k));
                    continue;
                }
                if f.sensitivity.is_some() || f.performance_profile {
                    figs.extend(crate::report::stats_figures::stats_figure(e, f, k));
                    continue;
                }
                let id = format!("{}-{}", e.id, k + 1);
                if let Some(chart) = curve_chart(e, f, &id) {
                    figs.push(Figure {
                        path: format!("figures/{id}.svg"),
                        title: chart.title.clone(),
                        svg: svg::line_chart(&chart),
                        kind: FigureKind::Curves,
                        dp_config: None,
                        metric: Some(f.metric),
                        dp_line: chart.panels.iter().any(|p| !p.hlines.is_empty()),
                        few_reps: wide_bands(&chart),
                    });
                }
            }
            figs.extend(crate::report::evaluation_view::evaluation_figure(e));
            for (ci, c) in e.configs.iter().enumerate() {
                let Some(dp) = &c.dp else { continue };
                let name = display_label(e, c, &[]);
                let title = format!("{name}: greedy policy after sweep {}", dp.sweeps);
                if let Some(svg) = dp_policy_svg(dp, &title) {
                    figs.push(Figure {
                        path: format!("figures/{}-c{}-policy.svg", e.id, ci + 1),
                        svg,
                        title,
                        kind: FigureKind::Policy,
                        dp_config: Some(ci),
                        metric: None,
                        dp_line: false,
                        few_reps: false,
                    });
                }
                let Some(layout) = &dp.layout else { continue };
                let side = layout.width.max(layout.height);
                if side > Q_GRID_MAX_SIDE {
                    continue;
                }
                for snap in &dp.snapshots {
                    if snap.q.len() < layout.cells.len() * dp.n_actions {
                        continue;
                    }
                    let title = if snap.sweep == dp.sweeps {
                        format!("{name}: Q-values after sweep {} (final)", snap.sweep)
                    } else {
                        format!("{name}: Q-values after sweep {}", snap.sweep)
                    };
                    figs.push(Figure {
                        path: format!("figures/{}-c{}-q-sweep{}.svg", e.id, ci + 1, snap.sweep),
                        svg: svg::q_grid(&QGrid {
                            title: title.clone(),
                            layout,
                            n_actions: dp.n_actions,
                            q: &snap.q,
                        }),
                        title,
                        kind: FigureKind::QGrid,
                        dp_config: Some(ci),
                        metric: None,
                        dp_line: false,
                        few_reps: false,
                    });
                }
            }
            figs
        })
        .collect()
}
