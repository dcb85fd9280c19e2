//! Tune, then evaluate: the form of an experiment's `evaluate` stage and the
//! configuration it runs.
//!
//! An experiment with `evaluate: { select_by, repetitions }` runs its configurations on
//! their own (tuning) repetitions; the best by `select_by` among those with the most
//! repetitions (ties to the first in configuration order, as the rankings order them) is
//! then run on `repetitions` fresh repetitions: [`evaluation_config`] is that
//! configuration with the [`Stage::Evaluation`] stage, whose seeds
//! ([`crate::suite::seed::derive_evaluation`]) and cache entries differ from every tuning
//! repetition's. Validation ([`problems`]) runs with the rest of the suite's; the
//! selection itself is [`crate::analysis::evaluation`], the execution
//! [`crate::exec::evaluate`].

use crate::run::env::EnvSpec;
use crate::suite::expand::Problem;
use crate::suite::model::EvaluateSpec;
use crate::suite::path::Path;
use crate::suite::plan::{PlannedExperiment, RunConfig, Stage};

/// The metrics `select_by` accepts: summary metrics of learning configurations, higher
/// being better (the rankings' direction).
pub const SELECT_BY_METRICS: [&str; 8] = [
    "final_mean",
    "final_median",
    "final_iqm",
    "auc_mean",
    "return_final_mean",
    "return_final_median",
    "return_final_iqm",
    "return_mean",
];

/// The fewest evaluation repetitions (an interval needs two).
pub const MIN_REPETITIONS: u32 = 2;

/// Problems of experiment `i`'s `evaluate` given its expanded configurations.
///
/// An experiment with a single configuration may have an evaluation stage: nothing is
/// selected, and the fresh repetitions are simply more independent repetitions (the
/// report says so).
pub fn problems(spec: &EvaluateSpec, i: usize, configs: &[RunConfig]) -> Vec<Problem> {
    let at = Path::root().key("experiments").index(i).key("evaluate");
    let mut out = Vec::new();
    let m = spec.select_by.as_str();
    if !SELECT_BY_METRICS.contains(&m) {
        let mut message = if crate::suite::check_form::METRICS.contains(&m) {
            format!(
                "`{m}` cannot select a configuration (it is not a summary metric where higher is better)"
            )
        } else {
            let mut s = format!("unknown metric `{m}`");
            if let Some(d) =
                crate::suite::schema::did_you_mean(m, SELECT_BY_METRICS.iter().copied())
            {
                s.push_str(&format!(" (did you mean `{d}`?)"));
            }
            s
        };
        message.push_str(&format!(
            "; expected one of {}",
            SELECT_BY_METRICS.join(", ")
        ));
        out.push(Problem {
            path: at.key("select_by"),
            message,
        });
    }
    if spec.repetitions < MIN_REPETITIONS {
        out.push(Problem {
            path: at.key("repetitions"),
            message: format!(
                "expected at least {MIN_REPETITIONS} evaluation repetitions (an interval needs two), found {}",
                spec.repetitions
            ),
        });
    } else if spec.repetitions > crate::suite::HARD_MAX_REPETITIONS {
        out.push(Problem {
            path: at.key("repetitions"),
            message: format!(
                "expected at most {} evaluation repetitions, found {}",
                crate::suite::HARD_MAX_REPETITIONS,
                spec.repetitions
            ),
        });
    }
    let learners: Vec<&RunConfig> = configs.iter().filter(|c| c.algorithm.learns()).collect();
    if !configs.is_empty() && learners.is_empty() {
        out.push(Problem {
            path: at.clone(),
            message: "an evaluation stage selects among learning configurations, but every configuration of this experiment is a Q-value iteration (its result has no repetitions to redo)".into(),
        });
    }
    if m.starts_with("return_")
        && SELECT_BY_METRICS.contains(&m)
        && let Some(c) = learners.iter().find(|c| c.budget.episodes.is_none())
    {
        out.push(Problem {
            path: at.key("select_by"),
            message: format!(
                "`{m}` needs an episode budget (`episodes: N`), but `{}` has a timestep budget; expected one of {}",
                c.label,
                SELECT_BY_METRICS[..4].join(", ")
            ),
        });
    }
    out
}

