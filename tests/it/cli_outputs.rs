//! The command line end to end: byte-identical outputs across thread counts, the
//! results.json contract, `verify` both ways, `report` re-rendering, and no half-written
//! output after an interrupted run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SNAPSHOT_SUITE: &str = "tests/suites/snapshot.yaml";

fn rlsuite(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run rlsuite")
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .collect();
        entries.sort();
        for p in entries {
            let name = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
            if name.starts_with(".cache") {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push((name, std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out
}

/// The full assignment on one thread, from scratch, into `out`: seconds of work to
/// interrupt or to collide with.
fn spawn_long_run(out: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args([
            "run",
            "suites/assignment1.yaml",
            "--out",
            out,
            "--quiet",
            "--fresh",
            "--threads",
            "1",
            // It replaces the results of another suite on purpose.
            "--force",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn outputs_are_byte_identical_across_thread_counts() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let oa = rlsuite(&[
        "run",
        SNAPSHOT_SUITE,
        "--out",
        a.path().to_str().unwrap(),
        "--threads",
        "1",
        "--quiet",
    ]);
    let ob = rlsuite(&[
        "run",
        SNAPSHOT_SUITE,
        "--out",
        b.path().to_str().unwrap(),
        "--threads",
        "2",
        "--quiet",
    ]);
    // The snapshot suite has one check meant to fail: exit 1.
    assert_eq!(
        oa.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&oa.stderr)
    );
    assert_eq!(ob.status.code(), Some(1));
    let (fa, fb) = (files(a.path()), files(b.path()));
    let names: Vec<&str> = fa.iter().map(|f| f.0.as_str()).collect();
    for want in ["results.json", "curves.csv", "report.md", "report.html"] {
        assert!(names.contains(&want), "{names:?}");
    }
    assert!(
        names
            .iter()
            .any(|n| n.starts_with("figures/") && n.ends_with(".svg")),
        "{names:?}"
    );
    assert_eq!(fa.len(), fb.len());
    for ((na, ba), (nb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(ba == bb, "{na} differs between --threads 1 and --threads 2");
    }
    // No absolute paths leak into the outputs.
    for (n, bytes) in &fa {
        let text = String::from_utf8_lossy(bytes);
        assert!(
            !text.contains(a.path().to_str().unwrap()),
            "{n} contains the output path"
        );
        assert!(
            !text.contains(env!("CARGO_MANIFEST_DIR")),
            "{n} contains an absolute path"
        );
    }
}

#[test]
fn results_json_has_the_contract_shape() {
    let dir = tempfile::tempdir().unwrap();
    rlsuite(&[
        "run",
        SNAPSHOT_SUITE,
        "--out",
        dir.path().to_str().unwrap(),
        "--quiet",
    ]);
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("results.json")).unwrap()).unwrap();
    assert_eq!(r["suite"], "snapshot");
    assert_eq!(r["seed"], 11);
    assert_eq!(r["rlsuite_version"], env!("CARGO_PKG_VERSION"));
    let exps = r["experiments"].as_array().unwrap();
    assert_eq!(exps.len(), 3);
    let dp = &exps[0]["configs"][0];
    assert_eq!(dp["params"]["algorithm.kind"], "q_value_iteration");
    for k in ["v_start", "sweeps", "avg_reward_per_step"] {
        assert!(dp["dp"][k].is_number(), "dp.{k}");
    }
    assert_eq!(dp["dp"]["q_start"].as_array().unwrap().len(), 4);
    assert_eq!(
        dp["dp"]["avg_reward_per_step_rollouts"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    let td = exps[1]["configs"].as_array().unwrap();
    assert_eq!(td.len(), 4);
    for c in td {
        assert!(c["id"].is_string() && c["label"].is_string());
        assert_eq!(c["repetitions"], 4);
        assert_eq!(c["timesteps"], 2000);
        assert!(c["params"]["algorithm.learning_rate"].is_number());
        assert_eq!(c["params"]["policy.epsilon"], 0.1);
        let m = &c["metrics"];
        for k in ["final_mean", "auc_mean", "episodes_mean"] {
            assert!(m[k].is_number(), "metrics.{k}");
        }
        for k in ["final_ci95", "auc_ci95"] {
            let ci = m[k].as_array().unwrap();
            assert_eq!(ci.len(), 2);
            assert!(ci[0].as_f64().unwrap() <= m[&k.replace("ci95", "mean")].as_f64().unwrap());
        }
        assert!(c.get("dp").is_none_or(|d| d.is_null()));
        // Per-repetition scalars, one per repetition, and no returns for a timestep budget.
        let p = &m["per_repetition"];
        for k in [
            "final",
            "auc",
            "episodes",
            "timesteps",
            "truncated",
            "episode_length",
        ] {
            assert_eq!(p[k].as_array().unwrap().len(), 4, "per_repetition.{k}");
        }
        assert!(m.get("returns").is_none());
    }
    // The ranking compares the best with every other configuration.
    let ranking = &exps[1]["ranking"];
    assert_eq!(ranking["comparisons"].as_array().unwrap().len(), 3);
    assert!(!ranking["tied_for_best"].as_array().unwrap().is_empty());
    // The episode budget: returns, ranked on them.
    let ep = &exps[2];
    assert_eq!(ep["ranking"]["metric"], "return_final_mean");
    for c in ep["configs"].as_array().unwrap() {
        let m = &c["metrics"];
        for k in ["final_mean", "mean"] {
            assert!(m["returns"][k].is_number(), "returns.{k}");
        }
        for k in ["return_final", "return_all"] {
            assert_eq!(m["per_repetition"][k].as_array().unwrap().len(), 4);
        }
    }
    assert_eq!(r["statistics"]["interval"], "bootstrap");
    let checks = r["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 5);
    assert_eq!(checks[0]["passed"], true);
    assert_eq!(checks[1]["passed"], false);
    assert_eq!(checks[2]["passed"], false);
    assert_eq!(checks[3]["passed"], true);
    assert_eq!(checks[4]["passed"], true);
    // Every learning configuration's final tables are evaluated, one value per
    // repetition; the learned-policy figure keeps repetition 1's table with its grid.
    for e in &exps[1..] {
        for c in e["configs"].as_array().unwrap() {
            let l = &c["learned"];
            assert_eq!(l["evaluated"], 4, "{}", c["label"]);
            assert_eq!(
                l["per_repetition"]["reward_per_step"]
                    .as_array()
                    .unwrap()
                    .len(),
                4
            );
        }
    }
    let tables = exps[1]["configs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["learned"]["table"]["layout"].is_object())
        .count();
    assert_eq!(tables, 2, "alpha 0.5 only (the figure's filter)");
}

#[test]
fn verify_accepts_the_real_results_and_rejects_tampered_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    let ok = rlsuite(&["verify", SNAPSHOT_SUITE, "--against", d, "--quiet"]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    // Tamper with one number.
    let path = dir.path().join("results.json");
    let mut r: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    r["experiments"][1]["configs"][0]["metrics"]["final_mean"] = serde_json::json!(0.99);
    std::fs::write(&path, serde_json::to_vec_pretty(&r).unwrap()).unwrap();
    let bad = rlsuite(&["verify", SNAPSHOT_SUITE, "--against", d, "--quiet"]);
    assert_eq!(bad.status.code(), Some(1));
    let out = String::from_utf8_lossy(&bad.stdout);
    assert!(
        out.contains("experiments[1].configs[0].metrics.final_mean"),
        "{out}"
    );
    assert!(out.contains("found 0.99"), "{out}");
    // A missing results file is a usage error.
    let none = tempfile::tempdir().unwrap();
    assert_eq!(
        rlsuite(&[
            "verify",
            SNAPSHOT_SUITE,
            "--against",
            none.path().to_str().unwrap(),
            "--quiet"
        ])
        .status
        .code(),
        Some(2)
    );
}

#[test]
fn report_rerenders_from_results_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    let before = files(dir.path());
    std::fs::remove_file(dir.path().join("report.md")).unwrap();
    std::fs::remove_file(dir.path().join("report.html")).unwrap();
    let o = rlsuite(&["report", d]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        before,
        files(dir.path()),
        "re-rendering reproduces the same files"
    );
    let missing = tempfile::tempdir().unwrap();
    assert_eq!(
        rlsuite(&["report", missing.path().to_str().unwrap()])
            .status
            .code(),
        Some(2)
    );
}

/// Kill -9 in the middle of a run: the previous outputs stay intact, nothing is
/// half-written.
#[test]
fn an_interrupted_run_leaves_the_previous_outputs_intact() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    let before = files(dir.path());
    // A long run into the same folder, killed while it computes.
    let mut child = spawn_long_run(d);
    std::thread::sleep(std::time::Duration::from_millis(700));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run finished before it could be interrupted"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        before,
        files(dir.path()),
        "outputs changed after an interrupted run"
    );
    // Cache entries written before the kill are whole: a rerun accepts or recomputes them.
    let o = rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(before, files(dir.path()));
}

#[test]
fn verify_ignores_how_the_suite_path_is_spelled_and_writes_nothing_when_there_is_nothing_to_compare()
 {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    let dotted = format!("./{SNAPSHOT_SUITE}");
    let ok = rlsuite(&["verify", &dotted, "--against", d, "--quiet"]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    let absolute = format!("{}/{SNAPSHOT_SUITE}", env!("CARGO_MANIFEST_DIR"));
    assert_eq!(
        rlsuite(&["verify", &absolute, "--against", d, "--quiet"])
            .status
            .code(),
        Some(0)
    );
    let empty = tempfile::tempdir().unwrap();
    let o = rlsuite(&[
        "verify",
        SNAPSHOT_SUITE,
        "--against",
        empty.path().to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        std::fs::read_dir(empty.path()).unwrap().count(),
        0,
        "verify wrote into the folder"
    );
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let mut first = spawn_long_run(d);
    std::thread::sleep(std::time::Duration::from_millis(500));
    let second = rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&second.stderr).contains("another rlsuite run is writing into")
    );
    // The lock dies with its process.
    assert_eq!(
        rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"])
            .status
            .code(),
        Some(1)
    );
}

#[test]
fn figures_of_configurations_that_no_longer_exist_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let fresh = dir.path().join("fresh");
    let out = dir.path().join("out");
    let (f, d) = (fresh.to_str().unwrap(), out.to_str().unwrap());
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", f, "--quiet"]);
    // The same suite with one more figure, run first: rlsuite's figures go when a later
    // generation lacks them; the user's files stay.
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(SNAPSHOT_SUITE))
        .unwrap()
        .replace(
            "      - facet: algorithm.learning_rate\n",
            "      - facet: algorithm.learning_rate\n      - facet: algorithm.kind\n",
        );
    let extra = dir.path().join("extra.yaml");
    std::fs::write(&extra, text).unwrap();
    let o = rlsuite(&["run", extra.to_str().unwrap(), "--out", d, "--quiet"]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
    let names = |p: &Path| -> Vec<String> { files(p).into_iter().map(|(n, _)| n).collect() };
    let stale: Vec<String> = names(&out)
        .into_iter()
        .filter(|n| n.starts_with("figures/") && !names(&fresh).contains(n))
        .collect();
    assert!(!stale.is_empty(), "the extra figure was not written");
    std::fs::write(out.join("figures/mine.svg"), "<svg/>").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet", "--force"]);
    for s in &stale {
        assert!(!out.join(s).exists(), "a stale figure survived: {s}");
    }
    assert_eq!(
        std::fs::read(out.join("figures/mine.svg")).unwrap(),
        b"<svg/>"
    );
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    std::fs::remove_file(out.join("figures/mine.svg")).unwrap();
    assert_eq!(files(&fresh), files(&out));
}

/// A fresh clone has the committed reports without rlsuite's manifest (`.rlsuite/` is
/// not tracked): rlsuite knows its own files from `results.json` alone (grade files and
/// feedback pages included), so re-rendering such a folder succeeds and reproduces every
/// committed byte.
#[test]
fn committed_reports_without_a_manifest_are_rlsuites_own_and_rerender_byte_for_byte() {
    for name in ["assignment1", "assignment1_external"] {
        let from = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reports")
            .join(name);
        let d = tempfile::tempdir().unwrap();
        let to = d.path().join(name);
        let committed = crate::common::outputs(&from);
        for (rel, bytes) in &committed {
            let p = to.join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
        let o = crate::common::rlsuite(d.path(), &["report", name]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let again = crate::common::outputs(&to);
        let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        assert_eq!(names(&committed), names(&again), "{name}");
        for ((n, a), (_, b)) in committed.iter().zip(&again) {
            assert!(
                a == b,
                "{name}/{n} differs when re-rendered from results.json"
            );
        }
    }
}
