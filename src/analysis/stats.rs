//! Statistics: running mean and variance (Welford), Student-t quantiles and CDF, and
//! Welch's two-sample t-test.
//!
//! Everything here is deterministic: reductions happen in the order values are pushed.
//!
//! This module owns the running moments ([`Welford`], [`mean`], [`summarize`]); the
//! distributions' quantiles and CDFs are in `distribution.rs`, the special functions
//! beneath them in `special.rs`, and the t-tests with their intervals in `t_test.rs`, all
//! re-exported here.

mod distribution;
mod special;
mod t_test;

pub use distribution::{normal_cdf, normal_quantile, t_cdf, t_pdf, t_quantile, t_quantile_975};
pub use special::{inc_beta, ln_gamma};
pub use t_test::{WelchTest, paired_ci95, paired_test, welch_ci95, welch_test};

/// Running mean and variance by Welford's algorithm; the mean it reports is that of a
/// compensated sum ([`crate::analysis::sum`]), so it is the exact mean to the last bit
/// where a running mean drifts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Welford {
    n: u64,
    /// The running mean of Welford's update (for `m2`).
    mean: f64,
    m2: f64,
    sum: crate::analysis::sum::Neumaier,
}

impl Welford {
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one observation.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum.add(x);
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    pub fn count(&self) -> u64 {
        self.n
    }

    /// The mean (0 when empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum.value() / self.n as f64
        }
    }

    /// The unbiased sample variance (`None` with fewer than two observations).
    pub fn variance(&self) -> Option<f64> {
        (self.n >= 2).then(|| (self.m2 / (self.n - 1) as f64).max(0.0))
    }

    /// The 95% Student-t confidence interval of the mean (`None` with fewer than two
    /// observations).
    pub fn ci95(&self) -> Option<[f64; 2]> {
        let v = self.variance()?;
        let h = t_quantile_975((self.n - 1) as f64) * (v / self.n as f64).sqrt();
        let m = self.mean();
        Some([m - h, m + h])
    }

    /// Half width of the 95% confidence interval of the mean.
    pub fn ci95_half_width(&self) -> Option<f64> {
        let v = self.variance()?;
        Some(t_quantile_975((self.n - 1) as f64) * (v / self.n as f64).sqrt())
    }
}

/// Arithmetic mean: the exact sum rounded once, divided once (0 for an empty slice).
pub fn mean(xs: &[f64]) -> f64 {
    crate::analysis::sum::mean(xs)
}

/// Summary of a slice in two exact passes: the exact mean, then the exact sum of squared
/// deviations from it.
pub fn summarize(xs: &[f64]) -> Welford {
    use crate::analysis::sum::{Neumaier, fsum};
    if xs.is_empty() {
        return Welford::new();
    }
    let total = fsum(xs.iter().copied());
    let mean = total / xs.len() as f64;
    let mut sum = Neumaier::default();
    sum.add(total);
    Welford {
        n: xs.len() as u64,
        mean,
        m2: fsum(xs.iter().map(|x| (x - mean) * (x - mean))),
        sum,
    }
}

#[cfg(test)]
mod tests {
    use super::special::erfc;
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn welford_matches_two_pass() {
        let xs = [1.0, 2.0, 4.0, 8.0, 16.5];
        let w = summarize(&xs);
        let m = mean(&xs);
        let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 4.0;
        assert!(close(w.mean(), m, 1e-15));
        assert!(close(w.variance().unwrap(), v, 1e-14));
        assert_eq!(w.count(), 5);
        assert!(summarize(&[3.0]).variance().is_none());
        assert!(summarize(&[3.0]).ci95().is_none());
    }

    #[test]
    fn ci95_by_hand() {
        // mean 2, sd 1, n 4: half width = t_{.975,3} * 1 / 2.
        let w = summarize(&[1.0, 2.0, 3.0, 2.0]);
        let sd = (2.0f64 / 3.0).sqrt();
        let h = 3.1824463052837078 * sd / 2.0;
        let ci = w.ci95().unwrap();
        assert!(close(ci[0], 2.0 - h, 1e-14) && close(ci[1], 2.0 + h, 1e-14));
    }

