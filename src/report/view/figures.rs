//! The report's figures: learning-curve charts (styled so curves differ without colour:
//! a dash pattern per family, an ordered colour scale for ordered parameters, labels at
//! the line ends), policy maps and Q-value grids, with size limits for huge grids.

use super::labels::{display_label, fmt_value, param_text, short_param, varying};
use crate::analysis::{ConfigResult, Curve, ExperimentResult, Results};
use crate::report::svg::{
    self, Chart, LegendEntry, LineStyle, Panel, PolicyMap, PolicyPanels, QGrid, Series, palette,
};
use crate::run::env::panels::{PanelAction, Panels};
use crate::suite::check_form;
use crate::suite::model::{CurveMetric, FigureSpec};
use serde_json::Value;

/// Grids up to this many columns and rows get Q-value grid figures.
pub const Q_GRID_MAX_SIDE: usize = 30;
/// Grids up to this many columns and rows get a policy map (and the text policy).
pub const POLICY_MAX_SIDE: usize = 70;
/// A drawing as panels is drawn with at most this many panels.
pub const MAX_PANELS: usize = 64;

/// A greedy policy's drawing titled `title`: as panels (Taxi, Blackjack) when they fit
/// ([`panels_fit`]), else as a policy map on a grid of at most [`POLICY_MAX_SIDE`]
/// cells a side; `None` when neither is there or fits.
pub fn greedy_policy_svg(
    title: &str,
    panels: Option<&Panels>,
    layout: Option<&crate::analysis::GridLayout>,
    n_actions: usize,
    greedy: &[Vec<usize>],
) -> Option<String> {
    if let Some(panels) = panels {
        return panels_fit(panels).then(|| {
            svg::policy_panels(&PolicyPanels {
                title: title.into(),
                panels,
                n_actions,
                greedy,
            })
        });
    }
    let layout = layout?;
    (layout.width.max(layout.height) <= POLICY_MAX_SIDE).then(|| {
        svg::policy_map(&PolicyMap {
            title: title.into(),
            layout,
            n_actions,
            greedy,
        })
    })
}

/// The drawing of a DP result's greedy policy ([`greedy_policy_svg`]).
fn dp_policy_svg(dp: &crate::analysis::DpSummary, title: &str) -> Option<String> {
    if dp.greedy.is_empty() {
        return None;
    }
    let (panels, layout) = (dp.panels.as_ref(), dp.layout.as_ref());
    greedy_policy_svg(title, panels, layout, dp.n_actions, &dp.greedy)
}

/// Whether a drawing as panels is small enough to draw: at most [`MAX_PANELS`] panels of
/// a grid at most [`POLICY_MAX_SIDE`] a side, no more cells, marks, walls or labels than
/// the grid has places for, and short letters and names (a `results.json` read back by
/// `rlsuite report` may hold anything).
pub fn panels_fit(p: &Panels) -> bool {
    let places = p.width.saturating_mul(p.height);
    let short = |t: &str| t.chars().count() <= 40;
    p.width <= POLICY_MAX_SIDE
        && p.height <= POLICY_MAX_SIDE
        && (1..=MAX_PANELS).contains(&p.panels.len())
        && p.fences.len() <= 2 * places
        && p.labels.len() <= places
        && p.labels.iter().all(|l| short(&l.1))
        && p.x_labels.len() <= p.width
        && p.y_labels.len() <= p.height
        && p.actions.len() <= 64
        && p.actions.iter().all(|a| match a {
            PanelAction::Arrow { name, .. } => short(name),
            PanelAction::Letter { name, letter } => short(name) && letter.chars().count() <= 3,
        })
        && p.panels.iter().all(|q| {
            q.cells.len() <= places && q.outlined.len() <= places && q.filled.len() <= places
        })
}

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

/// The curve a figure plots: by metric, and for indicators by name.
fn curve_of<'c>(c: &'c ConfigResult, f: &FigureSpec) -> Option<&'c Curve> {
    c.curves.iter().find(|k| {
        k.metric == f.metric
            && (f.metric != CurveMetric::Indicator
                || k.indicator.as_ref().map(|i| &i.name) == f.indicator.as_ref())
    })
}

