//! The compiled table form of the table-based environments (the declared MDP, the
//! random MDPs, the bandit): per state and action the list of outcomes with cumulative
//! probabilities, sampled with one `uniform()` when an action has more than one outcome,
//! rewards fixed, normal or discrete; the exact model; the start distribution.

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

/// One outcome with its cumulative probability within its action.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Out {
    pub next: usize,
    pub prob: f64,
    pub cum: f64,
    pub reward: RewardDist,
}

/// The compiled tables of a finite MDP with per-state action counts, shared by the
/// declared, random and bandit environments.
#[derive(Clone, Debug)]
pub(crate) struct Tables {
    pub n_actions: usize,
    /// Actions per state (1 for a terminal state).
    pub actions: Vec<usize>,
    pub terminal: Vec<bool>,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `outs`.
    pub offsets: Vec<usize>,
    pub outs: Vec<Out>,
    /// `(value, probability, cumulative probability)` of discrete rewards.
    pub values: Vec<(f64, f64, f64)>,
    /// `(state, cumulative probability)` of the start distribution (set with
    /// [`Tables::set_start`]).
    pub start: Vec<(usize, f64)>,
    /// A guide table into `start` (Chen and Asau's indexed search): `guide[k]` is the
    /// first entry whose cumulative probability exceeds `k / guide.len()`, so a reset
    /// scans a few entries from there instead of searching all of them.
    guide: Vec<u32>,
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
            values: Vec::new(),
            start: Vec::new(),
            guide: Vec::new(),
        }
    }

    /// Set the start distribution, `(state, cumulative probability)` in sampling order,
    /// and its guide table (for more than one state).
    pub fn set_start(&mut self, start: Vec<(usize, f64)>) {
        self.start = start;
        self.guide.clear();
        let n = self.start.len();
        if n > 1 && n < u32::MAX as usize {
            self.guide = (0..n)
                .map(|k| {
                    let t = k as f64 / n as f64;
                    self.start.partition_point(|&(_, c)| c <= t) as u32
                })
                .collect();
        }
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
        let mut cum = 0.0;
        t.set_start(
            start
                .iter()
                .filter(|(_, p)| *p > 0.0)
                .map(|&(s, p)| {
                    cum += p;
                    (s, cum)
                })
                .collect(),
        );
        t
    }

    /// Add the outcomes `(next, probability, reward)` of the next `(s, a)` in row-major
    /// order (call once per dense entry, with no outcomes for the padding).
    pub fn push(&mut self, outcomes: impl IntoIterator<Item = (usize, f64, RewardDist)>) {
        let mut cum = 0.0;
        for (next, prob, reward) in outcomes {
            cum += prob;
            self.outs.push(Out {
                next,
                prob,
                cum,
                reward,
            });
        }
        self.offsets.push(self.outs.len());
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
        let mut prev = 0.0;
        self.start
            .iter()
            .map(|&(s, c)| {
                let p = c - prev;
                prev = c;
                (s, p)
            })
            .collect()
    }

    #[inline]
    pub fn reset(&self, rng: &mut RunRng) -> usize {
        if self.start.len() == 1 {
            return self.start[0].0;
        }
        let u = rng.uniform();
        // The first entry with `u < c` (cumulative probabilities do not decrease),
        // scanned from the guide of the bucket below `u`'s: every entry before
        // `guide[k]` has `c <= k / n <= u`, so the scan finds what a binary search would.
        let i = match self.guide.len() {
            0 => self.start.partition_point(|&(_, c)| c <= u),
            n => {
                let k = ((u * n as f64) as usize).min(n - 1).saturating_sub(1);
                let mut i = self.guide[k] as usize;
                while i < self.start.len() && self.start[i].1 <= u {
                    i += 1;
                }
                i
            }
        };
        self.start
            .get(i)
            .or(self.start.last())
            .map_or(0, |&(s, _)| s)
    }

    #[inline]
    pub fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step {
        let i = s * self.n_actions + a;
        let outs = &self.outs[self.offsets[i]..self.offsets[i + 1]];
        let o = match outs {
            [] => {
                return Step {
                    next: s,
                    reward: 0.0,
                    terminal: true,
                };
            }
            [o] => o,
            _ => {
                let u = rng.uniform();
                // The first outcome with `u < cum` (it has `prob > 0`: cumulative sums
                // of probabilities >= 0 do not decrease, and rise only by a positive
                // one); a short list counts the smaller sums without a branch per outcome.
                let i = if outs.len() <= 16 {
                    outs.iter().map(|o| (o.cum <= u) as usize).sum()
                } else {
                    outs.iter()
                        .position(|o| u < o.cum && o.prob > 0.0)
                        .unwrap_or(outs.len())
                };
                match outs.get(i) {
                    Some(o) => o,
                    None => outs.iter().rev().find(|o| o.prob > 0.0).unwrap_or(&outs[0]),
                }
            }
        };
        let reward = match o.reward {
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
        };
        Step {
            next: o.next,
            reward,
            terminal: self.terminal[o.next],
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
                for o in &self.outs[self.offsets[i]..self.offsets[i + 1]] {
                    match o.reward {
                        RewardDist::Fixed(r) | RewardDist::Normal(r, _) => buf.push(Transition {
                            next: o.next,
                            prob: o.prob,
                            reward: r,
                        }),
                        RewardDist::Discrete(from, to) => {
                            for &(v, p, _) in &self.values[from as usize..to as usize] {
                                buf.push(Transition {
                                    next: o.next,
                                    prob: o.prob * p,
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
            let outs = &t.outs[t.offsets[a]..t.offsets[a + 1]];
            let (mut x, mut y) = (RunRng::seed_from_u64(9), RunRng::seed_from_u64(9));
            for _ in 0..50_000 {
                let u = y.uniform();
                let want = outs
                    .iter()
                    .find(|o| u < o.cum && o.prob > 0.0)
                    .unwrap_or_else(|| outs.iter().rev().find(|o| o.prob > 0.0).unwrap());
                assert_eq!(t.step(0, a, &mut x).reward, want.reward.fixed(), "u = {u}");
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

    #[test]
    fn the_guided_reset_draws_what_a_binary_search_draws() {
        // Uneven cumulative probabilities, with rounding, and a last one short of 1.
        let mut t = Tables::new(vec![1; 300], vec![false; 300]);
        let mut cum = 0.0;
        let start: Vec<(usize, f64)> = (0..300)
            .map(|s| {
                cum += if s % 7 == 0 { 0.01 } else { 0.57 / 257.0 } * 0.999_999;
                (s, cum)
            })
            .collect();
        t.set_start(start.clone());
        let mut a = RunRng::seed_from_u64(3);
        let mut b = RunRng::seed_from_u64(3);
        for _ in 0..200_000 {
            let u = b.uniform();
            let i = start.partition_point(|&(_, c)| c <= u);
            let want = start.get(i).or(start.last()).map_or(0, |&(s, _)| s);
            assert_eq!(t.reset(&mut a), want, "u = {u}");
        }
        // At the bucket edges themselves.
        for k in 0..=600 {
            let u = k as f64 / 600.0;
            let n = t.guide.len();
            let g = ((u * n as f64) as usize).min(n - 1).saturating_sub(1);
            assert!(start[..t.guide[g] as usize].iter().all(|e| e.1 <= u));
        }
    }
}
