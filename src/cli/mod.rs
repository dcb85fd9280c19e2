//! The commands' library side: the command line's definition ([`args`]) and what each
//! command does ([`commands`]), human-readable listings (`rlsuite plan`, `rlsuite list`),
//! the checks the commands make before any work ([`guard`]), and what `run` says after
//! it ([`outcome`]).

pub mod args;
pub mod commands;
pub mod export;
pub mod guard;
pub mod outcome;
pub mod reference;

use crate::suite::plan::Plan;
use crate::suite::schema::{definition, suite_schema};
use serde_json::Value;
use std::fmt::Write;

/// The default output folder of a suite: `reports/<suite name>/`; for a graded run
/// (`--agents DIR`) a folder of its own, `reports/<suite name>-<DIR's name>/` (a
/// committed report of the suite is never in its way). The folder's name is whole:
/// characters other than letters, digits, `_` and `-` become `-`.
pub fn default_out(suite_name: &str, agents: Option<&std::path::Path>) -> std::path::PathBuf {
    let base = std::path::PathBuf::from("reports");
    let Some(dir) = agents else {
        return base.join(suite_name);
    };
    // `handins/`, `./handins` and `../x/handins` are all `handins`.
    let name = dir
        .components()
        .rev()
        .find_map(|c| match c {
            std::path::Component::Normal(n) => Some(n.to_string_lossy().into_owned()),
            _ => None,
        })
        .unwrap_or_else(|| "agents".into());
    let slug: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect();
    base.join(format!("{suite_name}-{}", slug.trim_matches('-')))
}

/// `rlsuite plan`: every expanded configuration with its repetitions and steps.
pub fn plan_text(plan: &Plan) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "suite {} (seed {}): {}",
        plan.suite.name, plan.suite.seed, plan.suite.title
    );
    for e in &plan.experiments {
        let _ = writeln!(s, "\nexperiment {}: {}", e.id, e.title);
        if !e.swept.is_empty() {
            let _ = writeln!(s, "  swept: {}", e.swept.join(", "));
        }
        let mut exp_runs = 0u64;
        let mut exp_steps = 0u64;
        let (mut exp_dp, mut exp_transitions) = (0u64, 0u64);
        for c in &e.configs {
            let reps = c.repetitions as u64;
            let (transitions, _, sweeps, work) = crate::suite::limits::dp_work(c);
            let budget = match (c.budget.timesteps, c.budget.episodes) {
                (Some(t), _) => format!("{t} steps"),
                (None, Some(n)) => format!("{n} episodes"),
                (None, None) if sweeps > 0 => format!("<= {} sweeps", group(sweeps)),
                (None, None) => "to convergence".to_string(),
            };
            exp_dp = exp_dp.saturating_add(work);
            exp_transitions = exp_transitions.max(transitions);
            let steps = c.budget.timesteps.unwrap_or(0).saturating_mul(reps);
            exp_runs = exp_runs.saturating_add(reps);
            exp_steps = exp_steps.saturating_add(steps);
            // An episode budget's steps (and greedy rollouts) are known only as a bound.
            let bound = crate::suite::config_step_bound(c);
            let shown = if bound > 0 && c.budget.timesteps.is_none() {
                format!("<= {}", group(bound))
            } else {
                group(steps)
            };
            let _ = writeln!(
                s,
                "  {:<12} {:<60} {:>4} x {:<14} = {:>12} steps",
                c.id, c.label, reps, budget, shown
            );
        }
        let _ = writeln!(
            s,
            "  {} configurations, {} runs, {} environment steps",
            e.configs.len(),
            exp_runs,
            group(exp_steps)
        );
        if exp_dp > 0 {
            let _ = writeln!(
                s,
                "  dynamic programming: at most {} operations (max_sweeps x transitions x the next state's actions; up to {} transitions)",
                group(exp_dp),
                group(exp_transitions)
            );
        }
        if let Some(a) = &e.adaptive {
            let d = crate::analysis::sequential::Design::new(a);
            let _ = writeln!(
                s,
                "  adaptive: {} repetitions of each, then {} more at a time while a comparison is undecided, at most {} (the runs and steps above); {} looks at error rate {}",
                a.min,
                a.batch,
                a.max,
                d.looks(),
                a.alpha
            );
        }
        if let Some(spec) = &e.evaluate {
            let (_, steps, bound) = crate::suite::evaluate::bound(e);
            let _ = writeln!(
                s,
                "  then evaluate: the best by {} rerun on {} fresh repetitions (at most {} environment steps)",
                spec.select_by,
                spec.repetitions,
                group(steps.max(bound))
            );
        }
    }
    let (runs, steps) = plan.size();
    let bound = plan.episode_step_bound();
    let configs: usize = plan.experiments.iter().map(|e| e.configs.len()).sum();
    let _ = writeln!(
        s,
        "\ntotal: {} experiments, {configs} configurations, {runs} runs, {} environment steps{}",
        plan.experiments.len(),
        group(steps),
        if bound > 0 {
            format!(
                " (and at most {} more in episode budgets and greedy rollouts)",
                group(bound)
            )
        } else {
            String::new()
        }
    );
    let dp = plan.dp_work();
    if dp > 0 {
        let _ = writeln!(
            s,
            "dynamic programming: at most {} operations (max_sweeps x transitions x the next state's actions; limit {} without --allow-large)",
            group(dp),
            group(crate::suite::limits::MAX_DP_WORK)
        );
    }
    s
}

