//! The compiled table form of the table-based environments (the declared MDP, the
//! random MDPs, the bandit): per state and action the list of outcomes with cumulative
//! probabilities, sampled with one `uniform()` when an action has more than one outcome,
//! rewards fixed, normal or discrete; the exact model; the start distribution (sampled by
//! `StartDist`).

use crate::run::env::start_dist::StartDist;
use crate::run::env::{Model, Step, Transition};
use crate::run::rng::RunRng;

/// A sampled reward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum RewardDist {
    Fixed(f64),
    Normal(f64, f64),
    /// `values[from..to]` with cumulative probabilities.
    Discrete(u32, u32),
}

/// One outcome of an action as a step reads it, 16 bytes (its cumulative probability
/// within the action is the entry of [`Tables::cums`] at the same index, its probability
/// that of [`Tables::probs`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Out {
    pub next: u32,
    /// 0: the reward is `reward`; `k > 0`: it is drawn from `Tables::dists[k - 1]`
    /// (whose mean is `reward`).
    dist: u32,
    pub reward: f64,
}

/// The outcome lists at most this long are sampled by counting the cumulative
/// probabilities at or below the uniform, without a branch per outcome; longer ones are
/// searched.
const COUNTED: usize = 16;

/// The number of cumulative probabilities in `cums` at or below `u`, counted without a
/// branch each (the compiler makes it vector compares): for sums that do not decrease,
/// the index of the first with `u < c`. A step counts its outcome list, a reset the
/// window its guide entry points to.
#[inline(always)]
pub(crate) fn count_at_or_below(cums: &[f64], u: f64) -> usize {
    cums.iter()
        .fold(0usize, |n, &c| n.wrapping_add((c <= u) as usize))
}
/// The compiled tables of a finite MDP with per-state action counts, shared by the
/// declared, random and bandit environments and Gymnasium's.
#[derive(Clone, Debug)]
pub(crate) struct Tables {
    pub n_actions: usize,
    /// Actions per state (1 for a terminal state).
    pub actions: Vec<usize>,
    pub terminal: Vec<bool>,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `outs`
    /// (at most [`crate::run::env::tabular_mdp::MAX_ENTRIES`] outcomes, so a `u32`).
    pub offsets: Vec<u32>,
    pub outs: Vec<Out>,
    /// The cumulative probability of each outcome within its action, beside `outs`
    /// (contiguous, so a step counts over a few cache lines).
    pub cums: Vec<f64>,
    /// The probability of each outcome, beside `outs` (off a step's path).
    pub probs: Vec<f64>,
    /// The rewards that are drawn, indexed by [`Out`]'s `dist`.
    dists: Vec<RewardDist>,
    /// `(value, probability, cumulative probability)` of discrete rewards.
    pub values: Vec<(f64, f64, f64)>,
    /// The start distribution and its sampler.
    start: StartDist,
}

impl Tables {
    /// Empty tables for `actions.len()` states.
    pub fn new(actions: Vec<usize>, terminal: Vec<bool>) -> Self {
        let n_actions = actions.iter().copied().max().unwrap_or(1).max(1);
        Tables {
            n_actions,
            offsets: vec![0],
            actions,
            terminal,
            outs: Vec::new(),
            cums: Vec::new(),
            probs: Vec::new(),
            dists: Vec::new(),
            values: Vec::new(),
            start: StartDist::default(),
        }
    }

    /// Set the start distribution, `(state, cumulative probability)` in sampling order
    /// (its probabilities, [`Tables::starts`], are the differences).
    pub fn set_start(&mut self, start: Vec<(usize, f64)>) {
        self.start = StartDist::from_cumulative(start);
    }

    /// Set the start distribution from `(state, probability)` in sampling order: these
    /// are [`Tables::starts`], and the cumulative probabilities their sums in this order.
    pub fn set_starts(&mut self, starts: Vec<(usize, f64)>) {
        self.start = StartDist::from_probabilities(starts);
    }

