//! Execution: turning a [`crate::suite::Plan`] into [`crate::analysis::Results`].
//!
//! This stage sits above the pure simulation of [`crate::run`] (environments, policies,
//! algorithms, the generator, outcomes) and hands outcomes to [`crate::analysis`] in a
//! fixed order. It owns everything about *how* repetitions get computed:
//!
//! * [`executor`] — runs a plan on rayon, deterministically, with progress on stderr.
//! * [`agent`] — external agents: their processes and the line protocol.
//! * [`cache`] — the per-repetition, content-addressed cache.
//!
//! Imports run one way: `exec` uses `suite`, `run` and `analysis`; `run` uses none of them.

pub mod agent;
pub mod cache;
pub mod executor;
