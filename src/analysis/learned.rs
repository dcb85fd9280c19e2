//! The learned greedy policy of a learning configuration: each repetition's final
//! Q-table (a built-in learner's, or the table an external agent returns at `close`) made
//! greedy, uniform over the actions of exactly maximal value as the learners break ties,
//! and evaluated exactly on the environment's model from its start distribution
//! ([`crate::run::algo::greedy_eval::learned`]): the expected return and episode length,
//! and their ratio, the average reward per timestep the policy would earn if it stopped
//! exploring (the course's metric, comparable with the DP optimum).
//!
//! A policy that does not reach a terminal state with probability 1 has no such value;
//! it counts against `terminating`, and the means and intervals are over the repetitions
//! whose policy terminates (read them with `terminating`: a mean over the survivors
//! flatters a learner that often fails). An
//! external agent that answers `close` with `none` is not evaluated. The environment's
//! model is built once per configuration (once per repetition for problem families).
//! Environments of more than [`MAX_STATES`] states are not evaluated: the exact solve is
//! cubic in the states a policy reaches, and it runs once per repetition.
//! Repetition 1's table is kept for the report's learned-policy figure when the
//! experiment asks for one.

use crate::run::algo::greedy_eval;
use crate::run::env::{EnvSpec, Layout, Model};
use serde::{Deserialize, Serialize};

pub use greedy_eval::MAX_LEARNED_STATES as MAX_STATES;

/// The greedy policies learned by a configuration's repetitions, evaluated exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnedPolicy {
    /// Repetitions whose final Q-table was evaluated.
    pub evaluated: u32,
    /// Of those, the repetitions whose greedy policy reaches a terminal state with
    /// probability 1 from the start.
    pub terminating: u32,
    /// Mean over the terminating repetitions of the exact average reward per timestep of
    /// the greedy policy (`null` when none terminates).
    pub reward_per_step_mean: Option<f64>,
    pub reward_per_step_ci95: Option<[f64; 2]>,
    /// Mean expected return per episode (over the terminating repetitions).
    pub return_mean: Option<f64>,
    pub return_ci95: Option<[f64; 2]>,
    /// Mean expected episode length (over the terminating repetitions).
    pub length_mean: Option<f64>,
    /// The fraction of evaluated repetitions whose greedy policy earns at least the DP
    /// optimum's average reward per timestep (`null` without a DP reference).
    pub optimal_fraction: Option<f64>,
    /// The DP optimum minus `reward_per_step_mean` (positive: below the optimum).
    pub gap_to_optimum: Option<f64>,
    /// Per repetition (in order): the exact average reward per timestep, expected return
    /// and expected length, `null` where the policy does not terminate or was not
    /// evaluated.
    pub per_repetition: LearnedPerRepetition,
    /// Repetition 1's final table, for the learned-policy figure (when one is asked for).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<LearnedTable>,
}

/// Per-repetition values of the learned greedy policies.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnedPerRepetition {
    pub reward_per_step: Vec<Option<f64>>,
    #[serde(rename = "return")]
    pub return_: Vec<Option<f64>>,
    pub length: Vec<Option<f64>>,
}

/// One repetition's final Q-table with its greedy actions and the grid to draw it on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnedTable {
    /// The repetition (0-based) the table comes from.
    pub repetition: u32,
    pub n_actions: usize,
    /// `q[s * n_actions + a]`.
    pub q: Vec<f64>,
    /// The greedy action(s) of every state.
    pub greedy: Vec<Vec<usize>>,
    /// The grid to draw it on (gridworlds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<Layout>,
    /// The drawing as panels (Taxi, Blackjack).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panels: Option<crate::run::env::panels::Panels>,
}

/// Evaluates each repetition's final table as it arrives, in repetition order.
#[derive(Clone)]
pub struct LearnedAcc {
    /// `None` when the environment is too large to evaluate.
    env: Option<EnvSpec>,
    /// The model and starts, when every repetition has the same environment.
    shared: Option<(Model, Vec<(usize, f64)>)>,
    keep_table: bool,
    table: Option<LearnedTable>,
    per: LearnedPerRepetition,
}

impl LearnedAcc {
    /// An evaluator for configurations on `env`; `keep_table` keeps repetition 1's table.
    pub fn new(env: &EnvSpec, keep_table: bool) -> Self {
        LearnedAcc {
            env: (env.n_states() <= MAX_STATES).then(|| env.clone()),
            shared: None,
            keep_table,
            table: None,
            per: LearnedPerRepetition::default(),
        }
    }

