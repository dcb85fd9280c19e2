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
    pub experiments: Vec<ExperimentResult>,
    /// The suite's grading checks, evaluated.
    #[serde(default)]
    pub checks: Vec<crate::analysis::checks::CheckResult>,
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
}

/// One configuration's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigResult {
    pub id: String,
    pub label: String,
    pub params: BTreeMap<String, serde_json::Value>,
    /// The environment's name in the suite.
    pub environment: String,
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
    /// Curves at the plotted points.
    pub curves: Vec<Curve>,
    /// The Q-value iteration configuration on the same environment, if the suite has one.
    pub dp_reference: Option<DpReference>,
    /// `dp_reference.avg_reward_per_step - metrics.final_mean` (positive: below optimum).
    pub gap_to_optimum: Option<f64>,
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
    /// Per-repetition values, in repetition order.
    pub per_repetition: PerRepetition,
}

/// Per-repetition scalar summaries, in repetition order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerRepetition {
    #[serde(rename = "final")]
    pub final_: Vec<f64>,
    pub auc: Vec<f64>,
    pub episodes: Vec<u64>,
    pub timesteps: Vec<u64>,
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
    /// Recorded Q-tables (`q[s * n_actions + a]`), plus the final one.
    pub snapshots: Vec<QSnapshot>,
    /// The grid drawing, when the environment is a grid.
    pub layout: Option<GridLayout>,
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
    /// `p < 0.05`; `null` when the test is not possible (fewer than two repetitions or
    /// configurations).
    pub distinguishable: Option<bool>,
}

impl Results {
    /// Whether any grading check failed.
    pub fn checks_failed(&self) -> bool {
        self.checks.iter().any(|c| !c.passed && !c.skipped)
    }
}
