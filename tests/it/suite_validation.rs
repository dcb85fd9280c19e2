//! Suite files: the committed suites are valid, every deliberately broken suite under
//! `tests/invalid/` is rejected with exit 2 and the expected message (and line), the
//! committed schema is fresh, and no input makes the loader panic.
//!
//! A broken suite states what it expects in its header: one `# expect: TEXT` line per
//! message fragment the errors must contain, and a `#!` comment at the end of the line
//! the first error must point at (as `FILE:LINE:`, and shown under it with a caret);
//! `# absent: TEXT` lines no error may contain (no follow-on errors) and `# errors: N`
//! the exact number of errors.

use proptest::prelude::*;
use rlsuite::suite::{self, LoadOptions};
use std::path::Path;
use std::process::Command;

fn rlsuite(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run rlsuite");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn committed_suites_are_valid() {
    let mut files: Vec<String> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("suites"))
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
            .map(|p| format!("suites/{}", p.file_name().unwrap().to_string_lossy()))
            .collect();
    files.sort();
    assert!(files.contains(&"suites/assignment1.yaml".to_string()));
    let mut args = vec!["validate"];
    args.extend(files.iter().map(String::as_str));
    let (code, stdout, stderr) = rlsuite(&args);
    assert_eq!(code, 0, "{stderr}");
    for f in &files {
        assert!(stdout.contains(&format!("{f}: ok")), "{stdout}");
        let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(f)).unwrap();
        assert!(
            text.starts_with("# yaml-language-server: $schema=schema.json\n"),
            "{f} must start with the schema line"
        );
    }
}

/// The files of a fresh clone: those git tracks (or, outside a git checkout, the
/// source tree without `target/` and hidden entries). Never a build product.
fn fresh_clone(into: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tracked = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success() && !o.stdout.is_empty());
    let files: Vec<std::path::PathBuf> = match tracked {
        Some(o) => o
            .stdout
            .split(|&b| b == 0)
            .filter(|f| !f.is_empty())
            .map(|f| std::path::PathBuf::from(String::from_utf8_lossy(f).into_owned()))
            .collect(),
        None => {
            fn walk(root: &Path, rel: &Path, out: &mut Vec<std::path::PathBuf>) {
                for e in std::fs::read_dir(root.join(rel)).unwrap().flatten() {
                    let name = e.file_name();
                    let n = name.to_string_lossy();
                    if n.starts_with('.') || (rel.as_os_str().is_empty() && n == "target") {
                        continue;
                    }
                    let r = rel.join(&name);
                    if e.file_type().unwrap().is_dir() {
                        walk(root, &r, out);
                    } else {
                        out.push(r);
                    }
                }
            }
            let mut out = Vec::new();
            walk(root, Path::new(""), &mut out);
            out
        }
    };
    for f in files {
        let (from, to) = (root.join(&f), into.join(&f));
        // Tracked files deleted in the working tree are not part of it.
        if from.is_file() {
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            std::fs::copy(&from, &to).unwrap();
        }
    }
    assert!(!into.join("target").exists());
}

