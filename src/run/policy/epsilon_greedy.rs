//! The epsilon-greedy policy: with probability `epsilon` a uniformly random action,
//! otherwise the greedy one (ties uniform), so the greedy action has probability
//! `1 - epsilon + epsilon / |A|`.
//!
//! Random numbers per choice: one `uniform()` for the exploration draw, then one
//! `below(|A|)` when exploring, or the greedy tie-breaking draws.

use crate::run::policy::{Policy, greedy_action, greedy_probabilities};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the epsilon_greedy policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EpsilonGreedyParams {
    /// Probability of a uniformly random action, in [0, 1].
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
}

fn default_epsilon() -> f64 {
    0.1
}

/// The built policy.
#[derive(Clone, Debug)]
pub struct EpsilonGreedy {
    epsilon: f64,
}

impl EpsilonGreedy {
    /// The policy; `_n_actions` is kept for symmetry with the other policies (the
    /// exploratory draw is over the actions of the state, `q.len()`).
    pub fn new(epsilon: f64, _n_actions: usize) -> Self {
        EpsilonGreedy { epsilon }
    }
}

impl Policy for EpsilonGreedy {
    #[inline(always)]
    fn select(&mut self, _s: usize, q: &[f64], rng: &mut RunRng) -> usize {
        if rng.bernoulli(self.epsilon) {
            rng.below(q.len())
        } else {
            greedy_action(q, rng)
        }
    }

    fn probabilities(&self, _s: usize, q: &[f64], out: &mut [f64]) {
        greedy_probabilities(q, out);
        let explore = self.epsilon / q.len() as f64;
        for o in out.iter_mut() {
            *o = (1.0 - self.epsilon) * *o + explore;
        }
    }
}
