//! The report's statistics: the honest ranking (the best against every other, Holm-corrected,
//! tied for best, probability of improvement), returns per episode for episode budgets,
//! the interval method in words, and sensitivity figures (the summary metric with its
//! interval against a swept numeric parameter).
//!
//! [`experiment`] gives the `e.stats` object of the template context (rendered by
//! `_rankings.md.tera` and `_rankings.html.tera`); [`sensitivity_figure`] draws one figure.

use crate::analysis::ranking::ranked_metric;
use crate::analysis::{ConfigResult, ExperimentResult, Metrics, Results};
use crate::report::svg::{self, Chart, Panel, Series};
use crate::report::svg::{LegendEntry, LineStyle, palette};
use crate::report::view::labels::{fmt_value, short_param};
use crate::report::view::{Figure, FigureKind, f3};
use crate::suite::check_form;
use crate::suite::model::{BootstrapMethod, FigureSpec, IntervalMethod, StatisticsOptions};
use serde_json::{Value, json};

/// The interval method in words.
pub fn intervals_words(s: &StatisticsOptions) -> String {
    match s.interval {
        IntervalMethod::StudentT => {
            "95% Student-t confidence intervals across repetitions".to_string()
        }
        IntervalMethod::Bootstrap => format!(
            "95% {} bootstrap confidence intervals across repetitions ({} resamples; the generator is derived from the suite seed, so the intervals are reproducible)",
            match s.bootstrap {
                BootstrapMethod::Bca => "bias-corrected and accelerated (BCa)",
                BootstrapMethod::Percentile => "percentile",
            },
            s.resamples
        ),
    }
}

fn ci(c: Option<[f64; 2]>) -> String {
    match c {
        Some([lo, hi]) => format!("[{}, {}]", f3(lo), f3(hi)),
        None => "n/a".to_string(),
    }
}

fn p_text(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 0.0001 => "< 0.0001".into(),
        Some(p) => format!("{p:.4}"),
        None => "—".into(),
    }
}

fn opt3(v: Option<f64>) -> String {
    v.map(f3).unwrap_or_else(|| "—".into())
}

/// The ranked metric's value and interval of a configuration.
fn ranked(m: &Metrics, metric: &str) -> (f64, Option<[f64; 2]>) {
    match (metric, &m.returns) {
        ("return_final_mean", Some(r)) => (r.final_mean, r.final_ci95),
        _ => (m.final_mean, m.final_ci95),
    }
}

fn metric_words(metric: &str) -> &'static str {
    if metric == "return_final_mean" {
        "return per episode over the final episodes"
    } else {
        "final mean reward per timestep"
    }
}

/// Marks around a configuration label inside a generated sentence, so each output
/// format can escape or style the label (and only it) afterwards with [`unmark`].
pub(crate) const LABEL_START: char = '\u{1}';
pub(crate) const LABEL_END: char = '\u{2}';

/// `s` with every marked label replaced by `f(label)`.
pub(crate) fn unmark(s: &str, f: impl Fn(&str) -> String) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find(LABEL_START) {
        out.push_str(&rest[..i]);
        let after = &rest[i + LABEL_START.len_utf8()..];
        let j = after.find(LABEL_END).unwrap_or(after.len());
        out.push_str(&f(&after[..j]));
        rest = after.get(j + LABEL_END.len_utf8()..).unwrap_or("");
    }
    out.push_str(rest);
    out
}

