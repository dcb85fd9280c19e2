//! Learning-curve charts: one figure spec's configurations selected, grouped into
//! panels by its facet, their curves as series with DP-optimum and map-change reference
//! lines, the axis labels and title by metric; and whether the bands are wide.

use super::super::labels::{display_label, fmt_value, short_param};
use super::legend::legend_of;
use crate::analysis::{ConfigResult, Curve, ExperimentResult};
use crate::report::svg::{self, Chart, Panel, Series};
use crate::suite::check_form;
use crate::suite::model::{CurveMetric, FigureSpec};
use serde_json::Value;

/// The curve a figure plots: by metric, and for indicators by name.
fn curve_of<'c>(c: &'c ConfigResult, f: &FigureSpec) -> Option<&'c Curve> {
    c.curves.iter().find(|k| {
        k.metric == f.metric
            && (f.metric != CurveMetric::Indicator
                || k.indicator.as_ref().map(|i| &i.name) == f.indicator.as_ref())
    })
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

/// The learning-curve chart of one figure spec (`None` when no configuration has the
/// curve); [`wide_bands`] says whether its bands are wide.
pub(super) fn curve_chart(e: &ExperimentResult, f: &FigureSpec, id: &str) -> Option<Chart> {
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
            .map(|v| (*v, format!("DP optimum {}", super::super::f3(*v))))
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
