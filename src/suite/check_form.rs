//! The form of grading checks, as the suite declares them: the metric names a check can
//! read, the problems of its form, and how a selector picks configurations by their
//! parameters. Validation uses these before anything runs; [`crate::analysis::checks`]
//! evaluates checks on results with the same definitions (imports run from `analysis`
//! to `suite`, never back).

use crate::suite::model::CheckSpec;
use std::collections::BTreeMap;

/// The metrics of learning configurations.
pub const LEARNING_METRICS: [&str; 37] = [
    "final_mean",
    "final_ci95_low",
    "final_ci95_high",
    "final_median",
    "final_iqm",
    "auc_mean",
    "auc_ci95_low",
    "auc_ci95_high",
    "episodes_mean",
    "truncated_mean",
    "episode_length_mean",
    "episode_length_ci95_low",
    "episode_length_ci95_high",
    "return_final_mean",
    "return_final_ci95_low",
    "return_final_ci95_high",
    "return_final_median",
    "return_final_iqm",
    "return_mean",
    "return_ci95_low",
    "return_ci95_high",
    "gap_to_optimum",
    "greedy_terminating",
    "greedy_reward_per_step",
    "greedy_reward_per_step_ci95_low",
    "greedy_return",
    "greedy_optimal",
    "greedy_gap_to_optimum",
    "rms_error_mean",
    "rms_error_ci95_low",
    "rms_error_ci95_high",
    "rms_error_final",
    "planning_updates_mean",
    "updates_to_optimal_mean",
    "updates_to_optimal_ci95_low",
    "updates_to_optimal_ci95_high",
    "updates_to_optimal_median",
];
/// The metrics of Q-value iteration.
pub const DP_METRICS: [&str; 4] = [
    "sweeps",
    "v_start",
    "avg_reward_per_step",
    "avg_reward_per_step_rollouts",
];
/// The metrics a check can read: those of learning configurations, then those of
/// Q-value iteration.
pub const METRICS: [&str; LEARNING_METRICS.len() + DP_METRICS.len()] = {
    let mut out = [""; LEARNING_METRICS.len() + DP_METRICS.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = if i < LEARNING_METRICS.len() {
            LEARNING_METRICS[i]
        } else {
            DP_METRICS[i - LEARNING_METRICS.len()]
        };
        i += 1;
    }
    out
};
/// The metrics with per-repetition values (so `significance` can test them).
pub const TESTABLE_METRICS: [&str; 7] = [
    "final_mean",
    "auc_mean",
    "episodes_mean",
    "episode_length_mean",
    "return_final_mean",
    "return_mean",
    "rms_error_mean",
];

/// Whether lower values of metric `name` are better (the RMS errors of prediction, the
/// updates until optimal of planning learners): a
/// check's `beats` then passes when the value is lower, and rankings put the lowest first.
pub fn lower_is_better(name: &str) -> bool {
    name.starts_with("rms_error") || name.starts_with("updates_to_optimal")
}

