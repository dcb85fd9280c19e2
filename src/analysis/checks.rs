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

use crate::analysis::results::{ConfigResult, ExperimentResult};
use crate::suite::model::{CheckSpec, CheckStage, Visibility};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

// The agent x check table is built from the results (`analysis::grading`).
pub use crate::analysis::grading::{Cell, Grading, Outcome, grading};
pub use crate::analysis::undefined::why_undefined;
// The form of a check (metric names, selectors) belongs to the suite, which validates it.
pub use crate::suite::check_form::{
    DP_METRICS, LEARNING_METRICS, METRICS, TESTABLE_METRICS, form_problems, per_agent, select,
};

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

/// The value of check metric `name` of a configuration (`None` when it has none).
pub fn metric(c: &ConfigResult, name: &str) -> Option<f64> {
    let m = c.metrics.as_ref();
    let r = m.and_then(|m| m.returns.as_ref());
    let dp = c.dp.as_ref();
    let g = c.learned.as_ref();
    let lo = |ci: Option<[f64; 2]>| ci.map(|c| c[0]);
    let hi = |ci: Option<[f64; 2]>| ci.map(|c| c[1]);
    match name {
        "final_mean" => m.map(|m| m.final_mean),
        "final_ci95_low" => lo(m?.final_ci95),
        "final_ci95_high" => hi(m?.final_ci95),
        "final_median" => m?.final_median,
        "final_iqm" => m?.final_iqm,
        "auc_mean" => m.map(|m| m.auc_mean),
        "auc_ci95_low" => lo(m?.auc_ci95),
        "auc_ci95_high" => hi(m?.auc_ci95),
        "episodes_mean" => m.map(|m| m.episodes_mean),
        "truncated_mean" => m.map(|m| m.truncated_mean),
        "episode_length_mean" => m?.episode_length_mean,
        "episode_length_ci95_low" => lo(m?.episode_length_ci95),
        "episode_length_ci95_high" => hi(m?.episode_length_ci95),
        "return_final_mean" => r.map(|r| r.final_mean),
        "return_final_ci95_low" => lo(r?.final_ci95),
        "return_final_ci95_high" => hi(r?.final_ci95),
        "return_final_median" => r?.final_median,
        "return_final_iqm" => r?.final_iqm,
        "return_mean" => r.map(|r| r.mean),
        "return_ci95_low" => lo(r?.ci95),
        "return_ci95_high" => hi(r?.ci95),
        "gap_to_optimum" => c.gap_to_optimum,
        "greedy_terminating" => g.map(|g| g.terminating as f64 / g.evaluated as f64),
        "greedy_reward_per_step" => g?.reward_per_step_mean,
        "greedy_reward_per_step_ci95_low" => lo(g?.reward_per_step_ci95),
        "greedy_return" => g?.return_mean,
        "greedy_optimal" => g?.optimal_fraction,
        "greedy_gap_to_optimum" => g?.gap_to_optimum,
        "rms_error_mean" => m?.rms.as_ref().map(|r| r.mean),
        "rms_error_ci95_low" => lo(m?.rms.as_ref()?.ci95),
        "rms_error_ci95_high" => hi(m?.rms.as_ref()?.ci95),
        "rms_error_final" => m?.rms.as_ref().map(|r| r.final_mean),
        "planning_updates_mean" => m?.planning.as_ref().map(|p| p.updates_mean),
        "updates_to_optimal_mean" => m?.planning.as_ref()?.updates_to_optimal_mean,
        "updates_to_optimal_ci95_low" => lo(m?.planning.as_ref()?.updates_to_optimal_ci95),
        "updates_to_optimal_ci95_high" => hi(m?.planning.as_ref()?.updates_to_optimal_ci95),
        "updates_to_optimal_median" => m?.planning.as_ref()?.updates_to_optimal_median,
        "sweeps" => dp.map(|d| d.sweeps as f64),
        "v_start" => dp.map(|d| d.v_start),
        "avg_reward_per_step" => dp.and_then(|d| d.avg_reward_per_step),
        "avg_reward_per_step_rollouts" => dp.map(|d| d.avg_reward_per_step_rollouts[0]),
        _ => None,
    }
}

