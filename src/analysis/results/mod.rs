//! The results data model: what `results.json` holds and the report renders.
//!
//! [`Results`] is self-contained: the report can be re-rendered from `results.json`
//! alone (`rlsuite report DIR`). It holds only deterministic content: no wall times,
//! dates or absolute paths, and only ordered maps.

mod dp;
mod metrics;
mod ranking;

pub use dp::{DpReference, DpSummary, GridLayout, INLINE_TABLE_ENTRIES, TableFile};
pub use metrics::{Metrics, PerRepetition, PlanningMetrics, ReturnMetrics, RmsMetrics};
pub use ranking::{Comparison, Ranking};

use crate::analysis::smoothing::AppliedSmoothing;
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

impl Results {
    /// Whether any grading check failed.
    pub fn checks_failed(&self) -> bool {
        self.checks.iter().any(|c| !c.passed && !c.skipped)
    }
}
