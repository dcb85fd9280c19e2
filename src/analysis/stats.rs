//! Statistics: running mean and variance (Welford), Student-t quantiles and CDF, and
//! Welch's two-sample t-test.
//!
//! Everything here is deterministic: reductions happen in the order values are pushed.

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

/// `t_{0.975, df}` for integer `df = 1..=30` (values of scipy.stats.t.ppf(0.975, df),
/// scipy 1.17.1).
const T975: [f64; 30] = [
    12.706204736174694,
    4.302652729749462,
    3.1824463052837078,
    2.7764451051977934,
    2.5705818356363146,
    2.4469118511449786,
    2.364624251592784,
    2.306004135204166,
    2.262157162798205,
    2.228138851986274,
    2.200985160091639,
    2.1788128296672284,
    2.1603686564627913,
    2.144786687917804,
    2.131449545559776,
    2.1199052992212546,
    2.1098155778333156,
    2.1009220402410382,
    2.0930240544083087,
    2.085963447265864,
    2.0796138447276795,
    2.0738730679040254,
    2.0686576104190486,
    2.0638985616280245,
    2.0595385527532972,
    2.0555294386428735,
    2.0518305164802846,
    2.0484071417952454,
    2.045229642132703,
    2.0422724563012378,
];

/// The 0.975 quantile of Student's t with `df` degrees of freedom (any real `df > 0`).
///
/// Integer `df <= 30` come from a table; otherwise the quantile is found by Newton's
/// method on the exact CDF (via the regularised incomplete beta function), started from
/// the Cornish-Fisher expansion. Accurate to about 1e-12.
pub fn t_quantile_975(df: f64) -> f64 {
    if df.fract() == 0.0 && (1.0..=30.0).contains(&df) {
        return T975[df as usize - 1];
    }
    t_quantile(0.975, df)
}

/// The `p` quantile of Student's t with `df > 0` degrees of freedom, `0 < p < 1`.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0 && df > 0.0, "t_quantile({p}, {df})");
    if p == 0.5 {
        return 0.0;
    }
    if p < 0.5 {
        return -t_quantile(1.0 - p, df);
    }
    if !df.is_finite() || df > 1e7 {
        return normal_quantile(p);
    }
    // Cornish-Fisher start (Abramowitz & Stegun 26.7.5), good for df >= 3 or so.
    let z = normal_quantile(p);
    let g1 = (z.powi(3) + z) / 4.0;
    let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
    let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
    let mut t = z + g1 / df + g2 / (df * df) + g3 / (df * df * df);
    if !(t.is_finite() && t > 0.0) || df < 2.0 {
        // Bisection fallback bracket for very small df.
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        while t_cdf(hi, df) < p {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if t_cdf(mid, df) < p {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        t = 0.5 * (lo + hi);
    }
    for _ in 0..50 {
        let f = t_cdf(t, df) - p;
        let d = t_pdf(t, df);
        if d <= 0.0 {
            break;
        }
        let step = f / d;
        t -= step;
        if step.abs() <= 1e-14 * t.abs().max(1.0) {
            break;
        }
    }
    t
}

/// Density of Student's t.
pub fn t_pdf(t: f64, df: f64) -> f64 {
    let ln = ln_gamma((df + 1.0) / 2.0)
        - ln_gamma(df / 2.0)
        - 0.5 * (df * std::f64::consts::PI).ln()
        - (df + 1.0) / 2.0 * (1.0 + t * t / df).ln();
    ln.exp()
}

/// CDF of Student's t with `df > 0` (real) degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let x = df / (df + t * t);
    let tail = 0.5 * inc_beta(df / 2.0, 0.5, x);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// The standard normal quantile (Acklam's algorithm refined by one Halley step; ~1e-15).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let pl = 0.02425;
    let x = if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // One Halley refinement with the complementary error function.
    let e = 0.5 * erfc(-x / std::f64::consts::SQRT_2) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

/// The standard normal CDF, `0.5 erfc(-x / sqrt 2)` (scipy's `ndtr`).
pub fn normal_cdf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x == f64::INFINITY {
        return 1.0;
    }
    if x == f64::NEG_INFINITY {
        return 0.0;
    }
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Complementary error function: Maclaurin series of `erf` for `|x| < 3`, Lentz's
/// continued fraction beyond (relative error ~1e-13).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let r = if z < 3.0 {
        let mut term = z;
        let mut sum = z;
        let z2 = z * z;
        for n in 1..200 {
            term *= -z2 / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        1.0 - sum * 2.0 / std::f64::consts::PI.sqrt()
    } else {
        // erfc(z) = exp(-z^2)/sqrt(pi) * 1/(z + (1/2)/(z + 1/(z + (3/2)/(z + ...))))
        const TINY: f64 = 1e-300;
        let mut f = z;
        let mut c = z;
        let mut d = 0.0;
        for k in 1..300 {
            let a = k as f64 / 2.0;
            d = z + a * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = z + a / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let del = c * d;
            f *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (-z * z).exp() / std::f64::consts::PI.sqrt() / f
    };
    if x >= 0.0 { r } else { 2.0 - r }
}

/// `ln Gamma(x)` for `x > 0` (Lanczos approximation, g = 7, 9 terms; ~1e-15 relative).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEF: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.5203681218851,
        -1259.1392167224028,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507343278686905,
        -0.13857109526572012,
        9.984_369_578_019_572e-6,
        1.5056327351493116e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = COEF[0];
    let t = x + G + 0.5;
    for (i, &c) in COEF.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function `I_x(a, b)` (continued fraction, Lentz).
pub fn inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let qab = a + b;
    let qap = a + 1.0;
    let qam = a - 1.0;
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    // One step of the modified Lentz method with coefficient `aa`: updates `c` and `d`
    // and returns the factor that multiplies `h`.
    let lentz = |aa: f64, c: &mut f64, d: &mut f64| -> f64 {
        *d = 1.0 + aa * *d;
        if d.abs() < TINY {
            *d = TINY;
        }
        *c = 1.0 + aa / *c;
        if c.abs() < TINY {
            *c = TINY;
        }
        *d = 1.0 / *d;
        *d * *c
    };
    for m in 1..=1000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        h *= lentz(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let del = lentz(
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
            &mut c,
            &mut d,
        );
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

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

#[cfg(test)]
mod tests {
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