    /// Evaluate repetition `rep`'s final table (an empty table is not evaluated).
    pub fn push(&mut self, rep: u32, q: &[f64]) {
        let Some(env) = &self.env else { return };
        if q.is_empty() {
            return;
        }
        let owned;
        let (model, starts) = match env.for_repetition(rep) {
            std::borrow::Cow::Borrowed(env) => {
                &*self.shared.get_or_insert_with(|| env.model_and_starts())
            }
            std::borrow::Cow::Owned(env) => {
                owned = env.model_and_starts();
                &owned
            }
        };
        let value = greedy_eval::learned(model, q, starts);
        if self.keep_table
            && self.table.is_none()
            && let Some(greedy) = greedy_eval::greedy_sets(model, q)
        {
            self.table = Some(LearnedTable {
                repetition: rep,
                n_actions: model.n_actions(),
                q: q.to_vec(),
                greedy,
                layout: env.for_repetition(rep).layout(),
                panels: env.for_repetition(rep).panels(),
            });
        }
        let p = &mut self.per;
        p.return_.push(value.map(|v| v.0));
        p.length.push(value.map(|v| v.1));
        p.reward_per_step
            .push(value.and_then(|(r, l)| (l > 0.0).then_some(r / l)));
    }

    /// The summary; `interval` gives the 95% interval of a mean by the suite's method.
    pub fn finish(
        self,
        interval: impl Fn(&[f64], &str) -> Option<[f64; 2]>,
    ) -> Option<LearnedPolicy> {
        let p = self.per;
        let evaluated = p.return_.len() as u32;
        if evaluated == 0 {
            return None;
        }
        let terminating = p.return_.iter().filter(|v| v.is_some()).count() as u32;
        let some = |v: &[Option<f64>]| {
            let x: Vec<f64> = v.iter().flatten().copied().collect();
            (!x.is_empty()).then_some(x)
        };
        let (rps, ret, len) = (some(&p.reward_per_step), some(&p.return_), some(&p.length));
        Some(LearnedPolicy {
            evaluated,
            terminating,
            reward_per_step_mean: rps.as_deref().map(super::stats::mean),
            reward_per_step_ci95: rps
                .as_deref()
                .and_then(|x| interval(x, "greedy_reward_per_step")),
            return_mean: ret.as_deref().map(super::stats::mean),
            return_ci95: ret.as_deref().and_then(|x| interval(x, "greedy_return")),
            length_mean: len.as_deref().map(super::stats::mean),
            optimal_fraction: None,
            gap_to_optimum: None,
            per_repetition: p,
            table: self.table,
        })
    }
}

impl LearnedPolicy {
    /// Compare with the DP optimum's average reward per timestep (`optimal_fraction`,
    /// `gap_to_optimum`).
    pub fn set_optimum(&mut self, optimum: f64) {
        self.gap_to_optimum = self.reward_per_step_mean.map(|m| optimum - m);
        let tol = 1e-9 * (1.0 + optimum.abs());
        let hits = self
            .per_repetition
            .reward_per_step
            .iter()
            .filter(|v| v.is_some_and(|v| v >= optimum - tol))
            .count();
        self.optimal_fraction = Some(hits as f64 / self.evaluated as f64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(width: usize, height: usize) -> EnvSpec {
        let mut rows: Vec<String> = vec![".".repeat(width); height];
        rows[0].replace_range(0..1, "S");
        rows[height - 1].replace_range(width - 1..width, "G");
        serde_json::from_value(serde_json::json!({"kind": "grid_map", "rows": rows})).unwrap()
    }

    #[test]
    fn tables_are_evaluated_in_order_and_large_environments_are_not() {
        let small = grid(4, 3);
        let n = small.n_states();
        let mut acc = LearnedAcc::new(&small, true);
        // all-zero: the uniform random policy reaches the goal; an empty table (an agent
        // answering `none`) is not evaluated
        acc.push(0, &vec![0.0; n * 4]);
        acc.push(1, &[]);
        let l = acc.finish(|_, _| None).unwrap();
        assert_eq!((l.evaluated, l.terminating), (1, 1));
        assert!(l.length_mean.unwrap() > 5.0, "{:?}", l.length_mean);
        assert_eq!(l.table.as_ref().unwrap().repetition, 0);
        assert!(l.table.unwrap().layout.is_some());

        let large = grid(40, 30);
        assert!(large.n_states() > MAX_STATES);
        let mut acc = LearnedAcc::new(&large, true);
        acc.push(0, &vec![0.0; large.n_states() * 4]);
        assert_eq!(acc.finish(|_, _| None), None);
    }
}
