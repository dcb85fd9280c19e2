//! The learning half of [`ConfigAccumulator`]: the running sums and per-repetition
//! scalars of learning repetitions ([`LearningAcc`]), and how one repetition's outcome
//! is added to them.

use super::*;

#[derive(Clone, Default)]
pub(super) struct LearningAcc {
    pub(super) reward: Option<CurveAcc>,
    pub(super) episodes_curve: Option<EpisodesAcc>,
    pub(super) returns: Option<CurveAcc>,
    /// Steps per episode and cumulative reward, when a figure of the experiment plots them.
    pub(super) lengths_curve: Option<CurveAcc>,
    pub(super) cumulative: Option<CurveAcc>,
    /// One per indicator of the experiment, created at the first repetition.
    pub(super) indicators: Vec<Option<CurveAcc>>,
    /// Prediction learners: the RMS error curve, and per repetition its average over
    /// the range of episodes and its last value.
    pub(super) rms: Option<CurveAcc>,
    pub(super) rms_avg: Vec<f64>,
    pub(super) rms_final: Vec<f64>,
    /// Planning learners: per repetition, the planning updates and the updates until
    /// optimal.
    pub(super) planning: Vec<u64>,
    pub(super) to_optimal: Vec<Option<u64>>,
    pub(super) buf: Vec<f64>,
    pub(super) finals: Vec<f64>,
    pub(super) aucs: Vec<f64>,
    pub(super) episodes: Vec<u64>,
    pub(super) timesteps: Vec<u64>,
    pub(super) final_timesteps: u64,
    pub(super) truncated: Vec<u64>,
    pub(super) lengths: Vec<f64>,
    pub(super) return_final: Vec<f64>,
    pub(super) return_all: Vec<f64>,
    pub(super) final_episodes: u64,
}

impl ConfigAccumulator {
    /// Add a learning repetition: its learned table to the evaluator, its scalars, and
    /// its series to the curves.
    pub(super) fn push_learning(&mut self, o: &LearningOutcome) {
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
}
