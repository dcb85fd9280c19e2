//! [`ConfigAccumulator`]: one configuration's repetitions in, in repetition order, its
//! [`ConfigResult`] out (curves, summaries with intervals, learned policies, DP
//! summaries), holding running sums and per-repetition scalars only.

use super::curve_acc::{CurveAcc, EpisodesAcc};
use super::stats::Welford;
use super::*;
use crate::run::algo::AlgorithmSpec;
use crate::run::env::Layout;
use crate::run::env::panels::Panels;
use crate::run::outcome::{DpOutcome, LearningOutcome, Outcome, QSnapshot};
use crate::suite::model::{CurveMetric, IntervalMethod, Smoothing, StatisticsOptions};
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};
use std::collections::BTreeMap;

#[derive(Clone)]
struct LearningAcc {
    reward: Option<CurveAcc>,
    episodes_curve: Option<EpisodesAcc>,
    returns: Option<CurveAcc>,
    /// Steps per episode and cumulative reward, when a figure of the experiment plots them.
    lengths_curve: Option<CurveAcc>,
    cumulative: Option<CurveAcc>,
    /// One per indicator of the experiment, created at the first repetition.
    indicators: Vec<Option<CurveAcc>>,
    /// Prediction learners: the RMS error curve, and per repetition its average over
    /// the range of episodes and its last value.
    rms: Option<CurveAcc>,
    rms_avg: Vec<f64>,
    rms_final: Vec<f64>,
    /// Planning learners: per repetition, the planning updates and the updates until
    /// optimal.
    planning: Vec<u64>,
    to_optimal: Vec<Option<u64>>,
    buf: Vec<f64>,
    finals: Vec<f64>,
    aucs: Vec<f64>,
    episodes: Vec<u64>,
    timesteps: Vec<u64>,
    final_timesteps: u64,
    truncated: Vec<u64>,
    lengths: Vec<f64>,
    return_final: Vec<f64>,
    return_all: Vec<f64>,
    final_episodes: u64,
}

/// Aggregates one configuration's repetitions online, in repetition order.
#[derive(Clone)]
pub struct ConfigAccumulator {
    id: String,
    /// The configuration's identity in bootstrap seeds (`<id>/evaluation` for the
    /// evaluation stage, so its resamples differ from the tuning ones).
    seed_id: String,
    experiment: String,
    seed: u64,
    statistics: StatisticsOptions,
    label: String,
    params: BTreeMap<String, serde_json::Value>,
    environment: String,
    budget_timesteps: Option<u64>,
    budget_episodes: Option<u64>,
    final_fraction: f64,
    points: usize,
    smoothing: Smoothing,
    layout: Option<GridLayout>,
    panels: Option<Panels>,
    indicators: Vec<crate::run::indicator::IndicatorSpec>,
    rms_episodes: Option<[u64; 2]>,
    /// Whether a figure plots steps per episode, cumulative reward.
    wants: [bool; 2],
    pushed: u32,
    bands: band::BandOrigin,
    learning: LearningAcc,
    dp: Option<DpSummary>,
    /// The final tables' greedy policies (learning configurations).
    learned: Option<learned::LearnedAcc>,
    failure: Option<crate::run::agent::AgentFailure>,
    notes: Vec<String>,
    paired_on: Option<String>,
}

impl ConfigAccumulator {
    /// An accumulator for `config` of `experiment`. For Q-value iteration it asks the
    /// environment for its grid layout (for the Q-grid figure).
    pub fn new(plan: &Plan, experiment: &PlannedExperiment, config: &RunConfig) -> Self {
        let dp = matches!(config.algorithm, AlgorithmSpec::QValueIteration(_));
        let layout = dp.then(|| config.environment.layout()).flatten();
        let mut acc = Self::with_layout(plan, experiment, config, layout);
        acc.panels = dp.then(|| config.environment.panels()).flatten();
        acc
    }

