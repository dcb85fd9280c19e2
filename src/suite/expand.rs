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

use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::EnvSpec;
use crate::run::policy::PolicySpec;
use crate::suite::path::{Path, Seg};
use crate::suite::plan::RunConfig;
use crate::suite::schema::{self, Violation, did_you_mean};
use crate::suite::seed::sha256_hex;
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
struct Provenance(BTreeMap<Vec<Seg>, Path>);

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

    fn get(&self, at: &[Seg]) -> Option<Path> {
        self.0.get(at).cloned()
    }

    /// The suite path of a config-relative path (longest known prefix, then the rest).
    fn map(&self, at: &[Seg], fallback: &Path) -> Path {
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
    /// `defaults` lost keys to schema errors: a missing setting is then not reported
    /// (`defaults` may have been meant to supply it; its error is reported already).
    pub defaults_broken: bool,
    /// Environments taken out for schema errors: using one is not a second error.
    pub broken_environments: &'a std::collections::BTreeSet<String>,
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
        if let Some(c) = build_config(ctx, &cfg, &cprov, &exp_path, problems)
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
        None if ctx.defaults_broken => return false,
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

fn violations_to_problems(
    vs: Vec<Violation>,
    base: &[Seg],
    prov: &Provenance,
    fallback: &Path,
    problems: &mut Vec<Problem>,
) {
    for v in vs {
        let mut at = base.to_vec();
        at.extend(v.path.0);
        problems.push(Problem {
            path: prov.map(&at, fallback),
            message: v.message,
        });
    }
}

fn relative_problems(
    list: Vec<(String, String)>,
    base: &str,
    prov: &Provenance,
    fallback: &Path,
    problems: &mut Vec<Problem>,
) {
    for (rel, message) in list {
        let mut at = vec![Seg::Key(base.into())];
        if let Some(p) = Path::parse(&rel) {
            at.extend(p.0);
        }
        problems.push(Problem {
            path: prov.map(&at, fallback),
            message,
        });
    }
}

/// Check and type one configuration.
fn build_config(
    ctx: &Context<'_>,
    cfg: &Map<String, Value>,
    prov: &Provenance,
    exp_path: &Path,
    problems: &mut Vec<Problem>,
) -> Option<RunConfig> {
    let before = problems.len();
    let root = ctx.root_schema;
    let check = |key: &str, def: &str, problems: &mut Vec<Problem>| -> Option<Value> {
        let v = cfg.get(key).filter(|v| !v.is_null())?;
        let mut vs = Vec::new();
        if let Some(s) = schema::definition(root, def) {
            schema::validate(v, s, root, &Path::root(), &mut vs);
        }
        violations_to_problems(vs, &[Seg::Key(key.into())], prov, exp_path, problems);
        Some(v.clone())
    };
    let env_v = check("environment", "EnvSpec", problems);
    // A missing setting is reported unless broken `defaults` may have been meant to
    // supply it (their error is reported already).
    let missing = |problems: &mut Vec<Problem>, p: Problem| {
        if !ctx.defaults_broken {
            problems.push(p);
        }
    };
    let Some(alg_v) = check("algorithm", "AlgorithmSpec", problems) else {
        missing(
            problems,
            Problem {
                path: exp_path.clone(),
                message: "no algorithm: set `algorithm` in the experiment or in `defaults`".into(),
            },
        );
        return None;
    };
    // Q-value iteration uses no policy: one inherited from `defaults` or set for every
    // experiment by `--set policy.*` is ignored, not checked.
    let plans = serde_json::from_value::<AlgorithmSpec>(alg_v.clone()).is_ok_and(|a| !a.learns());
    let shared = |key: &str| {
        prov.get(&[Seg::Key(key.into())]).is_some_and(|src| {
            src.starts_with(&Path::root().key("defaults"))
                || matches!(src.0.first(), Some(Seg::Key(k)) if k.starts_with("--set "))
        })
    };
    let unused_policy = plans && shared("policy");
    let pol_v = if unused_policy {
        None
    } else {
        check("policy", "PolicySpec", problems)
    };
    let mut ints: BTreeMap<&str, u64> = BTreeMap::new();
    for key in ["timesteps", "episodes", "max_episode_length", "repetitions"] {
        // Nor does it use a budget or repetitions given to every experiment.
        if plans && shared(key) {
            continue;
        }
        if let Some(v) = cfg.get(key).filter(|v| !v.is_null()) {
            let at = [Seg::Key(key.into())];
            match v.as_u64() {
                Some(0) => {
                    let what = match key {
                        "repetitions" => "at least 1 repetition",
                        "max_episode_length" => "a maximum episode length of at least 1",
                        _ => "a budget of at least 1",
                    };
                    problems.push(Problem {
                        path: prov.map(&at, exp_path),
                        message: format!("expected {what}, found 0"),
                    });
                }
                Some(n) if key == "repetitions" && n > u32::MAX as u64 => problems.push(Problem {
                    path: prov.map(&at, exp_path),
                    message: format!("expected at most {} repetitions, found {n}", u32::MAX),
                }),
                Some(n) => {
                    ints.insert(key, n);
                }
                None => problems.push(Problem {
                    path: prov.map(&at, exp_path),
                    message: format!("expected a positive integer, found {}", schema::describe(v)),
                }),
            }
        }
    }
    if problems.len() > before {
        return None;
    }
    // Without an environment (an unknown one, reported already) the other parts are
    // still checked.
    let env: Option<EnvSpec> = match env_v {
        Some(v) => Some(typed(v, "environment", prov, exp_path, problems)?),
        None => None,
    };
    let algorithm: AlgorithmSpec = typed(alg_v, "algorithm", prov, exp_path, problems)?;
    let mut policy: Option<PolicySpec> = None;
    let mut notes = Vec::new();
    let policy_src = prov
        .get(&[Seg::Key("policy".into())])
        .filter(|_| pol_v.is_some());
    let inherited = |src: &Path| src.starts_with(&Path::root().key("defaults"));
    if algorithm.needs_policy() {
        match pol_v {
            Some(v) => policy = Some(typed(v, "policy", prov, exp_path, problems)?),
            None => missing(problems, Problem { path: prov.map(&[Seg::Key("algorithm".into())], exp_path), message: "this algorithm learns from a behaviour policy: set `policy` (e.g. `{kind: epsilon_greedy, epsilon: 0.1}`)".into() }),
        }
    } else if let Some(src) = policy_src {
        match (&algorithm, inherited(&src)) {
            // A policy inherited from `defaults` is simply not used by Q-value iteration.
            (AlgorithmSpec::QValueIteration(_), true) => {}
            (AlgorithmSpec::QValueIteration(_), false) => problems.push(Problem {
                path: src,
                message: "Q-value iteration takes no policy; remove it".into(),
            }),
            (_, true) => notes.push(
                "the `policy` inherited from `defaults` is ignored: an external agent uses its own behaviour policy".to_string(),
            ),
            (_, false) => problems.push(Problem {
                path: src,
                message: "an external agent chooses its own actions and takes no `policy`; remove it (its behaviour policy is the agent's own)".into(),
            }),
        }
    }
    if algorithm.learns() {
        match (ints.get("timesteps"), ints.get("episodes")) {
            (None, None) => missing(problems, Problem {
                path: exp_path.clone(),
                message:
                    "no budget: set `timesteps` or `episodes` (in the experiment or in `defaults`)"
                        .into(),
            }),
            (None, Some(_)) if !ints.contains_key("max_episode_length") => missing(problems, Problem {
                path: prov.map(&[Seg::Key("episodes".into())], exp_path),
                message: "an episode budget needs `max_episode_length` too: an episode that never reaches a terminal state would otherwise run forever".into(),
            }),
            (Some(_), Some(_)) => problems.push(both_budgets(prov, exp_path)),
            _ => {}
        }
    }
    let agent = match algorithm.external() {
        Some(x) => crate::suite::agent::resolve(x, ctx.base_dir, &|at: &[Seg]| {
            let mut full = vec![Seg::Key("algorithm".into())];
            full.extend_from_slice(at);
            prov.map(&full, exp_path)
        })
        .map_err(|ps| problems.extend(ps))
        .ok(),
        None => None,
    };
    if let Some(env) = &env {
        relative_problems(env.problems(), "environment", prov, exp_path, problems);
    }
    relative_problems(algorithm.problems(), "algorithm", prov, exp_path, problems);
    if let Some(p) = &policy {
        relative_problems(p.problems(), "policy", prov, exp_path, problems);
    }
    if problems.len() > before {
        return None;
    }
    let env = env?;
    let needs_budget = algorithm.learns();
    let budget = Budget {
        timesteps: if needs_budget {
            ints.get("timesteps").copied()
        } else {
            None
        },
        episodes: if needs_budget {
            ints.get("episodes").copied()
        } else {
            None
        },
        max_episode_length: if needs_budget {
            ints.get("max_episode_length").copied()
        } else {
            None
        },
    };
    let repetitions = if needs_budget {
        ints.get("repetitions").copied().unwrap_or(1) as u32
    } else {
        1
    };

    let mut params = BTreeMap::new();
    flatten(
        "environment",
        &serde_json::to_value(&env).expect("serialise"),
        &mut params,
    );
    flatten(
        "algorithm",
        &serde_json::to_value(&algorithm).expect("serialise"),
        &mut params,
    );
    if let Some(p) = &policy {
        flatten(
            "policy",
            &serde_json::to_value(p).expect("serialise"),
            &mut params,
        );
    }
    for (k, v) in [
        ("timesteps", budget.timesteps),
        ("episodes", budget.episodes),
        ("max_episode_length", budget.max_episode_length),
    ] {
        if let Some(v) = v {
            params.insert(k.to_string(), Value::from(v));
        }
    }
    // Operational settings of an external agent (timeout, limits, extra files) do not
    // change its numbers: they stay out of the seed and the configuration's id.
    let numeric: BTreeMap<&String, &Value> = params
        .iter()
        .filter(|(k, _)| !crate::run::algo::external::OPERATIONAL.contains(&k.as_str()))
        .collect();
    let canonical = serde_json::to_string(&numeric).expect("serialise");
    params.insert("repetitions".into(), Value::from(repetitions));
    let environment_name = cfg
        .get("environment_name")
        .and_then(Value::as_str)
        .unwrap_or_default()
        .to_string();
    let id = format!(
        "c{}",
        &sha256_hex(format!("{canonical}\nrepetitions={repetitions}").as_bytes())[..10]
    );
    Some(RunConfig {
        id,
        label: String::new(),
        params,
        environment_name,
        environment: env,
        algorithm,
        policy,
        budget,
        repetitions,
        canonical,
        agent,
        notes,
        stage: Default::default(),
    })
}

/// Both budgets set: when one of them is inherited, say where from and how to unset it.
fn both_budgets(prov: &Provenance, exp_path: &Path) -> Problem {
    let from = |k: &str| prov.map(&[Seg::Key(k.into())], exp_path);
    let (t, e) = (from("timesteps"), from("episodes"));
    let defaults = Path::root().key("defaults");
    let inherited = |p: &Path| p.starts_with(&defaults);
    let (path, message) = match (inherited(&t), inherited(&e)) {
        (true, false) => (
            e,
            format!(
                "set either `timesteps` or `episodes`, not both: this sets `episodes`, and `timesteps` comes from `{t}`; unset the inherited one here with `timesteps: null`"
            ),
        ),
        (false, true) => (
            t,
            format!(
                "set either `timesteps` or `episodes`, not both: this sets `timesteps`, and `episodes` comes from `{e}`; unset the inherited one here with `episodes: null`"
            ),
        ),
        _ => (e, "set either `timesteps` or `episodes`, not both".into()),
    };
    Problem { path, message }
}

fn typed<T: serde::de::DeserializeOwned>(
    v: Value,
    key: &str,
    prov: &Provenance,
    exp_path: &Path,
    problems: &mut Vec<Problem>,
) -> Option<T> {
    match serde_json::from_value(v) {
        Ok(t) => Some(t),
        Err(e) => {
            problems.push(Problem {
                path: prov.map(&[Seg::Key(key.into())], exp_path),
                message: e.to_string(),
            });
            None
        }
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

/// Short names used in labels.
fn short(key: &str) -> &str {
    match key {
        "algorithm.learning_rate" => "alpha",
        "algorithm.gamma" => "gamma",
        "max_episode_length" => "T",
        k => k.rsplit('.').next().unwrap_or(k),
    }
}

fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Label a configuration from the parameters that vary across its experiment: the
/// algorithm kind and its swept parameters, the policy kind and its swept parameters,
/// then the other swept parameters, e.g. `q_learning, epsilon_greedy epsilon=0.05, alpha=0.2`.
pub fn label(config: &RunConfig, swept: &[String], grid_keys: &[String]) -> String {
    let p = &config.params;
    // Sweeping the environment by name labels it by name, not by the parameters that differ.
    let by_name = grid_keys.iter().any(|k| k == "environment");
    let mut alg = match config.algorithm.external() {
        Some(x) => x.agent_name(),
        None => show(p.get("algorithm.kind").unwrap_or(&Value::Null)),
    };
    let mut pol = p.get("policy.kind").map(show);
    let mut rest = Vec::new();
    for key in swept {
        if key.ends_with(".kind") || key == "algorithm.command" {
            continue;
        }
        let Some(v) = p.get(key) else { continue };
        let item = format!("{}={}", short(key), show(v));
        if key.starts_with("policy.") {
            if let Some(pk) = pol.as_mut() {
                pk.push(' ');
                pk.push_str(&item);
            }
        } else if key.starts_with("algorithm.")
            && !matches!(key.as_str(), "algorithm.learning_rate" | "algorithm.gamma")
        {
            alg.push(' ');
            alg.push_str(&item);
        } else if let Some(env_key) = key.strip_prefix("environment.") {
            if !by_name || grid_keys.contains(key) {
                rest.push(format!("env.{env_key}={}", show(v)));
            }
        } else {
            rest.push(item);
        }
    }
    let mut parts = vec![alg];
    parts.extend(pol);
    if by_name {
        parts.push(format!("env={}", config.environment_name));
    }
    parts.extend(rest);
    parts.join(", ")
}

/// The parameters that vary across `configs`, grid keys first in written order.
pub fn swept_params(configs: &[RunConfig], grid_keys: &[String]) -> Vec<String> {
    let mut all: Vec<String> = Vec::new();
    for c in configs {
        for k in c.params.keys() {
            if !all.contains(k) {
                all.push(k.clone());
            }
        }
    }
    let varies = |k: &String| {
        let first = configs.first().and_then(|c| c.params.get(k));
        configs.iter().any(|c| c.params.get(k) != first)
    };
    let mut swept: Vec<String> = Vec::new();
    for k in grid_keys {
        // A whole-object grid key (`policy: [...]`) sweeps its parameters.
        for p in all
            .iter()
            .filter(|p| (*p == k || p.starts_with(&format!("{k}."))) && varies(p))
        {
            if !swept.contains(p) {
                swept.push(p.clone());
            }
        }
    }
    all.sort();
    for k in all {
        if varies(&k) && !swept.contains(&k) {
            swept.push(k);
        }
    }
    swept
}
