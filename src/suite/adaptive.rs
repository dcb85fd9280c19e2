//! Repetitions decided by the evidence: the form of an experiment's `adaptive` setting,
//! and the repetition count it gives the configurations.
//!
//! An experiment with `adaptive: { min, max, batch, alpha, metric }` gives every learning
//! configuration `max` repetitions in the plan (the limits count the worst case before
//! any work), of which the executor runs `min`, then `batch` more at a time for the
//! configurations still in an undecided comparison ([`crate::exec::adaptive`]); the tests
//! are [`crate::analysis::sequential`]. Validation ([`problems`]) runs with the rest of
//! the suite's.

use crate::suite::expand::Problem;
use crate::suite::model::AdaptiveSpec;
use crate::suite::path::Path;
use crate::suite::plan::RunConfig;

/// The metrics an adaptive experiment can compare: per-repetition values of learners.
pub const METRICS: [&str; 5] = [
    "final_mean",
    "auc_mean",
    "return_final_mean",
    "return_mean",
    "rms_error_mean",
];

/// The fewest repetitions before the first test (a t-test needs two).
pub const MIN_FIRST: u32 = 2;

/// Problems of experiment `i`'s `adaptive` setting given its expanded configurations;
/// `sets_repetitions` names where the experiment itself sets repetitions, if it does.
pub fn problems(
    spec: &AdaptiveSpec,
    i: usize,
    configs: &[RunConfig],
    sets_repetitions: Option<Path>,
    has_evaluate: bool,
) -> Vec<Problem> {
    let at = Path::root().key("experiments").index(i).key("adaptive");
    let mut out = Vec::new();
    let mut bad = |path: Path, message: String| out.push(Problem { path, message });
    if let Some(p) = sets_repetitions {
        bad(
            p,
            "an adaptive experiment's repetitions are decided by its tests (`adaptive.min` to `adaptive.max`); expected no `repetitions` on the experiment or in its grid".into(),
        );
    }
    if has_evaluate {
        bad(
            at.clone(),
            "an experiment cannot both decide its repetitions by the evidence (`adaptive`) and tune, then evaluate (`evaluate`); expected one of them".into(),
        );
    }
    if spec.min < MIN_FIRST {
        bad(
            at.key("min"),
            format!(
                "expected at least {MIN_FIRST} repetitions before the first test, found {}",
                spec.min
            ),
        );
    }
    if spec.max < spec.min {
        bad(
            at.key("max"),
            format!(
                "expected `max` at least `min` ({}), found {}",
                spec.min, spec.max
            ),
        );
    } else if spec.max > crate::suite::HARD_MAX_REPETITIONS {
        bad(
            at.key("max"),
            format!(
                "expected at most {} repetitions, found {}",
                crate::suite::HARD_MAX_REPETITIONS,
                spec.max
            ),
        );
    }
    if spec.batch == 0 {
        bad(
            at.key("batch"),
            "expected at least 1 repetition per batch, found 0".into(),
        );
    }
    if !(spec.alpha > 0.0 && spec.alpha < 1.0) {
        bad(
            at.key("alpha"),
            format!(
                "expected an error rate strictly between 0 and 1, found {}",
                spec.alpha
            ),
        );
    }
    let learners: Vec<&RunConfig> = configs.iter().filter(|c| c.algorithm.learns()).collect();
    if !configs.is_empty() && learners.len() < 2 {
        bad(
            at.clone(),
            format!(
                "an adaptive experiment compares learning configurations, and this one has {}; expected at least 2",
                learners.len()
            ),
        );
    }
    if let Some(m) = spec.metric.as_deref() {
        if !METRICS.contains(&m) {
            let mut s = format!("unknown metric `{m}`");
            if let Some(d) = crate::suite::schema::did_you_mean(m, METRICS.iter().copied()) {
                s.push_str(&format!(" (did you mean `{d}`?)"));
            }
            bad(
                at.key("metric"),
                format!("{s}; expected one of {}", METRICS.join(", ")),
            );
        } else if m.starts_with("return_")
            && let Some(c) = learners.iter().find(|c| c.budget.episodes.is_none())
        {
            bad(
                at.key("metric"),
                format!(
                    "`{m}` needs an episode budget (`episodes: N`), but `{}` has a timestep budget",
                    c.label
                ),
            );
        } else if m == "rms_error_mean"
            && let Some(c) = learners.iter().find(|c| !c.algorithm.predicts())
        {
            bad(
                at.key("metric"),
                format!(
                    "`{m}` is a prediction learner's metric, and `{}` is not one",
                    c.label
                ),
            );
        }
    }
    out
}

/// Every learning configuration gets `max` repetitions (its id follows its count).
pub fn apply(spec: &AdaptiveSpec, configs: &mut [RunConfig]) {
    for c in configs.iter_mut().filter(|c| c.algorithm.learns()) {
        c.repetitions = spec.max;
        c.params
            .insert("repetitions".into(), serde_json::Value::from(spec.max));
        c.id = crate::suite::config::config_id(&c.canonical, spec.max);
    }
}