/// The per-repetition values of a testable metric, and its interval.
fn samples(c: &ConfigResult, name: &str) -> Option<(Vec<f64>, Option<[f64; 2]>)> {
    let m = c.metrics.as_ref()?;
    let p = &m.per_repetition;
    let r = m.returns.as_ref();
    let as_f = |v: &[u64]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    Some(match name {
        "final_mean" => (p.final_.clone(), m.final_ci95),
        "auc_mean" => (p.auc.clone(), m.auc_ci95),
        "episodes_mean" => (as_f(&p.episodes), m.episodes_ci95),
        "episode_length_mean" => (p.episode_length.clone(), m.episode_length_ci95),
        "return_final_mean" => (p.return_final.clone(), r?.final_ci95),
        "return_mean" => (p.return_all.clone(), r?.ci95),
        "rms_error_mean" => (p.rms_error.clone(), m.rms.as_ref()?.ci95),
        _ => return None,
    })
}

/// `value [lo, hi]`, or the value alone without an interval.
fn with_ci(v: f64, ci: Option<[f64; 2]>) -> String {
    match ci {
        Some([lo, hi]) => format!("{} (95% CI [{}, {}])", fmt(v), fmt(lo), fmt(hi)),
        None => fmt(v),
    }
}

fn fmt_p(p: f64) -> String {
    if p < 1e-4 {
        "p < 0.0001".into()
    } else {
        format!("p = {p:.4}")
    }
}

