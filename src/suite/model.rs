//! The suite file's types: the single source of truth for the format and its JSON schema.
//!
//! Everything a user can write in a suite file is declared here (the environment,
//! algorithm and policy parameters are declared beside their implementations in
//! [`crate::run`] and embedded through their registries). `suites/schema.json` is
//! generated from [`SuiteFile`]; a test fails when the committed file is stale.
//!
//! This file holds the suite, its settings and experiments (grids, the `evaluate` and
//! `adaptive` stages); the figures, the report options and the grading checks are in
//! `figure.rs`, `report.rs` and `check.rs`, re-exported here.

mod check;
mod figure;
mod report;

pub use check::{CheckSpec, CheckStage, Visibility};
pub use figure::{CurveMetric, FigureSpec};
pub use report::{
    BandMethod, BootstrapMethod, IntervalMethod, ReportOptions, Smoothing, SmoothingMethod,
    StatisticsOptions,
};

use crate::run::algo::AlgorithmSpec;
use crate::run::env::EnvSpec;
use crate::run::policy::PolicySpec;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A benchmark suite: environments, experiments with hyperparameter grids, and a seed.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// Short name (letters, digits, `_` and `-`); the default output folder is `reports/<name>/`.
    pub name: String,
    /// Title of the report.
    #[serde(default)]
    pub title: Option<String>,
    /// Markdown shown at the top of the report.
    #[serde(default)]
    pub description: Option<String>,
    /// Root seed: every run's generator is derived from it and the run's identity.
    pub seed: u64,
    /// Named environments the experiments refer to.
    pub environments: BTreeMap<String, EnvSpec>,
    /// Settings every experiment inherits and may override.
    #[serde(default)]
    pub defaults: Settings,
    /// Report options (smoothing, summary segment, curve resolution, templates).
    #[serde(default)]
    pub report: ReportOptions,
    /// The experiments, in report order.
    pub experiments: Vec<ExperimentDef>,
    /// Expectations evaluated after the run (grading checks).
    #[serde(default)]
    pub checks: Vec<CheckSpec>,
}

/// Settings of an experiment; all optional where inherited from `defaults`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Name of an environment under `environments`.
    #[serde(default)]
    pub environment: Option<String>,
    /// The algorithm and its parameters.
    /// Parameters may be left to a grid; each expanded configuration is checked whole.
    #[serde(default)]
    #[schemars(with = "Option<AlgorithmSpec>")]
    pub algorithm: Option<serde_json::Value>,
    /// The behaviour policy (every algorithm but Q-value iteration needs one).
    #[serde(default)]
    #[schemars(with = "Option<PolicySpec>")]
    pub policy: Option<serde_json::Value>,
    /// Budget: environment steps per repetition, across episodes.
    #[serde(default)]
    pub timesteps: Option<u64>,
    /// Budget: episodes per repetition (instead of `timesteps`).
    #[serde(default)]
    pub episodes: Option<u64>,
    /// Episodes are cut after this many steps and the environment reset.
    #[serde(default)]
    pub max_episode_length: Option<u64>,
    /// Independent repetitions of each configuration.
    #[serde(default)]
    pub repetitions: Option<u32>,
}

