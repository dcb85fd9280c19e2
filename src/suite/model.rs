//! The suite file's types: the single source of truth for the format and its JSON schema.
//!
//! Everything a user can write in a suite file is declared here (the environment,
//! algorithm and policy parameters are declared beside their implementations in
//! [`crate::run`] and embedded through their registries). `suites/schema.json` is
//! generated from [`SuiteFile`]; a test fails when the committed file is stale.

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

/// A figure of learning curves.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Figure title.
    #[serde(default)]
    pub title: Option<String>,
    /// Parameter path with one panel per value (e.g. `repetitions`, `max_episode_length`).
    #[serde(default)]
    pub facet: Option<String>,
    /// Only configurations whose parameters have these values (path -> value).
    #[serde(default)]
    pub filter: BTreeMap<String, serde_json::Value>,
    /// What to plot: `reward` per timestep (default), or `episodes` completed against
    /// timesteps, or `return` per episode (episode-indexed), or `indicator`, or
    /// `episode_length` (steps per episode), or `cumulative_reward` against timesteps.
    #[serde(default)]
    pub metric: CurveMetric,
    /// A sensitivity figure instead of curves: the experiment's summary metric (with its
    /// interval) against this swept numeric parameter (e.g. `policy.epsilon`), one line per
    /// combination of the other swept parameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<String>,
    /// A sensitivity figure's x axis: logarithmic (`true`) or linear (`false`, as the
    /// book's step-size figures). Default: logarithmic for a geometric sweep (positive
    /// values spanning a factor of 8 or more), else linear.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_scale: Option<bool>,
    /// A performance profile instead of curves (Agarwal et al. 2021): for each threshold,
    /// the fraction of repetitions whose summary metric exceeds it, one line per
    /// configuration (those with the most repetitions, after `filter`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub performance_profile: bool,
    /// Learned-policy figures instead of curves, for environments with a map: for each
    /// configuration (after `filter`), the greedy policy and the Q-values of repetition
    /// 1's final Q-table drawn on the grid of a gridworld (`windy_gridworld`, `grid_map`,
    /// `frozen_lake`, `cliff_walking`), or the greedy policy drawn as panels on `taxi`
    /// (one map per passenger location and destination) and `blackjack` (Sutton & Barto
    /// Figure 5.2).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub learned_policy: bool,
    /// With `metric: indicator`: the name of one of the experiment's `indicators`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indicator: Option<String>,
}

/// The curve a figure plots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CurveMetric {
    /// Mean reward per timestep (the course's metric).
    #[default]
    Reward,
    /// Episodes completed against timesteps (Sutton & Barto, Figure 6.3).
    Episodes,
    /// Sum of rewards per episode, against episodes (Sutton & Barto, Example 6.6).
    Return,
    /// The fraction of repetitions in which an indicator (named by the figure's
    /// `indicator`) holds, against timesteps or episodes (Figures 2.2 and 6.5).
    Indicator,
    /// Prediction learners: the RMS error of the estimated state values against the true
    /// values, over the non-terminal states, after every episode (Example 6.2).
    RmsError,
    /// Steps per episode, against episodes (episode budgets; Sutton & Barto, Figure 8.2).
    EpisodeLength,
    /// Cumulative reward, against timesteps, unsmoothed (Figures 8.4 and 8.5).
    CumulativeReward,
}

/// Smoothing of the plotted mean curves (the raw mean stays in the results).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Smoothing {
    /// The filter.
    #[serde(default)]
    pub method: SmoothingMethod,
    /// Window length (odd, at most the curve length).
    #[serde(default = "default_window")]
    pub window: usize,
    /// Polynomial order of the Savitzky-Golay filter (less than the window).
    #[serde(default = "default_order")]
    pub order: usize,
}

fn default_window() -> usize {
    1001
}
fn default_order() -> usize {
    1
}

impl Default for Smoothing {
    fn default() -> Self {
        Smoothing {
            method: SmoothingMethod::SavitzkyGolay,
            window: default_window(),
            order: default_order(),
        }
    }
}

/// A smoothing filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SmoothingMethod {
    /// Savitzky-Golay (the course's choice, order 1).
    #[default]
    SavitzkyGolay,
    /// Centred moving average.
    MovingAverage,
    /// No smoothing.
    None,
}

