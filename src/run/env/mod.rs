//! The environment interface, its exact tabular model, and the registry of environments.
//!
//! An environment is plain data built from its suite parameters. It does not hold the
//! agent's state: [`Environment::step`] takes the state and returns the next one, so one
//! environment is shared read-only by every repetition and thread, and the step loop
//! allocates nothing.
//!
//! Adding an environment: write one file with its parameter struct (serde + schemars) and
//! an [`Environment`] impl, and add one variant to [`EnvSpec`]. The JSON schema, `rlsuite
//! list` and the validation follow from the types.

pub mod grid_map;
pub mod windy;

use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The most states a tabular environment may have (tables are dense: states x actions).
pub const MAX_STATES: usize = 1_000_000;

/// The problem of a grid too large for dense tables, if it is.
pub fn too_many_states(width: usize, height: usize) -> Option<String> {
    match width.checked_mul(height) {
        Some(n) if n <= MAX_STATES => None,
        n => Some(format!(
            "a {width} x {height} grid has {} states; tabular environments have at most {MAX_STATES}",
            n.map_or_else(|| "too many".to_string(), |n| n.to_string())
        )),
    }
}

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

/// One possible outcome of `(s, a)` in the model: `p(next | s, a)` and `r(s, a, next)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub next: usize,
    pub prob: f64,
    pub reward: f64,
}

/// The exact, sparse model of a tabular environment.
///
/// Terminal states are absorbing: every action returns to the state with reward 0, so
/// dynamic programming needs no special case.
#[derive(Clone, Debug)]
pub struct Model {
    n_states: usize,
    n_actions: usize,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `transitions`.
    offsets: Vec<usize>,
    transitions: Vec<Transition>,
    terminal: Vec<bool>,
}

impl Model {
    /// Build a model from a function listing the outcomes of each `(s, a)`.
    ///
    /// Outcomes with the same next state and reward are merged; probabilities of each
    /// `(s, a)` must sum to one (checked in debug builds).
    #[allow(clippy::needless_range_loop)]
    pub fn from_fn(
        n_states: usize,
        n_actions: usize,
        terminal: Vec<bool>,
        mut outcomes: impl FnMut(usize, usize, &mut Vec<Transition>),
    ) -> Self {
        let mut offsets = Vec::with_capacity(n_states * n_actions + 1);
        let mut transitions = Vec::new();
        let mut buf = Vec::new();
        offsets.push(0);
        for s in 0..n_states {
            for a in 0..n_actions {
                buf.clear();
                if terminal[s] {
                    buf.push(Transition {
                        next: s,
                        prob: 1.0,
                        reward: 0.0,
                    });
                } else {
                    outcomes(s, a, &mut buf);
                }
                let start = transitions.len();
                for t in buf.drain(..) {
                    if t.prob == 0.0 {
                        continue;
                    }
                    if let Some(m) = transitions[start..].iter_mut().find(|m: &&mut Transition| {
                        m.next == t.next && m.reward.to_bits() == t.reward.to_bits()
                    }) {
                        m.prob += t.prob;
                    } else {
                        transitions.push(t);
                    }
                }
                debug_assert!(
                    (transitions[start..].iter().map(|t| t.prob).sum::<f64>() - 1.0).abs() < 1e-9,
                    "probabilities of ({s}, {a}) do not sum to 1"
                );
                offsets.push(transitions.len());
            }
        }
        Model {
            n_states,
            n_actions,
            offsets,
            transitions,
            terminal,
        }
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The outcomes of taking `a` in `s`.
    #[inline]
    pub fn outcomes(&self, s: usize, a: usize) -> &[Transition] {
        let i = s * self.n_actions + a;
        &self.transitions[self.offsets[i]..self.offsets[i + 1]]
    }

    pub fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }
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
    /// Wind strength per column (empty when there is no wind).
    pub wind: Vec<i32>,
    /// `(dx, dy)` of each action, for drawing greedy arrows.
    pub actions: Vec<(i32, i32)>,
}

/// A tabular environment.
pub trait Environment: Send + Sync {
    fn n_states(&self) -> usize;
    fn n_actions(&self) -> usize;
    /// The state an episode starts in.
    fn reset(&self, rng: &mut RunRng) -> usize;
    /// Take action `a` in state `s`.
    fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step;
    fn is_terminal(&self, s: usize) -> bool;
    /// The exact model, agreeing with [`Environment::step`].
    fn model(&self) -> Model;
    /// The grid drawing.
    fn layout(&self) -> Layout;
}

/// The registry of environments: `kind` selects one, the rest are its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EnvSpec {
    /// The course's Stochastic Windy Gridworld and Sutton & Barto's variants.
    WindyGridworld(windy::WindyParams),
    /// A gridworld drawn as rows of characters (cliff walking, lakes, mazes).
    GridMap(grid_map::GridMapParams),
}

/// A computation generic over the concrete environment type (monomorphised).
pub trait EnvVisitor {
    type Output;
    fn visit<E: Environment>(self, env: &E) -> Self::Output;
}

impl EnvSpec {
    /// Semantic problems of the parameters: `(path relative to the spec, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        match self {
            EnvSpec::WindyGridworld(p) => p.problems(),
            EnvSpec::GridMap(p) => p.problems(),
        }
    }

    /// Build the environment and run `v` on it. The spec must be free of problems.
    pub fn visit<V: EnvVisitor>(&self, v: V) -> V::Output {
        match self {
            EnvSpec::WindyGridworld(p) => v.visit(&windy::WindyGridworld::new(p)),
            EnvSpec::GridMap(p) => v.visit(&grid_map::GridMap::new(p)),
        }
    }

    /// The grid drawing of this environment.
    pub fn layout(&self) -> Layout {
        struct L;
        impl EnvVisitor for L {
            type Output = Layout;
            fn visit<E: Environment>(self, env: &E) -> Layout {
                env.layout()
            }
        }
        self.visit(L)
    }
}
