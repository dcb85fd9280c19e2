//! Tune, then evaluate: which configuration an experiment's `evaluate` stage selects,
//! and the evaluation's place in the results.
//!
//! [`select`] picks, among the learning configurations with the most (tuning)
//! repetitions, the one with the highest `select_by` (higher is better, as in the
//! rankings); ties go to the first in configuration order, so with `select_by` the
//! ranked metric the selection is the ranking's best. The selected configuration is then
//! run on fresh repetitions ([`crate::exec::evaluate`]); [`Evaluation`] holds both what
//! was selected and its results on those repetitions. The tuning figures of the selected
//! configuration are optimistically biased (it was chosen because they were high, on the
//! very repetitions they average); the evaluation's are not.

use crate::analysis::results::ConfigResult;
use crate::suite::model::EvaluateSpec;
use serde::{Deserialize, Serialize};

/// The evaluation stage of one experiment (`results.json`: `experiments[i].evaluation`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The metric the configuration was selected by.
    pub select_by: String,
    /// Evaluation repetitions asked for.
    pub repetitions: u32,
    /// How many configurations the selection chose among (those with the most
    /// repetitions and a value of `select_by`).
    pub candidates: u32,
    /// The id of the selected configuration (absent when none could be selected).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selected: Option<String>,
    /// Its label.
    #[serde(default)]
    pub label: String,
    /// Its value of `select_by` on the tuning repetitions (optimistically biased).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuning_value: Option<f64>,
    /// Its value of `select_by` on the evaluation repetitions (not biased by the selection).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluation_value: Option<f64>,
    /// The selected configuration's results on the fresh repetitions: metrics with their
    /// intervals, per-repetition values and curves, like any configuration's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<ConfigResult>,
    /// Why there is no result, when there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The index (in `configs`) of the configuration the evaluation stage selects: the
/// highest `select_by` among the learning configurations with the most repetitions,
/// the first in configuration order among equals. `None` when no configuration has a
/// value (every one failed, or none learns).
pub fn select(configs: &[ConfigResult], select_by: &str) -> Option<usize> {
    let valued: Vec<(usize, f64, u32)> = configs
        .iter()
        .enumerate()
        .filter(|(_, c)| c.metrics.is_some())
        .filter_map(|(i, c)| {
            crate::analysis::checks::metric(c, select_by).map(|v| (i, v, c.repetitions))
        })
        .collect();
    let most = valued.iter().map(|v| v.2).max()?;
    let mut best: Option<(usize, f64)> = None;
    for &(i, v, reps) in &valued {
        if reps == most && best.is_none_or(|(_, b)| v > b) {
            best = Some((i, v));
        }
    }
    best.map(|b| b.0)
}

/// How many configurations [`select`] chooses among.
fn candidates(configs: &[ConfigResult], select_by: &str) -> u32 {
    let valued: Vec<u32> = configs
        .iter()
        .filter(|c| c.metrics.is_some())
        .filter(|c| crate::analysis::checks::metric(c, select_by).is_some())
        .map(|c| c.repetitions)
        .collect();
    let most = valued.iter().copied().max().unwrap_or(0);
    valued.iter().filter(|&&r| r == most).count() as u32
}

/// The evaluation of an experiment from its tuning results and, when it ran, the
/// selected configuration's result on the fresh repetitions.
pub fn evaluation(
    spec: &EvaluateSpec,
    tuning: &[ConfigResult],
    result: Option<ConfigResult>,
) -> Evaluation {
    let picked = select(tuning, &spec.select_by).map(|i| &tuning[i]);
    let evaluation_value = result
        .as_ref()
        .and_then(|r| crate::analysis::checks::metric(r, &spec.select_by));
    let note = match (&picked, &result) {
        (None, _) => Some(format!(
            "no configuration has a value of {} (every one failed or none learns), so none was selected",
            spec.select_by
        )),
        (Some(_), None) => Some("the evaluation repetitions were not run".to_string()),
        (Some(_), Some(r)) if r.failure.is_some() => {
            Some("the selected configuration failed on its evaluation repetitions".to_string())
        }
        _ => None,
    };
    Evaluation {
        select_by: spec.select_by.clone(),
        repetitions: spec.repetitions,
        candidates: candidates(tuning, &spec.select_by),
        selected: picked.map(|c| c.id.clone()),
        label: picked.map(|c| c.label.clone()).unwrap_or_default(),
        tuning_value: picked.and_then(|c| crate::analysis::checks::metric(c, &spec.select_by)),
        evaluation_value,
        result,
        note,
    }
}
