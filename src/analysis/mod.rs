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

pub mod aggregate;
pub mod band;
pub mod bootstrap;
pub mod checks;
pub mod compare;
pub mod evaluation;
pub mod learned;
pub mod ranking;
pub mod results;
pub mod smoothing;
pub mod stats;

pub use ranking::{RANKING_TEST, rank};
pub use results::*;

use crate::run::algo::AlgorithmSpec;
use crate::run::env::Layout;
use crate::run::outcome::{DpOutcome, LearningOutcome, Outcome, QSnapshot};
use crate::suite::model::{CurveMetric, FigureSpec, IntervalMethod, Smoothing, StatisticsOptions};
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};
use smoothing::{AppliedSmoothing, Smoother};
use stats::Welford;
use std::collections::BTreeMap;

/// Evenly spaced indices `0 ..= len-1`, at most `points` of them (all when `len <= points`).
pub fn plot_indices(len: usize, points: usize) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    let points = points.max(2);
    if len <= points {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..points)
        .map(|i| (i * (len - 1) + (points - 1) / 2) / (points - 1))
        .collect();
    v.dedup();
    v
}

/// Accumulates one curve: per-index running sums and counts (repetition order) plus a
/// Welford accumulator of the smoothed values at each plotted point.
struct CurveAcc {
    metric: CurveMetric,
    indicator: Option<CurveIndicator>,
    len: usize,
    indices: Vec<usize>,
    applied: AppliedSmoothing,
    smoother: Smoother,
    sum: Vec<f64>,
    /// Per index, the repetitions shorter than the axis that reach it ...
    count: Vec<u32>,
    /// ... plus the repetitions covering the whole axis, counted here once.
    full: u32,
    smoothed: Vec<Welford>,
    /// The range of every value pushed: smoothed values and bands are clamped to it.
    lo: f64,
    hi: f64,
    /// Bootstrap bands: every repetition's smoothed values at the plotted points.
    band: Option<band::BandSamples>,
    band_kind: band::BandKind,
}

impl CurveAcc {
    fn new(metric: CurveMetric, len: usize, points: usize, spec: &Smoothing) -> Self {
        let indices = plot_indices(len, points);
        let applied = smoothing::effective(spec, len);
        let smoother = Smoother::new(&applied, len, &indices);
        CurveAcc {
            metric,
            indicator: None,
            len,
            sum: vec![0.0; len],
            count: vec![0; len],
            full: 0,
            smoothed: vec![Welford::new(); indices.len()],
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            indices,
            applied,
            smoother,
            band: None,
            band_kind: band::BandKind::StudentT,
        }
    }

    /// Bootstrap bands for this curve (`None`: Student-t), over `repetitions`.
    fn with_band(mut self, spec: Option<band::BandBootstrap>, repetitions: u32) -> Self {
        if let Some(spec) = spec {
            if band::within_limit(repetitions, self.indices.len()) {
                self.band = Some(band::BandSamples::new(spec, self.indices.len()));
                self.band_kind = band::BandKind::Bootstrap;
            } else {
                self.band_kind = band::BandKind::StudentTOverLimit;
            }
        }
        self
    }

    /// Add one repetition's full curve `x` (any length; cut to `len`).
    fn push(&mut self, x: &[f64]) {
        let n = x.len().min(self.len);
        for (s, &v) in self.sum.iter_mut().zip(&x[..n]) {
            *s += v;
        }
        let (lo, hi) = x[..n]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        self.cover(n);
        self.smooth(&x[..n], lo, hi);
    }

    /// As [`Self::push`] for a curve given by its runs `(value, count)`, decoded into `buf`
    /// in the same pass that adds it to the sums (the same additions, in the same order).
    /// The range is taken over the runs: a run repeats one value, so folding `min` and
    /// `max` over runs or over timesteps gives the same bits.
    fn push_runs(&mut self, runs: &[(f64, u64)], buf: &mut Vec<f64>) {
        let total = runs.iter().map(|r| r.1).sum::<u64>();
        let n = usize::try_from(total).unwrap_or(usize::MAX).min(self.len);
        buf.resize(n, 0.0);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut t = 0usize;
        for &(r, c) in runs {
            if t == n {
                break;
            }
            let take = usize::try_from(c).unwrap_or(usize::MAX).min(n - t);
            for (s, b) in self.sum[t..t + take].iter_mut().zip(&mut buf[t..t + take]) {
                *s += r;
                *b = r;
            }
            if take > 0 {
                (lo, hi) = (lo.min(r), hi.max(r));
            }
            t += take;
        }
        self.cover(n);
        self.smooth(&buf[..n], lo, hi);
    }

    /// Count a repetition reaching the first `n` indices: a repetition covering the whole
    /// axis (the usual case) is counted once, not at every index.
    fn cover(&mut self, n: usize) {
        if n == self.len {
            self.full += 1;
        } else {
            for c in &mut self.count[..n] {
                *c += 1;
            }
        }
    }

