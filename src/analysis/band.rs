//! Pointwise bootstrap bands of curves (`report.statistics.bands: bootstrap`).
//!
//! A curve's band is, at each plotted point, a 95% interval of the mean across
//! repetitions of the repetitions' (smoothed) values there: by default Student-t from a
//! running variance ([`crate::analysis::stats::Welford`]); with bootstrap bands the
//! percentile bootstrap interval of that mean, as `scipy.stats.bootstrap(...,
//! method="percentile")` at each point.
//!
//! A bootstrap needs every repetition's value at every plotted point, so
//! [`BandSamples`] keeps a `repetitions x points` matrix of the plotted points only (not
//! the curves' timesteps), 8 bytes a value. It is bounded: a curve whose matrix would
//! exceed [`MAX_BAND_VALUES`] values gets a Student-t band instead, and says so
//! ([`BandKind`] in `results.json`, and the report's figure note).
//!
//! Each resample draws `n` repetitions uniformly with replacement (whole curves: one draw
//! serves every point) from a generator seeded by the suite seed and the curve's identity
//! ([`crate::analysis::bootstrap::generator`]); at a point that only some repetitions
//! reach (episode budgets on a timestep axis) the resample's mean is over the drawn
//! repetitions that reach it. So at a point every repetition reaches, the bootstrap
//! distribution is exactly [`crate::analysis::bootstrap::distribution`] of that point's
//! values under the same generator.

use crate::analysis::bootstrap;
use crate::suite::model::BootstrapMethod;
use serde::{Deserialize, Serialize};

/// The most values (repetitions x plotted points) one curve's bootstrap band keeps
/// (16 MB); beyond, the band is Student-t.
pub const MAX_BAND_VALUES: u64 = 1 << 21;

/// The kind of a curve's band.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BandKind {
    /// Pointwise 95% Student-t interval.
    #[default]
    StudentT,
    /// Pointwise 95% percentile bootstrap interval.
    Bootstrap,
    /// Bootstrap bands were asked for, but the curve had more than
    /// [`MAX_BAND_VALUES`] values: pointwise Student-t.
    StudentTOverLimit,
}

impl BandKind {
    pub fn is_student_t(&self) -> bool {
        *self == BandKind::StudentT
    }
}

/// What seeds and sizes one curve's bootstrap band.
#[derive(Clone, Debug)]
pub struct BandBootstrap {
    pub seed: u64,
    /// The curve's identity in the generator's seed.
    pub what: String,
    pub resamples: u32,
}

/// Whether a curve of `points` plotted points over `repetitions` repetitions may keep
/// its bootstrap matrix.
pub fn within_limit(repetitions: u32, points: usize) -> bool {
    u64::from(repetitions).saturating_mul(points as u64) <= MAX_BAND_VALUES
}

/// Every repetition's value at every plotted point (`NaN` where a repetition does not
/// reach the point), in repetition order.
#[derive(Clone, Debug)]
pub struct BandSamples {
    spec: BandBootstrap,
    width: usize,
    rows: Vec<f64>,
    row: Vec<f64>,
}

impl BandSamples {
    pub fn new(spec: BandBootstrap, width: usize) -> Self {
        BandSamples {
            spec,
            width,
            rows: Vec::new(),
            row: vec![f64::NAN; width],
        }
    }

    /// Start the next repetition.
    pub fn begin(&mut self) {
        self.row.fill(f64::NAN);
    }

    /// The current repetition's value at point `k`.
    pub fn set(&mut self, k: usize, v: f64) {
        if let Some(x) = self.row.get_mut(k) {
            *x = v;
        }
    }

    /// End the current repetition.
    pub fn end(&mut self) {
        self.rows.extend_from_slice(&self.row);
    }

    /// The repetitions kept.
    pub fn repetitions(&self) -> usize {
        self.rows.len().checked_div(self.width).unwrap_or(0)
    }

