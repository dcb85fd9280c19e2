//! `scripts/gradescope/run_autograder` run whole on a temporary autograder root, as
//! Gradescope runs it: a good submission, a broken one and one without its agent file
//! each leave a `results/results.json` that fits Gradescope's specification.

use crate::common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const SUITE: &str = "\
name: hw1
seed: 11
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 3000
  repetitions: 2
experiments:
  - id: dp
    algorithm: {kind: q_value_iteration, gamma: 1.0, threshold: 0.001}
  - id: yours
    algorithm:
      kind: external
      command: [python3, reference.py]
      params: {epsilon: 0.05, learning_rate: 0.25, gamma: 1.0}
checks:
  - name: completes episodes
    experiment: yours
    metric: episodes_mean
    above: 0
    points: 3
  - name: learns something
    experiment: yours
    metric: final_mean
    above: -0.99
    visibility: after_due_date
";

/// A fresh autograder root: `source/` as the zip unpacks it, `submission/` holding
/// `files`.
fn root(files: &[(&str, &str)]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let source = d.path().join("source");
    std::fs::create_dir_all(&source).unwrap();
    std::fs::write(source.join("suite.yaml"), SUITE).unwrap();
    std::fs::copy(
        repo().join("agents/q_learning.py"),
        source.join("reference.py"),
    )
    .unwrap();
    std::fs::copy(
        repo().join("python/rlsuite_agent/__init__.py"),
        source.join("rlsuite_agent.py"),
    )
    .unwrap();
    let sub = d.path().join("submission");
    std::fs::create_dir_all(&sub).unwrap();
    for (name, text) in files {
        std::fs::write(sub.join(name), text).unwrap();
    }
    d
}

/// Run the autograder on `root`; its `results/results.json`.
fn grade(root: &Path) -> Value {
    let o = Command::new("bash")
        .arg(repo().join("scripts/gradescope/run_autograder"))
        .env("AUTOGRADER_ROOT", root)
        .env("RLSUITE_BIN", env!("CARGO_BIN_EXE_rlsuite"))
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{log}");
    let text = std::fs::read_to_string(root.join("results/results.json"))
        .unwrap_or_else(|e| panic!("no results.json ({e}): {log}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("invalid JSON ({e}): {text}"))
}

#[test]
fn the_autograder_grades_a_good_and_a_broken_submission() {
    // A student's Q-learning agent, written as the example shows, with a module of its own.
    let agent = std::fs::read_to_string(repo().join("agents/q_learning.py"))
        .unwrap()
        .replace(
            "import random\n",
            "import random\nimport settings  # noqa: F401\n",
        );
    let good = root(&[("agent.py", &agent), ("settings.py", "ALPHA = 0.25\n")]);
    let v = grade(good.path());
    let names = common::check_gradescope(&v);
    assert_eq!(names, ["completes episodes", "learns something"]);
    assert!(
        v["execution_time"].is_u64(),
        "the script adds the run's time"
    );
    assert_eq!(v["tests"][0]["score"], 3.0, "{v:#}");
    assert_eq!(v["tests"][1]["visibility"], "after_due_date");
    assert!(
        v["output"].as_str().unwrap().contains("`agent.py`"),
        "{}",
        v["output"]
    );
    // The rlsuite outputs are kept beside it, the feedback page among them.
    assert!(
        good.path()
            .join("results/rlsuite/feedback/agent.py.html")
            .is_file()
    );

    // An agent that crashes on its first step: zero points, and the traceback shown.
    let broken = root(&[(
        "agent.py",
        "import sys\nfor line in sys.stdin:\n    if line.startswith('init'):\n        print('ready', flush=True)\n    else:\n        raise ValueError('my update is wrong')\n",
    )]);
    let v = grade(broken.path());
    assert_eq!(
        common::check_gradescope(&v),
        ["completes episodes", "learns something"]
    );
    assert_eq!(v["score"], 0.0);
    let out = v["tests"][0]["output"].as_str().unwrap();
    assert!(out.contains("my update is wrong"), "{out}");
    assert!(v["output"].as_str().unwrap().contains("failed"), "{v:#}");

    // No agent file: zero points and a message that says which file was expected.
    let empty = root(&[("notes.txt", "I ran out of time")]);
    let v = grade(empty.path());
    common::check_gradescope(&v);
    assert_eq!(v["score"], 0.0);
    let out = v["output"].as_str().unwrap();
    assert!(
        out.contains("`agent.py`") && out.contains("notes.txt"),
        "{out}"
    );
}
