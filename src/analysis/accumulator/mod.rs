//! [`ConfigAccumulator`]: one configuration's repetitions in, in repetition order, its
//! [`ConfigResult`] out (curves, summaries with intervals, learned policies, DP
//! summaries), holding running sums and per-repetition scalars only. A learning
//! repetition is added by `learning.rs`, the result is built by `finish.rs`.

use super::curve_acc::{CurveAcc, EpisodesAcc};
use super::stats::Welford;
use super::*;
use crate::run::algo::AlgorithmSpec;
use crate::run::env::Layout;
use crate::run::env::panels::Panels;
use crate::run::outcome::{DpOutcome, LearningOutcome, Outcome, QSnapshot};
use crate::suite::model::{CurveMetric, IntervalMethod, Smoothing, StatisticsOptions};
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};
use std::collections::BTreeMap;

mod finish;
mod learning;
use learning::LearningAcc;

/// Aggregates one configuration's repetitions online, in repetition order.
#[derive(Clone)]
pub struct ConfigAccumulator {
    id: String,
    /// The configuration's identity in bootstrap seeds (`<id>/evaluation` for the
    /// evaluation stage, so its resamples differ from the tuning ones).
    seed_id: String,
    experiment: String,
    seed: u64,
    statistics: StatisticsOptions,
    label: String,
    params: BTreeMap<String, serde_json::Value>,
    environment: String,
    budget_timesteps: Option<u64>,
    budget_episodes: Option<u64>,
    final_fraction: f64,
    points: usize,
    smoothing: Smoothing,
    layout: Option<GridLayout>,
    panels: Option<Panels>,
    indicators: Vec<crate::run::indicator::IndicatorSpec>,
    rms_episodes: Option<[u64; 2]>,
    /// Whether a figure plots steps per episode, cumulative reward.
    wants: [bool; 2],
    pushed: u32,
    bands: band::BandOrigin,
    learning: LearningAcc,
    dp: Option<DpSummary>,
    /// The final tables' greedy policies (learning configurations).
    learned: Option<learned::LearnedAcc>,
    failure: Option<crate::run::agent::AgentFailure>,
    notes: Vec<String>,
    paired_on: Option<String>,
}

impl ConfigAccumulator {
    /// An accumulator for `config` of `experiment`. For Q-value iteration it asks the
    /// environment for its grid layout (for the Q-grid figure).
    pub fn new(plan: &Plan, experiment: &PlannedExperiment, config: &RunConfig) -> Self {
        let dp = matches!(config.algorithm, AlgorithmSpec::QValueIteration(_));
        let layout = dp.then(|| config.environment.layout()).flatten();
        let mut acc = Self::with_layout(plan, experiment, config, layout);
        acc.panels = dp.then(|| config.environment.panels()).flatten();
        acc
    }

    /// As [`Self::new`] with the grid layout given (or none).
    pub fn with_layout(
        plan: &Plan,
        experiment: &PlannedExperiment,
        config: &RunConfig,
        layout: Option<Layout>,
    ) -> Self {
        ConfigAccumulator {
            id: config.id.clone(),
            seed_id: match config.stage {
                crate::suite::plan::Stage::Tuning => config.id.clone(),
                crate::suite::plan::Stage::Evaluation => format!("{}/evaluation", config.id),
            },
            experiment: experiment.id.clone(),
            seed: plan.suite.seed,
            statistics: plan.report.statistics.clone(),
            label: config.label.clone(),
            params: config.params.clone(),
            environment: config.environment_name.clone(),
            paired_on: paired_on(config),
            budget_timesteps: config.budget.timesteps,
            budget_episodes: config.budget.episodes,
            final_fraction: plan.report.final_fraction,
            points: plan.report.points,
            smoothing: experiment.smoothing.clone(),
            layout,
            panels: None,
            indicators: experiment.indicators.clone(),
            rms_episodes: experiment.rms_episodes,
            wants: [CurveMetric::EpisodeLength, CurveMetric::CumulativeReward]
                .map(|m| experiment.figures.iter().any(|f| f.metric == m)),
            pushed: 0,
            bands: band::BandOrigin::new(plan, experiment, config),
            learning: LearningAcc::default(),
            dp: None,
            // A prediction learner's table holds state values: no greedy policy.
            learned: (!matches!(config.algorithm, AlgorithmSpec::QValueIteration(_))
                && !config.algorithm.predicts())
            .then(|| {
                // Repetition 1's table is kept for the configurations a learned-policy
                // figure draws, and for external agents (their feedback pages draw it).
                let keep = config.agent.is_some()
                    || experiment.figures.iter().any(|f| {
                        f.learned_policy
                            && crate::suite::check_form::matches(&config.params, &f.filter)
                    });
                learned::LearnedAcc::new(&config.environment, keep)
            }),
            failure: None,
            notes: config.notes.clone(),
        }
    }

