//! One check evaluated on the results: the configuration it selects (or the evaluation
//! stage's), the agents' failures, the bounds, `beats`, the significance tests and
//! `rollouts_agree`; its verdict, the evidence it read, and the detail in words.

use super::metric::{metric, samples};
use super::{CheckResult, Outcome, select, why_undefined};
use crate::analysis::results::{ConfigResult, ExperimentResult};
use crate::suite::model::{CheckSpec, CheckStage};
use std::collections::BTreeMap;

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

/// What a check read, beside its verdict.
#[derive(Default)]
struct Evidence {
    value: Option<f64>,
    threshold: Option<f64>,
    config: Option<String>,
    agent_failed: bool,
}

pub(super) fn evaluate_one(
    c: &CheckSpec,
    experiments: &[ExperimentResult],
    overridden: bool,
) -> CheckResult {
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
