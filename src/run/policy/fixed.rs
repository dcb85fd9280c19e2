//! A fixed policy given state by state: for each state an action (deterministic) or a
//! list of probabilities, one per action the state has (`pi(a | s)`, Sutton & Barto 2018,
//! §3.5). The values are ignored, so prediction learners can evaluate it.
//!
//! Random numbers: none in a state with one action of probability 1; otherwise one
//! `uniform()`, the action being the first whose cumulative probability exceeds it.

use crate::run::policy::Policy;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One state's choice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Choice {
    /// Always this action.
    Action(usize),
    /// `pi(a | s)` for every action of the state, in action order (summing to 1).
    Probabilities(Vec<f64>),
}

/// Parameters of the fixed policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FixedParams {
    /// One entry per state of the environment (terminal states included, their entry
    /// unused): an action index or the probabilities of the state's actions.
    pub states: Vec<Choice>,
}

impl FixedParams {
    /// Problems that do not need the environment: `(path, message)`.
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        for (s, c) in self.states.iter().enumerate() {
            if let Choice::Probabilities(p) = c {
                let sum: f64 = p.iter().sum();
                if p.is_empty()
                    || p.iter().any(|x| !(0.0..=1.0).contains(x))
                    || (sum - 1.0).abs() > 1e-9
                {
                    out.push((
                        format!("states[{s}]"),
                        format!(
                            "expected probabilities in [0, 1] summing to 1, found {p:?} (sum {sum})"
                        ),
                    ));
                }
            }
        }
    }

    /// Problems on an environment with `n_states` states, state `s` having `actions(s)`
    /// actions.
    pub fn fit_problems(
        &self,
        n_states: usize,
        actions: impl Fn(usize) -> usize,
    ) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if self.states.len() != n_states {
            out.push((
                "states".into(),
                format!(
                    "expected one entry per state of the environment ({n_states}), found {}",
                    self.states.len()
                ),
            ));
            return out;
        }
        for (s, c) in self.states.iter().enumerate() {
            let k = actions(s);
            match c {
                Choice::Action(a) if *a >= k => out.push((
                    format!("states[{s}]"),
                    format!("state {s} has actions 0 ..= {}, found {a}", k - 1),
                )),
                Choice::Probabilities(p) if p.len() != k => out.push((
                    format!("states[{s}]"),
                    format!(
                        "expected {k} probabilities (one per action of state {s}), found {}",
                        p.len()
                    ),
                )),
                _ => {}
            }
        }
        out
    }
}

/// The built policy: cumulative probabilities per state, `n_actions` wide.
#[derive(Clone, Debug)]
pub struct Fixed {
    na: usize,
    cumulative: Vec<f64>,
    /// The action of a deterministic state, or `usize::MAX`.
    single: Vec<usize>,
}

impl Fixed {
    pub fn new(p: &FixedParams, n_actions: usize) -> Self {
        let na = n_actions.max(1);
        let mut cumulative = vec![0.0; p.states.len() * na];
        let mut single = vec![usize::MAX; p.states.len()];
        for (s, c) in p.states.iter().enumerate() {
            let row = &mut cumulative[s * na..(s + 1) * na];
            match c {
                Choice::Action(a) => {
                    single[s] = *a;
                    row.iter_mut().skip(*a).for_each(|x| *x = 1.0);
                }
                Choice::Probabilities(ps) => {
                    let mut acc = 0.0;
                    for (x, &q) in row.iter_mut().zip(ps) {
                        acc += q;
                        *x = acc;
                    }
                    if let Some(a) = ps.iter().position(|&q| q == 1.0) {
                        single[s] = a;
                    }
                }
            }
        }
        Fixed {
            na,
            cumulative,
            single,
        }
    }
}

impl Policy for Fixed {
    #[inline(always)]
    fn select(&mut self, s: usize, q: &[f64], rng: &mut RunRng) -> usize {
        let one = self.single.get(s).copied().unwrap_or(usize::MAX);
        if one != usize::MAX || q.len() <= 1 {
            return if one == usize::MAX { 0 } else { one };
        }
        let u = rng.uniform();
        let row = &self.cumulative[s * self.na..s * self.na + q.len()];
        row.iter().position(|&c| u < c).unwrap_or(q.len() - 1)
    }

    fn probabilities(&self, s: usize, q: &[f64], out: &mut [f64]) {
        let row = &self.cumulative[s * self.na..s * self.na + q.len()];
        let mut prev = 0.0;
        for (o, &c) in out.iter_mut().zip(row) {
            *o = c - prev;
            prev = c;
        }
    }
}
