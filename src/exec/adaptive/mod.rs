//! Adaptive experiments as work: their batches of repetitions, run, computed by shards,
//! or read from a cache (`status`, `--merge`).
//!
//! An adaptive experiment's plan gives every learning configuration `max` repetitions;
//! its first batch (`min`) is part of the plan's units ([`shard::units`]), each later
//! batch depends on the tests of the one before ([`crate::analysis::sequential`]). A
//! `Walk` goes through the batches in order: it runs (or finds in the cache) a batch
//! of every experiment still running, hands the repetitions to the accumulators carried
//! from the batch before (`executor::run_units_carrying`), makes the look, and sets the
//! next batch of the configurations still in an open pair. The repetitions are the same
//! ones with the same seeds whatever the thread count or the shards, and are accumulated
//! in repetition order, so the results are byte-identical.
//!
//! Shards: a `--shard I/N` run computes its share of the first batch with the rest of
//! the plan, then walks: each later batch whose predecessors are all in the cache is
//! divided among the shards on its own (longest first, per experiment) and the shard
//! computes its share; a batch that needs other shards' repetitions ends the walk of
//! that experiment, and a later pass of the same shard commands goes on from there.
//! That walk, and the scan of a cache, are `cached.rs`.

use crate::analysis::sequential::{Design, Sequential, Tracker};
use crate::analysis::{ConfigAccumulator, ConfigResult, ranking};
use crate::error::Result;
use crate::exec::executor::{self, Carry, RunOptions, RunStats, Sink};
use crate::exec::progress::Reporter;
use crate::exec::shard;
use crate::suite::plan::Plan;

mod cached;
pub use cached::{
    AdaptiveStatus, BatchState, compute_shard_batches, possible_keys, reached_plan, scan,
};

/// Whether any experiment of the plan decides its repetitions by the evidence.
pub fn has_adaptive(plan: &Plan) -> bool {
    plan.experiments.iter().any(|e| e.adaptive.is_some())
}

/// The per-repetition values of `metric` of a result (`None` when it failed).
fn values<'a>(r: &'a ConfigResult, metric: &str) -> Option<&'a [f64]> {
    let m = r.metrics.as_ref()?;
    let p = &m.per_repetition;
    Some(match metric {
        "auc_mean" => &p.auc,
        "return_final_mean" => &p.return_final,
        "return_mean" => &p.return_all,
        "rms_error_mean" => &p.rms_error,
        _ => &p.final_,
    })
}

/// One adaptive experiment on its way through its batches.
struct Experiment {
    /// Its index in the plan, and its first job (configuration, plan order).
    index: usize,
    first_job: usize,
    design: Design,
    /// Its learning configurations (indices into the experiment's configurations).
    learners: Vec<usize>,
    tracker: Option<Tracker>,
    /// Still walking: neither finished nor waiting for other shards.
    active: bool,
}

/// The batches of a plan's adaptive experiments, in order.
struct Walk<'p> {
    plan: &'p Plan,
    experiments: Vec<Experiment>,
    /// Per job: repetitions wanted by the end of the current batch, and done.
    target: Vec<u32>,
    done: Vec<u32>,
    carry: Carry,
    results: Vec<Option<ConfigResult>>,
    /// Whether the first batch (every experiment's, the whole plan's) is being walked.
    first: bool,
}

impl<'p> Walk<'p> {
    fn new(plan: &'p Plan) -> Self {
        let mut experiments = Vec::new();
        let (mut target, mut carry) = (Vec::new(), Vec::new());
        let mut job = 0;
        for (index, e) in plan.experiments.iter().enumerate() {
            let first_job = job;
            let mut learners = Vec::new();
            for (k, c) in e.configs.iter().enumerate() {
                match &e.adaptive {
                    Some(a) if c.algorithm.learns() => {
                        learners.push(k);
                        target.push(c.repetitions.min(a.min));
                        // Created from the plan's configuration (its `max` repetitions:
                        // the bands' choice is the same at every batch).
                        carry.push(Some((0, ConfigAccumulator::new(plan, e, c))));
                    }
                    _ => {
                        target.push(c.repetitions);
                        carry.push(None);
                    }
                }
                job += 1;
            }
            if let Some(a) = &e.adaptive {
                experiments.push(Experiment {
                    index,
                    first_job,
                    design: Design::new(a),
                    learners,
                    tracker: None,
                    active: true,
                });
            }
        }
        Walk {
            plan,
            experiments,
            done: vec![0; target.len()],
            results: vec![None; target.len()],
            target,
            carry,
            first: true,
        }
    }

    /// The plan of the current batch: the whole plan at first (every repetition of the
    /// other experiments, the first batch of the adaptive ones), then the active
    /// adaptive experiments whose `include` holds, each configuration at its target.
    /// Returns it with the plan job of each of its jobs.
    fn batch_plan(&self, include: impl Fn(usize) -> bool) -> (Plan, Vec<usize>) {
        let mut experiments = Vec::new();
        let mut jobs = Vec::new();
        let mut job = 0;
        for (i, e) in self.plan.experiments.iter().enumerate() {
            let walking = self
                .experiments
                .iter()
                .any(|x| x.index == i && x.active && include(i));
            if !(walking || self.first && e.adaptive.is_none() && include(i)) {
                job += e.configs.len();
                continue;
            }
            let mut x = e.clone();
            x.adaptive = None;
            for c in &mut x.configs {
                // Only carried learners go on after the first batch.
                c.repetitions = if self.first || self.carry[job].is_some() {
                    self.target[job]
                } else {
                    0
                };
                jobs.push(job);
                job += 1;
            }
            experiments.push(x);
        }
        let plan = Plan {
            suite: self.plan.suite.clone(),
            report: self.plan.report.clone(),
            experiments,
            checks: Vec::new(),
        };
        (plan, jobs)
    }

