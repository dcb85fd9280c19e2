//! The [`Environment`] trait every environment implements, and what its methods return:
//! one [`Step`], the grid drawing ([`Layout`]) and the names of states and actions
//! ([`Names`]).

use super::Model;
use super::panels;
use crate::run::rng::RunRng;
use serde::{Deserialize, Serialize};

/// The result of one environment step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The next state.
    pub next: usize,
    /// The reward of the transition.
    pub reward: f64,
    /// Whether `next` is terminal (the episode ends).
    pub terminal: bool,
}

/// What a report needs to draw the grid of a gridworld.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    pub width: usize,
    pub height: usize,
    /// `(x, y)` of each state (x from the left, y from the bottom), indexed by state.
    pub cells: Vec<(usize, usize)>,
    pub start: (usize, usize),
    /// Goal cells with their rewards.
    pub goals: Vec<((usize, usize), f64)>,
    pub walls: Vec<(usize, usize)>,
    pub cliffs: Vec<(usize, usize)>,
    /// The `cliffs` cells end the episode (FrozenLake's holes): figures call them holes.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub holes: bool,
    /// Wind strength per column (empty when there is no wind).
    pub wind: Vec<i32>,
    /// `(dx, dy)` of each action, for drawing greedy arrows.
    pub actions: Vec<(i32, i32)>,
}

/// A tabular environment.
///
/// States may have different numbers of actions: state `s` has actions
/// `0 .. actions(s)`, and tables are dense with `n_actions()` (the largest count) columns,
/// the columns a state lacks staying unused. Environments whose states all have every
/// action keep the default [`Environment::actions`], a constant after monomorphisation.
pub trait Environment: Send + Sync {
    fn n_states(&self) -> usize;
    /// The most actions of any state.
    fn n_actions(&self) -> usize;
    /// The number of actions available in `s` (at least 1, at most `n_actions()`).
    #[inline(always)]
    fn actions(&self, _s: usize) -> usize {
        self.n_actions()
    }
    /// The state an episode starts in.
    fn reset(&self, rng: &mut RunRng) -> usize;
    /// The start distribution, `(state, probability)`. The default is the one state
    /// `reset` returns, right for every environment whose `reset` ignores its generator.
    fn starts(&self) -> Vec<(usize, f64)> {
        vec![(self.reset(&mut RunRng::from_seed([0; 16])), 1.0)]
    }
    /// Take action `a` in state `s` (in the environment in force at the end of a
    /// repetition, the one [`Environment::model`] describes, for an environment that
    /// changes).
    fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step;
    /// Take action `a` in state `s` after `t` real steps of the repetition (`t` is 0 on the
    /// first step). Learners step through this; an environment that changes at a step
    /// (`grid_map`'s `changes`, Sutton & Barto Figures 8.4 and 8.5) overrides it, every
    /// other environment is [`Environment::step`].
    #[inline(always)]
    fn step_at(&self, s: usize, a: usize, _t: u64, rng: &mut RunRng) -> Step {
        self.step(s, a, rng)
    }
    fn is_terminal(&self, s: usize) -> bool;
    /// The exact model, agreeing with [`Environment::step`].
    fn model(&self) -> Model;
    /// The grid drawing, for gridworlds only.
    fn layout(&self) -> Option<Layout>;
    /// The drawing as panels, for environments whose cells hold several states (Taxi,
    /// Blackjack: [`panels`]); `None` for the rest.
    fn panels(&self) -> Option<panels::Panels> {
        None
    }
    /// The names of the states and of the actions of each state, for environments that
    /// declare them (reports and indicators refer to them); empty otherwise.
    fn names(&self) -> Names {
        Names::default()
    }
}

/// Names of states and actions, for environments that declare them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Names {
    /// One per state.
    pub states: Vec<String>,
    /// One list per state, one name per action.
    pub actions: Vec<Vec<String>>,
}
