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

/// Every output file of a report folder (not the cache, the lock or rlsuite's own
/// `.rlsuite/` state), with its bytes.
#[allow(dead_code)]
pub fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
            if rel.starts_with(".cache") || rel.starts_with(".lock") || rel.starts_with(".rlsuite")
            {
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

/// Gradescope's autograder `results.json` format
/// (<https://gradescope-autograders.readthedocs.io/en/latest/specs/>): its fields and values.
#[allow(dead_code)]
const TOP_KEYS: [&str; 11] = [
    "score",
    "execution_time",
    "output",
    "output_format",
    "test_output_format",
    "test_name_format",
    "visibility",
    "stdout_visibility",
    "extra_data",
    "tests",
    "leaderboard",
];
#[allow(dead_code)]
const TEST_KEYS: [&str; 11] = [
    "score",
    "max_score",
    "status",
    "name",
    "name_format",
    "number",
    "output",
    "output_format",
    "tags",
    "visibility",
    "extra_data",
];
#[allow(dead_code)]
const VISIBILITY: [&str; 4] = ["visible", "hidden", "after_due_date", "after_published"];
#[allow(dead_code)]
const FORMATS: [&str; 5] = ["text", "html", "simple_format", "md", "ansi"];

/// `v` against Gradescope's autograder `results.json` specification: known fields only,
/// allowed values, scores within their maxima and adding up. Returns the tests' names.
#[allow(dead_code)]
pub fn check_gradescope(v: &serde_json::Value) -> Vec<String> {
    let top = v.as_object().expect("an object");
    for k in top.keys() {
        assert!(TOP_KEYS.contains(&k.as_str()), "unknown field {k}");
    }
    if let Some(t) = top.get("execution_time") {
        assert!(t.is_number(), "{t}");
    }
    let score = top["score"].as_f64().expect("a numeric score");
    if let Some(f) = top.get("output_format") {
        assert!(FORMATS.contains(&f.as_str().unwrap()), "{f}");
    }
    assert!(top["output"].is_string());
    let tests = top["tests"].as_array().expect("tests");
    let mut sum = 0.0;
    let mut names = Vec::new();
    for t in tests {
        let t = t.as_object().unwrap();
        for k in t.keys() {
            assert!(TEST_KEYS.contains(&k.as_str()), "unknown test field {k}");
        }
        let (s, m) = (
            t["score"].as_f64().unwrap(),
            t["max_score"].as_f64().unwrap(),
        );
        assert!((0.0..=m).contains(&s), "{t:?}");
        let status = t["status"].as_str().unwrap();
        assert!(["passed", "failed"].contains(&status), "{status}");
        assert_eq!(if status == "passed" { m } else { 0.0 }, s, "{t:?}");
        assert!(VISIBILITY.contains(&t["visibility"].as_str().unwrap()));
        assert_eq!(t["output_format"], "md");
        assert!(!t["output"].as_str().unwrap().is_empty());
        sum += s;
        names.push(t["name"].as_str().unwrap().to_string());
    }
    assert!(
        (sum - score).abs() < 1e-9,
        "score {score} is not the tests' {sum}"
    );
    names
}

/// Execute `plan` in process on `threads` threads, without a cache.
#[allow(dead_code)]
pub fn execute(plan: &rlsuite::suite::plan::Plan, threads: usize) -> rlsuite::analysis::Results {
    use rlsuite::exec::executor::{self, Progress, RunOptions};
    let opts = RunOptions {
        threads: Some(threads),
        cache: None,
        fresh: true,
        progress: Progress::Quiet,
    };
    executor::execute(plan, &opts).unwrap().0
}
