//! Repetitions decided by the evidence: a group-sequential test of every pair of an
//! experiment's learning configurations, with a step-down (Holm) correction across pairs.
//!
//! The design (`adaptive: { min, max, batch, alpha }`) fixes the looks in advance: after
//! `n_1 = min` repetitions, then `n_k = min(min + (k - 1) batch, max)`, the last at `max`.
//! The error rate `alpha` is spent over the looks by the Lan–DeMets Pocock-type function
//! `f(t) = alpha ln(1 + (e - 1) t)` of the information fraction `t_k = n_k / max` (Lan &
//! DeMets 1983), look `k` getting `w_k = f(t_k) - f(t_{k-1})`; the `w_k` sum to `alpha`.
//!
//! At look `k`, the `m` pairs not yet told apart are tested (the paired t-test where the
//! two configurations share their problems, Welch's otherwise, two-sided) and taken in
//! increasing p: the `i`-th (0-based) is declared different while `p <= w_k / (m - i)`,
//! the step-down of Bartroff & Lai (2010, "Multistage tests of multiple hypotheses").
//! A configuration stops when every pair it is in is decided, the experiment when every
//! pair is or the last look is done; pairs still open then are *not shown different*.
//!
//! The guarantee: if the per-look p-values are valid (exactly so for normal per-repetition
//! values, approximately otherwise), the probability of declaring any truly equal pair
//! different, over every pair and look, is at most `alpha`. The first false declaration
//! happens at a look where at least the `m0` true nulls are still open, so it needs one of
//! them to have `p <= w_k / m0` at some look, and by the union bound that has probability
//! at most `m0 * sum_k w_k / m0 = alpha`. The union bound over looks is conservative (it
//! ignores the correlation between looks); AdaStop's permutation procedure (Mathieu et
//! al. 2023) spends the error more tightly at the cost of a permutation test per look.

use crate::analysis::stats;
use serde::{Deserialize, Serialize};

/// The procedure, in words (results.json and the report).
pub const PROCEDURE: &str = "group-sequential tests of every pair of configurations (the paired t-test where two share their problems, Welch's otherwise, two-sided) after each batch, the error rate spent over the looks by the Lan-DeMets Pocock-type function alpha ln(1 + (e - 1) t) and divided across pairs by the step-down of Bartroff & Lai (2010); a configuration stops when all its comparisons are decided, pairs still open at the last look are not shown different; the family-wise error rate over every pair and look is at most alpha";

/// The looks and the error spending of an adaptive experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design {
    pub min: u32,
    pub max: u32,
    pub batch: u32,
    pub alpha: f64,
}

impl Design {
    pub fn new(spec: &crate::suite::model::AdaptiveSpec) -> Self {
        Design {
            min: spec.min,
            max: spec.max.max(spec.min),
            batch: spec.batch.max(1),
            alpha: spec.alpha,
        }
    }

    /// The number of looks: `min`, then every `batch`, the last at `max`.
    pub fn looks(&self) -> u32 {
        1 + (self.max - self.min).div_ceil(self.batch)
    }

    /// The repetitions at look `k` (0-based).
    pub fn n_at(&self, k: u32) -> u32 {
        self.min
            .saturating_add(k.saturating_mul(self.batch))
            .min(self.max)
    }

    /// The error spent by the end of look `k`: `alpha ln(1 + (e - 1) n_k / max)`.
    pub fn spent(&self, k: u32) -> f64 {
        let t = f64::from(self.n_at(k)) / f64::from(self.max.max(1));
        if k + 1 >= self.looks() {
            return self.alpha;
        }
        self.alpha * (1.0 + (std::f64::consts::E - 1.0) * t).ln()
    }

    /// The error look `k` may spend: `spent(k) - spent(k - 1)`.
    pub fn budget(&self, k: u32) -> f64 {
        let before = if k == 0 { 0.0 } else { self.spent(k - 1) };
        (self.spent(k) - before).max(0.0)
    }
}

/// What an adaptive experiment decided (results.json `experiments[i].adaptive`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sequential {
    pub procedure: String,
    /// The metric compared (per-repetition values), and whether lower is better.
    pub metric: String,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub lower_is_better: bool,
    pub alpha: f64,
    pub min: u32,
    pub max: u32,
    pub batch: u32,
    /// Every look made, in order, with its tests.
    pub looks: Vec<Look>,
    /// Per learning configuration (configuration order): its repetitions and why it stopped.
    pub configs: Vec<Stop>,
    /// Per pair (configuration order), how it ended.
    pub pairs: Vec<PairOutcome>,
}

/// One look: the repetitions of the configurations still running, the error it could
/// spend, and the test of every open pair.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Look {
    pub repetitions: u32,
    pub budget: f64,
    pub tests: Vec<LookTest>,
}

