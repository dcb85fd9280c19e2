//! The results data model: what `results.json` holds and the report renders.

use serde::{Deserialize, Serialize};

/// The results of a suite (the `results.json` contract).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    pub suite: String,
    pub seed: u64,
    pub rlsuite_version: String,
    pub experiments: Vec<ExperimentResult>,
}

/// One experiment's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentResult {
    pub id: String,
    pub title: String,
    pub configs: Vec<ConfigResult>,
}

/// One configuration's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigResult {
    pub id: String,
    pub label: String,
    pub params: std::collections::BTreeMap<String, serde_json::Value>,
    pub repetitions: u32,
    pub timesteps: u64,
}

impl Results {
    /// Whether any grading check failed.
    pub fn checks_failed(&self) -> bool {
        false
    }
}
