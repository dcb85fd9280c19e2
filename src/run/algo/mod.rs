//! The algorithms and their registry.
//!
//! Each algorithm lives in one file, readable on one screen, with its parameter struct
//! and a function whose update rule matches its equation in ASSIGNMENT.md §2. Learners
//! are generic over the environment and the policy, so the step loop is monomorphised.
//!
//! Adding an algorithm: one file, and one variant in [`AlgorithmSpec`] (plus its arm in
//! [`AlgorithmSpec::run`] and [`AlgorithmSpec::problems`]).

pub mod double_q;
pub mod expected_sarsa;
pub mod monte_carlo;
pub mod n_step;
pub mod q_learning;
pub mod sarsa;
pub mod value_iteration;

use crate::run::env::EnvSpec;
use crate::run::outcome::Outcome;
use crate::run::policy::PolicySpec;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How long a learning repetition runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Budget {
    /// Total environment steps across episodes (ASSIGNMENT.md's `n_timesteps`).
    pub timesteps: Option<u64>,
    /// Number of episodes, for episode-indexed experiments (Sutton & Barto's figures).
    pub episodes: Option<u64>,
    /// Episodes are truncated (the environment reset) after this many steps.
    pub max_episode_length: Option<u64>,
}

impl Budget {
    /// Whether the budget is spent after `timesteps` steps and `episodes` episodes.
    #[inline(always)]
    pub fn spent(&self, timesteps: u64, episodes: u64) -> bool {
        self.timesteps.is_some_and(|b| timesteps >= b)
            || self.episodes.is_some_and(|b| episodes >= b)
    }
}

/// The registry of algorithms: `kind` selects one, the rest are its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AlgorithmSpec {
    /// Q-value iteration (dynamic programming on the exact model).
    QValueIteration(value_iteration::ValueIterationParams),
    /// Q-learning (off-policy TD).
    QLearning(q_learning::QLearningParams),
    /// SARSA (on-policy TD).
    Sarsa(sarsa::SarsaParams),
    /// Expected SARSA: the target averages the next Q-values under the behaviour policy.
    ExpectedSarsa(expected_sarsa::ExpectedSarsaParams),
    /// Double Q-learning: two tables, each updated towards the other's value of its argmax.
    DoubleQLearning(double_q::DoubleQLearningParams),
    /// n-step Q-learning with episode-wise updates.
    NStepQLearning(n_step::NStepParams),
    /// Monte Carlo control (n-step with the bootstrap removed).
    MonteCarlo(monte_carlo::MonteCarloParams),
}

impl AlgorithmSpec {
    /// Whether this algorithm learns from interaction with a behaviour policy (all but DP).
    pub fn needs_policy(&self) -> bool {
        !matches!(self, AlgorithmSpec::QValueIteration(_))
    }

    /// Semantic problems of the parameters: `(path relative to the spec, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        Vec::new()
    }

    /// Run one repetition. `policy` is `Some` exactly when [`Self::needs_policy`].
    /// All specs must be free of problems.
    pub fn run(
        &self,
        env: &EnvSpec,
        policy: Option<&PolicySpec>,
        budget: &Budget,
        rng: &mut RunRng,
    ) -> Outcome {
        let _ = (env, policy, budget, rng);
        todo!("dispatch")
    }
}

/// Defaults shared by the learners' parameter structs (the assignment's values).
pub mod defaults {
    pub fn learning_rate() -> f64 {
        0.25
    }
    pub fn gamma() -> f64 {
        1.0
    }
}
