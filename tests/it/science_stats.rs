//! The statistics against scipy: fixtures computed offline by
//! `tests/fixtures/make_stats_fixtures.py` (scipy 1.17.1) and committed as JSON.

use rlsuite::analysis::{bootstrap, compare, stats};
use rlsuite::suite::model::BootstrapMethod;
use serde_json::Value;

fn fixtures() -> Value {
    serde_json::from_str(include_str!("../fixtures/stats.json")).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn method(v: &Value) -> BootstrapMethod {
    match v.as_str().unwrap() {
        "bca" => BootstrapMethod::Bca,
        "percentile" => BootstrapMethod::Percentile,
        m => panic!("{m}"),
    }
}

fn stat(name: &str) -> fn(&mut [f64]) -> f64 {
    match name {
        "mean" => bootstrap::mean_stat,
        "iqm" => compare::iqm_in_place,
        s => panic!("{s}"),
    }
}

#[test]
fn bootstrap_intervals_match_scipy_on_its_own_distribution() {
    let f = fixtures();
    let mut n = 0;
    for case in f["bootstrap"].as_array().unwrap() {
        let data = floats(&f["data"][case["data"].as_str().unwrap()]);
        let dist = floats(&case["distribution"]);
        let want = floats(&case["interval"]);
        let got = bootstrap::interval(
            &data,
            stat(case["statistic"].as_str().unwrap()),
            &dist,
            method(&case["method"]),
            0.95,
        )
        .unwrap();
        for k in 0..2 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-9 * want[k].abs().max(1.0),
                "{} {} {}: {got:?} against scipy {want:?}",
                case["data"],
                case["statistic"],
                case["method"]
            );
        }
        n += 1;
    }
    assert_eq!(n, 16);
}

#[test]
fn seeded_bootstrap_approaches_scipy_with_many_resamples() {
    // Different generators: the intervals agree up to Monte Carlo error. With 20000
    // resamples the error of a 2.5% quantile is well under a fifth of the standard error.
    let f = fixtures();
    for case in f["bootstrap"].as_array().unwrap() {
        let name = case["data"].as_str().unwrap();
        let data = floats(&f["data"][name]);
        let s = stat(case["statistic"].as_str().unwrap());
        let mut rng = bootstrap::generator(1, name);
        let dist = bootstrap::distribution(&data, 20000, &mut rng, s);
        let got = bootstrap::interval(&data, s, &dist, method(&case["method"]), 0.95).unwrap();
        let want = floats(&case["interval_200000"]);
        let se = case["standard_error_200000"].as_f64().unwrap();
        for k in 0..2 {
            assert!(
                (got[k] - want[k]).abs() < 0.2 * se,
                "{name} {} {}: {got:?} against scipy {want:?} (se {se})",
                case["statistic"],
                case["method"]
            );
        }
    }
}

#[test]
fn aggregates_match_scipy() {
    let f = fixtures();
    for case in f["aggregates"].as_array().unwrap() {
        let name = case["data"].as_str().unwrap();
        let x = floats(&f["data"][name]);
        let y = floats(&case["other"]);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-10 * b.abs().max(1.0),
                "{name} {what}: {a} against scipy {b}"
            )
        };
        close(
            compare::median(&x).unwrap(),
            case["median"].as_f64().unwrap(),
            "median",
        );
        close(
            compare::iqm(&x).unwrap(),
            case["iqm"].as_f64().unwrap(),
            "iqm",
        );
        close(
            compare::probability_of_improvement(&x, &y).unwrap(),
            case["probability_of_improvement"].as_f64().unwrap(),
            "probability of improvement",
        );
        let w = stats::welch_test(&stats::summarize(&x), &stats::summarize(&y)).unwrap();
        close(w.p_value, case["welch_p"].as_f64().unwrap(), "Welch p");
        close(
            compare::one_sample_p(&x, case["one_sample_bound"].as_f64().unwrap(), true).unwrap(),
            case["one_sample_p_greater"].as_f64().unwrap(),
            "one-sample p",
        );
    }
}

#[test]
fn probability_of_improvement_interval_covers_the_estimate() {
    let f = fixtures();
    let x = floats(&f["data"]["integers_50"]);
    let y: Vec<f64> = x.iter().map(|v| v - 2.0).collect();
    let (p, ci) = compare::probability_of_improvement_ci(&x, &y, 3, "poi", 4000).unwrap();
    let [lo, hi] = ci.unwrap();
    assert!(lo <= p && p <= hi && p > 0.5, "{p} {lo} {hi}");
    assert_eq!(
        compare::probability_of_improvement_ci(&x, &y, 3, "poi", 4000),
        Some((p, Some([lo, hi])))
    );
}
