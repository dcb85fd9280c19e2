//! The per-repetition result cache.
