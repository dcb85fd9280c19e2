//! SARSA (on-policy TD), Sutton & Barto (2018) §6.4:
//!
//! `Q(s,a) <- Q(s,a) + alpha * ( r + gamma * Q(s',a') - Q(s,a) )`,
//! where `a'` is drawn from the behaviour policy at `s'` (before the update) and is the
//! action actually taken next; target `r` alone when `s'` is terminal (no `a'` is drawn).
//! At a truncation the update still bootstraps with the drawn `a'`, which is then dropped.

use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, row_of};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of sarsa.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SarsaParams {
    /// Step size alpha: a number in (0, 1], `sample_average` (1 / N(s, a)), or a
    /// schedule `{ initial, power }` (initial / N(s, a)^power).
    #[serde(default)]
    pub learning_rate: LearningRate,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
}

/// One repetition of SARSA.
pub fn run<E: Environment, P: Policy>(
    p: &SarsaParams,
    env: &E,
    mut policy: P,
    budget: &Budget,
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (gamma, na) = (p.gamma, env.n_actions());
    let mut q = vec![0.0; env.n_states() * na];
    let mut step = StepSize::new(&p.learning_rate, q.len());
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    let mut a = policy.select(s, row_of(&q, env, s, na), rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let st = env.step_at(s, a, rec.timesteps(), rng);
        rec.step(s, a, st.reward);
        let i = s * na + a;
        if st.terminal {
            q[i] += step.next(i) * (st.reward - q[i]);
        } else {
            let a2 = policy.select(st.next, row_of(&q, env, st.next, na), rng);
            q[i] += step.next(i) * (st.reward + gamma * q[st.next * na + a2] - q[i]);
            (s, a) = (st.next, a2);
        }
        len += 1;
        if st.terminal || len >= max_len {
            rec.end_episode(st.terminal);
            (episodes, len) = (episodes + 1, 0);
            s = env.reset(rng);
            a = policy.select(s, row_of(&q, env, s, na), rng);
        }
    }
    rec.finish(q)
}
