//! Sutton & Barto's qualitative results from the committed suites, with the intervals
//! the report prints (95% Student-t CIs across repetitions at each plotted point).
//!
//! * Figure 2.2 (`suites/sutton_barto_ch2.yaml`, 2000 bandit problems): epsilon 0.1
//!   ahead of epsilon 0.01, both well ahead of the greedy method, which takes the
//!   optimal action only about a third of the time.
//! * Figure 6.5 (`suites/sutton_barto_ch6.yaml`, maximization bias): Q-learning goes
//!   left from A far more often than the optimal 5% early on; Double Q-learning stays
//!   close to it.

use rlsuite::analysis::{ConfigResult, Curve, ExperimentResult};
use rlsuite::exec::executor::{Progress, RunOptions, execute};
use rlsuite::suite::model::CurveMetric;
use rlsuite::suite::{self, LoadOptions};

fn run_experiment(file: &str, id: &str) -> ExperimentResult {
    let mut plan = suite::load_plan(file, &LoadOptions::default()).unwrap();
    plan.experiments.retain(|e| e.id == id);
    let opts = RunOptions {
        threads: None,
        cache: None,
        fresh: true,
        progress: Progress::Quiet,
    };
    let (results, _) = execute(&plan, &opts).unwrap();
    results.experiments.into_iter().next().unwrap()
}

fn config<'a>(e: &'a ExperimentResult, key: &str, value: serde_json::Value) -> &'a ConfigResult {
    e.configs
        .iter()
        .find(|c| c.params.get(key) == Some(&value))
        .unwrap_or_else(|| panic!("no configuration with {key} = {value}"))
}

fn curve(c: &ConfigResult, metric: CurveMetric) -> &Curve {
    c.curves.iter().find(|k| k.metric == metric).unwrap()
}

/// `(mean, ci_low, ci_high)` at the last plotted point.
fn last(c: &Curve) -> (f64, f64, f64) {
    let i = c.x.len() - 1;
    (c.mean[i], c.ci_low[i].unwrap(), c.ci_high[i].unwrap())
}

#[test]
fn figure_2_2_ten_armed_testbed() {
    let e = run_experiment("suites/sutton_barto_ch2.yaml", "testbed");
    let eps = |v: f64| config(&e, "policy.epsilon", serde_json::json!(v));
    let (greedy, small, large) = (eps(0.0), eps(0.01), eps(0.1));
    for c in [greedy, small, large] {
        assert_eq!(c.repetitions, 2000);
    }
    let opt = |c| last(curve(c, CurveMetric::Indicator));
    let (g, s, l) = (opt(greedy), opt(small), opt(large));
    // at step 1000 the intervals are ordered and apart: 0.1 > 0.01 > greedy
    assert!(l.1 > s.2, "epsilon 0.1 {l:?} vs 0.01 {s:?}");
    assert!(s.1 > g.2, "epsilon 0.01 {s:?} vs greedy {g:?}");
    // the greedy method: about a third (the book's curve is near 0.35); its interval
    // overlaps [0.30, 0.37]
    assert!(
        g.1 < 0.37 && g.2 > 0.30,
        "greedy optimal-action fraction {g:?}"
    );
    // the optimal action at step 1 is a 1-in-10 guess for every method
    let first = curve(large, CurveMetric::Indicator);
    assert!(first.ci_low[0].unwrap() < 0.1 && first.ci_high[0].unwrap() > 0.1);
    // average reward over the last 100 steps (`final`): the same order, by the CIs
    let fin = |c: &ConfigResult| c.metrics.as_ref().unwrap().final_ci95.unwrap();
    assert!(
        fin(large)[0] > fin(greedy)[1],
        "{:?} {:?}",
        fin(large),
        fin(greedy)
    );
    assert!(
        fin(small)[0] > fin(greedy)[1],
        "{:?} {:?}",
        fin(small),
        fin(greedy)
    );
    // the greedy method levels off near 1 (Figure 2.2, top), epsilon 0.1 near 1.4
    let r = |c| last(curve(c, CurveMetric::Reward));
    assert!(r(greedy).1 < 1.1 && r(greedy).2 > 0.9, "{:?}", r(greedy));
    assert!(r(large).1 < 1.45 && r(large).2 > 1.3, "{:?}", r(large));
}

#[test]
fn figure_6_5_maximization_bias() {
    let e = run_experiment("suites/sutton_barto_ch6.yaml", "maximization_bias");
    let kind = |k: &str| config(&e, "algorithm.kind", serde_json::json!(k));
    let (q, dq) = (kind("q_learning"), kind("double_q_learning"));
    let left = |c| curve(c, CurveMetric::Indicator);
    let (lq, ldq) = (left(q), left(dq));
    assert_eq!(lq.x.last(), Some(&300), "one point per episode up to 300");
    // Q-learning's early preference for left: its interval lies far above 5%
    let peak = (0..lq.x.len())
        .max_by(|&a, &b| lq.mean[a].total_cmp(&lq.mean[b]))
        .unwrap();
    assert!(
        lq.x[peak] <= 50,
        "the peak comes early, at episode {}",
        lq.x[peak]
    );
    assert!(
        lq.ci_low[peak].unwrap() > 0.5,
        "Q-learning peak {}",
        lq.mean[peak]
    );
    // Double Q-learning's is far lower at that episode, and ends close to 5%
    assert!(ldq.ci_high[peak].unwrap() < lq.ci_low[peak].unwrap() - 0.3);
    let (m, lo, hi) = last(ldq);
    assert!(
        lo < 0.09 && hi > 0.03,
        "Double Q at episode 300: {m} [{lo}, {hi}]"
    );
    // and below Q-learning over the second half of training, point by point
    let half = lq.x.len() / 2;
    assert!((half..lq.x.len()).all(|i| ldq.mean[i] < lq.mean[i]));
}
