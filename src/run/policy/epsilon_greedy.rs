//! The epsilon_greedy policy.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the epsilon_greedy policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EpsilonGreedyParams {
    pub epsilon: f64,
}