    /// Add the next repetition (repetitions must come in order 0, 1, 2, ...).
    pub fn push(&mut self, outcome: &Outcome) {
        self.pushed += 1;
        match outcome {
            Outcome::Learning(o) => self.push_learning(o),
            Outcome::Dp(d) => {
                self.dp = Some(dp_summary(d, self.layout.clone(), self.panels.clone()))
            }
            Outcome::Failed(f) => {
                // The first real failure in repetition order (not a skipped repetition).
                if self.failure.as_ref().is_none_or(|g| {
                    g.phase == crate::run::agent::SKIPPED && f.phase != crate::run::agent::SKIPPED
                }) {
                    self.failure = Some(f.clone());
                }
            }
        }
    }

    /// The 95% interval of the mean of `xs` by the suite's method; `what` names the
    /// metric in the bootstrap's seed (`experiment/config/what`).
    fn interval(&self, xs: &[f64], what: &str) -> Option<[f64; 2]> {
        match self.statistics.interval {
            IntervalMethod::StudentT => stats::summarize(xs).ci95(),
            IntervalMethod::Bootstrap => bootstrap::mean_interval(
                xs,
                self.seed,
                &format!("{}/{}/{what}", self.experiment, self.seed_id),
                self.statistics.resamples,
                self.statistics.bootstrap,
            ),
        }
    }
}

/// The problem family of `config`'s repetitions (`name:digest` of the environment as
/// configured), when its environment draws a problem per repetition.
fn paired_on(config: &RunConfig) -> Option<String> {
    let family = matches!(
        config.environment.for_repetition(0),
        std::borrow::Cow::Owned(_)
    );
    family.then(|| {
        let spec = config
            .params
            .get("environment")
            .map(|v| v.to_string())
            .unwrap_or_default();
        let digest = crate::suite::seed::sha256_hex(spec.as_bytes());
        format!("{}:{}", config.environment_name, &digest[..16])
    })
}

fn dp_summary(d: &DpOutcome, layout: Option<GridLayout>, panels: Option<Panels>) -> DpSummary {
    let mut snapshots = d.snapshots.clone();
    if snapshots.last().is_none_or(|s| s.sweep != d.sweeps) {
        snapshots.push(QSnapshot {
            sweep: d.sweeps,
            q: d.q.clone(),
        });
    }
    let r = &d.rollouts;
    let large = d.q.len() > super::results::INLINE_TABLE_ENTRIES;
    let (greedy, layout, panels, tables) = if large {
        let held = std::sync::Arc::new(std::mem::take(&mut snapshots));
        let sweeps = held.iter().map(|s| s.sweep).collect();
        let shape = [held.len(), d.q.len() / d.n_actions.max(1), d.n_actions];
        // The file's name and digest are set by the report, which writes it.
        let file = super::results::TableFile {
            file: String::new(),
            shape,
            sweeps,
            sha256: String::new(),
            held,
        };
        (Vec::new(), None, None, Some(file))
    } else {
        (d.greedy.clone(), layout, panels, None)
    };
    DpSummary {
        v_start: d.v_start,
        q_start: d.q_start.clone(),
        sweeps: d.sweeps,
        converged: d.converged,
        final_delta: d.final_delta,
        avg_reward_per_step: d.avg_reward_per_step.filter(|v| v.is_finite()),
        expected_return: d.expected_return.filter(|v| v.is_finite()),
        expected_length: d.expected_length.filter(|v| v.is_finite()),
        avg_reward_per_step_rollouts: [r.mean, r.ci_low, r.ci_high],
        rollout_episodes: r.episodes,
        rollout_steps: r.steps,
        rollouts_agree: d
            .avg_reward_per_step
            .map(|v| v >= r.ci_low && v <= r.ci_high),
        n_actions: d.n_actions,
        greedy,
        snapshots,
        layout,
        panels,
        tables,
    }
}
