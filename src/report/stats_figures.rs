//! The statistics figures of an experiment: performance profiles (for each threshold,
//! the fraction of repetitions whose summary metric exceeds it) and sensitivity figures
//! (the summary metric with its interval against a swept numeric parameter).

use super::stats_view::{experiment_metric, metric_words, ranked};
use crate::analysis::{ConfigResult, ExperimentResult, Metrics};
use crate::report::svg::{self, Chart, Panel, Series};
use crate::report::svg::{LegendEntry, LineStyle, palette};
use crate::report::view::labels::{fmt_value, short_param};
use crate::report::view::{Figure, FigureKind};
use crate::suite::check_form;
use crate::suite::model::FigureSpec;

/// The `i`-th entry of a statistics figure's legend: categorical colours and dashes.
pub(crate) fn legend_entry(label: String, i: usize) -> LegendEntry {
    LegendEntry {
        label,
        style: LineStyle {
            colour: palette::categorical(i).to_string(),
            dash: palette::dash(i),
        },
        direct: String::new(),
    }
}

/// The statistics figure of spec `f` (number `k` in the experiment): a performance
/// profile or a sensitivity figure.
pub fn stats_figure(e: &ExperimentResult, f: &FigureSpec, k: usize) -> Option<Figure> {
    if f.performance_profile {
        profile_figure(e, f, k)
    } else {
        sensitivity_figure(e, f, k)
    }
}

/// The per-repetition values of the ranked metric.
fn ranked_samples<'a>(m: &'a Metrics, metric: &str) -> &'a [f64] {
    if metric == "return_final_mean" && m.returns.is_some() {
        &m.per_repetition.return_final
    } else {
        &m.per_repetition.final_
    }
}

/// A performance profile: the fraction of each configuration's repetitions whose ranked
/// metric exceeds each threshold, at 101 thresholds spanning every value.
fn profile_figure(e: &ExperimentResult, f: &FigureSpec, k: usize) -> Option<Figure> {
    let metric = experiment_metric(e);
    let chosen: Vec<&ConfigResult> = e
        .configs
        .iter()
        .filter(|c| c.metrics.is_some())
        .filter(|c| check_form::matches(&c.params, &f.filter))
        .collect();
    let most = chosen.iter().map(|c| c.repetitions).max()?;
    let chosen: Vec<&ConfigResult> = chosen
        .into_iter()
        .filter(|c| c.repetitions == most)
        .collect();
    let all: Vec<f64> = chosen
        .iter()
        .flat_map(|c| {
            ranked_samples(c.metrics.as_ref().unwrap(), &metric)
                .iter()
                .copied()
        })
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    let taus: Vec<f64> = (0..=100).map(|i| lo + span * i as f64 / 100.0).collect();
    let mut legend = Vec::new();
    let mut series = Vec::new();
    for c in &chosen {
        let xs = ranked_samples(c.metrics.as_ref().unwrap(), &metric);
        legend.push(legend_entry(
            crate::report::view::labels::display_label(e, c, &[]),
            legend.len(),
        ));
        let n = xs.len().max(1) as f64;
        series.push(Series {
            key: legend.len() - 1,
            points: taus
                .iter()
                .map(|&t| (t, xs.iter().filter(|&&v| v > t).count() as f64 / n))
                .collect(),
            band: Vec::new(),
        });
    }
    let title = f
        .title
        .clone()
        .unwrap_or_else(|| format!("{}: performance profile", e.title));
    let chart = Chart {
        id: format!("{}-{}", e.id, k + 1),
        title: title.clone(),
        x_label: format!("threshold on the {}", metric_words(&metric)),
        y_label: "fraction of repetitions above".to_string(),
        legend,
        panels: vec![Panel {
            title: String::new(),
            series,
            hlines: Vec::new(),
            vlines: Vec::new(),
        }],
        note: format!("{most} repetitions per configuration"),
        ..Chart::default()
    };
    Some(chart_figure(e, k, title, &chart))
}

