//! double_q (to be written).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of double_q.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DoubleQLearningParams {
    /// Step size alpha.
    #[serde(default = "crate::run::algo::defaults::learning_rate")]
    pub learning_rate: f64,
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
}