/// One experiment: settings plus a hyperparameter grid.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExperimentDef {
    /// Unique id (letters, digits, `_` and `-`); part of every run's seed.
    pub id: String,
    /// Title in the report.
    #[serde(default)]
    pub title: Option<String>,
    /// Markdown shown with the experiment in the report.
    #[serde(default)]
    pub description: Option<String>,
    /// Name of an environment under `environments`.
    #[serde(default)]
    pub environment: Option<String>,
    /// The algorithm and its parameters.
    /// Parameters may be left to a grid; each expanded configuration is checked whole.
    #[serde(default)]
    #[schemars(with = "Option<AlgorithmSpec>")]
    pub algorithm: Option<serde_json::Value>,
    /// The behaviour policy.
    #[serde(default)]
    #[schemars(with = "Option<PolicySpec>")]
    pub policy: Option<serde_json::Value>,
    /// Budget: environment steps per repetition.
    #[serde(default)]
    pub timesteps: Option<u64>,
    /// Budget: episodes per repetition.
    #[serde(default)]
    pub episodes: Option<u64>,
    /// Episodes are cut after this many steps.
    #[serde(default)]
    pub max_episode_length: Option<u64>,
    /// Independent repetitions of each configuration.
    #[serde(default)]
    pub repetitions: Option<u32>,
    /// Hyperparameter grid, scikit-learn's ParameterGrid convention: a mapping from a
    /// parameter path (`algorithm.learning_rate`, `policy.epsilon`, `repetitions`,
    /// `environment.wind_probability`, ...) to a list of values, whose cartesian product
    /// is swept; or a list of such mappings, the union of their products.
    #[serde(default)]
    pub grid: Option<Grid>,
    /// Figures of this experiment. The default figure (every configuration's reward
    /// curves in one panel) comes first unless a listed figure already plots curves:
    /// listing only sensitivity, profile or learned-policy figures keeps it.
    #[serde(default)]
    pub figures: Vec<FigureSpec>,
    /// Whether to draw the default figure (every configuration's reward curves in one
    /// panel) besides `figures`: `true` always, `false` never; unset, it is drawn unless
    /// a listed figure plots curves (of any metric).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default_figure: Option<bool>,
    /// Overrides the suite's smoothing for this experiment's figures.
    #[serde(default)]
    pub smoothing: Option<Smoothing>,
    /// Events to record in every learning repetition (e.g. "action `left` taken in state
    /// `A`", "an optimal action taken"); each gives a curve (figure `metric: indicator`).
    #[serde(default)]
    pub indicators: Vec<crate::run::indicator::IndicatorSpec>,
    /// Tune, then evaluate: after every configuration has run its (tuning) repetitions,
    /// the best by `select_by` is run again on `repetitions` fresh repetitions whose seeds
    /// are disjoint from every tuning seed; the report gives both, the evaluation being
    /// free of the selection's optimism.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluate: Option<EvaluateSpec>,
    /// Repetitions decided by the evidence: the configurations run in batches, and after
    /// each batch every pair not yet told apart is tested (a group-sequential procedure,
    /// `docs/src/statistics.md#repetitions-decided-by-the-evidence`); a configuration stops
    /// when all its comparisons are decided, the experiment when all are or every
    /// configuration has `max` repetitions. Replaces `repetitions` (the experiment and its
    /// grid may not set them; the suite's `defaults` are overridden).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveSpec>,
    /// Prediction experiments: the episodes `[first, last]` (1-based, inclusive) whose
    /// RMS errors each repetition averages for the `rms_error_mean` metric, its checks,
    /// rankings and sensitivity figures (the book's Figures 7.2 and 12.3 to 12.8 average
    /// the first 10: `[1, 10]`). Default: every episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_episodes: Option<[u64; 2]>,
}

/// Repetitions decided by the evidence (see `ExperimentDef::adaptive`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveSpec {
    /// Repetitions of every configuration before the first test (at least 2).
    pub min: u32,
    /// The most repetitions of any configuration.
    pub max: u32,
    /// Repetitions added to each undecided configuration after each test.
    pub batch: u32,
    /// The family-wise error rate over all pairs and all looks (default 0.05).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// The per-repetition metric compared, higher or (for `rms_error_mean`) lower being
    /// better: `final_mean`, `auc_mean`, `return_final_mean`, `return_mean`,
    /// `rms_error_mean`. Default: the metric the experiment's ranking uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metric: Option<String>,
}

fn default_alpha() -> f64 {
    0.05
}

/// The evaluation stage of an experiment (tune, then evaluate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EvaluateSpec {
    /// The summary metric the best configuration is selected by, higher being better as in
    /// the rankings: `final_mean`, `final_median`, `final_iqm`, `auc_mean`, and for episode
    /// budgets `return_final_mean`, `return_final_median`, `return_final_iqm`,
    /// `return_mean`. Among the configurations with the most repetitions; ties go to the
    /// first in configuration order.
    pub select_by: String,
    /// Fresh repetitions of the selected configuration (at least 2).
    pub repetitions: u32,
}

/// A grid: one mapping, or a list of mappings.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Grid {
    One(BTreeMap<String, Vec<serde_json::Value>>),
    Union(Vec<BTreeMap<String, Vec<serde_json::Value>>>),
}
