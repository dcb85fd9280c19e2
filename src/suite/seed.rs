//! Seed derivation: every run's generator from the suite seed and the run's identity.
//!
//! The seed of repetition `r` of a configuration is the first 16 bytes of
//!
//! ```text
//! SHA-256( "rlsuite/seed/v1\n" || suite_seed (decimal) || "\n" || experiment_id || "\n"
//!          || canonical || "\n" || r (decimal) )
//! ```
//!
//! used as the little-endian 128-bit state of the PCG generator ([`crate::run::rng::RunRng`]).
//! `canonical` is the configuration's parameters as compact JSON with sorted keys,
//! excluding the repetition count; a model read from a file (`tabular_mdp: { from }`)
//! is there as `"environment.from": "sha256:<digest>"`, its content rather than its path
//! (`suite::config`), so moving a file keeps its seeds. SHA-256 and decimal formatting are the same on every
//! platform, so seeds are too; and since a seed depends on nothing but the run's own
//! identity, adding, removing or reordering other configurations or experiments never
//! changes a run's numbers.
//!
//! The fresh repetitions of an experiment's evaluation stage (tune, then evaluate) are
//! seeded the same way under the tag [`EVALUATION_DERIVATION`] instead of
//! [`SEED_DERIVATION`], so they are disjoint from every tuning seed (two SHA-256 inputs
//! that differ in their first line). A problem family (`per_repetition: true`) draws its
//! evaluation instances from the base seed [`evaluation_instance_base`].

use sha2::{Digest, Sha256};

/// Version tag of the derivation; part of every seed and cache key.
pub const SEED_DERIVATION: &str = "rlsuite/seed/v1";

/// Tag of the derivation of evaluation repetitions' seeds (tune, then evaluate).
pub const EVALUATION_DERIVATION: &str = "rlsuite/seed/v1/evaluation";

/// The 16 seed bytes of repetition `rep` of a configuration.
pub fn derive(suite_seed: u64, experiment_id: &str, canonical: &str, rep: u32) -> [u8; 16] {
    derive_tagged(SEED_DERIVATION, suite_seed, experiment_id, canonical, rep)
}

/// The 16 seed bytes of evaluation repetition `rep` of a configuration selected by its
/// experiment's `evaluate` stage: as [`derive()`] under the tag [`EVALUATION_DERIVATION`].
pub fn derive_evaluation(
    suite_seed: u64,
    experiment_id: &str,
    canonical: &str,
    rep: u32,
) -> [u8; 16] {
    derive_tagged(
        EVALUATION_DERIVATION,
        suite_seed,
        experiment_id,
        canonical,
        rep,
    )
}

/// The base seed of a problem family's evaluation instances: the first 8 bytes
/// (little-endian) of `SHA-256("rlsuite/seed/v1/evaluation\ninstances\n" || base (decimal))`,
/// so evaluation repetition `r` solves `instance_seed(evaluation_instance_base(seed), r)`,
/// not one of the tuning problems.
pub fn evaluation_instance_base(base: u64) -> u64 {
    let mut h = Sha256::new();
    h.update(EVALUATION_DERIVATION.as_bytes());
    h.update(b"\ninstances\n");
    h.update(base.to_string().as_bytes());
    let d = h.finalize();
    let mut b = [0u8; 8];
    b.copy_from_slice(&d[..8]);
    u64::from_le_bytes(b)
}

fn derive_tagged(
    tag: &str,
    suite_seed: u64,
    experiment_id: &str,
    canonical: &str,
    rep: u32,
) -> [u8; 16] {
    let mut h = Sha256::new();
    h.update(tag.as_bytes());
    h.update(b"\n");
    h.update(suite_seed.to_string().as_bytes());
    h.update(b"\n");
    h.update(experiment_id.as_bytes());
    h.update(b"\n");
    h.update(canonical.as_bytes());
    h.update(b"\n");
    h.update(rep.to_string().as_bytes());
    let d = h.finalize();
    let mut out = [0u8; 16];
    out.copy_from_slice(&d[..16]);
    out
}

/// Lower-case hex of SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivation_is_pinned() {
        // A fixed vector: if this changes, every committed result changes with it.
        let s = derive(42, "exp", r#"{"a":1}"#, 0);
        assert_eq!(
            hex(&s),
            hex(&Sha256::digest(b"rlsuite/seed/v1\n42\nexp\n{\"a\":1}\n0")[..16])
        );
        assert_ne!(derive(42, "exp", r#"{"a":1}"#, 1), s);
        assert_ne!(derive(43, "exp", r#"{"a":1}"#, 0), s);
        assert_ne!(derive(42, "exp2", r#"{"a":1}"#, 0), s);
    }

    #[test]
    fn evaluation_seeds_are_pinned_and_disjoint_from_tuning_seeds() {
        let e = derive_evaluation(42, "exp", r#"{"a":1}"#, 0);
        assert_eq!(
            hex(&e),
            hex(&Sha256::digest(b"rlsuite/seed/v1/evaluation\n42\nexp\n{\"a\":1}\n0")[..16])
        );
        let tuning: std::collections::HashSet<[u8; 16]> = (0..1000)
            .map(|r| derive(42, "exp", r#"{"a":1}"#, r))
            .collect();
        assert!((0..1000).all(|r| !tuning.contains(&derive_evaluation(
            42,
            "exp",
            r#"{"a":1}"#,
            r
        ))));
        assert_ne!(evaluation_instance_base(7), 7);
        assert_eq!(evaluation_instance_base(7), evaluation_instance_base(7));
    }
}
