//! Tune, then evaluate (`tests/suites/evaluate.yaml`): the selection is the ranking's
//! best (or the argmax of another `select_by`); the evaluation repetitions' seeds and
//! cache keys are disjoint from every tuning repetition's and their numbers are those of
//! an independent recomputation; outputs are byte-identical on 1 and 2 threads and from
//! the cache; sharded runs compute the stage in a second pass, `status` and `--merge`
//! say what is missing, and the merge gives the single run's bytes; the report's
//! Evaluation section is snapshotted.

use crate::common;

use common::{execute, outputs, rlsuite};
use rlsuite::analysis::evaluation;
use rlsuite::exec::executor::run_repetition;
use rlsuite::exec::shard;
use rlsuite::run::outcome::Outcome;
use rlsuite::suite::evaluate::evaluation_config;
use rlsuite::suite::plan::Plan;
use rlsuite::suite::{self, LoadOptions};
use std::collections::HashSet;
use std::path::Path;
use std::process::{Command, Output};

const SUITE: &str = "tests/suites/evaluate.yaml";

fn plan() -> Plan {
    suite::load_plan(SUITE, &LoadOptions::default()).unwrap()
}

fn suite_dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(SUITE))
        .unwrap()
        .replace("../../suites/schema.json", "schema.json");
    std::fs::write(d.path().join("s.yaml"), text).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_selection_is_the_rankings_best_and_runs_on_fresh_seeds() {
    let plan = plan();
    let results = execute(&plan, 2);
    for (pe, e) in plan.experiments.iter().zip(&results.experiments) {
        let spec = pe.evaluate.as_ref().expect("every experiment evaluates");
        let ev = e.evaluation.as_ref().expect("an evaluation");
        let ranking = e.ranking.as_ref().unwrap();
        let selected = ev.selected.as_deref().unwrap();
        // select_by is the ranked metric in `tune` and `episodic`: the ranking's best.
        if spec.select_by == ranking.metric {
            assert_eq!(selected, ranking.best, "{}", e.id);
        }
        // In every case: the highest select_by among those with the most repetitions.
        let most = e.configs.iter().map(|c| c.repetitions).max().unwrap();
        let best = e
            .configs
            .iter()
            .filter(|c| c.repetitions == most)
            .map(|c| rlsuite::analysis::checks::metric(c, &spec.select_by).unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        let sel = e.configs.iter().find(|c| c.id == selected).unwrap();
        assert_eq!(sel.repetitions, most);
        assert_eq!(ev.tuning_value, Some(best));
        let fresh = ev.result.as_ref().unwrap();
        assert_eq!(fresh.repetitions, spec.repetitions);
        assert_eq!(fresh.id, sel.id);
        let m = fresh.metrics.as_ref().unwrap();
        assert!(m.final_ci95.is_some(), "intervals on the fresh repetitions");
        assert_eq!(
            ev.evaluation_value,
            rlsuite::analysis::checks::metric(fresh, &spec.select_by)
        );

        // The fresh repetitions are an independent recomputation with evaluation seeds,
        // not tuning repetitions: none of their values is a tuning repetition's.
        let rc = pe.configs.iter().find(|c| c.id == selected).unwrap();
        let ec = evaluation_config(rc, spec.repetitions);
        for (r, &f) in m.per_repetition.final_.iter().enumerate() {
            let Outcome::Learning(o) = run_repetition(plan.suite.seed, &pe.id, &ec, r as u32)
            else {
                panic!("a learning outcome");
            };
            let mut x = vec![0.0; o.rewards.len() as usize];
            o.rewards.decode_into(&mut x);
            let k = ((plan.report.final_fraction * x.len() as f64).round() as usize).max(1);
            let tail = x[x.len() - k..].iter().sum::<f64>() / k as f64;
            assert!(
                (tail - f).abs() < 1e-9,
                "{} repetition {r}: {tail} vs {f}",
                e.id
            );
            let Outcome::Learning(t) = run_repetition(plan.suite.seed, &pe.id, rc, r as u32) else {
                panic!("a learning outcome");
            };
            assert_ne!(o.rewards.0, t.rewards.0, "{} repetition {r}", e.id);
        }
        let tuning_finals = &sel.metrics.as_ref().unwrap().per_repetition.final_;
        let n = tuning_finals.len().min(m.per_repetition.final_.len());
        assert_ne!(&m.per_repetition.final_[..n], &tuning_finals[..n]);
    }
    // The single configuration's evaluation says nothing was selected.
    let single = results
        .experiments
        .iter()
        .find(|e| e.id == "single")
        .unwrap();
    assert_eq!(single.evaluation.as_ref().unwrap().candidates, 1);
}

#[test]
fn evaluation_seeds_and_cache_keys_are_disjoint_from_every_tuning_ones() {
    let plan = plan();
    let mut tuning_seeds = HashSet::new();
    for e in &plan.experiments {
        for c in &e.configs {
            for r in 0..c.repetitions {
                tuning_seeds.insert(c.seed(plan.suite.seed, &e.id, r));
            }
        }
    }
    let tuning_keys: HashSet<String> = shard::units(&plan).into_iter().map(|u| u.key).collect();
    // Whatever the selection: every configuration's possible evaluation repetitions.
    let mut n = 0;
    for e in &plan.experiments {
        let reps = e.evaluate.as_ref().unwrap().repetitions;
        for c in &e.configs {
            let ec = evaluation_config(c, reps);
            for r in 0..reps {
                assert!(!tuning_seeds.contains(&ec.seed(plan.suite.seed, &e.id, r)));
                n += 1;
            }
        }
    }
    assert!(n > 30);
    let keys = rlsuite::exec::evaluate::possible_keys(&plan);
    assert_eq!(keys.len(), n);
    assert!(keys.iter().all(|k| !tuning_keys.contains(k)));
    // A stage plan's units are those keys.
    let results = execute(&plan, 1);
    let tuning: Vec<Vec<_>> = results
        .experiments
        .iter()
        .map(|e| e.configs.clone())
        .collect();
    let stage = rlsuite::exec::evaluate::stage_plan(&plan, &tuning, |_| true);
    assert_eq!(stage.experiments.len(), 3);
    for u in shard::units(&stage) {
        assert!(keys.contains(&u.key));
    }
    // The selection on the assembled results is the one the stage ran.
    for (pe, e) in plan.experiments.iter().zip(&results.experiments) {
        let k = evaluation::select(&e.configs, &pe.evaluate.as_ref().unwrap().select_by).unwrap();
        let s = stage.experiments.iter().find(|s| s.id == e.id).unwrap();
        assert_eq!(s.configs[0].id, e.configs[k].id);
    }
}

#[test]
fn outputs_are_identical_on_one_and_two_threads_and_from_the_cache() {
    let d = suite_dir();
    let one = rlsuite(
        d.path(),
        &["run", "s.yaml", "--quiet", "--threads", "1", "--out", "one"],
    );
    assert_eq!(one.status.code(), Some(0), "{}", stderr(&one));
    let two = rlsuite(
        d.path(),
        &["run", "s.yaml", "--quiet", "--threads", "2", "--out", "two"],
    );
    assert_eq!(two.status.code(), Some(0), "{}", stderr(&two));
    assert_eq!(
        outputs(&d.path().join("one")),
        outputs(&d.path().join("two"))
    );
    // Rerun from the cache: nothing computed, evaluation included, same bytes.
    let again = rlsuite(
        d.path(),
        &["run", "s.yaml", "--quiet", "--threads", "2", "--out", "two"],
    );
    assert_eq!(again.status.code(), Some(0), "{}", stderr(&again));
    assert!(stderr(&again).contains("(0 computed"), "{}", stderr(&again));
    assert_eq!(
        outputs(&d.path().join("one")),
        outputs(&d.path().join("two"))
    );
    // The evaluation repetitions are counted in the runs: 30 tuning (6 of them shared
    // between the 2- and 4-repetition configurations) + 14 evaluation.
    assert!(
        stderr(&one).starts_with("44 runs (38 computed"),
        "{}",
        stderr(&one)
    );
}

#[test]
fn shards_compute_the_evaluation_in_a_second_pass_and_merge_to_the_single_run() {
    let d = suite_dir();
    let single = rlsuite(d.path(), &["run", "s.yaml", "--quiet", "--out", "single"]);
    assert_eq!(single.status.code(), Some(0), "{}", stderr(&single));

    let shard = |i: &str| {
        let o = rlsuite(
            d.path(),
            &["run", "s.yaml", "--quiet", "--shard", i, "--cache", "c"],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        stderr(&o)
    };
    let status = || rlsuite(d.path(), &["status", "s.yaml", "--cache", "c"]);
    let merge = || {
        rlsuite(
            d.path(),
            &[
                "run", "s.yaml", "--quiet", "--cache", "c", "--merge", "2", "--out", "merged",
            ],
        )
    };

    // Shard 0 alone: the tuning is incomplete, so every stage waits.
    let s0 = shard("0/2");
    assert!(s0.contains("the evaluation stage of `tune` waits"), "{s0}");
    let st = status();
    assert_eq!(st.status.code(), Some(1));
    assert!(
        stdout(&st).contains("evaluation stages (tune, then evaluate):"),
        "{}",
        stdout(&st)
    );
    assert!(
        stdout(&st).contains("  tune      pending: 6 tuning repetitions are not in the cache"),
        "{}",
        stdout(&st)
    );
    let m = merge();
    assert_eq!(m.status.code(), Some(1));
    assert!(stderr(&m).contains("missing: shard 1/2"), "{}", stderr(&m));
    assert!(stderr(&m).contains("pending:"), "{}", stderr(&m));
    assert!(!d.path().join("merged/results.json").exists());

    // Shard 1 finds every tuning repetition cached: it computes its evaluation share.
    let s1 = shard("1/2");
    assert!(!s1.contains("waits"), "{s1}");
    let st = status();
    assert_eq!(st.status.code(), Some(1));
    let text = stdout(&st);
    assert!(
        text.contains("evaluation repetitions of the selected"),
        "{text}"
    );
    assert!(text.contains("missing: shard 0/2 ("), "{text}");
    assert!(!text.contains("missing: shard 1/2"), "{text}");
    let m = merge();
    assert_eq!(m.status.code(), Some(1));
    assert!(
        stderr(&m).contains("evaluation repetitions are missing"),
        "{}",
        stderr(&m)
    );
    assert!(stderr(&m).contains("--shard 0/2"), "{}", stderr(&m));

    // Shard 0 again: its evaluation share; then the merge gives the single run's bytes.
    let s0 = shard("0/2");
    assert!(!s0.contains("waits"), "{s0}");
    assert_eq!(status().status.code(), Some(0), "{}", stdout(&status()));
    let m = merge();
    assert_eq!(m.status.code(), Some(0), "{}", stderr(&m));
    assert!(stderr(&m).contains("(0 computed"), "{}", stderr(&m));
    assert_eq!(
        outputs(&d.path().join("single")),
        outputs(&d.path().join("merged"))
    );

    // Pruning keeps the evaluation entries.
    let p = rlsuite(d.path(), &["cache", "prune", "s.yaml", "--cache", "c"]);
    assert_eq!(p.status.code(), Some(0), "{}", stderr(&p));
    assert!(stdout(&p).contains(": 0 entries"), "{}", stdout(&p));
}

#[test]
fn emitted_scripts_run_the_shards_twice_before_the_merge() {
    let d = suite_dir();
    let o = rlsuite(
        d.path(),
        &[
            "plan", "s.yaml", "--emit", "parallel", "--shards", "3", "--cache", "c",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.matches("parallel --halt").count(), 2, "{text}");
    assert!(text.trim_end().ends_with("--merge 3"), "{text}");
    let o = rlsuite(
        d.path(),
        &[
            "plan", "s.yaml", "--emit", "slurm", "--shards", "3", "--cache", "c",
        ],
    );
    let text = stdout(&o);
    assert_eq!(text.matches("--array=0-2").count(), 2, "{text}");
    assert!(
        text.contains("-pass2 --array=0-2 --dependency=afterok:$array"),
        "{text}"
    );
}

/// A stand-in for `sbatch`: runs the job script from stdin at once, every task of an
/// `--array=0-N` in turn with the Slurm variables set (dependencies hold by order).
const FAKE_SBATCH: &str = r#"#!/usr/bin/env bash
set -euo pipefail
array=""
for a in "$@"; do
  case "$a" in --array=*) array="${a#--array=}" ;; esac
done
script=$(mktemp)
cat > "$script"
if [ -n "$array" ]; then
  last="${array#0-}"
  for i in $(seq 0 "$last"); do
    SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=$((last + 1)) bash "$script" >> sbatch.log 2>&1
  done
else
  bash "$script" >> sbatch.log 2>&1
fi
echo "$RANDOM"
"#;

#[test]
fn the_emitted_slurm_script_runs_both_passes_and_merges_to_the_single_run() {
    use std::os::unix::fs::PermissionsExt;
    let d = suite_dir();
    let single = rlsuite(d.path(), &["run", "s.yaml", "--quiet", "--out", "single"]);
    assert_eq!(single.status.code(), Some(0), "{}", stderr(&single));
    let bin = d.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    std::fs::write(bin.join("sbatch"), FAKE_SBATCH).unwrap();
    std::fs::set_permissions(bin.join("sbatch"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let script = rlsuite(
        d.path(),
        &[
            "plan", "s.yaml", "--emit", "slurm", "--shards", "3", "--cache", "c", "--out", "merged",
        ],
    );
    std::fs::write(d.path().join("submit.sh"), stdout(&script)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new("bash")
        .arg("submit.sh")
        .current_dir(d.path())
        .env("PATH", path)
        .env("RLSUITE", env!("CARGO_BIN_EXE_rlsuite"))
        .output()
        .unwrap();
    let log = std::fs::read_to_string(d.path().join("sbatch.log")).unwrap_or_default();
    assert!(out.status.success(), "{}\n{log}", stderr(&out));
    assert_eq!(
        outputs(&d.path().join("single")),
        outputs(&d.path().join("merged")),
        "{log}"
    );
}

/// The section of `md` from the heading `### Evaluation` to the next `### `.
fn evaluation_sections(md: &str) -> String {
    let mut out = String::new();
    let mut inside = false;
    for line in md.lines() {
        if line.starts_with("### ") {
            inside = line == "### Evaluation";
        }
        if line.starts_with("## ") {
            out.push_str(line);
            out.push('\n');
            inside = false;
        }
        if inside {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[test]
fn evaluation_section_snapshot() {
    let d = suite_dir();
    let o = rlsuite(d.path(), &["run", "s.yaml", "--quiet", "--out", "r"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let md = std::fs::read_to_string(d.path().join("r/report.md")).unwrap();
    insta::assert_snapshot!("evaluation_md", evaluation_sections(&md));
    let html = std::fs::read_to_string(d.path().join("r/report.html")).unwrap();
    assert_eq!(html.matches("<h3>Evaluation</h3>").count(), 3);
    assert!(html.contains("optimistically biased"));
    // Each Evaluation section draws the selected configuration on both sets of
    // repetitions; with a single candidate nothing was "selected on" the tuning ones.
    for (id, tuning, fresh, selected) in [
        ("tune", 4, 6, true),
        ("episodic", 4, 5, true),
        ("single", 4, 3, false),
    ] {
        let svg = std::fs::read_to_string(d.path().join(format!("r/figures/{id}-evaluation.svg")))
            .unwrap();
        let t = format!("tuning: {tuning} repetitions");
        assert!(svg.contains(&t), "{id}");
        assert_eq!(svg.contains("(selected on these)"), selected, "{id}");
        assert!(
            svg.contains(&format!("evaluation: {fresh} fresh repetitions")),
            "{id}"
        );
        assert!(
            html.contains(&t),
            "the figure is inlined in report.html: {id}"
        );
    }
    assert!(md.contains("(figures/episodic-evaluation.svg)"));
    // results.json: the evaluation of each experiment, curves left out of the snapshot.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("r/results.json")).unwrap())
            .unwrap();
    let mut evs: Vec<serde_json::Value> = json["experiments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["evaluation"].clone())
        .collect();
    for ev in &mut evs {
        let curves = ev["result"]["curves"].take();
        assert!(!curves.as_array().unwrap().is_empty());
    }
    insta::assert_json_snapshot!("evaluation_json", evs);
}

#[test]
fn a_check_of_the_evaluation_stage_reads_the_fresh_repetitions() {
    let plan = plan();
    let results = execute(&plan, 2);
    let e = &results.experiments[0];
    let ev = e.evaluation.as_ref().unwrap();
    let fresh = ev.result.as_ref().unwrap();
    let v = rlsuite::analysis::checks::metric(fresh, "final_mean").unwrap();
    // The tuning figure of the same configuration is another number (optimistic here).
    assert_ne!(ev.tuning_value, Some(v));
    let check = |above: f64| -> rlsuite::suite::model::CheckSpec {
        serde_json::from_value(serde_json::json!({
            "name": "the tuned learning rate holds up",
            "experiment": "tune",
            "stage": "evaluation",
            "metric": "final_mean",
            "above": above,
        }))
        .unwrap()
    };
    let r = rlsuite::analysis::checks::evaluate(
        &[check(v - 1e-9), check(v + 1e-9)],
        &results.experiments,
        false,
    );
    assert!(r[0].passed && !r[1].passed, "{r:?}");
    for c in &r {
        assert!(
            c.detail.starts_with(&format!(
                "evaluation of {} (selected by final_mean) on 6 fresh repetitions; final_mean = ",
                ev.label
            )),
            "{c:?}"
        );
        assert!(c.agent.is_none());
    }
}

#[test]
fn a_check_of_the_evaluation_stage_needs_one_and_takes_no_selector() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(SUITE))
        .unwrap()
        .replace(
            "  - id: single\n",
            "  - id: plain\n    title: \"No evaluation\"\n  - id: single\n",
        )
        + "checks:
  - name: on a stage that does not exist
    experiment: plain
    stage: evaluation
    metric: final_mean
    above: 0
  - name: with a selector
    experiment: tune
    stage: evaluation
    config: { algorithm.learning_rate: 0.2 }
    metric: sweeps
    above: 0
";
    let e = suite::load_plan_from_str("s.yaml", &text, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    for want in [
        "checks[0].stage",
        "experiment `plain` has no `evaluate` stage",
        "checks[1].config",
        "`config` does not apply to a check of the evaluation stage",
        "checks[1].metric",
        "`sweeps` is a Q-value iteration metric, but the evaluation stage learns",
    ] {
        assert!(e.contains(want), "missing {want:?} in:\n{e}");
    }
}