/// Thousands separated by spaces: `130 000 000`.
pub fn group(n: u64) -> String {
    let d = n.to_string();
    let mut out = String::new();
    for (i, c) in d.chars().enumerate() {
        if i > 0 && (d.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// A rate of environment steps per second: `40.2 M steps/s` from a million up, else in
/// whole thousands (`164 000 steps/s`), so an external agent's rate does not read `0.0 M`.
pub fn rate(steps_per_sec: f64) -> String {
    if !steps_per_sec.is_finite() || steps_per_sec <= 0.0 {
        return "0 steps/s".into();
    }
    if steps_per_sec >= 1e6 {
        format!("{:.1} M steps/s", steps_per_sec / 1e6)
    } else if steps_per_sec >= 1e4 {
        format!(
            "{} steps/s",
            group((steps_per_sec / 1e3).round() as u64 * 1000)
        )
    } else {
        format!("{} steps/s", group(steps_per_sec.round() as u64))
    }
}

/// One `kind:` of a section of the schema (an environment, algorithm or policy).
pub(crate) struct Kind {
    pub kind: String,
    /// Its doc comment on one line.
    pub doc: String,
    pub params: Vec<Param>,
}

/// One parameter of a [`Kind`].
pub(crate) struct Param {
    pub name: String,
    /// Its type in words (`number`, `standard|king`, `list of integer`).
    pub ty: String,
    pub default: Option<Value>,
    /// Its doc comment on one line.
    pub doc: String,
}

/// The environments, algorithms and policies of the suite schema, by section (titles
/// in lower case), each with its parameters: what `rlsuite list` and the book's
/// reference chapter show.
pub(crate) fn kinds() -> Vec<(&'static str, Vec<Kind>)> {
    let root = suite_schema();
    [
        ("environments", "EnvSpec"),
        ("algorithms", "AlgorithmSpec"),
        ("policies", "PolicySpec"),
    ]
    .into_iter()
    .map(|(title, def)| {
        let alts = definition(&root, def)
            .and_then(|d| d.get("oneOf"))
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let kinds = alts
            .iter()
            .map(|alt| {
                let doc = |v: &Value| {
                    v.get("description")
                        .and_then(Value::as_str)
                        .map(first_line)
                        .unwrap_or_default()
                };
                let params = alt
                    .get("properties")
                    .and_then(Value::as_object)
                    .into_iter()
                    .flatten()
                    .filter(|(name, _)| *name != "kind")
                    .map(|(name, p)| Param {
                        name: name.clone(),
                        ty: type_name(p, &root),
                        default: p.get("default").cloned(),
                        doc: doc(p),
                    })
                    .collect();
                Kind {
                    kind: alt
                        .pointer("/properties/kind/const")
                        .and_then(Value::as_str)
                        .unwrap_or("?")
                        .to_string(),
                    doc: doc(alt),
                    params,
                }
            })
            .collect();
        (title, kinds)
    })
    .collect()
}

/// `rlsuite list`: environments, algorithms and policies with their parameters and
/// defaults, read from the same schema the suite files are checked against.
pub fn list_text() -> String {
    let mut s = String::new();
    for (title, kinds) in kinds() {
        let _ = writeln!(s, "{title}:");
        for k in kinds {
            let _ = writeln!(s, "  {}: {}", k.kind, k.doc);
            for p in k.params {
                let default = p.default.map(|d| format!(" = {d}")).unwrap_or_default();
                let _ = writeln!(s, "      {} ({}){default}  {}", p.name, p.ty, p.doc);
            }
        }
        s.push('\n');
    }
    s.push_str("experiment settings (in `defaults`, an experiment, or a grid key): environment, algorithm, policy, timesteps, episodes, max_episode_length, repetitions\n");
    s.push_str("learning_rate: a number in (0, 1], `sample_average` (1 / N(s, a)), or `{ initial, power }` (initial / N(s, a)^power)\n");
    s.push_str("indicators (per experiment): `{ name, kind: action_taken, state, action, per: step|episode }` or `{ name, kind: optimal_action }`; plotted by a figure with `metric: indicator, indicator: NAME`\n");
    s
}

/// A doc comment on one line (its lines joined).
fn first_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn type_name(p: &Value, root: &Value) -> String {
    if let Some(r) = p.get("$ref").and_then(Value::as_str) {
        let name = r.rsplit('/').next().unwrap_or(r);
        if let Some(d) = definition(root, name) {
            if let Some(e) = d.get("enum").and_then(Value::as_array) {
                return e
                    .iter()
                    .filter_map(Value::as_str)
                    .collect::<Vec<_>>()
                    .join("|");
            }
            if let Some(alts) = d.get("oneOf").and_then(Value::as_array) {
                let names: Vec<String> = alts
                    .iter()
                    .filter_map(|a| {
                        a.get("const")
                            .or_else(|| a.get("enum").and_then(|e| e.get(0)))
                    })
                    .map(|v| {
                        v.as_str()
                            .map(str::to_string)
                            .unwrap_or_else(|| v.to_string())
                    })
                    .collect();
                if !names.is_empty() {
                    return names.join("|");
                }
            }
        }
        return name.to_string();
    }
    match p.get("type") {
        Some(Value::String(t)) if t == "array" => format!(
            "list of {}",
            p.get("items")
                .map(|i| type_name(i, root))
                .unwrap_or_default()
        ),
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts
            .iter()
            .filter_map(Value::as_str)
            .filter(|t| *t != "null")
            .collect::<Vec<_>>()
            .join("|"),
        _ => match p.get("anyOf").and_then(Value::as_array) {
            Some(a) => a
                .iter()
                .filter(|x| x.get("type").and_then(Value::as_str) != Some("null"))
                .map(|x| type_name(x, root))
                .collect::<Vec<_>>()
                .join("|"),
            None => "value".into(),
        },
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_graded_run_has_a_folder_of_its_own_named_whole() {
        use std::path::{Path, PathBuf};
        let out = |a: Option<&str>| super::default_out("assignment1_external", a.map(Path::new));
        assert_eq!(out(None), PathBuf::from("reports/assignment1_external"));
        for dir in ["handins", "handins/", "./handins", "../course/handins"] {
            assert_eq!(
                out(Some(dir)),
                PathBuf::from("reports/assignment1_external-handins"),
                "{dir}"
            );
        }
        assert_eq!(
            out(Some("week 3 (late)")),
            PathBuf::from("reports/assignment1_external-week-3--late")
        );
    }

    #[test]
    fn groups_thousands() {
        assert_eq!(super::group(130_000_000), "130 000 000");
        assert_eq!(super::group(999), "999");
        assert_eq!(super::group(1000), "1 000");
    }

    #[test]
    fn rates_read_in_millions_or_thousands() {
        assert_eq!(super::rate(40.24e6), "40.2 M steps/s");
        assert_eq!(super::rate(163_712.0), "164 000 steps/s");
        assert_eq!(super::rate(812.4), "812 steps/s");
        assert_eq!(super::rate(0.0), "0 steps/s");
        assert_eq!(super::rate(f64::NAN), "0 steps/s");
    }
}
