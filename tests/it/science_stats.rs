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

/// The paired t-test and the paired probability of improvement against scipy's
/// `ttest_rel` (tests/fixtures/make_paired_fixtures.py): correlated samples whose pairing
/// Welch's test ignores.
#[test]
fn paired_comparisons_match_scipy() {
    let f: serde_json::Value =
        serde_json::from_str(include_str!("../fixtures/paired.json")).unwrap();
    for case in f["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let (x, y) = (floats(&case["x"]), floats(&case["y"]));
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-10 * b.abs().max(1.0),
                "{name} {what}: {a} against scipy {b}"
            )
        };
        let t = stats::paired_test(&x, &y).unwrap();
        close(t.t, case["t"].as_f64().unwrap(), "t");
        close(t.df, case["df"].as_f64().unwrap(), "df");
        close(t.p_value, case["p"].as_f64().unwrap(), "p");
        let w = stats::welch_test(&stats::summarize(&x), &stats::summarize(&y)).unwrap();
        close(w.p_value, case["welch_p"].as_f64().unwrap(), "Welch p");
        let (poi, ci) =
            compare::paired_probability_of_improvement_ci(&x, &y, 5, name, 2000).unwrap();
        assert_eq!(poi, case["probability_of_improvement"].as_f64().unwrap());
        let [lo, hi] = ci.unwrap();
        assert!(lo <= poi && poi <= hi, "{name}: {poi} outside [{lo}, {hi}]");
        // The intervals of the difference: the t forms exactly, the bootstrap of paired
        // differences within its Monte Carlo error (20000 resamples each, other streams).
        let pair = |k: &str| floats(&case[k]);
        let [plo, phi] = stats::paired_ci95(&x, &y).unwrap();
        close(plo, pair("paired_ci")[0], "paired CI low");
        close(phi, pair("paired_ci")[1], "paired CI high");
        let [wlo, whi] = stats::welch_ci95(&stats::summarize(&x), &stats::summarize(&y)).unwrap();
        close(wlo, pair("welch_ci")[0], "Welch CI low");
        close(whi, pair("welch_ci")[1], "Welch CI high");
        let [blo, bhi] = compare::paired_difference_ci(&x, &y, 5, name, 20_000).unwrap();
        let want = pair("bootstrap_ci");
        let tol = 0.1 * (want[1] - want[0]);
        assert!(
            (blo - want[0]).abs() <= tol && (bhi - want[1]).abs() <= tol,
            "{name}: bootstrap [{blo}, {bhi}] against scipy {want:?}"
        );
    }
    assert!(stats::paired_test(&[1.0, 2.0], &[1.0]).is_none());
    assert!(stats::paired_test(&[1.0], &[0.0]).is_none());
}

/// Configurations of a problem family (`per_repetition: true`) run repetition `r` on the
/// same problem: their ranking is paired, and it says so; the same comparison on a fixed
/// problem is Welch's.
#[test]
fn rankings_are_paired_where_configurations_share_their_problems() {
    let d = tempfile::tempdir().unwrap();
    let suite = |family: bool| {
        format!(
            "name: paired\nseed: 5\nenvironments:\n  testbed: {{ kind: bandit, arms: 10, per_repetition: {family} }}\ndefaults:\n  environment: testbed\n  algorithm: {{ kind: q_learning, learning_rate: sample_average, gamma: 0.0 }}\n  timesteps: 300\n  repetitions: 30\nexperiments:\n  - id: eps\n    grid:\n      policy.kind: [epsilon_greedy]\n      policy.epsilon: [0.0, 0.1]\n"
        )
    };
    for (family, test) in [(true, "paired"), (false, "welch")] {
        std::fs::write(d.path().join("p.yaml"), suite(family)).unwrap();
        let o = crate::common::rlsuite(d.path(), &["run", "p.yaml", "--out", test, "--quiet"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value = serde_json::from_slice(
            &std::fs::read(d.path().join(test).join("results.json")).unwrap(),
        )
        .unwrap();
        let e = &r["experiments"][0];
        let ranking = &e["ranking"];
        let c = &ranking["comparisons"][0];
        assert_eq!(c["test"], test);
        let per = |id: &serde_json::Value| {
            let cfg = e["configs"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| &c["id"] == id)
                .unwrap();
            assert_eq!(cfg["paired_on"].is_string(), family);
            floats(&cfg["metrics"]["per_repetition"]["final"])
        };
        let (best, other) = (per(&ranking["best"]), per(&c["config"]));
        let expected = if family {
            stats::paired_test(&best, &other).unwrap().p_value
        } else {
            stats::welch_test(&stats::summarize(&best), &stats::summarize(&other))
                .unwrap()
                .p_value
        };
        assert_eq!(c["p_value"].as_f64().unwrap(), expected);
    }
}
