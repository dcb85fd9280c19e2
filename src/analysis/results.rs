//! The results data model: what `results.json` holds and the report renders.
//!
//! [`Results`] is self-contained: the report can be re-rendered from `results.json`
//! alone (`rlsuite report DIR`). It holds only deterministic content: no wall times,
//! dates or absolute paths, and only ordered maps.

use crate::analysis::smoothing::AppliedSmoothing;
use crate::run::outcome::QSnapshot;
use crate::suite::model::{CurveMetric, FigureSpec, Smoothing};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The results of a suite (the `results.json` contract).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// The suite's name.
    pub suite: String,
    pub seed: u64,
    pub rlsuite_version: String,
    /// The report title.
    pub title: String,
    /// Markdown description of the suite.
    pub description: String,
    /// SHA-256 of the suite file, hex.
    pub digest: String,
    /// The suite file as the user named it.
    pub file: String,
    /// The `--set` overrides applied, in order.
    pub overrides: Vec<String>,
    /// The command reproducing these results.
    pub command: String,
    /// Fraction of the budget the `final` metric averages over.
    pub final_fraction: f64,
    /// Points per curve.
    pub points: usize,
    /// How the intervals of summary metrics were computed.
    #[serde(default)]
    pub statistics: crate::suite::model::StatisticsOptions,
    pub experiments: Vec<ExperimentResult>,
    /// The suite's grading checks, evaluated.
    #[serde(default)]
    pub checks: Vec<crate::analysis::checks::CheckResult>,
    /// The agent x check table, when checks are evaluated per agent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grading: Option<crate::analysis::checks::Grading>,
}

/// One experiment's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentResult {
    pub id: String,
    pub title: String,
    pub description: String,
    /// Parameter paths that vary across configurations, in grid order.
    pub swept: Vec<String>,
    /// Parameters shared by every configuration.
    pub fixed: BTreeMap<String, serde_json::Value>,
    /// The figures to draw (one default figure when the suite declares none).
    pub figures: Vec<FigureSpec>,
    /// The smoothing the suite asked for (each curve records what was applied).
    pub smoothing: Smoothing,
    pub configs: Vec<ConfigResult>,
    /// Learning configurations ranked by `final_mean` (absent without learners).
    pub ranking: Option<Ranking>,
    /// Tune, then evaluate: the selected configuration on fresh repetitions (when the
    /// experiment has an `evaluate` stage).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluation: Option<crate::analysis::evaluation::Evaluation>,
    /// Summaries across environments (when the experiment sweeps `environment`): per
    /// group of configurations that differ only in their environment.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub aggregates: Vec<crate::analysis::aggregate::Aggregate>,
    /// Repetitions decided by the evidence: every look's tests, and why each
    /// configuration stopped (when the experiment is adaptive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<crate::analysis::sequential::Sequential>,
}

