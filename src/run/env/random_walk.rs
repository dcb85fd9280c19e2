//! The random walk of Sutton & Barto (2018), Example 6.2 (5 states, rewards 0 and +1)
//! and Example 7.1 (19 states, rewards -1 and +1): a Markov reward process for
//! prediction.
//!
//! States `0 ..= states + 1`: `0` is the left terminal state, `1 ..= states` the walk's
//! states (the book's `A ..= E` for five), `states + 1` the right terminal state. An
//! episode starts in `start` (the centre by default). There is one action, the walk's
//! own: with probability 1/2 each the walk moves one state left or right; entering the
//! left end earns `left_reward`, the right end `right_reward`, every other step 0.
//!
//! With `gamma = 1` the true value of state `i` is
//! `left_reward + (right_reward - left_reward) * i / (states + 1)` (the probability of
//! leaving by the right end is `i / (states + 1)`, a gambler's ruin): `1/6 ..= 5/6` for
//! Example 6.2, `-0.9 ..= 0.9` by tenths for Example 7.1.
//!
//! Random numbers per step: one `below(2)` (`0` left, `1` right).

use crate::run::env::{Environment, Layout, Model, Names, Step, Transition};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The most states of a random walk.
pub const MAX_WALK_STATES: usize = 100_000;

/// Parameters of the random walk; the defaults are Example 6.2's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RandomWalkParams {
    /// Non-terminal states (5 in Example 6.2, 19 in Example 7.1).
    pub states: usize,
    /// Reward on entering the left end (0 in Example 6.2, -1 in Example 7.1).
    pub left_reward: f64,
    /// Reward on entering the right end (+1 in both examples).
    pub right_reward: f64,
    /// The start state, `1 ..= states` counted from the left (default: the centre,
    /// `(states + 1) / 2` rounded down).
    pub start: Option<usize>,
}

impl Default for RandomWalkParams {
    fn default() -> Self {
        RandomWalkParams {
            states: 5,
            left_reward: 0.0,
            right_reward: 1.0,
            start: None,
        }
    }
}

impl RandomWalkParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if !(1..=MAX_WALK_STATES).contains(&self.states) {
            out.push((
                "states".into(),
                format!("must be in 1 ..= {MAX_WALK_STATES}, found {}", self.states),
            ));
        }
        for (k, v) in [
            ("left_reward", self.left_reward),
            ("right_reward", self.right_reward),
        ] {
            if !v.is_finite() {
                out.push((k.into(), format!("must be finite, found {v}")));
            }
        }
        if let Some(s) = self.start
            && !(1..=self.states).contains(&s)
        {
            out.push((
                "start".into(),
                format!(
                    "must be a state of the walk, 1 ..= {}, found {s}",
                    self.states
                ),
            ));
        }
        out
    }
}

/// A random walk built from parameters free of problems.
#[derive(Clone, Debug)]
pub struct RandomWalk {
    n: usize,
    left: f64,
    right: f64,
    start: usize,
}

impl RandomWalk {
    pub fn new(p: &RandomWalkParams) -> Self {
        let n = p.states.max(1);
        RandomWalk {
            n,
            left: p.left_reward,
            right: p.right_reward,
            start: p.start.unwrap_or(n.div_ceil(2)).clamp(1, n),
        }
    }

    /// The outcome of moving from `s` to `next` (`s +- 1`).
    #[inline(always)]
    fn arrive(&self, next: usize) -> Step {
        let (reward, terminal) = if next == 0 {
            (self.left, true)
        } else if next == self.n + 1 {
            (self.right, true)
        } else {
            (0.0, false)
        };
        Step {
            next,
            reward,
            terminal,
        }
    }
}

impl Environment for RandomWalk {
    fn n_states(&self) -> usize {
        self.n + 2
    }
    fn n_actions(&self) -> usize {
        1
    }
    fn reset(&self, _rng: &mut RunRng) -> usize {
        self.start
    }
    #[inline(always)]
    fn step(&self, s: usize, _a: usize, rng: &mut RunRng) -> Step {
        let next = if rng.below(2) == 0 { s - 1 } else { s + 1 };
        self.arrive(next)
    }
    fn is_terminal(&self, s: usize) -> bool {
        s == 0 || s == self.n + 1
    }
    fn model(&self) -> Model {
        let mut terminal = vec![false; self.n + 2];
        terminal[0] = true;
        terminal[self.n + 1] = true;
        Model::from_fn(self.n + 2, 1, terminal, |s, _a, out| {
            for next in [s - 1, s + 1] {
                let st = self.arrive(next);
                out.push(Transition {
                    next,
                    prob: 0.5,
                    reward: st.reward,
                });
            }
        })
    }
    fn layout(&self) -> Option<Layout> {
        None
    }
    fn names(&self) -> Names {
        let mut states = vec!["left_end".to_string()];
        for i in 1..=self.n {
            states.push(if self.n <= 26 {
                ((b'A' + (i - 1) as u8) as char).to_string()
            } else {
                format!("s{i}")
            });
        }
        states.push("right_end".into());
        let mut actions = vec![Vec::new()];
        actions.extend((0..self.n).map(|_| vec!["walk".to_string()]));
        actions.push(Vec::new());
        Names { states, actions }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_agrees_with_the_steps() {
        let w = RandomWalk::new(&RandomWalkParams::default());
        let m = w.model();
        assert_eq!(m.outcomes(1, 0)[0].next, 0);
        assert_eq!(m.outcomes(5, 0)[1].reward, 1.0);
        let mut rng = RunRng::seed_from_u64(1);
        let (mut left, mut right) = (0, 0);
        for _ in 0..4000 {
            match w.step(3, 0, &mut rng).next {
                2 => left += 1,
                4 => right += 1,
                n => panic!("{n}"),
            }
        }
        // 2000 expected each, sd ~32
        assert!((left as i64 - 2000).abs() < 160, "{left} {right}");
        assert_eq!(w.reset(&mut rng), 3);
        assert!(w.is_terminal(0) && w.is_terminal(6) && !w.is_terminal(1));
    }

    #[test]
    fn problems_name_the_field() {
        let p = RandomWalkParams {
            states: 0,
            ..Default::default()
        };
        assert_eq!(p.problems()[0].0, "states");
        let p = RandomWalkParams {
            start: Some(6),
            ..Default::default()
        };
        assert_eq!(p.problems()[0].0, "start");
    }
}
