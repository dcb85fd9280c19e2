//! The greedy policy.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the greedy policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GreedyParams {}