    /// As [`Self::new`] with the grid layout given (or none).
    pub fn with_layout(
        plan: &Plan,
        experiment: &PlannedExperiment,
        config: &RunConfig,
        layout: Option<Layout>,
    ) -> Self {
        ConfigAccumulator {
            id: config.id.clone(),
            seed_id: match config.stage {
                crate::suite::plan::Stage::Tuning => config.id.clone(),
                crate::suite::plan::Stage::Evaluation => format!("{}/evaluation", config.id),
            },
            experiment: experiment.id.clone(),
            seed: plan.suite.seed,
            statistics: plan.report.statistics.clone(),
            label: config.label.clone(),
            params: config.params.clone(),
            environment: config.environment_name.clone(),
            paired_on: paired_on(config),
            budget_timesteps: config.budget.timesteps,
            budget_episodes: config.budget.episodes,
            final_fraction: plan.report.final_fraction,
            points: plan.report.points,
            smoothing: experiment.smoothing.clone(),
            layout,
            panels: None,
            indicators: experiment.indicators.clone(),
            rms_episodes: experiment.rms_episodes,
            wants: [CurveMetric::EpisodeLength, CurveMetric::CumulativeReward]
                .map(|m| experiment.figures.iter().any(|f| f.metric == m)),
            pushed: 0,
            bands: band::BandOrigin::new(plan, experiment, config),
            learning: LearningAcc {
                reward: None,
                episodes_curve: None,
                returns: None,
                lengths_curve: None,
                cumulative: None,
                indicators: Vec::new(),
                rms: None,
                rms_avg: Vec::new(),
                rms_final: Vec::new(),
                planning: Vec::new(),
                to_optimal: Vec::new(),
                buf: Vec::new(),
                finals: Vec::new(),
                aucs: Vec::new(),
                episodes: Vec::new(),
                timesteps: Vec::new(),
                final_timesteps: 0,
                truncated: Vec::new(),
                lengths: Vec::new(),
                return_final: Vec::new(),
                return_all: Vec::new(),
                final_episodes: 0,
            },
            dp: None,
            // A prediction learner's table holds state values: no greedy policy.
            learned: (!matches!(config.algorithm, AlgorithmSpec::QValueIteration(_))
                && !config.algorithm.predicts())
            .then(|| {
                // Repetition 1's table is kept for the configurations a learned-policy
                // figure draws, and for external agents (their feedback pages draw it).
                let keep = config.agent.is_some()
                    || experiment.figures.iter().any(|f| {
                        f.learned_policy
                            && crate::suite::check_form::matches(&config.params, &f.filter)
                    });
                learned::LearnedAcc::new(&config.environment, keep)
            }),
            failure: None,
            notes: config.notes.clone(),
        }
    }

    /// Add the next repetition (repetitions must come in order 0, 1, 2, ...).
    pub fn push(&mut self, outcome: &Outcome) {
        self.pushed += 1;
        match outcome {
            Outcome::Learning(o) => self.push_learning(o),
            Outcome::Dp(d) => {
                self.dp = Some(dp_summary(d, self.layout.clone(), self.panels.clone()))
            }
            Outcome::Failed(f) => {
                // The first real failure in repetition order (not a skipped repetition).
                if self.failure.as_ref().is_none_or(|g| {
                    g.phase == crate::run::agent::SKIPPED && f.phase != crate::run::agent::SKIPPED
                }) {
                    self.failure = Some(f.clone());
                }
            }
        }
    }

