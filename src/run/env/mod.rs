//! The registry of environments ([`EnvSpec`]), the interface they implement
//! ([`Environment`], in `environment.rs`) and their exact tabular model ([`Model`], in
//! `model.rs`).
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
mod environment;
pub mod frozen_lake;
pub mod grid_map;
mod model;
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

pub use environment::{Environment, Layout, Names, Step};
pub use model::{Model, Transition};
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
