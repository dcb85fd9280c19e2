//! Executes a plan on worker threads, deterministically, with the per-repetition cache.
//!
//! Determinism: a repetition's numbers depend only on its seed (derived from the suite
//! seed and its identity, [`crate::suite::seed`]); repetitions run in any order on any
//! thread, but are handed to the analysis in repetition order, so every floating-point
//! reduction happens in a fixed order and `--threads 1` and `--threads 8` give the same
//! bytes.
//!
//! Memory: work units (repetitions, [`crate::exec::shard::Unit`]) are claimed in plan
//! order through a window of `2 x threads + 2`; an outcome lives from its computation
//! until its configuration's accumulator has taken it, so at most a window of outcomes
//! and the accumulators of the configurations in progress are in memory, however many
//! repetitions the plan has.
//!
//! [`run_repetition`] is the one function that computes a repetition.

use crate::analysis::{self, ConfigAccumulator, ConfigResult, Results};
use crate::error::{Error, Result};
use crate::exec::cache::{Cache, Limits, Lookup};
use crate::exec::progress::Reporter;
use crate::exec::shard::{self, Shard, Unit};
use crate::run::indicator::IndicatorSpec;
use crate::run::outcome::Outcome;
use crate::run::rng::RunRng;
use crate::suite::plan::{Plan, RunConfig};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How progress is shown on stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// A bar on a terminal; a plain line every few seconds otherwise.
    Auto,
    /// Nothing.
    Quiet,
}

/// Options of a run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads (default: one per core).
    pub threads: Option<usize>,
    /// The cache folder; `None` disables caching.
    pub cache: Option<PathBuf>,
    /// Ignore existing cache entries (they are still rewritten).
    pub fresh: bool,
    pub progress: Progress,
}

impl RunOptions {
    /// Options that read `cache` quietly and never ignore it: a scan of what it holds
    /// (`status`, `--merge`), which computes only what the cache lacks.
    pub fn reading(cache: &Cache) -> Self {
        RunOptions {
            threads: None,
            cache: Some(cache.dir().to_path_buf()),
            fresh: false,
            progress: Progress::Quiet,
        }
    }
}

/// What a run did (printed on stderr, never written into results).
#[derive(Clone, Debug, Default)]
pub struct RunStats {
    /// Repetitions in the plan.
    pub runs: u64,
    /// Repetitions computed (the rest came from the cache).
    pub computed: u64,
    /// Cache entries found corrupt or foreign and recomputed.
    pub invalid_cache: u64,
    /// Environment steps computed.
    pub steps: u64,
    pub wall: Duration,
    pub threads: usize,
}

impl RunStats {
    /// Add the work of a later stage of the same run.
    pub fn add(&mut self, other: &RunStats) {
        self.runs += other.runs;
        self.computed += other.computed;
        self.invalid_cache += other.invalid_cache;
        self.steps += other.steps;
        self.wall += other.wall;
        self.threads = self.threads.max(other.threads);
    }

    /// The one summary line.
    pub fn summary(&self) -> String {
        let secs = self.wall.as_secs_f64();
        let rate = if secs > 0.0 {
            self.steps as f64 / secs
        } else {
            0.0
        };
        let mut s = format!(
            "{} runs ({} computed, {} reused from the cache or shared with other configurations), {} environment steps in {:.2} s on {} thread{}: {}",
            self.runs,
            self.computed,
            self.runs - self.computed,
            crate::cli::group(self.steps),
            secs,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            crate::cli::rate(rate)
        );
        if self.invalid_cache > 0 {
            s.push_str(&format!(
                "; {} invalid cache entries recomputed",
                self.invalid_cache
            ));
        }
        s
    }
}

/// Run every repetition of the plan and analyse the results.
pub fn execute(plan: &Plan, opts: &RunOptions) -> Result<(Results, RunStats)> {
    let progress = Reporter::new(opts.progress, 0);
    let out = execute_counted(plan, opts, &progress);
    progress.finish();
    out
}

