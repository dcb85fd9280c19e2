//! The suite's grading checks: what a check asserts of which configuration, its
//! points, who sees its outcome and which results (tuning or evaluation) it reads.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
