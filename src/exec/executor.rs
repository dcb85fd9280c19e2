//! Executes a plan on rayon, deterministically, with the per-repetition cache.
//!
//! Determinism: a repetition's numbers depend only on its seed (derived from the suite
//! seed and its identity, [`crate::suite::seed`]); repetitions run in any order on any
//! thread, but are handed to the analysis in repetition order, so every floating-point
//! reduction happens in a fixed order and `--threads 1` and `--threads 8` give the same
//! bytes.
//!
//! Memory: configurations are processed as rayon tasks; a configuration's repetition
//! outcomes (compact, run-length encoded) are held only until its accumulator has taken
//! them, so at any time only the configurations being worked on are in memory.

use crate::analysis::{self, ConfigAccumulator, ConfigResult, Results};
use crate::error::{Error, Result};
use crate::exec::cache::{self, Cache, Lookup};
use crate::run::outcome::Outcome;
use crate::run::rng::RunRng;
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};
use crate::suite::seed;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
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
    /// The one summary line.
    pub fn summary(&self) -> String {
        let secs = self.wall.as_secs_f64();
        let rate = if secs > 0.0 {
            self.steps as f64 / secs
        } else {
            0.0
        };
        let mut s = format!(
            "{} runs ({} computed, {} from cache), {} environment steps in {:.2} s on {} thread{}: {:.1} M steps/s",
            self.runs,
            self.computed,
            self.runs - self.computed,
            crate::cli::group(self.steps),
            secs,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            rate / 1e6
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
    let threads = opts
        .threads
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Internal(format!("cannot start {threads} worker threads: {e}")))?;
    let start = Instant::now();
    let (runs, _) = plan.size();
    let progress = Reporter::new(opts.progress, runs);
    let counters = Counters::default();
    let cache = opts.cache.as_ref().map(Cache::new);
    let warnings = Mutex::new(Vec::<String>::new());

    let jobs: Vec<(&PlannedExperiment, &RunConfig)> = plan
        .experiments
        .iter()
        .flat_map(|e| e.configs.iter().map(move |c| (e, c)))
        .collect();
    let results: Vec<ConfigResult> = pool.install(|| {
        jobs.par_iter()
            .map(|(e, c)| {
                let outcomes: Vec<Outcome> = (0..c.repetitions)
                    .into_par_iter()
                    .map(|rep| {
                        let o = repetition(
                            plan,
                            e,
                            c,
                            rep,
                            cache.as_ref(),
                            opts.fresh,
                            &counters,
                            &warnings,
                        );
                        let steps = match &o {
                            Outcome::Learning(l) => l.rewards.len(),
                            Outcome::Dp(_) => 0,
                        };
                        progress.inc(1, steps);
                        o
                    })
                    .collect();
                let mut acc = ConfigAccumulator::new(plan, e, c);
                for o in &outcomes {
                    acc.push(o);
                }
                acc.finish()
            })
            .collect()
    });
    progress.finish();
    for w in warnings.into_inner().unwrap_or_default() {
        eprintln!("warning: {w}");
    }

    let mut grouped = Vec::with_capacity(plan.experiments.len());
    let mut it = results.into_iter();
    for e in &plan.experiments {
        grouped.push(it.by_ref().take(e.configs.len()).collect());
    }
    let results = analysis::assemble(plan, grouped);
    let stats = RunStats {
        runs,
        computed: counters.computed.load(Ordering::Relaxed),
        invalid_cache: counters.invalid.load(Ordering::Relaxed),
        steps: counters.steps.load(Ordering::Relaxed),
        wall: start.elapsed(),
        threads,
    };
    Ok((results, stats))
}

#[derive(Default)]
struct Counters {
    computed: AtomicU64,
    invalid: AtomicU64,
    steps: AtomicU64,
}

