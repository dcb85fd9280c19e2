//! Analysis: repetition outcomes in, curves and summaries with confidence intervals out.
//!
//! The runner feeds each configuration's repetitions, in repetition order, to a
//! [`ConfigAccumulator`]; it keeps running sums (never every repetition's full curve) and
//! per-repetition scalars, and [`ConfigAccumulator::finish`] yields a [`ConfigResult`].
//! [`Results`] is what `results.json` holds.

pub mod results;

pub use results::*;

use crate::run::outcome::Outcome;
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};

/// Aggregates one configuration's repetitions online, in repetition order.
pub struct ConfigAccumulator {
    _todo: (),
}

impl ConfigAccumulator {
    pub fn new(plan: &Plan, experiment: &PlannedExperiment, config: &RunConfig) -> Self {
        let _ = (plan, experiment, config);
        todo!()
    }

    /// Add the next repetition (repetitions must come in order 0, 1, 2, ...).
    pub fn push(&mut self, outcome: &Outcome) {
        let _ = outcome;
        todo!()
    }

    /// The configuration's result.
    pub fn finish(self) -> ConfigResult {
        todo!()
    }
}

/// Assemble the results of a suite from its configurations' results (in plan order):
/// rankings, DP references, checks.
pub fn assemble(plan: &Plan, configs: Vec<Vec<ConfigResult>>) -> Results {
    let _ = (plan, configs);
    todo!()
}
