//! Bootstrap bands of curves (`report.statistics.bands: bootstrap`): each point's band
//! approaches scipy's percentile bootstrap interval (fixtures computed offline); whole
//! runs give bootstrap bands on every curve, byte-identical on 1 and 2 threads, named in
//! the report; past the memory bound a configuration's bands are Student-t, and say so.

use crate::common;

use common::{float_rows, floats};
use rlsuite::analysis::Results;
use rlsuite::analysis::band::{BandBootstrap, BandKind, BandSamples, MAX_BAND_VALUES};
use rlsuite::exec::executor::{self, Progress, RunOptions};
use rlsuite::suite::model::CurveMetric;
use rlsuite::suite::{self, LoadOptions};

fn fixtures() -> serde_json::Value {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bands.json"),
    )
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn pointwise_bands_match_scipy_percentile_bootstrap() {
    let f = fixtures();
    for case in f["curves"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let rows: Vec<Vec<f64>> = float_rows(&case["rows"]);
        let width = rows[0].len();
        let mut s = BandSamples::new(
            BandBootstrap {
                seed: 1,
                what: name.into(),
                resamples: 20000,
            },
            width,
        );
        for r in &rows {
            s.begin();
            for (k, &v) in r.iter().enumerate() {
                s.set(k, v);
            }
            s.end();
        }
        let got = s.intervals();
        for (k, p) in case["points"].as_array().unwrap().iter().enumerate() {
            let want = floats(&p["interval_200000"]);
            let se = p["standard_error_200000"].as_f64().unwrap();
            let g = got[k].unwrap();
            for j in 0..2 {
                assert!(
                    (g[j] - want[j]).abs() < 0.2 * se,
                    "{name} point {k}: {g:?} against scipy {want:?} (se {se})"
                );
            }
        }
    }
}

const SUITE: &str = "\
name: bands
seed: 4
environments:
  corridor: {kind: grid_map, rows: ['....', 'SCCG'], step_reward: -1, goal_reward: 10, cliff_reward: -20}
defaults:
  environment: corridor
  algorithm: {kind: q_learning, learning_rate: 0.5, gamma: 0.95}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  repetitions: 6
report:
  smoothing: {method: moving_average, window: 5}
  points: 25
  statistics: {interval: bootstrap, bands: bootstrap, band_resamples: 300, resamples: 300}
experiments:
  - id: steps
    timesteps: 500
    grid: {algorithm.kind: [q_learning, sarsa]}
    indicators: [{name: optimal, kind: optimal_action}]
  - id: episodes
    episodes: 30
    max_episode_length: 40
    figures: [{metric: return}, {metric: episodes}]
";

fn run(text: &str, threads: usize) -> Results {
    let plan = suite::load_plan_from_str("bands.yaml", text, &LoadOptions::default()).unwrap();
    let opts = RunOptions {
        threads: Some(threads),
        cache: None,
        fresh: true,
        progress: Progress::Quiet,
    };
    executor::execute(&plan, &opts).unwrap().0
}

#[test]
fn runs_give_bootstrap_bands_on_every_curve_identically_on_any_thread_count() {
    let one = run(SUITE, 1);
    let two = run(SUITE, 2);
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    let t = run(&SUITE.replace("bands: bootstrap, ", ""), 2);
    let mut metrics = Vec::new();
    for (e, et) in one.experiments.iter().zip(&t.experiments) {
        for (c, ct) in e.configs.iter().zip(&et.configs) {
            for (k, kt) in c.curves.iter().zip(&ct.curves) {
                metrics.push(k.metric);
                assert_eq!(k.band, BandKind::Bootstrap, "{} {:?}", c.label, k.metric);
                assert_eq!(kt.band, BandKind::StudentT);
                // Same curve, another band; inside the range of the values.
                assert_eq!(k.mean, kt.mean);
                assert_ne!(k.ci_low, kt.ci_low, "{} {:?}", c.label, k.metric);
                // No interval exactly where fewer than two repetitions reach the point.
                let present = |v: &[Option<f64>]| v.iter().map(Option::is_some).collect::<Vec<_>>();
                assert_eq!(present(&k.ci_low), present(&kt.ci_low));
                for ((lo, hi), m) in k.ci_low.iter().zip(&k.ci_high).zip(&k.mean) {
                    let (Some(lo), Some(hi)) = (*lo, *hi) else {
                        continue;
                    };
                    assert!(lo <= hi, "{lo} {hi}");
                    assert!(lo <= *m + 1e-9 || k.metric == CurveMetric::Episodes);
                }
            }
        }
    }
    for m in [
        CurveMetric::Reward,
        CurveMetric::Episodes,
        CurveMetric::Return,
        CurveMetric::Indicator,
    ] {
        assert!(metrics.contains(&m), "{m:?}");
    }
    // The report says which kind of band its figures show.
    let dir = tempfile::tempdir().unwrap();
    rlsuite::report::write_outputs(&one, dir.path(), None).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        md.contains(
            "shaded band: pointwise 95% percentile bootstrap CI (300 resamples of the repetitions)"
        ),
        "{md}"
    );
    assert!(md.contains(
        "with a pointwise 95% percentile bootstrap CI (300 resamples of the repetitions) band"
    ));
    rlsuite::report::write_outputs(&t, dir.path(), None).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("shaded band: pointwise 95% Student-t CI across repetitions"));
}

#[test]
fn past_the_memory_bound_bands_are_student_t_and_say_so() {
    // 400 plotted points x 5300 repetitions > MAX_BAND_VALUES.
    const { assert!(400 * 5300 > MAX_BAND_VALUES) };
    let text = "\
name: big
seed: 4
environments:
  corridor: {kind: grid_map, rows: ['SG']}
defaults:
  environment: corridor
  algorithm: {kind: q_learning}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
report:
  smoothing: {method: none}
  points: 400
  statistics: {bands: bootstrap, band_resamples: 10}
experiments:
  - id: big
    timesteps: 400
    grid: {repetitions: [3, 5300]}
";
    let r = run(text, 2);
    let kinds: Vec<(u32, BandKind)> = r.experiments[0]
        .configs
        .iter()
        .map(|c| (c.repetitions, c.curves[0].band))
        .collect();
    assert_eq!(
        kinds,
        vec![
            (3, BandKind::Bootstrap),
            (5300, BandKind::StudentTOverLimit)
        ]
    );
    let dir = tempfile::tempdir().unwrap();
    rlsuite::report::write_outputs(&r, dir.path(), None).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        md.contains(
            "Student-t for configurations whose repetitions times plotted points exceed 2097152"
        ),
        "{md}"
    );
}

#[test]
fn band_resamples_are_validated() {
    let bad = SUITE.replace("band_resamples: 300", "band_resamples: 0");
    let e = suite::load_plan_from_str("bands.yaml", &bad, &LoadOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("report.statistics.band_resamples: expected between 1 and 100000 resamples per band, found 0"),
        "{e}"
    );
}
