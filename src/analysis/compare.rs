//! Robust aggregates and comparisons of per-repetition scalars: median, interquartile
//! mean (IQM), probability of improvement with a bootstrap interval, Holm's correction of
//! several p-values, and the one-sided one-sample t-test of a mean against a bound.
//!
//! Definitions follow rliable (Agarwal et al. 2021): the IQM is the 25% trimmed mean of
//! `scipy.stats.trim_mean(x, 0.25)` (`floor(n / 4)` values cut from each end), and the
//! probability of improvement of X over Y is `P(X > Y) + P(X = Y) / 2` over all pairs of
//! one repetition of each (the Mann-Whitney U statistic divided by `n m`).

use crate::analysis::bootstrap;
use crate::analysis::stats::{mean, t_cdf};

/// The median (the mean of the two middle values for an even count); `None` when empty.
pub fn median(xs: &[f64]) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let mut s = xs.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Some(if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    })
}

/// The interquartile mean: the mean of the sorted values without the `floor(n / 4)`
/// lowest and highest (`scipy.stats.trim_mean(x, 0.25)`); `None` when empty.
pub fn iqm(xs: &[f64]) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let mut s = xs.to_vec();
    Some(iqm_in_place(&mut s))
}

/// The IQM of `xs`, sorting it in place (non-empty).
pub fn iqm_in_place(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    let cut = xs.len() / 4;
    mean(&xs[cut..xs.len() - cut])
}

/// `P(X > Y) + P(X = Y) / 2` for one value of `x` and one of `y` drawn uniformly; `None`
/// when either is empty. `O((n + m) log(n + m))`: both are sorted and merged.
pub fn probability_of_improvement(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.is_empty() || y.is_empty() {
        return None;
    }
    let mut xs = x.to_vec();
    let mut ys = y.to_vec();
    Some(poi_sorting(&mut xs, &mut ys))
}

fn poi_sorting(xs: &mut [f64], ys: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    // For each x: the y strictly below it and those equal to it.
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut wins = 0.0;
    for &v in xs.iter() {
        while lo < ys.len() && ys[lo] < v {
            lo += 1;
        }
        if hi < lo {
            hi = lo;
        }
        while hi < ys.len() && ys[hi] <= v {
            hi += 1;
        }
        wins += lo as f64 + 0.5 * (hi - lo) as f64;
    }
    wins / (xs.len() as f64 * ys.len() as f64)
}

/// The probability of improvement with a 95% percentile bootstrap interval: each
/// resample draws `x` and `y` independently with replacement (the stratified bootstrap of
/// rliable), from the generator of `(seed, what)`.
pub fn probability_of_improvement_ci(
    x: &[f64],
    y: &[f64],
    seed: u64,
    what: &str,
    resamples: u32,
) -> Option<(f64, Option<[f64; 2]>)> {
    let p = probability_of_improvement(x, y)?;
    if x.len() < 2 || y.len() < 2 || resamples == 0 {
        return Some((p, None));
    }
    let mut rng = bootstrap::generator(seed, what);
    // Each resample is a multiset of the data, so it is enough to count how often each
    // value is drawn: with `x` and `y` sorted once, a resample's wins are
    // `sum_i cx_i (Y_<(x_i) + Y_=(x_i) / 2)` from prefix sums of the `y` counts, in
    // O(n + m) without sorting. The sums are of halves of integers, so exact: the value
    // equals that of sorting and merging each resample.
    let order = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut pos = vec![0usize; v.len()];
        for (k, &i) in idx.iter().enumerate() {
            pos[i] = k;
        }
        let sorted: Vec<f64> = idx.iter().map(|&i| v[i]).collect();
        (pos, sorted)
    };
    let (px, xs) = order(x);
    let (py, ys) = order(y);
    // For each sorted x: how many sorted y lie strictly below it, and at or below it.
    let below: Vec<(usize, usize)> = xs
        .iter()
        .map(|&v| {
            (
                ys.partition_point(|&w| w < v),
                ys.partition_point(|&w| w <= v),
            )
        })
        .collect();
    let (n, m) = (x.len(), y.len());
    let mut cx = vec![0u32; n];
    let mut cy = vec![0u32; m];
    let mut prefix = vec![0u64; m + 1];
    let mut dist = Vec::with_capacity(resamples as usize);
    for _ in 0..resamples {
        cx.fill(0);
        cy.fill(0);
        for _ in 0..n {
            cx[px[rng.below(n)]] += 1;
        }
        for _ in 0..m {
            cy[py[rng.below(m)]] += 1;
        }
        for j in 0..m {
            prefix[j + 1] = prefix[j] + cy[j] as u64;
        }
        let mut twice_wins = 0u64;
        for (i, &(lo, hi)) in below.iter().enumerate() {
            let c = cx[i] as u64;
            if c > 0 {
                twice_wins += c * (2 * prefix[lo] + (prefix[hi] - prefix[lo]));
            }
        }
        dist.push(twice_wins as f64 / (2.0 * n as f64 * m as f64));
    }
    Some((p, Some(bootstrap::percentile_95(&mut dist))))
}