/// One pair's test at one look.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LookTest {
    pub a: String,
    pub b: String,
    /// `paired` or `welch`.
    pub test: String,
    /// Two-sided p (`null` when it cannot be computed, e.g. a non-finite value).
    pub p: Option<f64>,
    /// The level it was held to (`budget / (open pairs - rank)`), when its turn came in
    /// the step-down; `null` after the first pair kept open.
    pub threshold: Option<f64>,
    pub decided: bool,
}

/// How a configuration ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    pub id: String,
    pub label: String,
    pub repetitions: u32,
    /// `decided` (every comparison decided), `max` (the last look), or `failed` (an
    /// external agent failed: not compared).
    pub reason: String,
}

/// How a pair ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairOutcome {
    pub a: String,
    pub b: String,
    /// `different`, `not_shown_different` (open at the last look) or `not_compared`.
    pub outcome: String,
    /// The repetitions of the look that decided it (or of the last look).
    pub repetitions: u32,
    pub p: Option<f64>,
    /// The better of the two when different (its id).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub better: Option<String>,
}

/// The state of an adaptive experiment between looks.
#[derive(Clone, Debug)]
pub struct Tracker {
    pub design: Design,
    /// The learners: id, label, and whether they share problems (the `paired_on` name).
    ids: Vec<(String, String, Option<String>)>,
    /// Pairs `(a, b)` with `a < b`, and whether each is still open.
    pairs: Vec<(usize, usize)>,
    open: Vec<bool>,
    ended: Vec<Option<PairOutcome>>,
    failed: Vec<bool>,
    record: Sequential,
    /// The next look (0-based).
    pub next: u32,
}