/// One configuration's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigResult {
    pub id: String,
    pub label: String,
    pub params: BTreeMap<String, serde_json::Value>,
    /// The environment's name in the suite.
    pub environment: String,
    /// The problem family its repetitions are drawn from, when the environment is one
    /// (`per_repetition: true`): repetition `r` of every configuration with the same
    /// `paired_on` runs on the same problem, so comparisons between them are paired
    /// (`docs/src/semantics.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paired_on: Option<String>,
    pub repetitions: u32,
    /// The timestep budget (for episode budgets: the mean timesteps per repetition,
    /// rounded).
    pub timesteps: u64,
    /// The episode budget, when the configuration has one.
    pub episodes: Option<u64>,
    /// Learning metrics (absent for Q-value iteration).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Metrics>,
    /// Q-value iteration's results (present for Q-value iteration only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dp: Option<DpSummary>,
    /// The greedy policies of the final Q-tables, evaluated exactly on the model
    /// (learning configurations with tables).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learned: Option<crate::analysis::learned::LearnedPolicy>,
    /// Curves at the plotted points.
    pub curves: Vec<Curve>,
    /// The Q-value iteration configuration on the same environment, if the suite has one.
    pub dp_reference: Option<DpReference>,
    /// `dp_reference.avg_reward_per_step - metrics.final_mean` (positive: below optimum).
    pub gap_to_optimum: Option<f64>,
    /// An external agent failed: the first failing repetition (in repetition order), where
    /// and why. A failed configuration has no metrics or curves, and checks on it fail.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<crate::run::agent::AgentFailure>,
    /// How an external agent's processes were confined on the machine that ran it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sandbox: Option<crate::suite::plan::Confinement>,
    /// Notes about how the configuration ran (e.g. an inherited `policy` an external
    /// agent ignores).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// Summary metrics of a learning configuration across repetitions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean reward per timestep over the last `final_fraction` of each repetition.
    pub final_mean: f64,
    /// 95% Student-t CI across repetitions (`null` with one repetition).
    pub final_ci95: Option<[f64; 2]>,
    pub final_sd: Option<f64>,
    /// Mean reward per timestep over the whole budget.
    pub auc_mean: f64,
    pub auc_ci95: Option<[f64; 2]>,
    pub auc_sd: Option<f64>,
    /// Episodes completed (terminated, not truncated) per repetition.
    pub episodes_mean: f64,
    pub episodes_ci95: Option<[f64; 2]>,
    /// Timesteps of the final segment (per repetition of the budget's length).
    pub final_timesteps: u64,
    /// Median and interquartile mean (25% trimmed) of the per-repetition final values.
    #[serde(default)]
    pub final_median: Option<f64>,
    #[serde(default)]
    pub final_iqm: Option<f64>,
    /// Episodes cut short per repetition (by `max_episode_length` or the end of the
    /// budget), beside `episodes_mean`, which counts terminated episodes only.
    #[serde(default)]
    pub truncated_mean: f64,
    /// Mean episode length (steps per episode, terminated or truncated) per repetition,
    /// averaged over repetitions, with its interval.
    #[serde(default)]
    pub episode_length_mean: Option<f64>,
    #[serde(default)]
    pub episode_length_ci95: Option<[f64; 2]>,
    /// Return per episode (episode budgets only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub returns: Option<ReturnMetrics>,
    /// The RMS error against the true values (prediction learners only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms: Option<RmsMetrics>,
    /// Planning learners' model-based updates (Dyna-Q, Dyna-Q+, prioritized sweeping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planning: Option<PlanningMetrics>,
    /// Per-repetition values, in repetition order.
    pub per_repetition: PerRepetition,
}

/// Return (sum of rewards) per episode, for episode budgets: each repetition's mean
/// return over its last `final_fraction` of episodes (`final`) and over all its
/// episodes (`all`), then the mean across repetitions with an interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReturnMetrics {
    /// Episodes in the final segment of repetition 0 (`round(final_fraction * episodes)`,
    /// at least one).
    pub final_episodes: u64,
    pub final_mean: f64,
    pub final_ci95: Option<[f64; 2]>,
    pub final_sd: Option<f64>,
    pub final_median: Option<f64>,
    pub final_iqm: Option<f64>,
    /// Mean return per episode over every episode.
    pub mean: f64,
    pub ci95: Option<[f64; 2]>,
    pub sd: Option<f64>,
}

/// The RMS error of a prediction learner's estimates against the true values, over the
/// non-terminal states, unweighted: each repetition's errors after the episodes
/// `episodes[0] ..= episodes[1]` averaged (`mean`), and its error after the last episode
/// (`final_mean`); then the mean across repetitions with an interval. Lower is better.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RmsMetrics {
    /// The episodes averaged, 1-based, inclusive.
    pub episodes: [u64; 2],
    pub mean: f64,
    pub ci95: Option<[f64; 2]>,
    pub sd: Option<f64>,
    /// After the last episode.
    pub final_mean: f64,
    pub final_ci95: Option<[f64; 2]>,
}

/// A planning learner's updates (`docs/src/planning.md`): the planning updates, counted
/// apart from the environment steps of the budget, and the updates (real and planning)
/// until the greedy path from the start first had the optimal length (Example 8.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanningMetrics {
    /// Planning updates over every repetition.
    pub updates_total: u64,
    /// Planning updates per repetition, with its interval.
    pub updates_mean: f64,
    pub updates_ci95: Option<[f64; 2]>,
    /// Repetitions whose greedy path became optimal within the budget.
    pub optimal_reached: u32,
    /// Updates until optimal per repetition, mean and interval; `null` unless every
    /// repetition reached it (a mean over those that did would flatter the learner).
    pub updates_to_optimal_mean: Option<f64>,
    pub updates_to_optimal_ci95: Option<[f64; 2]>,
    /// Their median, under the same condition.
    pub updates_to_optimal_median: Option<f64>,
}

