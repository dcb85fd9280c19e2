//! The running accumulators of one configuration's curves: per-timestep (or per-episode)
//! sums in repetition order and a Welford accumulator of the smoothed values at each
//! plotted point ([`CurveAcc`]), the terminated-episodes curve ([`EpisodesAcc`]), and the
//! plotted points themselves ([`plot_indices`]). See the module doc of `analysis` for
//! what the curves and their bands are.

use super::smoothing::{AppliedSmoothing, Smoother};
use super::stats::Welford;
use super::*;
use crate::run::outcome::LearningOutcome;
use crate::suite::model::{CurveMetric, Smoothing};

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
#[derive(Clone)]
pub(super) struct CurveAcc {
    pub(super) metric: CurveMetric,
    pub(super) indicator: Option<CurveIndicator>,
    pub(super) len: usize,
    pub(super) indices: Vec<usize>,
    pub(super) applied: AppliedSmoothing,
    pub(super) smoother: Smoother,
    pub(super) sum: Vec<f64>,
    /// Per index, the repetitions shorter than the axis that reach it ...
    pub(super) count: Vec<u32>,
    /// ... plus the repetitions covering the whole axis, counted here once.
    pub(super) full: u32,
    pub(super) smoothed: Vec<Welford>,
    /// The range of every value pushed: smoothed values and bands are clamped to it.
    pub(super) lo: f64,
    pub(super) hi: f64,
    /// Bootstrap bands: every repetition's smoothed values at the plotted points.
    pub(super) band: Option<band::BandSamples>,
    pub(super) band_kind: band::BandKind,
}

impl CurveAcc {
    pub(super) fn new(metric: CurveMetric, len: usize, points: usize, spec: &Smoothing) -> Self {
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
    pub(super) fn with_band(mut self, spec: Option<band::BandBootstrap>, repetitions: u32) -> Self {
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
    pub(super) fn push(&mut self, x: &[f64]) {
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
    pub(super) fn push_runs(&mut self, runs: &[(f64, u64)], buf: &mut Vec<f64>) {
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
    pub(super) fn cover(&mut self, n: usize) {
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
    pub(super) fn smooth(&mut self, x: &[f64], lo: f64, hi: f64) {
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

    pub(super) fn finish(self) -> Curve {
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
#[derive(Clone)]
pub(super) struct EpisodesAcc {
    pub(super) x: Vec<u64>,
    pub(super) points: Vec<Welford>,
    pub(super) band: Option<band::BandSamples>,
    pub(super) band_kind: band::BandKind,
}

impl EpisodesAcc {
    pub(super) fn push(&mut self, o: &LearningOutcome) {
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

    pub(super) fn finish(self) -> Curve {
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
