//! Suite files: load, validate, expand.
//!
//! [`load_plan`] is the whole front of the pipeline: read the file ([`yaml`]), apply
//! `--set` overrides, check the document against the JSON schema generated from
//! [`model`] ([`schema`]), check it semantically, and expand every experiment's grid
//! ([`expand`]) into a [`plan::Plan`]. All problems are reported at once, each with the
//! file, the line and column where it has one ([`path::locate`]) and the path inside the
//! suite.

pub mod adaptive;
pub mod agent;
pub mod agent_folder;
pub mod check_form;
pub mod checks;
pub mod config;
pub mod evaluate;
pub mod expand;
pub mod figures;
pub mod file;
pub mod label;
pub mod limits;
pub mod model;
pub mod model_files;
pub mod overrides;
pub mod path;
pub mod plan;
pub mod recover;
pub mod schema;
pub mod seed;
pub mod selector;
pub mod top;
pub mod yaml;

use crate::error::{Diagnostic, Error, Result};
use crate::suite::expand::{Context, Problem};
use crate::suite::model::SuiteFile;
use crate::suite::path::{Path, Seg};
use crate::suite::plan::{Plan, PlannedExperiment, SuiteMeta};
use serde_json::{Map, Value};
use std::collections::BTreeSet;

pub use limits::{
    HARD_MAX_CONFIGS, HARD_MAX_REPETITIONS, HARD_MAX_RUNS, MAX_BAND_RESAMPLES, MAX_FILE_BYTES,
    MAX_ID_LEN, MAX_MAGNITUDE, MAX_RUNS, MAX_STEPS, config_step_bound,
};

/// Options of loading.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `--set path=value` overrides, in order.
    pub overrides: Vec<String>,
    /// Accept a suite that expands to more than [`MAX_RUNS`] runs or [`MAX_STEPS`] steps.
    pub allow_large: bool,
}

/// Read, validate and expand the suite file at `file`.
pub fn load_plan(file: &str, opts: &LoadOptions) -> Result<Plan> {
    let bytes = read_suite_file(file)?;
    let text = String::from_utf8(bytes).map_err(|_| {
        Error::Invalid(vec![Diagnostic {
            file: file.into(),
            line: None,
            path: String::new(),
            message: "the file is not valid UTF-8 text".into(),
        }])
    })?;
    // A UTF-8 byte-order mark (some editors write one) is not part of the YAML.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let base = std::path::Path::new(file)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    load_plan_in(&display_path(file), text, opts, base)
}

/// Read a suite file: a regular file (a FIFO, a device or a folder is refused without
/// reading it, and never blocks; [`file`]) of at most [`MAX_FILE_BYTES`].
fn read_suite_file(name: &str) -> Result<Vec<u8>> {
    file::read(std::path::Path::new(name), MAX_FILE_BYTES).map_err(|e| match e {
        file::FileError::TooBig(n, _) => Error::Invalid(vec![Diagnostic {
            file: display_path(name),
            line: None,
            path: String::new(),
            message: format!(
                "the file has {n} bytes or more; a suite file may have at most {MAX_FILE_BYTES}"
            ),
        }]),
        e => Error::Usage(format!("cannot read suite file {name}: {e}")),
    })
}

/// How a suite file is named in diagnostics and outputs: relative to the current folder
/// (`./a.yaml` is `a.yaml`); an absolute path outside it is reduced to the file name, so
/// no absolute path reaches a report.
pub fn display_path(file: &str) -> String {
    let p = std::path::Path::new(file);
    let rel = if p.is_absolute() {
        match std::env::current_dir()
            .ok()
            .and_then(|cwd| p.strip_prefix(cwd).ok().map(|r| r.to_path_buf()))
        {
            Some(r) => r,
            None => p
                .file_name()
                .map(std::path::PathBuf::from)
                .unwrap_or_else(|| p.to_path_buf()),
        }
    } else {
        p.components()
            .filter(|c| !matches!(c, std::path::Component::CurDir))
            .collect()
    };
    rel.to_string_lossy().into_owned()
}

/// Validate and expand suite `text`; `file` names it in diagnostics.
pub fn load_plan_from_str(file: &str, text: &str, opts: &LoadOptions) -> Result<Plan> {
    let base = std::path::Path::new(file)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    load_plan_in(file, text, opts, base)
}