/// The probability of improvement over pairs (`x[i]` against `y[i]`: the repetitions
/// share their problem): `P(x_i > y_i) + P(x_i = y_i) / 2` over the pairs, with a seeded
/// percentile bootstrap interval resampling whole pairs. `None` for no pairs or unequal
/// lengths; no interval with fewer than two pairs or no resamples.
pub fn paired_probability_of_improvement_ci(
    x: &[f64],
    y: &[f64],
    seed: u64,
    what: &str,
    resamples: u32,
) -> Option<(f64, Option<[f64; 2]>)> {
    if x.is_empty() || x.len() != y.len() {
        return None;
    }
    // Twice the score of each pair: 2 (win), 1 (tie), 0.
    let score: Vec<u64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| match a.total_cmp(b) {
            std::cmp::Ordering::Greater => 2,
            std::cmp::Ordering::Equal => 1,
            std::cmp::Ordering::Less => 0,
        })
        .collect();
    let n = score.len();
    let p = score.iter().sum::<u64>() as f64 / (2.0 * n as f64);
    if n < 2 || resamples == 0 {
        return Some((p, None));
    }
    let mut rng = bootstrap::generator(seed, what);
    let mut dist = Vec::with_capacity(resamples as usize);
    for _ in 0..resamples {
        let twice: u64 = (0..n).map(|_| score[rng.below(n)]).sum();
        dist.push(twice as f64 / (2.0 * n as f64));
    }
    Some((p, Some(bootstrap::percentile_95(&mut dist))))
}

/// The 95% percentile bootstrap interval of the mean paired difference `mean(x - y)`:
/// `resamples` resamples of whole pairs (as `scipy.stats.bootstrap((x, y), ...,
/// paired=True, method="percentile")`), seeded by `seed` and `what`. `None` with fewer
/// than two pairs, unequal lengths or no resamples.
pub fn paired_difference_ci(
    x: &[f64],
    y: &[f64],
    seed: u64,
    what: &str,
    resamples: u32,
) -> Option<[f64; 2]> {
    if x.len() != y.len() || x.len() < 2 || resamples == 0 {
        return None;
    }
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    let n = d.len();
    let mut rng = bootstrap::generator(seed, what);
    let mut dist = Vec::with_capacity(resamples as usize);
    let mut pick = Vec::with_capacity(n);
    for _ in 0..resamples {
        pick.clear();
        pick.extend((0..n).map(|_| d[rng.below(n)]));
        dist.push(crate::analysis::sum::mean(&pick));
    }
    Some(bootstrap::percentile_95(&mut dist))
}

