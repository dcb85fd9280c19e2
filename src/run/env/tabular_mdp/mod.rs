//! A Markov decision process declared state by state in the suite.
//!
//! States are numbered in the order written; each non-terminal state lists its own
//! actions (numbered in order; an action with `copies: N` stands for N identical
//! actions), each action its outcomes: a next state, a probability and a reward, which
//! is a number, `{ normal: { mean, sd } }` or `{ discrete: [{ value, probability }, ...] }`.
//! Terminal states have no actions (one absorbing action in the tables). An episode
//! starts in `start`: a state's name or a distribution `{ name: probability, ... }`.
//!
//! The exact model lists each outcome with its expected reward (a discrete reward is
//! split into one outcome per value). Random numbers per step: one `uniform()` to pick
//! the outcome when an action has more than one, then one `normal()` for a normal reward
//! with `sd > 0` or one `uniform()` for a discrete reward. One `uniform()` at a reset
//! from a start distribution of more than one state.
//!
//! Or the model is read from a file next to the suite, `from: model.json` (Gymnasium's
//! `P` table as `rlsuite export-model --format gymnasium-json` writes it) or
//! `from: model.csv` (one line per outcome); the file's format and checks are in
//! [`crate::run::env::model_file`] and `docs/src/gymnasium.md`.

mod problems;

use crate::run::env::Names;
use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::{RewardDist, Tables};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

/// Probabilities must sum to one within this.
pub const TOLERANCE: f64 = 1e-9;
/// The most `(state, action)` entries of a declared MDP's dense tables, and the most transitions.
pub const MAX_ENTRIES: usize = 4_000_000;

/// Parameters of tabular_mdp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TabularMdpParams {
    /// The states, in order (the first is state 0); or `from`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub states: Vec<StateDecl>,
    /// Where episodes start: a state's name, or a distribution `{ name: probability }`
    /// (with `states`; a model file gives its own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Start>,
    /// A model file instead of `states`, relative to the suite's folder and inside it:
    /// Gymnasium's `P` table as JSON (`.json`, as `rlsuite export-model --format
    /// gymnasium-json` writes it, with its `start`) or one line per outcome (`.csv`:
    /// `state,action,probability,next_state,reward,terminal`). Its content, not its path,
    /// identifies the environment: it is in the seeds and the cache key, so renaming the
    /// file changes no number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// The model read from `from` (attached when the suite is loaded).
    #[serde(skip)]
    #[schemars(skip)]
    pub file: Option<Arc<crate::run::env::model_file::ModelFile>>,
}

/// One declared state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StateDecl {
    /// Unique name.
    pub name: String,
    /// Whether the episode ends on entering this state (a terminal state has no actions).
    #[serde(default)]
    pub terminal: bool,
    /// The actions of a non-terminal state, in order (at least one).
    #[serde(default)]
    pub actions: Vec<ActionDecl>,
}

/// One declared action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActionDecl {
    /// Name, unique in its state (with `copies: N > 1` the copies are `name1 .. nameN`).
    pub name: String,
    /// This many identical actions (Sutton & Barto's "many actions" from B in Example 6.7).
    #[serde(default = "one_usize")]
    pub copies: usize,
    /// The possible outcomes; probabilities sum to 1.
    pub outcomes: Vec<OutcomeDecl>,
}

/// One outcome of an action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutcomeDecl {
    /// The next state's name.
    pub next: String,
    /// Its probability (default 1).
    #[serde(default = "one_f64")]
    pub probability: f64,
    /// The reward (default 0).
    #[serde(default)]
    pub reward: Reward,
}

/// A reward: a number, a normal distribution or a discrete distribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Reward {
    /// Always this value.
    Fixed(f64),
    /// `{ normal: { mean, sd } }`.
    Normal(NormalReward),
    /// `{ discrete: [{ value, probability }, ...] }`.
    Discrete(DiscreteReward),
}

impl Default for Reward {
    fn default() -> Self {
        Reward::Fixed(0.0)
    }
}