#[allow(clippy::too_many_arguments)]
fn repetition(
    plan: &Plan,
    e: &PlannedExperiment,
    c: &RunConfig,
    rep: u32,
    cache: Option<&Cache>,
    fresh: bool,
    counters: &Counters,
    warnings: &Mutex<Vec<String>>,
) -> Outcome {
    // indicators change what is recorded, not the numbers: part of the key, not the seed
    let key = if e.indicators.is_empty() {
        cache::key(plan.suite.seed, &e.id, &c.canonical, rep)
    } else {
        let ind = serde_json::to_string(&e.indicators).unwrap_or_default();
        cache::key(
            plan.suite.seed,
            &e.id,
            &format!("{}\nindicators={ind}", c.canonical),
            rep,
        )
    };
    if let Some(cache) = cache
        && !fresh
    {
        match cache.get(&key) {
            Lookup::Hit(o) => return *o,
            Lookup::Miss => {}
            Lookup::Invalid(_) => {
                counters.invalid.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    let outcome = run_repetition_recording(plan.suite.seed, &e.id, c, &e.indicators, rep);
    counters.computed.fetch_add(1, Ordering::Relaxed);
    if let Outcome::Learning(l) = &outcome {
        counters.steps.fetch_add(l.rewards.len(), Ordering::Relaxed);
    }
    if let Some(cache) = cache
        && let Err(err) = cache.put(&key, &outcome)
        && let Ok(mut w) = warnings.lock()
        && w.is_empty()
    {
        w.push(format!(
            "cannot write the cache entry {}: {err}",
            cache.path_of(&key).display()
        ));
    }
    outcome
}

/// Compute one repetition from its seed (no cache).
pub fn run_repetition(suite_seed: u64, experiment_id: &str, c: &RunConfig, rep: u32) -> Outcome {
    run_repetition_recording(suite_seed, experiment_id, c, &[], rep)
}

/// As [`run_repetition`], recording the experiment's indicators. A problem family's
/// environment is the repetition's own instance ([`crate::run::env::EnvSpec::for_repetition`]).
pub fn run_repetition_recording(
    suite_seed: u64,
    experiment_id: &str,
    c: &RunConfig,
    indicators: &[crate::run::indicator::IndicatorSpec],
    rep: u32,
) -> Outcome {
    let mut rng = RunRng::from_seed(seed::derive(suite_seed, experiment_id, &c.canonical, rep));
    let env = c.environment.for_repetition(rep);
    c.algorithm
        .run_with_indicators(&env, c.policy.as_ref(), &c.budget, indicators, &mut rng)
}

/// Progress on stderr.
struct Reporter {
    bar: Option<ProgressBar>,
    plain: Option<Mutex<(Instant, u64)>>,
    total: u64,
    done: AtomicU64,
    steps: AtomicU64,
    start: Instant,
}

impl Reporter {
    fn new(mode: Progress, total: u64) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (mode == Progress::Auto && tty).then(|| {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} runs  {msg}  eta {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        let plain = (mode == Progress::Auto && !tty).then(|| Mutex::new((Instant::now(), 0)));
        Reporter {
            bar,
            plain,
            total,
            done: AtomicU64::new(0),
            steps: AtomicU64::new(0),
            start: Instant::now(),
        }
    }

    fn inc(&self, n: u64, steps: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        let steps = self.steps.fetch_add(steps, Ordering::Relaxed) + steps;
        if let Some(b) = &self.bar {
            b.inc(n);
            let secs = self.start.elapsed().as_secs_f64();
            if secs > 0.0 {
                b.set_message(format!("{:.1} M steps/s", steps as f64 / secs / 1e6));
            }
        }
        if let Some(p) = &self.plain
            && let Ok(mut last) = p.lock()
            && last.0.elapsed() >= Duration::from_secs(10)
            && done > last.1
        {
            eprintln!(
                "progress: {done}/{} runs, {} environment steps",
                self.total,
                crate::cli::group(steps)
            );
            *last = (Instant::now(), done);
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
