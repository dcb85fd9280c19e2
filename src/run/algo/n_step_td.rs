//! n-step TD prediction, Sutton & Barto (2018) §7.1, eq. 7.1 and 7.2:
//!
//! `G_{t:t+n} = R_{t+1} + gamma R_{t+2} + ... + gamma^{n-1} R_{t+n} + gamma^n V(S_{t+n})`,
//! `V(S_t) <- V(S_t) + alpha * ( G_{t:t+n} - V(S_t) )`,
//!
//! made at time `t + n` (or at the episode's end `T` for `t + n >= T`, where the return
//! is the Monte Carlo one, `V(terminal) = 0`), for `t = 0, 1, ..., T-1` in order, each
//! reading the values as they are when it is made. After a truncation the last targets
//! bootstrap from `V(S_T)`. `n = 1` is TD(0).

use crate::run::algo::{Budget, Episode, prediction};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of n_step_td.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NStepTdParams {
    /// Constant step size alpha in (0, 1].
    pub alpha: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// The initial value of every non-terminal state.
    #[serde(default)]
    pub initial_value: f64,
    /// Steps n >= 1 of the target.
    pub n: usize,
}

impl NStepTdParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        prediction::common_problems(self.alpha, self.gamma, self.initial_value, out);
        if self.n == 0 {
            out.push(("n".into(), "must be at least 1, found 0".into()));
        }
    }
}

/// One repetition of n-step TD.
pub fn run<E: Environment, P: Policy>(
    p: &NStepTdParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, n) = (p.alpha, p.gamma, p.n);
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
            for t in 0..len {
                let end = (t + n).min(len);
                let (mut g, mut disc) = (0.0, 1.0);
                for &r in &ep.rewards[t..end] {
                    g += disc * r;
                    disc *= gamma;
                }
                // V(S_T) is 0 at a terminal state, the bootstrap after a truncation.
                g += disc * v[ep.states[end]];
                let s = ep.states[t];
                v[s] += alpha * (g - v[s]);
            }
        },
    )
}
