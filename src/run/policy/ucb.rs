//! Upper Confidence Bound exploration:
//! `argmax_a Q(s,a) + c * sqrt(ln N(s) / N(s,a))`, where `N(s,a)` counts the selections of
//! `a` in `s` (kept inside the policy) and `N(s) = sum_a N(s,a)`. Untried actions come
//! first, uniformly at random among them; ties of the bound are broken uniformly.
//! Every call of `select` counts as taking the action.

use crate::run::policy::{Policy, greedy_action, max_value};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of the ucb policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UcbParams {
    /// Exploration weight c >= 0 of the confidence bonus (0 is greedy after trying all).
    #[serde(default = "default_c")]
    pub c: f64,
}

fn default_c() -> f64 {
    2.0
}

/// The built policy: counts per `(s, a)` and a scratch row of bounds (allocated once).
#[derive(Clone, Debug)]
pub struct Ucb {
    c: f64,
    n_actions: usize,
    counts: Vec<u64>,
    visits: Vec<u64>,
    bounds: Vec<f64>,
}

impl Ucb {
    pub fn new(c: f64, n_states: usize, n_actions: usize) -> Self {
        Ucb {
            c,
            n_actions,
            counts: vec![0; n_states * n_actions],
            visits: vec![0; n_states],
            bounds: vec![0.0; n_actions],
        }
    }

    /// The count of `a` in `s`.
    pub fn count(&self, s: usize, a: usize) -> u64 {
        self.counts[s * self.n_actions + a]
    }

    /// The bounds of `s` into `out`, with `+inf` for untried actions.
    fn fill_bounds(&self, s: usize, q: &[f64], out: &mut [f64]) {
        let counts = &self.counts[s * self.n_actions..s * self.n_actions + q.len()];
        let ln_n = (self.visits[s].max(1) as f64).ln();
        for ((b, &n), &v) in out.iter_mut().zip(counts).zip(q) {
            *b = if n == 0 {
                f64::INFINITY
            } else {
                v + self.c * (ln_n / n as f64).sqrt()
            };
        }
    }
}

impl Policy for Ucb {
    #[inline]
    fn select(&mut self, s: usize, q: &[f64], rng: &mut RunRng) -> usize {
        let mut bounds = std::mem::take(&mut self.bounds);
        self.fill_bounds(s, q, &mut bounds[..q.len()]);
        let a = greedy_action(&bounds[..q.len()], rng);
        self.bounds = bounds;
        self.counts[s * self.n_actions + a] += 1;
        self.visits[s] += 1;
        a
    }

    /// UCB is deterministic given the counts: uniform over the maximal bounds.
    fn probabilities(&self, s: usize, q: &[f64], out: &mut [f64]) {
        self.fill_bounds(s, q, out);
        let m = max_value(out);
        let ties = out.iter().filter(|&&b| b == m).count().max(1) as f64;
        for o in out.iter_mut() {
            *o = if *o == m { 1.0 / ties } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untried_first_then_bonus() {
        let mut p = Ucb::new(1.0, 1, 3);
        let mut rng = RunRng::seed_from_u64(4);
        let q = [10.0, 0.0, 0.0];
        let mut first = [
            p.select(0, &q, &mut rng),
            p.select(0, &q, &mut rng),
            p.select(0, &q, &mut rng),
        ];
        first.sort();
        assert_eq!(first, [0, 1, 2]);
        // now all tried once: Q dominates
        assert_eq!(p.select(0, &q, &mut rng), 0);
        assert_eq!(p.count(0, 0), 2);
    }
}
