//! Executes a plan on rayon, deterministically.