    /// The tables of an environment whose states all have `n_actions` actions and fixed
    /// rewards, from its outcomes `(probability, next, reward)` listed per non-terminal
    /// `(s, a)` in `outcomes` (Gymnasium's `P[s][a]` order): outcomes with the same next
    /// state and reward are merged, their probabilities added in the order listed (as
    /// [`Model`] does, so the model's floats are those of the sum in that order), outcomes
    /// of probability 0 dropped. `start` lists `(state, probability)`.
    pub fn from_outcomes(
        n_actions: usize,
        terminal: Vec<bool>,
        start: &[(usize, f64)],
        mut outcomes: impl FnMut(usize, usize, &mut Vec<(f64, usize, f64)>),
    ) -> Self {
        let n = terminal.len();
        let mut t = Tables::new(vec![n_actions; n], terminal);
        let mut buf = Vec::new();
        let mut merged: Vec<(usize, f64, RewardDist)> = Vec::new();
        for s in 0..n {
            for a in 0..n_actions {
                merged.clear();
                if !t.terminal[s] {
                    buf.clear();
                    outcomes(s, a, &mut buf);
                    for &(p, next, r) in &buf {
                        if p == 0.0 {
                            continue;
                        }
                        match merged.iter_mut().find(|m| {
                            m.0 == next
                                && matches!(m.2, RewardDist::Fixed(x) if x.to_bits() == r.to_bits())
                        }) {
                            Some(m) => m.1 += p,
                            None => merged.push((next, p, RewardDist::Fixed(r))),
                        }
                    }
                }
                t.push(merged.iter().copied());
            }
        }
        t.set_starts(start.iter().copied().filter(|e| e.1 > 0.0).collect());
        t
    }

    /// Add the outcomes `(next, probability, reward)` of the next `(s, a)` in row-major
    /// order (call once per dense entry, with no outcomes for the padding).
    pub fn push(&mut self, outcomes: impl IntoIterator<Item = (usize, f64, RewardDist)>) {
        let mut cum = 0.0;
        for (next, prob, reward) in outcomes {
            cum += prob;
            let (mean, dist) = match reward {
                RewardDist::Fixed(r) => (r, 0),
                RewardDist::Normal(m, sd) if sd > 0.0 => (m, self.push_dist(reward)),
                // A normal reward with no spread draws nothing (`draw_reward`'s rule).
                RewardDist::Normal(m, _) => (m, 0),
                RewardDist::Discrete(..) => (f64::NAN, self.push_dist(reward)),
            };
            self.outs.push(Out {
                next: next as u32,
                dist,
                reward: mean,
            });
            self.cums.push(cum);
            self.probs.push(prob);
        }
        self.offsets.push(self.outs.len() as u32);
    }

    /// Keep a drawn reward's distribution; returns its `Out::dist`.
    fn push_dist(&mut self, d: RewardDist) -> u32 {
        self.dists.push(d);
        self.dists.len() as u32
    }

    /// The reward distribution of outcome `k`.
    fn reward_of(&self, k: usize) -> RewardDist {
        let o = &self.outs[k];
        match o.dist {
            0 => RewardDist::Fixed(o.reward),
            d => self.dists[d as usize - 1],
        }
    }

    /// Add a discrete reward's values; returns its distribution.
    pub fn discrete(&mut self, values: impl IntoIterator<Item = (f64, f64)>) -> RewardDist {
        let from = self.values.len() as u32;
        let mut cum = 0.0;
        for (v, p) in values {
            cum += p;
            self.values.push((v, p, cum));
        }
        RewardDist::Discrete(from, self.values.len() as u32)
    }

    /// The start distribution as `(state, probability)`.
    pub fn starts(&self) -> Vec<(usize, f64)> {
        self.start.starts.clone()
    }

    /// A start state ([`StartDist::draw`]).
    #[inline(always)]
    pub fn reset(&self, rng: &mut RunRng) -> usize {
        self.start.draw(rng)
    }

    /// One step from `s` with action `a`: the outcome is the first whose cumulative
    /// probability exceeds one `uniform()` (none drawn for a single outcome), then the
    /// reward is drawn when it is not fixed.
    #[inline(always)]
    pub fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step {
        let i = s * self.n_actions + a;
        let (lo, hi) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
        let k = match hi.wrapping_sub(lo) {
            0 => {
                return Step {
                    next: s,
                    reward: 0.0,
                    terminal: true,
                };
            }
            1 => lo,
            n if n <= COUNTED => {
                // The first outcome with `u < cum` (it has `prob > 0`: cumulative sums
                // of probabilities >= 0 do not decrease, and rise only by a positive
                // one), counted as the number of smaller sums without a branch each.
                let u = rng.uniform();
                let below = count_at_or_below(&self.cums[lo..hi], u);
                if below < n {
                    lo + below
                } else {
                    self.last_possible(lo, hi)
                }
            }
            _ => self.search(lo, hi, rng),
        };
        let o = &self.outs[k];
        let reward = match o.dist {
            0 => o.reward,
            d => self.draw_reward(self.dists[d as usize - 1], rng),
        };
        let next = o.next as usize;
        Step {
            next,
            reward,
            terminal: self.terminal[next],
        }
    }