/// Report options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ReportOptions {
    /// Smoothing of plotted curves.
    pub smoothing: Smoothing,
    /// Fraction of the budget at the end whose mean reward per step is the `final` metric.
    pub final_fraction: f64,
    /// Points per curve in figures and `curves.csv`.
    pub points: usize,
    /// Folder of Tera templates replacing the built-in ones (relative to the suite file).
    pub templates: Option<String>,
    /// How intervals of summary metrics are computed (Student-t by default, or a seeded
    /// bootstrap).
    pub statistics: StatisticsOptions,
}

/// How the intervals of summary metrics (final, AUC, returns, episode lengths) are
/// computed. Every interval is a 95% two-sided interval of the mean across repetitions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct StatisticsOptions {
    /// `student_t` (default) or `bootstrap`.
    pub interval: IntervalMethod,
    /// The bootstrap interval: `bca` (bias-corrected and accelerated, default) or
    /// `percentile`.
    pub bootstrap: BootstrapMethod,
    /// Bootstrap resamples of summary intervals, rankings and aggregates, 1 to 100000
    /// (the generator is derived from the suite seed, so intervals are byte-stable).
    pub resamples: u32,
    /// The bands of curves: `student_t` (default: the pointwise Student-t interval) or
    /// `bootstrap` (the pointwise percentile bootstrap interval over repetitions, seeded
    /// from the suite seed and the curve's identity).
    #[serde(skip_serializing_if = "BandMethod::is_student_t")]
    pub bands: BandMethod,
    /// Bootstrap resamples of each curve's band (with `bands: bootstrap`; default 1000;
    /// 1 to 100000).
    #[serde(skip_serializing_if = "is_default_band_resamples")]
    pub band_resamples: u32,
}

const DEFAULT_BAND_RESAMPLES: u32 = 1000;

fn is_default_band_resamples(n: &u32) -> bool {
    *n == DEFAULT_BAND_RESAMPLES
}

impl BandMethod {
    pub fn is_student_t(&self) -> bool {
        *self == BandMethod::StudentT
    }
}

/// The pointwise band of curves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BandMethod {
    /// Student-t interval at each plotted point.
    #[default]
    StudentT,
    /// Percentile bootstrap interval at each plotted point.
    Bootstrap,
}

impl Default for StatisticsOptions {
    fn default() -> Self {
        StatisticsOptions {
            interval: IntervalMethod::StudentT,
            bootstrap: BootstrapMethod::Bca,
            resamples: 10000,
            bands: BandMethod::StudentT,
            band_resamples: DEFAULT_BAND_RESAMPLES,
        }
    }
}

/// The interval of a mean across repetitions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum IntervalMethod {
    /// Student-t interval (mean +- t_{0.975, n-1} s / sqrt(n)).
    #[default]
    StudentT,
    /// Seeded bootstrap over repetitions (see `bootstrap`).
    Bootstrap,
}

/// The kind of bootstrap interval.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BootstrapMethod {
    /// Bias-corrected and accelerated (Efron & Tibshirani 1993, 14.3), as scipy.stats.bootstrap.
    #[default]
    Bca,
    /// Percentile interval.
    Percentile,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            smoothing: Smoothing::default(),
            final_fraction: 0.1,
            points: 400,
            templates: None,
            statistics: StatisticsOptions::default(),
        }
    }
}

