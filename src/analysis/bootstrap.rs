//! Seeded, deterministic bootstrap intervals (percentile and BCa) of a statistic of one
//! sample, following `scipy.stats.bootstrap` (tested against its output on fixtures).
//!
//! The resamples come from a [`RunRng`] seeded by [`generator`]: the suite seed and a
//! name of what is resampled (experiment, configuration, metric), through the same
//! SHA-256 derivation as the runs' seeds. So an interval depends on nothing but the data
//! and its identity, and is byte-stable on every machine and thread count.
//!
//! Quantiles of the bootstrap distribution are taken with linear interpolation
//! (`numpy`'s default, Hyndman & Fan type 7), as scipy does.

use crate::analysis::stats::{normal_cdf, normal_quantile};
use crate::run::rng::RunRng;
use crate::suite::model::BootstrapMethod;

/// The generator of the bootstrap of `what` under suite seed `seed`:
/// `seed::derive(seed, "bootstrap", what, 0)`.
pub fn generator(seed: u64, what: &str) -> RunRng {
    RunRng::from_seed(crate::suite::seed::derive(seed, "bootstrap", what, 0))
}

/// The bootstrap distribution of `stat` over `resamples` resamples of `data` (each draws
/// `data.len()` indices uniformly with replacement, in order). `buf` is reused.
pub fn distribution(
    data: &[f64],
    resamples: u32,
    rng: &mut RunRng,
    stat: impl Fn(&mut [f64]) -> f64,
) -> Vec<f64> {
    let n = data.len();
    let mut buf = vec![0.0; n];
    let mut out = Vec::with_capacity(resamples as usize);
    for _ in 0..resamples {
        for b in buf.iter_mut() {
            *b = data[rng.below(n)];
        }
        out.push(stat(&mut buf));
    }
    out
}

/// The `p` quantile (`0 <= p <= 1`) of `sorted` (ascending, non-empty) by linear
/// interpolation.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 1 || p <= 0.0 {
        return sorted[0];
    }
    if p >= 1.0 {
        return sorted[n - 1];
    }
    let h = (n - 1) as f64 * p;
    let lo = h.floor() as usize;
    let frac = h - lo as f64;
    if lo + 1 >= n {
        return sorted[n - 1];
    }
    sorted[lo] + frac * (sorted[lo + 1] - sorted[lo])
}

/// The 95% percentile interval of a bootstrap distribution (sorted in place).
pub fn percentile_95(dist: &mut [f64]) -> [f64; 2] {
    dist.sort_by(f64::total_cmp);
    [quantile_sorted(dist, 0.025), quantile_sorted(dist, 0.975)]
}

/// The two-sided interval at `confidence` from a bootstrap distribution `dist` of the
/// statistic `stat` of `data`: the percentile interval, or BCa (bias correction from the
/// share of resamples below the estimate, acceleration from the jackknife). `None` when
/// the distribution is empty or not finite.
pub fn interval(
    data: &[f64],
    stat: impl Fn(&mut [f64]) -> f64,
    dist: &[f64],
    method: BootstrapMethod,
    confidence: f64,
) -> Option<[f64; 2]> {
    if dist.is_empty() || data.is_empty() || dist.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut sorted = dist.to_vec();
    sorted.sort_by(f64::total_cmp);
    let alpha = (1.0 - confidence) / 2.0;
    if sorted[0] == sorted[sorted.len() - 1] {
        // A degenerate distribution (every value equal): the interval is that value.
        return Some([sorted[0], sorted[0]]);
    }
    let (a1, a2) = match method {
        BootstrapMethod::Percentile => (alpha, 1.0 - alpha),
        BootstrapMethod::Bca => {
            let mut d = data.to_vec();
            let theta = stat(&mut d);
            let below = sorted.iter().filter(|&&v| v < theta).count();
            let at_or_below = sorted.iter().filter(|&&v| v <= theta).count();
            let pct = (below + at_or_below) as f64 / (2 * sorted.len()) as f64;
            let z0 = probit(pct);
            let a = acceleration(data, &stat)?;
            let za = normal_quantile(alpha);
            let adj = |z: f64| {
                let num = z0 + z;
                normal_cdf(z0 + num / (1.0 - a * num))
            };
            (adj(za), adj(-za))
        }
    };
    if !(a1.is_finite() && a2.is_finite()) {
        return None;
    }
    Some([quantile_sorted(&sorted, a1), quantile_sorted(&sorted, a2)])
}

