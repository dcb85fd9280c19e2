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
//! run-length encoding ([`IndicatorSeries`]) as a count and varint run lengths. A
//! prediction learner's outcome continues with its RMS errors, one per episode: the
//! indicator count (possibly 0) and series, then the RMS count and each value's 8 raw
//! bytes.
//!
//! A planning learner's outcome (Dyna-Q, prioritized sweeping) is prefixed by `P`, its
//! planning updates and its updates until optimal plus one (0: none) as varints, then
//! the outcome without them in one of the forms above.
//!
//! Decoding never trusts the bytes: every count is checked against the bytes left and
//! against the step limit the caller derives from the configuration's budget, so a
//! forged entry can neither allocate nor loop beyond what an honest one would.

mod bytes;
mod episodes;
mod qtable;

use crate::run::indicator::IndicatorSeries;
use crate::run::outcome::{LearningOutcome, Outcome};
use bytes::{Reader, varint};
use episodes::{decode_generic, decode_shaped, encode_generic, encode_shaped};
use qtable::{decode_q, encode_q};

/// Encode an outcome.
pub fn encode(outcome: &Outcome) -> Vec<u8> {
    match outcome {
        Outcome::Learning(l) if l.planning.is_some() => {
            let p = l.planning.unwrap_or_default();
            let mut out = vec![b'P'];
            varint(&mut out, p.updates);
            varint(
                &mut out,
                p.updates_to_optimal.map_or(0, |u| u.saturating_add(1)),
            );
            let inner = Outcome::Learning(LearningOutcome {
                planning: None,
                ..l.clone()
            });
            out.extend(encode(&inner));
            out
        }
        Outcome::Learning(l) => {
            let mut out = Vec::with_capacity(64 + l.q.len() * 7 + l.episodes.len() * 2);
            out.push(b'E');
            if !encode_shaped(l, &mut out) {
                out[0] = b'G';
                encode_generic(l, &mut out);
            }
            encode_q(&l.q, &mut out);
            encode_indicators(&l.indicators, &l.rms, &mut out);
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
        b'P' => {
            let updates = r.varint()?;
            let to_optimal = r.varint()?;
            if r.0.first() == Some(&b'P') {
                return None;
            }
            return match decode(r.0, max_steps, max_q)? {
                Outcome::Learning(l) => Some(Outcome::Learning(LearningOutcome {
                    planning: Some(crate::run::outcome::PlanningRecord {
                        updates,
                        updates_to_optimal: to_optimal.checked_sub(1),
                    }),
                    ..l
                })),
                _ => None,
            };
        }
        b'J' => return serde_json::from_slice(rest).ok(),
        b'E' => decode_shaped(&mut r, max_steps)?,
        b'G' => decode_generic(&mut r, max_steps)?,
        _ => return None,
    };
    let q = decode_q(&mut r, max_q)?;
    let indicators = decode_indicators(&mut r, max_steps)?;
    let rms = if r.0.is_empty() {
        Vec::new()
    } else {
        let n = r.count(8)?;
        if n == 0 || n as u64 > max_steps {
            return None;
        }
        (0..n)
            .map(|_| r.u64().map(f64::from_bits))
            .collect::<Option<Vec<f64>>>()?
    };
    r.0.is_empty().then_some(Outcome::Learning(LearningOutcome {
        q,
        indicators,
        rms,
        ..l
    }))
}

/// The indicator series, if any: count, then per series its run count and runs; then
/// the RMS errors, if any (their count and raw bytes, after an indicator count of 0 when
/// there are no series).
fn encode_indicators(series: &[IndicatorSeries], rms: &[f64], out: &mut Vec<u8>) {
    if series.is_empty() && rms.is_empty() {
        return;
    }
    varint(out, series.len() as u64);
    for s in series {
        varint(out, s.runs.len() as u64);
        for &n in &s.runs {
            varint(out, n);
        }
    }
    if !rms.is_empty() {
        varint(out, rms.len() as u64);
        for &x in rms {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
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
        // No series: the RMS errors must follow.
        return (!r.0.is_empty()).then(Vec::new);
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

#[cfg(test)]
mod tests {
    use super::episodes::{add_repeated, add_repeated_known, integer};
    use super::*;
    use crate::run::outcome::Recorder;
    use crate::run::outcome::{EpisodeRecord, RewardRuns};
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
    fn planning_counts_round_trip_behind_their_prefix() {
        let steps = [(-1.0, false), (-1.0, false), (1.0, true)];
        for to_optimal in [None, Some(0), Some(123_456_789)] {
            let mut l = recorded(&steps, vec![0.5; 8]);
            l.planning = Some(crate::run::outcome::PlanningRecord {
                updates: 150,
                updates_to_optimal: to_optimal,
            });
            let o = Outcome::Learning(l);
            let bytes = encode(&o);
            assert_eq!(bytes[0], b'P');
            assert_eq!(round_trip(&o), o);
            // a nested prefix is refused
            let mut twice = vec![b'P', 0, 0];
            twice.extend(&bytes);
            assert_eq!(decode(&twice, u64::MAX, usize::MAX), None);
        }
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
            rms: Vec::new(),
            planning: None,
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
    fn rms_errors_round_trip_with_and_without_indicators() {
        let steps: Vec<(f64, bool)> = (0..30).map(|i| (0.0, i % 3 == 2)).collect();
        let Outcome::Learning(mut l) = Outcome::Learning(recorded(&steps, vec![0.5; 7])) else {
            unreachable!()
        };
        l.rms = (0..10).map(|i| 0.3 / (i as f64 + 1.0)).collect();
        let o = Outcome::Learning(l.clone());
        let bytes = encode(&o);
        assert_eq!(decode(&bytes, 30, 7), Some(o));
        assert!(decode(&bytes, 9, 7).is_none(), "more errors than steps");
        for cut in 1..bytes.len() {
            assert!(decode(&bytes[..cut], 30, 7) != Some(Outcome::Learning(l.clone())));
        }
        l.indicators = vec![IndicatorSeries { runs: vec![30] }];
        let o = Outcome::Learning(l);
        assert_eq!(round_trip(&o), o);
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