/// A grading check evaluated after the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// What the check asserts, in words (shown in the report).
    pub name: String,
    /// The experiment whose results are checked.
    pub experiment: String,
    /// Selects the configuration: parameter path -> value (all must match exactly one).
    #[serde(default)]
    pub config: BTreeMap<String, serde_json::Value>,
    /// The metric: `final_mean`, `auc_mean`, `episodes_mean`, `gap_to_optimum` (the
    /// optimal average reward per step minus `final_mean`, when the suite has a Q-value
    /// iteration of the same environment), for episode budgets `return_final_mean` (mean
    /// return per episode over the final episodes) and `return_mean` (over all episodes),
    /// an interval bound such as `final_ci95_low`; of the greedy policy of each
    /// repetition's final Q-table, evaluated exactly on the model: `greedy_terminating`
    /// (the fraction of repetitions whose policy reaches a terminal state),
    /// `greedy_reward_per_step` (the mean exact average reward per timestep of the
    /// policies that terminate), `greedy_reward_per_step_ci95_low`, `greedy_return`,
    /// `greedy_optimal` (the fraction earning at least the DP optimum's average reward
    /// per timestep) and `greedy_gap_to_optimum`; or for Q-value iteration `sweeps`,
    /// `v_start`, `avg_reward_per_step`, `avg_reward_per_step_rollouts` (the greedy
    /// rollouts' mean); for prediction learners `rms_error_mean` (each repetition's RMS
    /// error averaged over the experiment's `rms_episodes`), `rms_error_ci95_low`,
    /// `rms_error_ci95_high` and `rms_error_final` (after the last episode), lower being
    /// better (`beats` passes when the error is lower); the error of an unknown metric
    /// lists them all.
    #[serde(default)]
    pub metric: Option<String>,
    /// Passes when the metric is strictly below this.
    #[serde(default)]
    pub below: Option<f64>,
    /// Passes when the metric is strictly above this.
    #[serde(default)]
    pub above: Option<f64>,
    /// Passes when the metric is higher than that of this other configuration of the same
    /// experiment (parameter path -> value).
    #[serde(default)]
    pub beats: Option<BTreeMap<String, serde_json::Value>>,
    /// Q-value iteration: passes when the exact optimal average reward per step lies in the
    /// greedy rollouts' 95% confidence interval.
    #[serde(default)]
    pub rollouts_agree: Option<bool>,
    /// Also require statistical significance at this level (in (0, 0.5]): for `beats`,
    /// Welch's two-sided t-test on the per-repetition values must give `p <` this (and
    /// the difference must point the right way); for `above`/`below`, the one-sided
    /// one-sample t-test of the mean against the bound. Needs a metric with
    /// per-repetition values (`final_mean`, `auc_mean`, `episodes_mean`,
    /// `return_final_mean`, `return_mean`, `episode_length_mean`).
    #[serde(default)]
    pub significance: Option<f64>,
    /// Which results the check reads: `tuning` (the default: the configurations of the
    /// experiment's grid) or `evaluation` (the configuration the experiment's `evaluate`
    /// stage selected, on its fresh repetitions, whose numbers the selection has not
    /// biased). With `evaluation` the stage picks the configuration, so `config`, `beats`
    /// and `rollouts_agree` do not apply.
    #[serde(default, skip_serializing_if = "CheckStage::is_tuning")]
    pub stage: CheckStage,
    /// The points a passed check earns (a failed one earns none): the check's weight in
    /// the grade files (`grades/grades.csv`, Gradescope's `max_score`).
    #[serde(default = "one_point", skip_serializing_if = "is_one_point")]
    #[schemars(range(min = 0.0, max = 1000000.0))]
    pub points: f64,
    /// Who sees the check's outcome, with Gradescope's values: `visible` (the default),
    /// `hidden` (only the instructor; a student's feedback page names the check but not
    /// its threshold or outcome), `after_due_date`, `after_published`. Every check counts
    /// for the grade whatever its visibility.
    #[serde(default, skip_serializing_if = "Visibility::is_visible")]
    pub visibility: Visibility,
}

fn one_point() -> f64 {
    1.0
}

fn is_one_point(p: &f64) -> bool {
    *p == 1.0
}

/// Who sees a check's outcome (Gradescope's `visibility` values).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Visibility {
    /// Everyone, at once.
    #[default]
    Visible,
    /// Only the instructor; the student sees that the check exists, not its outcome.
    Hidden,
    /// The student, once the due date has passed.
    AfterDueDate,
    /// The student, once the grades are published.
    AfterPublished,
}

impl Visibility {
    pub fn is_visible(&self) -> bool {
        *self == Visibility::Visible
    }

    /// The value as Gradescope writes it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Visibility::Visible => "visible",
            Visibility::Hidden => "hidden",
            Visibility::AfterDueDate => "after_due_date",
            Visibility::AfterPublished => "after_published",
        }
    }
}

/// The results a check reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CheckStage {
    /// The configurations of the experiment's grid (their tuning repetitions).
    #[default]
    Tuning,
    /// The configuration the `evaluate` stage selected, on its fresh repetitions.
    Evaluation,
}

impl CheckStage {
    pub fn is_tuning(&self) -> bool {
        *self == CheckStage::Tuning
    }
}
