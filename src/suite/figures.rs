//! Validation of an experiment's figures and indicators against its expanded
//! configurations: filters that select something, facet and sensitivity parameters the
//! experiment has, learned-policy figures on gridworlds, indicator names, states and
//! actions that exist.

use crate::suite::expand::Problem;
use crate::suite::model;
use crate::suite::path::Path;
use crate::suite::plan::RunConfig;
use crate::suite::schema;
use std::collections::BTreeSet;

/// The problems of experiment `i`'s figures (`swept`: its swept parameters; `overridden`:
/// the suite runs under `--set` overrides, so a filter may legitimately match nothing).
pub fn check(
    def: &model::ExperimentDef,
    i: usize,
    configs: &[RunConfig],
    swept: &[String],
    overridden: bool,
    problems: &mut Vec<Problem>,
) {
    let at = |s: &str| Path::root().key(s);
    // Figures are checked against the configurations (when they could be built).
    let figures: &[model::FigureSpec] = if configs.is_empty() {
        &[]
    } else {
        &def.figures
    };
    for (j, f) in figures.iter().enumerate() {
        let fpath = at("experiments").index(i).key("figures").index(j);
        if let Some(message) = learned_figure_problem(f, configs) {
            problems.push(Problem {
                path: fpath.key("learned_policy"),
                message,
            });
        }
        for (k, v) in &f.filter {
            let known: Vec<&str> = configs
                .first()
                .map(|c| c.params.keys().map(String::as_str).collect())
                .unwrap_or_default();
            if !known.contains(&k.as_str()) {
                let mut message = format!("unknown parameter `{k}`");
                if let Some(m) = schema::did_you_mean(k, known.iter().copied()) {
                    message.push_str(&format!(" (did you mean `{m}`?)"));
                }
                problems.push(Problem {
                    path: fpath.key("filter").key(k),
                    message,
                });
            } else if !overridden
                && crate::suite::check_form::select(
                    configs,
                    |c| &c.params,
                    &std::collections::BTreeMap::from([(k.clone(), v.clone())]),
                )
                .is_empty()
            {
                // (Under `--set` overrides a filter may match nothing: the figure
                // then draws nothing.)
                let mut values: Vec<String> = configs
                    .iter()
                    .filter_map(|c| c.params.get(k))
                    .map(|v| v.to_string())
                    .collect();
                values.sort();
                values.dedup();
                problems.push(Problem {
                    path: fpath.key("filter").key(k),
                    message: format!(
                        "no configuration has `{k}` = {v}; its values are {}",
                        values.join(", ")
                    ),
                });
            }
        }
        // A figure naming a parameter the experiment does not have: the message,
        // a "did you mean" among the swept parameters, and the list of them.
        let unknown = |field: &str, param: &str, mut message: String| {
            if let Some(m) = schema::did_you_mean(param, swept.iter().map(String::as_str)) {
                message.push_str(&format!(" (did you mean `{m}`?)"));
            }
            message.push_str(&format!("; swept parameters: {}", swept.join(", ")));
            Problem {
                path: at("experiments")
                    .index(i)
                    .key("figures")
                    .index(j)
                    .key(field),
                message,
            }
        };
        if let Some(facet) = &f.facet
            && !configs.iter().any(|c| c.params.contains_key(facet))
        {
            problems.push(unknown(
                "facet",
                facet,
                format!("unknown facet parameter `{facet}`"),
            ));
        }
        if let Some(param) = &f.sensitivity
            && !configs
                .iter()
                .any(|c| c.params.get(param).is_some_and(|v| v.is_number()))
        {
            // Existing but fixed is fine (a `--set` may fix a swept parameter).
            problems.push(unknown(
                "sensitivity",
                param,
                format!("`{param}` is not a numeric parameter of this experiment"),
            ));
        }
    }
}

/// What is wrong with a `learned_policy` figure: combined with another kind of figure, or
/// on an experiment with no learner on a gridworld to draw.
fn learned_figure_problem(f: &model::FigureSpec, configs: &[RunConfig]) -> Option<String> {
    if !f.learned_policy {
        return None;
    }
    if f.sensitivity.is_some() || f.performance_profile {
        return Some(
            "a figure is one kind: `learned_policy` cannot be combined with `sensitivity` or `performance_profile`".into(),
        );
    }
    use crate::run::algo::greedy_eval::MAX_LEARNED_STATES;
    let drawable = configs.iter().any(|c| {
        c.algorithm.learns()
            && (c.environment.layout().is_some() || c.environment.panels().is_some())
            && c.environment.n_states() <= MAX_LEARNED_STATES
    });
    (!drawable).then(|| {
        format!("`learned_policy` draws learned tables on a map, but no configuration of this experiment learns on an environment with one (windy_gridworld, grid_map, frozen_lake, cliff_walking, taxi, blackjack) of at most {MAX_LEARNED_STATES} states")
    })
}

/// Indicators: unique names, states and actions that exist in every configuration's
/// environment, and figures that name an indicator of the experiment.
pub fn indicator_checks(
    def: &model::ExperimentDef,
    i: usize,
    configs: &[RunConfig],
    problems: &mut Vec<Problem>,
) {
    let ipath = Path::root().key("experiments").index(i).key("indicators");
    let mut seen = BTreeSet::new();
    for (k, ind) in def.indicators.iter().enumerate() {
        if !seen.insert(ind.name.as_str()) {
            problems.push(Problem {
                path: ipath.index(k).key("name"),
                message: format!("duplicate indicator name `{}`", ind.name),
            });
        }
    }
    let mut reported = BTreeSet::new();
    // Learners and external agents record indicators; Q-value iteration takes no steps.
    let learners = configs
        .iter()
        .filter(|c| c.algorithm.needs_policy() || c.algorithm.external().is_some());
    for c in learners {
        for (k, field, message) in
            crate::run::algo::indicator_problems(&c.environment, &c.algorithm, &def.indicators)
        {
            if reported.insert((k, field.clone())) {
                problems.push(Problem {
                    path: ipath.index(k).key(&field),
                    message: format!("{message} (environment `{}`)", c.environment_name),
                });
            }
        }
    }
    for (j, f) in def.figures.iter().enumerate() {
        let fpath = Path::root()
            .key("experiments")
            .index(i)
            .key("figures")
            .index(j);
        let names: Vec<&str> = def.indicators.iter().map(|d| d.name.as_str()).collect();
        match (&f.metric, &f.indicator) {
            (model::CurveMetric::Indicator, None) => problems.push(Problem {
                path: fpath.key("metric"),
                message: format!(
                    "`metric: indicator` needs `indicator: NAME`; the experiment's indicators: {}",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ),
            }),
            (model::CurveMetric::Indicator, Some(n)) if !names.contains(&n.as_str()) => {
                let mut message = format!("no indicator `{n}` in this experiment");
                if let Some(m) = schema::did_you_mean(n, names.iter().copied()) {
                    message.push_str(&format!(" (did you mean `{m}`?)"));
                }
                message.push_str(&format!(
                    "; expected one of: {}",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ));
                problems.push(Problem {
                    path: fpath.key("indicator"),
                    message,
                });
            }
            (m, Some(_)) if *m != model::CurveMetric::Indicator => problems.push(Problem {
                path: fpath.key("indicator"),
                message: "`indicator` is only used with `metric: indicator`".into(),
            }),
            _ => {}
        }
    }
}
