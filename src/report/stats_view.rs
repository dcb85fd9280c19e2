//! The report's statistics: the honest ranking (the best against every other, Holm-corrected,
//! tied for best, probability of improvement), returns per episode for episode budgets,
//! the interval method in words, and sensitivity figures (the summary metric with its
//! interval against a swept numeric parameter).
//!
//! [`experiment`] gives the `e.stats` object of the template context (rendered by
//! `_rankings.md.tera` and `_rankings.html.tera`); the statistics figures are in
//! [`crate::report::stats_figures`].

use crate::analysis::ranking::ranked_metric;
use crate::analysis::{ConfigResult, ExperimentResult, Metrics, Results};
use crate::report::view::f3;
use crate::report::view::labels::display_label;
use crate::suite::model::{BootstrapMethod, IntervalMethod, StatisticsOptions};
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
pub(crate) fn ranked(m: &Metrics, metric: &str) -> (f64, Option<[f64; 2]>) {
    match (metric, &m.returns) {
        ("rms_error_mean", _) if m.rms.is_some() => {
            let r = m.rms.as_ref().map(|r| (r.mean, r.ci95));
            r.unwrap_or((m.final_mean, m.final_ci95))
        }
        ("return_final_mean", Some(r)) => (r.final_mean, r.final_ci95),
        _ => (m.final_mean, m.final_ci95),
    }
}

pub(crate) fn metric_words(metric: &str) -> &'static str {
    if metric == "rms_error_mean" {
        "RMS error averaged over episodes"
    } else if metric == "return_final_mean" {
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
    let label = |id: &str| {
        by_id(id)
            .map(|c| display_label(e, c, &[]))
            .unwrap_or_default()
    };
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
        let paired = r.comparisons.iter().filter(|c| c.test == "paired").count();
        let test = if paired == 0 {
            "Welch's t-test"
        } else if paired == r.comparisons.len() {
            "the paired t-test: the configurations share their problems, repetition by repetition"
        } else {
            "the paired t-test where the configurations share their problems, Welch's otherwise"
        };
        if r.comparisons.is_empty() {
            text.push_str(
                " There is no other configuration with as many repetitions to compare it with.",
            );
        } else if r.tied_for_best.len() == 1 {
            text.push_str(&format!(
                " It is significantly better than each of the other {} configurations with as many repetitions ({test}; Holm-corrected p < 0.05 for all {} comparisons), so it is the best.",
                r.comparisons.len(),
                testable
            ));
        } else {
            let others: Vec<String> = r.tied_for_best[1..]
                .iter()
                .map(|id| format!("**{}**", marked(id)))
                .collect();
            text.push_str(&format!(
                " Its lead is not significant over {} ({test}; Holm-corrected over {} comparisons, p >= 0.05 or untestable): these {} configurations are **tied for best**.",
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
                    "difference": match c.difference_ci95 {
                        Some(i) => format!("{} {}", f3(c.difference), ci(Some(i))),
                        None => f3(c.difference),
                    },
                    "p": match (c.p_value, c.test.as_str()) {
                        (Some(_), "paired") => format!("{} (paired)", p_text(c.p_value)),
                        (Some(_), _) => format!("{} (Welch)", p_text(c.p_value)),
                        _ => p_text(c.p_value),
                    },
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
                "label": display_label(e, c, &[]),
                "label_md": crate::report::view::markdown::md_text(&display_label(e, c, &[])),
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
                "label": display_label(e, c, &[]),
                "label_md": crate::report::view::markdown::md_text(&display_label(e, c, &[])),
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

/// The most repetitions of any learning configuration of `e`, and whether some learning
/// configuration has fewer (the rankings compare only those with the most).
pub(crate) fn repetition_spread(e: &ExperimentResult) -> (u32, bool) {
    let reps = e
        .configs
        .iter()
        .filter(|c| c.metrics.is_some())
        .map(|c| c.repetitions);
    let most = reps.clone().max().unwrap_or(0);
    // An adaptive experiment's counts are its tests' decisions: all are ranked together.
    (most, e.adaptive.is_none() && reps.clone().any(|n| n < most))
}

fn ranking_criterion_note(e: &ExperimentResult) -> String {
    let (most, fewer) = repetition_spread(e);
    if fewer {
        format!(
            "among the configurations with {most} repetitions; those with fewer are ranked after them and not compared, their means being too uncertain"
        )
    } else if crate::suite::check_form::lower_is_better(&experiment_metric(e)) {
        "lowest first".into()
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

pub(crate) fn experiment_metric(e: &ExperimentResult) -> String {
    let ms: Vec<&Metrics> = e
        .configs
        .iter()
        .filter_map(|c| c.metrics.as_ref())
        .collect();
    ranked_metric(&ms).to_string()
}
