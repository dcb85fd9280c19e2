//! Behaviour policies and their registry.
//!
//! A policy picks an action from the Q-values of the current state. Policies are
//! concrete types behind a trait so the learners are monomorphised over them: no dynamic
//! dispatch inside the step loop. Greedy choices break ties uniformly at random
//! (as in Sutton & Barto, 2018, §2.2).
//!
//! Adding a policy: one file with its parameter struct and a [`Policy`] impl, and one
//! variant in [`PolicySpec`].

pub mod epsilon_greedy;
pub mod fixed;
pub mod greedy;
pub mod random;
pub mod softmax;
pub mod ucb;

use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A behaviour policy over the Q-values of one state.
pub trait Policy: Send {
    /// Choose an action in state `s`, whose Q-values are `q` (one per action the state
    /// has: states may have different numbers of actions).
    fn select(&mut self, s: usize, q: &[f64], rng: &mut RunRng) -> usize;

    /// Write `pi(a | s)` for every action into `out`, as long as `q` (Expected SARSA).
    fn probabilities(&self, s: usize, q: &[f64], out: &mut [f64]);
}

/// `argmax_a q[a]`, ties broken uniformly at random, in one pass without allocation.
///
/// Up to 64 actions the pass keeps the maximum and a bit mask of the actions attaining it
/// (branch-free selects); when more than one bit is set, one `below(ties)` picks the
/// `k`-th maximal action in index order. Beyond 64 actions it falls back to reservoir
/// sampling (the `k`-th tie replaces the choice with probability `1/k`).
#[inline(always)]
pub fn greedy_action(q: &[f64], rng: &mut RunRng) -> usize {
    if q.len() > 64 {
        return greedy_action_reservoir(q, rng);
    }
    let mut m = q[0];
    let mut mask = 1u64;
    for (a, &v) in q.iter().enumerate().skip(1) {
        let bit = 1u64 << a;
        mask = if v > m {
            bit
        } else if v == m {
            mask | bit
        } else {
            mask
        };
        m = if v > m { v } else { m };
    }
    let ties = mask.count_ones();
    if ties == 1 {
        return mask.trailing_zeros() as usize;
    }
    for _ in 0..rng.below(ties as usize) {
        mask &= mask - 1; // drop the lowest set bit
    }
    mask.trailing_zeros() as usize
}

fn greedy_action_reservoir(q: &[f64], rng: &mut RunRng) -> usize {
    let mut best = 0;
    let mut best_v = q[0];
    let mut ties = 1usize;
    for (a, &v) in q.iter().enumerate().skip(1) {
        if v > best_v {
            best = a;
            best_v = v;
            ties = 1;
        } else if v == best_v {
            ties += 1;
            if rng.below(ties) == 0 {
                best = a;
            }
        }
    }
    best
}

/// The largest value of `q` (NaN entries are skipped unless the first is NaN).
#[inline(always)]
pub fn max_value(q: &[f64]) -> f64 {
    let mut m = q[0];
    for &v in &q[1..] {
        m = if v > m { v } else { m };
    }
    m
}

/// Write the greedy policy's probabilities (uniform over the maximal actions) into `out`;
/// returns the number of maximal actions.
pub fn greedy_probabilities(q: &[f64], out: &mut [f64]) -> usize {
    let m = max_value(q);
    let ties = q.iter().filter(|&&v| v == m).count().max(1);
    for (o, &v) in out.iter_mut().zip(q) {
        *o = if v == m { 1.0 / ties as f64 } else { 0.0 };
    }
    ties
}

/// The registry of policies: `kind` selects one, the rest are its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PolicySpec {
    /// With probability `epsilon` a uniformly random action, otherwise the greedy one.
    EpsilonGreedy(epsilon_greedy::EpsilonGreedyParams),
    /// Boltzmann exploration with temperature `tau`, computed stably.
    Softmax(softmax::SoftmaxParams),
    /// Always the greedy action (ties broken uniformly at random).
    Greedy(greedy::GreedyParams),
    /// Upper Confidence Bound: `argmax_a Q(s,a) + c * sqrt(ln N(s) / N(s,a))`.
    Ucb(ucb::UcbParams),
    /// Every action of the state with equal probability (a fixed policy, for prediction).
    Random(random::RandomParams),
    /// A fixed policy given state by state (for prediction): an action or the
    /// probabilities of the state's actions.
    Fixed(fixed::FixedParams),
}

