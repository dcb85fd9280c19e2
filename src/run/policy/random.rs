//! The uniformly random policy: every action of the state with equal probability,
//! whatever the values (the book's equiprobable random policy, Sutton & Barto 2018,
//! Example 4.1). A fixed policy, so prediction learners can evaluate it.
//!
//! Random numbers: one `below(k)` in a state with `k > 1` actions, none with one action
//! (a random walk's single action is the walk's own policy).

use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the random policy (none).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomParams {}

/// The built policy.
#[derive(Clone, Copy, Debug, Default)]
pub struct Random;

impl Policy for Random {
    #[inline(always)]
    fn select(&mut self, _s: usize, q: &[f64], rng: &mut RunRng) -> usize {
        if q.len() <= 1 { 0 } else { rng.below(q.len()) }
    }

    fn probabilities(&self, _s: usize, q: &[f64], out: &mut [f64]) {
        let p = 1.0 / q.len().max(1) as f64;
        out.iter_mut().for_each(|o| *o = p);
    }
}
