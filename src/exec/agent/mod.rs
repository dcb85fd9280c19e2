//! External agents: computing a repetition of an `external` algorithm through an agent
//! process (the protocol: `docs/src/agent-protocol.md`).
//!
//! * [`protocol`] — the messages and the strict parsing of answers.
//! * [`process`] — one agent process: spawn, line I/O with a per-answer timeout,
//!   stderr tail, kill on drop.
//! * [`watch`] — the per-answer timeout (a watchdog thread per process).
//! * [`limits`] — CPU and memory limits, and the parent-death signal.
//! * [`pin`] — a worker thread and its agent process share one CPU (or, over shared
//!   memory, take one each).
//! * [`shm`] — the shared-memory transport of the per-step messages.
//! * [`sandbox`] — the confinement of every agent process (Landlock, seccomp).
//! * [`reap`] — process trees: orphans of agents killed and reaped.
//!
//! Process reuse: each worker thread keeps at most one agent process, and reuses it for
//! the next repetition of the same agent (the `init` message resets it), so there are
//! never more agent processes than `--threads` and an interpreter's start-up is paid
//! once per worker, not once per repetition. A failure on a reused process is retried
//! once on a fresh one, so an outcome never depends on which repetitions the process
//! served before (it is what a fresh process gives, on any thread count). A process that
//! failed is discarded; the processes end with their worker threads (and are killed by
//! the kernel if rlsuite dies). After a configuration failed on a worker, that worker skips its later
//! repetitions (a hanging agent costs about one timeout per worker, not one per
//! repetition); earlier ones still run, so the first failing repetition reported is
//! the same on any number of threads.

pub mod limits;
pub mod pin;
pub mod process;
pub mod protocol;
pub mod reap;
pub mod sandbox;
pub mod shm;
pub mod watch;

use crate::run::agent::AgentFailure;
use crate::run::indicator::IndicatorSpec;
use crate::run::outcome::Outcome;
use crate::run::rng::RunRng;
use crate::suite::plan::{AgentPlan, RunConfig};
use process::Process;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;

pub use crate::run::agent::SKIPPED;

thread_local! {
    static WORKER: RefCell<Worker> = RefCell::new(Worker::default());
}

#[derive(Default)]
struct Worker {
    process: Option<Process>,
    /// `(suite seed, experiment id, configuration id)` that failed on this worker, with
    /// the repetition that failed first here.
    failed: BTreeMap<(u64, String, String), u32>,
}

/// Compute repetition `rep` of configuration `c` (an external agent, `agent` its
/// resolved plan) through this worker's agent process.
pub fn run_repetition(
    suite_seed: u64,
    experiment_id: &str,
    c: &RunConfig,
    agent: &AgentPlan,
    indicators: &[IndicatorSpec],
    rep: u32,
) -> Outcome {
    let fail = |message: String| failure(rep, message);
    if c.algorithm.external().is_none() {
        return Outcome::Failed(fail("not an external agent (internal error)".into()));
    }
    let id = (suite_seed, experiment_id.to_string(), c.id.clone());
    WORKER.with(|w| {
        let Ok(mut w) = w.try_borrow_mut() else {
            return Outcome::Failed(fail("re-entrant agent call (internal error)".into()));
        };
        // Only later repetitions are skipped, so the first failing repetition in
        // repetition order is always computed, whatever the thread count.
        if w.failed.get(&id).is_some_and(|&first| rep > first) {
            let mut f =
                fail("skipped after an earlier repetition of this configuration failed".into());
            f.phase = SKIPPED.into();
            return Outcome::Failed(f);
        }
        // A failure on a process that served earlier repetitions is retried once on a
        // fresh one: every outcome is what a fresh process gives, whichever repetitions
        // the same process served before (so a stray line written after an answer to
        // `close` is never charged to the next repetition, on any thread count).
        let reused = w
            .process
            .as_ref()
            .is_some_and(|p| p.plan == *agent && p.healthy);
        let mut outcome = attempt(
            &mut w,
            (suite_seed, experiment_id),
            c,
            agent,
            indicators,
            rep,
        );
        if reused && matches!(outcome, Outcome::Failed(_)) {
            w.process = None;
            outcome = attempt(
                &mut w,
                (suite_seed, experiment_id),
                c,
                agent,
                indicators,
                rep,
            );
        }
        if matches!(outcome, Outcome::Failed(_)) {
            note_failure(&mut w.failed, id, rep);
        }
        outcome
    })
}

/// Repetition `rep` on this worker's process (reused for the same agent, else new);
/// a failed process is discarded.
fn attempt(
    w: &mut Worker,
    (suite_seed, experiment_id): (u64, &str),
    c: &RunConfig,
    agent: &AgentPlan,
    indicators: &[IndicatorSpec],
    rep: u32,
) -> Outcome {
    let fail = |message: String| Outcome::Failed(failure(rep, message));
    let Some(x) = c.algorithm.external() else {
        return fail("not an external agent (internal error)".into());
    };
    if w.process
        .as_ref()
        .is_some_and(|p| p.plan != *agent || !p.healthy)
    {
        w.process = None;
    }
    if w.process.is_none() {
        pin::pin_this_worker();
        match Process::spawn_with(agent, shm::offered() && pin::room_for_agents()) {
            Ok(p) => w.process = Some(p),
            Err(e) => return fail(e.message),
        }
    }
    let Some(p) = w.process.as_mut() else {
        return fail("no agent process (internal error)".into());
    };
    p.set_params(serde_json::to_string(&x.params).unwrap_or_else(|_| "{}".into()));
    let mut rng = RunRng::from_seed(c.seed(suite_seed, experiment_id, rep));
    let env = c.environment.for_repetition(rep);
    let outcome =
        crate::run::algo::run_agent(&env, p, &c.budget, x.gamma, indicators, rep, &mut rng);
    match outcome {
        Outcome::Failed(mut f) => {
            p.healthy = false;
            f.stderr = p.stderr_tail();
            f.message = sandbox::explain::portable(&f.message, &p.plan.cwd, Path::new(""));
            if let Some(why) = p.refused(&f.stderr) {
                f.message = format!("{}; {why}", f.message);
                f.stderr.push_str(&format!("\n[rlsuite] {why}\n"));
            }
            // What the agent wrote, made safe for every destination.
            f.message = crate::text::visible(&f.message, false).into_owned();
            f.line = f.line.map(|l| crate::text::visible(&l, false).into_owned());
            f.stderr = crate::text::visible(&f.stderr, true).into_owned();
            w.process = None;
            Outcome::Failed(f)
        }
        // The bytes that ran must be those hashed into the cache key.
        ok => match crate::suite::agent::changed_file(agent) {
            None => ok,
            Some(p) => {
                w.process = None;
                let shown =
                    sandbox::explain::portable(&p.to_string_lossy(), &agent.cwd, Path::new(""));
                fail(format!(
                    "the agent file `{shown}` changed while rlsuite ran it; its results are not kept under the old file's digest: run again"
                ))
            }
        },
    }
}

/// A failure of repetition `rep` before its first step.
fn failure(rep: u32, message: String) -> AgentFailure {
    AgentFailure {
        repetition: rep,
        step: 0,
        phase: "init".into(),
        message,
        line: None,
        stderr: String::new(),
    }
}

fn note_failure(
    failed: &mut BTreeMap<(u64, String, String), u32>,
    id: (u64, String, String),
    rep: u32,
) {
    let first = failed.entry(id).or_insert(rep);
    *first = (*first).min(rep);
}
