//! Behaviour policies and their registry.
//!
//! A policy picks an action from the Q-values of the current state. Policies are
//! concrete types behind a trait so the learners are monomorphised over them: no dynamic
//! dispatch inside the step loop. Greedy choices break ties uniformly at random
//! (ASSIGNMENT.md §2).
//!
//! Adding a policy: one file with its parameter struct and a [`Policy`] impl, and one
//! variant in [`PolicySpec`].

pub mod epsilon_greedy;
pub mod greedy;
pub mod softmax;
pub mod ucb;

use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A behaviour policy over the Q-values of one state.
pub trait Policy: Send {
    /// Choose an action in state `s`, whose Q-values are `q` (one per action).
    fn select(&mut self, s: usize, q: &[f64], rng: &mut RunRng) -> usize;

    /// Write `pi(a | s)` for every action into `out` (used by Expected SARSA).
    fn probabilities(&self, s: usize, q: &[f64], out: &mut [f64]);
}

/// The registry of policies: `kind` selects one, the rest are its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PolicySpec {
    /// With probability `epsilon` a uniformly random action, otherwise the greedy one.
    EpsilonGreedy(epsilon_greedy::EpsilonGreedyParams),
    /// Boltzmann exploration with temperature `tau`, computed stably.
    Softmax(softmax::SoftmaxParams),
    /// Always the greedy action (ties broken uniformly at random).
    Greedy(greedy::GreedyParams),
    /// Upper Confidence Bound: `argmax_a Q(s,a) + c * sqrt(ln N(s) / N(s,a))`.
    Ucb(ucb::UcbParams),
}

/// A computation generic over the concrete policy type (monomorphised).
pub trait PolicyVisitor {
    type Output;
    fn visit<P: Policy>(self, policy: P) -> Self::Output;
}

impl PolicySpec {
    /// Semantic problems of the parameters: `(path relative to the spec, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        Vec::new()
    }

    /// Build the policy for an environment of the given size and run `v` with it.
    pub fn visit<V: PolicyVisitor>(&self, n_states: usize, n_actions: usize, v: V) -> V::Output {
        let _ = (n_states, n_actions, v);
        todo!("policy visit")
    }
}
