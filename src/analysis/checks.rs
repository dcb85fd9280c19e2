//! Grading checks: expectations a suite declares, evaluated on its results.
//!
//! A check selects one configuration of one experiment by parameter values, reads a
//! metric, and compares it with a bound (`below`, `above`), with another configuration
//! (`beats`), or, for Q-value iteration, tests that the exact optimal average reward per
//! step lies inside the greedy rollouts' confidence interval (`rollouts_agree`).
//! Failing checks make `rlsuite run` exit 1.
//!
//! So that a grading decision need not hinge on a point estimate, a check can read an
//! interval bound (`final_ci95_low`, `return_ci95_high`, ...) or ask for `significance`:
//! `beats` then also needs Welch's two-sided test on the per-repetition values to give
//! `p <` the level, and `above`/`below` the one-sided one-sample t-test against the bound.
//! Every check's detail states its evidence: the values, their intervals and p-values.
//!
//! A check with `stage: evaluation` reads, instead of a configuration it selects, the
//! configuration the experiment's `evaluate` stage selected, on its fresh repetitions.

//!
//! This module owns a check's result record and the fan-out of checks over agents; the
//! metric a check reads is in `metric.rs`, and one check's verdict, with the detail of
//! its evidence, in `verdict.rs`.

mod metric;
mod verdict;

use crate::analysis::results::ExperimentResult;
use crate::suite::model::{CheckSpec, CheckStage, Visibility};
use serde::{Deserialize, Serialize};
use verdict::evaluate_one;

// The agent x check table is built from the results (`analysis::grading`).
pub use crate::analysis::grading::{Cell, Grading, Outcome, grading};
pub use crate::analysis::undefined::why_undefined;
// The form of a check (metric names, selectors) belongs to the suite, which validates it.
pub use crate::suite::check_form::{
    DP_METRICS, LEARNING_METRICS, METRICS, TESTABLE_METRICS, form_problems, per_agent, select,
};
pub use metric::metric;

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
    /// names no `algorithm.command` in an experiment of external agents).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<String>,
    /// Passed, failed, the agent failed (so the check could not be evaluated), or skipped.
    #[serde(default)]
    pub outcome: Outcome,
    /// The metric's value, when the check read one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// What the value was compared with: the bound of `above`/`below`, or the other
    /// configuration's value for `beats`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// The points the check is worth, and those earned (all of them when it passed).
    #[serde(default = "one_point")]
    pub points: f64,
    #[serde(default)]
    pub earned: f64,
    /// Who sees the outcome (Gradescope's values).
    #[serde(default, skip_serializing_if = "Visibility::is_visible")]
    pub visibility: Visibility,
    /// The id of the configuration the check read (its agent's, for a per-agent check).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<String>,
}

fn one_point() -> f64 {
    1.0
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
            .filter(|_| c.stage == CheckStage::Tuning)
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
