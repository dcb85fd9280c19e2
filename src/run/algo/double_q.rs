//! Double Q-learning (Sutton & Barto §6.7). The behaviour policy acts on `Q1 + Q2`; each
//! step, with probability 1/2 (one `uniform()`), update `Q1`, otherwise `Q2` symmetrically:
//!
//! `Q1(s,a) <- Q1(s,a) + alpha * ( r + gamma * Q2(s', argmax_{a'} Q1(s',a')) - Q1(s,a) )`,
//! argmax ties uniform; target `r` alone when `s'` is terminal. The returned table is
//! `(Q1 + Q2) / 2`.

use crate::run::algo::{Budget, row};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::{Policy, greedy_action};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of double_q.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DoubleQLearningParams {
    /// Step size alpha.
    #[serde(default = "crate::run::algo::defaults::learning_rate")]
    pub learning_rate: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
}

/// One repetition of Double Q-learning.
pub fn run<E: Environment, P: Policy>(
    p: &DoubleQLearningParams,
    env: &E,
    mut policy: P,
    budget: &Budget,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, na) = (p.learning_rate, p.gamma, env.n_actions());
    let mut q1 = vec![0.0; env.n_states() * na];
    let mut q2 = q1.clone();
    let mut sum = vec![0.0; na];
    let mut rec = Recorder::new();
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    while !budget.spent(rec.timesteps(), episodes) {
        for (a, x) in sum.iter_mut().enumerate() {
            *x = q1[s * na + a] + q2[s * na + a];
        }
        let a = policy.select(s, &sum, rng);
        let st = env.step(s, a, rng);
        rec.step(st.reward);
        let (upd, other) = if rng.bernoulli(0.5) {
            (&mut q1, &q2)
        } else {
            (&mut q2, &q1)
        };
        let target = if st.terminal {
            st.reward
        } else {
            let best = greedy_action(row(upd, st.next, na), rng);
            st.reward + gamma * other[st.next * na + best]
        };
        let i = s * na + a;
        upd[i] += alpha * (target - upd[i]);
        len += 1;
        if st.terminal || len >= max_len {
            rec.end_episode(st.terminal);
            (episodes, len) = (episodes + 1, 0);
            s = env.reset(rng);
        } else {
            s = st.next;
        }
    }
    let q = q1.iter().zip(&q2).map(|(a, b)| 0.5 * (a + b)).collect();
    rec.finish(q)
}
