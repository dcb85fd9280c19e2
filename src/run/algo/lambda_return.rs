//! The offline lambda-return algorithm, Sutton & Barto (2018) §12.1, eq. 12.2 to 12.4,
//! tabular. At the end of each episode, the lambda-returns computed with the values of
//! the episode's start (recursively, backward):
//!
//! `G^lambda_t = R_{t+1} + gamma ( (1 - lambda) V(S_{t+1}) + lambda G^lambda_{t+1} )`,
//! `G^lambda_{T-1} = R_T + gamma V(S_T)` (`V(terminal) = 0`: the Monte Carlo return;
//! after a truncation the bootstrap),
//!
//! then the updates of eq. 12.4 in order `t = 0, 1, ..., T-1`, each reading the value
//! as the previous ones left it: `V(S_t) <- V(S_t) + alpha ( G^lambda_t - V(S_t) )`.
//!
//! `lambda = 1` is constant-alpha every-visit Monte Carlo (`mc_prediction`) on episodes
//! that terminate; `lambda = 0` is TD(0) with offline updates.

use crate::run::algo::{Budget, Episode, prediction};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of offline_lambda_return.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LambdaReturnParams {
    /// Constant step size alpha in (0, 1].
    pub alpha: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// The initial value of every non-terminal state.
    #[serde(default)]
    pub initial_value: f64,
    /// lambda in [0, 1].
    pub lambda: f64,
}

impl LambdaReturnParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        prediction::common_problems(self.alpha, self.gamma, self.initial_value, out);
        prediction::lambda_problems(self.lambda, out);
    }
}

/// One repetition of the offline lambda-return algorithm.
pub fn run<E: Environment, P: Policy>(
    p: &LambdaReturnParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, lambda) = (p.alpha, p.gamma, p.lambda);
    let mut returns: Vec<f64> = Vec::new();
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
                let next = ep.states[t + 1];
                g = if t + 1 == len {
                    ep.rewards[t] + gamma * v[next]
                } else {
                    ep.rewards[t] + gamma * ((1.0 - lambda) * v[next] + lambda * g)
                };
                returns[t] = g;
            }
            for (&s, &g) in ep.states[..len].iter().zip(&returns[..len]) {
                v[s] += alpha * (g - v[s]);
            }
        },
    )
}