/// [`execute`], counting on `progress`: one count for both stages, the evaluation's
/// repetitions part of the run, so that it ends at the total the summary line gives.
fn execute_counted(
    plan: &Plan,
    opts: &RunOptions,
    progress: &Reporter,
) -> Result<(Results, RunStats)> {
    let units = shard::units(plan);
    let all: Vec<usize> = (0..units.len()).collect();
    let stage_reps: u64 = plan
        .experiments
        .iter()
        .filter_map(|e| e.evaluate.as_ref())
        .map(|s| u64::from(s.repetitions))
        .sum();
    progress.set_total(all.len() as u64 + stage_reps);
    // Adaptive experiments go on in batches until their tests are over.
    let (grouped, sequential, mut stats) = crate::exec::adaptive::run_tuning(plan, opts, progress)?;
    // Tune, then evaluate: the selected configurations on fresh repetitions.
    let (evaluated, more) = crate::exec::evaluate::run_stages(plan, &grouped, opts, progress)?;
    stats.add(&more);
    let mut results = analysis::assemble_staged(plan, grouped, evaluated);
    for (e, s) in results.experiments.iter_mut().zip(sequential) {
        e.adaptive = s;
    }
    crate::exec::agent::sandbox::record(plan, &mut results);
    Ok((results, stats))
}

#[cfg(test)]
mod progress_tests {
    use super::*;

    /// The count covers the evaluation stage: it ends at the runs the summary gives
    /// (tuning 2 configurations x 2 repetitions, then 3 fresh repetitions of the best).
    #[test]
    fn the_progress_count_ends_at_the_runs_of_both_stages() {
        let text = "name: p\nseed: 1\nenvironments: {w: {kind: windy_gridworld}}\ndefaults:\n  environment: w\n  policy: {kind: epsilon_greedy, epsilon: 0.1}\n  timesteps: 300\n  repetitions: 2\nexperiments:\n  - id: a\n    algorithm: {kind: q_learning, learning_rate: 0.5}\n    grid: {algorithm.learning_rate: [0.1, 0.5]}\n    evaluate: {select_by: final_mean, repetitions: 3}\n  - id: b\n    algorithm: {kind: sarsa, learning_rate: 0.5}\n";
        let plan = crate::suite::load_plan_from_str("p.yaml", text, &Default::default()).unwrap();
        let opts = RunOptions {
            threads: Some(2),
            cache: None,
            fresh: true,
            progress: Progress::Quiet,
        };
        let progress = Reporter::new(Progress::Quiet, 0);
        let (results, stats) = execute_counted(&plan, &opts, &progress).unwrap();
        assert!(results.experiments[0].evaluation.is_some());
        assert_eq!(stats.runs, 2 * 2 + 3 + 2);
        assert_eq!(progress.done(), stats.runs);
        assert_eq!(progress.total(), stats.runs);
    }
}

/// Compute shard `shard` of the plan into the cache (`opts.cache` must name one); no
/// analysis. Repetitions already in the cache are skipped.
pub fn compute_shard(plan: &Plan, opts: &RunOptions, shard: Shard) -> Result<RunStats> {
    if opts.cache.is_none() {
        return Err(Error::Usage(
            "a shard needs a cache to write into (--cache DIR)".into(),
        ));
    }
    let units = shard::units(plan);
    let of = shard::assign(&units, shard.count);
    let mut seen = std::collections::HashSet::new();
    let mine: Vec<usize> = (0..units.len())
        .filter(|&i| of[i] == shard.index && seen.insert(units[i].key.as_str()))
        .collect();
    let mut stats = run_units(plan, &units, &mine, opts, Sink::CacheOnly)?.1;
    // The adaptive experiments' later batches the cache now determines.
    let (more, pending) = crate::exec::adaptive::compute_shard_batches(plan, opts, shard)?;
    stats.add(&more);
    for id in pending {
        eprintln!(
            "shard {shard}: the next batch of the adaptive experiment `{id}` waits for repetitions of other shards (its tests decide it); run this shard again once every shard has finished"
        );
    }
    // The evaluation stages whose selection the cache now determines.
    let (more, pending) = crate::exec::evaluate::compute_shard_stages(plan, opts, shard)?;
    stats.add(&more);
    for id in pending {
        eprintln!(
            "shard {shard}: the evaluation stage of `{id}` waits for all its tuning repetitions; run this shard again once every shard has finished"
        );
    }
    Ok(stats)
}

