//! Grades that leave rlsuite: a folder of hand-ins (two learning agents, one whose name
//! needs quoting everywhere, one that breaks) graded end to end; `grades/grades.csv`,
//! `grades/junit.xml`, `grades/gradescope-<agent>.json` and `feedback/<agent>.md` are
//! snapshotted, the same bytes on one thread and on two, checked against Gradescope's
//! specification, read back with an XML parser and Python's `csv` module, and the
//! feedback pages hold nothing of other agents nor what a hidden check found.

use crate::common;

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

/// An example agent of `agents/`, importing the helper from its own folder.
fn student(example: &str) -> String {
    std::fs::read_to_string(repo().join("agents").join(example))
        .unwrap()
        .replace(
            r#"os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python")"#,
            "os.path.dirname(os.path.abspath(__file__))",
        )
}

/// An agent that answers `start` with a word: a located failure with an offending line
/// and a stderr tail holding characters that need escaping in every format.
const BROKEN: &str = r#"
import sys
for line in sys.stdin:
    tag = line.split()[0]
    if tag == "init":
        print("ready", flush=True)
    elif tag in ("start", "step"):
        print("Traceback: <carol> & \"friends\" broke it \x07here", file=sys.stderr, flush=True)
        print("left", flush=True)
    elif tag == "close":
        print("none", flush=True)
"#;

const SUITE: &str = "\
name: week3
title: Week 3, on your own agents
seed: 5
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  timesteps: 3000
  repetitions: 2
experiments:
  - id: dp
    algorithm: {kind: q_value_iteration, gamma: 1.0, threshold: 0.001}
  - id: reference
    algorithm: {kind: q_learning, learning_rate: 0.25, gamma: 1.0}
    policy: {kind: epsilon_greedy, epsilon: 0.05}
  - id: handins
    algorithm:
      kind: external
      command: [python3, ../class/alice.py]
      params: {epsilon: 0.05, learning_rate: 0.25, gamma: 1.0}
checks:
  - name: completes episodes
    experiment: handins
    metric: episodes_mean
    above: 0
    points: 2
  - name: learns something
    experiment: handins
    metric: final_mean
    above: -0.95
    visibility: hidden
  - name: greedy policy reaches the goal
    experiment: handins
    metric: greedy_terminating
    above: 0.4
    points: 1.5
    visibility: after_due_date
";

/// A class folder and its suite in a fresh temporary folder.
fn class() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "class/alice.py", &student("q_learning.py"));
    write(d.path(), "class/bob.py", &student("sarsa.py"));
    write(d.path(), "class/=eve, \"x\".py", &student("q_learning.py"));
    write(d.path(), "class/carol.py", BROKEN);
    std::fs::copy(
        repo().join("python/rlsuite_agent/__init__.py"),
        d.path().join("class/rlsuite_agent.py"),
    )
    .unwrap();
    write(d.path(), "suites/week3.yaml", SUITE);
    d
}

fn run(dir: &Path, out: &str, threads: &str) {
    let o = common::rlsuite(
        dir,
        &[
            "run",
            "suites/week3.yaml",
            "--agents",
            "class",
            "--quiet",
            "--threads",
            threads,
            "--out",
            out,
        ],
    );
    // carol fails, and so do her checks: exit 1.
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("check failed: completes episodes [agent carol.py]"),
        "{err}"
    );
}