/// A normally distributed reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NormalReward {
    pub normal: MeanSd,
}

/// Mean and standard deviation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MeanSd {
    pub mean: f64,
    /// Standard deviation >= 0.
    pub sd: f64,
}

/// A reward with finitely many values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DiscreteReward {
    pub discrete: Vec<RewardValue>,
}

/// One value of a discrete reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RewardValue {
    pub value: f64,
    pub probability: f64,
}

/// Where episodes start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Start {
    /// Always this state.
    State(String),
    /// A distribution over states (name -> probability).
    Distribution(BTreeMap<String, f64>),
}

fn one_usize() -> usize {
    1
}
fn one_f64() -> f64 {
    1.0
}

/// The built environment.
#[derive(Clone, Debug)]
pub struct TabularMdp {
    tables: Tables,
    names: Names,
}

impl TabularMdp {
    /// Tables read from a model file (its start distribution set as written, with
    /// [`Tables::set_starts`]).
    pub(crate) fn from_tables(tables: Tables) -> Self {
        TabularMdp {
            tables,
            names: Names::default(),
        }
    }

    /// Build from parameters free of problems (a model file's environment is the one
    /// read, [`EnvSpec::visit`](crate::run::env::EnvSpec::visit)).
    pub fn new(p: &TabularMdpParams) -> Self {
        if p.states.is_empty() {
            // Not reached for a checked suite: one terminal state, so nothing panics.
            let mut t = Tables::new(vec![1], vec![true]);
            t.push([]);
            t.set_start(vec![(0, 1.0)]);
            return TabularMdp::from_tables(t);
        }
        let index: HashMap<&str, usize> = p
            .states
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.as_str(), i))
            .collect();
        let at = |name: &str| index.get(name).copied().unwrap_or(0);
        let mut names = Names::default();
        let mut counts = Vec::with_capacity(p.states.len());
        for s in &p.states {
            names.states.push(s.name.clone());
            let mut an = Vec::new();
            for a in &s.actions {
                if a.copies == 1 {
                    an.push(a.name.clone());
                } else {
                    an.extend((1..=a.copies).map(|k| format!("{}{k}", a.name)));
                }
            }
            counts.push(an.len().max(1));
            names.actions.push(an);
        }
        let terminal: Vec<bool> = p.states.iter().map(|s| s.terminal).collect();
        let mut t = Tables::new(counts.clone(), terminal);
        let na = t.n_actions;
        for (si, s) in p.states.iter().enumerate() {
            let mut col = 0;
            for a in &s.actions {
                for _ in 0..a.copies {
                    let outs: Vec<(usize, f64, RewardDist)> = a
                        .outcomes
                        .iter()
                        .map(|o| {
                            let r = match &o.reward {
                                Reward::Fixed(v) => RewardDist::Fixed(*v),
                                Reward::Normal(n) => RewardDist::Normal(n.normal.mean, n.normal.sd),
                                Reward::Discrete(d) => {
                                    t.discrete(d.discrete.iter().map(|v| (v.value, v.probability)))
                                }
                            };
                            (at(&o.next), o.probability, r)
                        })
                        .collect();
                    t.push(outs);
                    col += 1;
                }
            }
            for _ in col..na {
                t.push([]);
            }
            let _ = si;
        }
        let start = match &p.start {
            None => Vec::new(),
            Some(Start::State(n)) => vec![(at(n), 1.0)],
            Some(Start::Distribution(d)) => {
                let mut cum = 0.0;
                d.iter()
                    .filter(|(_, p)| **p > 0.0)
                    .map(|(n, &p)| {
                        cum += p;
                        (at(n), cum)
                    })
                    .collect()
            }
        };
        t.set_start(if start.is_empty() {
            vec![(0, 1.0)]
        } else {
            start
        });
        TabularMdp { tables: t, names }
    }
}