    /// Push the smoothed values of one repetition's (cut) curve `x`, whose values lie in
    /// `[lo, hi]`.
    fn smooth(&mut self, x: &[f64], lo: f64, hi: f64) {
        let n = x.len();
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
        // A filter with negative weights (Savitzky-Golay at the edges) can leave the range
        // of the values it averages; the metric cannot, so each smoothed value is clamped
        // to the repetition's own range.
        let clamp = |v: f64| v.clamp(lo, hi);
        let mut band = self.band.as_mut();
        if let Some(b) = band.as_mut() {
            b.begin();
        }
        let mut record = |sm: &mut Vec<Welford>, k: usize, v: f64| {
            let v = clamp(v);
            sm[k].push(v);
            if let Some(b) = band.as_mut() {
                b.set(k, v);
            }
        };
        if n == self.len {
            let sm = &mut self.smoothed;
            self.smoother.apply_with(x, |k, v| record(sm, k, v));
        } else if n > 0 {
            // A shorter repetition: smooth its own curve, points it reaches only.
            let reach: Vec<usize> = self.indices.iter().copied().filter(|&i| i < n).collect();
            let applied = smoothing::effective(
                &Smoothing {
                    method: self.applied.method,
                    window: self.applied.window,
                    order: self.applied.order,
                },
                n,
            );
            let s = Smoother::new(&applied, n, &reach);
            let sm = &mut self.smoothed;
            s.apply_with(x, |k, v| record(sm, k, v));
        }
        if let Some(b) = self.band.as_mut() {
            b.end();
        }
    }

    fn finish(self) -> Curve {
        let means: Vec<f64> = self
            .sum
            .iter()
            .zip(&self.count)
            .map(|(&s, &c)| {
                let c = c + self.full;
                if c > 0 { s / c as f64 } else { 0.0 }
            })
            .collect();
        let raw_mean: Vec<f64> = self.indices.iter().map(|&i| means[i]).collect();
        let n: Vec<u32> = self.smoothed.iter().map(|w| w.count() as u32).collect();
        // The smoothed mean curve, evaluated from the per-timestep means when every
        // repetition covers the whole axis (otherwise the mean of the smoothed repetitions);
        // `full` is added to every count, so the counts are equal when these are.
        let full = self
            .count
            .first()
            .is_some_and(|&c0| self.count.iter().all(|&c| c == c0));
        let (lo, hi) = if self.lo <= self.hi {
            (self.lo, self.hi)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        let mean: Vec<f64> = if full && self.smoother.len() == means.len() && !means.is_empty() {
            self.smoother.apply(&means)
        } else {
            self.smoothed.iter().map(|w| w.mean()).collect()
        };
        let mean: Vec<f64> = mean.into_iter().map(|v| v.clamp(lo, hi)).collect();
        let mut ci_low = Vec::with_capacity(mean.len());
        let mut ci_high = Vec::with_capacity(mean.len());
        if let Some(b) = &self.band {
            for iv in b.intervals() {
                ci_low.push(iv.map(|i| i[0].clamp(lo, hi)));
                ci_high.push(iv.map(|i| i[1].clamp(lo, hi)));
            }
        } else {
            for (w, &m) in self.smoothed.iter().zip(&mean) {
                match w.ci95_half_width() {
                    Some(h) => {
                        ci_low.push(Some((m - h).clamp(lo, hi)));
                        ci_high.push(Some((m + h).clamp(lo, hi)));
                    }
                    None => {
                        ci_low.push(None);
                        ci_high.push(None);
                    }
                }
            }
        }
        Curve {
            metric: self.metric,
            indicator: self.indicator,
            x: self.indices.iter().map(|&i| i as u64 + 1).collect(),
            mean,
            ci_low,
            ci_high,
            raw_mean,
            n,
            smoothing: self.applied,
            band: self.band_kind,
        }
    }
}

/// Episodes completed by each plotted timestep: Welford per point.
struct EpisodesAcc {
    x: Vec<u64>,
    points: Vec<Welford>,
    band: Option<band::BandSamples>,
    band_kind: band::BandKind,
}

impl EpisodesAcc {
    fn push(&mut self, o: &LearningOutcome) {
        let len = o.rewards.len();
        let mut done = 0u64;
        let mut e = o.episodes.iter().peekable();
        if let Some(b) = self.band.as_mut() {
            b.begin();
        }
        for (k, (w, &t)) in self.points.iter_mut().zip(&self.x).enumerate() {
            if t > len {
                break;
            }
            while let Some(ep) = e.peek() {
                if ep.end <= t {
                    if ep.terminated {
                        done += 1;
                    }
                    e.next();
                } else {
                    break;
                }
            }
            w.push(done as f64);
            if let Some(b) = self.band.as_mut() {
                b.set(k, done as f64);
            }
        }
        if let Some(b) = self.band.as_mut() {
            b.end();
        }
    }

