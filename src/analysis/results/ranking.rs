//! An experiment's ranking in `results.json`: its configurations ordered by the ranked
//! metric, the best against each other one (Welch's or the paired test, Holm-corrected,
//! the probability of improvement), and those tied for best.

use serde::{Deserialize, Serialize};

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