/// Where computed outcomes go.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sink {
    /// To each configuration's accumulator, in repetition order.
    Analyse,
    /// Only into the cache.
    CacheOnly,
}

fn thread_count(opts: &RunOptions) -> usize {
    opts.threads
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1)
}

/// Run the units `todo` (indices into `units`, in plan order) on worker threads.
///
/// Workers claim units in order; a unit is claimed only while fewer than `window` claimed
/// units are waiting to be consumed, so memory holds at most `window` outcomes besides
/// the accumulators of the configurations in progress, whatever the repetition count.
/// The lowest unconsumed unit is always being computed or can be consumed at once, so the
/// window never deadlocks.
pub(crate) fn run_units(
    plan: &Plan,
    units: &[Unit],
    todo: &[usize],
    opts: &RunOptions,
    sink: Sink,
) -> Result<(Vec<ConfigResult>, RunStats)> {
    let progress = Reporter::new(opts.progress, todo.len() as u64);
    let out = run_units_with(plan, units, todo, opts, sink, &progress);
    progress.finish();
    out
}

/// As [`run_units`], counting the progress on `progress` (shared by the stages of a run).
pub(crate) fn run_units_with(
    plan: &Plan,
    units: &[Unit],
    todo: &[usize],
    opts: &RunOptions,
    sink: Sink,
    progress: &Reporter,
) -> Result<(Vec<ConfigResult>, RunStats)> {
    let (results, _, stats) = run_units_carrying(plan, units, todo, opts, sink, progress, None)?;
    Ok((results, stats))
}

/// Accumulators carried from one batch of repetitions to the next (adaptive
/// experiments, `exec::adaptive`): per configuration in plan order, the accumulator
/// that has taken repetitions `0..next` and goes on with `next`.
pub(crate) type Carry = Vec<Option<(u32, ConfigAccumulator)>>;

/// As [`run_units_with`]; configurations with a `carry` entry resume its accumulator
/// (their units in `todo` start at its `next`), and the accumulators are handed back
/// after their results are taken, to go on with the next batch.
pub(crate) fn run_units_carrying(
    plan: &Plan,
    units: &[Unit],
    todo: &[usize],
    opts: &RunOptions,
    sink: Sink,
    progress: &Reporter,
    carry: Option<Carry>,
) -> Result<(Vec<ConfigResult>, Carry, RunStats)> {
    let threads = thread_count(opts).min(todo.len().max(1));
    let start = Instant::now();
    let n_jobs = plan
        .experiments
        .iter()
        .map(|e| e.configs.len())
        .sum::<usize>();
    let mut limits: Vec<Option<Limits>> = vec![None; n_jobs];
    for &i in todo {
        let u = &units[i];
        if limits[u.job].is_none() {
            limits[u.job] = Some(Limits::for_unit(u.config, &u.experiment.indicators));
        }
    }
    let p = Pipeline {
        plan,
        units,
        todo,
        // Only the keys of this run are indexed.
        cache: opts
            .cache
            .as_ref()
            .map(|d| Cache::for_keys(d, todo.iter().map(|&i| units[i].key.as_str()))),
        fresh: opts.fresh,
        sink,
        limits,
        window: 2 * threads + 2,
        claim: Mutex::new(Claim::default()),
        wake: Condvar::new(),
        keep: carry
            .iter()
            .flatten()
            .map(|c| c.is_some())
            .chain(std::iter::repeat(false))
            .take(n_jobs)
            .collect(),
        jobs: carry
            .unwrap_or_default()
            .into_iter()
            .chain(std::iter::repeat_with(|| None))
            .take(n_jobs)
            .map(|c| {
                Mutex::new(match c {
                    Some((next_rep, acc)) => JobState {
                        next_rep,
                        acc: Some(acc),
                        ..JobState::default()
                    },
                    None => JobState::default(),
                })
            })
            .collect(),
        counters: Counters::default(),
        progress,
        warnings: Mutex::new(Vec::new()),
    };
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                crate::exec::agent::pin::enter_pool(threads);
                p.worker()
            });
        }
    });
    let Pipeline {
        jobs,
        claim,
        counters,
        warnings,
        ..
    } = p;
    for w in lock(&warnings).iter() {
        eprintln!("warning: {w}");
    }
    if let Some(why) = lock(&claim).failed.take() {
        return Err(Error::Internal(why));
    }
    let mut results = Vec::new();
    let mut carried: Carry = Vec::new();
    if sink == Sink::Analyse {
        let mut job = 0;
        for e in &plan.experiments {
            for c in &e.configs {
                let mut st = jobs[job].lock().unwrap_or_else(|e| e.into_inner());
                let (taken, acc, next) = (st.result.take(), st.acc.take(), st.next_rep);
                drop(st);
                let carried_result = match (&taken, &acc) {
                    // A carried configuration without new repetitions in this batch.
                    (None, Some(a)) if next == c.repetitions => Some(a.clone().finish()),
                    _ => None,
                };
                carried.push(acc.map(|a| (next, a)));
                results.push(match taken.or(carried_result) {
                    Some(r) => r,
                    // A configuration without repetitions.
                    None if c.repetitions == 0 => ConfigAccumulator::new(plan, e, c).finish(),
                    None => {
                        return Err(Error::Internal(format!(
                            "configuration {} of {} was not completed",
                            c.id, e.id
                        )));
                    }
                });
                job += 1;
            }
        }
    }
    let stats = RunStats {
        runs: todo.len() as u64,
        computed: counters.computed.load(Ordering::Relaxed),
        invalid_cache: counters.invalid.load(Ordering::Relaxed),
        steps: counters.steps.load(Ordering::Relaxed),
        wall: start.elapsed(),
        threads,
    };
    Ok((results, carried, stats))
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

