//! Expected SARSA (Sutton & Barto §6.6):
//!
//! `Q(s,a) <- Q(s,a) + alpha * ( r + gamma * sum_{a'} pi(a'|s') Q(s',a') - Q(s,a) )`,
//! with `pi` the behaviour policy; target `r` alone when `s'` is terminal.

use crate::run::algo::{Budget, row};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of expected_sarsa.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExpectedSarsaParams {
    /// Step size alpha.
    #[serde(default = "crate::run::algo::defaults::learning_rate")]
    pub learning_rate: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
}

/// One repetition of Expected SARSA.
pub fn run<E: Environment, P: Policy>(
    p: &ExpectedSarsaParams,
    env: &E,
    mut policy: P,
    budget: &Budget,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, na) = (p.learning_rate, p.gamma, env.n_actions());
    let mut q = vec![0.0; env.n_states() * na];
    let mut pi = vec![0.0; na];
    let mut rec = Recorder::new();
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let a = policy.select(s, row(&q, s, na), rng);
        let st = env.step(s, a, rng);
        rec.step(st.reward);
        let target = if st.terminal {
            st.reward
        } else {
            let next = row(&q, st.next, na);
            policy.probabilities(st.next, next, &mut pi);
            st.reward + gamma * pi.iter().zip(next).map(|(p, q)| p * q).sum::<f64>()
        };
        let i = s * na + a;
        q[i] += alpha * (target - q[i]);
        len += 1;
        if st.terminal || len >= max_len {
            rec.end_episode(st.terminal);
            (episodes, len) = (episodes + 1, 0);
            s = env.reset(rng);
        } else {
            s = st.next;
        }
    }
    rec.finish(q)
}
