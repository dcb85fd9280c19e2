//! n-step Q-learning with episode-wise updates, Sutton & Barto (2018) §7.3 (here without importance sampling, as the course defines it). Collect one episode
//! (at most `max_episode_length` steps, stopping at a terminal state or when the timestep
//! budget runs out), then for each `t` of it, with `m = min(n, T_ep - t)`:
//!
//! `G_t = sum_{i=0}^{m-1} gamma^i r_{t+i} + gamma^m max_a Q(s_{t+m}, a)`
//! (bootstrap left out when `s_{t+m}` is terminal),
//! `Q(s_t,a_t) <- Q(s_t,a_t) + alpha * ( G_t - Q(s_t,a_t) )`, in order `t = 0, 1, ...`.

use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, Episode, row_of};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::{Policy, max_value};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of n_step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NStepParams {
    /// Step size alpha: a number in (0, 1], `sample_average` (1 / N(s, a)), or a
    /// schedule `{ initial, power }` (initial / N(s, a)^power).
    #[serde(default)]
    pub learning_rate: LearningRate,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// Depth n >= 1 of the target (1 is one-step Q-learning with episode-wise updates).
    pub n: usize,
}

/// One repetition of n-step Q-learning.
pub fn run<E: Environment, P: Policy>(
    p: &NStepParams,
    env: &E,
    mut policy: P,
    budget: &Budget,
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (gamma, na) = (p.gamma, env.n_actions());
    let mut q = vec![0.0; env.n_states() * na];
    let mut step = StepSize::new(&p.learning_rate, q.len());
    let mut ep = Episode::default();
    let mut episodes = 0u64;
    while !budget.spent(rec.timesteps(), episodes) {
        ep.collect(env, &mut policy, &q, budget, episodes, &mut rec, rng);
        episodes += 1;
        let t_ep = ep.rewards.len();
        if t_ep == 0 {
            break; // a zero-length cap: nothing can ever be collected
        }
        for t in 0..t_ep {
            let m = p.n.min(t_ep - t);
            let (mut g, mut disc) = (0.0, 1.0);
            for &r in &ep.rewards[t..t + m] {
                g += disc * r;
                disc *= gamma;
            }
            if !(ep.terminated && t + m == t_ep) {
                g += disc * max_value(row_of(&q, env, ep.states[t + m], na));
            }
            let i = ep.states[t] * na + ep.actions[t];
            q[i] += step.next(i) * (g - q[i]);
        }
    }
    rec.finish(q)
}