    fn push_learning(&mut self, o: &LearningOutcome) {
        if let Some(acc) = &mut self.learned {
            acc.push(self.pushed - 1, &o.q);
        }
        let len = o.rewards.len();
        let l = &mut self.learning;
        // Scalars straight from the run-length encoding.
        let total: f64 = o.rewards.0.iter().map(|&(r, n)| r * n as f64).sum();
        let k = ((self.final_fraction * len as f64).round() as u64).clamp(1.min(len), len);
        let mut rest = k;
        let mut tail = 0.0;
        for &(r, n) in o.rewards.0.iter().rev() {
            if rest == 0 {
                break;
            }
            let take = n.min(rest);
            tail += r * take as f64;
            rest -= take;
        }
        if l.timesteps.is_empty() {
            l.final_timesteps = k;
        }
        l.finals.push(if k > 0 { tail / k as f64 } else { 0.0 });
        l.aucs.push(if len > 0 { total / len as f64 } else { 0.0 });
        let terminated = o.episodes.iter().filter(|e| e.terminated).count() as u64;
        l.episodes.push(terminated);
        l.truncated.push(o.episodes.len() as u64 - terminated);
        l.lengths.push(if o.episodes.is_empty() {
            0.0
        } else {
            let total: u128 = o.episodes.iter().map(|e| e.length as u128).sum();
            total as f64 / o.episodes.len() as f64
        });
        l.timesteps.push(len);
        if let Some(p) = o.planning {
            l.planning.push(p.updates);
            l.to_optimal.push(p.updates_to_optimal);
        }
        if self.budget_episodes.is_some() {
            // Return per episode: over the last `final_fraction` of this repetition's
            // episodes (at least one), and over all of them.
            let n = o.episodes.len();
            let k = ((self.final_fraction * n as f64).round() as usize).clamp(1.min(n), n);
            let mean_ret = |eps: &[crate::run::outcome::EpisodeRecord]| {
                if eps.is_empty() {
                    0.0
                } else {
                    super::sum::fsum(eps.iter().map(|e| e.ret)) / eps.len() as f64
                }
            };
            if l.return_final.is_empty() {
                l.final_episodes = k as u64;
            }
            l.return_final.push(mean_ret(&o.episodes[n - k..]));
            l.return_all.push(mean_ret(&o.episodes));
        }

        // Reward curve.
        let axis = self.budget_timesteps.unwrap_or(len) as usize;
        let reward = l.reward.get_or_insert_with(|| {
            CurveAcc::new(CurveMetric::Reward, axis, self.points, &self.smoothing)
                .with_band(self.bands.spec("reward"), self.bands.repetitions)
        });
        reward.push_runs(&o.rewards.0, &mut l.buf);
        let ep = l.episodes_curve.get_or_insert_with(|| {
            let x: Vec<u64> = reward.indices.iter().map(|&i| i as u64 + 1).collect();
            let spec = self
                .bands
                .spec("episodes")
                .filter(|_| band::within_limit(self.bands.repetitions, x.len()));
            EpisodesAcc {
                points: vec![Welford::new(); x.len()],
                band_kind: self.bands.kind(x.len()),
                band: spec.map(|s| band::BandSamples::new(s, x.len())),
                x,
            }
        });
        ep.push(o);

        // Return per episode (episode budgets).
        if let Some(n_ep) = self.budget_episodes {
            let returns = l.returns.get_or_insert_with(|| {
                CurveAcc::new(
                    CurveMetric::Return,
                    n_ep as usize,
                    self.points,
                    &self.smoothing,
                )
                .with_band(self.bands.spec("return"), self.bands.repetitions)
            });
            let rets: Vec<f64> = o.episodes.iter().map(|e| e.ret).collect();
            returns.push(&rets);
        }

        // Steps per episode (episode budgets), cumulative reward against timesteps.
        if let (Some(n_ep), true) = (self.budget_episodes, self.wants[0]) {
            let acc = l.lengths_curve.get_or_insert_with(|| {
                CurveAcc::new(
                    CurveMetric::EpisodeLength,
                    n_ep as usize,
                    self.points,
                    &self.smoothing,
                )
                .with_band(self.bands.spec("episode_length"), self.bands.repetitions)
            });
            l.buf.clear();
            l.buf.extend(o.episodes.iter().map(|e| e.length as f64));
            acc.push(&l.buf);
        }
        if self.wants[1] {
            let unsmoothed = Smoothing {
                method: crate::suite::model::SmoothingMethod::None,
                ..Smoothing::default()
            };
            let acc = l.cumulative.get_or_insert_with(|| {
                CurveAcc::new(
                    CurveMetric::CumulativeReward,
                    axis,
                    self.points,
                    &unsmoothed,
                )
                .with_band(self.bands.spec("cumulative_reward"), self.bands.repetitions)
            });
            l.buf.clear();
            let mut total = 0.0;
            for r in o.rewards.iter().take(axis) {
                total += r;
                l.buf.push(total);
            }
            acc.push(&l.buf);
        }

        // RMS error curve and scalars (prediction learners).
        if !o.rms.is_empty() {
            let n = o.rms.len();
            let rms = l.rms.get_or_insert_with(|| {
                CurveAcc::new(
                    CurveMetric::RmsError,
                    self.budget_episodes.map_or(n, |e| e as usize),
                    self.points,
                    &self.smoothing,
                )
                .with_band(self.bands.spec("rms_error"), self.bands.repetitions)
            });
            rms.push(&o.rms);
            let [first, last] = self.rms_episodes.unwrap_or([1, n as u64]);
            let lo = (first.max(1) as usize - 1).min(n - 1);
            let hi = (last as usize).clamp(lo + 1, n);
            let part = &o.rms[lo..hi];
            l.rms_avg.push(part.iter().sum::<f64>() / part.len() as f64);
            l.rms_final.push(o.rms[n - 1]);
        }

        // Indicator curves.
        l.indicators.resize_with(self.indicators.len(), || None);
        for ((spec, acc), series) in self
            .indicators
            .iter()
            .zip(&mut l.indicators)
            .zip(&o.indicators)
        {
            let n = series.len();
            let acc = acc.get_or_insert_with(|| {
                let axis = match spec.per {
                    crate::run::indicator::Per::Step => self.budget_timesteps.unwrap_or(n),
                    crate::run::indicator::Per::Episode => self.budget_episodes.unwrap_or(n),
                };
                let mut c = CurveAcc::new(
                    CurveMetric::Indicator,
                    axis as usize,
                    self.points,
                    &self.smoothing,
                )
                .with_band(
                    self.bands.spec(&format!("indicator/{}", spec.name)),
                    self.bands.repetitions,
                );
                c.indicator = Some(CurveIndicator {
                    name: spec.name.clone(),
                    per: spec.per,
                });
                c
            });
            l.buf.resize(n as usize, 0.0);
            series.decode_into(&mut l.buf);
            acc.push(&l.buf);
        }
    }

