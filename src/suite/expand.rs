//! Grid expansion: from a schema-valid suite document to resolved, labelled configurations.
//!
//! Expansion works on the JSON tree so that any parameter can be swept with one
//! mechanism. For each experiment:
//!
//! 1. `defaults` and the experiment's own settings are merged (an experiment's
//!    `algorithm` or `policy` of another `kind` keeps the defaults' parameters that the
//!    new kind also takes);
//! 2. each grid point (scikit-learn's ParameterGrid: the cartesian product of each
//!    mapping's lists, in the order written, last key fastest; a list of mappings is the
//!    union of their products) assigns its values: `environment` first, then the
//!    environment is resolved to its spec so `environment.*` keys can override its
//!    parameters, then `*.kind` keys, then the rest; `--set` overrides of experiment
//!    settings come last;
//! 3. each configuration is checked against the schema of its parts and semantically,
//!    and every problem is reported at the place in the suite the offending value came
//!    from (the grid entry, the experiment, `defaults` or the environment).
//!
//! This file drives an experiment's expansion and resolves its environment; the grid's
//! points are made in `grid.rs`, values are assigned kind-aware in `assign.rs`, their
//! sources recorded in `provenance.rs`, and JSON trees written and flattened in
//! `tree.rs`.

mod assign;
mod grid;
mod provenance;
mod tree;

pub(crate) use provenance::Provenance;
pub use tree::{flatten, set_path};

use crate::suite::path::{Path, Seg};
use crate::suite::plan::RunConfig;
use crate::suite::schema::{self, did_you_mean};
use assign::assign;
use serde_json::{Map, Value};

/// The experiment settings a grid key or `--set` may start with.
pub const SETTINGS: [&str; 7] = [
    "environment",
    "algorithm",
    "policy",
    "timesteps",
    "episodes",
    "max_episode_length",
    "repetitions",
];

/// A problem found while expanding, at a suite path (`file` is `--set` for overrides).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Problem {
    pub path: Path,
    pub message: String,
}

/// What the expansion of one experiment needs from the suite.
pub struct Context<'a> {
    pub root_schema: &'a Value,
    pub environments: &'a Map<String, Value>,
    pub defaults: &'a Map<String, Value>,
    /// `--set` overrides of experiment settings: (the experiment they are limited to, the
    /// setting's path, the value, the override's text).
    pub forced: &'a [(Option<usize>, Path, Value, String)],
    /// The suite file's folder: external agents' paths are relative to it.
    pub base_dir: &'a std::path::Path,
    /// Settings lost to schema errors (of `defaults`, or a misspelt key of the
    /// experiment): missing, they are not reported (`defaults` may have been meant to
    /// supply them; their error is reported already), and half-made ones are not checked.
    pub excused: crate::suite::recover::Excused,
    /// Environments taken out for schema errors: using one is not a second error.
    pub broken_environments: &'a std::collections::BTreeSet<String>,
    /// External agents' files hashed so far (each is read once per load).
    pub agent_files: &'a crate::suite::agent::FileDigests,
    /// Model files read so far (each is read once per load).
    pub model_files: &'a crate::suite::model_files::ModelFiles,
}

