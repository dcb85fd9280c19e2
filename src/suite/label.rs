//! Configuration labels and swept parameters: what varies across an experiment's
//! configurations, and the plain-text label (`q_learning, epsilon_greedy epsilon=0.05,
//! alpha=0.2`) that results.json, `plan` and check evidence use (the report makes its own
//! labels for people, `report::view::labels`).

use crate::suite::plan::RunConfig;
use serde_json::Value;

/// Short names used in labels.
fn short(key: &str) -> &str {
    match key {
        "algorithm.learning_rate" => "alpha",
        "algorithm.gamma" => "gamma",
        "max_episode_length" => "T",
        k => k.rsplit('.').next().unwrap_or(k),
    }
}

fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Label a configuration from the parameters that vary across its experiment: the
/// algorithm kind and its swept parameters, the policy kind and its swept parameters,
/// then the other swept parameters, e.g. `q_learning, epsilon_greedy epsilon=0.05, alpha=0.2`.
pub fn label(config: &RunConfig, swept: &[String], grid_keys: &[String]) -> String {
    let p = &config.params;
    // Sweeping the environment by name labels it by name, not by the parameters that differ.
    let by_name = grid_keys.iter().any(|k| k == "environment");
    let mut alg = match config.algorithm.external() {
        Some(x) => x.agent_name(),
        None => show(p.get("algorithm.kind").unwrap_or(&Value::Null)),
    };
    let mut pol = p.get("policy.kind").map(show);
    let mut rest = Vec::new();
    for key in swept {
        if key.ends_with(".kind") || key == "algorithm.command" {
            continue;
        }
        let Some(v) = p.get(key) else { continue };
        let item = format!("{}={}", short(key), show(v));
        if key.starts_with("policy.") {
            if let Some(pk) = pol.as_mut() {
                pk.push(' ');
                pk.push_str(&item);
            }
        } else if key.starts_with("algorithm.")
            && !matches!(key.as_str(), "algorithm.learning_rate" | "algorithm.gamma")
        {
            alg.push(' ');
            alg.push_str(&item);
        } else if let Some(env_key) = key.strip_prefix("environment.") {
            if !by_name || grid_keys.contains(key) {
                rest.push(format!("env.{env_key}={}", show(v)));
            }
        } else {
            rest.push(item);
        }
    }
    let mut parts = vec![alg];
    parts.extend(pol);
    if by_name {
        parts.push(format!("env={}", config.environment_name));
    }
    parts.extend(rest);
    parts.join(", ")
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