/// As [`load_plan_from_str`], with external agents' paths relative to `base_dir`.
pub fn load_plan_in(
    file: &str,
    text: &str,
    opts: &LoadOptions,
    base_dir: &std::path::Path,
) -> Result<Plan> {
    let diag_in_file = |path: &Path, message: String| Diagnostic {
        file: file.into(),
        line: path::locate(text, path),
        path: path.to_string(),
        message,
    };
    let mut doc = match yaml::parse(text) {
        Ok(v) => v,
        Err(e) => {
            let p = e.path.as_deref().and_then(Path::parse);
            return Err(Error::Invalid(vec![Diagnostic {
                file: file.into(),
                line: e
                    .line
                    .or_else(|| p.as_ref().and_then(|p| path::locate(text, p))),
                path: e.path.unwrap_or_default(),
                message: e.message,
            }]));
        }
    };
    if doc.is_null() {
        return Err(Error::Invalid(vec![Diagnostic { file: file.into(), line: None, path: String::new(), message: "the file is empty; expected a suite mapping with `name`, `seed`, `environments` and `experiments`".into() }]));
    }

    // --set overrides: document paths are applied now, experiment settings after expansion.
    let root_schema = schema::suite_schema();
    let top_keys: Vec<String> = root_schema
        .get("properties")
        .and_then(Value::as_object)
        .map(|p| p.keys().cloned().collect())
        .unwrap_or_default();
    let overrides::Applied { forced, overridden } =
        overrides::apply(&mut doc, &opts.overrides, &top_keys).map_err(Error::Invalid)?;
    let diag =
        |path: &Path, message: String| match overridden.iter().find(|(p, _)| path.starts_with(p)) {
            Some((p, o)) => Diagnostic {
                file: "--set".into(),
                line: None,
                path: o.clone(),
                message: if path == p {
                    message
                } else {
                    format!("{path}: {message}")
                },
            },
            None => diag_in_file(path, message),
        };

    // 0. Numbers of extreme magnitude, wherever they are (rewards of 1e308 overflow a
    // return; a temperature of 1e300 overflows an exponential).
    let mut extreme = Vec::new();
    limits::extreme_numbers(&doc, &Path::root(), &mut extreme);
    if !extreme.is_empty() {
        return Err(Error::Invalid(
            extreme.into_iter().map(|(p, m)| diag(&p, m)).collect(),
        ));
    }

    // 1. The schema: whole-number floats (`timesteps: 2e4`) where integers belong are
    // integers; then every violation, located.
    schema::integralize(&mut doc, &root_schema, &root_schema);
    let mut violations = Vec::new();
    schema::validate(
        &doc,
        &root_schema,
        &root_schema,
        &Path::root(),
        &mut violations,
    );
    // A schema error takes its part of the suite out (`recover`); the rest is checked on,
    // so one pass reports every independent problem.
    let mut broken = recover::Broken::default();
    let mut early: Vec<Diagnostic> = Vec::new();
    for v in violations {
        broken.classify(&v.path, &v.message, &top_keys);
        early.push(diag(&v.path, v.message));
    }
    let fatal = |mut ds: Vec<Diagnostic>| {
        ds.sort_by_key(|d| (d.line.map_or((usize::MAX, 0), |l| l), d.path.clone()));
        ds.dedup();
        Error::Invalid(ds)
    };
    if broken.fatal {
        return Err(fatal(early));
    }
    broken.sanitize(&mut doc, &top_keys);
    let suite: SuiteFile = match serde_json::from_value(doc.clone()) {
        Ok(s) => s,
        Err(e) if early.is_empty() => {
            return Err(Error::Invalid(vec![diag(&Path::root(), e.to_string())]));
        }
        Err(_) => return Err(fatal(early)),
    };

    // 2. Suite-level semantics.
    let mut problems = top::problems(&suite, &broken);
    let at = |s: &str| Path::root().key(s);
    let r = &suite.report;

    // Sizes, from the document before anything is expanded.
    limits::check_grid_sizes(&doc, opts.allow_large, &diag)?;
    // 3. Expansion.
    let empty = Map::new();
    let doc_obj = doc.as_object().expect("validated: a mapping");
    let envs = doc_obj
        .get("environments")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let defaults = doc_obj
        .get("defaults")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let strict = schema::strict_schema();
    let agent_files = agent::FileDigests::default();
    let model_files = model_files::ModelFiles::default();
    let ctx = Context {
        root_schema: &strict,
        environments: envs,
        defaults,
        forced: &forced,
        base_dir,
        excused: Default::default(),
        broken_environments: &broken.environments,
        agent_files: &agent_files,
        model_files: &model_files,
    };
    let exps_json = doc_obj
        .get("experiments")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut experiments = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    // Experiments with a problem: their checks are not evaluated (no follow-on errors).
    let mut failed: BTreeSet<String> = BTreeSet::new();
    let mut set_problems: std::collections::BTreeMap<Problem, Vec<String>> = Default::default();
    let mut too_long: Vec<(String, u64, &str, u64, usize)> = Vec::new();
    for (i, (def, ej)) in suite.experiments.iter().zip(&exps_json).enumerate() {
        let Some(ej) = ej.as_object() else { continue };
        if broken.experiments.contains(&i) {
            failed.insert(def.id.clone());
            continue;
        }
        let before = problems.len();
        let ctx = Context {
            excused: broken.excused(i),
            ..ctx
        };
        let (mut configs, grid_keys) = expand::expand_experiment(&ctx, i, ej, &mut problems);
        notes.extend(overrides::replaced_sweeps(
            &forced, i, &def.id, ej, &grid_keys,
        ));
        if problems.len() > before || configs.is_empty() {
            failed.insert(def.id.clone());
        }
        // A `--set` override applies to every experiment: say which ones it trips on, in
        // one error per mistake.
        for p in problems.split_off(before) {
            if matches!(p.path.0.first(), Some(Seg::Key(k)) if k.starts_with("--set ")) {
                let ids = set_problems.entry(p).or_default();
                if !ids.contains(&def.id) {
                    ids.push(def.id.clone());
                }
            } else {
                problems.push(p);
            }
        }
        // Identical configurations (e.g. after `--set repetitions=2`) run once.
        let mut seen = BTreeSet::new();
        configs.retain(|c| seen.insert(c.id.clone()));
        let swept = label::swept_params(&configs, &grid_keys);
        for c in &mut configs {
            c.label = label::label(c, &swept, &grid_keys);
        }
        let smoothing = def.smoothing.clone().unwrap_or_else(|| r.smoothing.clone());
        let spath = if def.smoothing.is_some() {
            at("experiments").index(i).key("smoothing")
        } else {
            at("report").key("smoothing")
        };
        if def.smoothing.is_some() {
            top::check_smoothing(&smoothing, &spath, &mut problems);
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
        if smoothing.method != model::SmoothingMethod::None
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
        let mut fixed = std::collections::BTreeMap::new();
        if let Some(first) = configs.first() {
            for (k, v) in &first.params {
                if !swept.contains(k) {
                    fixed.insert(k.clone(), v.clone());
                }
            }
        }
        figures::check(
            def,
            i,
            &configs,
            &swept,
            !opts.overrides.is_empty(),
            &mut problems,
        );
        figures::indicator_checks(def, i, &configs, &mut problems);
        if let Some(spec) = &def.evaluate {
            problems.extend(evaluate::problems(spec, i, &configs));
        }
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
                &configs,
                own,
                def.evaluate.is_some(),
            ));
            adaptive::apply(spec, &mut configs);
        }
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
        experiments.push(PlannedExperiment {
            adaptive: adaptive_spec,
            rms_episodes: def.rms_episodes,
            evaluate: def.evaluate.clone(),
            indicators: def.indicators.clone(),
            id: def.id.clone(),
            title: def.title.clone().unwrap_or_else(|| def.id.clone()),
            description: def.description.clone().unwrap_or_default(),
            swept,
            fixed,
            figures: def.figures.clone(),
            default_figure: def.default_figure,
            smoothing,
            configs,
        });
    }

    if let Some(window) = too_long.first().map(|t| t.4) {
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
        problems.push(Problem {
            path: at("report").key("smoothing").key("window"),
            message: format!("the smoothing window ({window}) is longer than the budget of {one} {}; expected an odd window of at most {odd}, or give {these} its own `smoothing`", which.join(", ")),
        });
    }

    // Checks: their form, and selectors that pick exactly one configuration.
    for (i, c) in suite.checks.iter().enumerate() {
        if broken.checks.contains(&i) {
            continue;
        }
        // Under `--set` overrides a selector may legitimately match nothing (say after
        // `repetitions=2`); such a check then fails at evaluation, saying why.
        // A check of an experiment that failed to expand is not evaluated: its problem is
        // the experiment's.
        let e = experiments
            .iter()
            .find(|e| e.id == c.experiment)
            .filter(|_| opts.overrides.is_empty() && !failed.contains(&c.experiment));
        checks::check(i, c, e, &mut problems);
    }

    for (p, ids) in set_problems {
        let names: Vec<String> = ids.iter().map(|i| format!("`{i}`")).collect();
        let message = if ids.len() == suite.experiments.len() && ids.len() > 1 {
            p.message
        } else {
            format!(
                "in experiment{} {}: {}",
                if ids.len() == 1 { "" } else { "s" },
                names.join(", "),
                p.message
            )
        };
        problems.push(Problem {
            message,
            path: p.path,
        });
    }
    if !problems.is_empty() || !early.is_empty() {
        let mut ds: Vec<Diagnostic> = early;
        for p in problems {
            let d = match p.path.0.split_first() {
                Some((Seg::Key(k), rest)) if k.starts_with("--set ") => Diagnostic {
                    file: "--set".into(),
                    line: None,
                    path: k["--set ".len()..].to_string(),
                    message: if rest.is_empty() {
                        p.message.clone()
                    } else {
                        format!("{}: {}", Path(rest.to_vec()), p.message)
                    },
                },
                _ => diag(&p.path, p.message.clone()),
            };
            if !ds.contains(&d) {
                ds.push(d);
            }
        }
        // In file order; problems without a line (a missing key, `--set`) last.
        ds.sort_by_key(|d| (d.line.map_or((usize::MAX, 0), |l| l), d.path.clone()));
        return Err(Error::Invalid(ds));
    }

    let plan = Plan {
        suite: SuiteMeta {
            name: suite.name.clone(),
            title: suite.title.clone().unwrap_or_else(|| suite.name.clone()),
            description: suite.description.clone().unwrap_or_default(),
            seed: suite.seed,
            digest: seed::sha256_hex(text.as_bytes()),
            file: file.to_string(),
            overrides: opts.overrides.clone(),
            notes,
        },
        report: suite.report.clone(),
        experiments,
        checks: suite.checks.clone(),
    };
    limits::check_plan_size(&plan, file, opts.allow_large, &diag)?;
    Ok(plan)
}
