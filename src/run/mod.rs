//! Running: environments, policies, algorithms, and the parallel executor.
//!
//! * [`env`] — the environment interface ([`env::Environment`]) and its exact model.
//! * [`policy`] — behaviour policies (epsilon-greedy, softmax, greedy, UCB).
//! * [`algo`] — the algorithms; one file each, registered in [`algo::AlgorithmSpec`].
//! * [`outcome`] — what one repetition yields, in a compact, cacheable form.
//! * [`rng`] — the seeded PCG generator and its sampling methods.
//! * [`executor`] — runs a plan on rayon, with the per-repetition cache ([`cache`]).

pub mod algo;
pub mod cache;
pub mod env;
pub mod executor;
pub mod outcome;
pub mod policy;
pub mod rng;
