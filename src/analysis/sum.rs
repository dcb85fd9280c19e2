//! Exact sums: the mean rlsuite stores is the exact mean rounded once, so that rounding
//! it for display gives the digit a hand computation gives (`3261 / 20` is stored as
//! `163.05`, not `163.04999999999998`).
//!
//! [`fsum`] is Shewchuk's exact summation with a final correctly rounded result (the
//! algorithm of Python's `math.fsum`): the sum of the values as if computed in infinite
//! precision, rounded once to the nearest double. Values are added in the order given, so
//! the result is also independent of that order. [`Neumaier`] is the compensated running
//! sum of online accumulators (a curve point over repetitions), exact to within one
//! rounding for the sums rlsuite makes, without allocating.

/// The correctly rounded sum of `xs` (an infinity or NaN among them: their plain sum).
pub fn fsum(xs: impl IntoIterator<Item = f64>) -> f64 {
    let mut partials: Vec<f64> = Vec::new();
    let mut special: Option<f64> = None;
    for x in xs {
        if !x.is_finite() {
            special = Some(special.unwrap_or(0.0) + x);
            continue;
        }
        let mut x = x;
        let mut i = 0;
        for j in 0..partials.len() {
            let mut y = partials[j];
            if x.abs() < y.abs() {
                std::mem::swap(&mut x, &mut y);
            }
            let hi = x + y;
            let lo = y - (hi - x);
            if lo != 0.0 {
                partials[i] = lo;
                i += 1;
            }
            x = hi;
        }
        partials.truncate(i);
        partials.push(x);
    }
    if let Some(s) = special {
        return s;
    }
    // Add the partials from the largest down, stopping at the first inexact addition,
    // then correct a result that lies exactly half-way (round-half-even of the sum).
    let Some(mut n) = partials.len().checked_sub(1) else {
        return 0.0;
    };
    let mut hi = partials[n];
    let mut lo = 0.0;
    while n > 0 {
        let x = hi;
        n -= 1;
        let y = partials[n];
        hi = x + y;
        lo = y - (hi - x);
        if lo != 0.0 {
            break;
        }
    }
    if n > 0 && ((lo < 0.0 && partials[n - 1] < 0.0) || (lo > 0.0 && partials[n - 1] > 0.0)) {
        let y = lo * 2.0;
        let x = hi + y;
        if y == x - hi {
            hi = x;
        }
    }
    hi
}

/// The exact mean of `xs`, rounded once (0 for none).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    fsum(xs.iter().copied()) / xs.len() as f64
}

/// The mean of integer counts: summed exactly in integers, divided once.
pub fn mean_u64(xs: &[u64]) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    let s: u128 = xs.iter().map(|&x| x as u128).sum();
    s as f64 / xs.len() as f64
}

/// A compensated running sum (Neumaier's variant of Kahan summation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Neumaier {
    sum: f64,
    c: f64,
}

impl Neumaier {
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// The sum.
    #[inline]
    pub fn value(&self) -> f64 {
        let v = self.sum + self.c;
        // An infinity or NaN: the compensation is meaningless.
        if v.is_finite() { v } else { self.sum }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fsum_is_exact_where_the_naive_sum_is_off_in_the_last_bit() {
        let naive = |xs: &[f64]| xs.iter().sum::<f64>();
        // Each: values, exact sum (as Python's math.fsum gives it).
        let cases: [(&[f64], f64); 5] = [
            (&[0.1, 0.2, 0.3], 0.6),
            (&[0.1; 10], 1.0),
            (&[1e16, 1.0, -1e16], 1.0),
            (&[1e100, 1.0, -1e100, 1e-100, 1e50, -1.0, -1e50], 1e-100),
            (&[2.0f64.powi(53), 1.0, 1.0], 2.0f64.powi(53) + 2.0),
        ];
        for (xs, exact) in cases {
            assert_eq!(fsum(xs.iter().copied()), exact, "{xs:?}");
            assert_ne!(naive(xs), exact, "{xs:?}: the case tests nothing");
        }
        // Half-way: 2^53 + 1 + 2^-30 rounds up to 2^53 + 2 (the partials' correction).
        let xs = [2.0f64.powi(53), 1.0, 2.0f64.powi(-30)];
        assert_eq!(fsum(xs), 2.0f64.powi(53) + 2.0);
        assert_eq!(fsum([]), 0.0);
        assert!(fsum([1.0, f64::NAN]).is_nan());
        assert_eq!(fsum([1.0, f64::INFINITY]), f64::INFINITY);
    }

    #[test]
    fn the_mean_of_the_windy_sarsa_episode_counts_is_163_05() {
        // 20 repetitions whose episode counts add up to 3261: the exact mean 163.05 is
        // what the report must round from (a running mean gave 163.04999999999998).
        let mut counts = vec![163u64; 20];
        counts[0] += 1;
        assert_eq!(counts.iter().sum::<u64>(), 3261);
        assert_eq!(mean_u64(&counts), 163.05);
        let as_f: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
        assert_eq!(mean(&as_f), 163.05);
        assert_eq!(format!("{:.1}", mean(&as_f)), "163.1");
    }

    #[test]
    fn neumaier_compensates_what_a_plain_running_sum_loses() {
        let mut n = Neumaier::default();
        let mut plain = 0.0;
        for x in [1e16, 1.0, 1.0, -1e16] {
            n.add(x);
            plain += x;
        }
        assert_eq!(n.value(), 2.0);
        assert_ne!(plain, 2.0);
        let mut n = Neumaier::default();
        for _ in 0..10 {
            n.add(0.1);
        }
        assert_eq!(n.value(), 1.0);
    }
}
