//! The rewards and episodes of a learning outcome: the shaped form `E` (distinct reward
//! values, episode lengths, a dictionary of episode shapes) and the generic form `G`
//! (reward runs and episode records), each checked on decoding against the step limit.

use super::bytes::{Reader, get_repeats, put_repeats, put_values, varint};
use crate::run::outcome::{EpisodeRecord, LearningOutcome, RewardRuns};
use std::collections::HashMap;

/// `acc + r + r + ... + r` (`n` additions, in order), in one step when every partial sum
/// is an integer of at most 52 bits, where each addition is exact (gridworld rewards).
pub(super) fn add_repeated(mut acc: f64, r: f64, n: u64) -> f64 {
    let nf = n as f64;
    if n == 0 {
        return acc;
    }
    if integer(r) && integer(acc) && nf < EXACT && acc.abs() + nf * r.abs() < EXACT {
        return acc + nf * r;
    }
    for _ in 0..n {
        acc += r;
    }
    acc
}

/// Above this, not every integer is a double's exact neighbour's: 2^52.
pub(super) const EXACT: f64 = 4_503_599_627_370_496.0;

/// Whether `x` is an integer of magnitude below 2^52: `x == x as i64 as f64` without a
/// call to `trunc` (NaN casts to 0 and fails; the bound rules out infinities).
#[inline(always)]
pub(super) fn integer(x: f64) -> bool {
    x.abs() < EXACT && x == x as i64 as f64
}

/// [`add_repeated`] with [`integer`] of `acc` and of `r` known: the same result, and
/// whether it is an integer below 2^52 (always so after the one-step addition).
#[inline(always)]
pub(super) fn add_repeated_known(
    acc: f64,
    acc_int: bool,
    r: f64,
    r_int: bool,
    n: u64,
) -> (f64, bool) {
    if n == 0 {
        return (acc, acc_int);
    }
    // `n < 2^52` is `n as f64 < EXACT`; below it the signed conversion (one instruction,
    // where an unsigned one takes several) is exact.
    if r_int && acc_int && n < 1 << 52 {
        let nf = n as i64 as f64;
        if acc.abs() + nf * r.abs() < EXACT {
            return (acc + nf * r, true);
        }
    }
    let s = add_repeated(acc, r, n);
    (s, integer(s))
}

