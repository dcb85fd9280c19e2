//! A gridworld drawn as rows of characters in the suite: Cliff Walking, FrozenLake-style
//! lakes, custom mazes.

use crate::run::env::{Environment, Layout, Model, Step};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of a drawn grid map.
///
/// Characters: `S` start, `G` goal (reward `goal_reward`, or per-digit goals `1`..`9`
/// with rewards from `goal_rewards`), `#` wall, `C` cliff (reward `cliff_reward`, back to
/// the start), `.` plain cell. The first row is the top of the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GridMapParams {
    /// The rows of the map, top row first, all of the same length.
    pub rows: Vec<String>,
    /// Reward for entering a `G` cell (the episode ends).
    #[serde(default = "default_goal_reward")]
    pub goal_reward: f64,
    /// Reward on every other step.
    #[serde(default = "default_step_reward")]
    pub step_reward: f64,
    /// Reward for stepping into a cliff cell, which sends the agent back to the start.
    #[serde(default = "default_cliff_reward")]
    pub cliff_reward: f64,
    /// Probability that the intended move is replaced by one of the two perpendicular moves
    /// (each with half of it), as in FrozenLake's slippery ice. 0 is deterministic.
    #[serde(default)]
    pub slip_probability: f64,
}

fn default_goal_reward() -> f64 {
    0.0
}
fn default_step_reward() -> f64 {
    -1.0
}
fn default_cliff_reward() -> f64 {
    -100.0
}

impl GridMapParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        Vec::new()
    }
}

/// The built environment.
#[derive(Clone, Debug)]
pub struct GridMap {
    _p: GridMapParams,
}

impl GridMap {
    pub fn new(p: &GridMapParams) -> Self {
        GridMap { _p: p.clone() }
    }
}

impl Environment for GridMap {
    fn n_states(&self) -> usize {
        todo!()
    }
    fn n_actions(&self) -> usize {
        todo!()
    }
    fn reset(&self, _rng: &mut RunRng) -> usize {
        todo!()
    }
    fn step(&self, _s: usize, _a: usize, _rng: &mut RunRng) -> Step {
        todo!()
    }
    fn is_terminal(&self, _s: usize) -> bool {
        todo!()
    }
    fn model(&self) -> Model {
        todo!()
    }
    fn layout(&self) -> Layout {
        todo!()
    }
}
