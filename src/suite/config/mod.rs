//! One expanded configuration checked and typed: its environment, algorithm, policy and
//! budget read from the merged JSON tree, each problem reported where its value came from
//! (`Provenance`).
//!
//! This file checks and types the settings (`build_config`); `problems.rs` turns schema
//! violations, a spec's own problems and typing errors into located problems;
//! `identity.rs` derives the flattened and canonical parameters and the id.

mod identity;
mod problems;

pub(crate) use identity::config_id;
use problems::{both_budgets, relative_problems, typed, violations_to_problems};

use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::EnvSpec;
use crate::run::policy::PolicySpec;
use crate::suite::expand::{Context, Problem, Provenance};
use crate::suite::path::{Path, Seg};
use crate::suite::plan::RunConfig;
use crate::suite::schema;
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// Check and type one configuration.
pub(crate) fn build_config(
    ctx: &Context<'_>,
    cfg: &Map<String, Value>,
    prov: &Provenance,
    exp_path: &Path,
    problems: &mut Vec<Problem>,
) -> Option<RunConfig> {
    let before = problems.len();
    let root = ctx.root_schema;
    // Whole-number floats from a grid or `--set` (`timesteps: [1e4, 2e4]`) where integers
    // belong are integers, before anything (the canonical parameters) is derived.
    let mut whole = cfg.clone();
    for (key, def) in [
        ("environment", "EnvSpec"),
        ("algorithm", "AlgorithmSpec"),
        ("policy", "PolicySpec"),
    ] {
        if let (Some(v), Some(s)) = (whole.get_mut(key), schema::definition(root, def)) {
            schema::integralize(v, s, root);
        }
    }
    for key in ["timesteps", "episodes", "max_episode_length", "repetitions"] {
        if let Some(v) = whole.get_mut(key)
            && let Some(f) = v.as_f64().filter(|_| v.is_f64())
            && f.fract() == 0.0
            && (0.0..9.0e15).contains(&f)
        {
            *v = Value::from(f as u64);
        }
    }
    let cfg = &whole;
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
    // A missing setting is reported unless broken `defaults` (or a misspelt key of the
    // experiment) may have been meant to supply it (their error is reported already).
    let missing = |problems: &mut Vec<Problem>, setting: &str, p: Problem| {
        if !ctx.excused.may_miss(setting) {
            problems.push(p);
        }
    };
    // An algorithm or policy merged over a broken one of `defaults` is half-made: it is
    // not checked, and what depends on it is not either; the other settings are.
    let alg_v = if ctx.excused.tainted("algorithm") {
        None
    } else {
        check("algorithm", "AlgorithmSpec", problems)
    };
    if alg_v.is_none() {
        missing(
            problems,
            "algorithm",
            Problem {
                path: exp_path.clone(),
                message: "no algorithm: set `algorithm` in the experiment or in `defaults`".into(),
            },
        );
    }
    // Q-value iteration uses no policy: one inherited from `defaults` or set for every
    // experiment by `--set policy.*` is ignored, not checked.
    let plans = alg_v.as_ref().is_some_and(|v| {
        serde_json::from_value::<AlgorithmSpec>(v.clone()).is_ok_and(|a| !a.learns())
    });
    let shared = |key: &str| {
        prov.get(&[Seg::Key(key.into())]).is_some_and(|src| {
            src.starts_with(&Path::root().key("defaults"))
                || matches!(src.0.first(), Some(Seg::Key(k)) if k.starts_with("--set "))
        })
    };
    let unused_policy = plans && shared("policy");
    let pol_v = if unused_policy || ctx.excused.tainted("policy") {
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
    // Without an environment (an unknown one, reported already) or an algorithm (a broken
    // one) the other parts are still checked.
    let mut env: Option<EnvSpec> = match env_v {
        Some(v) => Some(typed(v, "environment", prov, exp_path, problems)?),
        None => None,
    };
    // A model file: read (once per load) and attached to the spec.
    if let Some(EnvSpec::TabularMdp(p)) = &mut env
        && let Some(from) = p.from.clone()
        && p.problems().is_empty()
    {
        match crate::suite::model_files::load(&from, ctx.base_dir, ctx.model_files) {
            Ok(f) => p.file = Some(f),
            Err(message) => problems.push(Problem {
                path: prov.map(
                    &[Seg::Key("environment".into()), Seg::Key("from".into())],
                    exp_path,
                ),
                message,
            }),
        }
    }
    let algorithm: Option<AlgorithmSpec> = match alg_v {
        Some(v) => Some(typed(v, "algorithm", prov, exp_path, problems)?),
        None => None,
    };
    let mut policy: Option<PolicySpec> = None;
    let mut notes = Vec::new();
    let policy_src = prov
        .get(&[Seg::Key("policy".into())])
        .filter(|_| pol_v.is_some());
    let inherited = |src: &Path| src.starts_with(&Path::root().key("defaults"));
    match &algorithm {
        // Unknown whether it takes one: the policy given is checked on its own.
        None => {
            if let Some(v) = pol_v {
                policy = Some(typed(v, "policy", prov, exp_path, problems)?);
            }
        }
        Some(a) if a.needs_policy() => match pol_v {
            Some(v) => policy = Some(typed(v, "policy", prov, exp_path, problems)?),
            // A prediction learner without a policy evaluates the uniformly random one.
            None if a.predicts() => {}
            None => missing(problems, "policy", Problem { path: prov.map(&[Seg::Key("algorithm".into())], exp_path), message: "this algorithm learns from a behaviour policy: set `policy` (e.g. `{kind: epsilon_greedy, epsilon: 0.1}`)".into() }),
        },
        Some(a) => {
            if let Some(src) = policy_src {
                match (a, inherited(&src)) {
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
        }
    }
    if algorithm.as_ref().is_some_and(AlgorithmSpec::learns) {
        let budget = ["timesteps", "episodes"];
        match (ints.get("timesteps"), ints.get("episodes")) {
            (None, None) if !budget.iter().any(|k| ctx.excused.may_miss(k)) => problems.push(Problem {
                path: exp_path.clone(),
                message:
                    "no budget: set `timesteps` or `episodes` (in the experiment or in `defaults`)"
                        .into(),
            }),
            (None, Some(_)) if !ints.contains_key("max_episode_length") && env.as_ref().and_then(EnvSpec::default_max_episode_length).is_none() => missing(problems, "max_episode_length", Problem {
                path: prov.map(&[Seg::Key("episodes".into())], exp_path),
                message: "an episode budget needs `max_episode_length` too: an episode that never reaches a terminal state would otherwise run forever".into(),
            }),
            (Some(_), Some(_)) => problems.push(both_budgets(prov, exp_path)),
            _ => {}
        }
    }
    let agent = match algorithm.as_ref().and_then(AlgorithmSpec::external) {
        Some(x) => {
            crate::suite::agent::resolve(x, ctx.base_dir, ctx.agent_files, &|at: &[Seg]| {
                let mut full = vec![Seg::Key("algorithm".into())];
                full.extend_from_slice(at);
                prov.map(&full, exp_path)
            })
            .map_err(|ps| problems.extend(ps))
            .ok()
        }
        None => None,
    };
    if let Some(env) = &env {
        relative_problems(env.problems(), "environment", prov, exp_path, problems);
    }
    if let Some(a) = &algorithm {
        relative_problems(a.problems(), "algorithm", prov, exp_path, problems);
    }
    // A change of the environment must happen within a timestep budget.
    if let (Some(env), Some(a), Some(&t)) = (&env, &algorithm, ints.get("timesteps"))
        && a.learns()
    {
        for (i, at) in env.change_steps().into_iter().enumerate() {
            if at >= t {
                let message = format!(
                    "the change after {at} steps is beyond the budget of {t} timesteps: expected at most {}",
                    t.saturating_sub(1)
                );
                let rel = vec![(format!("changes[{i}].at_step"), message)];
                relative_problems(rel, "environment", prov, exp_path, problems);
            }
        }
    }
    if let Some(p) = &policy {
        relative_problems(p.problems(), "policy", prov, exp_path, problems);
    }
    // A prediction learner: a fixed policy whose true values the model determines.
    if problems.len() == before
        && let (Some(env), Some(a)) = (&env, &algorithm)
        && a.predicts()
    {
        for (setting, rel, message) in
            crate::run::algo::prediction::problems(env, policy.as_ref(), a.gamma())
        {
            relative_problems(vec![(rel, message)], &setting, prov, exp_path, problems);
        }
    }
    if problems.len() > before {
        return None;
    }
    let (env, algorithm) = (env?, algorithm?);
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
        // Without one, the environment's own cap (Gymnasium's time limit), if it has one.
        max_episode_length: if needs_budget {
            ints.get("max_episode_length")
                .copied()
                .or_else(|| env.default_max_episode_length())
        } else {
            None
        },
    };
    let repetitions = if needs_budget {
        ints.get("repetitions").copied().unwrap_or(1) as u32
    } else {
        1
    };

    let (params, canonical) =
        identity::parameters(&env, &algorithm, policy.as_ref(), &budget, repetitions);
    let environment_name = cfg
        .get("environment_name")
        .and_then(Value::as_str)
        .unwrap_or_default()
        .to_string();
    let id = config_id(&canonical, repetitions);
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
