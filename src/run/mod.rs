//! Simulation: environments, policies, algorithms, the generator and what a repetition
//! yields. Pure: nothing here knows of suites, plans, the cache, analysis or reports
//! (execution lives in [`crate::exec`]).
//!
//! * [`env`](mod@env) — the environment interface ([`env::Environment`]) and its exact model.
//! * [`policy`] — behaviour policies (epsilon-greedy, softmax, greedy, UCB).
//! * [`agent`] — the episode loop for agents that choose their own actions (external programs).
//! * [`algo`] — the algorithms; one file each, registered in [`algo::AlgorithmSpec`].
//! * [`indicator`] — per-step or per-episode events recorded on request.
//! * [`outcome`] — what one repetition yields, in a compact, cacheable form.
//! * [`rng`] — the seeded PCG generator and its sampling methods.

pub mod agent;
pub mod algo;
pub mod env;
pub mod indicator;
pub mod outcome;
pub mod policy;
pub mod rng;
