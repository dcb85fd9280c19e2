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
//! excluding the repetition count. SHA-256 and decimal formatting are the same on every
//! platform, so seeds are too; and since a seed depends on nothing but the run's own
//! identity, adding, removing or reordering other configurations or experiments never
//! changes a run's numbers.

use sha2::{Digest, Sha256};

/// Version tag of the derivation; part of every seed and cache key.
pub const SEED_DERIVATION: &str = "rlsuite/seed/v1";

/// The 16 seed bytes of repetition `rep` of a configuration.
pub fn derive(suite_seed: u64, experiment_id: &str, canonical: &str, rep: u32) -> [u8; 16] {
    let mut h = Sha256::new();
    h.update(SEED_DERIVATION.as_bytes());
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
}
