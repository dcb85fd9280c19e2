//! Summaries across environments: the stratified bootstrap approaches scipy's
//! (`scipy.stats.bootstrap` with one sample per environment, `paired=False`; fixtures
//! computed offline); an experiment run in several environments gets one aggregate per
//! setting, whose values are those of its configurations, deterministic and in the report.

use crate::common;

use common::{float_rows, floats};
use rlsuite::analysis::aggregate::{self, mean_of_means, pooled_iqm};
use rlsuite::analysis::bootstrap;
use rlsuite::exec::executor::{self, Progress, RunOptions};
use rlsuite::suite::{self, LoadOptions};

#[test]
fn stratified_bootstrap_matches_scipy() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/aggregates.json"),
    )
    .unwrap();
    let f: serde_json::Value = serde_json::from_str(&text).unwrap();
    for case in f["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let groups: Vec<Vec<f64>> = float_rows(&case["groups"]);
        let refs: Vec<&[f64]> = groups.iter().map(Vec::as_slice).collect();
        for (stat, which) in [
            (mean_of_means as fn(&[Vec<f64>]) -> f64, "mean"),
            (pooled_iqm as fn(&[Vec<f64>]) -> f64, "iqm"),
        ] {
            let want = &case[which];
            assert!((stat(&groups) - want["value"].as_f64().unwrap()).abs() < 1e-12);
            let got = aggregate::stratified_interval(&refs, 1, name, 20000, stat).unwrap();
            let iv = floats(&want["interval_200000"]);
            let se = want["standard_error_200000"].as_f64().unwrap();
            for k in 0..2 {
                assert!(
                    (got[k] - iv[k]).abs() < 0.2 * se,
                    "{name} {which}: {got:?} against scipy {iv:?} (se {se})"
                );
            }
        }
    }
}

#[test]
fn each_environment_is_resampled_on_its_own() {
    // Two groups of constants: every stratified resample keeps each group's value, so
    // the mean of means is exact; a pooled (unstratified) bootstrap would not be.
    let a = [1.0; 5];
    let b = [3.0; 2];
    let mut rng = bootstrap::generator(1, "x");
    let d = aggregate::stratified_distribution(&[&a, &b], 200, &mut rng, mean_of_means);
    assert!(d.iter().all(|&v| v == 2.0));
    assert_eq!(
        aggregate::stratified_interval(&[&a, &b], 1, "x", 200, mean_of_means),
        Some([2.0, 2.0])
    );
    assert_eq!(
        aggregate::stratified_interval(&[&a, &[3.0]], 1, "x", 200, mean_of_means),
        None
    );
}

const SUITE: &str = "\
name: across
seed: 9
environments:
  narrow: {kind: grid_map, rows: ['....', 'SCCG'], step_reward: -1, goal_reward: 10, cliff_reward: -20}
  wide: {kind: grid_map, rows: ['......', 'SCCCCG'], step_reward: -1, goal_reward: 10, cliff_reward: -20}
defaults:
  algorithm: {kind: q_learning, learning_rate: 0.5, gamma: 0.95}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  timesteps: 600
  repetitions: 5
report:
  smoothing: {method: none}
  points: 20
  statistics: {resamples: 500}
experiments:
  - id: tasks
    grid:
      environment: [narrow, wide]
      algorithm.kind: [q_learning, sarsa]
      repetitions: [2, 5]
  - id: one
    environment: narrow
";

#[test]
fn an_experiment_in_several_environments_gets_one_aggregate_per_setting() {
    let plan = suite::load_plan_from_str("across.yaml", SUITE, &LoadOptions::default()).unwrap();
    let run = |threads| {
        let opts = RunOptions {
            threads: Some(threads),
            cache: None,
            fresh: true,
            progress: Progress::Quiet,
        };
        executor::execute(&plan, &opts).unwrap().0
    };
    let r = run(2);
    assert_eq!(r, run(1));
    let e = &r.experiments[0];
    // Settings: (q_learning, sarsa) x (2, 5 repetitions), each over narrow and wide.
    assert_eq!(e.aggregates.len(), 4);
    assert!(r.experiments[1].aggregates.is_empty());
    for a in &e.aggregates {
        assert_eq!(a.environments, vec!["narrow", "wide"]);
        assert_eq!(a.metric, "final_mean");
        let members: Vec<_> = a
            .configs
            .iter()
            .map(|id| e.configs.iter().find(|c| c.id == *id).unwrap())
            .collect();
        let means: Vec<f64> = members
            .iter()
            .map(|c| c.metrics.as_ref().unwrap().final_mean)
            .collect();
        assert!((a.mean - (means[0] + means[1]) / 2.0).abs() < 1e-12);
        let k = members[0].params.get("algorithm.kind");
        assert!(members.iter().all(|c| c.params.get("algorithm.kind") == k));
        assert_eq!(a.params.get("algorithm.kind"), k);
        let [lo, hi] = a.mean_ci95.unwrap();
        assert!(lo <= a.mean && a.mean <= hi, "{lo} {} {hi}", a.mean);
        assert!(a.iqm.is_some() && a.iqm_ci95.is_some());
    }
    let dir = tempfile::tempdir().unwrap();
    rlsuite::report::write_outputs(&r, dir.path(), None).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("95% stratified percentile bootstrap intervals (500 resamples, repetitions resampled within each environment)"), "{md}");
    assert!(md.contains("| setting | environments | mean of means |"));
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(html.contains("<th>pooled IQM</th>"));
}
