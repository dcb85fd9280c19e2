//! The suite's size limits, checked before the work they limit: the file's size and the
//! magnitude of its numbers, the configurations its grids expand to (from the list
//! lengths, before anything is expanded), and the runs, repetitions, environment steps
//! and dynamic programming work (sweeps x transitions x actions) of the expanded plan
//! (`--allow-large` raises the soft limits, never the hard ones).
//!
//! This file holds the limits and the check of the document's numbers; `checks.rs` checks
//! the grids' sizes and the expanded plan's size against them; `work.rs` bounds the work
//! of a plan and of one configuration (runs, steps, planning updates, dynamic programming
//! operations) from their parameters, building nothing.

mod checks;
mod work;

pub use checks::{check_grid_sizes, check_plan_size};
pub use work::{config_step_bound, dp_work, planning_bound, sweep_cost};

use crate::suite::path::Path;
use serde_json::Value;

/// Limits above which a suite needs `--allow-large` to run.
pub const MAX_RUNS: u64 = 20_000;
/// Environment steps above which a suite needs `--allow-large` to run.
pub const MAX_STEPS: u64 = 5_000_000_000;
/// Operations of Q-value iteration ([`sweep_cost`] times `max_sweeps`, over the suite)
/// above which a suite needs `--allow-large` to run: an operation costs a few times less
/// than an environment step.
pub const MAX_DP_WORK: u64 = 5_000_000_000;
/// Planning updates (a planning learner's `planning_steps` per real step, at most) above
/// which a suite needs `--allow-large` to run.
pub const MAX_PLANNING_UPDATES: u64 = 20_000_000_000;

/// The largest suite file read (bytes).
pub const MAX_FILE_BYTES: u64 = 16 << 20;
/// The most configurations a suite may expand to, even with `--allow-large` (counted
/// from the grids before anything is expanded).
pub const HARD_MAX_CONFIGS: u64 = 1_000_000;
/// The most runs, even with `--allow-large` (memory grows with them).
pub const HARD_MAX_RUNS: u64 = 10_000_000;
/// The most repetitions of one configuration, even with `--allow-large` (a
/// configuration's repetitions are aggregated together).
pub const HARD_MAX_REPETITIONS: u32 = 100_000;
/// The most bootstrap resamples of a curve's band (each costs a pass over the
/// repetitions' plotted points).
pub const MAX_BAND_RESAMPLES: u32 = 100_000;
/// The largest file of an external agent that is hashed (its program, a script among its
/// arguments, an entry of `files:`); read in a stream, never whole.
pub const MAX_AGENT_FILE_BYTES: u64 = 256 << 20;
/// The most bytes of files one external agent may have in all.
pub const MAX_AGENT_BYTES: u64 = 1 << 30;
/// The most bootstrap resamples of a summary interval, a ranking or an aggregate (each
/// costs a pass over the repetitions).
pub const MAX_RESAMPLES: u32 = 100_000;
/// The largest model file a suite may read (`tabular_mdp: { from }`), checked before reading.
pub const MAX_MODEL_FILE_BYTES: u64 = 64 << 20;
/// The longest experiment id and suite name (they name files and folders).
pub const MAX_ID_LEN: usize = 100;

/// The largest magnitude of a fractional number in a suite: beyond it sums over a budget
/// overflow or lose all precision.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Collect fractional numbers of magnitude above [`MAX_MAGNITUDE`] (integers are bounded
/// by their types and the step limits).
pub fn extreme_numbers(v: &Value, at: &Path, out: &mut Vec<(Path, String)>) {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(0.0);
            if x.abs() > MAX_MAGNITUDE {
                out.push((
                    at.clone(),
                    format!(
                        "expected a number of magnitude at most {MAX_MAGNITUDE:e}, found {x:e}"
                    ),
                ));
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                extreme_numbers(x, &at.index(i), out);
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                extreme_numbers(x, &at.key(k), out);
            }
        }
        _ => {}
    }
}