/// `cargo run -- validate suites/*.yaml` on a fresh clone: nothing a suite names may be
/// a build product that `cargo run` does not make (the native agent is `{rlsuite}
/// native-agent`, the running binary itself), and the native agent's suite runs there.
#[test]
fn committed_suites_validate_and_the_native_agent_runs_on_a_fresh_clone() {
    let clone = tempfile::tempdir().unwrap();
    fresh_clone(clone.path());
    let mut files: Vec<String> = std::fs::read_dir(clone.path().join("suites"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".yaml"))
        .map(|n| format!("suites/{n}"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(args)
            .current_dir(clone.path())
            .env_remove("CARGO_TARGET_DIR")
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let mut args = vec!["validate"];
    args.extend(files.iter().map(String::as_str));
    let (code, stdout, stderr) = run(&args);
    assert_eq!(code, Some(0), "{stderr}");
    for f in &files {
        assert!(stdout.contains(&format!("{f}: ok")), "{stdout}");
    }
    let (code, _, stderr) = run(&[
        "run",
        "suites/agent_speed_native.yaml",
        "--set",
        "timesteps=500",
        "--set",
        "repetitions=2",
        "--out",
        "out",
        "--quiet",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let results = std::fs::read_to_string(clone.path().join("out/results.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&results).unwrap();
    let config = &v["experiments"][0]["configs"][0];
    assert!(
        config.get("failure").is_none_or(|f| f.is_null()),
        "{config}"
    );
    assert_eq!(config["repetitions"], 2, "{config}");
    assert!(config["metrics"].is_object(), "{config}");
}

#[test]
fn broken_suites_are_rejected_with_the_expected_messages() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/invalid");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 20,
        "expected at least 20 broken suites, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for path in &files {
        let rel = format!(
            "tests/invalid/{}",
            path.file_name().unwrap().to_string_lossy()
        );
        let text = std::fs::read_to_string(path).unwrap();
        let expects: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("# expect: "))
            .collect();
        // `# absent: TEXT`: no error may contain it (no follow-on errors); `# errors: N`:
        // exactly N errors (one mistake, one error).
        let absents: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("# absent: "))
            .collect();
        let count: Option<usize> = text
            .lines()
            .find_map(|l| l.strip_prefix("# errors: "))
            .and_then(|n| n.trim().parse().ok());
        assert!(!expects.is_empty(), "{rel} states no expectation");
        let line = text
            .lines()
            .position(|l| l.trim_end().ends_with("#!"))
            .map(|i| i + 1);
        let (code, _, stderr) = rlsuite(&["validate", &rel]);
        if code != 2 {
            failures.push(format!("{rel}: exit {code}, expected 2\n{stderr}"));
            continue;
        }
        for e in &expects {
            if !stderr.contains(e) {
                failures.push(format!(
                    "{rel}: expected the message to contain `{e}`, got:\n{stderr}"
                ));
            }
        }
        for a in &absents {
            if stderr.contains(a) {
                failures.push(format!("{rel}: no error may contain `{a}`, got:\n{stderr}"));
            }
        }
        let errors = stderr.lines().filter(|l| l.starts_with("error: ")).count();
        if count.is_some_and(|n| n != errors) {
            failures.push(format!(
                "{rel}: expected {} errors, found {errors}:\n{stderr}",
                count.unwrap_or_default()
            ));
        }
        // Every located error shows its line under it, with a caret.
        if let Some(l) = line {
            let shown = format!("{l} | ");
            if !stderr.lines().any(|x| x.starts_with(&shown)) {
                failures.push(format!("{rel}: line {l} is not shown:\n{stderr}"));
            }
        }
        if let Some(l) = line {
            let first = stderr.lines().next().unwrap_or("");
            if !first.starts_with(&format!("error: {rel}:{l}:")) {
                failures.push(format!(
                    "{rel}: expected the first error at line {l}, got:\n{stderr}"
                ));
            }
        }
        assert!(!stderr.contains("panicked"), "{rel}: {stderr}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn all_problems_are_reported_at_once() {
    let text = "name: x\nseed: 1\nenvironments: {w: {kind: windy_gridworld}}\nexperiments:\n  - id: a\n    environment: w\n    algorithm: {kind: q_lerning}\n  - id: b\n    environment: w\n    algorithm: {kind: sarsa, alpha: 0.1}\n";
    let err = suite::load_plan_from_str("t.yaml", text, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("t.yaml:7:"), "{err}");
    assert!(err.contains("unknown kind `q_lerning`"), "{err}");
    assert!(err.contains("t.yaml:10:"), "{err}");
    assert!(err.contains("unknown key `alpha`"), "{err}");
}

#[test]
fn set_overrides_are_validated_like_the_file() {
    let (code, _, stderr) = rlsuite(&[
        "validate",
        "suites/assignment1.yaml",
        "--set",
        "policy.epsilon=2",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--set"), "{stderr}");
    let (code, _, stderr) = rlsuite(&[
        "validate",
        "suites/assignment1.yaml",
        "--set",
        "repetitons=2",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("did you mean `repetitions`?"), "{stderr}");
    let (code, stdout, stderr) =
        rlsuite(&["plan", "suites/assignment1.yaml", "--set", "repetitions=2"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stdout.contains("  50 x"), "{stdout}");
}

#[test]
fn committed_schema_is_fresh() {
    let committed =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/schema.json"))
            .expect("suites/schema.json is committed");
    let (code, stdout, _) = rlsuite(&["schema"]);
    assert_eq!(code, 0);
    assert_eq!(
        committed, stdout,
        "suites/schema.json is stale: regenerate it with `cargo run -- schema > suites/schema.json`"
    );
    assert_eq!(stdout, suite::schema::suite_schema_text());
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(rlsuite(&["frobnicate"]).0, 2);
    assert_eq!(rlsuite(&["validate", "no/such/file.yaml"]).0, 2);
    assert_eq!(rlsuite(&["run"]).0, 2);
    let (code, stdout, _) = rlsuite(&["--help"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("Exit codes"), "{stdout}");
}

const ASSIGNMENT: &str = include_str!("../../suites/assignment1.yaml");

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Arbitrary text never makes the loader panic.
    #[test]
    fn arbitrary_text_never_panics(s in "[ -~\n\t]{0,400}") {
        let _ = suite::load_plan_from_str("fuzz.yaml", &s, &LoadOptions::default());
    }

    /// Mutations of a real suite (a line dropped, a byte replaced, a line duplicated)
    /// never make the loader panic.
    #[test]
    fn mutated_suites_never_panic(drop in 0usize..200, at in 0usize..6000, byte in 32u8..127, dup in 0usize..200) {
        let lines: Vec<&str> = ASSIGNMENT.lines().collect();
        let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        if !v.is_empty() { let i = drop % v.len(); v.remove(i); }
        if !v.is_empty() { let i = dup % v.len(); let l = v[i].clone(); v.insert(i, l); }
        let mut text = v.join("\n").into_bytes();
        if !text.is_empty() { let i = at % text.len(); text[i] = byte; }
        let text = String::from_utf8_lossy(&text).into_owned();
        let _ = suite::load_plan_from_str("fuzz.yaml", &text, &LoadOptions::default());
    }
}

#[test]
fn set_overrides_reach_one_experiment_grid_entries_and_environment_names() {
    let load = |sets: &[&str]| {
        let opts = LoadOptions {
            overrides: sets.iter().map(|s| s.to_string()).collect(),
            allow_large: false,
        };
        suite::load_plan("suites/assignment1.yaml", &opts)
    };
    // Integration tests run in the package root, where the suite paths resolve.
    // One experiment's setting, after its grid: on_off_policy collapses to 2 configurations.
    let p = load(&["experiments[2].algorithm.learning_rate=0.1"]).unwrap();
    assert_eq!(p.experiments[2].configs.len(), 2);
    assert!(
        p.experiments[2]
            .configs
            .iter()
            .all(|c| c.params["algorithm.learning_rate"] == 0.1)
    );
    assert_eq!(
        p.experiments[3].configs.len(),
        35,
        "other experiments keep their grids"
    );
    // A grid entry, whose key is a dotted path itself.
    let p = load(&["experiments[3].grid[0].algorithm.n=[1, 5]"]).unwrap();
    assert_eq!(p.experiments[3].configs.len(), 15);
    // An environment by name, and an inline spec is refused with the override named.
    let ch6 = |set: &str| {
        suite::load_plan(
            "suites/sutton_barto_ch6.yaml",
            &LoadOptions {
                overrides: vec![set.into()],
                allow_large: false,
            },
        )
    };
    let sb = ch6("experiments[1].environment=cliff").unwrap();
    assert!(
        sb.experiments[1]
            .configs
            .iter()
            .all(|c| c.environment_name == "cliff")
    );
    // Every experiment on the cliff: the maximization-bias indicator names state `A`,
    // which a grid does not have, and the error says so at the indicator.
    let err = ch6("environment=cliff").unwrap_err().to_string();
    assert!(
        err.contains("indicators[0].state: state `A`: this environment has no named states"),
        "{err}"
    );
    let err = load(&["environment={kind: windy_gridworld}"])
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(
            "error: --set: environment={kind: windy_gridworld}: expected the name of an environment"
        ),
        "{err}"
    );
    // Problems with a document override name the override, not the file's line.
    let err = load(&["seed=abc"]).unwrap_err().to_string();
    assert_eq!(
        err,
        "error: --set: seed=abc: expected an integer, found the string `abc`"
    );
}