/// The `e.stats` context of one experiment.
pub fn experiment(results: &Results, e: &ExperimentResult) -> Value {
    let by_id = |id: &str| e.configs.iter().find(|c| c.id == id);
    let label = |id: &str| by_id(id).map(|c| c.label.clone()).unwrap_or_default();
    // Labels in the ranking's sentence are marked, so that the Markdown version can
    // escape them (they come from the suite) while the sentence's own markup stays.
    let marked = |id: &str| format!("{LABEL_START}{}{LABEL_END}", label(id));
    let mut ranking = Value::Null;
    if let Some(r) = &e.ranking {
        let metric = if r.metric.is_empty() {
            "final_mean"
        } else {
            r.metric.as_str()
        };
        let best = by_id(&r.best).and_then(|c| c.metrics.as_ref());
        let (bv, bci) = best.map(|m| ranked(m, metric)).unwrap_or((0.0, None));
        let mut text = format!(
            "Ranked by {} ({}). Highest: **{}**, {} {}.",
            metric_words(metric),
            ranking_criterion_note(e),
            marked(&r.best),
            f3(bv),
            ci(bci)
        );
        let testable = r.comparisons.iter().filter(|c| c.p_holm.is_some()).count();
        if r.comparisons.is_empty() {
            text.push_str(
                " There is no other configuration with as many repetitions to compare it with.",
            );
        } else if r.tied_for_best.len() == 1 {
            text.push_str(&format!(
                " It is significantly better than each of the other {} configurations with as many repetitions (Welch's t-test, Holm-corrected p < 0.05 for all {} comparisons), so it is the best.",
                r.comparisons.len(),
                testable
            ));
        } else {
            let others: Vec<String> = r.tied_for_best[1..]
                .iter()
                .map(|id| format!("**{}**", marked(id)))
                .collect();
            text.push_str(&format!(
                " Its lead is not significant over {} (Welch's t-test, Holm-corrected over {} comparisons, p >= 0.05 or untestable): these {} configurations are **tied for best**.",
                others.join(", "),
                testable,
                r.tied_for_best.len()
            ));
        }
        if !r.comparisons.is_empty() && e.evaluation.as_ref().is_some_and(|v| v.result.is_some()) {
            text.push_str(" The highest is selected and measured on the same repetitions, so its value is optimistic (the winner's curse); the evaluation below measures the selected configuration on fresh repetitions with new seeds, without that bias.");
        } else if !r.comparisons.is_empty() {
            text.push_str(" The highest is selected and measured on the same repetitions, so its value is optimistic (the winner's curse); only fresh repetitions with new seeds would estimate it without that bias.");
        }
        let rows: Vec<Value> = r
            .comparisons
            .iter()
            .map(|c| {
                let other = by_id(&c.config).and_then(|x| x.metrics.as_ref());
                let (v, vci) = other.map(|m| ranked(m, metric)).unwrap_or((0.0, None));
                let poi = match (
                    c.probability_of_improvement,
                    c.probability_of_improvement_ci95,
                ) {
                    (Some(p), Some(i)) => format!("{} {}", f3(p), ci(Some(i))),
                    (Some(p), None) => f3(p),
                    _ => "—".into(),
                };
                json!({
                    "label": label(&c.config),
                    "label_md": crate::report::view::markdown::md_text(&label(&c.config)),
                    "value": f3(v),
                    "ci": ci(vci),
                    "difference": f3(c.difference),
                    "p": p_text(c.p_value),
                    "p_holm": p_text(c.p_holm),
                    "significant": match c.significant {
                        Some(true) => "yes",
                        Some(false) => "no (tied)",
                        None => "untestable (tied)",
                    },
                    "poi": poi,
                })
            })
            .collect();
        let plain = unmark(&text, |l| l.to_string());
        ranking = json!({
            "text": plain,
            "text_md": unmark(&text, crate::report::view::markdown::md_text),
            "text_html": crate::report::view::inline_md_html(&plain),
            "best": label(&r.best),
            "metric": metric_words(metric),
            "comparisons": rows,
        });
    }
    let returns: Vec<Value> = ordered(e)
        .into_iter()
        .filter_map(|c| {
            let m = c.metrics.as_ref()?;
            let r = m.returns.as_ref()?;
            Some(json!({
                "label": c.label,
                "label_md": crate::report::view::markdown::md_text(&c.label),
                "repetitions": c.repetitions,
                "final_episodes": r.final_episodes,
                "final": f3(r.final_mean),
                "final_ci": ci(r.final_ci95),
                "final_median": opt3(r.final_median),
                "final_iqm": opt3(r.final_iqm),
                "all": f3(r.mean),
                "all_ci": ci(r.ci95),
                "length": opt3(m.episode_length_mean),
                "length_ci": ci(m.episode_length_ci95),
                "terminated": format!("{:.1}", m.episodes_mean),
                "truncated": format!("{:.1}", m.truncated_mean),
            }))
        })
        .collect();
    let robust: Vec<Value> = ordered(e)
        .into_iter()
        .filter_map(|c| {
            let m = c.metrics.as_ref()?;
            Some(json!({
                "label": c.label,
                "label_md": crate::report::view::markdown::md_text(&c.label),
                "median": opt3(m.final_median),
                "iqm": opt3(m.final_iqm),
                "terminated": format!("{:.1}", m.episodes_mean),
                "truncated": format!("{:.1}", m.truncated_mean),
                "length": opt3(m.episode_length_mean),
            }))
        })
        .collect();
    let sensitivity = e.figures.iter().any(|f| f.sensitivity.is_some());
    let profile = e.figures.iter().any(|f| f.performance_profile);
    json!({
        "intervals": intervals_words(&results.statistics),
        "ranking": ranking,
        "returns": returns,
        "robust": if returns.is_empty() { robust } else { Vec::new() },
        "sensitivity_note": if sensitivity {
            format!("Sensitivity figures: the {} of each configuration (points, with its interval as a band) against one swept parameter; one line per combination of the other swept parameters.", metric_words(&experiment_metric(e)))
        } else { String::new() },
        "profile_note": if profile {
            format!("Performance profiles: for each threshold, the fraction of a configuration's repetitions whose {} exceeds it (the configurations with the most repetitions).", metric_words(&experiment_metric(e)))
        } else { String::new() },
    })
}

