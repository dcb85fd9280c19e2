//! The runner: determinism across thread counts, the cache (hits, partial reruns after an
//! edit, corrupt entries), and seed stability under edits to other parts of the suite.

use rlsuite::exec::executor::{self, Progress, RunOptions, RunStats};
use rlsuite::suite::{self, LoadOptions};
use std::path::Path;

const SUITE: &str = "\
name: tiny
seed: 7
environments:
  windy: {kind: windy_gridworld}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.25}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 3000
  repetitions: 4
report:
  smoothing: {window: 101}
  points: 50
experiments:
  - id: dp
    algorithm: {kind: q_value_iteration}
  - id: td
    grid:
      algorithm.kind: [q_learning, sarsa]
      algorithm.learning_rate: [0.1, 0.5]
  - id: depth
    algorithm: {kind: n_step_q_learning, n: 3}
    max_episode_length: 200
";

fn plan(text: &str, overrides: &[&str]) -> rlsuite::suite::plan::Plan {
    let opts = LoadOptions {
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        allow_large: false,
    };
    suite::load_plan_from_str("tiny.yaml", text, &opts).unwrap_or_else(|e| panic!("{e}"))
}

fn run(
    plan: &rlsuite::suite::plan::Plan,
    threads: usize,
    cache: Option<&Path>,
) -> (String, RunStats) {
    let opts = RunOptions {
        threads: Some(threads),
        cache: cache.map(Path::to_path_buf),
        fresh: false,
        progress: Progress::Quiet,
    };
    let (results, stats) = executor::execute(plan, &opts).unwrap();
    (serde_json::to_string(&results).unwrap(), stats)
}

#[test]
fn thread_count_does_not_change_a_single_byte() {
    let p = plan(SUITE, &[]);
    let (one, _) = run(&p, 1, None);
    let (two, _) = run(&p, 2, None);
    let (three, _) = run(&p, 3, None);
    assert_eq!(one, two);
    assert_eq!(one, three);
}

#[test]
fn rerun_hits_the_cache_and_an_edit_reruns_only_its_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(SUITE, &[]);
    let (first, s1) = run(&p, 2, Some(dir.path()));
    // 1 DP run + 4 configurations x 4 repetitions + 4 repetitions.
    assert_eq!(s1.runs, 21);
    assert_eq!(s1.computed, 21);
    let (second, s2) = run(&p, 2, Some(dir.path()));
    assert_eq!(s2.computed, 0, "an unchanged suite computes nothing");
    assert_eq!(first, second, "cached outcomes give the same results");

    // Edit one experiment: only its 4 repetitions are recomputed.
    let edited = plan(SUITE, &["experiments[2].algorithm.n=5"]);
    let (_, s3) = run(&edited, 2, Some(dir.path()));
    assert_eq!(s3.computed, 4);

    // More repetitions of one experiment: only the new ones are computed.
    let more = plan(SUITE, &["experiments[2].repetitions=6"]);
    let (_, s4) = run(&more, 2, Some(dir.path()));
    assert_eq!(s4.computed, 2);

    // --fresh ignores the cache.
    let opts = RunOptions {
        threads: Some(2),
        cache: Some(dir.path().to_path_buf()),
        fresh: true,
        progress: Progress::Quiet,
    };
    let (_, s5) = executor::execute(&p, &opts).unwrap();
    assert_eq!(s5.computed, 21);
}

#[test]
fn a_corrupt_cache_entry_is_detected_and_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(SUITE, &[]);
    let (first, _) = run(&p, 2, Some(dir.path()));
    // Corrupt two entries: flip a byte in the payload of two records of the pack.
    let pack = walk(&dir.path().join("packs")).remove(0);
    let (_, records) = rlsuite::exec::pack::open_pack(&pack).unwrap();
    let mut bytes = std::fs::read(&pack).unwrap();
    for r in &records[..2] {
        bytes[(r.1 + u64::from(r.2) / 2) as usize] ^= 0x40;
    }
    std::fs::write(&pack, &bytes).unwrap();
    let (second, s) = run(&p, 2, Some(dir.path()));
    assert_eq!(s.invalid_cache, 2);
    assert_eq!(s.computed, 2);
    assert_eq!(first, second, "recomputed entries give the same results");
    let (_, s) = run(&p, 2, Some(dir.path()));
    assert_eq!(
        (s.invalid_cache, s.computed),
        (0, 0),
        "the recomputed copies are found"
    );
    // A pack cut in the middle of a record: the entries from there on are missing.
    let cut = records[records.len() / 2].1 as usize;
    std::fs::write(&pack, &bytes[..cut]).unwrap();
    let (third, s) = run(&p, 2, Some(dir.path()));
    assert_eq!(first, third);
    assert_eq!(s.invalid_cache, 0);
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Adding, removing or reordering other configurations or experiments never changes a
/// run's numbers.
#[test]
fn seeds_do_not_depend_on_the_rest_of_the_suite() {
    let base = plan(SUITE, &[]);
    // Another experiment first, the grid reordered and extended, another environment.
    let edited_text = SUITE
        .replace(
            "experiments:\n",
            "experiments:\n  - id: extra\n    algorithm: {kind: expected_sarsa}\n",
        )
        .replace(
            "algorithm.kind: [q_learning, sarsa]",
            "algorithm.kind: [sarsa, double_q_learning, q_learning]",
        )
        .replace(
            "algorithm.learning_rate: [0.1, 0.5]",
            "algorithm.learning_rate: [0.5, 0.3, 0.1]",
        )
        .replace(
            "environments:\n",
            "environments:\n  other: {kind: windy_gridworld, wind_probability: 1.0}\n",
        );
    let edited = plan(&edited_text, &[]);
    let td = |p: &rlsuite::suite::plan::Plan| {
        p.experiments.iter().find(|e| e.id == "td").unwrap().clone()
    };
    let (a, b) = (td(&base), td(&edited));
    assert_ne!(a.configs.len(), b.configs.len());
    let mut matched = 0;
    for ca in &a.configs {
        let cb = b
            .configs
            .iter()
            .find(|c| c.label == ca.label)
            .expect("the configuration still exists");
        assert_eq!(ca.id, cb.id, "config ids are stable");
        for rep in 0..ca.repetitions {
            let oa = executor::run_repetition(7, "td", ca, rep);
            let ob = executor::run_repetition(7, "td", cb, rep);
            assert_eq!(oa, ob, "{} rep {rep}", ca.label);
        }
        matched += 1;
    }
    assert_eq!(matched, 4);
    // And a different suite seed does change them.
    let ca = &a.configs[0];
    assert_ne!(
        executor::run_repetition(7, "td", ca, 0),
        executor::run_repetition(8, "td", ca, 0)
    );
}