/// Legend entries of `configs`, styled: the family (the categorical parameters) picks
/// the dash pattern, the ordered parameters an ordered colour scale of the family's hue
/// (light to dark); without ordered parameters, families take distinct colours.
fn legend_of(
    e: &ExperimentResult,
    configs: &[&ConfigResult],
    exclude: &[String],
) -> Vec<(String, LegendEntry)> {
    struct Item {
        label: String,
        family: String,
        family_name: String,
        order: Vec<f64>,
        ordered_text: String,
    }
    let mut items: Vec<Item> = Vec::new();
    for c in configs {
        let label = display_label(e, c, exclude);
        if items.iter().any(|i| i.label == label) {
            continue;
        }
        let (cat, ord) = varying(e, c, exclude);
        let family_name = cat
            .iter()
            .map(|(p, v)| param_text(p, v))
            .collect::<Vec<_>>()
            .join(", ");
        let family = cat
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect::<Vec<_>>()
            .join(";");
        items.push(Item {
            label,
            family,
            family_name,
            order: ord.iter().filter_map(|(_, v)| v.as_f64()).collect(),
            ordered_text: ord
                .iter()
                .map(|(p, v)| param_text(p, v))
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let mut families: Vec<String> = Vec::new();
    for i in &items {
        if !families.contains(&i.family) {
            families.push(i.family.clone());
        }
    }
    let any_ordered = items.iter().any(|i| !i.order.is_empty());
    items
        .iter()
        .map(|i| {
            let f = families.iter().position(|x| *x == i.family).unwrap_or(0);
            let colour = if any_ordered {
                let mut ranks: Vec<&Vec<f64>> = items
                    .iter()
                    .filter(|j| j.family == i.family)
                    .map(|j| &j.order)
                    .collect();
                ranks.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
                ranks.dedup();
                let r = ranks.iter().position(|o| **o == i.order).unwrap_or(0);
                palette::ordered(f, r, ranks.len())
            } else {
                palette::categorical(f).to_string()
            };
            let direct = if !i.ordered_text.is_empty() {
                i.ordered_text.clone()
            } else {
                i.family_name.clone()
            };
            (
                i.label.clone(),
                LegendEntry {
                    label: i.label.clone(),
                    style: LineStyle {
                        colour,
                        dash: palette::dash(f),
                    },
                    direct,
                },
            )
        })
        .collect()
}

/// A curve's mean line and band as a series of legend entry `key`.
pub(crate) fn series_of(cv: &Curve, key: usize) -> Series {
    Series {
        key,
        points: cv
            .x
            .iter()
            .zip(&cv.mean)
            .map(|(&x, &y)| (x as f64, y))
            .collect(),
        band: cv
            .x
            .iter()
            .zip(cv.ci_low.iter().zip(&cv.ci_high))
            .filter_map(|(&x, (lo, hi))| Some((x as f64, (*lo)?, (*hi)?)))
            .collect(),
    }
}

/// The learning-curve chart of one figure spec, and whether its bands are wide.
fn curve_chart(e: &ExperimentResult, f: &FigureSpec, id: &str) -> Option<Chart> {
    let selected: Vec<&ConfigResult> = e
        .configs
        .iter()
        .filter(|c| check_form::matches(&c.params, &f.filter))
        .filter(|c| curve_of(c, f).is_some())
        .collect();
    if selected.is_empty() {
        return None;
    }
    let mut exclude: Vec<String> = f.filter.keys().cloned().collect();
    if let Some(facet) = &f.facet {
        exclude.push(facet.clone());
    }
    // Panels by facet value, in order of first appearance.
    let mut panels: Vec<(Option<Value>, Vec<&ConfigResult>)> = Vec::new();
    for c in &selected {
        let key = f
            .facet
            .as_ref()
            .map(|k| c.params.get(k).cloned().unwrap_or(Value::Null));
        match panels.iter_mut().find(|(k, _)| match (k, &key) {
            (Some(a), Some(b)) => check_form::same_value(a, b),
            (None, None) => true,
            _ => false,
        }) {
            Some((_, v)) => v.push(c),
            None => panels.push((key, vec![c])),
        }
    }
    let legend = legend_of(e, &selected, &exclude);
    let mut out_panels = Vec::new();
    for (key, configs) in &panels {
        let mut p = Panel {
            title: match (&f.facet, key) {
                (Some(facet), Some(v)) if facet == "repetitions" => {
                    format!("{} repetitions", fmt_value(v))
                }
                (Some(facet), Some(v)) => format!("{} = {}", short_param(facet), fmt_value(v)),
                _ => String::new(),
            },
            ..Default::default()
        };
        let mut opt: Vec<f64> = Vec::new();
        for c in configs {
            let label = display_label(e, c, &exclude);
            let k = legend.iter().position(|(l, _)| *l == label).unwrap_or(0);
            let Some(cv) = curve_of(c, f) else {
                continue;
            };
            p.series.push(series_of(cv, k));
            if f.metric == CurveMetric::Reward
                && let Some(d) = &c.dp_reference
                && !opt.contains(&d.avg_reward_per_step)
            {
                opt.push(d.avg_reward_per_step);
            }
        }
        p.hlines = opt
            .iter()
            .map(|v| (*v, format!("DP optimum {}", super::f3(*v))))
            .collect();
        if against_timesteps(f.metric) {
            let mut steps: Vec<u64> = configs.iter().flat_map(|c| change_steps(c)).collect();
            steps.sort_unstable();
            steps.dedup();
            // The curves' x is the step count after the step: a change after `t` steps
            // falls between points t and t + 1.
            p.vlines = steps
                .into_iter()
                .map(|t| (t as f64 + 0.5, format!("map changes ({t})")))
                .collect();
        }
        out_panels.push(p);
    }
    let per_episode = selected
        .iter()
        .filter_map(|c| curve_of(c, f)?.indicator.as_ref())
        .any(|i| i.per == crate::run::indicator::Per::Episode);
    let indicator_y = format!(
        "fraction: {}",
        f.indicator.as_deref().unwrap_or("indicator")
    );
    let (x_label, y_label) = match f.metric {
        CurveMetric::Reward => ("timestep", "reward per timestep"),
        CurveMetric::Episodes => ("timestep", "episodes completed"),
        CurveMetric::Return => ("episode", "return per episode"),
        CurveMetric::Indicator if per_episode => ("episode", indicator_y.as_str()),
        CurveMetric::Indicator => ("timestep", indicator_y.as_str()),
        CurveMetric::RmsError => ("episode", "RMS error (non-terminal states)"),
        CurveMetric::EpisodeLength => ("episode", "steps per episode"),
        CurveMetric::CumulativeReward => ("timestep", "cumulative reward"),
    };
    let title = f.title.clone().unwrap_or_else(|| match f.metric {
        CurveMetric::Reward => format!("{}: learning curves", e.title),
        CurveMetric::Episodes => format!("{}: episodes completed", e.title),
        CurveMetric::Return => format!("{}: return per episode", e.title),
        CurveMetric::RmsError => format!("{}: RMS error", e.title),
        CurveMetric::EpisodeLength => format!("{}: steps per episode", e.title),
        CurveMetric::CumulativeReward => format!("{}: cumulative reward", e.title),
        CurveMetric::Indicator => format!(
            "{}: {}",
            e.title,
            f.indicator.as_deref().unwrap_or("indicator")
        ),
    });
    Some(Chart {
        id: id.to_string(),
        title,
        x_label: x_label.into(),
        y_label: y_label.into(),
        legend: legend.into_iter().map(|(_, l)| l).collect(),
        panels: out_panels,
        ..Chart::default()
    })
}

/// Whether a figure of `metric` has timesteps on its x axis (where the environment's
/// changes are marked).
fn against_timesteps(metric: CurveMetric) -> bool {
    matches!(
        metric,
        CurveMetric::Reward | CurveMetric::Episodes | CurveMetric::CumulativeReward
    )
}

/// The real steps after which a configuration's environment changes (`grid_map`'s
/// `changes`, read from its parameters).
fn change_steps(c: &ConfigResult) -> Vec<u64> {
    c.params
        .get("environment.changes")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|ch| ch.get("at_step")?.as_u64())
                .collect()
        })
        .unwrap_or_default()
}

/// Whether a chart has bands wider than a fifth of its y-range (as drawn: outlines).
pub(crate) fn wide_bands(c: &Chart) -> bool {
    let r = svg::line_chart::chart_y_range(c);
    let span = (r.hi - r.lo).max(1e-12);
    c.panels.iter().flat_map(|p| &p.series).any(|se| {
        let mut w: Vec<f64> = se.band.iter().map(|b| (b.2 - b.1).min(span)).collect();
        if w.is_empty() {
            return false;
        }
        w.sort_by(f64::total_cmp);
        w[w.len() / 2] > 0.2 * span
    })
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
