//! An experiment's plan after its grid is expanded: its smoothing (the default window
//! shrunk to the budget, a window too long reported), its fixed parameters, its adaptive
//! repetitions (or fixed ones under `--set repetitions`) and its `rms_episodes`.

use crate::suite::adaptive;
use crate::suite::expand::Problem;
use crate::suite::model::{AdaptiveSpec, ExperimentDef, ReportOptions, Smoothing, SmoothingMethod};
use crate::suite::overrides::Forced;
use crate::suite::path::{Path, Seg};
use crate::suite::plan::RunConfig;
use crate::suite::top;
use serde_json::Value;
use std::collections::BTreeMap;

/// An experiment the suite's smoothing window is too long for: its id, its shortest
/// budget and the budget's unit, the longest odd window it allows, the window.
pub(super) type TooLong = (String, u64, &'static str, u64, usize);

/// The smoothing of experiment `i`: its own or the suite's, the default window shrunk to
/// the shortest budget; a window given too long is a problem (the suite's is collected
/// in `too_long`, to be reported once for every experiment).
pub(super) fn smoothing(
    def: &ExperimentDef,
    i: usize,
    r: &ReportOptions,
    doc: &Value,
    configs: &[RunConfig],
    problems: &mut Vec<Problem>,
    too_long: &mut Vec<TooLong>,
) -> Smoothing {
    let at = |s: &str| Path::root().key(s);
    let smoothing = def.smoothing.clone().unwrap_or_else(|| r.smoothing.clone());
    let spath = if def.smoothing.is_some() {
        at("experiments").index(i).key("smoothing")
    } else {
        at("report").key("smoothing")
    };
    if def.smoothing.is_some() {
        top::check_smoothing(&smoothing, &spath, problems);
    }
    let mut smoothing = smoothing;
    let window_given = doc
        .pointer(&format!("/experiments/{i}/smoothing/window"))
        .is_some()
        || doc.pointer("/report/smoothing/window").is_some();
    // The shortest curve: the timestep budget, or for an episode budget the episodes.
    let shortest = configs
        .iter()
        .filter_map(|c| {
            c.budget
                .timesteps
                .map(|t| (t, "timesteps"))
                .or(c.budget.episodes.map(|e| (e, "episodes")))
        })
        .min();
    if smoothing.method != SmoothingMethod::None
        && let Some((min, unit)) = shortest
    {
        let odd = (if min % 2 == 1 { min } else { min - 1 }).max(1);
        if !window_given && smoothing.window as u64 > min {
            // The default window shrinks to the largest odd window the budget allows.
            smoothing.window = odd as usize;
            smoothing.order = smoothing.order.min(smoothing.window.saturating_sub(1));
        } else if smoothing.window as u64 > min {
            if def.smoothing.is_some() {
                problems.push(Problem { path: spath.key("window"), message: format!("the smoothing window ({}) is longer than the experiment's budget of {min} {unit}; expected an odd window of at most {odd}", smoothing.window) });
            } else {
                // Reported once for every experiment the suite's window is too long for.
                too_long.push((def.id.clone(), min, unit, odd, smoothing.window));
            }
        }
    }
    smoothing
}

/// The one problem of the suite's smoothing window being too long, naming every
/// experiment it is too long for.
pub(super) fn too_long_problem(too_long: &[TooLong]) -> Option<Problem> {
    let at = |s: &str| Path::root().key(s);
    let window = too_long.first().map(|t| t.4)?;
    let which: Vec<String> = too_long
        .iter()
        .map(|(id, min, unit, _, _)| format!("`{id}` ({min} {unit})"))
        .collect();
    let odd = too_long.iter().map(|t| t.3).min().unwrap_or(1);
    let (one, these) = if too_long.len() == 1 {
        ("experiment", format!("`{}`", too_long[0].0))
    } else {
        ("experiments", "each of them".to_string())
    };
    Some(Problem {
        path: at("report").key("smoothing").key("window"),
        message: format!(
            "the smoothing window ({window}) is longer than the budget of {one} {}; expected an odd window of at most {odd}, or give {these} its own `smoothing`",
            which.join(", ")
        ),
    })
}

/// The parameters every configuration shares: the first one's, less the swept ones.
pub(super) fn fixed(configs: &[RunConfig], swept: &[String]) -> BTreeMap<String, Value> {
    let mut fixed = BTreeMap::new();
    if let Some(first) = configs.first() {
        for (k, v) in &first.params {
            if !swept.contains(k) {
                fixed.insert(k.clone(), v.clone());
            }
        }
    }
    fixed
}

/// The adaptive setting of experiment `i`, checked and applied to its configurations
/// (every learner planned at `max`); none when `--set repetitions=N` fixes them.
#[allow(clippy::too_many_arguments)]
pub(super) fn adaptive(
    def: &ExperimentDef,
    i: usize,
    doc: &Value,
    grid_keys: &[String],
    forced: &[Forced],
    configs: &mut [RunConfig],
    notes: &mut Vec<String>,
    problems: &mut Vec<Problem>,
) -> Option<AdaptiveSpec> {
    let at = |s: &str| Path::root().key(s);
    // `--set repetitions=N` on an adaptive experiment: N fixed repetitions instead.
    let forced_reps = forced.iter().find(|(scope, path, _, _)| {
        scope.is_none_or(|s| s == i) && path.0 == [Seg::Key("repetitions".into())]
    });
    let adaptive_spec = match (&def.adaptive, forced_reps) {
        (Some(_), Some((_, _, _, text))) => {
            notes.push(format!(
                "`--set {text}` replaces the adaptive repetitions of experiment `{}`: it runs the repetitions set, fixed",
                def.id
            ));
            None
        }
        (spec, _) => spec.clone(),
    };
    if let Some(spec) = &adaptive_spec {
        let own = if doc
            .pointer(&format!("/experiments/{i}/repetitions"))
            .is_some()
        {
            Some(at("experiments").index(i).key("repetitions"))
        } else if grid_keys.iter().any(|k| k == "repetitions") {
            Some(at("experiments").index(i).key("grid"))
        } else {
            None
        };
        problems.extend(adaptive::problems(
            spec,
            i,
            configs,
            own,
            def.evaluate.is_some(),
        ));
        adaptive::apply(spec, configs);
    }
    adaptive_spec
}

/// `rms_episodes` of experiment `i`: a range of episodes within its budget, of an
/// experiment with a prediction learner.
pub(super) fn check_rms_episodes(
    def: &ExperimentDef,
    i: usize,
    configs: &[RunConfig],
    problems: &mut Vec<Problem>,
) {
    if let Some([first, last]) = def.rms_episodes {
        let at = Path::root().key("experiments").index(i).key("rms_episodes");
        let fewest = configs.iter().filter_map(|c| c.budget.episodes).min();
        if first == 0 || first > last {
            problems.push(Problem {
                path: at,
                message: format!(
                    "expected episodes [first, last] with 1 <= first <= last, found [{first}, {last}]"
                ),
            });
        } else if let Some(n) = fewest.filter(|&n| last > n) {
            problems.push(Problem {
                path: at,
                message: format!(
                    "the last episode ({last}) is beyond the experiment's budget of {n} episodes"
                ),
            });
        } else if !configs.iter().any(|c| c.algorithm.predicts()) {
            problems.push(Problem {
                path: at,
                message: "`rms_episodes` applies to prediction learners (td0, mc_prediction, n_step_td, td_lambda, true_online_td_lambda, offline_lambda_return), and this experiment has none".into(),
            });
        }
    }
}