fn read(dir: &Path, rel: &str) -> String {
    std::fs::read_to_string(dir.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The grade and feedback files of an output folder, with their bytes.
fn grade_files(out: &Path) -> Vec<(String, Vec<u8>)> {
    common::outputs(out)
        .into_iter()
        .filter(|(p, _)| p.starts_with("grades/") || p.starts_with("feedback/"))
        .collect()
}

#[test]
fn a_class_gets_grade_files_that_gradebooks_gradescope_and_junit_readers_take() {
    let d = class();
    run(d.path(), "one", "1");
    run(d.path(), "two", "2");
    let one = d.path().join("one");
    let files = grade_files(&one);
    assert_eq!(
        files,
        grade_files(&d.path().join("two")),
        "thread counts differ"
    );
    let names: Vec<&str> = files.iter().map(|(p, _)| p.as_str()).collect();
    for want in [
        "grades/grades.csv",
        "grades/junit.xml",
        "grades/gradescope-alice.py.json",
        "grades/gradescope-carol.py.json",
        "grades/gradescope-_eve___x_.py.json",
        "feedback/alice.py.md",
        "feedback/alice.py.html",
        "feedback/alice.py-curve.svg",
        "feedback/alice.py-policy.svg",
        "feedback/carol.py.md",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    // No absolute path of this machine in any of them.
    let root = d.path().to_string_lossy().into_owned();
    for (p, bytes) in &files {
        assert!(!String::from_utf8_lossy(bytes).contains(&root), "{p}");
    }

    let csv = read(&one, "grades/grades.csv");
    let junit = read(&one, "grades/junit.xml");
    insta::assert_snapshot!("grades_csv", csv);
    insta::assert_snapshot!("junit_xml", junit);
    insta::assert_snapshot!(
        "gradescope_alice",
        read(&one, "grades/gradescope-alice.py.json")
    );
    insta::assert_snapshot!(
        "gradescope_carol",
        read(&one, "grades/gradescope-carol.py.json")
    );
    insta::assert_snapshot!("feedback_carol_md", read(&one, "feedback/carol.py.md"));
    insta::assert_snapshot!("feedback_alice_md", read(&one, "feedback/alice.py.md"));

    // Gradescope: every agent's file fits the specification and has every check.
    let results: Value = serde_json::from_str(&read(&one, "results.json")).unwrap();
    let g = &results["grading"];
    let agents: Vec<&str> = g["agents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(agents, ["=eve, \"x\".py", "alice.py", "bob.py", "carol.py"]);
    let checks: Vec<String> = g["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap().to_string())
        .collect();
    for (stem, agent) in ["_eve___x_.py", "alice.py", "bob.py", "carol.py"]
        .iter()
        .zip(&agents)
    {
        let v: Value =
            serde_json::from_str(&read(&one, &format!("grades/gradescope-{stem}.json"))).unwrap();
        assert_eq!(common::check_gradescope(&v), checks, "{agent}");
        assert!(v.get("execution_time").is_none(), "no wall time in outputs");
    }
    let carol: Value =
        serde_json::from_str(&read(&one, "grades/gradescope-carol.py.json")).unwrap();
    assert_eq!(carol["score"], 0.0);
    let out = carol["tests"][0]["output"].as_str().unwrap();
    assert!(out.contains("```\nleft\n```"), "{out}");
    assert!(
        out.contains("<carol> & \"friends\" broke it \\u{7}here"),
        "{out}"
    );

    // results.json: each cell's value, threshold, points and outcome.
    let carol_cell = &g["cells"][3][0];
    assert_eq!(carol_cell["outcome"], "agent_failed");
    assert_eq!(carol_cell["points"], 2.0);
    assert_eq!(carol_cell["earned"], 0.0);
    let alice_cell = &g["cells"][1][0];
    assert_eq!(alice_cell["outcome"], "passed");
    assert_eq!(alice_cell["threshold"], 0.0);
    assert!(alice_cell["value"].as_f64().unwrap() > 0.0);
    assert_eq!(g["max_points"], 4.5);

    // JUnit: parsed, one suite per agent, one case per check, counts that add up.
    let doc = roxmltree::Document::parse(&junit).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    let suites: Vec<_> = root
        .children()
        .filter(|n| n.has_tag_name("testsuite"))
        .collect();
    assert_eq!(
        suites
            .iter()
            .map(|s| s.attribute("name").unwrap())
            .collect::<Vec<_>>(),
        agents
    );
    let mut total_failures = 0;
    for (i, s) in suites.iter().enumerate() {
        let cases: Vec<_> = s
            .children()
            .filter(|n| n.has_tag_name("testcase"))
            .collect();
        assert_eq!(cases.len(), checks.len());
        assert_eq!(
            s.attribute("tests"),
            Some(checks.len().to_string().as_str())
        );
        let count = |tag: &str| {
            cases
                .iter()
                .filter(|c| c.children().any(|n| n.has_tag_name(tag)))
                .count()
        };
        assert_eq!(
            s.attribute("failures"),
            Some(count("failure").to_string().as_str())
        );
        assert_eq!(
            s.attribute("errors"),
            Some(count("error").to_string().as_str())
        );
        total_failures += count("failure");
        for (c, (j, name)) in cases.iter().zip(checks.iter().enumerate()) {
            assert_eq!(c.attribute("name"), Some(name.as_str()));
            let outcome = g["cells"][i][j]["outcome"].as_str().unwrap();
            let tag = match outcome {
                "passed" => None,
                "failed" => Some("failure"),
                "agent_failed" => Some("error"),
                other => panic!("{other}"),
            };
            let has = c
                .children()
                .find(|n| n.is_element())
                .map(|n| n.tag_name().name());
            assert_eq!(has, tag, "{} / {name}", agents[i]);
        }
    }
    assert_eq!(
        root.attribute("failures"),
        Some(total_failures.to_string().as_str())
    );
    let carol_error = suites[3]
        .descendants()
        .find(|n| n.has_tag_name("error"))
        .unwrap()
        .text()
        .unwrap();
    assert!(
        carol_error.contains("offending line: left"),
        "{carol_error}"
    );

    // The CSV, read by Python's csv module: a row per agent named as in the table.
    let py = std::process::Command::new("python3")
        .arg("-c")
        .arg("import csv, json, sys; print(json.dumps(list(csv.reader(open(sys.argv[1], newline='')))))")
        .arg(one.join("grades/grades.csv"))
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let rows: Vec<Vec<String>> = serde_json::from_slice(&py.stdout).unwrap();
    let mut header = vec!["agent".to_string()];
    header.extend(checks.iter().cloned());
    header.extend(["total", "max", "status", "reason"].map(String::from));
    assert_eq!(rows[0], header);
    assert_eq!(
        rows[1][0], "'=eve, \"x\".py",
        "formula defused, quotes kept"
    );
    assert_eq!(rows[4][0], "carol.py");
    assert_eq!(rows[4][4..7], ["0", "4.5", "agent failed"]);
    assert!(rows[4][7].contains("expected an action"), "{:?}", rows[4]);
    for (r, earned) in rows[1..].iter().zip(g["earned"].as_array().unwrap()) {
        let total: f64 = r[1..4].iter().map(|x| x.parse::<f64>().unwrap()).sum();
        assert!((total - earned.as_f64().unwrap()).abs() < 1e-9);
        assert_eq!(r[4].parse::<f64>().unwrap(), earned.as_f64().unwrap());
    }

    // Feedback: nothing of the other agents, no outcome of the checks it hides.
    for (me, others) in [
        ("alice.py", ["bob.py", "carol.py", "=eve"]),
        ("carol.py", ["alice.py", "bob.py", "=eve"]),
    ] {
        for ext in ["md", "html"] {
            let page = read(&one, &format!("feedback/{me}.{ext}"));
            for o in others {
                assert!(!page.contains(o), "{me}.{ext} names {o}");
            }
            assert!(
                !page.contains("final_mean = "),
                "{me}.{ext} shows a hidden check"
            );
            assert!(!page.contains("greedy_terminating = "), "{me}.{ext}");
            assert!(page.contains("learns something"), "{me}.{ext}");
        }
    }
    let alice = read(&one, "feedback/alice.py.html");
    assert!(
        alice.contains("<svg") && alice.contains("DP optimum"),
        "curve inline"
    );
    assert!(
        alice.contains("built-in Q-learning"),
        "the reference learner"
    );
    let carol = read(&one, "feedback/carol.py.html");
    assert!(carol.contains("&lt;carol&gt; &amp;"), "stderr escaped");

    // `rlsuite report` writes the same files from results.json.
    let o = common::rlsuite(d.path(), &["report", "one"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(grade_files(&one), files);
}

#[test]
fn grade_folders_are_replaced_whole_and_go_when_a_generation_has_none() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path();
    let set = |grades: bool, tag: &str| {
        let mut v = vec![(PathBuf::from("results.json"), format!("results {tag}"))];
        if grades {
            v.push((PathBuf::from("grades/grades.csv"), format!("csv {tag}")));
            v.push((PathBuf::from("feedback/a.md"), format!("md {tag}")));
        }
        v
    };
    let listing =
        || -> BTreeSet<String> { common::outputs(out).into_iter().map(|(p, _)| p).collect() };
    let _lock = rlsuite::outdir::lock(out).unwrap();
    rlsuite::outdir::commit(out, &set(true, "1")).unwrap();
    assert_eq!(read(out, "grades/grades.csv"), "csv 1");
    // A set that cannot be written (a name too long) leaves the grades as they were.
    let mut bad = set(true, "2");
    bad.push((
        PathBuf::from(format!("grades/{}", "x".repeat(300))),
        String::new(),
    ));
    assert!(rlsuite::outdir::commit(out, &bad).is_err());
    assert_eq!(read(out, "grades/grades.csv"), "csv 1");
    assert_eq!(read(out, "feedback/a.md"), "md 1");
    // A generation without grades takes the old ones away.
    rlsuite::outdir::commit(out, &set(false, "3")).unwrap();
    assert_eq!(
        listing(),
        BTreeSet::from(["results.json".to_string()]),
        "stale grades left"
    );
    rlsuite::outdir::commit(out, &set(true, "4")).unwrap();
    assert_eq!(read(out, "feedback/a.md"), "md 4");
    assert_eq!(read(out, "grades/grades.csv"), "csv 4");
}

#[test]
fn the_helpers_argmax_says_the_update_diverged() {
    let py = std::process::Command::new("python3")
        .current_dir(repo().join("python"))
        .arg("-c")
        .arg(
            "import rlsuite_agent as r\n\
             print(r.argmax([1.0, 3.0, 2.0]))\n\
             for bad in ([0.0] * 12 + [float('nan')], [float('inf'), 1.0]):\n    \
                 try:\n        r.argmax(bad)\n    \
                 except ValueError as e:\n        print(e)\n",
        )
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&py.stdout),
        "1\nQ[12] holds NaN: the update diverged\nQ[0] holds inf: the update diverged\n"
    );
}
