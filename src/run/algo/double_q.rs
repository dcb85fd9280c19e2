//! Double Q-learning (Sutton & Barto §6.7). The behaviour policy acts on `Q1 + Q2`; each
//! step, with probability 1/2 (one `uniform()`), update `Q1`, otherwise `Q2` symmetrically:
//!
//! `Q1(s,a) <- Q1(s,a) + alpha * ( r + gamma * Q2(s', argmax_{a'} Q1(s',a')) - Q1(s,a) )`,
//! argmax ties uniform; target `r` alone when `s'` is terminal. The returned table is
//! `(Q1 + Q2) / 2`. A counting step size counts the updates of each table separately.

use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, row_of};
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
    /// Step size alpha: a number in (0, 1], `sample_average` (1 / N(s, a)), or a
    /// schedule `{ initial, power }` (initial / N(s, a)^power).
    #[serde(default)]
    pub learning_rate: LearningRate,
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
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (gamma, na) = (p.gamma, env.n_actions());
    let mut q1 = vec![0.0; env.n_states() * na];
    let mut q2 = q1.clone();
    let mut step1 = StepSize::new(&p.learning_rate, q1.len());
    let mut step2 = step1.clone();
    let mut sum = vec![0.0; na];
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let k = env.actions(s);
        for (a, x) in sum[..k].iter_mut().enumerate() {
            *x = q1[s * na + a] + q2[s * na + a];
        }
        let a = policy.select(s, &sum[..k], rng);
        let st = env.step_at(s, a, rec.timesteps(), rng);
        rec.step(s, a, st.reward);
        let (upd, other, step) = if rng.bernoulli(0.5) {
            (&mut q1, &q2, &mut step1)
        } else {
            (&mut q2, &q1, &mut step2)
        };
        let target = if st.terminal {
            st.reward
        } else {
            let best = greedy_action(row_of(upd, env, st.next, na), rng);
            st.reward + gamma * other[st.next * na + best]
        };
        let i = s * na + a;
        upd[i] += step.next(i) * (target - upd[i]);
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