impl TableEnv for TabularMdp {
    const ACTIONS: Option<usize> = None;
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
    fn declared_names(&self) -> Names {
        self.names.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;
    use crate::run::rng::RunRng;

    fn parse(y: &str) -> TabularMdpParams {
        serde_yaml::from_str(y).unwrap()
    }

    const BIAS: &str = "
states:
  - name: A
    actions:
      - { name: right, outcomes: [{ next: T }] }
      - { name: left, outcomes: [{ next: B }] }
  - name: B
    actions:
      - { name: left, copies: 10, outcomes: [{ next: T, reward: { normal: { mean: -0.1, sd: 1 } } }] }
  - { name: T, terminal: true }
start: A
";

    #[test]
    fn maximization_bias_mdp_builds_with_per_state_actions() {
        let p = parse(BIAS);
        assert!(p.problems().is_empty(), "{:?}", p.problems());
        let env = TabularMdp::new(&p);
        assert_eq!((env.n_states(), env.n_actions()), (3, 10));
        assert_eq!((env.actions(0), env.actions(1), env.actions(2)), (2, 10, 1));
        assert_eq!(env.names().actions[1][9], "left10");
        let m = env.model();
        assert_eq!(m.outcomes(0, 2), &[]);
        assert_eq!(m.outcomes(1, 7)[0].reward, -0.1);
        let mut rng = RunRng::seed_from_u64(1);
        assert_eq!(env.reset(&mut rng), 0);
        let st = env.step(0, 1, &mut rng);
        assert_eq!((st.next, st.reward, st.terminal), (1, 0.0, false));
        assert!(env.step(1, 3, &mut rng).terminal);
    }

    #[test]
    fn malformed_mdps_have_located_problems() {
        let p = parse(
            "
states:
  - name: A
    actions:
      - { name: go, outcomes: [{ next: C, probability: 0.5 }, { next: A, probability: 0.4 }] }
      - { name: go, outcomes: [{ next: A, reward: { normal: { mean: 0, sd: -1 } } }] }
  - { name: B }
  - { name: A, terminal: true, actions: [{ name: x, outcomes: [{ next: A }] }] }
start: { A: 0.5, Z: 0.6 }
",
        );
        let probs = p.problems();
        let has =
            |path: &str, needle: &str| probs.iter().any(|(p, m)| p == path && m.contains(needle));
        assert!(
            has("states[0].actions[0].outcomes[0].next", "no state `C`"),
            "{probs:?}"
        );
        assert!(
            has("states[0].actions[0].outcomes", "sum to 0.9"),
            "{probs:?}"
        );
        assert!(has(
            "states[0].actions[1].name",
            "duplicate action name `go`"
        ));
        assert!(has(
            "states[0].actions[1].outcomes[0].reward.normal.sd",
            ">= 0"
        ));
        assert!(has("states[1].actions", "needs at least one action"));
        assert!(has("states[2].name", "duplicate state name `A`"));
        assert!(has("states[2].actions", "must not have actions"));
        assert!(has("start.Z", "no state `Z`"));
        assert!(has("start", "sum to 1.1"));
    }

    #[test]
    fn discrete_rewards_split_in_the_model_and_sample_their_values() {
        let p = parse(
            "
states:
  - name: S
    actions:
      - { name: a, outcomes: [{ next: T, reward: { discrete: [{ value: 1, probability: 0.25 }, { value: -1, probability: 0.75 }] } }] }
  - { name: T, terminal: true }
start: S
",
        );
        assert!(p.problems().is_empty());
        let env = TabularMdp::new(&p);
        let m = env.model();
        let o = m.outcomes(0, 0);
        assert_eq!(o.len(), 2);
        assert_eq!(
            (o[0].prob, o[0].reward, o[1].prob, o[1].reward),
            (0.25, 1.0, 0.75, -1.0)
        );
        let mut rng = RunRng::seed_from_u64(2);
        let n = 40_000;
        let ones = (0..n)
            .filter(|_| env.step(0, 0, &mut rng).reward == 1.0)
            .count();
        // Binomial(40000, 0.25): sd ~ 87
        assert!((ones as i64 - 10_000).abs() < 450, "{ones}");
    }
}
