//! The size checks: the grids' sizes from the document before anything is expanded, and
//! the expanded plan's repetitions, dynamic programming work, planning updates, runs and
//! steps, each error located and saying which limit `--allow-large` raises.

use super::work::{dp_work, planning_bound};
use super::{
    HARD_MAX_CONFIGS, HARD_MAX_REPETITIONS, HARD_MAX_RUNS, MAX_DP_WORK, MAX_PLANNING_UPDATES,
    MAX_RUNS, MAX_STEPS,
};
use crate::error::{Diagnostic, Error, Result};
use crate::suite::path::Path;
use crate::suite::plan::Plan;
use serde_json::{Map, Value};

/// The number of configurations the grids of experiment `e` expand to, computed from the
/// list lengths without expanding anything (saturating).
fn grid_size(e: &Value) -> u64 {
    let product = |m: &Map<String, Value>| {
        m.values().fold(1u64, |acc, v| {
            acc.saturating_mul(v.as_array().map_or(1, |a| a.len().max(1) as u64))
        })
    };
    match e.get("grid") {
        Some(Value::Object(m)) => product(m),
        Some(Value::Array(list)) => list
            .iter()
            .filter_map(Value::as_object)
            .fold(0u64, |acc, m| acc.saturating_add(product(m))),
        _ => 1,
    }
}

/// The grids' sizes against the limits, from the document `doc` (not yet expanded).
pub fn check_grid_sizes(
    doc: &Value,
    allow_large: bool,
    diag: &dyn Fn(&Path, String) -> Diagnostic,
) -> Result<()> {
    let at = |s: &str| Path::root().key(s);
    let mut total_configs = 0u64;
    for (i, e) in doc
        .get("experiments")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .enumerate()
    {
        let n = grid_size(e);
        total_configs = total_configs.saturating_add(n);
        let limit = if allow_large {
            HARD_MAX_CONFIGS
        } else {
            MAX_RUNS
        };
        if n > limit {
            return Err(Error::Invalid(vec![diag(
                &at("experiments").index(i).key("grid"),
                format!(
                    "the grid expands to {n} configurations, more than {limit}{}",
                    if allow_large {
                        " (the limit even with --allow-large)"
                    } else {
                        "; pass --allow-large to confirm a large suite"
                    }
                ),
            )]));
        }
    }
    if total_configs > HARD_MAX_CONFIGS {
        return Err(Error::Invalid(vec![diag(
            &at("experiments"),
            format!(
                "the grids expand to {total_configs} configurations in all, more than {HARD_MAX_CONFIGS} (the limit even with --allow-large)"
            ),
        )]));
    }
    Ok(())
}

/// The expanded plan's runs, repetitions and steps against the limits.
pub fn check_plan_size(
    plan: &Plan,
    file: &str,
    allow_large: bool,
    diag: &dyn Fn(&Path, String) -> Diagnostic,
) -> Result<()> {
    let at = |s: &str| Path::root().key(s);
    let (runs, steps) = plan.size();
    let steps = steps.saturating_add(plan.episode_step_bound());
    for (i, e) in plan.experiments.iter().enumerate() {
        if let Some(c) = e
            .configs
            .iter()
            .find(|c| c.repetitions > HARD_MAX_REPETITIONS)
        {
            return Err(Error::Invalid(vec![diag(
                &at("experiments").index(i),
                format!(
                    "`{}` has {} repetitions, more than {HARD_MAX_REPETITIONS} (the limit even with --allow-large)",
                    c.label, c.repetitions
                ),
            )]));
        }
    }
    let dp = plan.dp_work();
    if !allow_large && dp > MAX_DP_WORK {
        // Located at the configuration with the most work.
        let (i, c, (t, per_sweep, sweeps, w)) = plan
            .experiments
            .iter()
            .enumerate()
            .flat_map(|(i, e)| e.configs.iter().map(move |c| (i, c, dp_work(c))))
            .max_by_key(|x| x.2.3)
            .expect("work above the limit has a configuration");
        return Err(Error::Invalid(vec![diag(
            &at("experiments")
                .index(i)
                .key("algorithm")
                .key("max_sweeps"),
            format!(
                "Q-value iteration of `{}` may take {w} operations (max_sweeps {sweeps} x {per_sweep} per sweep: {t} transitions of environment `{}`, each reading its next state's actions), {dp} in all the suite's; the limit on dynamic programming work is {MAX_DP_WORK} operations: lower `max_sweeps`, or pass --allow-large to confirm",
                c.label, c.environment_name
            ),
        )]));
    }
    let planning = plan.planning_updates();
    if !allow_large && planning > MAX_PLANNING_UPDATES {
        let (i, c, w) = plan
            .experiments
            .iter()
            .enumerate()
            .flat_map(|(i, e)| e.configs.iter().map(move |c| (i, c, planning_bound(c))))
            .max_by_key(|x| x.2)
            .expect("planning above the limit has a configuration");
        return Err(Error::Invalid(vec![diag(
            &at("experiments")
                .index(i)
                .key("algorithm")
                .key("planning_steps"),
            format!(
                "`{}` may make {w} planning updates ({} per real step), {planning} in all the suite's; the limit is {MAX_PLANNING_UPDATES}: lower `planning_steps` or the budget, or pass --allow-large to confirm",
                c.label,
                c.algorithm.planning_steps()
            ),
        )]));
    }
    if runs > HARD_MAX_RUNS {
        return Err(Error::Invalid(vec![Diagnostic {
            file: file.into(),
            line: None,
            path: "experiments".into(),
            message: format!(
                "the suite expands to {runs} runs, more than {HARD_MAX_RUNS} (the limit even with --allow-large)"
            ),
        }]));
    }
    if !allow_large && (runs > MAX_RUNS || steps > MAX_STEPS) {
        return Err(Error::Invalid(vec![Diagnostic {
            file: file.into(),
            line: None,
            path: "experiments".into(),
            message: format!(
                "the suite expands to {runs} runs and {steps} environment steps (limits: {MAX_RUNS} runs, {MAX_STEPS} steps); pass --allow-large to confirm"
            ),
        }]));
    }
    Ok(())
}
