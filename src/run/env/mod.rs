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

pub mod bandit;
pub mod blackjack;
pub mod cliff_walking;
pub mod frozen_lake;
pub mod grid_map;
pub mod model_file;
pub mod panels;
pub mod random_mdp;
pub mod random_walk;
pub(crate) mod start_dist;
pub mod table_env;
pub mod tables;
pub mod tabular_mdp;
pub mod taxi;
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
    /// Actions available in each state (`0 .. actions[s]`), or empty when every state has
    /// all `n_actions`.
    actions: Vec<usize>,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `transitions`
    /// (an empty range for an action a state does not have).
    offsets: Vec<usize>,
    transitions: Vec<Transition>,
    terminal: Vec<bool>,
}

impl Model {
    /// Build a model from a function listing the outcomes of each `(s, a)`.
    ///
    /// Outcomes with the same next state and reward are merged; probabilities of each
    /// `(s, a)` must sum to one (checked in debug builds).
    pub fn from_fn(
        n_states: usize,
        n_actions: usize,
        terminal: Vec<bool>,
        outcomes: impl FnMut(usize, usize, &mut Vec<Transition>),
    ) -> Self {
        Self::with_actions(n_states, n_actions, Vec::new(), terminal, outcomes)
    }

    /// As [`Model::from_fn`] for states with their own numbers of actions: state `s` has
    /// actions `0 .. actions[s]` (each at least 1, at most `n_actions`), or all
    /// `n_actions` when `actions` is empty. A terminal state's actions return to it.
    #[allow(clippy::needless_range_loop)]
    pub fn with_actions(
        n_states: usize,
        n_actions: usize,
        actions: Vec<usize>,
        terminal: Vec<bool>,
        mut outcomes: impl FnMut(usize, usize, &mut Vec<Transition>),
    ) -> Self {
        let mut offsets = Vec::with_capacity(n_states * n_actions + 1);
        let mut transitions = Vec::new();
        let mut buf = Vec::new();
        offsets.push(0);
        for s in 0..n_states {
            let available = actions.get(s).copied().unwrap_or(n_actions);
            for a in 0..n_actions {
                buf.clear();
                if a >= available {
                    offsets.push(transitions.len());
                    continue;
                }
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
            actions,
            offsets,
            transitions,
            terminal,
        }
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The most actions of any state (the width of the dense tables).
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The number of actions available in `s`: actions `0 .. actions(s)`.
    #[inline]
    pub fn actions(&self, s: usize) -> usize {
        self.actions.get(s).copied().unwrap_or(self.n_actions)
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

/// The registry of environments: `kind` selects one, the rest are its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EnvSpec {
    /// The course's Stochastic Windy Gridworld and Sutton & Barto's variants.
    WindyGridworld(windy::WindyParams),
    /// A gridworld drawn as rows of characters (cliff walking, lakes, mazes).
    GridMap(grid_map::GridMapParams),
    /// A Markov decision process declared state by state (each with its own actions).
    TabularMdp(tabular_mdp::TabularMdpParams),
    /// A random (Garnet) MDP generated from its own seed.
    RandomMdp(random_mdp::RandomMdpParams),
    /// A k-armed bandit: one state, episodes of one step (Sutton & Barto, chapter 2).
    Bandit(bandit::BanditParams),
    /// Gymnasium's FrozenLake-v1 / FrozenLake8x8-v1 (gymnasium 1.4.0), its numbering and exact model.
    FrozenLake(frozen_lake::FrozenLakeParams),
    /// Gymnasium's CliffWalking-v1 / CliffWalkingSlippery-v1 (gymnasium 1.4.0), its numbering and exact model.
    CliffWalking(cliff_walking::CliffWalkingParams),
    /// Gymnasium's Taxi-v4 (gymnasium 1.4.0): 500 states encoded as Gymnasium does, 6 actions.
    Taxi(taxi::TaxiParams),
    /// Gymnasium's Blackjack-v1 (gymnasium 1.4.0) with an exact model (infinite deck); states are the flattened observation.
    Blackjack(blackjack::BlackjackParams),
    /// A random walk with rewards at both ends (Sutton & Barto, Examples 6.2 and 7.1).
    RandomWalk(random_walk::RandomWalkParams),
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
            EnvSpec::TabularMdp(p) => p.problems(),
            EnvSpec::RandomMdp(p) => p.problems(),
            EnvSpec::Bandit(p) => p.problems(),
            EnvSpec::FrozenLake(p) => p.problems(),
            EnvSpec::CliffWalking(p) => p.problems(),
            EnvSpec::Taxi(p) => p.problems(),
            EnvSpec::Blackjack(p) => p.problems(),
            EnvSpec::RandomWalk(p) => p.problems(),
        }
    }

    /// The environment of repetition `rep`: a problem family (`per_repetition: true`)
    /// draws each repetition's problem from its own seed, derived from the family's seed
    /// and `rep`; every other environment is the same for all repetitions.
    pub fn for_repetition(&self, rep: u32) -> std::borrow::Cow<'_, EnvSpec> {
        use std::borrow::Cow;
        match self {
            EnvSpec::RandomMdp(p) if p.per_repetition => {
                let mut p = p.clone();
                p.seed = instance_seed(p.seed, rep);
                p.per_repetition = false;
                Cow::Owned(EnvSpec::RandomMdp(p))
            }
            EnvSpec::Bandit(p) if p.per_repetition => {
                let mut p = p.clone();
                p.seed = instance_seed(p.seed, rep);
                p.per_repetition = false;
                Cow::Owned(EnvSpec::Bandit(p))
            }
            _ => Cow::Borrowed(self),
        }
    }

