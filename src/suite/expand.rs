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

use crate::suite::path::{Path, Seg};
use crate::suite::plan::RunConfig;
use crate::suite::schema::{self, did_you_mean};
use serde_json::{Map, Value};
use std::collections::BTreeMap;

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

/// Where each part of a configuration came from: config-relative path -> suite path.
#[derive(Default, Clone)]
pub(crate) struct Provenance(BTreeMap<Vec<Seg>, Path>);

impl Provenance {
    fn set(&mut self, at: &[Seg], source: Path, value: &Value) {
        self.0
            .retain(|k, _| !(k.len() >= at.len() && k[..at.len()] == *at));
        if let Value::Object(m) = value {
            for k in m.keys() {
                let mut p = at.to_vec();
                p.push(Seg::Key(k.clone()));
                self.0.insert(p, source.key(k));
            }
        }
        self.0.insert(at.to_vec(), source);
    }

    pub(crate) fn get(&self, at: &[Seg]) -> Option<Path> {
        self.0.get(at).cloned()
    }

    /// The suite path of a config-relative path (longest known prefix, then the rest).
    pub(crate) fn map(&self, at: &[Seg], fallback: &Path) -> Path {
        for n in (0..=at.len()).rev() {
            if let Some(p) = self.0.get(&at[..n]) {
                return p.join(&Path(at[n..].to_vec()));
            }
        }
        fallback.join(&Path(at.to_vec()))
    }
}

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

    // The grid's points: each a list of (key, value, suite path).
    let grid_path = exp_path.key("grid");
    let mappings: Vec<(Path, &Map<String, Value>)> = match exp.get("grid") {
        None | Some(Value::Null) => vec![],
        Some(Value::Object(m)) => vec![(grid_path.clone(), m)],
        Some(Value::Array(list)) => list
            .iter()
            .enumerate()
            .filter_map(|(g, m)| m.as_object().map(|m| (grid_path.index(g), m)))
            .collect(),
        Some(_) => vec![],
    };
    if exp
        .get("grid")
        .and_then(Value::as_array)
        .is_some_and(Vec::is_empty)
    {
        problems.push(Problem {
            path: grid_path.clone(),
            message: "expected at least one mapping of parameter lists, found an empty list (leave `grid` out for a single configuration)".into(),
        });
    }
    let mut grid_keys: Vec<String> = Vec::new();
    let mut points: Vec<Vec<(String, Value, Path)>> = Vec::new();
    if mappings.is_empty() {
        points.push(Vec::new());
    }
    for (mpath, m) in &mappings {
        let mut product: Vec<Vec<(String, Value, Path)>> = vec![Vec::new()];
        for (key, values) in m.iter() {
            let kpath = mpath.key(key);
            let Some(first) = Path::parse(key).and_then(|p| p.0.first().cloned()) else {
                problems.push(Problem {
                    path: kpath,
                    message: format!(
                        "`{key}` is not a parameter path like `algorithm.learning_rate`"
                    ),
                });
                continue;
            };
            let Seg::Key(first) = first else { continue };
            if !SETTINGS.contains(&first.as_str()) {
                let mut message = format!("unknown parameter `{key}`");
                if let Some(m) = did_you_mean(&first, SETTINGS.iter().copied()) {
                    message.push_str(&format!(" (did you mean `{m}`?)"));
                }
                message.push_str(&format!(
                    "; a grid key starts with one of {}",
                    SETTINGS.join(", ")
                ));
                problems.push(Problem {
                    path: kpath,
                    message,
                });
                continue;
            }
            let Some(values) = values.as_array() else {
                continue;
            };
            if values.is_empty() {
                problems.push(Problem {
                    path: kpath,
                    message: "expected a non-empty list of values, found an empty list".into(),
                });
                continue;
            }
            if !grid_keys.contains(key) {
                grid_keys.push(key.clone());
            }
            let mut next = Vec::with_capacity(product.len() * values.len());
            for p in &product {
                for (j, v) in values.iter().enumerate() {
                    let mut q = p.clone();
                    q.push((key.clone(), v.clone(), kpath.index(j)));
                    next.push(q);
                }
            }
            product = next;
        }
        points.extend(product);
    }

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