    /// The last outcome of positive probability in `lo .. hi` (a uniform at or past
    /// the last cumulative sum, which rounding can leave below 1).
    #[cold]
    #[inline(never)]
    fn last_possible(&self, lo: usize, hi: usize) -> usize {
        (lo..hi).rev().find(|&k| self.probs[k] > 0.0).unwrap_or(lo)
    }

    /// The outcome of a long list (more than `COUNTED`): the first with `u < cum` and a
    /// positive probability.
    #[inline(never)]
    fn search(&self, lo: usize, hi: usize, rng: &mut RunRng) -> usize {
        let u = rng.uniform();
        (lo..hi)
            .find(|&k| u < self.cums[k] && self.probs[k] > 0.0)
            .unwrap_or_else(|| self.last_possible(lo, hi))
    }

    /// A reward that is not fixed: one `normal()` for a normal reward with `sd > 0`, one
    /// `uniform()` for a discrete one.
    #[inline(never)]
    fn draw_reward(&self, d: RewardDist, rng: &mut RunRng) -> f64 {
        match d {
            RewardDist::Fixed(r) => r,
            RewardDist::Normal(m, sd) if sd > 0.0 => m + sd * rng.normal(),
            RewardDist::Normal(m, _) => m,
            RewardDist::Discrete(from, to) => {
                let vals = &self.values[from as usize..to as usize];
                let u = rng.uniform();
                vals.iter()
                    .find(|v| u < v.2 && v.1 > 0.0)
                    .or_else(|| vals.iter().rev().find(|v| v.1 > 0.0))
                    .map_or(0.0, |v| v.0)
            }
        }
    }

    pub fn model(&self) -> Model {
        let na = self.n_actions;
        Model::with_actions(
            self.actions.len(),
            na,
            self.actions.clone(),
            self.terminal.clone(),
            |s, a, buf| {
                let i = s * na + a;
                for k in self.offsets[i] as usize..self.offsets[i + 1] as usize {
                    let (next, prob) = (self.outs[k].next as usize, self.probs[k]);
                    match self.reward_of(k) {
                        RewardDist::Fixed(r) | RewardDist::Normal(r, _) => buf.push(Transition {
                            next,
                            prob,
                            reward: r,
                        }),
                        RewardDist::Discrete(from, to) => {
                            for &(v, p, _) in &self.values[from as usize..to as usize] {
                                buf.push(Transition {
                                    next,
                                    prob: prob * p,
                                    reward: v,
                                });
                            }
                        }
                    }
                }
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_picks_the_outcome_the_first_match_picks() {
        // Short (counted) and long (searched) lists, with zero probabilities among them.
        let mut t = Tables::new(vec![2, 1], vec![false, true]);
        let short = [0.0, 0.25, 0.0, 1.0 / 3.0, 0.0, 1.0 - 0.25 - 1.0 / 3.0];
        let long: Vec<f64> = (0..40)
            .map(|k| if k % 3 == 0 { 0.0 } else { 1.0 / 26.0 })
            .collect();
        for probs in [&short[..], &long[..]] {
            t.push(
                probs
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| (k % 2, p, RewardDist::Fixed(k as f64))),
            );
        }
        t.push([]);
        t.set_start(vec![(0, 1.0)]);
        for a in 0..2 {
            let (lo, hi) = (t.offsets[a] as usize, t.offsets[a + 1] as usize);
            let (mut x, mut y) = (RunRng::seed_from_u64(9), RunRng::seed_from_u64(9));
            for _ in 0..50_000 {
                let u = y.uniform();
                let want = (lo..hi)
                    .find(|&k| u < t.cums[k] && t.probs[k] > 0.0)
                    .unwrap_or_else(|| (lo..hi).rev().find(|&k| t.probs[k] > 0.0).unwrap());
                let got = t.step(0, a, &mut x).reward;
                assert_eq!(got, t.reward_of(want).fixed(), "u = {u}");
            }
        }
    }

    impl RewardDist {
        fn fixed(self) -> f64 {
            match self {
                RewardDist::Fixed(r) => r,
                _ => f64::NAN,
            }
        }
    }
}
