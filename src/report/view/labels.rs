//! Labels for people: parameter symbols (ε, α, τ, γ, T), algorithm and policy names
//! ("Q-learning", "ε-greedy"), and configuration labels made of the parameters that
//! vary (fixed ones are left out).

use crate::analysis::{ConfigResult, ExperimentResult};
use serde_json::Value;

/// A parameter value as text: strings bare, numbers as JSON prints them.
pub fn fmt_value(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "—".to_string(),
        other => other.to_string(),
    }
}

/// Short name of a parameter path for legends: the last segment, with the usual symbols.
pub fn short_param(path: &str) -> String {
    let last = path.rsplit('.').next().unwrap_or(path);
    match last {
        "learning_rate" | "alpha" => "α".into(),
        "epsilon" => "ε".into(),
        "tau" | "temperature" => "τ".into(),
        "max_episode_length" => "T".into(),
        "discount" | "gamma" => "γ".into(),
        other => other.replace('_', " "),
    }
}

/// The name of an algorithm, policy or environment kind for people.
pub fn kind_name(kind: &str) -> String {
    match kind {
        "q_learning" => "Q-learning".into(),
        "sarsa" => "SARSA".into(),
        "expected_sarsa" => "Expected SARSA".into(),
        "double_q_learning" => "Double Q-learning".into(),
        "n_step_q_learning" => "n-step Q-learning".into(),
        "monte_carlo" => "Monte Carlo".into(),
        "q_value_iteration" => "Q-value iteration".into(),
        "epsilon_greedy" => "ε-greedy".into(),
        "softmax" => "softmax".into(),
        "greedy" => "greedy".into(),
        "ucb" => "UCB".into(),
        "windy_gridworld" => "windy gridworld".into(),
        "grid_map" => "grid map".into(),
        other => other.replace('_', " "),
    }
}

/// `ε = 0.05`, or the kind's name for a `*.kind` parameter.
pub fn param_text(path: &str, v: &Value) -> String {
    if path.ends_with(".kind") {
        kind_name(&fmt_value(v))
    } else if let Some(command) = agent_command(path, v) {
        // An external agent by its name (`q_learning.py`), as the grading table has it.
        crate::run::algo::external::agent_name(&command)
    } else {
        format!("{} = {}", short_param(path), fmt_value(v))
    }
}

/// The command of an external agent, when `path` sweeps agents.
fn agent_command(path: &str, v: &Value) -> Option<Vec<String>> {
    if path != "algorithm.command" {
        return None;
    }
    v.as_array()?
        .iter()
        .map(|a| a.as_str().map(str::to_string))
        .collect()
}

/// Parameters as `(path, value)`.
pub type Params<'a> = Vec<(&'a str, &'a Value)>;

/// The swept parameters of `c` (except `exclude`), in the experiment's order: the
/// categorical ones (kinds, names) and the ordered ones (numbers), as `(path, value)`.
pub fn varying<'a>(
    e: &'a ExperimentResult,
    c: &'a ConfigResult,
    exclude: &[String],
) -> (Params<'a>, Params<'a>) {
    let mut cat = Vec::new();
    let mut ord = Vec::new();
    // The algorithm's parameters, then the policy's, then the others (repetitions, T).
    let group = |p: &str| {
        if p.starts_with("algorithm.") {
            0
        } else if p.starts_with("policy.") {
            1
        } else {
            2
        }
    };
    let mut swept: Vec<&String> = e.swept.iter().collect();
    swept.sort_by_key(|p| group(p));
    for p in swept.into_iter().filter(|p| !exclude.contains(p)) {
        let Some(v) = c.params.get(p) else { continue };
        if v.is_number() {
            ord.push((p.as_str(), v));
        } else {
            cat.push((p.as_str(), v));
        }
    }
    (cat, ord)
}

/// Whether the configurations of `e` run in more than one environment.
fn several_environments(e: &ExperimentResult) -> bool {
    e.configs
        .iter()
        .any(|c| c.environment != e.configs[0].environment)
}

/// A configuration's label for people: the environment's name when it varies, then its
/// swept parameters (except `exclude`): kinds by name, numbers as `ε = 0.05`. Falls
/// back to the generated label when nothing varies.
pub fn display_label(e: &ExperimentResult, c: &ConfigResult, exclude: &[String]) -> String {
    let (cat, ord) = varying(e, c, exclude);
    let mut parts: Vec<String> = Vec::new();
    if several_environments(e) && !exclude.iter().any(|x| x == "environment") {
        parts.push(c.environment.clone());
    }
    parts.extend(cat.iter().map(|(p, v)| param_text(p, v)));
    parts.extend(ord.iter().map(|(p, v)| param_text(p, v)));
    if parts.is_empty() {
        kind_of(c).unwrap_or_else(|| c.label.clone())
    } else {
        parts.join(", ")
    }
}

/// The algorithm's name (with its policy's) when nothing is swept; an external agent by
/// its file's name (`q_learning.py`), as the grading table has it.
fn kind_of(c: &ConfigResult) -> Option<String> {
    if let Some(v) = c.params.get("algorithm.command")
        && let Some(command) = agent_command("algorithm.command", v)
    {
        return Some(crate::run::algo::external::agent_name(&command));
    }
    let a = c.params.get("algorithm.kind").map(fmt_value)?;
    Some(match c.params.get("policy.kind").map(fmt_value) {
        Some(p) => format!("{}, {}", kind_name(&a), kind_name(&p)),
        None => kind_name(&a),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn names_for_people() {
        assert_eq!(short_param("algorithm.learning_rate"), "α");
        assert_eq!(short_param("policy.epsilon"), "ε");
        assert_eq!(short_param("policy.tau"), "τ");
        assert_eq!(short_param("max_episode_length"), "T");
        assert_eq!(
            param_text("algorithm.kind", &json!("n_step_q_learning")),
            "n-step Q-learning"
        );
        assert_eq!(param_text("policy.epsilon", &json!(0.05)), "ε = 0.05");
        assert_eq!(fmt_value(&json!("q_learning")), "q_learning");
        assert_eq!(
            param_text(
                "algorithm.command",
                &json!(["python3", "../class/alice.py"])
            ),
            "alice.py"
        );
    }
}