/// Set `at` in `cfg` to `value`, merging kind-aware into `algorithm`/`policy` objects.
fn assign(
    ctx: &Context<'_>,
    cfg: &mut Map<String, Value>,
    prov: &mut Provenance,
    at: &[Seg],
    value: Value,
    source: Path,
) {
    let def_of = |k: &str| match k {
        "algorithm" => Some("AlgorithmSpec"),
        "policy" => Some("PolicySpec"),
        "environment" => Some("EnvSpec"),
        _ => None,
    };
    // Whole-object assignment to algorithm/policy: merge over the current object.
    if at.len() == 1
        && let (Seg::Key(k), Value::Object(new)) = (&at[0], &value)
        && let (Some(def), Some(Value::Object(old))) = (def_of(k), cfg.get(k.as_str()))
    {
        let old = old.clone();
        let merged = merge_kind_aware(ctx, def, &old, new);
        let carried: Vec<(Vec<Seg>, Option<Path>)> = old
            .keys()
            .filter(|c| !new.contains_key(*c) && merged.contains_key(*c))
            .map(|c| {
                (
                    vec![at[0].clone(), Seg::Key(c.clone())],
                    prov.get(&[at[0].clone(), Seg::Key(c.clone())]),
                )
            })
            .collect();
        prov.set(at, source, &value);
        for (p, s) in carried {
            if let Some(s) = s {
                prov.0.insert(p, s);
            }
        }
        cfg.insert(k.clone(), Value::Object(merged));
        return;
    }
    // `algorithm.kind` / `policy.kind`: a new kind keeps the parameters it also takes.
    if at.len() == 2
        && let (Seg::Key(obj), Seg::Key(field)) = (&at[0], &at[1])
        && field == "kind"
        && let Some(def) = def_of(obj)
    {
        let mut new = Map::new();
        new.insert("kind".into(), value.clone());
        let old = cfg
            .get(obj.as_str())
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        let merged = merge_kind_aware(ctx, def, &old, &new);
        prov.0.retain(|k, _| {
            !(k.len() > 1
                && k[0] == at[0]
                && !merged.contains_key(match &k[1] {
                    Seg::Key(s) => s.as_str(),
                    _ => "",
                }))
        });
        if prov.get(&at[..1]).is_none() {
            prov.0.insert(at[..1].to_vec(), source.clone());
        }
        prov.0.insert(at.to_vec(), source);
        cfg.insert(obj.clone(), Value::Object(merged));
        return;
    }
    prov.set(at, source, &value);
    set_path(cfg, at, value);
}

/// `new` over `old`: when the kinds differ, only the old parameters the new kind takes stay.
fn merge_kind_aware(
    ctx: &Context<'_>,
    def: &str,
    old: &Map<String, Value>,
    new: &Map<String, Value>,
) -> Map<String, Value> {
    let old_kind = old.get("kind").and_then(Value::as_str);
    let new_kind = new.get("kind").and_then(Value::as_str).or(old_kind);
    let accepted = match new_kind {
        Some(k) if Some(k) != old_kind => schema::variant_keys(ctx.root_schema, def, k),
        _ => None,
    };
    let mut out = Map::new();
    if let Some(k) = new_kind {
        out.insert("kind".into(), Value::String(k.to_string()));
    }
    for (k, v) in old {
        if k == "kind" {
            continue;
        }
        if new_kind == old_kind || accepted.as_ref().is_some_and(|a| a.contains(k)) {
            out.insert(k.clone(), v.clone());
        }
    }
    for (k, v) in new {
        out.insert(k.clone(), v.clone());
    }
    out
}

/// Set a value at a path, creating mappings on the way (indices must exist).
pub fn set_path(root: &mut Map<String, Value>, at: &[Seg], value: Value) -> bool {
    let Some((Seg::Key(first), rest)) = at.split_first() else {
        return false;
    };
    if rest.is_empty() {
        root.insert(first.clone(), value);
        return true;
    }
    let entry = root
        .entry(first.clone())
        .or_insert_with(|| Value::Object(Map::new()));
    set_in(entry, rest, value)
}

fn set_in(node: &mut Value, at: &[Seg], value: Value) -> bool {
    let Some((seg, rest)) = at.split_first() else {
        *node = value;
        return true;
    };
    match seg {
        Seg::Key(k) => {
            if !node.is_object() {
                *node = Value::Object(Map::new());
            }
            let m = node.as_object_mut().expect("object");
            let child = m.entry(k.clone()).or_insert(Value::Null);
            if rest.is_empty() {
                *child = value;
                true
            } else {
                set_in(child, rest, value)
            }
        }
        Seg::Index(i) => match node.as_array_mut().and_then(|a| a.get_mut(*i)) {
            Some(child) => set_in(child, rest, value),
            None => false,
        },
    }
}

/// Flatten a JSON tree into dotted paths; arrays stay values.
pub fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                flatten(&format!("{prefix}.{k}"), c, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}