/// A computation generic over the concrete policy type (monomorphised).
pub trait PolicyVisitor {
    type Output;
    fn visit<P: Policy>(self, policy: P) -> Self::Output;
}

impl PolicySpec {
    /// Whether the policy ignores the values (so a prediction learner can evaluate it).
    pub fn is_fixed(&self) -> bool {
        matches!(self, PolicySpec::Random(_) | PolicySpec::Fixed(_))
    }

    /// Semantic problems of the parameters: `(path relative to the spec, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        match self {
            PolicySpec::EpsilonGreedy(p) => {
                if !(0.0..=1.0).contains(&p.epsilon) {
                    out.push((
                        "epsilon".into(),
                        format!("must be a probability in [0, 1], found {}", p.epsilon),
                    ));
                }
            }
            PolicySpec::Softmax(p) => {
                if !(p.tau.is_finite() && p.tau > 0.0) {
                    out.push((
                        "tau".into(),
                        format!("must be a finite number > 0, found {}", p.tau),
                    ));
                }
            }
            PolicySpec::Greedy(_) | PolicySpec::Random(_) => {}
            PolicySpec::Fixed(p) => p.problems(&mut out),
            PolicySpec::Ucb(p) => {
                if !(p.c.is_finite() && p.c >= 0.0) {
                    out.push((
                        "c".into(),
                        format!("must be a finite number >= 0, found {}", p.c),
                    ));
                }
            }
        }
        out
    }

    /// Build the policy for an environment of the given size and run `v` with it.
    pub fn visit<V: PolicyVisitor>(&self, n_states: usize, n_actions: usize, v: V) -> V::Output {
        match self {
            PolicySpec::EpsilonGreedy(p) => {
                v.visit(epsilon_greedy::EpsilonGreedy::new(p.epsilon, n_actions))
            }
            PolicySpec::Softmax(p) => v.visit(softmax::Softmax::new(p.tau, n_actions)),
            PolicySpec::Greedy(_) => v.visit(greedy::Greedy),
            PolicySpec::Ucb(p) => v.visit(ucb::Ucb::new(p.c, n_states, n_actions)),
            PolicySpec::Random(_) => v.visit(random::Random),
            PolicySpec::Fixed(p) => v.visit(fixed::Fixed::new(p, n_actions)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reservoir_fallback_is_uniform_too() {
        let mut rng = RunRng::seed_from_u64(3);
        let mut q = vec![0.0; 70];
        q[5] = 1.0;
        q[69] = 1.0;
        let mut c = [0usize; 2];
        for _ in 0..10_000 {
            match greedy_action(&q, &mut rng) {
                5 => c[0] += 1,
                69 => c[1] += 1,
                a => panic!("{a}"),
            }
        }
        // 5 000 expected each, sd 50
        assert!((c[0] as i64 - 5_000).abs() < 250, "{c:?}");
    }

    #[test]
    fn greedy_ties_are_uniform() {
        let mut rng = RunRng::seed_from_u64(3);
        let q = [1.0, 5.0, 2.0, 5.0, 5.0];
        let mut counts = [0usize; 5];
        for _ in 0..30_000 {
            counts[greedy_action(&q, &mut rng)] += 1;
        }
        assert_eq!(counts[0] + counts[2], 0);
        // each tie expects 10 000, sd = sqrt(30000 * 1/3 * 2/3) ~ 82; 5 sd ~ 410
        for &c in &[counts[1], counts[3], counts[4]] {
            assert!((c as i64 - 10_000).abs() < 410, "{counts:?}");
        }
        let mut out = [0.0; 5];
        assert_eq!(greedy_probabilities(&q, &mut out), 3);
        assert_eq!(out[1], 1.0 / 3.0);
        assert_eq!(out[0], 0.0);
    }

    #[test]
    fn problems() {
        use super::{epsilon_greedy::*, softmax::*, ucb::*};
        assert_eq!(
            PolicySpec::EpsilonGreedy(EpsilonGreedyParams { epsilon: 1.2 }).problems()[0].0,
            "epsilon"
        );
        assert_eq!(
            PolicySpec::Softmax(SoftmaxParams { tau: 0.0 }).problems()[0].0,
            "tau"
        );
        assert_eq!(
            PolicySpec::Softmax(SoftmaxParams { tau: f64::NAN })
                .problems()
                .len(),
            1
        );
        assert_eq!(PolicySpec::Ucb(UcbParams { c: -1.0 }).problems()[0].0, "c");
        assert!(PolicySpec::Ucb(UcbParams { c: 2.0 }).problems().is_empty());
    }
}
