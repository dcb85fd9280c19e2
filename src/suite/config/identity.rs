//! A configuration's identity: its parameters flattened for the outputs, its canonical
//! parameters (the numeric settings, a model file by its digest) from which its seeds
//! are derived, and its id.

use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::EnvSpec;
use crate::run::policy::PolicySpec;
use crate::suite::expand::flatten;
use crate::suite::seed::sha256_hex;
use serde_json::Value;
use std::collections::BTreeMap;

/// The configuration's parameters, flattened (`environment.kind`, ..., `repetitions`), and
/// its canonical parameters: the numeric ones as JSON text, without an external agent's
/// operational settings, a model file by its digest.
pub(super) fn parameters(
    env: &EnvSpec,
    algorithm: &AlgorithmSpec,
    policy: Option<&PolicySpec>,
    budget: &Budget,
    repetitions: u32,
) -> (BTreeMap<String, Value>, String) {
    let mut params = BTreeMap::new();
    flatten(
        "environment",
        &serde_json::to_value(env).expect("serialise"),
        &mut params,
    );
    flatten(
        "algorithm",
        &serde_json::to_value(algorithm).expect("serialise"),
        &mut params,
    );
    if let Some(p) = policy {
        flatten(
            "policy",
            &serde_json::to_value(p).expect("serialise"),
            &mut params,
        );
    }
    for (k, v) in [
        ("timesteps", budget.timesteps),
        ("episodes", budget.episodes),
        ("max_episode_length", budget.max_episode_length),
    ] {
        if let Some(v) = v {
            params.insert(k.to_string(), Value::from(v));
        }
    }
    // Operational settings of an external agent (timeout, limits, extra files) do not
    // change its numbers: they stay out of the seed and the configuration's id.
    let numeric: BTreeMap<&String, &Value> = params
        .iter()
        .filter(|(k, _)| {
            !crate::run::algo::external::OPERATIONAL.iter().any(|o| {
                k.strip_prefix(o)
                    .is_some_and(|r| r.is_empty() || r.starts_with('.'))
            })
        })
        .collect();
    // A model file is identified by its content, not by its path: the digest stands in
    // for `from` in the seeds and the id, so moving or renaming the file changes nothing,
    // and editing it draws other numbers (`docs/src/gymnasium.md`).
    let from_key = "environment.from".to_string();
    let content = env
        .model_digest()
        .map(|d| Value::from(format!("sha256:{d}")));
    let mut numeric = numeric;
    if let Some(c) = &content {
        numeric.insert(&from_key, c);
    }
    let canonical = serde_json::to_string(&numeric).expect("serialise");
    params.insert("repetitions".into(), Value::from(repetitions));
    (params, canonical)
}

/// A configuration's id: from its canonical parameters and its repetition count.
pub(crate) fn config_id(canonical: &str, repetitions: u32) -> String {
    format!(
        "c{}",
        &sha256_hex(format!("{canonical}\nrepetitions={repetitions}").as_bytes())[..10]
    )
}