#[derive(Default)]
struct Claim {
    /// Next position in `todo` to hand out.
    next: usize,
    /// Claimed units not yet consumed.
    outstanding: usize,
    /// Set when a worker failed: everyone stops.
    failed: Option<String>,
}

#[derive(Default)]
struct JobState {
    next_rep: u32,
    pending: BTreeMap<u32, Outcome>,
    acc: Option<ConfigAccumulator>,
    draining: bool,
    result: Option<ConfigResult>,
}

struct Pipeline<'a> {
    plan: &'a Plan,
    units: &'a [Unit<'a>],
    todo: &'a [usize],
    cache: Option<Cache>,
    fresh: bool,
    sink: Sink,
    limits: Vec<Option<Limits>>,
    window: usize,
    claim: Mutex<Claim>,
    wake: Condvar,
    jobs: Vec<Mutex<JobState>>,
    /// Per configuration: keep its accumulator after its result is taken (carried to a
    /// next batch).
    keep: Vec<bool>,
    counters: Counters,
    progress: &'a Reporter,
    warnings: Mutex<Vec<String>>,
}

impl Pipeline<'_> {
    fn worker(&self) {
        while let Some(i) = self.claim_next() {
            let u = &self.units[i];
            let got = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let o = self.obtain(u);
                if self.sink == Sink::Analyse {
                    self.deliver(u, o);
                } else {
                    self.consumed(1);
                }
            }));
            if let Err(panic) = got {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a panic".into());
                let mut c = lock(&self.claim);
                c.failed.get_or_insert(format!(
                    "repetition {} of {} ({}) failed: {what}",
                    u.rep, u.config.label, u.experiment.id
                ));
                drop(c);
                self.wake.notify_all();
                return;
            }
        }
    }

    /// The next unit to work on, waiting while the window is full; `None` when done.
    fn claim_next(&self) -> Option<usize> {
        let mut c = lock(&self.claim);
        loop {
            if c.failed.is_some() || c.next >= self.todo.len() {
                return None;
            }
            if c.outstanding < self.window {
                let i = self.todo[c.next];
                c.next += 1;
                c.outstanding += 1;
                return Some(i);
            }
            c = self.wake.wait(c).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn consumed(&self, n: usize) {
        lock(&self.claim).outstanding -= n;
        self.wake.notify_all();
    }

    /// The unit's outcome: from the cache, or computed (and then cached).
    fn obtain(&self, u: &Unit) -> Outcome {
        let limits = self.limits[u.job].as_ref();
        if let (Some(cache), Some(limits), false) = (&self.cache, limits, self.fresh) {
            match cache.get(&u.key, limits) {
                Lookup::Hit(o) => {
                    self.progress.inc(1, 0);
                    return *o;
                }
                Lookup::Miss => {}
                Lookup::Invalid(_) => {
                    self.counters.invalid.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        let outcome = run_repetition_recording(
            self.plan.suite.seed,
            &u.experiment.id,
            u.config,
            &u.experiment.indicators,
            u.rep,
        );
        let steps = match &outcome {
            Outcome::Learning(l) => l.rewards.len(),
            Outcome::Dp(_) | Outcome::Failed(_) => 0,
        };
        self.counters.computed.fetch_add(1, Ordering::Relaxed);
        self.counters.steps.fetch_add(steps, Ordering::Relaxed);
        self.progress.inc(1, steps);
        // A failed repetition (an external agent that crashed, hung, ...) is never cached.
        if let Some(cache) = &self.cache
            && !matches!(outcome, Outcome::Failed(_))
            && let Err(err) = cache.put(&u.key, &outcome)
        {
            let mut w = lock(&self.warnings);
            if w.is_empty() {
                w.push(format!(
                    "cannot write the cache entry {} into {}: {err}",
                    u.key,
                    cache.packs_dir().display()
                ));
            }
        }
        outcome
    }

    /// Hand an outcome to its configuration: it waits until the repetitions before it
    /// have been consumed, and whoever finds the next repetition present consumes it (the
    /// accumulation runs outside the lock, so other workers keep delivering).
    fn deliver(&self, u: &Unit, o: Outcome) {
        let job = &self.jobs[u.job];
        let mut st = lock(job);
        st.pending.insert(u.rep, o);
        if st.draining {
            return;
        }
        st.draining = true;
        loop {
            let rep = st.next_rep;
            let Some(o) = st.pending.remove(&rep) else {
                st.draining = false;
                return;
            };
            st.next_rep += 1;
            let mut acc = st
                .acc
                .take()
                .unwrap_or_else(|| ConfigAccumulator::new(self.plan, u.experiment, u.config));
            drop(st);
            acc.push(&o);
            drop(o);
            self.consumed(1);
            st = lock(job);
            if st.next_rep == u.config.repetitions {
                if self.keep[u.job] {
                    st.result = Some(acc.clone().finish());
                    st.acc = Some(acc);
                } else {
                    st.result = Some(acc.finish());
                }
            } else {
                st.acc = Some(acc);
            }
        }
    }
}

#[derive(Default)]
struct Counters {
    computed: AtomicU64,
    invalid: AtomicU64,
    steps: AtomicU64,
}

/// Compute one repetition from its seed (no cache), recording no indicators.
pub fn run_repetition(suite_seed: u64, experiment_id: &str, c: &RunConfig, rep: u32) -> Outcome {
    run_repetition_recording(suite_seed, experiment_id, c, &[], rep)
}

/// Compute one repetition from its seed (no cache), recording the experiment's
/// `indicators`: the single point where the executor asks for a repetition's numbers.
/// A problem family's environment is the repetition's own instance
/// ([`crate::run::env::EnvSpec::for_repetition`]).
pub fn run_repetition_recording(
    suite_seed: u64,
    experiment_id: &str,
    c: &RunConfig,
    indicators: &[IndicatorSpec],
    rep: u32,
) -> Outcome {
    if let Some(agent) = &c.agent {
        return crate::exec::agent::run_repetition(
            suite_seed,
            experiment_id,
            c,
            agent,
            indicators,
            rep,
        );
    }
    let mut rng = RunRng::from_seed(c.seed(suite_seed, experiment_id, rep));
    let env = c.environment.for_repetition(rep);
    c.algorithm
        .run_with_indicators(&env, c.policy.as_ref(), &c.budget, indicators, &mut rng)
}
