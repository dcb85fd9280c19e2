//! Two-sample tests of means: Welch's unequal-variance t-test and the paired t-test, and
//! the 95% intervals of the difference that go with them.

use super::{Welford, inc_beta, summarize, t_quantile_975};

/// The result of Welch's two-sample t-test (two-sided).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WelchTest {
    pub t: f64,
    /// Welch-Satterthwaite degrees of freedom.
    pub df: f64,
    pub p_value: f64,
}

/// Welch's unequal-variance t-test of `mean(a) == mean(b)`, two-sided.
///
/// `None` with fewer than two observations in either sample. When both samples have zero
/// variance the statistic is undefined: the p-value is then 1 for equal means and 0 for
/// different means (the samples are trivially distinguishable), with `t = ±inf` and
/// `df = n_a + n_b - 2`.
pub fn welch_test(a: &Welford, b: &Welford) -> Option<WelchTest> {
    let (va, vb) = (a.variance()?, b.variance()?);
    let (na, nb) = (a.count() as f64, b.count() as f64);
    let (sa, sb) = (va / na, vb / nb);
    let se2 = sa + sb;
    let diff = a.mean() - b.mean();
    if se2 <= 0.0 {
        let df = na + nb - 2.0;
        return Some(if diff == 0.0 {
            WelchTest {
                t: 0.0,
                df,
                p_value: 1.0,
            }
        } else {
            WelchTest {
                t: if diff > 0.0 {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                },
                df,
                p_value: 0.0,
            }
        });
    }
    let t = diff / se2.sqrt();
    let df = se2 * se2 / (sa * sa / (na - 1.0) + sb * sb / (nb - 1.0));
    let p = inc_beta(df / 2.0, 0.5, df / (df + t * t)).clamp(0.0, 1.0);
    Some(WelchTest { t, df, p_value: p })
}

/// The 95% interval of `mean(a) - mean(b)` that goes with Welch's test: the difference
/// plus or minus the 0.975 t quantile at the Welch-Satterthwaite degrees of freedom times
/// its standard error (as `scipy.stats.ttest_ind(a, b, equal_var=False)
/// .confidence_interval()`). `None` with fewer than two observations in either sample or
/// zero spread in both.
pub fn welch_ci95(a: &Welford, b: &Welford) -> Option<[f64; 2]> {
    let (va, vb) = (a.variance()?, b.variance()?);
    let (na, nb) = (a.count() as f64, b.count() as f64);
    let (sa, sb) = (va / na, vb / nb);
    let se2 = sa + sb;
    if se2 <= 0.0 {
        return None;
    }
    let df = se2 * se2 / (sa * sa / (na - 1.0) + sb * sb / (nb - 1.0));
    let h = t_quantile_975(df) * se2.sqrt();
    let d = a.mean() - b.mean();
    Some([d - h, d + h])
}

/// The 95% interval of the mean paired difference `mean(a - b)` that goes with the
/// paired t-test (as `scipy.stats.ttest_rel(a, b).confidence_interval()`). `None` with
/// fewer than two pairs or unequal lengths.
pub fn paired_ci95(a: &[f64], b: &[f64]) -> Option<[f64; 2]> {
    if a.len() != b.len() {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    summarize(&d).ci95()
}

/// The paired t-test of `mean(a - b) == 0`, two-sided, on equally many observations
/// paired by index (as `scipy.stats.ttest_rel`). `None` with fewer than two pairs or
/// unequal lengths; with zero spread of the differences, the p-value is 1 for a zero mean
/// difference and 0 otherwise (`t = ±inf`), as for [`welch_test`].
pub fn paired_test(a: &[f64], b: &[f64]) -> Option<WelchTest> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let w = summarize(&d);
    let n = w.count() as f64;
    let df = n - 1.0;
    let v = w.variance()?;
    let m = w.mean();
    if v <= 0.0 {
        return Some(WelchTest {
            t: if m == 0.0 {
                0.0
            } else if m > 0.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            df,
            p_value: if m == 0.0 { 1.0 } else { 0.0 },
        });
    }
    let t = m / (v / n).sqrt();
    let p = inc_beta(df / 2.0, 0.5, df / (df + t * t)).clamp(0.0, 1.0);
    Some(WelchTest { t, df, p_value: p })
}
