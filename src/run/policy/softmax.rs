//! The softmax policy.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the softmax policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SoftmaxParams {
    pub tau: f64,
}