/// Slice equality by a plain loop: shapes are a few words, shorter than a `memcmp` call.
pub(super) fn same(a: &[u64], b: &[u64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// Distinct values (by bits) in first-appearance order, with a lookup from bits to index
/// (a linear scan while small: rewards take a handful of values).
pub(super) struct Dict {
    list: Vec<u64>,
    index: HashMap<u64, u64>,
}

impl Dict {
    pub(super) fn new(values: impl Iterator<Item = f64>) -> Self {
        let mut d = Dict {
            list: Vec::new(),
            index: HashMap::new(),
        };
        let mut recent = [None; 2];
        for v in values {
            let b = v.to_bits();
            // Runs alternate between few values: the last two met are checked first.
            if recent.contains(&Some(b)) {
                continue;
            }
            recent = [Some(b), recent[0]];
            if d.find(b).is_none() {
                if d.list.len() >= SMALL {
                    d.index.insert(b, d.list.len() as u64);
                }
                d.list.push(b);
            }
        }
        d
    }

    pub(super) fn find(&self, bits: u64) -> Option<u64> {
        match self.list[..self.list.len().min(SMALL)]
            .iter()
            .position(|&b| b == bits)
        {
            Some(i) => Some(i as u64),
            None => self.index.get(&bits).copied(),
        }
    }

    pub(super) fn of(&self, v: f64) -> u64 {
        // Every value was entered by `new`.
        self.find(v.to_bits()).unwrap_or(0)
    }
}

/// Dictionary entries searched linearly.
pub(super) const SMALL: usize = 16;

/// Write the shaped form of `l` into `out`, or return `false` (with `out` unchanged) when
/// the episodes do not tile the timesteps exactly with returns that are the in-order sums
/// of their rewards (what a `Recorder` produces), or the reward runs are not maximal (no
/// empty run, no two equal neighbours: what the decoder rebuilds).
///
/// One pass over the episodes; per episode only a reused buffer is touched, and the
/// dictionary of shapes is consulted only when an episode's shape differs from the last.
pub(super) fn encode_shaped(l: &LearningOutcome, out: &mut Vec<u8>) -> bool {
    let runs = &l.rewards.0;
    if runs.iter().any(|r| r.1 == 0)
        || runs
            .windows(2)
            .any(|w| w[0].0.to_bits() == w[1].0.to_bits())
    {
        return false;
    }
    let mark = out.len();
    let values = Dict::new(runs.iter().map(|r| r.0));
    put_values(out, &values.list);
    varint(out, l.episodes.len() as u64);
    put_repeats(out, l.episodes.iter().map(|e| e.length));
    // Shapes: [terminated, v0, v1, c1, v2, c2, ...] per episode, split at episode ends
    // (the first run's count is implied by the episode length).
    let mut shapes: Vec<Vec<u64>> = Vec::new();
    let mut shape_index: HashMap<Vec<u64>, u64> = HashMap::new();
    let mut ids = Vec::with_capacity(l.episodes.len());
    let mut next = 0usize;
    let mut cur: Option<(f64, u64)> = runs.first().copied();
    let mut shape: Vec<u64> = Vec::with_capacity(16);
    let mut end = 0u64;
    let mut last: Option<u64> = None;
    // The last two values met (episodes alternate between few): bits, dictionary index,
    // whether an integer.
    let mut seen: [Option<(u64, u64, bool)>; 2] = [None; 2];
    for e in &l.episodes {
        if e.length == 0 || end.checked_add(e.length) != Some(e.end) {
            out.truncate(mark);
            return false;
        }
        end = e.end;
        shape.clear();
        shape.push(u64::from(e.terminated));
        let (mut ret, mut ret_int) = (0.0f64, true);
        let mut left = e.length;
        while left > 0 {
            let Some((r, n)) = cur.as_mut() else {
                out.truncate(mark);
                return false;
            };
            let take = (*n).min(left);
            let bits = r.to_bits();
            let (v, r_int) = match seen.iter().flatten().find(|s| s.0 == bits) {
                Some(s) => (s.1, s.2),
                None => {
                    let s = (bits, values.of(*r), integer(*r));
                    seen[1] = seen[0];
                    seen[0] = Some(s);
                    (s.1, s.2)
                }
            };
            (ret, ret_int) = add_repeated_known(ret, ret_int, *r, r_int, take);
            shape.push(v);
            if shape.len() > 2 {
                shape.push(take);
            }
            *n -= take;
            left -= take;
            if *n == 0 {
                next += 1;
                cur = runs.get(next).copied();
            }
        }
        if ret.to_bits() != e.ret.to_bits() {
            out.truncate(mark);
            return false;
        }
        let id = match last {
            Some(id) if same(&shapes[id as usize], &shape) => id,
            _ => match shape_index.get(&shape) {
                Some(&id) => id,
                None => {
                    shapes.push(shape.clone());
                    shape_index.insert(shape.clone(), shapes.len() as u64 - 1);
                    shapes.len() as u64 - 1
                }
            },
        };
        last = Some(id);
        ids.push(id);
    }
    if cur.is_some() {
        out.truncate(mark);
        return false;
    }
    varint(out, shapes.len() as u64);
    for s in &shapes {
        // s = [terminated, v0, v1, c1, v2, c2, ...]
        let k = (s.len() as u64) / 2;
        varint(out, (k << 1) | s[0]);
        for x in &s[1..] {
            varint(out, *x);
        }
    }
    put_repeats(out, ids.into_iter());
    true
}

pub(super) fn decode_shaped(r: &mut Reader, max_steps: u64) -> Option<LearningOutcome> {
    let values = r.values()?;
    let n_episodes = r.varint()?;
    if n_episodes > max_steps {
        return None;
    }
    let lengths = get_repeats(r, n_episodes, max_steps.saturating_add(1))?;
    let n_shapes = r.count(1)?;
    let mut shapes: Vec<(bool, Vec<(usize, u64)>)> = Vec::with_capacity(n_shapes);
    for _ in 0..n_shapes {
        let h = r.varint()?;
        let k = usize::try_from(h >> 1).ok()?;
        if k == 0 || k > r.0.len() + 1 {
            return None;
        }
        let mut runs = Vec::with_capacity(k);
        for i in 0..k {
            let v = usize::try_from(r.varint()?).ok()?;
            if v >= values.len() {
                return None;
            }
            let c = if i == 0 { 0 } else { r.varint()? };
            runs.push((v, c));
        }
        shapes.push((h & 1 == 1, runs));
    }
    let ids = get_repeats(r, n_episodes, n_shapes as u64)?;
    let mut out_runs: Vec<(f64, u64)> = Vec::new();
    let mut episodes = Vec::with_capacity(lengths.len());
    let mut end = 0u64;
    for (&length, &id) in lengths.iter().zip(&ids) {
        let (terminated, runs) = &shapes[id as usize];
        let rest: u64 = runs[1..]
            .iter()
            .try_fold(0u64, |a, &(_, c)| (c > 0).then(|| a.checked_add(c))?)?;
        let first = length.checked_sub(rest).filter(|&f| f > 0)?;
        end = end.checked_add(length).filter(|&e| e <= max_steps)?;
        let mut ret = 0.0f64;
        for (i, &(v, c)) in runs.iter().enumerate() {
            let c = if i == 0 { first } else { c };
            let x = f64::from_bits(values[v]);
            ret = add_repeated(ret, x, c);
            match out_runs.last_mut() {
                Some((y, n)) if y.to_bits() == x.to_bits() => *n += c,
                _ => out_runs.push((x, c)),
            }
        }
        episodes.push(EpisodeRecord {
            end,
            ret,
            length,
            terminated: *terminated,
        });
    }
    Some(LearningOutcome {
        rewards: RewardRuns(out_runs),
        episodes,
        q: Vec::new(),
        indicators: Vec::new(),
        rms: Vec::new(),
        planning: None,
    })
}

pub(super) fn encode_generic(l: &LearningOutcome, out: &mut Vec<u8>) {
    let values = Dict::new(l.rewards.0.iter().map(|r| r.0));
    put_values(out, &values.list);
    varint(out, l.rewards.0.len() as u64);
    for &(r, n) in &l.rewards.0 {
        varint(out, values.of(r));
        varint(out, n);
    }
    varint(out, l.episodes.len() as u64);
    let mut prev = 0u64;
    for e in &l.episodes {
        // Ends are non-decreasing for a Recorder; anything else wraps and round-trips.
        varint(out, e.end.wrapping_sub(prev));
        prev = e.end;
        varint(out, e.length);
        out.extend(e.ret.to_bits().to_le_bytes());
        out.push(u8::from(e.terminated));
    }
}

pub(super) fn decode_generic(r: &mut Reader, max_steps: u64) -> Option<LearningOutcome> {
    let values = r.values()?;
    let n = r.count(2)?;
    let mut runs = Vec::with_capacity(n);
    let mut steps = 0u64;
    for _ in 0..n {
        let v = usize::try_from(r.varint()?).ok()?;
        let c = r.varint()?;
        steps = steps.checked_add(c).filter(|&s| s <= max_steps)?;
        runs.push((f64::from_bits(*values.get(v)?), c));
    }
    let n = r.count(11)?;
    let mut episodes = Vec::with_capacity(n);
    let mut end = 0u64;
    for _ in 0..n {
        end = end.wrapping_add(r.varint()?);
        let length = r.varint()?;
        let ret = f64::from_bits(r.u64()?);
        let terminated = match r.u8()? {
            0 => false,
            1 => true,
            _ => return None,
        };
        episodes.push(EpisodeRecord {
            end,
            ret,
            length,
            terminated,
        });
    }
    Some(LearningOutcome {
        rewards: RewardRuns(runs),
        episodes,
        q: Vec::new(),
        indicators: Vec::new(),
        rms: Vec::new(),
        planning: None,
    })
}
