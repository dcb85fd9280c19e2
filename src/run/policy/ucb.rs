//! The ucb policy.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the ucb policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UcbParams {
    pub c: f64,
}
