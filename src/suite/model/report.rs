//! The suite's report options: smoothing of the plotted curves, the `final` metric's
//! fraction, points per curve, templates, and how intervals and bands are computed.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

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