    /// The batch's new units: repetitions `done..target` of each configuration.
    fn todo(&self, units: &[shard::Unit], jobs: &[usize]) -> Vec<usize> {
        (0..units.len())
            .filter(|&i| units[i].rep >= self.done[jobs[units[i].job]])
            .collect()
    }

    /// Run (or read from the cache) the batch `plan`, carrying the accumulators.
    fn run(
        &mut self,
        plan: &Plan,
        jobs: &[usize],
        opts: &RunOptions,
        progress: &Reporter,
    ) -> Result<RunStats> {
        let units = shard::units(plan);
        let todo = self.todo(&units, jobs);
        let fresh: Vec<bool> = jobs
            .iter()
            .map(|&j| self.first || self.carry[j].is_some())
            .collect();
        let carry: Carry = jobs.iter().map(|&j| self.carry[j].take()).collect();
        let (results, carried, stats) = executor::run_units_carrying(
            plan,
            &units,
            &todo,
            opts,
            Sink::Analyse,
            progress,
            Some(carry),
        )?;
        for (((&j, r), c), fresh) in jobs.iter().zip(results).zip(carried).zip(fresh) {
            // A stopped learner, or a Q-value iteration, keeps its first result.
            if fresh {
                self.results[j] = Some(r);
                self.carry[j] = c;
                self.done[j] = self.target[j];
            }
        }
        Ok(stats)
    }

    /// The look of every active experiment whose batch is in (`include`), and the next
    /// batch's targets; an experiment whose tests are over stops walking.
    fn look(&mut self, include: impl Fn(usize) -> bool) {
        for x in self.experiments.iter_mut().filter(|x| x.active) {
            if !include(x.index) {
                continue;
            }
            let e = &self.plan.experiments[x.index];
            let results: Vec<&ConfigResult> = x
                .learners
                .iter()
                .filter_map(|&k| self.results[x.first_job + k].as_ref())
                .collect();
            if results.len() != x.learners.len() {
                x.active = false;
                continue;
            }
            let tracker = x.tracker.get_or_insert_with(|| {
                let spec = e.adaptive.as_ref().expect("adaptive experiment");
                let metric = spec.metric.clone().unwrap_or_else(|| {
                    let ms: Vec<_> = results.iter().filter_map(|r| r.metrics.as_ref()).collect();
                    ranking::ranked_metric(&ms).to_string()
                });
                let lower = metric == "rms_error_mean";
                let ids = results
                    .iter()
                    .map(|r| (r.id.clone(), r.label.clone(), r.paired_on.clone()))
                    .collect();
                Tracker::new(x.design, &metric, lower, ids)
            });
            let metric = tracker.metric().to_string();
            let v: Vec<Option<&[f64]>> = results.iter().map(|r| values(r, &metric)).collect();
            tracker.look(&v);
            let next = x.design.n_at(tracker.next);
            for (j, &k) in x.learners.iter().enumerate() {
                let job = x.first_job + k;
                if tracker.continues(j) {
                    self.target[job] = next;
                } else {
                    // Stopped: no more repetitions, its accumulator is dropped.
                    self.carry[job] = None;
                }
            }
            if !tracker.running() {
                x.active = false;
            }
        }
        self.first = false;
    }

    fn walking(&self) -> bool {
        self.experiments.iter().any(|x| x.active)
    }

    /// The results by experiment (plan order), and the records of the adaptive ones.
    fn finish(self) -> (Vec<Vec<ConfigResult>>, Vec<Option<Sequential>>) {
        let mut records: Vec<Option<Sequential>> = vec![None; self.plan.experiments.len()];
        for x in self.experiments {
            let reps: Vec<u32> = x
                .learners
                .iter()
                .map(|&k| {
                    self.results[x.first_job + k]
                        .as_ref()
                        .map_or(0, |r| r.repetitions)
                })
                .collect();
            if let Some(t) = x.tracker {
                records[x.index] = Some(t.finish(&reps));
            }
        }
        let mut grouped = Vec::new();
        let mut it = self.results.into_iter();
        for e in &self.plan.experiments {
            grouped.push(it.by_ref().take(e.configs.len()).flatten().collect());
        }
        (grouped, records)
    }
}

/// The tuning results by experiment (plan order), the adaptive experiments' records, and
/// what was run.
pub(crate) type Tuned = (Vec<Vec<ConfigResult>>, Vec<Option<Sequential>>, RunStats);

/// Run every tuning repetition the plan needs: the whole plan, with each adaptive
/// experiment's batches until its tests are over. Returns the results by experiment,
/// the adaptive experiments' records, and what was run.
pub(crate) fn run_tuning(plan: &Plan, opts: &RunOptions, progress: &Reporter) -> Result<Tuned> {
    let mut walk = Walk::new(plan);
    let mut stats = RunStats::default();
    loop {
        let (batch, jobs) = walk.batch_plan(|_| true);
        if !walk.first {
            let units = shard::units(&batch);
            let new = walk.todo(&units, &jobs).len() as u64;
            progress.set_total(progress.total() + new);
        }
        stats.add(&walk.run(&batch, &jobs, opts, progress)?);
        walk.look(|_| true);
        if !walk.walking() {
            break;
        }
    }
    let (grouped, records) = walk.finish();
    Ok((grouped, records, stats))
}
