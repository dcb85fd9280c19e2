//! Grading checks: expectations a suite declares, evaluated on its results.
//!
//! A check selects one configuration of one experiment by parameter values, reads a
//! metric, and compares it with a bound (`below`, `above`), with another configuration
//! (`beats`), or, for Q-value iteration, tests that the exact optimal average reward per
//! step lies inside the greedy rollouts' confidence interval (`rollouts_agree`).
//! Failing checks make `rlsuite run` exit 1.

use crate::analysis::results::{ConfigResult, ExperimentResult};
use crate::suite::model::CheckSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

// The form of a check (metric names, selectors) belongs to the suite, which validates it.
pub use crate::suite::check_form::{
    DP_METRICS, LEARNING_METRICS, METRICS, form_problems, per_agent, select,
};

/// The outcome of one check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckResult {
    pub name: String,
    pub experiment: String,
    pub passed: bool,
    /// Not evaluated: under `--set` overrides its selector matches no configuration (say
    /// after `repetitions=2`). A skipped check does not fail the run.
    #[serde(default)]
    pub skipped: bool,
    /// What was compared, with the numbers: `sweeps = 18, expected below 100`.
    pub detail: String,
    /// The agent this result is about, for a check evaluated once per agent (its selector
    /// names no `algorithm.command` in an experiment that sweeps it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<String>,
}

/// The agent x check table of a suite that grades several agents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grading {
    /// The agents, in the order they first appear.
    pub agents: Vec<String>,
    /// The per-agent checks' names, in suite order.
    pub checks: Vec<String>,
    /// `cells[agent][check]`: passed, or `None` when that check is not about that agent.
    pub cells: Vec<Vec<Option<bool>>>,
    /// How many per-agent checks each agent passed.
    pub passed: Vec<usize>,
}

/// The grading table of per-agent check results (`None` without any).
pub fn grading(results: &[CheckResult]) -> Option<Grading> {
    let mut agents: Vec<String> = Vec::new();
    let mut checks: Vec<String> = Vec::new();
    for r in results {
        if let Some(a) = &r.agent {
            if !agents.contains(a) {
                agents.push(a.clone());
            }
            if !checks.contains(&r.name) {
                checks.push(r.name.clone());
            }
        }
    }
    if agents.is_empty() {
        return None;
    }
    let mut cells = vec![vec![None; checks.len()]; agents.len()];
    for r in results {
        if let Some(a) = &r.agent {
            let i = agents.iter().position(|x| x == a).unwrap_or(0);
            let j = checks.iter().position(|x| *x == r.name).unwrap_or(0);
            let cell: &mut Option<bool> = &mut cells[i][j];
            *cell = Some(cell.unwrap_or(true) && r.passed);
        }
    }
    let passed = cells
        .iter()
        .map(|row| row.iter().filter(|c| **c == Some(true)).count())
        .collect();
    Some(Grading {
        agents,
        checks,
        cells,
        passed,
    })
}

fn metric(c: &ConfigResult, name: &str) -> Option<f64> {
    let m = c.metrics.as_ref();
    let dp = c.dp.as_ref();
    match name {
        "final_mean" => m.map(|m| m.final_mean),
        "auc_mean" => m.map(|m| m.auc_mean),
        "episodes_mean" => m.map(|m| m.episodes_mean),
        "gap_to_optimum" => c.gap_to_optimum,
        "sweeps" => dp.map(|d| d.sweeps as f64),
        "v_start" => dp.map(|d| d.v_start),
        "avg_reward_per_step" => dp.and_then(|d| d.avg_reward_per_step),
        "avg_reward_per_step_rollouts" => dp.map(|d| d.avg_reward_per_step_rollouts[0]),
        _ => None,
    }
}

fn fmt(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e12 {
        format!("{}", x as i64)
    } else {
        format!("{x:.4}")
    }
}

