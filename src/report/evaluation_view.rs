//! The report's "Evaluation" section of a tune-then-evaluate experiment: which
//! configuration was selected and by what, its metrics with intervals on the tuning
//! repetitions beside those on the fresh ones, and the plain statement that the former
//! are optimistically biased by the selection while the latter are not.
//!
//! [`experiment`] gives the `e.evaluation` object of the template context (rendered by
//! `_evaluation.md.tera` and `_evaluation.html.tera`); `null` without an evaluation stage.

use crate::analysis::evaluation::Evaluation;
use crate::analysis::{ConfigResult, ExperimentResult};
use crate::report::stats_figures::legend_entry;
use crate::report::stats_view::{LABEL_END, LABEL_START, unmark};
use crate::report::svg::{self, Chart, LegendEntry, Panel};
use crate::report::view::f3;
use crate::report::view::figures::{Figure, FigureKind, series_of, wide_bands};
use crate::report::view::markdown::{inline_md_html, md_text};
use crate::suite::model::CurveMetric;
use serde_json::{Value, json};

/// The selected configuration on its tuning repetitions and its fresh ones, when both
/// have results.
fn selected_pair(e: &ExperimentResult) -> Option<(&ConfigResult, &ConfigResult)> {
    let ev = e.evaluation.as_ref()?;
    let id = ev.selected.as_ref()?;
    let tuning = e.configs.iter().find(|c| c.id == *id)?;
    Some((tuning, ev.result.as_ref()?))
}

/// The Evaluation section's figure: the selected configuration's learning curve (return
/// per episode for episode budgets) on the tuning repetitions and on the fresh ones,
/// each with its band, so the selection's optimism can be seen as well as read.
pub fn evaluation_figure(e: &ExperimentResult) -> Option<Figure> {
    let (tuning, fresh) = selected_pair(e)?;
    // With one candidate nothing was selected: the fresh repetitions are more of the same.
    let selected = e.evaluation.as_ref().is_some_and(|ev| ev.candidates > 1);
    let metric = if fresh.curves.iter().any(|c| c.metric == CurveMetric::Return) {
        CurveMetric::Return
    } else {
        CurveMetric::Reward
    };
    let curve = |c: &'_ ConfigResult| c.curves.iter().find(|k| k.metric == metric).cloned();
    let (t, f) = (curve(tuning)?, curve(fresh)?);
    let entry = |i: usize, label: String, direct: &str| LegendEntry {
        direct: direct.into(),
        ..legend_entry(label, i)
    };
    let id = format!("{}-evaluation", e.id);
    let label = super::view::labels::display_label(e, tuning, &[]);
    let mut panel = Panel {
        series: vec![series_of(&t, 0), series_of(&f, 1)],
        ..Default::default()
    };
    if metric == CurveMetric::Reward
        && let Some(d) = &tuning.dp_reference
    {
        let v = d.avg_reward_per_step;
        panel.hlines.push((v, format!("DP optimum {}", f3(v))));
    }
    let chart = Chart {
        id: id.clone(),
        title: format!("{label}: tuning against fresh repetitions"),
        x_label: if metric == CurveMetric::Return {
            "episode"
        } else {
            "timestep"
        }
        .into(),
        y_label: if metric == CurveMetric::Return {
            "return per episode"
        } else {
            "reward per timestep"
        }
        .into(),
        legend: vec![
            entry(
                0,
                if selected {
                    format!(
                        "tuning: {} repetitions (selected on these)",
                        tuning.repetitions
                    )
                } else {
                    format!("tuning: {} repetitions", tuning.repetitions)
                },
                "tuning",
            ),
            entry(
                1,
                format!("evaluation: {} fresh repetitions", fresh.repetitions),
                "evaluation",
            ),
        ],
        panels: vec![panel],
        ..Chart::default()
    };
    Some(Figure {
        path: format!("figures/{id}.svg"),
        title: chart.title.clone(),
        svg: svg::line_chart(&chart),
        kind: FigureKind::Evaluation,
        dp_config: None,
        metric: Some(metric),
        dp_line: chart.panels.iter().any(|p| !p.hlines.is_empty()),
        few_reps: wide_bands(&chart),
    })
}

/// A metric in words.
fn words(metric: &str) -> &'static str {
    match metric {
        "final_mean" => "final mean reward per timestep",
        "final_median" => "median of the final mean reward per timestep",
        "final_iqm" => "interquartile mean of the final mean reward per timestep",
        "auc_mean" => "mean reward per timestep over the whole budget",
        "return_final_mean" => "return per episode over the final episodes",
        "return_final_median" => "median return per episode over the final episodes",
        "return_final_iqm" => {
            "interquartile mean of the return per episode over the final episodes"
        }
        "return_mean" => "return per episode over all episodes",
        "episodes_mean" => "episodes completed per repetition",
        _ => "selection metric",
    }
}

/// The value and interval of `metric` of a configuration (`None` without a value).
fn value(c: &ConfigResult, metric: &str) -> Option<(f64, Option<[f64; 2]>)> {
    let m = c.metrics.as_ref()?;
    let r = m.returns.as_ref();
    let v = crate::analysis::checks::metric(c, metric)?;
    let ci = match metric {
        "final_mean" => m.final_ci95,
        "auc_mean" => m.auc_ci95,
        "episodes_mean" => m.episodes_ci95,
        "return_final_mean" => r.and_then(|r| r.final_ci95),
        "return_mean" => r.and_then(|r| r.ci95),
        _ => None,
    };
    Some((v, ci))
}

