//! The integration tests, as one test crate: each file is a module of it. One crate links
//! the library once instead of once per file, which is most of `cargo test`'s build time.
//! `tests/memory.rs` stays a crate of its own: it reads the peak memory of its child
//! processes, which the children of tests running beside it would blur.
//!
//! Tests that run the `rlsuite` binary use `env!("CARGO_BIN_EXE_rlsuite")` (through
//! `common::rlsuite` where they can). Data they read lives beside this folder: suites in
//! `tests/suites/`, invalid suites in `tests/invalid/`, fixtures in `tests/fixtures/`.

mod common;

mod adaptive;
mod agent_protocol;
mod agents;
mod aggregates;
mod bands;
mod browser;
mod cli_outputs;
mod docs;
mod dyna;
mod evaluate;
mod export_model;
mod first_contact;
mod grades;
mod gradescope_autograder;
mod gymnasium;
mod hostile;
mod large_tables;
mod layers;
mod model_files;
mod model_files_limits;
mod newcomer_errors;
mod policy_panels;
mod prediction;
mod report_layout;
mod report_snapshot;
mod runner;
mod safety;
mod science_book;
mod science_dp;
mod science_envs;
mod science_learners;
mod science_model;
mod science_stats;
mod shards;
mod suite_snapshot;
mod suite_validation;
