//! Dyna-Q+, Sutton & Barto (2018) §8.3: Dyna-Q ([`super::dyna_q`]) whose planning
//! updates use the modelled reward plus an exploration bonus,
//!
//! `R + kappa * sqrt(tau)`, with `tau` the real time steps since the pair was last tried,
//!
//! so that long-untried transitions are revisited (the blocking and shortcut mazes,
//! Figures 8.4 and 8.5). As in the book's footnote to §8.3, actions never tried from a
//! visited state are allowed in planning, modelled as leading back to the same state with
//! reward 0: on a state's first visit, each of its actions not yet modelled is added to
//! the observed pairs (in action order) as tried at time 0, so its `tau` is the time since
//! the repetition began. The bonus enters planning only; real updates are Q-learning's.
//! Random numbers: as Dyna-Q's (one `below(pairs observed)` per planning update).

use crate::run::algo::Budget;
use crate::run::algo::dyna_q::{DynaQParams, default_tolerance, run_dyna};
use crate::run::algo::step_size::LearningRate;
use crate::run::env::Environment;
use crate::run::outcome::{LearningOutcome, Recorder};
use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of dyna_q_plus.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynaQPlusParams {
    /// Step size alpha: a number in (0, 1], `sample_average` (planning updates counted),
    /// or a schedule `{ initial, power }`.
    #[serde(default)]
    pub learning_rate: LearningRate,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// Planning updates from the learned model after every real step (the book's `n`).
    #[serde(default)]
    pub planning_steps: u32,
    /// Weight kappa of the bonus `kappa * sqrt(tau)` (at least 0; 0 is Dyna-Q with
    /// untried actions modelled).
    pub kappa: f64,
    /// The greedy path counts as optimal when at most this factor times the shortest
    /// path's length (at least 1), for the updates-until-optimal metric.
    #[serde(default = "default_tolerance")]
    pub optimal_tolerance: f64,
}

impl DynaQPlusParams {
    fn dyna(&self) -> DynaQParams {
        DynaQParams {
            learning_rate: self.learning_rate.clone(),
            gamma: self.gamma,
            planning_steps: self.planning_steps,
            optimal_tolerance: self.optimal_tolerance,
        }
    }

    /// Semantic problems: `(path relative to the spec, message)`.
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        self.dyna().problems(out);
        if !(self.kappa.is_finite() && self.kappa >= 0.0) {
            out.push((
                "kappa".into(),
                format!(
                    "must be a finite number of at least 0, found {}",
                    self.kappa
                ),
            ));
        }
    }
}

/// One repetition of Dyna-Q+.
pub fn run<E: Environment, P: Policy>(
    p: &DynaQPlusParams,
    env: &E,
    policy: P,
    budget: &Budget,
    rec: Recorder,
    rng: &mut RunRng,
) -> LearningOutcome {
    run_dyna(&p.dyna(), Some(p.kappa), env, policy, budget, rec, rng)
}
