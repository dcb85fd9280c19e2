//! What the learners share beside the registry: the default values of their parameters,
//! the problems of a step size and a discount, and a state's row of a Q-table.

use crate::run::env::Environment;

/// Problems of a learner's step size and discount.
pub(super) fn rate_and_discount(
    alpha: &super::step_size::LearningRate,
    gamma: f64,
    out: &mut Vec<(String, String)>,
) {
    alpha.problems(out);
    discount(gamma, out);
}

/// The problem of a discount outside [0, 1].
pub(super) fn discount(gamma: f64, out: &mut Vec<(String, String)>) {
    if !(0.0..=1.0).contains(&gamma) {
        out.push(("gamma".into(), format!("must be in [0, 1], found {gamma}")));
    }
}

/// The Q-values of the actions state `s` has (its first `env.actions(s)` columns) in a
/// table `q[s * n_actions + a]`.
#[inline(always)]
pub(crate) fn row_of<'q, E: Environment>(q: &'q [f64], env: &E, s: usize, na: usize) -> &'q [f64] {
    let i = s * na;
    &q[i..i + env.actions(s)]
}

/// Defaults shared by the learners' parameter structs (the assignment's values).
pub mod defaults {
    pub fn learning_rate() -> f64 {
        0.25
    }
    pub fn gamma() -> f64 {
        1.0
    }
}
