//! [`ConfigAccumulator::finish`]: the configuration's [`ConfigResult`] from its running
//! sums (curves, summaries with their intervals, learned policies, the DP summary).

use super::*;

impl ConfigAccumulator {
    /// The configuration's result.
    pub fn finish(mut self) -> ConfigResult {
        if self.failure.is_some() {
            // No metrics or curves from a configuration that did not run to the end.
            let l = &mut self.learning;
            l.finals.clear();
            (l.reward, l.episodes_curve, l.returns, l.rms) = (None, None, None, None);
            (l.lengths_curve, l.cumulative) = (None, None);
            l.rms_avg.clear();
        }
        let l = &self.learning;
        let metrics = (!l.finals.is_empty()).then(|| {
            let f = stats::summarize(&l.finals);
            let a = stats::summarize(&l.aucs);
            let e_f: Vec<f64> = l.episodes.iter().map(|&e| e as f64).collect();
            let e = stats::summarize(&e_f);
            let tr: Vec<f64> = l.truncated.iter().map(|&e| e as f64).collect();
            let returns = (!l.return_final.is_empty()).then(|| {
                let rf = stats::summarize(&l.return_final);
                let ra = stats::summarize(&l.return_all);
                ReturnMetrics {
                    final_episodes: l.final_episodes,
                    final_mean: rf.mean(),
                    final_ci95: self.interval(&l.return_final, "return_final"),
                    final_sd: rf.variance().map(f64::sqrt),
                    final_median: compare::median(&l.return_final),
                    final_iqm: compare::iqm(&l.return_final),
                    mean: ra.mean(),
                    ci95: self.interval(&l.return_all, "return_all"),
                    sd: ra.variance().map(f64::sqrt),
                }
            });
            let rms = (!l.rms_avg.is_empty()).then(|| {
                let a = stats::summarize(&l.rms_avg);
                let f = stats::summarize(&l.rms_final);
                RmsMetrics {
                    episodes: self
                        .rms_episodes
                        .unwrap_or([1, self.budget_episodes.unwrap_or(0).max(1)]),
                    mean: a.mean(),
                    ci95: self.interval(&l.rms_avg, "rms_error"),
                    sd: a.variance().map(f64::sqrt),
                    final_mean: f.mean(),
                    final_ci95: self.interval(&l.rms_final, "rms_error_final"),
                }
            });
            let planning = (!l.planning.is_empty()).then(|| {
                let u: Vec<f64> = l.planning.iter().map(|&x| x as f64).collect();
                let reached: Vec<f64> = l.to_optimal.iter().flatten().map(|&x| x as f64).collect();
                let all = reached.len() == l.to_optimal.len();
                PlanningMetrics {
                    updates_total: l.planning.iter().sum(),
                    updates_mean: stats::mean(&u),
                    updates_ci95: self.interval(&u, "planning_updates"),
                    optimal_reached: reached.len() as u32,
                    updates_to_optimal_mean: all.then(|| stats::mean(&reached)),
                    updates_to_optimal_ci95: if all {
                        self.interval(&reached, "updates_to_optimal")
                    } else {
                        None
                    },
                    updates_to_optimal_median: if all { compare::median(&reached) } else { None },
                }
            });
            Metrics {
                rms,
                planning,
                final_mean: f.mean(),
                final_ci95: self.interval(&l.finals, "final"),
                final_sd: f.variance().map(f64::sqrt),
                auc_mean: a.mean(),
                auc_ci95: self.interval(&l.aucs, "auc"),
                auc_sd: a.variance().map(f64::sqrt),
                episodes_mean: e.mean(),
                episodes_ci95: self.interval(&e_f, "episodes"),
                final_timesteps: l.final_timesteps,
                final_median: compare::median(&l.finals),
                final_iqm: compare::iqm(&l.finals),
                truncated_mean: stats::mean(&tr),
                episode_length_mean: Some(stats::mean(&l.lengths)),
                episode_length_ci95: self.interval(&l.lengths, "episode_length"),
                returns,
                per_repetition: PerRepetition {
                    final_: l.finals.clone(),
                    auc: l.aucs.clone(),
                    episodes: l.episodes.clone(),
                    timesteps: l.timesteps.clone(),
                    truncated: l.truncated.clone(),
                    episode_length: l.lengths.clone(),
                    return_final: l.return_final.clone(),
                    return_all: l.return_all.clone(),
                    rms_error: l.rms_avg.clone(),
                    planning_updates: l.planning.clone(),
                    updates_to_optimal: l.to_optimal.clone(),
                },
            }
        });
        let learned = match self.learned.take() {
            Some(acc) if self.failure.is_none() => acc.finish(|x, w| self.interval(x, w)),
            _ => None,
        };
        let l = self.learning;
        let mut curves = Vec::new();
        if let Some(c) = l.reward {
            curves.push(c.finish());
        }
        if let Some(c) = l.episodes_curve {
            curves.push(c.finish());
        }
        if let Some(c) = l.returns {
            curves.push(c.finish());
        }
        if let Some(c) = l.rms {
            curves.push(c.finish());
        }
        if let Some(c) = l.lengths_curve {
            curves.push(c.finish());
        }
        if let Some(c) = l.cumulative {
            curves.push(c.finish());
        }
        curves.extend(l.indicators.into_iter().flatten().map(CurveAcc::finish));
        let timesteps = match self.budget_timesteps {
            Some(t) => t,
            None if !l.timesteps.is_empty() => {
                (l.timesteps.iter().sum::<u64>() as f64 / l.timesteps.len() as f64).round() as u64
            }
            None => 0,
        };
        ConfigResult {
            id: self.id,
            label: self.label,
            params: self.params,
            environment: self.environment,
            paired_on: self.paired_on,
            // The repetitions actually aggregated.
            repetitions: self.pushed,
            timesteps,
            episodes: self.budget_episodes,
            metrics,
            dp: self.dp,
            learned,
            curves,
            dp_reference: None,
            gap_to_optimum: None,
            failure: self.failure,
            sandbox: None,
            notes: self.notes,
        }
    }
}
