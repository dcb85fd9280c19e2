//! Summaries across environments, with stratified bootstrap intervals.
//!
//! When an experiment's configurations run in several (named) environments, those that
//! differ only in their environment form a *group* (one algorithm and setting run on several tasks). Each
//! group gets two aggregates of the experiment's ranked metric:
//!
//! * the **mean over environments** of each environment's mean across repetitions (every
//!   environment weighs the same, whatever its repetition count);
//! * the **IQM of all repetitions pooled** (25% trimmed mean, as rliable's aggregate IQM).
//!
//! Their 95% intervals are **stratified** percentile bootstraps (Agarwal et al. 2021):
//! a resample draws, within each environment independently, as many repetitions as it
//! has, with replacement (`scipy.stats.bootstrap` with one sample per environment,
//! `paired=False`, tested on fixtures). Scores are not normalised: environments with
//! larger rewards weigh more in both aggregates, which the report says.

use crate::analysis::bootstrap;
use crate::analysis::compare;
use crate::analysis::results::{ConfigResult, Metrics};
use crate::run::rng::RunRng;
use crate::suite::model::BootstrapMethod;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One group's aggregates across its environments (`results.json`:
/// `experiments[i].aggregates`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    /// The parameters the group's configurations share (the swept ones but the
    /// environment).
    pub params: BTreeMap<String, serde_json::Value>,
    /// The configurations, one per environment, in configuration order.
    pub configs: Vec<String>,
    /// Their environments' names.
    pub environments: Vec<String>,
    /// The metric aggregated (the experiment's ranked metric).
    pub metric: String,
    /// The mean over environments of each environment's mean.
    pub mean: f64,
    /// Its stratified bootstrap interval.
    pub mean_ci95: Option<[f64; 2]>,
    /// The interquartile mean of every repetition of every environment.
    pub iqm: Option<f64>,
    /// Its stratified bootstrap interval.
    pub iqm_ci95: Option<[f64; 2]>,
}

/// The bootstrap distribution of `stat` over `resamples` stratified resamples of
/// `groups`: each resample draws, group after group, `groups[g].len()` values of group
/// `g` uniformly with replacement.
pub fn stratified_distribution(
    groups: &[&[f64]],
    resamples: u32,
    rng: &mut RunRng,
    stat: impl Fn(&[Vec<f64>]) -> f64,
) -> Vec<f64> {
    let mut bufs: Vec<Vec<f64>> = groups.iter().map(|g| vec![0.0; g.len()]).collect();
    let mut out = Vec::with_capacity(resamples as usize);
    for _ in 0..resamples {
        for (b, g) in bufs.iter_mut().zip(groups) {
            for x in b.iter_mut() {
                *x = g[rng.below(g.len())];
            }
        }
        out.push(stat(&bufs));
    }
    out
}

/// The mean of the groups' means.
pub fn mean_of_means(groups: &[Vec<f64>]) -> f64 {
    let means: Vec<f64> = groups
        .iter()
        .map(|g| crate::analysis::stats::mean(g))
        .collect();
    crate::analysis::stats::mean(&means)
}

/// The IQM of the groups' values pooled (in group order).
pub fn pooled_iqm(groups: &[Vec<f64>]) -> f64 {
    let all: Vec<f64> = groups.iter().flatten().copied().collect();
    compare::iqm(&all).unwrap_or(f64::NAN)
}

/// The 95% stratified percentile bootstrap interval of `stat`, seeded by `(seed, what)`;
/// `None` unless every group has at least two values.
pub fn stratified_interval(
    groups: &[&[f64]],
    seed: u64,
    what: &str,
    resamples: u32,
    stat: impl Fn(&[Vec<f64>]) -> f64,
) -> Option<[f64; 2]> {
    if groups.is_empty() || groups.iter().any(|g| g.len() < 2) || resamples == 0 {
        return None;
    }
    let mut rng = bootstrap::generator(seed, what);
    let dist = stratified_distribution(groups, resamples, &mut rng, &stat);
    let pooled: Vec<f64> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    bootstrap::interval(&pooled, |_| 0.0, &dist, BootstrapMethod::Percentile, 0.95)
}

/// The per-repetition values of the ranked metric.
fn values<'a>(m: &'a Metrics, metric: &str) -> &'a [f64] {
    match (metric, &m.returns) {
        ("rms_error_mean", _) if m.rms.is_some() => &m.per_repetition.rms_error,
        ("return_final_mean", Some(_)) => &m.per_repetition.return_final,
        _ => &m.per_repetition.final_,
    }
}

/// The aggregates across environments of an experiment's learning configurations
/// (`results` in configuration order), when they run in several named environments;
/// `metric` is its ranked metric. A group needs two or more environments, one
/// configuration each. The bootstraps are
/// seeded by `"<experiment>/aggregate/<first config id>/<mean|iqm>"`.
pub fn aggregates(
    results: &[ConfigResult],
    swept: &[String],
    metric: &str,
    seed: u64,
    experiment: &str,
    resamples: u32,
) -> Vec<Aggregate> {
    let mut names: Vec<&str> = results.iter().map(|c| c.environment.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    if names.len() < 2 {
        return Vec::new();
    }
    let is_env = |k: &str| k == "environment" || k.starts_with("environment.");
    let key = |c: &ConfigResult| -> BTreeMap<String, serde_json::Value> {
        c.params
            .iter()
            .filter(|(k, _)| !is_env(k))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    };
    let mut groups: Vec<(BTreeMap<String, serde_json::Value>, Vec<&ConfigResult>)> = Vec::new();
    for c in results.iter().filter(|c| c.metrics.is_some()) {
        let k = key(c);
        match groups.iter_mut().find(|g| g.0 == k) {
            Some(g) => g.1.push(c),
            None => groups.push((k, vec![c])),
        }
    }
    let mut out = Vec::new();
    for (params, members) in groups {
        let mut envs: Vec<&str> = members.iter().map(|c| c.environment.as_str()).collect();
        envs.sort_unstable();
        envs.dedup();
        if envs.len() < 2 || envs.len() != members.len() {
            continue;
        }
        let samples: Vec<&[f64]> = members
            .iter()
            .filter_map(|c| c.metrics.as_ref().map(|m| values(m, metric)))
            .collect();
        if samples.iter().any(|s| s.is_empty()) {
            continue;
        }
        let owned: Vec<Vec<f64>> = samples.iter().map(|s| s.to_vec()).collect();
        let first = &members[0].id;
        out.push(Aggregate {
            params: params
                .into_iter()
                .filter(|(k, _)| swept.contains(k))
                .collect(),
            configs: members.iter().map(|c| c.id.clone()).collect(),
            environments: members.iter().map(|c| c.environment.clone()).collect(),
            metric: metric.to_string(),
            mean: mean_of_means(&owned),
            mean_ci95: stratified_interval(
                &samples,
                seed,
                &format!("{experiment}/aggregate/{first}/mean"),
                resamples,
                mean_of_means,
            ),
            iqm: compare::iqm(&owned.concat()),
            iqm_ci95: stratified_interval(
                &samples,
                seed,
                &format!("{experiment}/aggregate/{first}/iqm"),
                resamples,
                pooled_iqm,
            ),
        });
    }
    out
}
