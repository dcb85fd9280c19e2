//! `rlsuite export-model`: a suite environment's exact model written out, so a Python
//! user can check their own code against the model rlsuite uses (`docs/src/gymnasium.md`).
//!
//! Two formats. `gymnasium-json` is Gymnasium's `env.unwrapped.P` as JSON,
//! `{"P": {"s": {"a": [[p, s', r, terminated], ...]}}}` with string keys as `json.dump`
//! writes them, plus `n_states`, `n_actions` and the start distribution `start`
//! (`{"s": p}`); a terminal state's actions are a self-loop `[[1.0, s, 0.0, true]]`, as in
//! Gymnasium's toy-text tables. `csv` is one line per outcome,
//! `state,action,probability,next_state,reward,terminal`, where `terminal` says whether
//! `next_state` is terminal, and a terminal state has no lines; the start distribution comes
//! first, one line with empty `state`, `action`, `reward` and `terminal` per start state
//! (`,,probability,next_state,,`). Both read back as `tabular_mdp: { from }`
//! ([`crate::run::env::model_file`]). Numbers are written in the
//! shortest form that reads back exactly. A problem family (`per_repetition: true`) is
//! exported as the problem of repetition 1.

use crate::error::{Error, Result};
use crate::run::env::EnvSpec;
use crate::suite::plan::Plan;
use serde_json::{Map, Value, json};
use std::fmt::Write;

/// The format of an exported model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelFormat {
    /// Gymnasium's `P` table as JSON.
    GymnasiumJson,
    /// One line per outcome: `state,action,probability,next_state,reward,terminal`.
    Csv,
}

/// The environment `name` of `plan` (as its configurations use it).
fn environment<'a>(plan: &'a Plan, name: &str) -> Result<&'a EnvSpec> {
    let configs = plan.experiments.iter().flat_map(|e| &e.configs);
    if let Some(c) = configs.clone().find(|c| c.environment_name == name) {
        return Ok(&c.environment);
    }
    let mut names: Vec<&str> = configs.map(|c| c.environment_name.as_str()).collect();
    names.sort();
    names.dedup();
    Err(Error::Usage(format!(
        "--environment {name}: no experiment of the suite uses an environment of that name; expected one of {}",
        names.join(", ")
    )))
}

/// The exact model of environment `name` of `plan` in `format`.
pub fn export_model(plan: &Plan, name: &str, format: ModelFormat) -> Result<String> {
    let spec = environment(plan, name)?.for_repetition(0);
    let (model, starts) = spec.model_and_starts();
    let n = model.n_states();
    Ok(match format {
        ModelFormat::GymnasiumJson => {
            let mut p = Map::new();
            for s in 0..n {
                let mut by_action = Map::new();
                for a in 0..model.actions(s) {
                    let outcomes: Vec<Value> = if model.is_terminal(s) {
                        vec![json!([1.0, s, 0.0, true])]
                    } else {
                        model
                            .outcomes(s, a)
                            .iter()
                            .map(|t| json!([t.prob, t.next, t.reward, model.is_terminal(t.next)]))
                            .collect()
                    };
                    by_action.insert(a.to_string(), Value::Array(outcomes));
                }
                p.insert(s.to_string(), Value::Object(by_action));
            }
            let start: Map<String, Value> = starts
                .iter()
                .map(|&(s, pr)| (s.to_string(), json!(pr)))
                .collect();
            let v = json!({
                "environment": name,
                "n_states": n,
                "n_actions": model.n_actions(),
                "start": start,
                "P": p,
            });
            let mut out = serde_json::to_string(&v).map_err(|e| Error::Internal(e.to_string()))?;
            out.push('\n');
            out
        }
        ModelFormat::Csv => {
            let mut out = String::from("state,action,probability,next_state,reward,terminal\n");
            // The start distribution: from no state, with this probability, into `next_state`.
            for &(s, pr) in &starts {
                let _ = writeln!(out, ",,{},{s},,", json!(pr));
            }
            for s in (0..n).filter(|&s| !model.is_terminal(s)) {
                for a in 0..model.actions(s) {
                    for t in model.outcomes(s, a) {
                        let _ = writeln!(
                            out,
                            "{s},{a},{},{},{},{}",
                            json!(t.prob),
                            t.next,
                            json!(t.reward),
                            model.is_terminal(t.next)
                        );
                    }
                }
            }
            out
        }
    })
}