    /// The episode cap used when a suite gives no `max_episode_length`: the time limit
    /// Gymnasium registers for the environments that match one of its own, else none.
    pub fn default_max_episode_length(&self) -> Option<u64> {
        match self {
            EnvSpec::FrozenLake(p) => Some(p.default_max_episode_length()),
            EnvSpec::Taxi(_) => Some(200),
            EnvSpec::Blackjack(_) => Some(blackjack::MAX_STEPS),
            _ => None,
        }
    }

    /// The real steps of a repetition after which the environment changes (`grid_map`'s
    /// `changes`), in increasing order; empty for an environment that does not change.
    pub fn change_steps(&self) -> Vec<u64> {
        match self {
            EnvSpec::GridMap(p) => p.change_steps(),
            _ => Vec::new(),
        }
    }

    /// The SHA-256 of the model file this environment was read from, if it was.
    pub fn model_digest(&self) -> Option<&str> {
        match self {
            EnvSpec::TabularMdp(p) => p.file.as_ref().map(|f| f.digest.as_str()),
            _ => None,
        }
    }

    /// The number of states.
    pub fn n_states(&self) -> usize {
        struct N;
        impl EnvVisitor for N {
            type Output = usize;
            fn visit<E: Environment>(self, env: &E) -> usize {
                env.n_states()
            }
        }
        self.visit(N)
    }

    /// The exact model and the start distribution (for evaluating a policy).
    pub fn model_and_starts(&self) -> (Model, Vec<(usize, f64)>) {
        struct M;
        impl EnvVisitor for M {
            type Output = (Model, Vec<(usize, f64)>);
            fn visit<E: Environment>(self, env: &E) -> Self::Output {
                (env.model(), env.starts())
            }
        }
        self.visit(M)
    }

    /// Build the environment and run `v` on it. The spec must be free of problems.
    pub fn visit<V: EnvVisitor>(&self, v: V) -> V::Output {
        match self {
            EnvSpec::WindyGridworld(p) => v.visit(&windy::WindyGridworld::new(p)),
            EnvSpec::GridMap(p) => v.visit(&grid_map::GridMap::new(p)),
            EnvSpec::TabularMdp(p) => match &p.file {
                Some(f) => v.visit(&f.env),
                None => v.visit(&tabular_mdp::TabularMdp::new(p)),
            },
            EnvSpec::RandomMdp(p) => v.visit(&random_mdp::RandomMdp::new(p)),
            EnvSpec::Bandit(p) => v.visit(&bandit::Bandit::new(p)),
            EnvSpec::FrozenLake(p) => v.visit(&frozen_lake::FrozenLake::new(p)),
            EnvSpec::CliffWalking(p) => v.visit(&cliff_walking::CliffWalking::new(p)),
            EnvSpec::Taxi(p) => v.visit(&taxi::Taxi::new(p)),
            EnvSpec::Blackjack(p) => v.visit(&blackjack::Blackjack::new(p)),
            EnvSpec::RandomWalk(p) => v.visit(&random_walk::RandomWalk::new(p)),
        }
    }

    /// The grid drawing of this environment (`None` for environments that are not grids).
    pub fn layout(&self) -> Option<Layout> {
        struct L;
        impl EnvVisitor for L {
            type Output = Option<Layout>;
            fn visit<E: Environment>(self, env: &E) -> Option<Layout> {
                env.layout()
            }
        }
        self.visit(L)
    }

    /// The drawing as panels of this environment ([`Environment::panels`]).
    pub fn panels(&self) -> Option<panels::Panels> {
        struct P;
        impl EnvVisitor for P {
            type Output = Option<panels::Panels>;
            fn visit<E: Environment>(self, env: &E) -> Option<panels::Panels> {
                env.panels()
            }
        }
        self.visit(P)
    }
}

/// The seed of repetition `rep`'s problem in a family seeded `seed`: SplitMix64's
/// finaliser of `seed + (rep + 1) * 0x9E3779B97F4A7C15` (wrapping), platform-independent.
pub fn instance_seed(seed: u64, rep: u32) -> u64 {
    let mut z = seed.wrapping_add((rep as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
