//! One agent process: spawning it, the line protocol over its stdin/stdout with a
//! per-answer timeout, its stderr captured into a bounded tail, resource limits, and
//! killing it (on drop, and by the kernel if rlsuite dies first).
//!
//! Reads block on the agent's stdout (two system calls per step: a write and a read);
//! a watchdog thread per process kills the agent's process group when an answer is
//! overdue, which ends the read, so a hung agent costs one timeout and the step loop
//! has no extra thread hop. Stderr is drained by a small thread into a
//! ring of the last [`STDERR_TAIL`] bytes, so an agent printing much to stderr neither
//! blocks nor grows memory, and nothing reaches rlsuite's own stderr or progress bar.
//!
//! A process may be offered a shared-memory region ([`shm`](super::shm), its descriptor in
//! `RLSUITE_AGENT_SHM_FD`; rlsuite offers it when the worker pool leaves a CPU for each
//! agent, [`Process::spawn_with`]); an agent that answers `init` with `ready shm` gets that
//! repetition's `start`, `step`, `end` and `close` messages through it and answers the
//! actions there, with no system call per step. A line on its stdout meanwhile (an
//! `error`, or the end of its output) ends the wait as on the pipe.

use crate::exec::agent::sandbox;
use crate::exec::agent::shm::Region;
use crate::exec::agent::watch::Watch;
use crate::suite::plan::AgentPlan;
use std::process::{Child, ChildStdin, ChildStdout};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Duration;

mod end;
mod over_shm;
mod pipe;
mod spawn;
mod stderr;

use stderr::Tail;

/// Extra time a new process has for its first answer (an interpreter's start-up, imports).
pub const STARTUP_GRACE: Duration = Duration::from_secs(10);

/// Bytes of an agent's stderr kept per repetition (the tail).
pub const STDERR_TAIL: usize = 4096;

/// A running agent speaking the protocol.
pub struct Process {
    pub plan: AgentPlan,
    child: Child,
    stdin: ChildStdin,
    stdout: ChildStdout,
    /// Bytes read from stdout, `buf[start..end]` not yet consumed.
    buf: Vec<u8>,
    start: usize,
    end: usize,
    out: Vec<u8>,
    stderr: Arc<Mutex<Tail>>,
    stderr_done: Arc<AtomicBool>,
    watch: Arc<Watch>,
    watchdog: Option<std::thread::JoinHandle<()>>,
    timeout: Duration,
    params_json: String,
    /// `n_states * n_actions` of the current repetition (bounds the close line).
    entries: usize,
    /// Whether the process may serve another repetition.
    pub healthy: bool,
    /// No answer read yet (the first gets [`STARTUP_GRACE`] more).
    fresh: bool,
    /// The shared-memory region offered to the agent.
    shm: Option<Region>,
    /// This repetition's messages go through `shm` (the agent said `ready shm`).
    shm_on: bool,
    /// The number of the last message sent through `shm`.
    seq: u32,
    /// The agent has been given a CPU of its own (both sides busy-wait).
    moved: bool,
    /// The last answer read from `shm`.
    answer: Vec<u8>,
    /// How it was started: its scratch folder (removed after it) and its confinement.
    launch: sandbox::Launch,
}

impl Process {
    /// Whether the current repetition's messages go through shared memory.
    pub fn uses_shm(&self) -> bool {
        self.shm_on
    }

    /// Set the params sent with the next `init` (compact JSON).
    pub fn set_params(&mut self, json: String) {
        self.params_json = json;
    }
}
