//! True online TD(lambda), Sutton & Barto (2018) §12.5, eq. 12.11 and the boxed
//! algorithm, tabular (one-hot features `x = e_{S_t}`, so `w^T x = V(S_t)`):
//!
//! `delta = R_{t+1} + gamma V(S_{t+1}) - V(S_t)` (both values read before the update),
//! `z <- gamma lambda z + (1 - alpha gamma lambda z(S_t)) e_{S_t}` (dutch trace),
//! `V <- V + alpha (delta + V(S_t) - V_old) z - alpha (V(S_t) - V_old) e_{S_t}`,
//! `V_old <- V(S_{t+1})` (read before the update),
//!
//! with `z = 0` and `V_old = 0` at the start of each episode. Its values equal those of
//! the online lambda-return algorithm (§12.4) at the end of every step.

use crate::run::algo::td_lambda::Traces;
use crate::run::algo::{Budget, Episode, prediction};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of true_online_td_lambda.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrueOnlineTdLambdaParams {
    /// Constant step size alpha in (0, 1].
    pub alpha: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// The initial value of every non-terminal state.
    #[serde(default)]
    pub initial_value: f64,
    /// Trace decay lambda in [0, 1].
    pub lambda: f64,
}

impl TrueOnlineTdLambdaParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        prediction::common_problems(self.alpha, self.gamma, self.initial_value, out);
        prediction::lambda_problems(self.lambda, out);
    }
}

/// One repetition of true online TD(lambda).
pub fn run<E: Environment, P: Policy>(
    p: &TrueOnlineTdLambdaParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, decay) = (p.alpha, p.gamma, p.gamma * p.lambda);
    let mut tr = Traces::new(env.n_states());
    prediction::run(
        env,
        policy,
        budget,
        rec,
        rng,
        gamma,
        p.initial_value,
        |ep: &Episode, v| {
            tr.clear();
            let mut v_old = 0.0;
            for t in 0..ep.rewards.len() {
                let (s, next) = (ep.states[t], ep.states[t + 1]);
                let (vs, vn) = (v[s], v[next]);
                let delta = ep.rewards[t] + gamma * vn - vs;
                let zs = tr.z[s];
                for &i in &tr.touched {
                    tr.z[i] *= decay;
                }
                tr.touch(s);
                tr.z[s] += 1.0 - alpha * decay * zs;
                let a = alpha * (delta + vs - v_old);
                for &i in &tr.touched {
                    v[i] += a * tr.z[i];
                }
                v[s] -= alpha * (vs - v_old);
                v_old = vn;
            }
        },
    )
}
