//! External agents: computing a repetition of an `external` algorithm through an agent
//! process (the protocol: `docs/agent-protocol.md`).
//!
//! * [`protocol`] — the messages and the strict parsing of answers.
//! * [`process`] — one agent process: spawn, line I/O with a per-answer timeout,
//!   stderr tail, kill on drop.
//! * [`watch`] — the per-answer timeout (a watchdog thread per process).
//! * [`limits`] — CPU and memory limits, and the parent-death signal.
//! * [`pin`] — a worker thread and its agent process share one CPU (or, over shared
//!   memory, take one each).
//! * [`shm`] — the shared-memory transport of the per-step messages.
//!
//! Process reuse: each worker thread keeps at most one agent process, and reuses it for
//! the next repetition of the same agent (the `init` message resets it), so there are
//! never more agent processes than `--threads` and an interpreter's start-up is paid
//! once per worker, not once per repetition. A process that failed is discarded; the
//! processes end with their worker threads (and are killed by the kernel if rlsuite
//! dies). After a configuration failed on a worker, that worker skips its later
//! repetitions (a hanging agent costs about one timeout per worker, not one per
//! repetition); earlier ones still run, so the first failing repetition reported is
//! the same on any number of threads.

pub mod limits;
pub mod pin;
pub mod process;
pub mod protocol;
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
    let fail = |message: String| AgentFailure {
        repetition: rep,
        step: 0,
        phase: "init".into(),
        message,
        line: None,
        stderr: String::new(),
    };
    let Some(x) = c.algorithm.external() else {
        return Outcome::Failed(fail("not an external agent (internal error)".into()));
    };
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
        // Reuse the worker's process for the same agent; otherwise start a new one.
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
                Err(e) => {
                    note_failure(&mut w.failed, id, rep);
                    return Outcome::Failed(fail(e.message));
                }
            }
        }
        let Some(p) = w.process.as_mut() else {
            return Outcome::Failed(fail("no agent process (internal error)".into()));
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
                w.process = None;
                note_failure(&mut w.failed, id, rep);
                Outcome::Failed(f)
            }
            ok => ok,
        }
    })
}

fn note_failure(
    failed: &mut BTreeMap<(u64, String, String), u32>,
    id: (u64, String, String),
    rep: u32,
) {
    let first = failed.entry(id).or_insert(rep);
    *first = (*first).min(rep);
}
