//! Execution: turning a [`crate::suite::plan::Plan`] into [`crate::analysis::Results`].
//!
//! This stage sits above the pure simulation of [`crate::run`] (environments, policies,
//! algorithms, the generator, outcomes) and hands outcomes to [`crate::analysis`] in a
//! fixed order. It owns everything about *how* repetitions get computed:
//!
//! * [`executor`] — runs a plan on worker threads, deterministically, in bounded memory,
//!   with progress on stderr (`progress.rs`); or one shard of it into the cache.
//! * [`shard`] — the plan as work units and their balanced division into shards.
//! * [`evaluate`] — the evaluation stage of tune-then-evaluate experiments, planned from
//!   the tuning results and run after them (also in shards, `status` and `--merge`).
//! * [`adaptive`] — adaptive experiments' batches of repetitions, each decided by the
//!   tests of the one before (run, in shards, `status` and `--merge`).
//! * [`cache`] — the per-repetition, content-addressed cache; [`pack`] the files its
//!   entries live in, [`codec`] their compact encoding.
//! * [`agent`] — external agents: their processes and the line protocol.
//! * [`status`] — what a cache holds of a plan (done, missing shards); [`prune`] removes
//!   what no suite refers to.
//! * [`emit`] — Slurm job-array scripts and GNU parallel command lines.
//!
//! Imports run one way: `exec` uses `suite`, `run` and `analysis`; `run` uses none of them.

pub mod adaptive;
pub mod agent;
pub mod cache;
pub mod codec;
pub mod emit;
pub mod evaluate;
pub mod executor;
pub mod limits;
pub mod pack;
pub(crate) mod progress;
pub mod prune;
pub mod shard;
pub mod status;
