//! Sarsa(lambda), Sutton & Barto (2018) §12.7 (the boxed algorithm, tabular):
//!
//! `delta = R + gamma Q(S', A') - Q(S, A)` (`R` alone when `S'` is terminal),
//! `z(S, A) <- z(S, A) + 1` (accumulating), `1` (replacing), or
//! `(1 - alpha) z(S, A) + 1` (dutch, eq. 12.11 with one-hot features),
//! `Q <- Q + alpha delta z`, then `z <- gamma lambda z`,
//!
//! `A'` drawn from the behaviour policy at `S'` before the update and taken next, traces
//! 0 at the start of every episode. `lambda = 0` is SARSA (§6.4) on the same random
//! numbers. At a truncation the update bootstraps with the drawn `A'`, as SARSA's does.
//! The traces are one vector with the list of the entries they touched this episode: no
//! allocation per step.

use crate::run::algo::td_lambda::Traces;
use crate::run::algo::{Budget, row_of};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The kind of eligibility trace of a control learner.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControlTrace {
    /// `z(S, A) += 1`.
    #[default]
    Accumulating,
    /// `z(S, A) = 1`.
    Replacing,
    /// `z(S, A) = (1 - alpha) z(S, A) + 1`.
    Dutch,
}

/// Parameters of sarsa_lambda.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SarsaLambdaParams {
    /// Constant step size alpha in (0, 1].
    #[serde(default = "crate::run::algo::defaults::learning_rate")]
    pub learning_rate: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// Trace decay lambda in [0, 1].
    pub lambda: f64,
    /// `accumulating` (default), `replacing` or `dutch`.
    #[serde(default)]
    pub trace: ControlTrace,
}

impl SarsaLambdaParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        problems(self.learning_rate, self.gamma, self.lambda, out);
    }
}

/// Problems of a constant control step size and lambda.
pub(crate) fn problems(alpha: f64, gamma: f64, lambda: f64, out: &mut Vec<(String, String)>) {
    if !(alpha > 0.0 && alpha <= 1.0) {
        out.push((
            "learning_rate".into(),
            format!("must be in (0, 1], found {alpha}"),
        ));
    }
    super::discount(gamma, out);
    super::prediction::lambda_problems(lambda, out);
}

/// Decay every trace by `decay` (a decay of 0 clears them: exactly the same values).
#[inline(always)]
pub(crate) fn decay(tr: &mut Traces, decay: f64) {
    if decay == 0.0 {
        tr.clear();
    } else {
        for &i in &tr.touched {
            tr.z[i] *= decay;
        }
    }
}

/// One repetition of Sarsa(lambda).
pub fn run<E: Environment, P: Policy>(
    p: &SarsaLambdaParams,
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
        let mut a2 = 0;
        if !st.terminal {
            a2 = policy.select(st.next, row_of(&q, env, st.next, na), rng);
            target += gamma * q[st.next * na + a2];
        }
        let delta = target - q[i];
        tr.touch(i);
        tr.z[i] = match p.trace {
            ControlTrace::Accumulating => tr.z[i] + 1.0,
            ControlTrace::Replacing => 1.0,
            ControlTrace::Dutch => (1.0 - alpha) * tr.z[i] + 1.0,
        };
        let step = alpha * delta;
        for &j in &tr.touched {
            q[j] += step * tr.z[j];
        }
        decay(&mut tr, gamma * p.lambda);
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