/// Per-repetition scalar summaries, in repetition order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerRepetition {
    #[serde(rename = "final")]
    pub final_: Vec<f64>,
    pub auc: Vec<f64>,
    /// Terminated episodes.
    pub episodes: Vec<u64>,
    pub timesteps: Vec<u64>,
    /// Truncated episodes.
    #[serde(default)]
    pub truncated: Vec<u64>,
    /// Mean episode length.
    #[serde(default)]
    pub episode_length: Vec<f64>,
    /// Mean return per episode over the final episodes (episode budgets).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub return_final: Vec<f64>,
    /// Mean return per episode over all episodes (episode budgets).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub return_all: Vec<f64>,
    /// Prediction learners: the RMS error averaged over the experiment's `rms_episodes`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rms_error: Vec<f64>,
    /// Planning learners: the planning updates.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub planning_updates: Vec<u64>,
    /// Planning learners: the updates until optimal (`null`: not within the budget).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub updates_to_optimal: Vec<Option<u64>>,
}

/// A curve at its plotted points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    pub metric: CurveMetric,
    /// Timestep (1-based) or episode index (1-based).
    pub x: Vec<u64>,
    /// The smoothed mean across repetitions.
    pub mean: Vec<f64>,
    /// The 95% CI across repetitions of each repetition's smoothed curve (`null` where
    /// fewer than two repetitions reach the point).
    pub ci_low: Vec<Option<f64>>,
    pub ci_high: Vec<Option<f64>>,
    /// The unsmoothed mean across repetitions.
    pub raw_mean: Vec<f64>,
    /// Repetitions contributing to each point.
    pub n: Vec<u32>,
    /// The smoothing applied.
    pub smoothing: AppliedSmoothing,
    /// For `metric: indicator`: which indicator, and whether `x` counts timesteps or
    /// episodes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indicator: Option<CurveIndicator>,
    /// The kind of the band `ci_low`..`ci_high` (absent: pointwise Student-t).
    #[serde(
        default,
        skip_serializing_if = "crate::analysis::band::BandKind::is_student_t"
    )]
    pub band: crate::analysis::band::BandKind,
}

/// The indicator a curve plots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveIndicator {
    pub name: String,
    pub per: crate::run::indicator::Per,
}

/// Q-value iteration's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpSummary {
    pub v_start: f64,
    pub q_start: Vec<f64>,
    pub sweeps: u32,
    pub converged: bool,
    pub final_delta: f64,
    /// Exact optimal average reward per timestep (`null` if the greedy policy never
    /// terminates).
    pub avg_reward_per_step: Option<f64>,
    pub expected_return: Option<f64>,
    pub expected_length: Option<f64>,
    /// Greedy rollouts' estimate: `[mean, ci_low, ci_high]`.
    pub avg_reward_per_step_rollouts: [f64; 3],
    pub rollout_episodes: u64,
    pub rollout_steps: u64,
    /// Whether the exact value lies in the rollouts' CI.
    pub rollouts_agree: Option<bool>,
    pub n_actions: usize,
    /// Greedy action(s) of every state.
    pub greedy: Vec<Vec<usize>>,
    /// Recorded Q-tables (`q[s * n_actions + a]`), plus the final one. Empty in
    /// `results.json` when the tables are larger than [`INLINE_TABLE_ENTRIES`]: they are
    /// then in the file `tables` names.
    pub snapshots: Vec<QSnapshot>,
    /// The grid drawing, when the environment is a grid (and its tables are inline).
    pub layout: Option<GridLayout>,
    /// The drawing as panels, when the environment's cells hold several states (Taxi,
    /// Blackjack) and its tables are inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panels: Option<crate::run::env::panels::Panels>,
    /// Where the tables are when they are too large to be inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tables: Option<TableFile>,
}