/// Whether two configurations differ only in their repetition count: their runs share
/// seeds (the first repetitions of one are those of the other), so they are not
/// independent samples.
fn share_seeds(a: &ConfigResult, b: &ConfigResult) -> bool {
    let strip = |c: &ConfigResult| {
        let mut p = c.params.clone();
        p.remove("repetitions");
        p
    };
    a.id != b.id && a.environment == b.environment && strip(a) == strip(b)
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

/// What a check read, beside its verdict.
#[derive(Default)]
struct Evidence {
    value: Option<f64>,
    threshold: Option<f64>,
    config: Option<String>,
    agent_failed: bool,
}

fn evaluate_one(c: &CheckSpec, experiments: &[ExperimentResult], overridden: bool) -> CheckResult {
    let mut ev = Evidence::default();
    let mut r = evaluate_inner(c, experiments, overridden, &mut ev);
    r.outcome = if r.skipped {
        Outcome::Skipped
    } else if r.passed {
        Outcome::Passed
    } else if ev.agent_failed {
        Outcome::AgentFailed
    } else {
        Outcome::Failed
    };
    r.value = ev.value;
    r.threshold = ev.threshold;
    r.config = ev.config;
    r.points = c.points;
    r.earned = if r.passed { c.points } else { 0.0 };
    r.visibility = c.visibility;
    r
}

fn evaluate_inner(
    c: &CheckSpec,
    experiments: &[ExperimentResult],
    overridden: bool,
    ev: &mut Evidence,
) -> CheckResult {
    let result = |passed: bool, detail: String| CheckResult {
        name: c.name.clone(),
        experiment: c.experiment.clone(),
        passed,
        skipped: false,
        detail,
        agent: None,
        outcome: Outcome::Failed,
        value: None,
        threshold: None,
        points: c.points,
        earned: 0.0,
        visibility: c.visibility,
        config: None,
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
    let mut parts = Vec::new();
    let cfg = if c.stage == CheckStage::Evaluation {
        let Some(ev) = &e.evaluation else {
            return result(
                false,
                format!("experiment `{}` has no evaluation stage", e.id),
            );
        };
        let Some(r) = &ev.result else {
            let why = ev
                .note
                .as_deref()
                .unwrap_or("no configuration was selected");
            return result(false, format!("no evaluation result: {why}"));
        };
        parts.push(format!(
            "evaluation of {} (selected by {}) on {} fresh repetitions",
            ev.label, ev.select_by, r.repetitions
        ));
        r
    } else {
        match pick(&c.config) {
            Ok(x) => x,
            Err(why) if select(&e.configs, |c| &c.params, &c.config).is_empty() && overridden => {
                let mut r = result(false, format!("skipped under the --set overrides: {why}"));
                r.skipped = true;
                return r;
            }
            Err(why) => return result(false, why),
        }
    };
    ev.config = Some(cfg.id.clone());
    let other = c.beats.as_ref().and_then(|b| pick(b).ok());
    for x in std::iter::once(cfg).chain(other) {
        if let Some(f) = &x.failure {
            ev.agent_failed = true;
            return result(
                false,
                format!(
                    "`{}` failed: {} (repetition {}, step {}, {})",
                    x.label, f.message, f.repetition, f.step, f.phase
                ),
            );
        }
    }
    let mut passed = true;
    if let Some(name) = &c.metric {
        let Some(v) = metric(cfg, name) else {
            return result(false, why_undefined(cfg, name));
        };
        ev.value = Some(v);
        let level = c.significance;
        let mine = samples(cfg, name);
        if level.is_some() && mine.is_none() {
            return result(
                false,
                format!("`{name}` has no per-repetition values to test for significance"),
            );
        }
        let shown = with_ci(v, mine.as_ref().and_then(|s| s.1));
        for (bound, greater) in [(c.below, false), (c.above, true)] {
            let Some(b) = bound else { continue };
            ev.threshold = Some(b);
            let ok = if greater { v > b } else { v < b };
            passed &= ok;
            let side = if greater { "above" } else { "below" };
            let mut part = format!("{name} = {shown}, expected {side} {}", fmt(b));
            if let (Some(level), Some((xs, _))) = (level, &mine) {
                match crate::analysis::compare::one_sample_p(xs, b, greater) {
                    Some(p) => {
                        passed &= p < level;
                        part.push_str(&format!(
                            "; one-sided one-sample t-test of the mean {side} {}: {} (required < {level})",
                            fmt(b),
                            fmt_p(p)
                        ));
                    }
                    None => {
                        passed = false;
                        part.push_str("; significance untestable: fewer than two repetitions");
                    }
                }
            }
            parts.push(part);
        }
        if let Some(sel) = &c.beats {
            let other = match pick(sel) {
                Ok(o) => o,
                Err(why) => return result(false, why),
            };
            let Some(w) = metric(other, name) else {
                return result(false, why_undefined(other, name));
            };
            ev.threshold = Some(w);
            let theirs = samples(other, name);
            let lower = crate::suite::check_form::lower_is_better(name);
            passed &= if lower { v < w } else { v > w };
            let mut part = format!(
                "{name}: {} = {shown} against {} = {}",
                cfg.label,
                other.label,
                with_ci(w, theirs.as_ref().and_then(|s| s.1))
            );
            if let (Some(level), Some((xs, _)), Some((ys, _))) = (level, &mine, &theirs) {
                let paired = cfg.paired_on.is_some()
                    && cfg.paired_on == other.paired_on
                    && xs.len() == ys.len();
                let test = if paired {
                    crate::analysis::stats::paired_test(xs, ys)
                } else {
                    crate::analysis::stats::welch_test(
                        &crate::analysis::stats::summarize(xs),
                        &crate::analysis::stats::summarize(ys),
                    )
                };
                match test {
                    Some(t) if paired => {
                        passed &= t.p_value < level;
                        part.push_str(&format!(
                            "; paired two-sided t-test on {} repetitions sharing their problems: {} (required < {level})",
                            xs.len(),
                            fmt_p(t.p_value)
                        ));
                    }
                    Some(t) => {
                        passed &= t.p_value < level;
                        part.push_str(&format!(
                            "; Welch's two-sided t-test on {} and {} repetitions: {} (required < {level})",
                            xs.len(),
                            ys.len(),
                            fmt_p(t.p_value)
                        ));
                    }
                    None => {
                        passed = false;
                        part.push_str("; significance untestable: fewer than two repetitions");
                    }
                }
            }
            if share_seeds(cfg, other) {
                part.push_str(
                    "; note: the two configurations differ only in their repetition count, so they share seeds and are not independent samples",
                );
            }
            parts.push(part);
        }
    }
    if let Some(want) = c.rollouts_agree {
        match cfg.dp.as_ref() {
            Some(dp) => {
                let [m, lo, hi] = dp.avg_reward_per_step_rollouts;
                match dp.avg_reward_per_step {
                    Some(exact) => {
                        ev.value = Some(exact);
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
