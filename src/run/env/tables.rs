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
/// A reset that its guide entry does not answer counts this many cumulative start
/// probabilities from there without a branch each, then the next as many (rarely: the
/// guide has at least four buckets per start state, so few buckets hold more than one
/// boundary).
const WINDOW: usize = 4;
/// The guide's buckets per start state, at least (their number is a power of two).
const BUCKETS: usize = 4;
/// The guide's most buckets (a million start states share them, a few boundaries each).
const MAX_GUIDE_BITS: u32 = 18;
/// A guide entry with this bit set is the start state itself: every uniform in its
/// bucket draws it.
const DIRECT: u32 = 1 << 31;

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
    /// The start distribution as `(state, probability)`, as listed.
    starts: Vec<(usize, f64)>,
    /// The start states in sampling order, and their cumulative probabilities followed by
    /// `WINDOW` infinities (set with [`Tables::set_start`] or [`Tables::set_starts`]).
    start_states: Vec<usize>,
    start_cums: Vec<f64>,
    /// A guide table into the start distribution (Chen and Asau's indexed search) of
    /// `2^b` buckets, looked up with the top `b` bits of the reset's random word, which
    /// are the bucket `floor(u * 2^b)` of its uniform `u`: for a bucket
    /// `[k / 2^b, (k + 1) / 2^b)` inside one start state's interval of cumulative
    /// probability, `guide[k]` is that state with [`DIRECT`] set, so most resets are one
    /// load; otherwise it is the first entry whose cumulative probability exceeds
    /// `k / 2^b`, and the reset counts entries from there.
    guide: Vec<u32>,
    /// `64 - b`: the shift that leaves a random word's top `b` bits.
    guide_shift: u32,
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
            starts: Vec::new(),
            start_states: Vec::new(),
            start_cums: Vec::new(),
            guide: Vec::new(),
            guide_shift: 64,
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
        // Bucket edges `k / 2^b` are exact floats, and a bucket is direct when no
        // cumulative probability lies strictly inside it.
        if n > 1 && n < DIRECT as usize {
            let bits = (BUCKETS * n)
                .next_power_of_two()
                .trailing_zeros()
                .min(MAX_GUIDE_BITS);
            let m = 1usize << bits;
            self.guide_shift = 64 - bits;
            // `i`, the first entry with `c > lo`, only moves on as `lo` grows: one walk.
            let mut i = 0;
            self.guide = (0..m)
                .map(|k| {
                    let (lo, hi) = (k as f64 / m as f64, (k + 1) as f64 / m as f64);
                    while start.get(i).is_some_and(|e| e.1 <= lo) {
                        i += 1;
                    }
                    match start.get(i) {
                        Some(&(s, c)) if c >= hi && s < DIRECT as usize => s as u32 | DIRECT,
                        _ => i as u32,
                    }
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
        self.starts.clone()
    }

    /// A start state: the first in sampling order whose cumulative probability exceeds
    /// one `uniform()` (none drawn for a single start state).
    #[inline]
    pub fn reset(&self, rng: &mut RunRng) -> usize {
        if self.start_states.len() == 1 {
            return self.start_states[0];
        }
        self.start_at(rng.next_u64())
    }

    /// The start state a reset draws with the random word `x`, whose uniform is
    /// `u = RunRng::uniform_of(x)`: the first entry with `u < c` (cumulative
    /// probabilities do not decrease), else the last.
    #[inline(always)]
    fn start_at(&self, x: u64) -> usize {
        let u = RunRng::uniform_of(x);
        let i = if self.guide.is_empty() {
            self.start_cums[..self.start_states.len()].partition_point(|&c| c <= u)
        } else {
            // `x >> shift` is `floor(u * 2^b)`, the bucket holding `u` (`u` is the top 53
            // bits of `x` over 2^53, and `b <= 53`).
            let g = self.guide[(x >> self.guide_shift) as usize];
            if g & DIRECT != 0 {
                return (g & !DIRECT) as usize;
            }
            // Every entry before `g` has `c <= k / 2^b <= u`; the entries at or below
            // `u` from there are a prefix (the infinities end it), counted `WINDOW` at a
            // time.
            let mut i = g as usize;
            loop {
                let below = self.start_cums[i..i + WINDOW]
                    .iter()
                    .fold(0usize, |n, &c| n.wrapping_add((c <= u) as usize));
                i += below;
                if below < WINDOW {
                    break i;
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

    /// What a binary search over the cumulative probabilities draws with `u` (the
    /// definition of sampling by the inverse distribution function).
    fn searched(start: &[(usize, f64)], u: f64) -> usize {
        let i = start.partition_point(|&(_, c)| c <= u);
        start.get(i).or(start.last()).map_or(0, |&(s, _)| s)
    }

    /// The random words whose uniforms are `u` rounded down to the 53-bit grid and its
    /// neighbours on both sides (the low 11 bits, which the uniform ignores, varied).
    fn around(u: f64) -> [u64; 3] {
        let j = (u * (1u64 << 53) as f64) as u64;
        [j.saturating_sub(1), j, j + 1].map(|j| (j.min((1 << 53) - 1) << 11) | (j & 0x7ff))
    }

    /// Every non-direct guide entry of `t` starts at or before the answer of every
    /// uniform in its bucket, and every direct one names the state of its whole bucket.
    fn check_guide(t: &Tables, start: &[(usize, f64)]) {
        let m = t.guide.len();
        assert_eq!(m, 1 << (64 - t.guide_shift));
        for (k, &g) in t.guide.iter().enumerate() {
            let (lo, hi) = (k as f64 / m as f64, (k + 1) as f64 / m as f64);
            if g & DIRECT != 0 {
                assert_eq!(searched(start, lo), (g & !DIRECT) as usize);
                assert_eq!(searched(start, hi.next_down()), (g & !DIRECT) as usize);
            } else {
                assert!(start[..g as usize].iter().all(|e| e.1 <= lo), "bucket {k}");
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
            assert_eq!(t.reset(&mut a), searched(&start, u), "u = {u}");
        }
        // At the bucket edges themselves, at every cumulative probability, and beside them.
        let m = t.guide.len();
        assert_eq!(m, 2048, "at least four buckets per state, a power of two");
        let direct = t.guide.iter().filter(|&&g| g & DIRECT != 0).count();
        assert!(direct > m * 3 / 4, "{direct} of {m} buckets direct");
        check_guide(&t, &start);
        let edges = (0..=m).map(|k| k as f64 / m as f64);
        for x in edges.chain(start.iter().map(|e| e.1)).flat_map(around) {
            let u = RunRng::uniform_of(x);
            assert_eq!(t.start_at(x), searched(&start, u), "u = {u}");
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
        check_guide(&t, &start);
        let fine = (0..=2000).map(|k| k as f64 * 25e-9);
        let cums = start.iter().map(|e| e.1);
        let mut rng = RunRng::seed_from_u64(5);
        let draws = (0..100_000).map(|_| rng.next_u64()).collect::<Vec<_>>();
        for x in fine.chain(cums).flat_map(around).chain(draws) {
            let u = RunRng::uniform_of(x);
            assert_eq!(t.start_at(x), searched(&start, u), "u = {u}");
        }
        // The zero-probability states are never drawn.
        let words = (0..100_000u64).map(|k| (k << 47) | k);
        assert!(words.into_iter().all(|x| !matches!(t.start_at(x), 40 | 41)));
    }

    #[test]
    fn a_start_distribution_of_equal_halves_is_all_direct() {
        // Boundaries on bucket edges leave no bucket to count; the guide holds the states.
        let mut t = Tables::new(vec![1; 8], vec![false; 8]);
        t.set_starts(vec![(7, 0.5), (3, 0.25), (5, 0.25)]);
        assert_eq!(t.guide.len(), 16);
        assert!(t.guide.iter().all(|&g| g & DIRECT != 0));
        let half = 1u64 << 63;
        assert_eq!(t.start_at(half - 1), 7);
        assert_eq!(t.start_at(half), 3);
        assert_eq!(t.start_at(u64::MAX), 5);
    }
}
