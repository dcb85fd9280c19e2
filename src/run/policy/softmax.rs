//! The softmax (Boltzmann) policy:
//! `pi(a|s) = exp(Q(s,a)/tau) / sum_b exp(Q(s,b)/tau)`, computed stably as
//! `exp((Q(s,a) - max_b Q(s,b)) / tau)` so the largest term is exactly 1 (with `tau = 0.01`
//! and Q-values near 35 the naive `exp(3500)` overflows to infinity and gives NaN).
//!
//! Random numbers per choice: one `uniform()`, scaled by the sum of the weights and
//! matched against their running sum in action order.

use crate::run::policy::{Policy, max_value};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the softmax policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SoftmaxParams {
    /// Temperature tau > 0: small is nearly greedy, large nearly uniform.
    #[serde(default = "default_tau")]
    pub tau: f64,
}

fn default_tau() -> f64 {
    1.0
}

/// The built policy; keeps one scratch row of weights (allocated once).
#[derive(Clone, Debug)]
pub struct Softmax {
    inv_tau: f64,
    weights: Vec<f64>,
}

impl Softmax {
    pub fn new(tau: f64, n_actions: usize) -> Self {
        Softmax {
            // a subnormal tau would make 1/tau infinite and 0 * inf NaN: cap it
            inv_tau: (1.0 / tau).min(f64::MAX),
            weights: vec![0.0; n_actions],
        }
    }
}

/// Write the unnormalised stable weights `exp((q - max) / tau)` into `w`; returns their sum
/// (at least 1, since the maximal action's weight is exactly 1).
#[inline(always)]
fn weights(q: &[f64], inv_tau: f64, w: &mut [f64]) -> f64 {
    let m = max_value(q);
    let mut sum = 0.0;
    for (wi, &v) in w.iter_mut().zip(q) {
        let x = (v - m) * inv_tau;
        // bit-identical shortcuts: exp(0) = 1 exactly, and exp(x) is exactly 0 below -745.2
        *wi = if x == 0.0 {
            1.0
        } else if x < -745.2 {
            0.0
        } else {
            x.exp()
        };
        sum += *wi;
    }
    sum
}

impl Policy for Softmax {
    #[inline]
    fn select(&mut self, _s: usize, q: &[f64], rng: &mut RunRng) -> usize {
        let w = &mut self.weights[..q.len()];
        let sum = weights(q, self.inv_tau, w);
        let mut u = rng.uniform() * sum;
        let mut last = 0;
        for (a, &w) in w.iter().enumerate() {
            if w > 0.0 {
                if u < w {
                    return a;
                }
                u -= w;
                last = a;
            }
        }
        last // rounding left u just above the total: the last action with weight
    }

    fn probabilities(&self, _s: usize, q: &[f64], out: &mut [f64]) {
        let sum = weights(q, self.inv_tau, out);
        for o in out.iter_mut() {
            *o /= sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_temperatures_are_greedy_not_nan() {
        let p = Softmax::new(f64::from_bits(1), 3); // the smallest positive double
        let mut out = [0.0; 3];
        p.probabilities(0, &[1.0, 1.0 + 1e-12, 0.0], &mut out);
        assert_eq!(out, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn shortcuts_are_exact() {
        assert_eq!(0.0f64.exp(), 1.0);
        assert_eq!((-745.2f64).exp(), 0.0);
        assert!((-745.0f64).exp() > 0.0);
    }

    #[test]
    fn frequencies_match_probabilities() {
        let q = [1.0, 2.0, 0.5];
        let mut p = Softmax::new(1.0, 3);
        let mut probs = [0.0; 3];
        p.probabilities(0, &q, &mut probs);
        let z: f64 = q.iter().map(|v: &f64| v.exp()).sum();
        for a in 0..3 {
            assert!((probs[a] - q[a].exp() / z).abs() < 1e-12);
        }
        let mut rng = RunRng::seed_from_u64(9);
        let n = 100_000;
        let mut counts = [0usize; 3];
        for _ in 0..n {
            counts[p.select(0, &q, &mut rng)] += 1;
        }
        for a in 0..3 {
            // 5 binomial standard deviations
            let sd = (n as f64 * probs[a] * (1.0 - probs[a])).sqrt();
            assert!(
                (counts[a] as f64 - n as f64 * probs[a]).abs() < 5.0 * sd,
                "{counts:?}"
            );
        }
    }
}