/// The configuration the evaluation stage runs: `c` with `repetitions` fresh
/// repetitions in the [`Stage::Evaluation`] stage. A problem family (`per_repetition:
/// true`) draws its evaluation problems from
/// [`crate::suite::seed::evaluation_instance_base`] of its seed, so they are not the
/// tuning problems either.
pub fn evaluation_config(c: &RunConfig, repetitions: u32) -> RunConfig {
    let mut e = c.clone();
    e.repetitions = repetitions;
    e.stage = Stage::Evaluation;
    match &mut e.environment {
        EnvSpec::RandomMdp(p) if p.per_repetition => {
            p.seed = crate::suite::seed::evaluation_instance_base(p.seed);
        }
        EnvSpec::Bandit(p) if p.per_repetition => {
            p.seed = crate::suite::seed::evaluation_instance_base(p.seed);
        }
        _ => {}
    }
    e
}

/// What the evaluation stage of `e` may cost at most, before the selection is known:
/// `(runs, timestep-budget steps, episode-budget step bound)` of its most expensive
/// learning configuration run `repetitions` times.
pub fn bound(e: &PlannedExperiment) -> (u64, u64, u64) {
    let Some(spec) = &e.evaluate else {
        return (0, 0, 0);
    };
    let reps = u64::from(spec.repetitions);
    let learners = e.configs.iter().filter(|c| c.algorithm.learns());
    let steps = learners
        .clone()
        .map(|c| c.budget.timesteps.unwrap_or(0))
        .max()
        .unwrap_or(0);
    let episode_bound = learners
        .map(|c| crate::suite::config_step_bound(&evaluation_config(c, 1)))
        .max()
        .unwrap_or(0);
    (
        reps,
        steps.saturating_mul(reps),
        episode_bound.saturating_mul(reps),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluation_configs_have_their_own_stage_seeds_keys_and_problem_instances() {
        let plan = crate::suite::load_plan_from_str(
            "t.yaml",
            "name: t\nseed: 3\nenvironments:\n  b: {kind: bandit, arms: 3, per_repetition: true, seed: 9}\n  w: {kind: windy_gridworld}\nexperiments:\n  - id: e\n    environment: b\n    algorithm: {kind: q_learning}\n    policy: {kind: epsilon_greedy, epsilon: 0.1}\n    timesteps: 100\n    repetitions: 2\n    evaluate: {select_by: final_mean, repetitions: 4}\n  - id: g\n    environment: w\n    algorithm: {kind: q_learning}\n    policy: {kind: epsilon_greedy, epsilon: 0.1}\n    timesteps: 100\n    repetitions: 2\n",
            &Default::default(),
        )
        .unwrap();
        let c = &plan.experiments[0].configs[0];
        let e = evaluation_config(c, 4);
        assert_eq!((e.repetitions, e.stage), (4, Stage::Evaluation));
        assert_eq!(
            (e.id.as_str(), e.canonical.as_str()),
            (c.id.as_str(), c.canonical.as_str())
        );
        assert_ne!(e.cache_identity(), c.cache_identity());
        assert_ne!(e.seed(3, "e", 0), c.seed(3, "e", 0));
        // A problem family draws other problems; a fixed environment stays as it is.
        let (EnvSpec::Bandit(t), EnvSpec::Bandit(v)) = (&c.environment, &e.environment) else {
            panic!("a bandit");
        };
        assert_eq!(v.seed, crate::suite::seed::evaluation_instance_base(t.seed));
        let g = &plan.experiments[1].configs[0];
        assert_eq!(evaluation_config(g, 4).environment, g.environment);
        // The plan counts the evaluation stage's runs and steps.
        assert_eq!(plan.size(), (8, 800));
        assert_eq!(bound(&plan.experiments[0]), (4, 400, 0));
    }
}
