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

/// One outcome of an action (its cumulative probability within the action is the
/// entry of [`Tables::cums`] at the same index).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Out {
    pub next: usize,
    pub prob: f64,
    pub reward: RewardDist,
}

/// The outcome lists at most this long are sampled by counting the cumulative
/// probabilities at or below the uniform, without a branch per outcome; longer ones are
/// searched.
const COUNTED: usize = 16;
/// A reset counts this many cumulative start probabilities from its guide entry without
/// a branch each, then goes on one by one (rarely: the guide table has four buckets per
/// start state, so a window of four entries almost always holds the answer).
const WINDOW: usize = 4;

/// The compiled tables of a finite MDP with per-state action counts, shared by the
/// declared, random and bandit environments and Gymnasium's.
#[derive(Clone, Debug)]
pub(crate) struct Tables {
    pub n_actions: usize,
    /// Actions per state (1 for a terminal state).
    pub actions: Vec<usize>,
    pub terminal: Vec<bool>,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `outs`.
    pub offsets: Vec<usize>,
    pub outs: Vec<Out>,
    /// The cumulative probability of each outcome within its action, beside `outs`
    /// (contiguous, so a step counts over a few cache lines).
    pub cums: Vec<f64>,
    /// `(value, probability, cumulative probability)` of discrete rewards.
    pub values: Vec<(f64, f64, f64)>,
    /// The start distribution as `(state, probability)`, as listed.
    starts: Vec<(usize, f64)>,
    /// The start states in sampling order, and their cumulative probabilities followed by
    /// `WINDOW` infinities (set with [`Tables::set_start`] or [`Tables::set_starts`]).
    start_states: Vec<usize>,
    start_cums: Vec<f64>,
    /// A guide table into the start distribution (Chen and Asau's indexed search):
    /// `guide[k]` is the first entry whose cumulative probability exceeds
    /// `k / guide.len()`, so a reset scans a few entries from there instead of searching
    /// all of them.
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
            cums: Vec::new(),
            values: Vec::new(),
            starts: Vec::new(),
            start_states: Vec::new(),
            start_cums: Vec::new(),
            guide: Vec::new(),
        }
    }

    /// Set the start distribution, `(state, cumulative probability)` in sampling order
    /// (its probabilities, [`Tables::starts`], are the differences), and its guide table.
    pub fn set_start(&mut self, start: Vec<(usize, f64)>) {
        let mut prev = 0.0;
        self.starts = start
            .iter()
            .map(|&(s, c)| {
                let p = c - prev;
                prev = c;
                (s, p)
            })
            .collect();
        self.compile_start(start);
    }

    /// Set the start distribution from `(state, probability)` in sampling order: these
    /// are [`Tables::starts`], and the cumulative probabilities their sums in this order.
    pub fn set_starts(&mut self, starts: Vec<(usize, f64)>) {
        let mut cum = 0.0;
        let start = starts
            .iter()
            .map(|&(s, p)| {
                cum += p;
                (s, cum)
            })
            .collect();
        self.starts = starts;
        self.compile_start(start);
    }

    fn compile_start(&mut self, start: Vec<(usize, f64)>) {
        self.start_states = start.iter().map(|e| e.0).collect();
        self.start_cums = start.iter().map(|e| e.1).collect();
        self.start_cums.extend([f64::INFINITY; WINDOW]);
        self.guide.clear();
        let n = start.len();
        // Four buckets per state (one for very long lists), and indices that fit a u32.
        let m = if n <= 1 << 16 { 4 * n } else { n };
        if n > 1 && m < u32::MAX as usize {
            self.guide = (0..m)
                .map(|k| {
                    let t = k as f64 / m as f64;
                    start.partition_point(|&(_, c)| c <= t) as u32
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
        t.set_starts(start.iter().copied().filter(|e| e.1 > 0.0).collect());
        t
    }

    /// Add the outcomes `(next, probability, reward)` of the next `(s, a)` in row-major
    /// order (call once per dense entry, with no outcomes for the padding).
    pub fn push(&mut self, outcomes: impl IntoIterator<Item = (usize, f64, RewardDist)>) {
        let mut cum = 0.0;
        for (next, prob, reward) in outcomes {
            cum += prob;
            self.outs.push(Out { next, prob, reward });
            self.cums.push(cum);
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
        self.starts.clone()
    }

    /// A start state: the first in sampling order whose cumulative probability exceeds
    /// one `uniform()` (none drawn for a single start state).
    #[inline]
    pub fn reset(&self, rng: &mut RunRng) -> usize {
        if self.start_states.len() == 1 {
            return self.start_states[0];
        }
        self.start_at(rng.uniform())
    }

    /// The start state a reset draws with uniform `u`: the first entry with `u < c`
    /// (cumulative probabilities do not decrease), else the last.
    #[inline(always)]
    fn start_at(&self, u: f64) -> usize {
        // Scanned from the guide of the bucket below `u`'s: every entry before
        // `guide[k]` has `c <= k / m <= u`, so the scan finds what a binary search would.
        // The entries at or below `u` from there are a prefix (the infinities end it),
        // counted `WINDOW` at a time.
        let i = match self.guide.len() {
            0 => self.start_cums[..self.start_states.len()].partition_point(|&c| c <= u),
            m => {
                let k = ((u * m as f64) as usize).min(m - 1).saturating_sub(1);
                let mut i = self.guide[k] as usize;
                loop {
                    let below = self.start_cums[i..i + WINDOW]
                        .iter()
                        .fold(0usize, |n, &c| n.wrapping_add((c <= u) as usize));
                    i += below;
                    if below < WINDOW {
                        break i;
                    }
                }
            }
        };
        match self.start_states.get(i) {
            Some(&s) => s,
            None => self.start_states.last().copied().unwrap_or(0),
        }
    }

    /// One step from `s` with action `a`: the outcome is the first whose cumulative
    /// probability exceeds one `uniform()` (none drawn for a single outcome), then the
    /// reward is drawn when it is not fixed.
    #[inline(always)]
    pub fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step {
        let i = s * self.n_actions + a;
        let (lo, hi) = (self.offsets[i], self.offsets[i + 1]);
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
                let below = self.cums[lo..hi]
                    .iter()
                    .fold(0usize, |n, &c| n.wrapping_add((c <= u) as usize));
                if below < n {
                    lo + below
                } else {
                    self.last_possible(lo, hi)
                }
            }
            _ => self.search(lo, hi, rng),
        };
        let o = &self.outs[k];
        let reward = match o.reward {
            RewardDist::Fixed(r) => r,
            d => self.draw_reward(d, rng),
        };
        Step {
            next: o.next,
            reward,
            terminal: self.terminal[o.next],
        }
    }

    /// The last outcome of positive probability in `lo .. hi` (a uniform at or past
    /// the last cumulative sum, which rounding can leave below 1).
    #[cold]
    #[inline(never)]
    fn last_possible(&self, lo: usize, hi: usize) -> usize {
        (lo..hi)
            .rev()
            .find(|&k| self.outs[k].prob > 0.0)
            .unwrap_or(lo)
    }

    /// The outcome of a long list (more than `COUNTED`): the first with `u < cum` and a
    /// positive probability.
    #[inline(never)]
    fn search(&self, lo: usize, hi: usize, rng: &mut RunRng) -> usize {
        let u = rng.uniform();
        (lo..hi)
            .find(|&k| u < self.cums[k] && self.outs[k].prob > 0.0)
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
            let (lo, hi) = (t.offsets[a], t.offsets[a + 1]);
            let (mut x, mut y) = (RunRng::seed_from_u64(9), RunRng::seed_from_u64(9));
            for _ in 0..50_000 {
                let u = y.uniform();
                let want = (lo..hi)
                    .find(|&k| u < t.cums[k] && t.outs[k].prob > 0.0)
                    .unwrap_or_else(|| (lo..hi).rev().find(|&k| t.outs[k].prob > 0.0).unwrap());
                let got = t.step(0, a, &mut x).reward;
                assert_eq!(got, t.outs[want].reward.fixed(), "u = {u}");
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

    /// What a binary search over the cumulative probabilities draws with `u` (the
    /// definition of sampling by the inverse distribution function).
    fn searched(start: &[(usize, f64)], u: f64) -> usize {
        let i = start.partition_point(|&(_, c)| c <= u);
        start.get(i).or(start.last()).map_or(0, |&(s, _)| s)
    }

    /// `u` and its neighbouring floats on both sides.
    fn around(u: f64) -> [f64; 3] {
        [u.next_down().max(0.0), u, u.next_up()]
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
            assert_eq!(t.reset(&mut a), searched(&start, u), "u = {u}");
        }
        // At the bucket edges themselves, at every cumulative probability, and beside them.
        let m = t.guide.len();
        assert_eq!(m, 4 * start.len());
        let edges = (0..=m).map(|k| k as f64 / m as f64);
        for u in edges.chain(start.iter().map(|e| e.1)).flat_map(around) {
            if u < 1.0 {
                assert_eq!(t.start_at(u), searched(&start, u), "u = {u}");
            }
            let g = ((u * m as f64) as usize).min(m - 1).saturating_sub(1);
            assert!(start[..t.guide[g] as usize].iter().all(|e| e.1 <= u));
        }
    }

    #[test]
    fn a_reset_past_its_window_goes_on_to_the_answer() {
        // Forty states of probability 1e-6 in one bucket: the counted window of four is
        // passed ten times over; then zero probabilities (equal sums) and a long tail.
        let mut probs = vec![1e-6; 40];
        probs.extend([0.0, 0.0, 0.3]);
        probs.extend(std::iter::repeat_n((1.0 - 0.3 - 40e-6) / 57.0, 57));
        let mut t = Tables::new(vec![1; probs.len()], vec![false; probs.len()]);
        t.set_starts(probs.iter().copied().enumerate().collect());
        assert_eq!(t.starts().len(), probs.len());
        let start: Vec<(usize, f64)> = t
            .start_states
            .iter()
            .zip(&t.start_cums)
            .map(|(&s, &c)| (s, c))
            .collect();
        let fine = (0..=2000).map(|k| k as f64 * 25e-9);
        let cums = start.iter().map(|e| e.1);
        let mut rng = RunRng::seed_from_u64(5);
        let draws = (0..100_000).map(|_| rng.uniform()).collect::<Vec<_>>();
        for u in fine.chain(cums).flat_map(around).chain(draws) {
            if u < 1.0 {
                assert_eq!(t.start_at(u), searched(&start, u), "u = {u}");
            }
        }
        // The zero-probability states are never drawn.
        assert!((0..100_000).all(|k| !matches!(t.start_at(k as f64 / 1e5), 40 | 41)));
    }
}