/// Expand experiment `index` (its JSON object) into configurations.
/// Returns the configurations and the grid keys in written order.
pub fn expand_experiment(
    ctx: &Context<'_>,
    index: usize,
    exp: &Map<String, Value>,
    problems: &mut Vec<Problem>,
) -> (Vec<RunConfig>, Vec<String>) {
    let exp_path = Path::root().key("experiments").index(index);
    let mut base = Map::new();
    let mut prov = Provenance::default();
    for key in SETTINGS {
        if let Some(v) = ctx.defaults.get(key) {
            assign(
                ctx,
                &mut base,
                &mut prov,
                &[Seg::Key(key.into())],
                v.clone(),
                Path::root().key("defaults").key(key),
            );
        }
        if let Some(v) = exp.get(key) {
            assign(
                ctx,
                &mut base,
                &mut prov,
                &[Seg::Key(key.into())],
                v.clone(),
                exp_path.key(key),
            );
        }
    }

    let (grid_keys, points) = grid::points(exp, &exp_path, problems);

    let mut configs = Vec::new();
    for point in points {
        let mut cfg = base.clone();
        let mut cprov = prov.clone();
        let rank = |k: &str| {
            if k == "environment" {
                0
            } else if k.ends_with(".kind") {
                2
            } else {
                3
            }
        };
        let mut ordered: Vec<&(String, Value, Path)> = point.iter().collect();
        ordered.sort_by_key(|(k, _, _)| rank(k));
        // `--set` overrides for this experiment: an environment name replaces the grid's
        // before the environment is resolved; the rest apply after the grid.
        let forced: Vec<&(Option<usize>, Path, Value, String)> = ctx
            .forced
            .iter()
            .filter(|f| f.0.is_none_or(|i| i == index))
            .collect();
        let is_env_name = |p: &Path| p.0 == [Seg::Key("environment".into())];
        let set_source = |text: &str| Path::root().key(&format!("--set {text}"));
        let mut resolved = false;
        let mut ok = true;
        let mut pending = ordered.into_iter().peekable();
        loop {
            let next_is_env = pending.peek().is_some_and(|(k, _, _)| rank(k) == 0);
            if !resolved && !next_is_env {
                for (_, at, value, text) in forced.iter().filter(|f| is_env_name(&f.1)) {
                    if value.is_string() {
                        assign(
                            ctx,
                            &mut cfg,
                            &mut cprov,
                            &at.0,
                            value.clone(),
                            set_source(text),
                        );
                    } else {
                        problems.push(Problem {
                            path: set_source(text),
                            message: format!(
                                "expected the name of an environment under `environments`, found {}",
                                schema::describe(value)
                            ),
                        });
                        ok = false;
                    }
                }
                resolved = true;
                if !ok || !resolve_environment(ctx, &mut cfg, &mut cprov, &exp_path, problems) {
                    // Without an environment the rest of the configuration is still
                    // checked (its problems are independent), but it is not built.
                    ok = false;
                    cfg.remove("environment");
                }
            }
            let Some((key, value, source)) = pending.next() else {
                break;
            };
            if !ok && (key == "environment" || key.starts_with("environment.")) {
                continue;
            }
            let at = Path::parse(key).map(|p| p.0).unwrap_or_default();
            assign(
                ctx,
                &mut cfg,
                &mut cprov,
                &at,
                value.clone(),
                source.clone(),
            );
        }
        for (_, at, value, text) in forced
            .iter()
            .filter(|f| !is_env_name(&f.1))
            .filter(|f| ok || !matches!(f.1.0.first(), Some(Seg::Key(k)) if k == "environment"))
        {
            assign(
                ctx,
                &mut cfg,
                &mut cprov,
                &at.0,
                value.clone(),
                set_source(text),
            );
        }
        if let Some(c) = crate::suite::config::build_config(ctx, &cfg, &cprov, &exp_path, problems)
            && ok
        {
            configs.push(c);
        }
    }
    (configs, grid_keys)
}

/// Replace the environment name in `cfg` with its spec; false (and a problem) if unknown.
fn resolve_environment(
    ctx: &Context<'_>,
    cfg: &mut Map<String, Value>,
    prov: &mut Provenance,
    exp_path: &Path,
    problems: &mut Vec<Problem>,
) -> bool {
    let at = [Seg::Key("environment".into())];
    let source = prov.get(&at).unwrap_or_else(|| exp_path.key("environment"));
    let name = match cfg.get("environment") {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Object(_)) => return true,
        None if ctx.excused.may_miss("environment") => return false,
        None => {
            problems.push(Problem {
                path: exp_path.clone(),
                message: "no environment: set `environment` in the experiment or in `defaults`"
                    .into(),
            });
            return false;
        }
        Some(other) => {
            problems.push(Problem {
                path: source,
                message: format!(
                    "expected an environment name, found {}",
                    schema::describe(other)
                ),
            });
            return false;
        }
    };
    if ctx.broken_environments.contains(&name) {
        return false;
    }
    match ctx.environments.get(&name) {
        Some(spec) => {
            cfg.insert("environment_name".into(), Value::String(name.clone()));
            prov.set(&at, Path::root().key("environments").key(&name), spec);
            cfg.insert("environment".into(), spec.clone());
            true
        }
        None => {
            let mut message = format!("unknown environment `{name}`");
            if let Some(m) = did_you_mean(&name, ctx.environments.keys().map(String::as_str)) {
                message.push_str(&format!(" (did you mean `{m}`?)"));
            }
            let names: Vec<&str> = ctx.environments.keys().map(String::as_str).collect();
            message.push_str(&format!(
                "; defined environments: {}",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ));
            problems.push(Problem {
                path: source,
                message,
            });
            false
        }
    }
}
