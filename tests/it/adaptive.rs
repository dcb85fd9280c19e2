//! Repetitions decided by the evidence (`tests/suites/adaptive.yaml`, the ch2 suite's
//! `testbed_adaptive`): the batches are the configurations' own first repetitions (the
//! same seeds as a fixed count would run), each look's p-values are the paired t-tests
//! of the values so far, the decisions follow the book's order, and the outputs are
//! byte-identical on 1 and 2 threads, from the cache, and from shards run pass after
//! pass and merged; `status` and `--merge` say what a cache lacks; `--set repetitions=N`
//! replaces the design with N fixed repetitions.

use crate::common;

use common::{execute, outputs, rlsuite};
use rlsuite::analysis::stats;
use rlsuite::exec::executor::{self, Progress, RunOptions, run_repetition};
use rlsuite::run::outcome::Outcome;
use rlsuite::suite::plan::Plan;
use rlsuite::suite::{self, LoadOptions};
use std::path::Path;

const SUITE: &str = "tests/suites/adaptive.yaml";

fn plan() -> Plan {
    suite::load_plan(SUITE, &LoadOptions::default()).unwrap()
}

/// The id of the experiment's configuration with `policy.epsilon = eps`.
fn id_of(e: &rlsuite::analysis::ExperimentResult, eps: f64) -> String {
    e.configs
        .iter()
        .find(|c| c.params["policy.epsilon"] == serde_json::json!(eps))
        .unwrap()
        .id
        .clone()
}

#[test]
fn batches_are_the_first_repetitions_and_looks_are_paired_tests_of_them() {
    let plan = plan();
    let r = execute(&plan, 2);
    let e = &r.experiments[0];
    let a = e.adaptive.as_ref().expect("an adaptive record");
    assert_eq!(
        (a.min, a.max, a.batch, a.metric.as_str()),
        (20, 400, 20, "auc_mean")
    );
    // Every repetition a configuration ran is the one a fixed count runs: its numbers
    // are those of an independent recomputation of that repetition.
    let pe = &plan.experiments[0];
    for (c, rc) in e.configs.iter().zip(&pe.configs) {
        let aucs = &c.metrics.as_ref().unwrap().per_repetition.auc;
        assert_eq!(aucs.len() as u32, c.repetitions);
        for rep in [0, c.repetitions - 1] {
            let Outcome::Learning(l) = run_repetition(plan.suite.seed, &pe.id, rc, rep) else {
                panic!("a learning outcome");
            };
            let mean = l.rewards.iter().sum::<f64>() / l.rewards.len() as f64;
            assert!((mean - aucs[rep as usize]).abs() < 1e-12, "{}", c.label);
        }
    }
    // Each look's p of a pair is the paired t-test (shared problems) on the first n
    // repetitions of both, and a decided pair met its step-down level.
    let values = |id: &str, n: u32| {
        let c = e.configs.iter().find(|c| c.id == id).unwrap();
        c.metrics.as_ref().unwrap().per_repetition.auc[..n as usize].to_vec()
    };
    let mut checked = 0;
    for look in &a.looks {
        for t in &look.tests {
            assert_eq!(t.test, "paired");
            let want = stats::paired_test(
                &values(&t.a, look.repetitions),
                &values(&t.b, look.repetitions),
            )
            .unwrap()
            .p_value;
            assert_eq!(t.p, Some(want));
            if t.decided {
                assert!(want <= t.threshold.unwrap());
            }
            checked += 1;
        }
    }
    assert!(checked >= 3, "{checked}");
    // The budget of every look sums to alpha, and the looks are every 20 repetitions.
    let spent: f64 = a.looks.iter().map(|l| l.budget).sum();
    assert!(spent <= a.alpha + 1e-15, "{spent}");
    for (k, l) in a.looks.iter().enumerate() {
        assert_eq!(l.repetitions, 20 + 20 * k as u32);
    }
    // The book's order at 500 steps: epsilon 0.1 ahead of both others, told apart early;
    // the greedy method and epsilon 0.01 are close (0.01 has barely explored yet).
    let id = |eps: f64| id_of(e, eps);
    let (g, s, l) = (id(0.0), id(0.01), id(0.1));
    let pair = |x: &str, y: &str| a.pairs.iter().find(|p| p.a == x && p.b == y).unwrap();
    for (x, y) in [(&g, &l), (&s, &l)] {
        let p = pair(x, y);
        assert_eq!(
            (p.outcome.as_str(), p.better.as_deref()),
            ("different", Some(l.as_str()))
        );
        assert!(p.repetitions < 400, "{p:?}");
    }
    let stop = |x: &str| a.configs.iter().find(|c| c.id == x).unwrap();
    assert_eq!(stop(&l).reason, "decided");
    assert!(stop(&l).repetitions < 400);
    // The ranking ranks every learner and compares the best with both others, though
    // their counts differ (they stopped by their tests).
    let ranking = e.ranking.as_ref().unwrap();
    assert_eq!(ranking.comparisons.len(), 2);
    assert!(
        !ranking.criterion.contains("fewer"),
        "{}",
        ranking.criterion
    );
    // A configuration's repetitions are those of its last look.
    for c in &e.configs {
        assert_eq!(c.repetitions, stop(&c.id).repetitions);
    }
}

