//! Helpers shared by several test files (each includes this as `mod common;` and uses
//! only some of them).

use std::path::Path;
use std::process::{Command, Output};

/// Run the `rlsuite` binary in `dir`.
#[allow(dead_code)]
pub fn rlsuite(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("rlsuite runs")
}

/// Every output file of a report folder (not the cache or the lock), with its bytes.
#[allow(dead_code)]
pub fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
            if rel.starts_with(".cache") || rel.starts_with(".lock") {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// A JSON array of numbers (a scipy fixture's).
#[allow(dead_code)]
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A JSON array of arrays of numbers (a fixture's rows or groups).
#[allow(dead_code)]
pub fn float_rows(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(floats).collect()
}
