//! Analysis: repetition outcomes in, curves and summaries with confidence intervals out.
//!
//! The runner feeds each configuration's repetitions, in repetition order, to a
//! [`ConfigAccumulator`]; it keeps running sums (never every repetition's full curve) and
//! per-repetition scalars, and [`ConfigAccumulator::finish`] yields a [`ConfigResult`].
//! [`Results`] is what `results.json` holds.
//!
//! ## Curves
//! For each learning configuration the accumulator keeps, per timestep, a running sum
//! of rewards across repetitions, and at each plotted point a running mean and variance
//! (Welford) of the repetitions' smoothed values; all in repetition order, so the
//! floating-point reduction order is fixed. Curves are reported at `report.points` evenly spaced
//! points. The plotted mean is the smoothed mean curve; the band is the 95% Student-t
//! CI across repetitions of each repetition's *smoothed* curve at those points. The
//! filters are linear, so the mean of the smoothed curves is the smoothed mean curve: the
//! band is centred on the plotted mean (up to rounding). Each repetition's rewards are
//! decoded from their run-length encoding into one reusable buffer, and its smoothed
//! values are computed only at the plotted points.
//!
//! Curves: `reward` per timestep (smoothed), `episodes` completed (terminated) by each
//! timestep (not smoothed: it is cumulative), and for episode budgets `return` per
//! episode against the episode index (smoothed); one `indicator` curve per indicator of
//! the experiment: the fraction of repetitions in which it holds at each timestep (or
//! episode), smoothed like the reward, with the same Student-t band (of 0/1 values). For an episode budget without a
//! timestep budget the timestep axis is the length of repetition 0: longer repetitions
//! are cut to it and shorter ones contribute only to the points they reach (`n`).
//!
//! ## Summaries
//! `final` is the mean reward per timestep over the last `final_fraction` of each
//! repetition (rounded to whole timesteps, at least one), `auc` over the whole
//! repetition, `episodes` the terminated episodes per repetition; each with the mean and
//! a 95% Student-t CI across repetitions (none with one repetition).

mod accumulator;
pub mod aggregate;
pub mod band;
pub mod bootstrap;
pub mod checks;
pub mod compare;
mod curve_acc;
pub mod evaluation;
pub mod grading;
pub mod learned;
pub mod ranking;
pub mod results;
pub mod sequential;
pub mod smoothing;
pub mod stats;
pub mod sum;
pub mod undefined;

pub use accumulator::ConfigAccumulator;
pub use curve_acc::plot_indices;
pub use ranking::{RANKING_TEST, rank};
pub use results::*;

use crate::suite::model::FigureSpec;
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};
use std::collections::BTreeMap;

/// Shell-quote one argument for display in the reproducibility command.
fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command reproducing a suite's results.
pub fn command_line(file: &str, overrides: &[String]) -> String {
    let mut c = format!("rlsuite run {}", shell_quote(file));
    for o in overrides {
        c.push_str(" --set ");
        c.push_str(&shell_quote(o));
    }
    c
}

/// Assemble the results of a suite from its configurations' results (in plan order):
/// rankings and DP references.
pub fn assemble(plan: &Plan, configs: Vec<Vec<ConfigResult>>) -> Results {
    assemble_staged(plan, configs, BTreeMap::new())
}