/// Holm's step-down adjustment of `p` (in the given order): the `i`-th smallest becomes
/// `max_{j <= i} min(1, (m - j + 1) p_(j))` (as `statsmodels`' `multipletests(method="holm")`).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let mut out = vec![0.0; m];
    let mut running: f64 = 0.0;
    for (j, &i) in order.iter().enumerate() {
        let adj = ((m - j) as f64 * p[i]).min(1.0);
        running = running.max(adj);
        out[i] = running;
    }
    out
}

/// One-sided one-sample t-test of `mean(xs)` against `bound`: the p-value of
/// "the mean is above `bound`" (`greater = true`) or below it. `None` with fewer than
/// two values; with zero spread, 0 or 1 by which side the mean lies.
pub fn one_sample_p(xs: &[f64], bound: f64, greater: bool) -> Option<f64> {
    let w = crate::analysis::stats::summarize(xs);
    let v = w.variance()?;
    let n = w.count() as f64;
    let d = if greater {
        w.mean() - bound
    } else {
        bound - w.mean()
    };
    if v <= 0.0 {
        return Some(if d > 0.0 { 0.0 } else { 1.0 });
    }
    let t = d / (v / n).sqrt();
    Some(1.0 - t_cdf(t, n - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_iqm_by_hand() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        // n = 8: cut 2 from each end of 1..8 -> mean(3, 4, 5, 6).
        let x: Vec<f64> = (1..=8).rev().map(f64::from).collect();
        assert_eq!(iqm(&x), Some(4.5));
        // n = 3: nothing cut.
        assert_eq!(iqm(&[1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(iqm(&[]), None);
    }

    #[test]
    fn probability_of_improvement_counts_pairs() {
        // Pairs (x > y): 2 > 1, 3 > 1, 3 > 2; ties: 2 = 2 -> (3 + 0.5) / 6.
        let p = probability_of_improvement(&[2.0, 3.0], &[1.0, 2.0, 5.0]).unwrap();
        assert!((p - 3.5 / 6.0).abs() < 1e-15);
        let same = probability_of_improvement(&[1.0, 1.0], &[1.0]).unwrap();
        assert_eq!(same, 0.5);
    }

    #[test]
    fn counted_resamples_equal_sorted_resamples() {
        // The counting bootstrap against a direct one with the same draws.
        let x = [3.0, 1.0, 2.0, 2.0, 5.0, -1.0];
        let y = [2.0, 2.0, 0.0, 4.0, 1.0];
        let (_, ci) = probability_of_improvement_ci(&x, &y, 9, "w", 300).unwrap();
        let mut rng = bootstrap::generator(9, "w");
        let mut dist: Vec<f64> = (0..300)
            .map(|_| {
                let mut bx: Vec<f64> = (0..x.len()).map(|_| x[rng.below(x.len())]).collect();
                let mut by: Vec<f64> = (0..y.len()).map(|_| y[rng.below(y.len())]).collect();
                poi_sorting(&mut bx, &mut by)
            })
            .collect();
        dist.sort_by(f64::total_cmp);
        let want = [
            bootstrap::quantile_sorted(&dist, 0.025),
            bootstrap::quantile_sorted(&dist, 0.975),
        ];
        assert_eq!(ci, Some(want));
    }

    #[test]
    fn holm_by_hand() {
        let p = [0.01, 0.04, 0.03, 0.2];
        let h = holm(&p);
        // Sorted: 0.01*4 = 0.04, 0.03*3 = 0.09, 0.04*2 = 0.08 -> 0.09, 0.2*1 -> 0.2.
        let want = [0.04, 0.09, 0.09, 0.2];
        for (a, b) in h.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{h:?}");
        }
    }

    #[test]
    fn one_sample_test_sides() {
        let x = [1.0, 2.0, 3.0, 4.0];
        let up = one_sample_p(&x, 0.0, true).unwrap();
        let down = one_sample_p(&x, 0.0, false).unwrap();
        assert!(up < 0.02 && (up + down - 1.0).abs() < 1e-12);
        assert_eq!(one_sample_p(&[1.0, 1.0], 0.0, true), Some(0.0));
    }
}
