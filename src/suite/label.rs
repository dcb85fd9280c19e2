//! Configuration labels and swept parameters: what varies across an experiment's
//! configurations, and the one label style for people that results.json, `plan`, the
//! console, check evidence and the report all use: the algorithm with its swept
//! parameters, the policy with its, then the other swept parameters, in readable names
//! (`Q-learning, ε-greedy ε = 0.05, α = 0.2`; `docs/src/reports.md`). The report's legends
//! drop what a panel or axis already says (`report::view::labels`), in the same style.

use crate::suite::plan::RunConfig;
use serde_json::Value;
use std::collections::BTreeMap;

/// A parameter value as text: strings bare, numbers as JSON prints them.
pub fn fmt_value(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "—".to_string(),
        other => other.to_string(),
    }
}

/// Short name of a parameter path: the last segment, with the usual symbols.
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

/// `ε = 0.05`.
pub fn assignment(path: &str, v: &Value) -> String {
    format!("{} = {}", short_param(path), fmt_value(v))
}

/// The command of an external agent, when `path` is `algorithm.command`.
pub fn agent_command(path: &str, v: &Value) -> Option<Vec<String>> {
    if path != "algorithm.command" {
        return None;
    }
    v.as_array()?
        .iter()
        .map(|a| a.as_str().map(str::to_string))
        .collect()
}

/// The algorithm of flattened parameters for people: an external agent by its name
/// (`q_learning.py`), a built-in one by its kind's name (`Q-learning`).
pub fn algorithm_name(params: &BTreeMap<String, Value>) -> String {
    if let Some(command) = params
        .get("algorithm.command")
        .and_then(|v| agent_command("algorithm.command", v))
    {
        return crate::run::algo::external::agent_name(&command);
    }
    params
        .get("algorithm.kind")
        .map(|k| kind_name(&fmt_value(k)))
        .unwrap_or_default()
}

/// The readable label of a configuration with parameters `params`: the environment's
/// name when given, the algorithm (`algorithm`, its name for people) with its swept
/// parameters, the policy with its, then the other swept parameters; `exclude` leaves
/// parameters (or `environment`) out, as legends do for what a panel already says.
/// The learning rate and discount stand apart from the algorithm (`Q-learning, ε-greedy,
/// α = 0.2`), as they apply to every learner.
pub fn readable(
    params: &BTreeMap<String, Value>,
    algorithm: &str,
    swept: &[String],
    environment: Option<&str>,
    exclude: &[String],
) -> String {
    let excluded = |k: &str| exclude.iter().any(|x| x == k);
    let mut alg = (!excluded("algorithm.kind") && !excluded("algorithm.command"))
        .then(|| algorithm.to_string())
        .filter(|a| !a.is_empty());
    let mut pol = params
        .get("policy.kind")
        .filter(|_| !excluded("policy.kind"))
        .map(|k| kind_name(&fmt_value(k)));
    let mut rest = Vec::new();
    for key in swept {
        if key.ends_with(".kind") || key == "algorithm.command" || excluded(key) {
            continue;
        }
        let Some(v) = params.get(key) else { continue };
        let item = assignment(key, v);
        let slot = if key.starts_with("policy.") {
            pol.as_mut()
        } else if key.starts_with("algorithm.")
            && !matches!(key.as_str(), "algorithm.learning_rate" | "algorithm.gamma")
        {
            alg.as_mut()
        } else {
            None
        };
        match slot {
            Some(s) => {
                s.push(' ');
                s.push_str(&item);
            }
            None => rest.push(item),
        }
    }
    let mut parts: Vec<String> = Vec::new();
    if let Some(env) = environment.filter(|_| !excluded("environment")) {
        parts.push(env.to_string());
    }
    parts.extend(alg);
    parts.extend(pol);
    parts.extend(rest);
    parts.join(", ")
}

/// Label a configuration from the parameters that vary across its experiment
/// ([`readable`]): sweeping the environment by name labels it by name, not by the
/// parameters that differ, e.g. `Q-learning, ε-greedy ε = 0.05, α = 0.2`.
pub fn label(config: &RunConfig, swept: &[String], grid_keys: &[String]) -> String {
    let by_name = grid_keys.iter().any(|k| k == "environment");
    let keys: Vec<String> = swept
        .iter()
        .filter(|k| !by_name || !k.starts_with("environment.") || grid_keys.contains(k))
        .cloned()
        .collect();
    let algorithm = match config.algorithm.external() {
        Some(x) => x.agent_name(),
        None => algorithm_name(&config.params),
    };
    readable(
        &config.params,
        &algorithm,
        &keys,
        by_name.then_some(config.environment_name.as_str()),
        &[],
    )
}

/// The parameters that vary across `configs`, grid keys first in written order.
pub fn swept_params(configs: &[RunConfig], grid_keys: &[String]) -> Vec<String> {
    let mut all: Vec<String> = Vec::new();
    for c in configs {
        for k in c.params.keys() {
            if !all.contains(k) {
                all.push(k.clone());
            }
        }
    }
    let varies = |k: &String| {
        let first = configs.first().and_then(|c| c.params.get(k));
        configs.iter().any(|c| c.params.get(k) != first)
    };
    let mut swept: Vec<String> = Vec::new();
    for k in grid_keys {
        // A whole-object grid key (`policy: [...]`) sweeps its parameters.
        for p in all
            .iter()
            .filter(|p| (*p == k || p.starts_with(&format!("{k}."))) && varies(p))
        {
            if !swept.contains(p) {
                swept.push(p.clone());
            }
        }
    }
    all.sort();
    for k in all {
        if varies(&k) && !swept.contains(&k) {
            swept.push(k);
        }
    }
    swept
}
