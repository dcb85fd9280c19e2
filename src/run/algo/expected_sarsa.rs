//! Expected SARSA (Sutton & Barto §6.6):
//!
//! `Q(s,a) <- Q(s,a) + alpha * ( r + gamma * sum_{a'} pi(a'|s') Q(s',a') - Q(s,a) )`,
//! with `pi` the behaviour policy; target `r` alone when `s'` is terminal.

use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, row_of};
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
    /// Step size alpha: a number in (0, 1], `sample_average` (1 / N(s, a)), or a
    /// schedule `{ initial, power }` (initial / N(s, a)^power).
    #[serde(default)]
    pub learning_rate: LearningRate,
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
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (gamma, na) = (p.gamma, env.n_actions());
    let mut q = vec![0.0; env.n_states() * na];
    let mut step = StepSize::new(&p.learning_rate, q.len());
    let mut pi = vec![0.0; na];
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let a = policy.select(s, row_of(&q, env, s, na), rng);
        let st = env.step_at(s, a, rec.timesteps(), rng);
        rec.step(s, a, st.reward);
        let target = if st.terminal {
            st.reward
        } else {
            let next = row_of(&q, env, st.next, na);
            let pi = &mut pi[..next.len()];
            policy.probabilities(st.next, next, pi);
            st.reward + gamma * pi.iter().zip(next).map(|(p, q)| p * q).sum::<f64>()
        };
        let i = s * na + a;
        q[i] += step.next(i) * (target - q[i]);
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