/// Problems with a check's form that do not need results: `(field, message)`.
pub fn form_problems(c: &CheckSpec) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let kinds = [
        c.below.is_some(),
        c.above.is_some(),
        c.beats.is_some(),
        c.rollouts_agree.is_some(),
    ];
    if !kinds.iter().any(|k| *k) {
        out.push((
            String::new(),
            "a check needs `below`, `above`, `beats` or `rollouts_agree`".to_string(),
        ));
    }
    let needs_metric = c.below.is_some() || c.above.is_some() || c.beats.is_some();
    match &c.metric {
        Some(m) if !METRICS.contains(&m.as_str()) => {
            let mut msg = format!("unknown metric `{m}`");
            if let Some(s) = crate::suite::schema::did_you_mean(m, METRICS.iter().copied()) {
                msg.push_str(&format!(" (did you mean `{s}`?)"));
            }
            msg.push_str(&format!("; expected one of {}", METRICS.join(", ")));
            out.push(("metric".into(), msg));
        }
        None if needs_metric => out.push((
            "metric".into(),
            format!("missing `metric`; expected one of {}", METRICS.join(", ")),
        )),
        _ => {}
    }
    if c.stage == crate::suite::model::CheckStage::Evaluation {
        let why = "does not apply to a check of the evaluation stage, which reads the configuration the stage selected";
        if !c.config.is_empty() {
            out.push(("config".into(), format!("`config` {why}")));
        }
        if c.beats.is_some() {
            out.push(("beats".into(), format!("`beats` {why}")));
        }
        if c.rollouts_agree.is_some() {
            out.push(("rollouts_agree".into(), format!("`rollouts_agree` {why}")));
        }
        if let Some(m) = &c.metric
            && DP_METRICS.contains(&m.as_str())
            && !LEARNING_METRICS.contains(&m.as_str())
        {
            out.push((
                "metric".into(),
                format!(
                    "`{m}` is a Q-value iteration metric, but the evaluation stage learns; expected one of {}",
                    LEARNING_METRICS.join(", ")
                ),
            ));
        }
    }
    if !(c.points.is_finite() && c.points >= 0.0) {
        out.push((
            "points".into(),
            format!(
                "expected a number of points of at least 0, found {}",
                c.points
            ),
        ));
    }
    if let Some(level) = c.significance {
        if !(level > 0.0 && level <= 0.5) {
            out.push((
                "significance".into(),
                format!("expected a level in (0, 0.5], found {level}"),
            ));
        }
        if c.below.is_none() && c.above.is_none() && c.beats.is_none() {
            out.push((
                "significance".into(),
                "`significance` needs `below`, `above` or `beats`".into(),
            ));
        }
        if let Some(m) = &c.metric
            && METRICS.contains(&m.as_str())
            && !TESTABLE_METRICS.contains(&m.as_str())
        {
            out.push((
                "significance".into(),
                format!(
                    "`{m}` has no per-repetition values to test; expected one of {}",
                    TESTABLE_METRICS.join(", ")
                ),
            ));
        }
    }
    out
}

/// The configurations of `configs` whose parameters match `selector`.
pub fn select<'a, T>(
    configs: &'a [T],
    params: impl Fn(&T) -> &BTreeMap<String, serde_json::Value>,
    selector: &BTreeMap<String, serde_json::Value>,
) -> Vec<&'a T> {
    configs
        .iter()
        .filter(|c| matches(params(c), selector))
        .collect()
}

/// Whether `params` has every value of `selector` (a check's selector, a figure's
/// filter), compared by [`same_value`].
pub fn matches(
    params: &BTreeMap<String, serde_json::Value>,
    selector: &BTreeMap<String, serde_json::Value>,
) -> bool {
    selector
        .iter()
        .all(|(k, v)| params.get(k).is_some_and(|p| same_value(p, v)))
}

/// Equal parameter values: numbers as numbers (`1` is `1.0`), anything else exactly.
pub fn same_value(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// For a selector that names no agent in an experiment of external agents (one or
/// several): one selector per agent, each with the agent's
/// name, in configuration order. Empty otherwise.
pub fn per_agent<T>(
    configs: &[T],
    params: impl Fn(&T) -> &BTreeMap<String, serde_json::Value>,
    selector: &BTreeMap<String, serde_json::Value>,
) -> Vec<(String, BTreeMap<String, serde_json::Value>)> {
    if selector.contains_key("algorithm.command") {
        return vec![];
    }
    let mut agents: Vec<serde_json::Value> = Vec::new();
    for c in select(configs, &params, selector) {
        if let Some(v) = params(c).get("algorithm.command")
            && !agents.contains(v)
        {
            agents.push(v.clone());
        }
    }
    // A lone agent is graded as one too, named by its file.
    if agents.is_empty() {
        return vec![];
    }
    let words = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .map(|x| x.as_str().unwrap_or_default().to_string())
                    .collect()
            })
            .unwrap_or_default()
    };
    let names: Vec<String> = agents
        .iter()
        .map(|v| crate::run::algo::external::agent_name(&words(v)))
        .collect();
    agents
        .iter()
        .zip(&names)
        .map(|(v, name)| {
            // Two agents of the same file name (one folder per student): the whole command.
            let name = if names.iter().filter(|n| *n == name).count() > 1 {
                words(v).join(" ")
            } else {
                name.clone()
            };
            let mut sel = selector.clone();
            sel.insert("algorithm.command".into(), v.clone());
            (name, sel)
        })
        .collect()
}
