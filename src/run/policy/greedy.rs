//! The greedy policy: `argmax_a Q(s, a)`, ties broken uniformly at random.

use crate::run::policy::{Policy, greedy_action, greedy_probabilities};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the greedy policy (none).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GreedyParams {}

/// The built policy.
#[derive(Clone, Copy, Debug, Default)]
pub struct Greedy;

impl Policy for Greedy {
    #[inline(always)]
    fn select(&mut self, _s: usize, q: &[f64], rng: &mut RunRng) -> usize {
        greedy_action(q, rng)
    }

    fn probabilities(&self, _s: usize, q: &[f64], out: &mut [f64]) {
        greedy_probabilities(q, out);
    }
}