/// Evaluate every check on the experiments' results.
///
/// `overridden`: the suite ran under `--set` overrides, so a selector matching nothing
/// skips its check instead of failing it.
pub fn evaluate(
    checks: &[CheckSpec],
    experiments: &[ExperimentResult],
    overridden: bool,
) -> Vec<CheckResult> {
    let mut out = Vec::new();
    for c in checks {
        let agents = experiments
            .iter()
            .find(|e| e.id == c.experiment)
            .map(|e| per_agent(&e.configs, |c| &c.params, &c.config))
            .unwrap_or_default();
        if agents.is_empty() {
            out.push(evaluate_one(c, experiments, overridden));
            continue;
        }
        for (name, sel) in agents {
            let mut one = c.clone();
            // `beats` compares with the same agent's configuration unless it names one.
            if let Some(b) = &mut one.beats
                && !b.contains_key("algorithm.command")
                && let Some(cmd) = sel.get("algorithm.command")
            {
                let e = experiments.iter().find(|e| e.id == c.experiment);
                let n = e.map_or(0, |e| select(&e.configs, |c| &c.params, b).len());
                if n != 1 {
                    b.insert("algorithm.command".into(), cmd.clone());
                }
            }
            one.config = sel;
            let mut r = evaluate_one(&one, experiments, overridden);
            r.agent = Some(name);
            out.push(r);
        }
    }
    out
}

fn evaluate_one(c: &CheckSpec, experiments: &[ExperimentResult], overridden: bool) -> CheckResult {
    let result = |passed: bool, detail: String| CheckResult {
        name: c.name.clone(),
        experiment: c.experiment.clone(),
        passed,
        skipped: false,
        detail,
        agent: None,
    };
    let Some(e) = experiments.iter().find(|e| e.id == c.experiment) else {
        return result(false, format!("no experiment `{}`", c.experiment));
    };
    let pick = |sel: &BTreeMap<String, serde_json::Value>| -> Result<&ConfigResult, String> {
        match select(&e.configs, |c| &c.params, sel)[..] {
            [one] => Ok(one),
            ref many => Err(format!(
                "the selector {} matches {} configurations, expected exactly one",
                serde_json::to_string(sel).unwrap_or_default(),
                many.len()
            )),
        }
    };
    let cfg = match pick(&c.config) {
        Ok(x) => x,
        Err(why) if select(&e.configs, |c| &c.params, &c.config).is_empty() && overridden => {
            let mut r = result(false, format!("skipped under the --set overrides: {why}"));
            r.skipped = true;
            return r;
        }
        Err(why) => return result(false, why),
    };
    let other = c.beats.as_ref().and_then(|b| pick(b).ok());
    for x in std::iter::once(cfg).chain(other) {
        if let Some(f) = &x.failure {
            return result(
                false,
                format!(
                    "`{}` failed: {} (repetition {}, step {}, {})",
                    x.label, f.message, f.repetition, f.step, f.phase
                ),
            );
        }
    }
    let mut parts = Vec::new();
    let mut passed = true;
    if let Some(name) = &c.metric {
        let Some(v) = metric(cfg, name) else {
            return result(false, format!("`{}` has no metric `{name}`", cfg.label));
        };
        if let Some(b) = c.below {
            passed &= v < b;
            parts.push(format!("{name} = {}, expected below {}", fmt(v), fmt(b)));
        }
        if let Some(a) = c.above {
            passed &= v > a;
            parts.push(format!("{name} = {}, expected above {}", fmt(v), fmt(a)));
        }
        if let Some(sel) = &c.beats {
            match pick(sel) {
                Ok(other) => match metric(other, name) {
                    Some(w) => {
                        passed &= v > w;
                        parts.push(format!(
                            "{name}: {} = {} against {} = {}",
                            cfg.label,
                            fmt(v),
                            other.label,
                            fmt(w)
                        ));
                    }
                    None => {
                        return result(false, format!("`{}` has no metric `{name}`", other.label));
                    }
                },
                Err(why) => return result(false, why),
            }
        }
    }
    if let Some(want) = c.rollouts_agree {
        match cfg.dp.as_ref() {
            Some(dp) => {
                let [m, lo, hi] = dp.avg_reward_per_step_rollouts;
                match dp.avg_reward_per_step {
                    Some(exact) => {
                        let inside = lo <= exact && exact <= hi;
                        passed &= inside == want;
                        parts.push(format!(
                            "exact {} {} the rollouts' 95% CI [{}, {}] (mean {})",
                            fmt(exact),
                            if inside { "inside" } else { "outside" },
                            fmt(lo),
                            fmt(hi),
                            fmt(m)
                        ));
                    }
                    None => {
                        passed = false;
                        parts.push("the greedy policy does not reach a terminal state".into());
                    }
                }
            }
            None => return result(false, format!("`{}` is not a Q-value iteration", cfg.label)),
        }
    }
    result(passed, parts.join("; "))
}