/// The sensitivity figure of spec `f` (number `k` in the experiment), or `None` when no
/// configuration has a numeric value of the parameter.
fn sensitivity_figure(e: &ExperimentResult, f: &FigureSpec, k: usize) -> Option<Figure> {
    let param = f.sensitivity.as_ref()?;
    let metric = experiment_metric(e);
    let selected: Vec<(&ConfigResult, f64, f64, Option<[f64; 2]>)> = e
        .configs
        .iter()
        .filter(|c| check_form::matches(&c.params, &f.filter))
        .filter_map(|c| {
            let x = c.params.get(param)?.as_f64()?;
            let (y, yci) = ranked(c.metrics.as_ref()?, &metric);
            Some((c, x, y, yci))
        })
        .collect();
    if selected.is_empty() {
        return None;
    }
    // A log axis for a geometric sweep (positive values spanning a factor of 8 or more,
    // as epsilon 0.01, 0.05, 0.2), ticked at the swept values; else a linear one.
    let mut values: Vec<f64> = selected.iter().map(|s| s.1).collect();
    values.sort_by(f64::total_cmp);
    values.dedup();
    let (lo, hi) = (values[0], values[values.len() - 1]);
    let log = lo > 0.0 && f.log_scale.unwrap_or(hi / lo >= 8.0);
    let tx = |x: f64| if log { x.log10() } else { x };
    let x_ticks: Vec<(f64, String)> = if log {
        values
            .iter()
            .map(|&v| {
                // The value as the suite wrote it (`3`, not `3.0`).
                let written = selected
                    .iter()
                    .find(|s| s.1 == v)
                    .and_then(|s| s.0.params.get(param))
                    .map_or_else(|| v.to_string(), fmt_value);
                (tx(v), written)
            })
            .collect()
    } else {
        Vec::new()
    };
    // Lines: one per combination of the other swept parameters (and filter-free keys).
    let others: Vec<&String> = e
        .swept
        .iter()
        .filter(|p| *p != param && !f.filter.contains_key(*p))
        .collect();
    let mut legend: Vec<LegendEntry> = Vec::new();
    let mut series: Vec<Series> = Vec::new();
    for (c, x, y, yci) in &selected {
        let key: Vec<String> = others
            .iter()
            .filter_map(|p| {
                let v = c.params.get(*p)?;
                Some(if p.ends_with(".kind") {
                    fmt_value(v)
                } else {
                    format!("{}={}", short_param(p), fmt_value(v))
                })
            })
            .collect();
        let name = if key.is_empty() {
            "all".to_string()
        } else {
            key.join(", ")
        };
        let idx = match legend.iter().position(|l| l.label == name) {
            Some(i) => i,
            None => {
                legend.push(legend_entry(name, legend.len()));
                series.push(Series {
                    key: legend.len() - 1,
                    points: Vec::new(),
                    band: Vec::new(),
                });
                legend.len() - 1
            }
        };
        let s = &mut series[idx];
        s.points.push((tx(*x), *y));
        if let Some([l, h]) = yci {
            s.band.push((tx(*x), *l, *h));
        }
    }
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
        s.band.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let title = f
        .title
        .clone()
        .unwrap_or_else(|| format!("{}: sensitivity to {}", e.title, short_param(param)));
    let chart = Chart {
        id: format!("{}-{}", e.id, k + 1),
        title: title.clone(),
        x_label: if log {
            format!("{param} (log scale)")
        } else {
            param.clone()
        },
        y_label: metric_words(&metric).to_string(),
        legend,
        panels: vec![Panel {
            title: String::new(),
            series,
            hlines: Vec::new(),
            vlines: Vec::new(),
        }],
        note: "points: mean over repetitions; band: 95% CI of the mean".to_string(),
        x_ticks,
        markers: true,
    };
    Some(chart_figure(e, k, title, &chart))
}

/// The `k`-th figure of experiment `e`: a statistics chart, listed with the curves.
fn chart_figure(e: &ExperimentResult, k: usize, title: String, chart: &Chart) -> Figure {
    Figure {
        path: format!("figures/{}-{}.svg", e.id, k + 1),
        title,
        svg: svg::line_chart(chart),
        dp_config: None,
        metric: None,
        dp_line: false,
        few_reps: false,
        kind: FigureKind::Curves,
    }
}
