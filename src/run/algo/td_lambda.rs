//! TD(lambda) with eligibility traces (the backward view), Sutton & Barto (2018) §12.2,
//! eq. 12.5 to 12.7, tabular (one-hot features):
//!
//! `delta_t = R_{t+1} + gamma V(S_{t+1}) - V(S_t)`,
//! `z(s) <- gamma lambda z(s)` for every `s`, then `z(S_t) <- z(S_t) + 1` (accumulating)
//! or `z(S_t) <- 1` (replacing, §12.3),
//! `V(s) <- V(s) + alpha delta_t z(s)` for every `s`,
//!
//! after every step; the traces are 0 at the start of each episode. `lambda = 0` is
//! TD(0). The traces live in one vector with the list of the states they touched this
//! episode, so a step costs the touched states, and nothing is allocated.

use crate::run::algo::{Budget, Episode, prediction};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The kind of eligibility trace.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TraceKind {
    /// `z(S_t) += 1` (eq. 12.5).
    #[default]
    Accumulating,
    /// `z(S_t) = 1` (§12.3).
    Replacing,
}

/// Parameters of td_lambda.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TdLambdaParams {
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
    /// `accumulating` (default) or `replacing`.
    #[serde(default)]
    pub trace: TraceKind,
}

impl TdLambdaParams {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        prediction::common_problems(self.alpha, self.gamma, self.initial_value, out);
        prediction::lambda_problems(self.lambda, out);
    }
}

/// Eligibility traces over a table: the values and the entries touched since the last
/// clear, so decaying and clearing cost the touched entries only.
pub(crate) struct Traces {
    pub z: Vec<f64>,
    on: Vec<bool>,
    pub touched: Vec<usize>,
}

impl Traces {
    pub fn new(len: usize) -> Self {
        Traces {
            z: vec![0.0; len],
            on: vec![false; len],
            touched: Vec::with_capacity(len.min(1 << 16)),
        }
    }

    /// Mark entry `i` as touched (before setting its trace).
    #[inline(always)]
    pub fn touch(&mut self, i: usize) {
        if !self.on[i] {
            self.on[i] = true;
            self.touched.push(i);
        }
    }

    /// Every trace back to 0.
    #[inline]
    pub fn clear(&mut self) {
        for &i in &self.touched {
            self.z[i] = 0.0;
            self.on[i] = false;
        }
        self.touched.clear();
    }
}

/// One repetition of TD(lambda).
pub fn run<E: Environment, P: Policy>(
    p: &TdLambdaParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma, decay) = (p.alpha, p.gamma, p.gamma * p.lambda);
    let replacing = p.trace == TraceKind::Replacing;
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
            for t in 0..ep.rewards.len() {
                let (s, next) = (ep.states[t], ep.states[t + 1]);
                let delta = ep.rewards[t] + gamma * v[next] - v[s];
                for &i in &tr.touched {
                    tr.z[i] *= decay;
                }
                tr.touch(s);
                if replacing {
                    tr.z[s] = 1.0;
                } else {
                    tr.z[s] += 1.0;
                }
                let step = alpha * delta;
                for &i in &tr.touched {
                    v[i] += step * tr.z[i];
                }
            }
        },
    )
}