    fn finish(self) -> Curve {
        let mean: Vec<f64> = self.points.iter().map(|w| w.mean()).collect();
        let half: Vec<Option<f64>> = self.points.iter().map(|w| w.ci95_half_width()).collect();
        let (ci_low, ci_high) = match &self.band {
            Some(b) => {
                let iv = b.intervals();
                (
                    iv.iter().map(|i| i.map(|i| i[0])).collect(),
                    iv.iter().map(|i| i.map(|i| i[1])).collect(),
                )
            }
            None => (
                mean.iter()
                    .zip(&half)
                    .map(|(m, h)| h.map(|h| m - h))
                    .collect(),
                mean.iter()
                    .zip(&half)
                    .map(|(m, h)| h.map(|h| m + h))
                    .collect(),
            ),
        };
        Curve {
            metric: CurveMetric::Episodes,
            band: self.band_kind,
            ci_low,
            ci_high,
            raw_mean: mean.clone(),
            mean,
            n: self.points.iter().map(|w| w.count() as u32).collect(),
            x: self.x,
            indicator: None,
            smoothing: AppliedSmoothing {
                method: crate::suite::model::SmoothingMethod::None,
                window: 1,
                order: 0,
            },
        }
    }
}

struct LearningAcc {
    reward: Option<CurveAcc>,
    episodes_curve: Option<EpisodesAcc>,
    returns: Option<CurveAcc>,
    /// One per indicator of the experiment, created at the first repetition.
    indicators: Vec<Option<CurveAcc>>,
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
    indicators: Vec<crate::run::indicator::IndicatorSpec>,
    pushed: u32,
    bands: band::BandOrigin,
    learning: LearningAcc,
    dp: Option<DpSummary>,
    /// The final tables' greedy policies (learning configurations).
    learned: Option<learned::LearnedAcc>,
    failure: Option<crate::run::agent::AgentFailure>,
    notes: Vec<String>,
}

impl ConfigAccumulator {
    /// An accumulator for `config` of `experiment`. For Q-value iteration it asks the
    /// environment for its grid layout (for the Q-grid figure).
    pub fn new(plan: &Plan, experiment: &PlannedExperiment, config: &RunConfig) -> Self {
        let layout = matches!(config.algorithm, AlgorithmSpec::QValueIteration(_))
            .then(|| config.environment.layout())
            .flatten();
        Self::with_layout(plan, experiment, config, layout)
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
            budget_timesteps: config.budget.timesteps,
            budget_episodes: config.budget.episodes,
            final_fraction: plan.report.final_fraction,
            points: plan.report.points,
            smoothing: experiment.smoothing.clone(),
            layout,
            indicators: experiment.indicators.clone(),
            pushed: 0,
            bands: band::BandOrigin::new(plan, experiment, config),
            learning: LearningAcc {
                reward: None,
                episodes_curve: None,
                returns: None,
                indicators: Vec::new(),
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
            learned: (!matches!(config.algorithm, AlgorithmSpec::QValueIteration(_))).then(|| {
                // Repetition 1's table is kept for the configurations a learned-policy
                // figure draws.
                let keep = experiment.figures.iter().any(|f| {
                    f.learned_policy && crate::suite::check_form::matches(&config.params, &f.filter)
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
            Outcome::Dp(d) => self.dp = Some(dp_summary(d, self.layout.clone())),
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
            o.episodes.iter().map(|e| e.length as f64).sum::<f64>() / o.episodes.len() as f64
        });
        l.timesteps.push(len);
        if self.budget_episodes.is_some() {
            // Return per episode: over the last `final_fraction` of this repetition's
            // episodes (at least one), and over all of them.
            let n = o.episodes.len();
            let k = ((self.final_fraction * n as f64).round() as usize).clamp(1.min(n), n);
            let mean_ret = |eps: &[crate::run::outcome::EpisodeRecord]| {
                if eps.is_empty() {
                    0.0
                } else {
                    eps.iter().map(|e| e.ret).sum::<f64>() / eps.len() as f64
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
            (l.reward, l.episodes_curve, l.returns) = (None, None, None);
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
            Metrics {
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
            notes: self.notes,
        }
    }
}

fn dp_summary(d: &DpOutcome, layout: Option<GridLayout>) -> DpSummary {
    let mut snapshots = d.snapshots.clone();
    if snapshots.last().is_none_or(|s| s.sweep != d.sweeps) {
        snapshots.push(QSnapshot {
            sweep: d.sweeps,
            q: d.q.clone(),
        });
    }
    let r = &d.rollouts;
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
        greedy: d.greedy.clone(),
        snapshots,
        layout,
    }
}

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
        let figures = if pe.figures.is_empty() && has_learners {
            vec![FigureSpec::default()]
        } else {
            pe.figures.clone()
        };
        let ranking = ranking::rank(
            &results,
            plan.suite.seed,
            &pe.id,
            plan.report.statistics.resamples,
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