fn ci_text(ci: Option<[f64; 2]>, has_value: bool) -> String {
    match ci {
        Some([lo, hi]) => format!("[{}, {}]", f3(lo), f3(hi)),
        None if has_value => "—".into(),
        None => String::new(),
    }
}

/// The rows of the comparison table: the selection metric first, then the summary
/// metrics the configuration has.
fn rows(
    ev: &Evaluation,
    tuning: Option<&ConfigResult>,
    fresh: Option<&ConfigResult>,
) -> Vec<Value> {
    let episodes = tuning
        .and_then(|c| c.metrics.as_ref())
        .is_some_and(|m| m.returns.is_some());
    let mut metrics: Vec<&str> = vec![ev.select_by.as_str()];
    let more: &[&str] = if episodes {
        &[
            "return_final_mean",
            "return_mean",
            "final_mean",
            "auc_mean",
            "episodes_mean",
        ]
    } else {
        &["final_mean", "auc_mean", "episodes_mean"]
    };
    for m in more {
        if !metrics.contains(m) {
            metrics.push(m);
        }
    }
    metrics
        .into_iter()
        .map(|m| {
            let t = tuning.and_then(|c| value(c, m));
            let f = fresh.and_then(|c| value(c, m));
            json!({
                "metric": m,
                "selected_by": m == ev.select_by,
                "words": words(m),
                "tuning": t.map(|v| f3(v.0)).unwrap_or_else(|| "—".into()),
                "tuning_ci": ci_text(t.and_then(|v| v.1), t.is_some()),
                "evaluation": f.map(|v| f3(v.0)).unwrap_or_else(|| "—".into()),
                "evaluation_ci": ci_text(f.and_then(|v| v.1), f.is_some()),
            })
        })
        .collect()
}

/// The `e.evaluation` context of one experiment (`null` without an evaluation stage);
/// `figs` are the experiment's figures (its Evaluation figure among them).
pub fn experiment(e: &ExperimentResult, figs: &[Figure]) -> Value {
    let Some(ev) = &e.evaluation else {
        return Value::Null;
    };
    let tuning = ev
        .selected
        .as_ref()
        .and_then(|id| e.configs.iter().find(|c| c.id == *id));
    let fresh = ev.result.as_ref();
    let tuning_reps = tuning.map(|c| c.repetitions).unwrap_or(0);
    let fresh_reps = fresh.map(|c| c.repetitions).unwrap_or(0);
    // The selected configuration as the report's tables name it (`Q-learning, α = 0.4`).
    let label = tuning
        .map(|c| super::view::labels::display_label(e, c, &[]))
        .unwrap_or_else(|| ev.label.clone());
    let marked = format!("{LABEL_START}{label}{LABEL_END}");
    let learners = e.configs.iter().filter(|c| c.metrics.is_some()).count();
    let mut text = match (&ev.selected, ev.candidates) {
        (None, _) => String::new(),
        (Some(_), 1) => format!(
            "Tune, then evaluate: **{marked}** is the only candidate, so nothing was selected; it was run on {} fresh repetitions whose seeds are disjoint from every tuning seed.",
            ev.repetitions
        ),
        (Some(_), n) => format!(
            "Tune, then evaluate: **{marked}** was selected as the highest {} on the tuning repetitions ({tuning_reps} each) among {n} configurations{}, then run on {} fresh repetitions whose seeds are disjoint from every tuning seed.",
            words(&ev.select_by),
            if learners > n as usize {
                " (those with the most repetitions)"
            } else {
                ""
            },
            ev.repetitions
        ),
    };
    let caveat = match (&ev.selected, ev.candidates) {
        (None, _) => String::new(),
        (Some(_), 1) => "With a single candidate the tuning figures carry no selection bias; the evaluation figures are further independent repetitions.".to_string(),
        (Some(_), _) => "The tuning figures of the selected configuration are optimistically biased: it was judged on the same repetitions that selected it. The evaluation figures, on fresh seeds, are not.".to_string(),
    };
    if let Some(n) = &ev.note {
        if !text.is_empty() {
            text.push(' ');
        }
        let mut n = n.clone();
        if let Some(f) = fresh.and_then(|c| c.failure.as_ref()) {
            // The agent's message is marked like a label: escaped in Markdown.
            n.push_str(&format!(
                " (repetition {}, step {}: {LABEL_START}{}{LABEL_END})",
                f.repetition, f.step, f.message
            ));
        }
        text.push_str(&format!("*Note:* {n}."));
    }
    let plain = unmark(&text, |l| l.to_string());
    json!({
        "text": plain,
        "text_md": unmark(&text, md_text),
        "text_html": inline_md_html(&plain),
        "caveat": caveat,
        "label": label,
        "label_md": md_text(&label),
        "select_by": ev.select_by,
        "tuning_repetitions": tuning_reps,
        "evaluation_repetitions": fresh_reps,
        "rows": if fresh.is_some() && ev.selected.is_some() { rows(ev, tuning, fresh) } else { Vec::new() },
        "figure": figs.iter().find(|f| f.kind == FigureKind::Evaluation).map(|f| json!({
            "path": f.path,
            "title": f.title,
            "title_md": md_text(&f.title),
            "svg": f.svg,
        })),
    })
}
