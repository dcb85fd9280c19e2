//! The start distribution of the table environments and its sampler: by the inverse
//! distribution function, the first start state in sampling order whose cumulative
//! probability exceeds one `uniform()`, found through a guide table (Chen and Asau's
//! indexed search) in which most buckets name their state outright.

use crate::run::env::tables::count_at_or_below;
use crate::run::rng::RunRng;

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

/// A start distribution, as listed and compiled for sampling.
#[derive(Clone, Debug, Default)]
pub(crate) struct StartDist {
    /// The distribution as `(state, probability)`, as listed.
    pub starts: Vec<(usize, f64)>,
    /// The start states in sampling order, and their cumulative probabilities followed by
    /// `WINDOW` infinities.
    states: Vec<usize>,
    cums: Vec<f64>,
    /// A guide table of `2^b` buckets, looked up with the top `b` bits of the reset's
    /// random word, which are the bucket `floor(u * 2^b)` of its uniform `u`: for a
    /// bucket `[k / 2^b, (k + 1) / 2^b)` inside one start state's interval of cumulative
    /// probability, `guide[k]` is that state with [`DIRECT`] set, so most resets are one
    /// load; otherwise it is the first entry whose cumulative probability exceeds
    /// `k / 2^b`, and the reset counts entries from there.
    guide: Vec<u32>,
    /// `64 - b`: the shift that leaves a random word's top `b` bits.
    shift: u32,
}

impl StartDist {
    /// The distribution of `(state, cumulative probability)` in sampling order (its
    /// probabilities are the differences).
    pub fn from_cumulative(start: Vec<(usize, f64)>) -> Self {
        let mut prev = 0.0;
        let starts = start
            .iter()
            .map(|&(s, c)| {
                let p = c - prev;
                prev = c;
                (s, p)
            })
            .collect();
        Self::compile(starts, start)
    }

    /// The distribution of `(state, probability)` in sampling order, the cumulative
    /// probabilities their sums in this order.
    pub fn from_probabilities(starts: Vec<(usize, f64)>) -> Self {
        let mut cum = 0.0;
        let start = starts
            .iter()
            .map(|&(s, p)| {
                cum += p;
                (s, cum)
            })
            .collect();
        Self::compile(starts, start)
    }

    fn compile(starts: Vec<(usize, f64)>, start: Vec<(usize, f64)>) -> Self {
        let mut d = StartDist {
            starts,
            states: start.iter().map(|e| e.0).collect(),
            cums: start.iter().map(|e| e.1).collect(),
            guide: Vec::new(),
            shift: 64,
        };
        d.cums.extend([f64::INFINITY; WINDOW]);
        let n = start.len();
        // Bucket edges `k / 2^b` are exact floats, and a bucket is direct when no
        // cumulative probability lies strictly inside it.
        if n > 1 && n < DIRECT as usize {
            let bits = (BUCKETS * n)
                .next_power_of_two()
                .trailing_zeros()
                .min(MAX_GUIDE_BITS);
            let m = 1usize << bits;
            d.shift = 64 - bits;
            // `i`, the first entry with `c > lo`, only moves on as `lo` grows: one walk.
            let mut i = 0;
            d.guide = (0..m)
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
        d
    }

    /// A start state: the first in sampling order whose cumulative probability exceeds
    /// one `uniform()` (none drawn for a single start state).
    #[inline(always)]
    pub fn draw(&self, rng: &mut RunRng) -> usize {
        if self.states.len() == 1 {
            return self.states[0];
        }
        self.at(rng.next_u64())
    }

    /// The start state a reset draws with the random word `x`, whose uniform is
    /// `u = RunRng::uniform_of(x)`: the first entry with `u < c` (cumulative
    /// probabilities do not decrease), else the last.
    #[inline(always)]
    fn at(&self, x: u64) -> usize {
        let u = RunRng::uniform_of(x);
        let i = if self.guide.is_empty() {
            self.cums[..self.states.len()].partition_point(|&c| c <= u)
        } else {
            // `x >> shift` is `floor(u * 2^b)`, the bucket holding `u` (`u` is the top 53
            // bits of `x` over 2^53, and `b <= 53`).
            let g = self.guide[(x >> self.shift) as usize];
            if g & DIRECT != 0 {
                return (g & !DIRECT) as usize;
            }
            // Every entry before `g` has `c <= k / 2^b <= u`; the entries at or below
            // `u` from there are a prefix (the infinities end it), counted `WINDOW` at a
            // time.
            let mut i = g as usize;
            loop {
                let below = count_at_or_below(&self.cums[i..i + WINDOW], u);
                i += below;
                if below < WINDOW {
                    break i;
                }
            }
        };
        match self.states.get(i) {
            Some(&s) => s,
            None => self.states.last().copied().unwrap_or(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn check_guide(t: &StartDist, start: &[(usize, f64)]) {
        let m = t.guide.len();
        assert_eq!(m, 1 << (64 - t.shift));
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
        let mut cum = 0.0;
        let start: Vec<(usize, f64)> = (0..300)
            .map(|s| {
                cum += if s % 7 == 0 { 0.01 } else { 0.57 / 257.0 } * 0.999_999;
                (s, cum)
            })
            .collect();
        let t = StartDist::from_cumulative(start.clone());
        let mut a = RunRng::seed_from_u64(3);
        let mut b = RunRng::seed_from_u64(3);
        for _ in 0..200_000 {
            let u = b.uniform();
            assert_eq!(t.draw(&mut a), searched(&start, u), "u = {u}");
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
            assert_eq!(t.at(x), searched(&start, u), "u = {u}");
        }
    }

    #[test]
    fn a_reset_past_its_window_goes_on_to_the_answer() {
        // Forty states of probability 1e-6 in one bucket: the counted window of four is
        // passed ten times over; then zero probabilities (equal sums) and a long tail.
        let mut probs = vec![1e-6; 40];
        probs.extend([0.0, 0.0, 0.3]);
        probs.extend(std::iter::repeat_n((1.0 - 0.3 - 40e-6) / 57.0, 57));
        let t = StartDist::from_probabilities(probs.iter().copied().enumerate().collect());
        assert_eq!(t.starts.len(), probs.len());
        let start: Vec<(usize, f64)> = t
            .states
            .iter()
            .zip(&t.cums)
            .map(|(&s, &c)| (s, c))
            .collect();
        check_guide(&t, &start);
        let fine = (0..=2000).map(|k| k as f64 * 25e-9);
        let cums = start.iter().map(|e| e.1);
        let mut rng = RunRng::seed_from_u64(5);
        let draws = (0..100_000).map(|_| rng.next_u64()).collect::<Vec<_>>();
        for x in fine.chain(cums).flat_map(around).chain(draws) {
            let u = RunRng::uniform_of(x);
            assert_eq!(t.at(x), searched(&start, u), "u = {u}");
        }
        // The zero-probability states are never drawn.
        let words = (0..100_000u64).map(|k| (k << 47) | k);
        assert!(words.into_iter().all(|x| !matches!(t.at(x), 40 | 41)));
    }

    #[test]
    fn a_start_distribution_of_equal_halves_is_all_direct() {
        // Boundaries on bucket edges leave no bucket to count; the guide holds the states.
        let t = StartDist::from_probabilities(vec![(7, 0.5), (3, 0.25), (5, 0.25)]);
        assert_eq!(t.guide.len(), 16);
        assert!(t.guide.iter().all(|&g| g & DIRECT != 0));
        let half = 1u64 << 63;
        assert_eq!(t.at(half - 1), 7);
        assert_eq!(t.at(half), 3);
        assert_eq!(t.at(u64::MAX), 5);
    }
}