impl Tracker {
    /// A tracker of `learners` (id, label, paired_on), compared on `metric`.
    pub fn new(
        design: Design,
        metric: &str,
        lower_is_better: bool,
        learners: Vec<(String, String, Option<String>)>,
    ) -> Self {
        let n = learners.len();
        let mut pairs = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                pairs.push((a, b));
            }
        }
        let record = Sequential {
            procedure: PROCEDURE.into(),
            metric: metric.into(),
            lower_is_better,
            alpha: design.alpha,
            min: design.min,
            max: design.max,
            batch: design.batch,
            looks: Vec::new(),
            configs: Vec::new(),
            pairs: Vec::new(),
        };
        Tracker {
            design,
            ids: learners,
            open: vec![true; pairs.len()],
            ended: vec![None; pairs.len()],
            pairs,
            failed: vec![false; n],
            record,
            next: 0,
        }
    }

    /// The metric compared.
    pub fn metric(&self) -> &str {
        &self.record.metric
    }

    /// Whether learner `j` runs on at the next look.
    pub fn continues(&self, j: usize) -> bool {
        self.next < self.design.looks()
            && self
                .pairs
                .iter()
                .zip(&self.open)
                .any(|(&(a, b), &o)| o && (a == j || b == j))
    }

    /// Whether any learner runs on.
    pub fn running(&self) -> bool {
        (0..self.ids.len()).any(|j| self.continues(j))
    }

    /// Make the next look on `values[j]`, learner `j`'s per-repetition values so far
    /// (`None`: it failed). Learners in an open pair have `n_at(next)` values.
    pub fn look(&mut self, values: &[Option<&[f64]>]) {
        let k = self.next;
        let n = self.design.n_at(k);
        let last = k + 1 >= self.design.looks();
        for (j, v) in values.iter().enumerate() {
            if v.is_none() && !self.failed[j] {
                self.failed[j] = true;
            }
        }
        // Pairs with a failed learner are not compared.
        for (i, &(a, b)) in self.pairs.iter().enumerate() {
            if self.open[i] && (self.failed[a] || self.failed[b]) {
                self.open[i] = false;
                self.ended[i] = Some(PairOutcome {
                    a: self.ids[a].0.clone(),
                    b: self.ids[b].0.clone(),
                    outcome: "not_compared".into(),
                    repetitions: n,
                    p: None,
                    better: None,
                });
            }
        }
        let budget = self.design.budget(k);
        let open: Vec<usize> = (0..self.pairs.len()).filter(|&i| self.open[i]).collect();
        let mut tested: Vec<(usize, Option<f64>, &'static str)> = open
            .iter()
            .map(|&i| {
                let (a, b) = self.pairs[i];
                let (xa, xb) = (values[a].unwrap_or(&[]), values[b].unwrap_or(&[]));
                let paired = self.ids[a].2.is_some() && self.ids[a].2 == self.ids[b].2;
                let t = if paired {
                    stats::paired_test(xa, xb)
                } else {
                    stats::welch_test(&stats::summarize(xa), &stats::summarize(xb))
                };
                let p = t.map(|t| t.p_value).filter(|p| p.is_finite());
                (i, p, if paired { "paired" } else { "welch" })
            })
            .collect();
        // Increasing p (an incomputable p last), pair order among equals.
        tested.sort_by(|x, y| {
            x.1.unwrap_or(f64::INFINITY)
                .total_cmp(&y.1.unwrap_or(f64::INFINITY))
                .then(x.0.cmp(&y.0))
        });
        let m = tested.len();
        let mut stepping = true;
        let mut tests = Vec::with_capacity(m);
        for (rank, &(i, p, test)) in tested.iter().enumerate() {
            let (a, b) = self.pairs[i];
            let threshold = stepping.then(|| budget / (m - rank) as f64);
            let decided = stepping && p.zip(threshold).is_some_and(|(p, t)| p <= t);
            stepping = decided;
            if decided {
                self.open[i] = false;
                let (ma, mb) = (
                    stats::mean(values[a].unwrap_or(&[])),
                    stats::mean(values[b].unwrap_or(&[])),
                );
                let a_better = (ma > mb) != self.record.lower_is_better;
                self.ended[i] = Some(PairOutcome {
                    a: self.ids[a].0.clone(),
                    b: self.ids[b].0.clone(),
                    outcome: "different".into(),
                    repetitions: n,
                    p,
                    better: Some(self.ids[if a_better { a } else { b }].0.clone()),
                });
            } else if last {
                self.open[i] = false;
                self.ended[i] = Some(PairOutcome {
                    a: self.ids[a].0.clone(),
                    b: self.ids[b].0.clone(),
                    outcome: "not_shown_different".into(),
                    repetitions: n,
                    p,
                    better: None,
                });
            }
            tests.push(LookTest {
                a: self.ids[a].0.clone(),
                b: self.ids[b].0.clone(),
                test: test.into(),
                p,
                threshold,
                decided,
            });
        }
        // Tests in pair order in the record.
        tests.sort_by_key(|t| {
            let pos = |id: &str| self.ids.iter().position(|x| x.0 == id).unwrap_or(0);
            (pos(&t.a), pos(&t.b))
        });
        self.record.looks.push(Look {
            repetitions: n,
            budget,
            tests,
        });
        self.next = k + 1;
    }

    /// The record, with each learner's final repetitions (`reps[j]`).
    pub fn finish(mut self, reps: &[u32]) -> Sequential {
        let last_look = self.next >= self.design.looks();
        for (j, (id, label, _)) in self.ids.iter().enumerate() {
            let reason = if self.failed[j] {
                "failed"
            } else if last_look && reps.get(j) == Some(&self.design.max) {
                "max"
            } else {
                "decided"
            };
            self.record.configs.push(Stop {
                id: id.clone(),
                label: label.clone(),
                repetitions: reps.get(j).copied().unwrap_or(0),
                reason: reason.into(),
            });
        }
        self.record.pairs = self.ended.into_iter().flatten().collect();
        self.record
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::rng::RunRng;

    fn design(min: u32, max: u32, batch: u32) -> Design {
        Design {
            min,
            max,
            batch,
            alpha: 0.05,
        }
    }

    fn learners(n: usize) -> Vec<(String, String, Option<String>)> {
        (0..n)
            .map(|i| (format!("c{i}"), format!("config {i}"), None))
            .collect()
    }

    #[test]
    fn the_looks_end_at_max_and_spend_exactly_alpha() {
        let d = design(5, 100, 10);
        assert_eq!(d.looks(), 11);
        let ns: Vec<u32> = (0..d.looks()).map(|k| d.n_at(k)).collect();
        assert_eq!(ns, [5, 15, 25, 35, 45, 55, 65, 75, 85, 95, 100]);
        let total: f64 = (0..d.looks()).map(|k| d.budget(k)).sum();
        assert!((total - 0.05).abs() < 1e-15, "{total}");
        // The Pocock-type spending at t = 5/100: 0.05 ln(1 + (e - 1) 0.05).
        let first = 0.05 * (1.0 + (std::f64::consts::E - 1.0) * 0.05f64).ln();
        assert_eq!(d.budget(0), first);
        assert!((0..d.looks()).all(|k| d.budget(k) > 0.0));
        // One look when min = max: all of alpha at once.
        let one = design(10, 10, 5);
        assert_eq!((one.looks(), one.budget(0)), (1, 0.05));
    }

    /// A hand-made look: three learners, one clearly apart; the step-down levels are
    /// budget / 3 for the smallest p, then budget / 2.
    #[test]
    fn a_look_steps_down_through_the_smallest_p_values() {
        let d = design(6, 12, 6);
        let mut t = Tracker::new(d, "final_mean", false, learners(3));
        let a = [1.0, 1.1, 0.9, 1.05, 0.95, 1.0];
        let b = [1.02, 0.98, 1.01, 0.99, 1.0, 1.03];
        let c = [5.0, 5.1, 4.9, 5.05, 4.95, 5.0];
        t.look(&[Some(&a), Some(&b), Some(&c)]);
        let look = &t.record.looks[0];
        let budget = d.budget(0);
        assert_eq!(look.budget, budget);
        let by = |x: &str, y: &str| look.tests.iter().find(|t| t.a == x && t.b == y).unwrap();
        // a vs c and b vs c: tiny p, decided at budget / 3 and budget / 2 (in p order).
        let (ac, bc, ab) = (by("c0", "c2"), by("c1", "c2"), by("c0", "c1"));
        assert!(ac.decided && bc.decided && !ab.decided);
        let mut levels = [ac.threshold.unwrap(), bc.threshold.unwrap()];
        levels.sort_by(f64::total_cmp);
        assert_eq!(levels, [budget / 3.0, budget / 2.0]);
        assert_eq!(ab.threshold, Some(budget));
        let welch = stats::welch_test(&stats::summarize(&a), &stats::summarize(&b)).unwrap();
        assert_eq!(ab.p, Some(welch.p_value));
        // c has no open pair left; a and b go on.
        assert!(t.continues(0) && t.continues(1) && !t.continues(2));
        t.look(&[Some(&a), Some(&b), None]);
        let s = t.finish(&[12, 12, 6]);
        assert_eq!(
            s.configs
                .iter()
                .map(|c| c.reason.as_str())
                .collect::<Vec<_>>(),
            ["max", "max", "failed"]
        );
        let ends: Vec<(&str, Option<&str>)> = s
            .pairs
            .iter()
            .map(|p| (p.outcome.as_str(), p.better.as_deref()))
            .collect();
        assert_eq!(
            ends,
            [
                ("not_shown_different", None),
                ("different", Some("c2")),
                ("different", Some("c2"))
            ]
        );
    }

    /// Normal per-repetition values from the seeded generator.
    fn sample(rng: &mut RunRng, n: usize, mean: f64, out: &mut Vec<f64>) {
        while out.len() < n {
            out.push(mean + rng.normal());
        }
    }

    /// Run the procedure on simulated learners with the given means; returns whether any
    /// pair was declared different, and the repetitions each learner used.
    fn trial(rng: &mut RunRng, d: Design, means: &[f64]) -> (bool, Vec<u32>) {
        let mut t = Tracker::new(d, "final_mean", false, learners(means.len()));
        let mut xs: Vec<Vec<f64>> = vec![Vec::new(); means.len()];
        let mut reps = vec![0u32; means.len()];
        let mut first = true;
        while first || t.running() {
            let n = d.n_at(t.next) as usize;
            for (j, m) in means.iter().enumerate() {
                if first || t.continues(j) {
                    sample(rng, n, *m, &mut xs[j]);
                    reps[j] = n as u32;
                }
            }
            first = false;
            let v: Vec<Option<&[f64]>> = xs.iter().map(|x| Some(x.as_slice())).collect();
            t.look(&v);
        }
        let s = t.finish(&reps);
        (s.pairs.iter().any(|p| p.outcome == "different"), reps)
    }

    /// The error guarantee, simulated: four truly equal configurations (six pairs,
    /// twenty looks) are declared different in at most about alpha of 2000 seeded trials.
    #[test]
    fn equal_configurations_are_told_apart_in_at_most_alpha_of_trials() {
        let d = design(5, 100, 5);
        let mut rng = RunRng::from_seed([7; 16]);
        let trials = 2000;
        let false_alarms = (0..trials)
            .filter(|_| trial(&mut rng, d, &[0.0; 4]).0)
            .count();
        let rate = false_alarms as f64 / trials as f64;
        eprintln!("{false_alarms} false alarms in {trials} trials ({rate})");
        // alpha plus three binomial standard errors.
        let bound = 0.05 + 3.0 * (0.05f64 * 0.95 / trials as f64).sqrt();
        assert!(rate <= bound, "false alarm rate {rate} > {bound}");
        // The bound is not met by doing nothing: some trials do err (conservative, not void).
        assert!(false_alarms > 0, "no false alarm in {trials} trials");
    }

    /// A known difference of one standard deviation stops early: every trial tells the
    /// two apart, on average long before `max`.
    #[test]
    fn a_known_difference_stops_early() {
        let d = design(5, 100, 5);
        let mut rng = RunRng::from_seed([9; 16]);
        let mut used = 0u64;
        let trials = 200;
        for _ in 0..trials {
            let (different, reps) = trial(&mut rng, d, &[0.0, 1.0]);
            assert!(different);
            used += u64::from(reps[0]);
        }
        let mean = used as f64 / trials as f64;
        eprintln!("mean repetitions to tell 0 and 1 apart: {mean}");
        assert!(mean < 40.0, "mean repetitions {mean}");
    }
}
