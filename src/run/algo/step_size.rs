//! Step sizes of the learners: a constant `alpha`, the sample average
//! `alpha = 1 / N(s, a)` (Sutton & Barto §2.4), or the decaying schedule
//! `alpha = initial / N(s, a)^power` (§2.5; `power` in (1/2, 1] meets the conditions of
//! stochastic approximation). `N(s, a)` counts the updates of `(s, a)`, this one included.
//!
//! A constant step size keeps no counts and its branch is the same at every step, so the
//! learners' hot loops keep their speed; the counts of the other kinds are one table of
//! `u32` allocated once per repetition.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A learner's step size: a number in (0, 1], `sample_average`, or a schedule
/// `{ initial, power }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum LearningRate {
    /// A constant step size alpha in (0, 1].
    Constant(f64),
    /// A named rule.
    Rule(RateRule),
    /// `alpha = initial / N(s, a)^power`.
    Schedule(RateSchedule),
}

/// A named step-size rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RateRule {
    /// `alpha = 1 / N(s, a)`: each Q-value is the average of its targets.
    SampleAverage,
}

/// A decaying step size `initial / N(s, a)^power`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RateSchedule {
    /// The first step size, in (0, 1].
    #[serde(default = "one")]
    pub initial: f64,
    /// The decay exponent, in (0, 1] (1 with `initial: 1` is the sample average).
    pub power: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for LearningRate {
    fn default() -> Self {
        LearningRate::Constant(super::defaults::learning_rate())
    }
}

impl From<f64> for LearningRate {
    fn from(a: f64) -> Self {
        LearningRate::Constant(a)
    }
}

impl LearningRate {
    /// Problems of the step size: `(path relative to the algorithm, message)`.
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        let unit = |x: f64| x > 0.0 && x <= 1.0;
        match self {
            LearningRate::Constant(a) if !unit(*a) => out.push((
                "learning_rate".into(),
                format!("must be in (0, 1], found {a}"),
            )),
            LearningRate::Schedule(s) => {
                if !unit(s.initial) {
                    out.push((
                        "learning_rate.initial".into(),
                        format!("must be in (0, 1], found {}", s.initial),
                    ));
                }
                if !unit(s.power) {
                    out.push((
                        "learning_rate.power".into(),
                        format!("must be in (0, 1], found {}", s.power),
                    ));
                }
            }
            _ => {}
        }
    }

    /// The constant step size, if it is one.
    pub fn constant(&self) -> Option<f64> {
        match self {
            LearningRate::Constant(a) => Some(*a),
            _ => None,
        }
    }
}

/// The step size of one repetition over a table of `n` entries.
#[derive(Clone, Debug)]
pub struct StepSize {
    kind: Kind,
    counts: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Constant(f64),
    Power { initial: f64, power: f64 },
    Average,
}

impl StepSize {
    /// The step size for a table of `n` entries (counts allocated only when needed).
    pub fn new(rate: &LearningRate, n: usize) -> Self {
        let kind = match rate {
            LearningRate::Constant(a) => Kind::Constant(*a),
            LearningRate::Rule(RateRule::SampleAverage) => Kind::Average,
            LearningRate::Schedule(s) if s.initial == 1.0 && s.power == 1.0 => Kind::Average,
            LearningRate::Schedule(s) => Kind::Power {
                initial: s.initial,
                power: s.power,
            },
        };
        let counts = match kind {
            Kind::Constant(_) => Vec::new(),
            _ => vec![0; n],
        };
        StepSize { kind, counts }
    }

    /// The step size of the next update of entry `i` (counting that update).
    #[inline(always)]
    pub fn next(&mut self, i: usize) -> f64 {
        match self.kind {
            Kind::Constant(a) => a,
            Kind::Average => {
                let c = &mut self.counts[i];
                *c = c.saturating_add(1);
                1.0 / *c as f64
            }
            Kind::Power { initial, power } => {
                let c = &mut self.counts[i];
                *c = c.saturating_add(1);
                initial / (*c as f64).powf(power)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_average_is_the_running_mean() {
        let mut s = StepSize::new(&LearningRate::Rule(RateRule::SampleAverage), 2);
        let mut q = 0.0;
        for x in [3.0, 5.0, 10.0] {
            q += s.next(1) * (x - q);
        }
        assert_eq!(q, 6.0);
        assert_eq!(s.next(0), 1.0);
    }

    #[test]
    fn schedule_decays_and_constant_does_not() {
        let mut s = StepSize::new(
            &LearningRate::Schedule(RateSchedule {
                initial: 0.5,
                power: 0.5,
            }),
            1,
        );
        assert_eq!(s.next(0), 0.5);
        assert_eq!(s.next(0), 0.5 / 2f64.sqrt());
        let mut c = StepSize::new(&LearningRate::Constant(0.1), 1);
        assert_eq!((c.next(0), c.next(0)), (0.1, 0.1));
    }

    #[test]
    fn parses_numbers_rules_and_schedules() {
        let r: LearningRate = serde_json::from_str("0.1").unwrap();
        assert_eq!(r, LearningRate::Constant(0.1));
        let r: LearningRate = serde_json::from_str("\"sample_average\"").unwrap();
        assert_eq!(r, LearningRate::Rule(RateRule::SampleAverage));
        let r: LearningRate = serde_json::from_str("{\"power\": 0.8}").unwrap();
        assert_eq!(
            r,
            LearningRate::Schedule(RateSchedule {
                initial: 1.0,
                power: 0.8
            })
        );
        assert_eq!(
            serde_json::to_string(&LearningRate::Constant(0.25)).unwrap(),
            "0.25"
        );
        let mut out = Vec::new();
        LearningRate::Schedule(RateSchedule {
            initial: 2.0,
            power: 0.0,
        })
        .problems(&mut out);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].0, "learning_rate.initial");
    }
}
