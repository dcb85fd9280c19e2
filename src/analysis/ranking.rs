//! Rankings of an experiment's learning configurations, honest about uncertainty.
//!
//! Configurations are ordered by the experiment's summary metric: `final_mean` (reward
//! per timestep over the final segment), or for episode budgets `return_final_mean`
//! (return per episode over the final episodes). Those with fewer repetitions than the
//! most in the experiment (the course's 2-repetition panel beside 50) follow those with
//! the most. The best is compared with *every* other configuration with as many
//! repetitions by Welch's t-test on the per-repetition values; the p-values are corrected
//! for the multiple comparisons by Holm's step-down method, and every configuration whose
//! difference from the best is not significant (corrected `p >= 0.05`) is *tied for
//! best*. Each comparison also gives the probability of improvement with a seeded
//! percentile bootstrap interval.
//!
//! Where the best and the other configuration draw their repetitions from the same
//! problem family (`paired_on`: repetition `r` of both runs on the same problem) and have
//! as many repetitions, the comparison is paired: the paired t-test on the per-repetition
//! differences and the probability of improvement over the pairs (the bootstrap
//! resampling whole pairs).

use crate::analysis::compare;
use crate::analysis::results::{Comparison, ConfigResult, Metrics, Ranking};
use crate::analysis::stats;

/// The test the rankings use, in words (also shown in the report).
pub const RANKING_TEST: &str = "Welch's two-sample t-test (unequal variances, two-sided) of the best configuration against every other one on the per-repetition values of the ranked metric, or the paired t-test on the per-repetition differences where the two share their problems (the same problem family, repetition by repetition), Holm-corrected for the number of comparisons; a difference is significant when the corrected p < 0.05, and configurations the best cannot be told apart from are tied for best";

/// The ranked metric of an experiment: `return_final_mean` when every learner has
/// returns (episode budgets), otherwise `final_mean`.
pub fn ranked_metric(learners: &[&Metrics]) -> &'static str {
    if !learners.is_empty() && learners.iter().all(|m| m.rms.is_some()) {
        "rms_error_mean"
    } else if !learners.is_empty() && learners.iter().all(|m| m.returns.is_some()) {
        "return_final_mean"
    } else {
        "final_mean"
    }
}

/// The value and per-repetition values of the ranked metric.
fn values<'a>(m: &'a Metrics, metric: &str) -> (f64, &'a [f64]) {
    match (metric, &m.returns, &m.rms) {
        ("rms_error_mean", _, Some(r)) => (r.mean, &m.per_repetition.rms_error),
        ("return_final_mean", Some(r), _) => (r.final_mean, &m.per_repetition.return_final),
        _ => (m.final_mean, &m.per_repetition.final_),
    }
}

