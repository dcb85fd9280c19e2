//! Constant-alpha Monte Carlo prediction, Sutton & Barto (2018) §6.1, eq. 6.1:
//!
//! `V(S_t) <- V(S_t) + alpha * ( G_t - V(S_t) )`, `G_t = R_{t+1} + gamma G_{t+1}`,
//!
//! at the end of each episode, for `t = 0, 1, ..., T-1` in order (each update reading the
//! value as the previous ones left it). Every-visit by default (every `t`), or
//! first-visit (§5.1: only the first `t` at which `S_t` occurs in the episode). This is
//! the offline lambda-return algorithm (§12.1) with `lambda = 1`. A truncated episode's
//! return is cut short (no bootstrap).
//!
//! With `batch: true`, batch updating (§6.3, Figure 6.2) on the returns of every
//! episode seen so far, until the values stop changing (see `td0`).

use crate::run::algo::td0::batch;
use crate::run::algo::{Budget, Episode, prediction};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of mc_prediction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct McPredictionParams {
    /// Constant step size alpha in (0, 1].
    pub alpha: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// The initial value of every non-terminal state (0.5 in Example 6.2).
    #[serde(default)]
    pub initial_value: f64,
    /// Update only the first visit of each state in an episode (default: every visit).
    #[serde(default)]
    pub first_visit: bool,
    /// Batch updating (Figure 6.2).
    #[serde(default)]
    pub batch: bool,
    /// Batch updating stops when a sweep changes no value by more than this.
    #[serde(default = "batch::default_tolerance")]
    pub batch_tolerance: f64,
}

impl McPredictionParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        prediction::common_problems(self.alpha, self.gamma, self.initial_value, out);
        batch::problems(self.batch_tolerance, out);
    }
}

/// One repetition of Monte Carlo prediction.
pub fn run<E: Environment, P: Policy>(
    p: &McPredictionParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, first) = (p.alpha, p.gamma, p.first_visit);
    let n = env.n_states();
    let mut returns: Vec<f64> = Vec::new();
    // The first time each state occurs in the episode (`usize::MAX`: not yet).
    let mut first_t = vec![usize::MAX; n];
    let mut store = p.batch.then(|| batch::Store::new(n));
    prediction::run(
        env,
        policy,
        budget,
        rec,
        rng,
        gamma,
        p.initial_value,
        |ep: &Episode, v| {
            let len = ep.rewards.len();
            returns.resize(len, 0.0);
            let mut g = 0.0;
            for t in (0..len).rev() {
                g = ep.rewards[t] + gamma * g;
                returns[t] = g;
            }
            if first {
                for (t, &s) in ep.states[..len].iter().enumerate() {
                    if first_t[s] == usize::MAX {
                        first_t[s] = t;
                    }
                }
            }
            let counts = |t: usize| !first || first_t[ep.states[t]] == t;
            if let Some(store) = store.as_mut() {
                for t in (0..len).filter(|&t| counts(t)) {
                    store.steps.push((ep.states[t], returns[t], ep.states[t]));
                }
                store.train(v, alpha, p.batch_tolerance, |s, g, _, v| g - v[s]);
            } else {
                for t in (0..len).filter(|&t| counts(t)) {
                    let s = ep.states[t];
                    v[s] += alpha * (returns[t] - v[s]);
                }
            }
            if first {
                for &s in &ep.states[..len] {
                    first_t[s] = usize::MAX;
                }
            }
        },
    )
}
