//! Labels for people: parameter symbols (ε, α, τ, γ, T), algorithm and policy names
//! ("Q-learning", "ε-greedy"), and configuration labels made of the parameters that
//! vary (fixed ones are left out).

use crate::analysis::{ConfigResult, ExperimentResult};
use serde_json::Value;

pub use crate::suite::label::{agent_command, fmt_value, kind_name, short_param};

/// `ε = 0.05`, or the kind's name for a `*.kind` parameter.
pub fn param_text(path: &str, v: &Value) -> String {
    if path.ends_with(".kind") {
        kind_name(&fmt_value(v))
    } else if let Some(command) = agent_command(path, v) {
        // An external agent by its name (`q_learning.py`), as the grading table has it.
        crate::run::algo::external::agent_name(&command)
    } else {
        crate::suite::label::assignment(path, v)
    }
}

/// Parameters as `(path, value)`.
pub type Params<'a> = Vec<(&'a str, &'a Value)>;

/// The swept parameters of `c` (except `exclude`), in the experiment's order: the
/// categorical ones (kinds, names) and the ordered ones (numbers), as `(path, value)`.
pub fn varying<'a>(
    e: &'a ExperimentResult,
    c: &'a ConfigResult,
    exclude: &[String],
) -> (Params<'a>, Params<'a>) {
    let mut cat = Vec::new();
    let mut ord = Vec::new();
    // The algorithm's parameters, then the policy's, then the others (repetitions, T).
    let group = |p: &str| {
        if p.starts_with("algorithm.") {
            0
        } else if p.starts_with("policy.") {
            1
        } else {
            2
        }
    };
    let mut swept: Vec<&String> = e.swept.iter().collect();
    swept.sort_by_key(|p| group(p));
    for p in swept.into_iter().filter(|p| !exclude.contains(p)) {
        let Some(v) = c.params.get(p) else { continue };
        if v.is_number() {
            ord.push((p.as_str(), v));
        } else {
            cat.push((p.as_str(), v));
        }
    }
    (cat, ord)
}

/// Whether the configurations of `e` run in more than one environment.
fn several_environments(e: &ExperimentResult) -> bool {
    e.configs
        .iter()
        .any(|c| c.environment != e.configs[0].environment)
}

/// A configuration's label for people, in the one style of `suite::label::readable`
/// (the label results.json, `plan` and the console show): the environment's name when
/// it varies, the algorithm and policy with their swept parameters, the other swept
/// parameters; `exclude` leaves out what a panel, axis or column already says.
pub fn display_label(e: &ExperimentResult, c: &ConfigResult, exclude: &[String]) -> String {
    let by_name = several_environments(e);
    let swept: Vec<String> = e
        .swept
        .iter()
        .filter(|k| !by_name || !k.starts_with("environment."))
        .cloned()
        .collect();
    let label = crate::suite::label::readable(
        &c.params,
        &crate::suite::label::algorithm_name(&c.params),
        &swept,
        by_name.then_some(c.environment.as_str()),
        exclude,
    );
    if label.is_empty() {
        c.label.clone()
    } else {
        label
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn names_for_people() {
        assert_eq!(short_param("algorithm.learning_rate"), "α");
        assert_eq!(short_param("policy.epsilon"), "ε");
        assert_eq!(short_param("policy.tau"), "τ");
        assert_eq!(short_param("max_episode_length"), "T");
        assert_eq!(
            param_text("algorithm.kind", &json!("n_step_q_learning")),
            "n-step Q-learning"
        );
        assert_eq!(param_text("policy.epsilon", &json!(0.05)), "ε = 0.05");
        assert_eq!(fmt_value(&json!("q_learning")), "q_learning");
        assert_eq!(
            param_text(
                "algorithm.command",
                &json!(["python3", "../class/alice.py"])
            ),
            "alice.py"
        );
    }
}
