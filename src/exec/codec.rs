//! The compact binary encoding of a repetition's outcome, as the cache stores it.
//!
//! A learning repetition is stored by what determines its results, packed:
//!
//! * `E` (episode-shaped, what every built-in learner yields): the distinct reward values
//!   (first-appearance order, 8 bytes each); the episode lengths as varints, a length
//!   repeated in consecutive episodes stored once with its repeat count; and each
//!   episode's *shape* — its terminated flag and its reward runs, as indices into the
//!   values with every run's length but the first (implied by the episode length) —
//!   from a dictionary of shapes, consecutive repeats again stored once. A gridworld
//!   episode is "`-1` until the last step, then the goal reward": one shape for all, so
//!   the rewards cost almost nothing beyond the episode lengths. Episode ends are the
//!   running sum of lengths and returns are recomputed by adding the episode's rewards
//!   in step order from `0.0`, exactly as the [`crate::run::outcome::Recorder`] did, so
//!   they are bit-identical; the encoder checks both before choosing this form.
//! * `G` (generic): any other learning outcome: reward runs as (value index, count),
//!   episodes as (end delta, length, return bits, terminated).
//! * `J`: anything else (Q-value iteration), as JSON.
//!
//! Both learning forms continue with the final Q-table: a dictionary of the values' top
//! 16 bits (sign, exponent, 4 mantissa bits; at most 127 entries), then per value one
//! control byte (dictionary index, bit 7 set when the low 48 bits are zero) and the low 6
//! bytes, or `0xFF` and the 8 raw bytes. They end with the indicator series when the
//! experiment records any (nothing at all otherwise): their count, then per series its
//! run-length encoding ([`IndicatorSeries`]) as a count and varint run lengths.
//!
//! Decoding never trusts the bytes: every count is checked against the bytes left and
//! against the step limit the caller derives from the configuration's budget, so a
//! forged entry can neither allocate nor loop beyond what an honest one would.

use crate::run::indicator::IndicatorSeries;
use crate::run::outcome::{EpisodeRecord, LearningOutcome, Outcome, RewardRuns};
use std::collections::HashMap;

/// Encode an outcome.
pub fn encode(outcome: &Outcome) -> Vec<u8> {
    match outcome {
        Outcome::Learning(l) => {
            let mut out = Vec::with_capacity(64 + l.q.len() * 7 + l.episodes.len() * 2);
            out.push(b'E');
            if !encode_shaped(l, &mut out) {
                out[0] = b'G';
                encode_generic(l, &mut out);
            }
            encode_q(&l.q, &mut out);
            encode_indicators(&l.indicators, &mut out);
            out
        }
        other => {
            let mut out = vec![b'J'];
            // Serialising plain data to memory cannot fail.
            out.extend(serde_json::to_vec(other).unwrap_or_default());
            out
        }
    }
}

/// Decode a payload; `max_steps` bounds the timesteps (and so episodes and runs) it may
/// hold, `max_q` the Q-table's length.
pub fn decode(payload: &[u8], max_steps: u64, max_q: usize) -> Option<Outcome> {
    let (&tag, rest) = payload.split_first()?;
    let mut r = Reader(rest);
    let l = match tag {
        b'J' => return serde_json::from_slice(rest).ok(),
        b'E' => decode_shaped(&mut r, max_steps)?,
        b'G' => decode_generic(&mut r, max_steps)?,
        _ => return None,
    };
    let q = decode_q(&mut r, max_q)?;
    let indicators = decode_indicators(&mut r, max_steps)?;
    r.0.is_empty()
        .then_some(Outcome::Learning(LearningOutcome { q, indicators, ..l }))
}

/// The indicator series, if any: count, then per series its run count and runs.
fn encode_indicators(series: &[IndicatorSeries], out: &mut Vec<u8>) {
    if series.is_empty() {
        return;
    }
    varint(out, series.len() as u64);
    for s in series {
        varint(out, s.runs.len() as u64);
        for &n in &s.runs {
            varint(out, n);
        }
    }
}