/// The most Q-table entries (`states x actions`) a DP result keeps inline in
/// `results.json`, with its greedy actions and grid layout. A larger model's recorded
/// tables go to a sidecar file (`tables/<experiment>-c<N>-q.npy`), so `results.json`
/// stays a few MB at any model size; its greedy actions and layout are not kept (they
/// follow from the table and the suite).
pub const INLINE_TABLE_ENTRIES: usize = 65_536;

/// A DP result's recorded Q-tables in a sidecar file of the output folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableFile {
    /// The path in the output folder: a NumPy `.npy` file of little-endian float64, shape
    /// `[snapshots, states, actions]`, C order.
    pub file: String,
    pub shape: [usize; 3],
    /// The sweep after which each table was taken, in the file's order.
    pub sweeps: Vec<u32>,
    /// SHA-256 of the whole file, hex.
    pub sha256: String,
    /// The tables themselves, held in memory between the analysis and the report (and
    /// read back from the file by `rlsuite report`), never written into `results.json`.
    #[serde(skip)]
    pub held: std::sync::Arc<Vec<QSnapshot>>,
}

/// The grid drawing of a gridworld: the environment's layout, as results hold it.
pub use crate::run::env::Layout as GridLayout;

/// The DP optimum a learning configuration is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpReference {
    pub experiment: String,
    pub config: String,
    pub label: String,
    /// The optimal average reward per timestep (exact; the rollouts' mean if the exact
    /// value is unavailable).
    pub avg_reward_per_step: f64,
}

/// Configurations of an experiment ranked by `final_mean`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ranking {
    /// What is ranked and how, in words.
    pub criterion: String,
    /// Config ids, best first.
    pub order: Vec<String>,
    pub best: String,
    pub runner_up: Option<String>,
    /// The test used to compare the best with the runner-up.
    pub test: String,
    pub t: Option<f64>,
    pub df: Option<f64>,
    pub p_value: Option<f64>,
    /// The runner-up's Holm-corrected `p < 0.05`; `null` when the test is not possible
    /// (fewer than two repetitions or configurations).
    pub distinguishable: Option<bool>,
    /// The metric ranked: `final_mean`, or `return_final_mean` for episode budgets.
    #[serde(default)]
    pub metric: String,
    /// The best against every other configuration with as many repetitions, in rank order.
    #[serde(default)]
    pub comparisons: Vec<Comparison>,
    /// The best and every configuration it cannot be told apart from (Holm-corrected
    /// `p >= 0.05`, or untestable), in rank order. One id: the best is significantly best.
    #[serde(default)]
    pub tied_for_best: Vec<String>,
}

/// The best configuration against one other: Welch's test on the per-repetition values of
/// the ranked metric, Holm-corrected over all the ranking's comparisons, and the
/// probability that a repetition of the best beats one of the other.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The other configuration's id.
    pub config: String,
    /// Best's mean minus the other's.
    pub difference: f64,
    /// Its 95% interval from the test's own form: Welch's (independent repetitions) or the
    /// paired t interval of the mean difference (paired).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub difference_ci95: Option<[f64; 2]>,
    /// Paired comparisons: the 95% percentile bootstrap interval of the mean paired
    /// difference (whole pairs resampled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub difference_bootstrap_ci95: Option<[f64; 2]>,
    pub t: Option<f64>,
    pub df: Option<f64>,
    /// Welch's two-sided p-value, uncorrected.
    pub p_value: Option<f64>,
    /// Holm's step-down adjustment over the ranking's comparisons.
    pub p_holm: Option<f64>,
    /// `p_holm < 0.05`.
    pub significant: Option<bool>,
    /// The test: `welch` (independent repetitions) or `paired` (the two configurations'
    /// repetitions share their problems: a paired t-test on the differences, and the
    /// probability of improvement over the pairs).
    #[serde(default = "welch")]
    pub test: String,
    /// `P(best > other) + P(best = other) / 2` over pairs of repetitions.
    pub probability_of_improvement: Option<f64>,
    /// Its 95% percentile bootstrap interval (both samples resampled independently).
    pub probability_of_improvement_ci95: Option<[f64; 2]>,
}

fn welch() -> String {
    "welch".into()
}

impl Results {
    /// Whether any grading check failed.
    pub fn checks_failed(&self) -> bool {
        self.checks.iter().any(|c| !c.passed && !c.skipped)
    }
}