/// The normal quantile with the ends of `[0, 1]` mapped to infinities.
fn probit(p: f64) -> f64 {
    if p <= 0.0 {
        f64::NEG_INFINITY
    } else if p >= 1.0 {
        f64::INFINITY
    } else {
        normal_quantile(p)
    }
}

/// The jackknife acceleration of BCa: `a = sum U^3 / (6 (sum U^2)^1.5)` with
/// `U_i = (n - 1)(mean_j theta_(j) - theta_(i))` (scipy's form; the `n - 1` cancels).
/// `None` with one value or when every jackknife value is equal.
fn acceleration(data: &[f64], stat: &impl Fn(&mut [f64]) -> f64) -> Option<f64> {
    let n = data.len();
    if n < 2 {
        return None;
    }
    let mut buf = Vec::with_capacity(n - 1);
    let mut jack = Vec::with_capacity(n);
    for i in 0..n {
        buf.clear();
        buf.extend(data[..i].iter().chain(&data[i + 1..]).copied());
        jack.push(stat(&mut buf));
    }
    let dot = jack.iter().sum::<f64>() / n as f64;
    let nf = n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for &j in &jack {
        let u = (nf - 1.0) * (dot - j);
        num += u * u * u;
        den += u * u;
    }
    num /= nf.powi(3);
    den /= nf.powi(2);
    if den <= 0.0 {
        // Every jackknife value equal: no acceleration (the statistic ignores the spread).
        return Some(0.0);
    }
    Some(num / (6.0 * den.powf(1.5)))
}

/// The mean of a resample (the statistic of most intervals), summed in order.
pub fn mean_stat(xs: &mut [f64]) -> f64 {
    crate::analysis::stats::mean(xs)
}

/// A bootstrap interval of the mean of `data`, seeded by `(seed, what)`; `None` with
/// fewer than two values.
pub fn mean_interval(
    data: &[f64],
    seed: u64,
    what: &str,
    resamples: u32,
    method: BootstrapMethod,
) -> Option<[f64; 2]> {
    if data.len() < 2 || resamples == 0 {
        return None;
    }
    let mut rng = generator(seed, what);
    let dist = distribution(data, resamples, &mut rng, mean_stat);
    interval(data, mean_stat, &dist, method, 0.95)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_linearly() {
        let s = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile_sorted(&s, 0.0), 1.0);
        assert_eq!(quantile_sorted(&s, 1.0), 8.0);
        assert_eq!(quantile_sorted(&s, 0.5), 3.0);
        assert!((quantile_sorted(&s, 0.25) - 1.75).abs() < 1e-15);
    }

    #[test]
    fn intervals_are_seeded_and_stable() {
        let data: Vec<f64> = (0..20).map(|i| ((i * 7) % 11) as f64).collect();
        let a = mean_interval(&data, 5, "x", 2000, BootstrapMethod::Bca).unwrap();
        let b = mean_interval(&data, 5, "x", 2000, BootstrapMethod::Bca).unwrap();
        let c = mean_interval(&data, 5, "y", 2000, BootstrapMethod::Bca).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let m = crate::analysis::stats::mean(&data);
        assert!(a[0] < m && m < a[1], "{a:?} around {m}");
    }

    #[test]
    fn degenerate_data_gives_a_point() {
        let data = [-1.0; 10];
        for m in [BootstrapMethod::Bca, BootstrapMethod::Percentile] {
            assert_eq!(mean_interval(&data, 1, "d", 100, m), Some([-1.0, -1.0]));
        }
        assert_eq!(
            mean_interval(&[1.0], 1, "d", 100, BootstrapMethod::Bca),
            None
        );
    }
}
