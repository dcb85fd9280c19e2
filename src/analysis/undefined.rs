//! Why a check's metric is undefined for a configuration, in words a grader reads ("no
//! repetition's greedy policy reaches a terminal state, so ... is undefined"), rather
//! than "has no metric".

use crate::analysis::ConfigResult;
use crate::suite::check_form::DP_METRICS;

/// Why metric `name` of `c` is undefined, in words.
pub fn why_undefined(c: &ConfigResult, name: &str) -> String {
    let g = c.learned.as_ref();
    let none_terminates = g.is_some_and(|g| g.terminating == 0);
    let reps = c.repetitions;
    if DP_METRICS.contains(&name) && c.dp.is_none() {
        return format!(
            "`{name}` is a metric of Q-value iteration, and `{}` learns",
            c.label
        );
    }
    if name == "avg_reward_per_step" {
        return "the greedy policy of Q-value iteration does not reach a terminal state, so its average reward per step is undefined".into();
    }
    if name.starts_with("greedy_") {
        if g.is_none() {
            return format!(
                "`{}` leaves no Q-table to make greedy, so `{name}` is undefined",
                c.label
            );
        }
        if none_terminates {
            return format!(
                "no repetition's greedy policy reaches a terminal state, so `{name}` is undefined"
            );
        }
        if name.ends_with("_ci95_low") {
            return format!(
                "fewer than two repetitions' greedy policies reach a terminal state, so `{name}` (an interval) is undefined"
            );
        }
        if name.contains("optim") && c.dp_reference.is_none() {
            return format!(
                "the suite has no Q-value iteration of environment `{}`, so `{name}` has no optimum to compare with",
                c.environment
            );
        }
    }
    if name == "gap_to_optimum" {
        return format!(
            "the suite has no Q-value iteration of environment `{}`, so the gap to the optimum is undefined",
            c.environment
        );
    }
    if name.starts_with("return_") && c.metrics.as_ref().is_some_and(|m| m.returns.is_none()) {
        return format!(
            "`{name}` is a return per episode, which needs an episode budget (`episodes:`)"
        );
    }
    if name.starts_with("updates_to_optimal") || name == "planning_updates_mean" {
        match c.metrics.as_ref().and_then(|m| m.planning.as_ref()) {
            None => {
                return format!(
                    "`{}` does not plan from a model (dyna_q, dyna_q_plus, prioritized_sweeping do), so `{name}` is undefined",
                    c.label
                );
            }
            Some(p) if p.optimal_reached < reps => {
                return format!(
                    "the greedy path became optimal in {} of {reps} repetitions within the budget (or the environment is not deterministic), so `{name}` is undefined",
                    p.optimal_reached
                );
            }
            _ => {}
        }
    }
    if name.contains("_ci95_") && reps < 2 {
        return format!("`{name}` is an interval bound, and {reps} repetition gives no interval");
    }
    if c.metrics.is_none() && !DP_METRICS.contains(&name) {
        return format!("`{}` has no learning metrics", c.label);
    }
    format!(
        "`{name}` is undefined for `{}` (no episode completed, or too few repetitions)",
        c.label
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undefined_metrics_say_why_in_words() {
        // The snapshot suite's results (`tests/suites/snapshot.yaml`).
        let snap = include_str!("../../tests/it/snapshots/it__suite_snapshot__results_json.snap");
        let json = snap.splitn(3, "---\n").nth(2).unwrap();
        let r: crate::analysis::Results = serde_json::from_str(json).unwrap();
        let c = r
            .experiments
            .iter()
            .flat_map(|e| &e.configs)
            .find(|c| c.learned.is_some() && c.metrics.is_some())
            .unwrap()
            .clone();
        let mut none = c.clone();
        if let Some(l) = none.learned.as_mut() {
            l.terminating = 0;
        }
        assert_eq!(
            why_undefined(&none, "greedy_reward_per_step"),
            "no repetition's greedy policy reaches a terminal state, so `greedy_reward_per_step` is undefined"
        );
        let mut alone = c.clone();
        alone.dp_reference = None;
        assert!(
            why_undefined(&alone, "gap_to_optimum")
                .contains("has no Q-value iteration of environment"),
            "{}",
            why_undefined(&alone, "gap_to_optimum")
        );
        assert!(why_undefined(&c, "sweeps").contains("is a metric of Q-value iteration"));
        let mut one = c.clone();
        one.repetitions = 1;
        assert!(why_undefined(&one, "final_ci95_low").contains("1 repetition gives no interval"));
    }
}
