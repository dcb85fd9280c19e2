//! rlsuite: a declarative, deterministic benchmark suite for tabular reinforcement learning.
//!
//! The crate is a pipeline; data flows one way through it:
//!
//! ```text
//! suite (load, validate, expand)  ->  exec (plans, cache, workers)  ->  analysis (statistics)
//!                                          uses run (pure simulation)  ->  report (templates, plots)
//! ```
//!
//! * [`suite`] reads a YAML suite file, checks it against the JSON schema generated from
//!   its Rust types, validates it semantically and expands its grids into [`suite::plan::Plan`]s.
//! * [`run`] owns environments, policies and algorithms: the pure simulation of one
//!   repetition from its seed. It knows nothing of plans, caches, analysis or reports.
//! * [`exec`] executes a plan in parallel, deterministically, with a per-repetition cache,
//!   and hands outcomes to the analysis in repetition order.
//! * [`analysis`] turns repetition outcomes into curves and summaries with confidence
//!   intervals (`results.json`).
//! * [`report`] renders results to Markdown and HTML with Tera templates and SVG figures.
//!
//! The binary (`src/main.rs`) is a thin command-line layer over this library.

pub mod analysis;
pub mod atomic;
pub mod cli;
pub mod error;
pub mod exec;
pub mod native_agent;
pub mod outdir;
pub mod report;
pub mod run;
pub mod signals;
pub mod suite;
pub mod text;
pub mod verify;
