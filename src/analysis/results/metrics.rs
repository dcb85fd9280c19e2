//! The summary metrics of a learning configuration in `results.json`: the final mean
//! reward per step with its interval, the returns of episode budgets, the RMS errors of
//! predictions, the planning counts, and each repetition's own values.

use serde::{Deserialize, Serialize};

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
