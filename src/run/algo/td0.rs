//! TD(0) prediction, Sutton & Barto (2018) §6.1, eq. 6.2:
//!
//! `V(S_t) <- V(S_t) + alpha * ( R_{t+1} + gamma * V(S_{t+1}) - V(S_t) )`,
//! after every step, `V(terminal) = 0`.
//!
//! With `batch: true`, batch updating (§6.3, Figure 6.2): after each episode, the
//! increments of every step of every episode seen so far are summed and applied at once,
//! repeatedly, until the largest change of a sweep is below `batch_tolerance`; the
//! values converge to the certainty-equivalence estimate for a small enough `alpha`.

use crate::run::algo::{Budget, Episode, prediction};
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of td0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Td0Params {
    /// Constant step size alpha in (0, 1].
    pub alpha: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// The initial value of every non-terminal state (0.5 in Example 6.2).
    #[serde(default)]
    pub initial_value: f64,
    /// Batch updating (Figure 6.2): train on every episode seen so far until the values
    /// stop changing.
    #[serde(default)]
    pub batch: bool,
    /// Batch updating stops when a sweep changes no value by more than this.
    #[serde(default = "batch::default_tolerance")]
    pub batch_tolerance: f64,
}

impl Td0Params {
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        prediction::common_problems(self.alpha, self.gamma, self.initial_value, out);
        batch::problems(self.batch_tolerance, out);
    }
}

/// One repetition of TD(0).
pub fn run<E: Environment, P: Policy>(
    p: &Td0Params,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    let (alpha, gamma) = (p.alpha, p.gamma);
    if p.batch {
        let mut store = batch::Store::new(env.n_states());
        return prediction::run(
            env,
            policy,
            budget,
            rec,
            rng,
            gamma,
            p.initial_value,
            |ep, v| {
                store.add(ep);
                store.train(v, alpha, p.batch_tolerance, |s, r, next, v| {
                    r + gamma * v[next] - v[s]
                });
            },
        );
    }
    prediction::run(
        env,
        policy,
        budget,
        rec,
        rng,
        gamma,
        p.initial_value,
        |ep: &Episode, v| {
            for t in 0..ep.rewards.len() {
                let (s, next) = (ep.states[t], ep.states[t + 1]);
                v[s] += alpha * (ep.rewards[t] + gamma * v[next] - v[s]);
            }
        },
    )
}

/// Batch updating (§6.3), shared by TD(0) and Monte Carlo.
pub(crate) mod batch {
    use crate::run::algo::Episode;

    pub fn default_tolerance() -> f64 {
        1e-6
    }

    pub fn problems(tolerance: f64, out: &mut Vec<(String, String)>) {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            out.push((
                "batch_tolerance".into(),
                format!("must be a finite number > 0, found {tolerance}"),
            ));
        }
    }

    /// Every step seen so far: `(s_t, target data, s_{t+1})`; for Monte Carlo the
    /// "reward" is the return `G_t`.
    pub struct Store {
        pub steps: Vec<(usize, f64, usize)>,
        delta: Vec<f64>,
    }

    /// The most sweeps of one batch training (a bound, not a tolerance).
    const MAX_SWEEPS: usize = 100_000;

    impl Store {
        pub fn new(n_states: usize) -> Self {
            Store {
                steps: Vec::new(),
                delta: vec![0.0; n_states],
            }
        }

        /// Add an episode's steps with their rewards.
        pub fn add(&mut self, ep: &Episode) {
            for t in 0..ep.rewards.len() {
                self.steps
                    .push((ep.states[t], ep.rewards[t], ep.states[t + 1]));
            }
        }

        /// Sweep: sum `error(s, data, next, v)` of every stored step, apply
        /// `alpha` times the sums, until no value changes by `tolerance` or more.
        pub fn train(
            &mut self,
            v: &mut [f64],
            alpha: f64,
            tolerance: f64,
            error: impl Fn(usize, f64, usize, &[f64]) -> f64,
        ) {
            for _ in 0..MAX_SWEEPS {
                self.delta.iter_mut().for_each(|d| *d = 0.0);
                for &(s, r, next) in &self.steps {
                    self.delta[s] += error(s, r, next, v);
                }
                let mut largest = 0.0f64;
                for (x, d) in v.iter_mut().zip(&self.delta) {
                    let c = alpha * d;
                    *x += c;
                    largest = largest.max(c.abs());
                }
                if largest < tolerance {
                    break;
                }
            }
        }
    }
}