/// As [`assemble`], with the results of the evaluation stages that ran (experiment id ->
/// the selected configuration's result on its fresh repetitions).
pub fn assemble_staged(
    plan: &Plan,
    configs: Vec<Vec<ConfigResult>>,
    mut evaluated: BTreeMap<String, ConfigResult>,
) -> Results {
    // DP references: every Q-value iteration result with its environment, in plan order.
    let mut dps: Vec<(&crate::run::env::EnvSpec, DpReference)> = Vec::new();
    for (pe, results) in plan.experiments.iter().zip(&configs) {
        for r in results {
            let Some(dp) = &r.dp else { continue };
            let Some(rc) = find_config(pe, r) else {
                continue;
            };
            let v = dp
                .avg_reward_per_step
                .unwrap_or(dp.avg_reward_per_step_rollouts[0]);
            if v.is_finite() {
                dps.push((
                    &rc.environment,
                    DpReference {
                        experiment: pe.id.clone(),
                        config: r.id.clone(),
                        label: r.label.clone(),
                        avg_reward_per_step: v,
                    },
                ));
            }
        }
    }

    let mut experiments = Vec::new();
    let mut configs = configs.into_iter();
    for pe in &plan.experiments {
        let mut results = configs.next().unwrap_or_default();
        let mut fresh = evaluated.remove(&pe.id);
        for r in results.iter_mut().chain(fresh.as_mut()) {
            if r.dp.is_some() || r.metrics.is_none() {
                continue;
            }
            let Some(rc) = find_config(pe, r) else {
                continue;
            };
            if let Some((_, d)) = dps.iter().find(|(env, _)| **env == rc.environment) {
                r.gap_to_optimum = r
                    .metrics
                    .as_ref()
                    .map(|m| d.avg_reward_per_step - m.final_mean);
                if let Some(l) = &mut r.learned {
                    l.set_optimum(d.avg_reward_per_step);
                }
                r.dp_reference = Some(d.clone());
            }
        }
        let has_learners = results.iter().any(|r| !r.curves.is_empty());
        // The default figure (every configuration's curves: the RMS error of prediction
        // experiments, the reward otherwise) comes first unless a listed figure plots
        // curves already, or the suite says otherwise.
        let listed_curves = pe
            .figures
            .iter()
            .any(|f| f.sensitivity.is_none() && !f.performance_profile && !f.learned_policy);
        let mut figures = pe.figures.clone();
        if has_learners && pe.default_figure.unwrap_or(!listed_curves) {
            let predicts = results.iter().any(|r| {
                r.curves
                    .iter()
                    .any(|c| c.metric == crate::suite::model::CurveMetric::RmsError)
            });
            figures.insert(
                0,
                FigureSpec {
                    metric: if predicts {
                        crate::suite::model::CurveMetric::RmsError
                    } else {
                        Default::default()
                    },
                    ..FigureSpec::default()
                },
            );
        }
        let ranking = ranking::rank(
            &results,
            plan.suite.seed,
            &pe.id,
            plan.report.statistics.resamples,
            pe.adaptive.is_some(),
        );
        let evaluation = pe
            .evaluate
            .as_ref()
            .map(|spec| evaluation::evaluation(spec, &results, fresh));
        let aggregates = ranking
            .as_ref()
            .map(|r| {
                aggregate::aggregates(
                    &results,
                    &pe.swept,
                    &r.metric,
                    plan.suite.seed,
                    &pe.id,
                    plan.report.statistics.resamples,
                )
            })
            .unwrap_or_default();
        experiments.push(ExperimentResult {
            evaluation,
            aggregates,
            id: pe.id.clone(),
            title: pe.title.clone(),
            description: pe.description.clone(),
            swept: pe.swept.clone(),
            fixed: pe.fixed.clone(),
            figures,
            smoothing: pe.smoothing.clone(),
            configs: results,
            ranking,
            adaptive: None,
        });
    }
    let check_results =
        checks::evaluate(&plan.checks, &experiments, !plan.suite.overrides.is_empty());
    Results {
        suite: plan.suite.name.clone(),
        seed: plan.suite.seed,
        rlsuite_version: env!("CARGO_PKG_VERSION").to_string(),
        title: plan.suite.title.clone(),
        description: plan.suite.description.clone(),
        digest: plan.suite.digest.clone(),
        file: plan.suite.file.clone(),
        overrides: plan.suite.overrides.clone(),
        command: command_line(&plan.suite.file, &plan.suite.overrides),
        final_fraction: plan.report.final_fraction,
        points: plan.report.points,
        statistics: plan.report.statistics.clone(),
        grading: checks::grading(&check_results),
        checks: check_results,
        experiments,
    }
}

/// The planned configuration a result belongs to (by id).
fn find_config<'a>(pe: &'a PlannedExperiment, r: &ConfigResult) -> Option<&'a RunConfig> {
    pe.configs.iter().find(|c| c.id == r.id)
}

#[cfg(test)]
mod tests;