    /// The 95% interval of the mean of `xs` by the suite's method; `what` names the
    /// metric in the bootstrap's seed (`experiment/config/what`).
    fn interval(&self, xs: &[f64], what: &str) -> Option<[f64; 2]> {
        match self.statistics.interval {
            IntervalMethod::StudentT => stats::summarize(xs).ci95(),
            IntervalMethod::Bootstrap => bootstrap::mean_interval(
                xs,
                self.seed,
                &format!("{}/{}/{what}", self.experiment, self.seed_id),
                self.statistics.resamples,
                self.statistics.bootstrap,
            ),
        }
    }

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

/// The problem family of `config`'s repetitions (`name:digest` of the environment as
/// configured), when its environment draws a problem per repetition.
fn paired_on(config: &RunConfig) -> Option<String> {
    let family = matches!(
        config.environment.for_repetition(0),
        std::borrow::Cow::Owned(_)
    );
    family.then(|| {
        let spec = config
            .params
            .get("environment")
            .map(|v| v.to_string())
            .unwrap_or_default();
        let digest = crate::suite::seed::sha256_hex(spec.as_bytes());
        format!("{}:{}", config.environment_name, &digest[..16])
    })
}

fn dp_summary(d: &DpOutcome, layout: Option<GridLayout>, panels: Option<Panels>) -> DpSummary {
    let mut snapshots = d.snapshots.clone();
    if snapshots.last().is_none_or(|s| s.sweep != d.sweeps) {
        snapshots.push(QSnapshot {
            sweep: d.sweeps,
            q: d.q.clone(),
        });
    }
    let r = &d.rollouts;
    let large = d.q.len() > super::results::INLINE_TABLE_ENTRIES;
    let (greedy, layout, panels, tables) = if large {
        let held = std::sync::Arc::new(std::mem::take(&mut snapshots));
        let sweeps = held.iter().map(|s| s.sweep).collect();
        let shape = [held.len(), d.q.len() / d.n_actions.max(1), d.n_actions];
        // The file's name and digest are set by the report, which writes it.
        let file = super::results::TableFile {
            file: String::new(),
            shape,
            sweeps,
            sha256: String::new(),
            held,
        };
        (Vec::new(), None, None, Some(file))
    } else {
        (d.greedy.clone(), layout, panels, None)
    };
    DpSummary {
        v_start: d.v_start,
        q_start: d.q_start.clone(),
        sweeps: d.sweeps,
        converged: d.converged,
        final_delta: d.final_delta,
        avg_reward_per_step: d.avg_reward_per_step.filter(|v| v.is_finite()),
        expected_return: d.expected_return.filter(|v| v.is_finite()),
        expected_length: d.expected_length.filter(|v| v.is_finite()),
        avg_reward_per_step_rollouts: [r.mean, r.ci_low, r.ci_high],
        rollout_episodes: r.episodes,
        rollout_steps: r.steps,
        rollouts_agree: d
            .avg_reward_per_step
            .map(|v| v >= r.ci_low && v <= r.ci_high),
        n_actions: d.n_actions,
        greedy,
        snapshots,
        layout,
        panels,
        tables,
    }
}
