//! Q-value iteration's results in `results.json`: the start value and the recorded
//! Q-tables (inline up to [`INLINE_TABLE_ENTRIES`], else a sidecar file), and the DP
//! optimum a learning configuration is compared with.

use crate::run::outcome::QSnapshot;
use serde::{Deserialize, Serialize};

/// Q-value iteration's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpSummary {
    pub v_start: f64,
    pub q_start: Vec<f64>,
    pub sweeps: u32,
    pub converged: bool,
    pub final_delta: f64,
    /// Exact optimal average reward per timestep (`null` if the greedy policy never
    /// terminates).
    pub avg_reward_per_step: Option<f64>,
    pub expected_return: Option<f64>,
    pub expected_length: Option<f64>,
    /// Greedy rollouts' estimate: `[mean, ci_low, ci_high]`.
    pub avg_reward_per_step_rollouts: [f64; 3],
    pub rollout_episodes: u64,
    pub rollout_steps: u64,
    /// Whether the exact value lies in the rollouts' CI.
    pub rollouts_agree: Option<bool>,
    pub n_actions: usize,
    /// Greedy action(s) of every state.
    pub greedy: Vec<Vec<usize>>,
    /// Recorded Q-tables (`q[s * n_actions + a]`), plus the final one. Empty in
    /// `results.json` when the tables are larger than [`INLINE_TABLE_ENTRIES`]: they are
    /// then in the file `tables` names.
    pub snapshots: Vec<QSnapshot>,
    /// The grid drawing, when the environment is a grid (and its tables are inline).
    pub layout: Option<GridLayout>,
    /// The drawing as panels, when the environment's cells hold several states (Taxi,
    /// Blackjack) and its tables are inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panels: Option<crate::run::env::panels::Panels>,
    /// Where the tables are when they are too large to be inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tables: Option<TableFile>,
}

/// The most Q-table entries (`states x actions`) a DP result keeps inline in
/// `results.json`, with its greedy actions and grid layout. A larger model's recorded
/// tables go to a sidecar file (`tables/<experiment>-c<N>-q.npy`), so `results.json`
/// stays a few MB at any model size; its greedy actions and layout are not kept (they
/// follow from the table and the suite).
pub const INLINE_TABLE_ENTRIES: usize = 65_536;

/// A DP result's recorded Q-tables in a sidecar file of the output folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableFile {
    /// The path in the output folder: a NumPy `.npy` file of little-endian float64, shape
    /// `[snapshots, states, actions]`, C order.
    pub file: String,
    pub shape: [usize; 3],
    /// The sweep after which each table was taken, in the file's order.
    pub sweeps: Vec<u32>,
    /// SHA-256 of the whole file, hex.
    pub sha256: String,
    /// The tables themselves, held in memory between the analysis and the report (and
    /// read back from the file by `rlsuite report`), never written into `results.json`.
    #[serde(skip)]
    pub held: std::sync::Arc<Vec<QSnapshot>>,
}

/// The grid drawing of a gridworld: the environment's layout, as results hold it.
pub use crate::run::env::Layout as GridLayout;

/// The DP optimum a learning configuration is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpReference {
    pub experiment: String,
    pub config: String,
    pub label: String,
    /// The optimal average reward per timestep (exact; the rollouts' mean if the exact
    /// value is unavailable).
    pub avg_reward_per_step: f64,
}
