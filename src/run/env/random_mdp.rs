//! Random (Garnet) MDPs: `n_states` states with `n_actions` actions each, where every
//! `(s, a)` leads to `branching` distinct next states with random probabilities and has a
//! random mean reward. Generated from the environment's own `seed`, so the same suite
//! describes the same MDP on every machine; `per_repetition: true` draws each
//! repetition's MDP from [`crate::run::env::instance_seed`]`(seed, repetition)`, a family
//! of problems the repetitions average over.
//!
//! Generation, with `RunRng::seed_from_u64(seed)`, for each non-terminal `s` then each
//! `a` in order: the next states are a partial Fisher-Yates shuffle (`below`) of one
//! permutation of all states kept across `(s, a)`; their probabilities are the gaps
//! between `branching - 1` sorted `uniform()` cut points of `[0, 1]`; the mean reward is
//! `normal()`. Rewards are `N(mean, reward_sd^2)`. The last `terminal_states` states are
//! terminal (0: a continuing task, which needs `max_episode_length` or a timestep budget).
//! Episodes start in state 0.

use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::{RewardDist, Tables};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The most `(state, action, next)` entries of a random MDP.
pub const MAX_ENTRIES: usize = 4_000_000;

/// Parameters of random_mdp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomMdpParams {
    /// Number of states.
    pub n_states: usize,
    /// Actions of every state.
    pub n_actions: usize,
    /// Distinct next states of each `(s, a)`, in 1 ..= n_states.
    pub branching: usize,
    /// Standard deviation of the rewards around their `(s, a)` mean (0: deterministic).
    #[serde(default)]
    pub reward_sd: f64,
    /// The last this many states are terminal (must leave state 0 non-terminal).
    #[serde(default)]
    pub terminal_states: usize,
    /// Seed of the generated MDP (independent of the suite seed).
    #[serde(default)]
    pub seed: u64,
    /// Each repetition draws its own MDP from a seed derived from `seed` and the
    /// repetition index.
    #[serde(default)]
    pub per_repetition: bool,
}

impl RandomMdpParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if self.n_states == 0 || self.n_states > crate::run::env::MAX_STATES {
            out.push((
                "n_states".into(),
                format!(
                    "must be in 1 ..= {}, found {}",
                    crate::run::env::MAX_STATES,
                    self.n_states
                ),
            ));
        }
        if self.n_actions == 0 || self.n_actions > 1000 {
            out.push((
                "n_actions".into(),
                format!("must be in 1 ..= 1000, found {}", self.n_actions),
            ));
        }
        if self.branching == 0 || self.branching > self.n_states.max(1) {
            out.push((
                "branching".into(),
                format!(
                    "must be in 1 ..= n_states ({}), found {}",
                    self.n_states, self.branching
                ),
            ));
        }
        let entries = self
            .n_states
            .saturating_mul(self.n_actions)
            .saturating_mul(self.branching);
        if out.is_empty() && entries > MAX_ENTRIES {
            out.push((
                "n_states".into(),
                format!(
                    "{} x {} x {} transitions exceed {MAX_ENTRIES}",
                    self.n_states, self.n_actions, self.branching
                ),
            ));
        }
        if !(self.reward_sd.is_finite() && self.reward_sd >= 0.0) {
            out.push((
                "reward_sd".into(),
                format!("must be a finite number >= 0, found {}", self.reward_sd),
            ));
        }
        if self.n_states > 0 && self.terminal_states >= self.n_states {
            out.push((
                "terminal_states".into(),
                format!(
                    "must be less than n_states ({}) so that state 0 is not terminal, found {}",
                    self.n_states, self.terminal_states
                ),
            ));
        }
        out
    }
}

/// The built random MDP.
#[derive(Clone, Debug)]
pub struct RandomMdp {
    tables: Tables,
}

impl RandomMdp {
    /// Generate from parameters free of problems.
    pub fn new(p: &RandomMdpParams) -> Self {
        let (n, na, b) = (p.n_states, p.n_actions, p.branching);
        let first_terminal = n - p.terminal_states;
        let terminal: Vec<bool> = (0..n).map(|s| s >= first_terminal).collect();
        let actions: Vec<usize> = (0..n).map(|s| if terminal[s] { 1 } else { na }).collect();
        let mut t = Tables::new(actions, terminal);
        let width = t.n_actions;
        let mut rng = RunRng::seed_from_u64(p.seed);
        let mut perm: Vec<usize> = (0..n).collect();
        let mut cuts = vec![0.0; b.saturating_sub(1)];
        for s in 0..n {
            if s >= first_terminal {
                for _ in 0..width {
                    t.push([]);
                }
                continue;
            }
            for _ in 0..na {
                for i in 0..b {
                    let j = i + rng.below(n - i);
                    perm.swap(i, j);
                }
                for c in cuts.iter_mut() {
                    *c = rng.uniform();
                }
                cuts.sort_by(f64::total_cmp);
                let mean = rng.normal();
                let mut prev = 0.0;
                let outs: Vec<(usize, f64, RewardDist)> = (0..b)
                    .map(|i| {
                        let hi = if i + 1 < b { cuts[i] } else { 1.0 };
                        let prob = hi - prev;
                        prev = hi;
                        (perm[i], prob, RewardDist::Normal(mean, p.reward_sd))
                    })
                    .collect();
                t.push(outs);
            }
            for _ in na..width {
                t.push([]);
            }
        }
        t.set_start(vec![(0, 1.0)]);
        RandomMdp { tables: t }
    }
}

impl TableEnv for RandomMdp {
    const ACTIONS: Option<usize> = None;
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
}
