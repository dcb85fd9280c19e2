//! Suite files: load, validate, expand.
//!
//! [`load_plan`] is the whole front of the pipeline: read the file ([`yaml`]), apply
//! `--set` overrides, check the document against the JSON schema generated from
//! [`model`] ([`schema`]), check it semantically, and expand every experiment's grid
//! ([`expand`]) into a [`plan::Plan`]. All problems are reported at once, each with the
//! file, the line and column where it has one ([`path::locate`]) and the path inside the
//! suite.
//!
//! This file holds the loading itself, in order; the suite file is read and named in
//! `source.rs`, and an experiment's plan after its expansion (smoothing, fixed
//! parameters, adaptive repetitions, `rms_episodes`) is made in `experiment.rs`.

pub mod adaptive;
pub mod agent;
pub mod agent_folder;
pub mod check_form;
pub mod checks;
pub mod config;
pub mod evaluate;
pub mod expand;
mod experiment;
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
mod source;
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

pub use source::display_path;
use source::read_suite_file;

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
    let mut too_long: Vec<experiment::TooLong> = Vec::new();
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
        let smoothing =
            experiment::smoothing(def, i, r, &doc, &configs, &mut problems, &mut too_long);
        let fixed = experiment::fixed(&configs, &swept);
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
        let adaptive_spec = experiment::adaptive(
            def,
            i,
            &doc,
            &grid_keys,
            &forced,
            &mut configs,
            &mut notes,
            &mut problems,
        );
        experiment::check_rms_episodes(def, i, &configs, &mut problems);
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

    problems.extend(experiment::too_long_problem(&too_long));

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
