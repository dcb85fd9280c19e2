//! Monte Carlo control, Sutton & Barto (2018) ch. 5 (every-visit, constant step size): n-step Q-learning with the bootstrap removed
//! entirely. Collect one episode as n-step does, then backward from its end:
//!
//! `G_t = r_t + gamma * G_{t+1}` (`G_T = 0`: no bootstrap, even after a truncation),
//! `Q(s_t,a_t) <- Q(s_t,a_t) + alpha * ( G_t - Q(s_t,a_t) )`, in order `t = T-1, ..., 0`.

use crate::run::algo::step_size::{LearningRate, StepSize};
use crate::run::algo::{Budget, Episode};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of monte_carlo.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloParams {
    /// Step size alpha: a number in (0, 1], `sample_average` (1 / N(s, a)), or a
    /// schedule `{ initial, power }` (initial / N(s, a)^power).
    #[serde(default)]
    pub learning_rate: LearningRate,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
}

/// One repetition of Monte Carlo control.
pub fn run<E: Environment, P: Policy>(
    p: &MonteCarloParams,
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
        if ep.rewards.is_empty() {
            break; // a zero-length cap: nothing can ever be collected
        }
        let mut g = 0.0;
        for t in (0..ep.rewards.len()).rev() {
            g = ep.rewards[t] + gamma * g;
            let i = ep.states[t] * na + ep.actions[t];
            q[i] += step.next(i) * (g - q[i]);
        }
    }
    rec.finish(q)
}