    // Reference values: scipy.stats.t.ppf(0.975, df) (scipy 1.17.1).
    #[test]
    fn t_quantiles_known_values() {
        let cases = [
            (1.0, 12.706204736174694),
            (2.0, 4.302652729749462),
            (3.0, 3.1824463052837078),
            (5.0, 2.5705818356363146),
            (10.0, 2.228138851986274),
            (30.0, 2.0422724563012378),
            (31.0, 2.039513446396408),
            (49.0, 2.0095752371292392),
            (99.0, 1.9842169515864174),
            (100.0, 1.9839715185235518),
            (1000.0, 1.9623390808264083),
            (1e6, 1.959966356814107),
            (2.5, 3.5746548420036817),
            (7.3, 2.345066736547703),
        ];
        for (df, want) in cases {
            let got = t_quantile_975(df);
            assert!(close(got, want, 1e-10), "df {df}: {got} vs {want}");
        }
        // The table agrees with the numerical inverse.
        for df in 1..=30 {
            let df = df as f64;
            assert!(
                close(t_quantile(0.975, df), t_quantile_975(df), 1e-10),
                "df {df}"
            );
        }
        assert!(close(normal_quantile(0.975), 1.959963984540054, 1e-12));
        assert!(close(normal_quantile(0.001), -3.090232306167813, 1e-12));
        assert!(close(erfc(0.5), 0.4795001221869535, 1e-13));
        assert!(close(erfc(3.5), 7.430983723414129e-07, 1e-12));
    }

    // Reference values: scipy.stats.t.cdf and scipy.special.betainc.
    #[test]
    fn cdf_and_incomplete_beta_known_values() {
        assert!(close(t_cdf(1.3, 4.7), 0.8731513520676949, 1e-12));
        assert!(close(t_cdf(-2.1, 12.0), 0.028772469367475562, 1e-12));
        assert!(close(inc_beta(2.5, 3.5, 0.3), 0.29675298929566646, 1e-12));
        assert!(close(inc_beta(0.5, 0.5, 0.9), 0.7951672353008665, 1e-12));
        assert!(close(inc_beta(10.0, 20.0, 0.35), 0.5923866636639051, 1e-12));
        assert!(close(ln_gamma(10.0), (362880.0f64).ln(), 1e-14));
        assert!(close(
            ln_gamma(0.5),
            std::f64::consts::PI.sqrt().ln(),
            1e-14
        ));
    }

    // Reference values: scipy.stats.ttest_ind(a, b, equal_var=False).
    #[test]
    fn welch_known_values() {
        let a = summarize(&[1.0, 2.0, 3.0, 4.0, 5.5]);
        let b = summarize(&[2.0, 4.5, 6.0, 7.0, 8.0, 9.5]);
        let r = welch_test(&a, &b).unwrap();
        assert!(close(r.t, -2.2935584127434496, 1e-12));
        assert!(close(r.df, 8.62758304097124, 1e-12));
        assert!(close(r.p_value, 0.0486956154740974, 1e-10));

        let a = summarize(&[0.52, 0.48, 0.50, 0.55, 0.47, 0.51, 0.49, 0.53]);
        let b = summarize(&[0.50, 0.46, 0.49, 0.47, 0.51, 0.45, 0.48]);
        let r = welch_test(&a, &b).unwrap();
        assert!(close(r.t, 2.1035087743766585, 1e-12));
        assert!(close(r.df, 12.94175105296173, 1e-12));
        assert!(close(r.p_value, 0.0555514417392644, 1e-10));
    }

    #[test]
    fn welch_degenerate_cases() {
        let one = summarize(&[1.0]);
        let two = summarize(&[1.0, 2.0]);
        assert!(welch_test(&one, &two).is_none());
        let c1 = summarize(&[1.0, 1.0, 1.0]);
        let c2 = summarize(&[2.0, 2.0]);
        assert_eq!(welch_test(&c1, &c2).unwrap().p_value, 0.0);
        assert_eq!(welch_test(&c1, &c1).unwrap().p_value, 1.0);
    }
}
