//! Validation of grading checks against the expanded experiments: the form of each
//! check ([`check_form::form_problems`]), metrics that fit the configuration they read
//! (learning or Q-value iteration), and selectors that pick exactly one configuration
//! (or one per agent), with [`selector::diagnose`] saying why one does not.

use crate::suite::check_form;
use crate::suite::expand::Problem;
use crate::suite::model::CheckSpec;
use crate::suite::path::Path;
use crate::suite::plan::PlannedExperiment;
use crate::suite::selector;

/// The problems of check `i`; its selectors are checked when `e` (its experiment, when it
/// expanded and no `--set` override may have changed it) is given.
pub fn check(i: usize, c: &CheckSpec, e: Option<&PlannedExperiment>, problems: &mut Vec<Problem>) {
    let cp = Path::root().key("checks").index(i);
    for (field, message) in check_form::form_problems(c) {
        let p = if field.is_empty() {
            cp.clone()
        } else {
            cp.key(&field)
        };
        problems.push(Problem { path: p, message });
    }
    let Some(e) = e else {
        return;
    };
    if c.stage == crate::suite::model::CheckStage::Evaluation {
        if e.evaluate.is_none() {
            problems.push(Problem {
                path: cp.key("stage"),
                message: format!(
                    "experiment `{}` has no `evaluate` stage; add `evaluate: {{select_by: final_mean, repetitions: 20}}` to it, or check the tuning stage",
                    e.id
                ),
            });
        }
        return;
    }
    let mut selectors = vec![("config", &c.config)];
    if let Some(b) = &c.beats {
        selectors.push(("beats", b));
    }
    for (field, sel) in selectors {
        let picked = check_form::select(&e.configs, |c| &c.params, sel);
        if let ([one], Some(m)) = (&picked[..], &c.metric) {
            let dp = !one.algorithm.learns();
            let dp_metric = check_form::DP_METRICS.contains(&m.as_str());
            if dp != dp_metric && check_form::METRICS.contains(&m.as_str()) {
                problems.push(Problem {
                    path: cp.key("metric"),
                    message: if dp {
                        format!("`{m}` is a learning metric, but `{}` is a Q-value iteration; expected one of {}", one.label, check_form::DP_METRICS.join(", "))
                    } else {
                        format!("`{m}` is a Q-value iteration metric, but `{}` learns; expected one of {}", one.label, check_form::LEARNING_METRICS.join(", "))
                    },
                });
            }
        }
        let n = picked.len();
        let per_agent = check_form::per_agent(&e.configs, |c| &c.params, sel);
        let graded = !per_agent.is_empty()
            && per_agent
                .iter()
                .all(|(_, s)| check_form::select(&e.configs, |c| &c.params, s).len() == 1);
        // A check graded once per agent selects one configuration per agent.
        if graded || (field == "beats" && n > 1) {
            continue;
        }
        for (key, message) in selector::diagnose(&e.configs, &e.swept, &e.id, sel) {
            // A check without `config` is located at the check itself.
            let base = if sel.is_empty() && field == "config" {
                cp.clone()
            } else {
                cp.key(field)
            };
            problems.push(Problem {
                path: key.map_or(base.clone(), |k| base.key(&k)),
                message: if sel.is_empty() {
                    format!("no `{field}` given: {message}")
                } else {
                    message
                },
            });
        }
    }
}
