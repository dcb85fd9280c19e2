//! The report's "Across environments" table: for each group of configurations that differ
//! only in their environment, the mean over environments of each environment's mean and
//! the IQM of every repetition pooled, with stratified bootstrap intervals
//! ([`crate::analysis::aggregate`]).
//!
//! [`experiment`] gives the `e.aggregates` object of the template context (rendered by
//! `_aggregates.md.tera` and `_aggregates.html.tera`); `null` without aggregates.

use crate::analysis::ExperimentResult;
use crate::report::view::f3;
use crate::report::view::labels::display_label;
use crate::report::view::markdown::md_text;
use serde_json::{Value, json};

fn ci(c: Option<[f64; 2]>) -> String {
    match c {
        Some([lo, hi]) => format!("[{}, {}]", f3(lo), f3(hi)),
        None => "n/a".to_string(),
    }
}

/// The `e.aggregates` context of one experiment (`null` without aggregates).
pub fn experiment(e: &ExperimentResult, resamples: u32) -> Value {
    if e.aggregates.is_empty() {
        return Value::Null;
    }
    let mut exclude: Vec<String> = e
        .swept
        .iter()
        .filter(|s| *s == "environment" || s.starts_with("environment."))
        .cloned()
        .collect();
    exclude.push("environment".into());
    let rows: Vec<Value> = e
        .aggregates
        .iter()
        .map(|a| {
            let label = a
                .configs
                .first()
                .and_then(|id| e.configs.iter().find(|c| c.id == *id))
                .map(|c| display_label(e, c, &exclude))
                .unwrap_or_default();
            let envs = a.environments.join(", ");
            json!({
                "label": label,
                "label_md": md_text(&label),
                "environments": envs,
                "environments_md": md_text(&envs),
                "mean": f3(a.mean),
                "mean_ci": ci(a.mean_ci95),
                "iqm": a.iqm.map(f3).unwrap_or_else(|| "—".into()),
                "iqm_ci": ci(a.iqm_ci95),
            })
        })
        .collect();
    let metric = e.aggregates[0].metric.clone();
    let words = if metric == "return_final_mean" {
        "return per episode over the final episodes"
    } else {
        "final mean reward per timestep"
    };
    json!({
        "metric": metric,
        "text": format!(
            "Across environments: for each setting run on several environments, the mean over environments of each environment's mean of the {words} (every environment weighs the same), and the interquartile mean of every repetition of every environment pooled; 95% stratified percentile bootstrap intervals ({resamples} resamples, repetitions resampled within each environment). Scores are not normalised: an environment with larger rewards weighs more."
        ),
        "rows": rows,
    })
}