    /// The pointwise 95% percentile bootstrap interval of the mean at each point (`None`
    /// where fewer than two repetitions reach it).
    pub fn intervals(&self) -> Vec<Option<[f64; 2]>> {
        let (n, w, b) = (self.repetitions(), self.width, self.spec.resamples as usize);
        let reach: Vec<usize> = (0..w)
            .map(|k| (0..n).filter(|&r| !self.rows[r * w + k].is_nan()).count())
            .collect();
        if n < 2 || b == 0 {
            return vec![None; w];
        }
        let mut rng = bootstrap::generator(self.spec.seed, &self.spec.what);
        // Point-major: the bootstrap distribution of point k is dist[k * b .. (k + 1) * b].
        let mut dist = vec![f64::NAN; w * b];
        let mut sum = vec![0.0f64; w];
        let mut count = vec![0u32; w];
        for j in 0..b {
            sum.fill(0.0);
            count.fill(0);
            for _ in 0..n {
                let r = rng.below(n);
                for (k, &v) in self.rows[r * w..(r + 1) * w].iter().enumerate() {
                    if !v.is_nan() {
                        sum[k] += v;
                        count[k] += 1;
                    }
                }
            }
            for k in 0..w {
                if count[k] > 0 {
                    dist[k * b + j] = sum[k] / count[k] as f64;
                }
            }
        }
        (0..w)
            .map(|k| {
                if reach[k] < 2 {
                    return None;
                }
                let d: Vec<f64> = dist[k * b..(k + 1) * b]
                    .iter()
                    .copied()
                    .filter(|v| !v.is_nan())
                    .collect();
                let data: Vec<f64> = (0..n)
                    .map(|r| self.rows[r * w + k])
                    .filter(|v| !v.is_nan())
                    .collect();
                bootstrap::interval(
                    &data,
                    bootstrap::mean_stat,
                    &d,
                    BootstrapMethod::Percentile,
                    0.95,
                )
            })
            .collect()
    }
}

/// Where a configuration's curve bands come from: Student-t, or a bootstrap seeded by
/// `"<experiment>/<config id>/band/<curve>"` (`<config id>/evaluation` for an evaluation
/// stage; `<curve>`: `reward`, `episodes`, `return`, `indicator/<name>`).
#[derive(Clone)]
pub(crate) struct BandOrigin {
    bootstrap: bool,
    seed: u64,
    prefix: String,
    resamples: u32,
    pub(crate) repetitions: u32,
}

impl BandOrigin {
    pub(crate) fn new(
        plan: &crate::suite::plan::Plan,
        experiment: &crate::suite::plan::PlannedExperiment,
        config: &crate::suite::plan::RunConfig,
    ) -> Self {
        let id = match config.stage {
            crate::suite::plan::Stage::Tuning => config.id.clone(),
            crate::suite::plan::Stage::Evaluation => format!("{}/evaluation", config.id),
        };
        BandOrigin {
            bootstrap: plan.report.statistics.bands == crate::suite::model::BandMethod::Bootstrap,
            seed: plan.suite.seed,
            prefix: format!("{}/{id}/band", experiment.id),
            resamples: plan.report.statistics.band_resamples,
            repetitions: config.repetitions,
        }
    }

    pub(crate) fn spec(&self, curve: &str) -> Option<BandBootstrap> {
        self.bootstrap.then(|| BandBootstrap {
            seed: self.seed,
            what: format!("{}/{curve}", self.prefix),
            resamples: self.resamples,
        })
    }

    /// The kind of band a curve of `points` plotted points gets.
    pub(crate) fn kind(&self, points: usize) -> BandKind {
        match (self.bootstrap, within_limit(self.repetitions, points)) {
            (false, _) => BandKind::StudentT,
            (true, true) => BandKind::Bootstrap,
            (true, false) => BandKind::StudentTOverLimit,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> BandBootstrap {
        BandBootstrap {
            seed: 3,
            what: "e/c/band/reward".into(),
            resamples: 500,
        }
    }

    #[test]
    fn each_point_is_the_scalar_bootstrap_of_its_values() {
        let data: Vec<Vec<f64>> = (0..9)
            .map(|r| {
                (0..4)
                    .map(|k| ((r * 7 + k * 3) % 11) as f64 - k as f64)
                    .collect()
            })
            .collect();
        let mut s = BandSamples::new(spec(), 4);
        for row in &data {
            s.begin();
            for (k, &v) in row.iter().enumerate() {
                s.set(k, v);
            }
            s.end();
        }
        let got = s.intervals();
        for k in 0..4 {
            let column: Vec<f64> = data.iter().map(|r| r[k]).collect();
            let mut rng = bootstrap::generator(3, "e/c/band/reward");
            // The same draws: the distribution of point k alone.
            let d = bootstrap::distribution(&column, 500, &mut rng, bootstrap::mean_stat);
            let want = bootstrap::interval(
                &column,
                bootstrap::mean_stat,
                &d,
                BootstrapMethod::Percentile,
                0.95,
            );
            assert_eq!(got[k], want, "point {k}");
        }
    }

    #[test]
    fn points_few_repetitions_reach_have_no_interval() {
        let mut s = BandSamples::new(spec(), 3);
        for r in 0..3 {
            s.begin();
            s.set(0, r as f64);
            if r == 0 {
                s.set(1, 5.0);
            }
            s.end();
        }
        let got = s.intervals();
        assert!(got[0].is_some());
        assert_eq!((got[1], got[2]), (None, None));
        assert!(within_limit(5000, 400));
        assert!(!within_limit(6000, 400));
    }
}
