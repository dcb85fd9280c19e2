//! Watkins's Q(lambda), Sutton & Barto (2018) §12.10 (and §7.6 of the first edition's
//! boxed algorithm), tabular, accumulating traces:
//!
//! `A'` drawn from the behaviour policy at `S'`; `A*` a greedy action at `S'` (`A'` when
//! it ties for the maximum),
//! `delta = R + gamma Q(S', A*) - Q(S, A)` (`R` alone when `S'` is terminal),
//! `z(S, A) <- z(S, A) + 1`, `Q <- Q + alpha delta z`,
//! then `z <- gamma lambda z` if `A'` is greedy, else `z <- 0` (the traces are cut after
//! an exploratory action).
//!
//! `lambda = 0` is Q-learning with the behaviour's next action drawn before the update.
//! Traces are 0 at the start of every episode; no allocation per step.

use crate::run::algo::sarsa_lambda::{self, decay};
use crate::run::algo::td_lambda::Traces;
use crate::run::algo::{Budget, row_of};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::{Policy, max_value};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of q_lambda.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct QLambdaParams {
    /// Constant step size alpha in (0, 1].
    #[serde(default = "crate::run::algo::defaults::learning_rate")]
    pub learning_rate: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// Trace decay lambda in [0, 1].
    pub lambda: f64,
}

impl QLambdaParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        sarsa_lambda::problems(self.learning_rate, self.gamma, self.lambda, out);
    }
}

/// One repetition of Watkins's Q(lambda).
pub fn run<E: Environment, P: Policy>(
    p: &QLambdaParams,
    env: &E,
    mut policy: P,
    budget: &Budget,
    mut rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, na) = (p.learning_rate, p.gamma, env.n_actions());
    let mut q = vec![0.0; env.n_states() * na];
    let mut tr = Traces::new(q.len());
    let (max_len, mut episodes, mut len) = (budget.max_len(), 0u64, 0u64);
    let mut s = env.reset(rng);
    let mut a = policy.select(s, row_of(&q, env, s, na), rng);
    while !budget.spent(rec.timesteps(), episodes) {
        let st = env.step_at(s, a, rec.timesteps(), rng);
        rec.step(s, a, st.reward);
        let i = s * na + a;
        let mut target = st.reward;
        let (mut a2, mut greedy) = (0, true);
        if !st.terminal {
            let row = row_of(&q, env, st.next, na);
            a2 = policy.select(st.next, row, rng);
            let best = max_value(row);
            greedy = row[a2] == best;
            target += gamma * best;
        }
        let delta = target - q[i];
        tr.touch(i);
        tr.z[i] += 1.0;
        let step = alpha * delta;
        for &j in &tr.touched {
            q[j] += step * tr.z[j];
        }
        decay(&mut tr, if greedy { gamma * p.lambda } else { 0.0 });
        (s, a) = (st.next, a2);
        len += 1;
        if st.terminal || len >= max_len {
            rec.end_episode(st.terminal);
            (episodes, len) = (episodes + 1, 0);
            tr.clear();
            s = env.reset(rng);
            a = policy.select(s, row_of(&q, env, s, na), rng);
        }
    }
    rec.finish(q)
}