/// Read what [`encode_indicators`] wrote (nothing left: no series); each series holds
/// at most `max_steps` values.
fn decode_indicators(r: &mut Reader, max_steps: u64) -> Option<Vec<IndicatorSeries>> {
    if r.0.is_empty() {
        return Some(Vec::new());
    }
    let k = r.count(1)?;
    if k == 0 {
        return None;
    }
    let mut out = Vec::with_capacity(k);
    for _ in 0..k {
        let n = r.count(1)?;
        let mut runs = Vec::with_capacity(n);
        let mut total = 0u64;
        for _ in 0..n {
            let x = r.varint()?;
            total = total.checked_add(x).filter(|&t| t <= max_steps)?;
            runs.push(x);
        }
        out.push(IndicatorSeries { runs });
    }
    Some(out)
}

/// `acc + r + r + ... + r` (`n` additions, in order), in one step when every partial sum
/// is an integer of at most 52 bits, where each addition is exact (gridworld rewards).
fn add_repeated(mut acc: f64, r: f64, n: u64) -> f64 {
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
const EXACT: f64 = 4_503_599_627_370_496.0;

/// Whether `x` is an integer of magnitude below 2^52: `x == x as i64 as f64` without a
/// call to `trunc` (NaN casts to 0 and fails; the bound rules out infinities).
#[inline(always)]
fn integer(x: f64) -> bool {
    x.abs() < EXACT && x == x as i64 as f64
}

/// [`add_repeated`] with [`integer`] of `acc` and of `r` known: the same result, and
/// whether it is an integer below 2^52 (always so after the one-step addition).
#[inline(always)]
fn add_repeated_known(acc: f64, acc_int: bool, r: f64, r_int: bool, n: u64) -> (f64, bool) {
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
fn same(a: &[u64], b: &[u64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// Distinct values (by bits) in first-appearance order, with a lookup from bits to index
/// (a linear scan while small: rewards take a handful of values).
struct Dict {
    list: Vec<u64>,
    index: HashMap<u64, u64>,
}

impl Dict {
    fn new(values: impl Iterator<Item = f64>) -> Self {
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

    fn find(&self, bits: u64) -> Option<u64> {
        match self.list[..self.list.len().min(SMALL)]
            .iter()
            .position(|&b| b == bits)
        {
            Some(i) => Some(i as u64),
            None => self.index.get(&bits).copied(),
        }
    }

    fn of(&self, v: f64) -> u64 {
        // Every value was entered by `new`.
        self.find(v.to_bits()).unwrap_or(0)
    }
}

/// Dictionary entries searched linearly.
const SMALL: usize = 16;

fn put_values(out: &mut Vec<u8>, list: &[u64]) {
    varint(out, list.len() as u64);
    for b in list {
        out.extend(b.to_le_bytes());
    }
}

/// A sequence with consecutive repeats stored once: `(x << 1 | repeated)`, then the
/// repeat count minus 2 when repeated.
fn put_repeats(out: &mut Vec<u8>, items: impl Iterator<Item = u64>) {
    let mut items = items.peekable();
    while let Some(x) = items.next() {
        let mut n = 1u64;
        while items.peek() == Some(&x) {
            items.next();
            n += 1;
        }
        if n == 1 {
            varint(out, x << 1);
        } else {
            varint(out, (x << 1) | 1);
            varint(out, n - 2);
        }
    }
}

/// Read `count` items written by [`put_repeats`], each below `bound`.
fn get_repeats(r: &mut Reader, count: u64, bound: u64) -> Option<Vec<u64>> {
    let mut v = Vec::with_capacity(count.min(r.0.len() as u64) as usize);
    while (v.len() as u64) < count {
        let h = r.varint()?;
        let x = h >> 1;
        if x >= bound {
            return None;
        }
        let n = if h & 1 == 1 {
            r.varint()?.checked_add(2)?
        } else {
            1
        };
        if n > count - v.len() as u64 {
            return None;
        }
        v.extend(std::iter::repeat_n(x, n as usize));
    }
    Some(v)
}

/// Write the shaped form of `l` into `out`, or return `false` (with `out` unchanged) when
/// the episodes do not tile the timesteps exactly with returns that are the in-order sums
/// of their rewards (what a `Recorder` produces), or the reward runs are not maximal (no
/// empty run, no two equal neighbours: what the decoder rebuilds).
///
/// One pass over the episodes; per episode only a reused buffer is touched, and the
/// dictionary of shapes is consulted only when an episode's shape differs from the last.
fn encode_shaped(l: &LearningOutcome, out: &mut Vec<u8>) -> bool {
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

fn decode_shaped(r: &mut Reader, max_steps: u64) -> Option<LearningOutcome> {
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
    })
}

fn encode_generic(l: &LearningOutcome, out: &mut Vec<u8>) {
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

fn decode_generic(r: &mut Reader, max_steps: u64) -> Option<LearningOutcome> {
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
    })
}

const Q_ESCAPE: u8 = 0xFF;
const Q_DICT_MAX: usize = 127;

/// The Q dictionary's index of a value's top 16 bits: open addressing in 256 slots
/// (the dictionary holds at most 127), no hashing library, no allocation.
struct Tops {
    list: Vec<u16>,
    slots: [(u16, u8); 256],
}

impl Tops {
    const EMPTY: u8 = 0xFF;

    fn slot(&self, top: u16) -> (usize, Option<u8>) {
        let mut i = usize::from((top.wrapping_mul(0x9E37) >> 8) as u8);
        loop {
            match self.slots[i] {
                (_, Self::EMPTY) => return (i, None),
                (t, v) if t == top => return (i, Some(v)),
                _ => i = (i + 1) & 0xFF,
            }
        }
    }

    fn new(q: &[f64]) -> Self {
        let mut t = Tops {
            list: Vec::with_capacity(Q_DICT_MAX),
            slots: [(0, Self::EMPTY); 256],
        };
        for v in q {
            if t.list.len() >= Q_DICT_MAX {
                break;
            }
            let top = (v.to_bits() >> 48) as u16;
            if let (i, None) = t.slot(top) {
                t.slots[i] = (top, t.list.len() as u8);
                t.list.push(top);
            }
        }
        t
    }
}

fn encode_q(q: &[f64], out: &mut Vec<u8>) {
    varint(out, q.len() as u64);
    let tops = Tops::new(q);
    varint(out, tops.list.len() as u64);
    for t in &tops.list {
        out.extend(t.to_le_bytes());
    }
    for v in q {
        let bits = v.to_bits();
        match tops.slot((bits >> 48) as u16).1 {
            Some(i) if bits & 0xFFFF_FFFF_FFFF == 0 => out.push(i | 0x80),
            Some(i) => {
                out.push(i);
                out.extend(&bits.to_le_bytes()[..6]);
            }
            None => {
                out.push(Q_ESCAPE);
                out.extend(bits.to_le_bytes());
            }
        }
    }
}

fn decode_q(r: &mut Reader, max_q: usize) -> Option<Vec<f64>> {
    let n = r.count(1)?;
    if n > max_q {
        return None;
    }
    let n_tops = r.count(2)?;
    if n_tops > Q_DICT_MAX {
        return None;
    }
    let mut tops = Vec::with_capacity(n_tops);
    for _ in 0..n_tops {
        let (b, rest) = r.0.split_first_chunk::<2>()?;
        r.0 = rest;
        tops.push(u64::from(u16::from_le_bytes(*b)));
    }
    let mut q = Vec::with_capacity(n);
    for _ in 0..n {
        let c = r.u8()?;
        let bits = if c == Q_ESCAPE {
            r.u64()?
        } else {
            let top = *tops.get(usize::from(c & 0x7F))? << 48;
            if c & 0x80 != 0 {
                top
            } else {
                let (b, rest) = r.0.split_first_chunk::<6>()?;
                r.0 = rest;
                let mut low = [0u8; 8];
                low[..6].copy_from_slice(b);
                top | u64::from_le_bytes(low)
            }
        };
        q.push(f64::from_bits(bits));
    }
    Some(q)
}

/// LEB128 unsigned varint.
fn varint(out: &mut Vec<u8>, mut x: u64) {
    while x >= 0x80 {
        out.push((x as u8) | 0x80);
        x >>= 7;
    }
    out.push(x as u8);
}

/// A cursor over a payload; every read checks the length.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u64(&mut self) -> Option<u64> {
        let (head, rest) = self.0.split_first_chunk::<8>()?;
        self.0 = rest;
        Some(u64::from_le_bytes(*head))
    }
    fn u8(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
    fn varint(&mut self) -> Option<u64> {
        let mut x = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.u8()?;
            let part = u64::from(b & 0x7F);
            if shift == 63 && part > 1 {
                return None;
            }
            x |= part << shift;
            if b & 0x80 == 0 {
                return Some(x);
            }
        }
        None
    }
    /// A count of items of at least `size` bytes each that must fit in what is left.
    fn count(&mut self, size: usize) -> Option<usize> {
        let n = usize::try_from(self.varint()?).ok()?;
        (n.checked_mul(size)? <= self.0.len()).then_some(n)
    }
    fn values(&mut self) -> Option<Vec<u64>> {
        let n = self.count(8)?;
        (0..n).map(|_| self.u64()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::outcome::Recorder;
    use proptest::prelude::*;

    fn recorded(steps: &[(f64, bool)], q: Vec<f64>) -> LearningOutcome {
        let mut rec = Recorder::new();
        for &(r, end) in steps {
            rec.step(0, 0, r);
            if end {
                rec.end_episode(r > 0.0);
            }
        }
        rec.finish(q)
    }

    fn round_trip(o: &Outcome) -> Outcome {
        decode(&encode(o), u64::MAX, usize::MAX).expect("decodes")
    }

    #[test]
    fn gridworld_episodes_use_the_shaped_form_and_round_trip() {
        let mut steps = Vec::new();
        for len in [17usize, 3, 3, 3, 40, 1, 1] {
            for i in 0..len {
                steps.push(if i + 1 == len {
                    (35.0, true)
                } else {
                    (-1.0, false)
                });
            }
        }
        steps.extend([(-1.0, false); 5]); // a trailing truncated episode
        let q = vec![0.0, -1.5, 12.25, -0.0, f64::MIN_POSITIVE, 1e300, -7.1];
        let o = Outcome::Learning(recorded(&steps, q));
        let bytes = encode(&o);
        assert_eq!(bytes[0], b'E');
        assert_eq!(round_trip(&o), o);
    }

    #[test]
    fn other_outcomes_use_the_generic_form_and_round_trip() {
        let o = Outcome::Learning(LearningOutcome {
            rewards: RewardRuns(vec![(1.0, 3), (2.0, 0), (f64::NAN, 2)]),
            episodes: vec![EpisodeRecord {
                end: 2,
                ret: 9.0,
                length: 7,
                terminated: true,
            }],
            q: (0..300).map(|i| (i as f64).sqrt() * 1e-3 - 0.1).collect(),
            indicators: Vec::new(),
        });
        let bytes = encode(&o);
        assert_eq!(bytes[0], b'G');
        let back = round_trip(&o);
        // NaN != NaN: compare the encodings.
        assert_eq!(encode(&back), bytes);
    }

    #[test]
    fn decoding_respects_the_limits_and_rejects_garbage() {
        let steps: Vec<(f64, bool)> = (0..1000).map(|i| (-1.0, i % 10 == 9)).collect();
        let o = Outcome::Learning(recorded(&steps, vec![1.0; 8]));
        let bytes = encode(&o);
        assert!(decode(&bytes, 1000, 8).is_some());
        assert!(decode(&bytes, 999, 8).is_none(), "too many steps");
        assert!(decode(&bytes, 1000, 7).is_none(), "Q-table too long");
        for cut in 0..bytes.len() {
            assert!(
                decode(&bytes[..cut], 1000, 8).is_none(),
                "truncated at {cut}"
            );
        }
        assert!(decode(b"Zxyz", 10, 10).is_none());
    }

    #[test]
    fn indicator_series_round_trip_within_the_limits() {
        let steps: Vec<(f64, bool)> = (0..100).map(|i| (-1.0, i % 10 == 9)).collect();
        let plain = Outcome::Learning(recorded(&steps, vec![1.0; 4]));
        let Outcome::Learning(mut l) = plain.clone() else {
            unreachable!()
        };
        l.indicators = vec![
            IndicatorSeries {
                runs: vec![0, 3, 2, 95],
            },
            IndicatorSeries { runs: vec![10] },
        ];
        let o = Outcome::Learning(l);
        let bytes = encode(&o);
        // Without indicators the encoding is unchanged; with them a few bytes more.
        assert!(bytes.len() < encode(&plain).len() + 12, "{}", bytes.len());
        assert_eq!(decode(&bytes, 100, 4), Some(o));
        assert!(decode(&bytes, 99, 4).is_none(), "a series beyond the steps");
        for cut in encode(&plain).len() + 1..bytes.len() {
            assert!(
                decode(&bytes[..cut], 100, 4).is_none(),
                "truncated at {cut}"
            );
        }
    }

    #[test]
    fn a_one_step_episode_map_costs_a_few_bytes() {
        let steps: Vec<(f64, bool)> = (0..250_000).map(|_| (1.0, true)).collect();
        let o = Outcome::Learning(recorded(&steps, vec![0.5; 8]));
        let bytes = encode(&o);
        assert!(bytes.len() < 100, "{} bytes", bytes.len());
        assert_eq!(round_trip(&o), o);
    }

    #[test]
    fn repeated_addition_shortcut_is_exact() {
        for &(acc, r, n) in &[
            (0.0, -1.0, 1000u64),
            (35.0, -1.0, 7),
            (0.0, -0.0, 3),
            (0.0, 0.1, 10),
            (-5.0, 2.5, 9),
            (1e15, 1.0, 100),
            (4e15, 1.0, 1_000_000),
            (0.0, f64::INFINITY, 2),
        ] {
            let mut slow = acc;
            for _ in 0..n {
                slow += r;
            }
            assert_eq!(
                add_repeated(acc, r, n).to_bits(),
                slow.to_bits(),
                "{acc} {r} {n}"
            );
            let (known, int) = add_repeated_known(acc, integer(acc), r, integer(r), n);
            assert_eq!(known.to_bits(), slow.to_bits(), "{acc} {r} {n}");
            assert_eq!(int, integer(slow), "{acc} {r} {n}");
        }
    }

    proptest! {
        #[test]
        fn any_recorded_outcome_round_trips(
            steps in proptest::collection::vec((prop_oneof![Just(-1.0), Just(35.0), -5.0..5.0f64], any::<bool>()), 0..400),
            q in proptest::collection::vec(prop_oneof![Just(0.0), -100.0..100.0f64, any::<f64>()], 0..200),
        ) {
            let o = Outcome::Learning(recorded(&steps, q));
            let bytes = encode(&o);
            let back = decode(&bytes, u64::MAX, usize::MAX).expect("decodes");
            prop_assert_eq!(encode(&back), bytes);
            if let (Outcome::Learning(a), Outcome::Learning(b)) = (&o, &back) {
                prop_assert_eq!(&a.rewards.0.iter().map(|r| (r.0.to_bits(), r.1)).collect::<Vec<_>>(),
                    &b.rewards.0.iter().map(|r| (r.0.to_bits(), r.1)).collect::<Vec<_>>());
                prop_assert_eq!(a.episodes.len(), b.episodes.len());
                for (x, y) in a.episodes.iter().zip(&b.episodes) {
                    prop_assert_eq!((x.end, x.length, x.terminated, x.ret.to_bits()), (y.end, y.length, y.terminated, y.ret.to_bits()));
                }
                prop_assert_eq!(a.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
            }
        }
    }
}
