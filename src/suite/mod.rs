//! Suite files: load, validate, expand.

pub mod model;
pub mod plan;