#[test]
fn adaptive_runs_are_byte_identical_on_any_thread_count_and_from_the_cache() {
    let plan = plan();
    let one = serde_json::to_string(&execute(&plan, 1)).unwrap();
    let two = serde_json::to_string(&execute(&plan, 2)).unwrap();
    assert_eq!(one, two);
    let d = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        threads: Some(2),
        cache: Some(d.path().join("cache")),
        fresh: false,
        progress: Progress::Quiet,
    };
    let (first, s1) = executor::execute(&plan, &opts).unwrap();
    let (again, s2) = executor::execute(&plan, &opts).unwrap();
    assert_eq!(serde_json::to_string(&first).unwrap(), one);
    assert_eq!(serde_json::to_string(&again).unwrap(), one);
    assert_eq!((s1.computed, s2.computed), (s1.runs, 0));
}

fn suite_dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join(SUITE),
        d.path().join("s.yaml"),
    )
    .unwrap();
    d
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// One pass of the three shard commands.
fn shard_pass(p: &Path) {
    for i in 0..3 {
        let shard = format!("{i}/3");
        let o = rlsuite(p, &["run", "s.yaml", "--shard", &shard, "--cache", "c"]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
}

#[test]
fn shards_compute_the_batches_pass_after_pass_and_merge_to_the_single_run() {
    let d = suite_dir();
    let p = d.path();
    let o = rlsuite(p, &["run", "s.yaml", "--out", "single", "--threads", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // The emitted commands run the shards once per look (20 here), then merge.
    let o = rlsuite(
        p,
        &[
            "plan", "s.yaml", "--emit", "parallel", "--shards", "3", "--cache", "c",
        ],
    );
    assert_eq!(
        text(&o).matches("parallel --halt").count(),
        20,
        "{}",
        text(&o)
    );
    // One pass: the first batch is in, the second is missing, and the merge refuses.
    shard_pass(p);
    let o = rlsuite(p, &["status", "s.yaml", "--cache", "c"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o).contains("batch 2:"), "{}", text(&o));
    assert!(text(&o).contains("--shard 0/3"), "{}", text(&o));
    let o = rlsuite(
        p,
        &[
            "run", "s.yaml", "--merge", "3", "--cache", "c", "--out", "merged",
        ],
    );
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o).contains("cannot merge"), "{}", text(&o));
    assert!(!p.join("merged/results.json").exists());
    // More passes until the status is complete (at most one per look).
    let mut passes = 1;
    while rlsuite(p, &["status", "s.yaml", "--cache", "c"])
        .status
        .code()
        != Some(0)
    {
        assert!(passes < 20, "not complete after {passes} passes");
        shard_pass(p);
        passes += 1;
    }
    let o = rlsuite(
        p,
        &[
            "run", "s.yaml", "--merge", "3", "--cache", "c", "--out", "merged",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("0 computed"), "{}", text(&o));
    assert_eq!(outputs(&p.join("single")), outputs(&p.join("merged")));
}

#[test]
fn the_report_says_how_many_repetitions_each_configuration_needed() {
    let d = suite_dir();
    let o = rlsuite(d.path(), &["run", "s.yaml", "--out", "out"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let md = std::fs::read_to_string(d.path().join("out/report.md")).unwrap();
    let html = std::fs::read_to_string(d.path().join("out/report.html")).unwrap();
    for doc in [&md, &html] {
        assert!(doc.contains("Repetitions decided by the evidence"), "{doc}");
        assert!(doc.contains("every comparison decided"), "{doc}");
        assert!(doc.contains("reached the most repetitions"), "{doc}");
        assert!(doc.contains("not shown different"), "{doc}");
    }
    // The plan names the design.
    let o = rlsuite(d.path(), &["plan", "s.yaml"]);
    assert!(
        text(&o).contains("adaptive: 20 repetitions of each, then 20 more"),
        "{}",
        text(&o)
    );
}

#[test]
fn set_repetitions_replaces_the_design_with_fixed_repetitions() {
    let d = suite_dir();
    let o = rlsuite(
        d.path(),
        &["run", "s.yaml", "--out", "out", "--set", "repetitions=3"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains("replaces the adaptive repetitions"),
        "{}",
        text(&o)
    );
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("out/results.json")).unwrap()).unwrap();
    let e = &r["experiments"][0];
    assert!(e.get("adaptive").is_none());
    for c in e["configs"].as_array().unwrap() {
        assert_eq!(c["repetitions"], 3);
    }
}

/// The error guarantee end to end: on the 10-armed testbed the discount does not matter
/// (every episode is one step), so three configurations differing only in `gamma` are
/// truly equal, with their own seeds on shared problems. Over 200 suite seeds, the
/// procedure declares some pair of them different in at most about alpha of the runs.
#[test]
fn truly_equal_configurations_are_told_apart_in_at_most_alpha_of_suite_runs() {
    let trials = 200;
    let mut false_alarms = 0;
    let mut looks = 0;
    for seed in 0..trials {
        let text = format!(
            "name: equal\nseed: {seed}\nenvironments:\n  testbed: {{ kind: bandit, arms: 10, seed: {seed}, per_repetition: true }}\ndefaults:\n  environment: testbed\n  algorithm: {{ kind: q_learning, learning_rate: sample_average, gamma: 1.0 }}\n  policy: {{ kind: epsilon_greedy, epsilon: 0.1 }}\n  timesteps: 50\nreport:\n  smoothing: {{ method: none }}\n  points: 10\nexperiments:\n  - id: equal\n    adaptive: {{ min: 5, max: 60, batch: 5, metric: auc_mean }}\n    grid:\n      algorithm.gamma: [0.0, 0.5, 1.0]\n"
        );
        let plan = suite::load_plan_from_str("equal.yaml", &text, &LoadOptions::default()).unwrap();
        let r = execute(&plan, 2);
        let a = r.experiments[0].adaptive.as_ref().unwrap();
        looks += a.looks.len();
        false_alarms += usize::from(a.pairs.iter().any(|p| p.outcome == "different"));
    }
    // Every run went to the last look unless it (falsely) decided: 12 looks.
    assert!(looks >= trials as usize * 10, "{looks}");
    let rate = false_alarms as f64 / trials as f64;
    eprintln!("{false_alarms} of {trials} suite runs declared a difference");
    let bound = 0.05 + 3.0 * (0.05f64 * 0.95 / trials as f64).sqrt();
    assert!(
        rate <= bound,
        "{false_alarms} of {trials} runs declared a difference"
    );
}

/// The committed suite's adaptive experiment (`suites/sutton_barto_ch2.yaml`,
/// `testbed_adaptive`): Figure 2.2's order decided with far fewer than 2000 problems
/// each, by paired tests, the same on 1 and 2 threads.
#[test]
fn the_ch2_suite_decides_figure_2_2_with_fewer_repetitions() {
    let mut plan =
        suite::load_plan("suites/sutton_barto_ch2.yaml", &LoadOptions::default()).unwrap();
    plan.experiments.retain(|e| e.id == "testbed_adaptive");
    let one = execute(&plan, 1);
    let two = execute(&plan, 2);
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    let e = &one.experiments[0];
    let a = e.adaptive.as_ref().unwrap();
    let id = |eps: f64| id_of(e, eps);
    let (g, s, l) = (id(0.0), id(0.01), id(0.1));
    for (x, y, better) in [(&g, &s, &s), (&g, &l, &l), (&s, &l, &l)] {
        let p = a
            .pairs
            .iter()
            .find(|p| (&p.a, &p.b) == (x, y) || (&p.a, &p.b) == (y, x))
            .unwrap();
        assert_eq!(p.outcome, "different", "{p:?}");
        assert_eq!(p.better.as_ref(), Some(better), "{p:?}");
    }
    assert!(
        a.looks
            .iter()
            .all(|l| l.tests.iter().all(|t| t.test == "paired"))
    );
    for c in &a.configs {
        assert_eq!(c.reason, "decided");
        assert!(c.repetitions <= 500, "{c:?}");
    }
}