/// Rank the learning configurations of one experiment (absent without learners).
/// `seed`, `experiment` and `resamples` seed and size the probability-of-improvement
/// bootstrap. Configurations with fewer repetitions than the most are ranked after the
/// others and not compared, unless `adaptive` (the experiment's tests decided its
/// counts: every learner is ranked and compared, pairs with unequal counts by Welch's
/// test).
pub fn rank(
    results: &[ConfigResult],
    seed: u64,
    experiment: &str,
    resamples: u32,
    adaptive: bool,
) -> Option<Ranking> {
    let mut learners: Vec<(&ConfigResult, &Metrics)> = results
        .iter()
        .filter_map(|r| r.metrics.as_ref().map(|m| (r, m)))
        .collect();
    if learners.is_empty() {
        return None;
    }
    let ms: Vec<&Metrics> = learners.iter().map(|(_, m)| *m).collect();
    let metric = ranked_metric(&ms);
    // Lower is better for an error: ranked by the negated values.
    let sign = if crate::suite::check_form::lower_is_better(metric) {
        -1.0
    } else {
        1.0
    };
    let most = learners
        .iter()
        .map(|(r, _)| r.repetitions)
        .max()
        .unwrap_or(0);
    let counted = |r: &ConfigResult| adaptive || r.repetitions == most;
    learners.sort_by(|a, b| {
        counted(b.0)
            .cmp(&counted(a.0))
            .then((sign * values(b.1, metric).0).total_cmp(&(sign * values(a.1, metric).0)))
    });
    let fewer = learners.iter().any(|(r, _)| !counted(r));
    let best = learners[0];
    let (best_v, best_xs) = values(best.1, metric);
    let peers: Vec<_> = learners[1..].iter().filter(|(r, _)| counted(r)).collect();
    let paired = |r: &ConfigResult| {
        best.0.paired_on.is_some()
            && r.paired_on == best.0.paired_on
            && r.repetitions == best.0.repetitions
    };
    let tests: Vec<Option<stats::WelchTest>> = peers
        .iter()
        .map(|(r, m)| {
            let xs = values(m, metric).1;
            if paired(r) {
                stats::paired_test(best_xs, xs)
            } else {
                stats::welch_test(&stats::summarize(best_xs), &stats::summarize(xs))
            }
        })
        .collect();
    // Holm over the testable comparisons.
    let ps: Vec<f64> = tests.iter().flatten().map(|t| t.p_value).collect();
    let mut holm = compare::holm(&ps).into_iter();
    let mut comparisons = Vec::new();
    for ((r, m), test) in peers.iter().zip(&tests) {
        let (v, xs) = values(m, metric);
        let p_holm = test.map(|_| holm.next().unwrap_or(1.0));
        let signed = |v: &[f64]| v.iter().map(|x| sign * x).collect::<Vec<f64>>();
        let what = format!("{experiment}/{}/poi/{}", best.0.id, r.id);
        let poi = if paired(r) {
            compare::paired_probability_of_improvement_ci(
                &signed(best_xs),
                &signed(xs),
                seed,
                &what,
                resamples,
            )
        } else {
            compare::probability_of_improvement_ci(
                &signed(best_xs),
                &signed(xs),
                seed,
                &what,
                resamples,
            )
        };
        let (difference_ci95, difference_bootstrap_ci95) = if paired(r) {
            (
                stats::paired_ci95(best_xs, xs),
                compare::paired_difference_ci(
                    best_xs,
                    xs,
                    seed,
                    &format!("{experiment}/{}/difference/{}", best.0.id, r.id),
                    resamples,
                ),
            )
        } else {
            (
                stats::welch_ci95(&stats::summarize(best_xs), &stats::summarize(xs)),
                None,
            )
        };
        comparisons.push(Comparison {
            config: r.id.clone(),
            test: if paired(r) { "paired" } else { "welch" }.to_string(),
            difference: best_v - v,
            difference_ci95,
            difference_bootstrap_ci95,
            t: test.map(|t| t.t).filter(|t| t.is_finite()),
            df: test.map(|t| t.df).filter(|d| d.is_finite()),
            p_value: test.map(|t| t.p_value),
            p_holm,
            significant: p_holm.map(|p| p < 0.05),
            probability_of_improvement: poi.map(|p| p.0),
            probability_of_improvement_ci95: poi.and_then(|p| p.1),
        });
    }
    let mut tied_for_best = vec![best.0.id.clone()];
    tied_for_best.extend(
        comparisons
            .iter()
            .filter(|c| c.significant != Some(true))
            .map(|c| c.config.clone()),
    );
    let what = if metric == "rms_error_mean" {
        "rms_error_mean (RMS error against the true values, averaged over the experiment's episodes)"
    } else if metric == "return_final_mean" {
        "return_final_mean (mean return per episode over the final episodes)"
    } else {
        "final_mean (mean reward per timestep over the final segment)"
    };
    let runner = comparisons.first();
    let order = if sign < 0.0 {
        "lowest first"
    } else {
        "highest first"
    };
    Some(Ranking {
        criterion: if fewer {
            format!(
                "{what}, {order}, among the configurations with {most} repetitions; those with fewer follow"
            )
        } else {
            format!("{what}, {order}")
        },
        order: learners.iter().map(|(r, _)| r.id.clone()).collect(),
        best: best.0.id.clone(),
        runner_up: runner.map(|c| c.config.clone()),
        test: RANKING_TEST.to_string(),
        t: runner.and_then(|c| c.t),
        df: runner.and_then(|c| c.df),
        p_value: runner.and_then(|c| c.p_value),
        distinguishable: runner.and_then(|c| c.significant),
        metric: metric.to_string(),
        comparisons,
        tied_for_best,
    })
}
