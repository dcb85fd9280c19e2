//! The windy gridworld's parameters as a suite writes them (the course's defaults), the
//! wind's column and the action sets with their moves.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which column's wind applies to a move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WindColumn {
    /// The column the agent arrives in (the course's version).
    Arrival,
    /// The column the agent leaves (Sutton & Barto's version).
    Departure,
}

/// The action set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Moves {
    /// Up, right, down, left (actions 0..3).
    Standard,
    /// The eight king's moves (Exercise 6.9): 0..3 as standard, then 4 up-right,
    /// 5 down-right, 6 down-left, 7 up-left.
    King,
    /// King's moves plus a ninth action (8) that stays put (the wind still blows).
    KingWithStay,
}

/// `(dx, dy)` of every action, in action order (the first `n_actions` apply).
pub const DELTAS: [(i32, i32); 9] = [
    (0, 1),
    (1, 0),
    (0, -1),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, -1),
    (-1, 1),
    (0, 0),
];

impl Moves {
    /// The number of actions.
    pub fn n_actions(self) -> usize {
        match self {
            Moves::Standard => 4,
            Moves::King => 8,
            Moves::KingWithStay => 9,
        }
    }
}

/// A goal cell and the reward for entering it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// `[x, y]`: column from the left, row from the bottom.
    pub at: [usize; 2],
    /// Reward on the step that enters this goal.
    pub reward: f64,
}

/// Parameters of the windy gridworld; the defaults are the course's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WindyParams {
    /// Number of columns.
    pub width: usize,
    /// Number of rows.
    pub height: usize,
    /// Start cell `[x, y]`.
    pub start: [usize; 2],
    /// Goal cells with their rewards; entering one ends the episode.
    pub goals: Vec<Goal>,
    /// Upward wind strength of each column (one entry per column; negative blows down).
    pub wind: Vec<i32>,
    /// Probability that the wind blows on a step.
    pub wind_probability: f64,
    /// Whose column's wind applies: the arrival column (course) or the departure column (book).
    pub wind_column: WindColumn,
    /// Stochastic wind (Exercise 6.10): when the wind blows in a windy column, its strength
    /// varies by -1, 0 or +1 with probability 1/3 each (columns without wind stay calm).
    pub stochastic_wind: bool,
    /// The action set.
    pub moves: Moves,
    /// Reward on every step that does not enter a goal.
    pub step_reward: f64,
}

impl Default for WindyParams {
    fn default() -> Self {
        WindyParams {
            width: 10,
            height: 7,
            start: [0, 3],
            goals: vec![Goal {
                at: [7, 3],
                reward: 35.0,
            }],
            wind: vec![0, 0, 0, 1, 1, 1, 2, 2, 1, 0],
            wind_probability: 0.8,
            wind_column: WindColumn::Arrival,
            stochastic_wind: false,
            moves: Moves::Standard,
            step_reward: -1.0,
        }
    }
}