/// The `i`-th entry of a statistics figure's legend: categorical colours and dashes.
fn legend_entry(label: String, i: usize) -> LegendEntry {
    LegendEntry {
        label,
        style: LineStyle {
            colour: palette::categorical(i).to_string(),
            dash: palette::dash(i),
        },
        direct: String::new(),
    }
}

/// The most repetitions of any learning configuration of `e`, and whether some learning
/// configuration has fewer (the rankings compare only those with the most).
pub(crate) fn repetition_spread(e: &ExperimentResult) -> (u32, bool) {
    let reps = e
        .configs
        .iter()
        .filter(|c| c.metrics.is_some())
        .map(|c| c.repetitions);
    let most = reps.clone().max().unwrap_or(0);
    (most, reps.clone().any(|n| n < most))
}

fn ranking_criterion_note(e: &ExperimentResult) -> String {
    let (most, fewer) = repetition_spread(e);
    if fewer {
        format!(
            "among the configurations with {most} repetitions; those with fewer are ranked after them and not compared, their means being too uncertain"
        )
    } else {
        "highest first".into()
    }
}

/// The learning configurations in ranking order (plan order without a ranking).
fn ordered(e: &ExperimentResult) -> Vec<&ConfigResult> {
    match &e.ranking {
        Some(r) => r
            .order
            .iter()
            .filter_map(|id| e.configs.iter().find(|c| c.id == *id))
            .collect(),
        None => e.configs.iter().filter(|c| c.metrics.is_some()).collect(),
    }
}

fn experiment_metric(e: &ExperimentResult) -> String {
    let ms: Vec<&Metrics> = e
        .configs
        .iter()
        .filter_map(|c| c.metrics.as_ref())
        .collect();
    ranked_metric(&ms).to_string()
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
        legend.push(legend_entry(c.label.clone(), legend.len()));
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
    let log = lo > 0.0 && hi / lo >= 8.0;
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
