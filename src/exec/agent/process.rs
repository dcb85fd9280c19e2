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
//! A process may be offered a shared-memory region ([`shm`], its descriptor in
//! `RLSUITE_AGENT_SHM_FD`; rlsuite offers it when the worker pool leaves a CPU for each
//! agent, [`Process::spawn_with`]); an agent that answers `init` with `ready shm` gets that
//! repetition's `start`, `step`, `end` and `close` messages through it and answers the
//! actions there, with no system call per step. A line on its stdout meanwhile (an
//! `error`, or the end of its output) ends the wait as on the pipe.

use crate::exec::agent::limits::limits;
use crate::exec::agent::protocol;
use crate::exec::agent::shm::{self, Region};
use crate::exec::agent::watch::{Watch, watchdog};
use crate::exec::agent::{reap, sandbox};
use crate::run::agent::{Agent, AgentError, AgentInit};
use crate::suite::plan::AgentPlan;
use std::io::{Read, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod over_shm;

/// Extra time a new process has for its first answer (an interpreter's start-up, imports).
pub const STARTUP_GRACE: Duration = Duration::from_secs(10);

/// Bytes of an agent's stderr kept per repetition (the tail).
pub const STDERR_TAIL: usize = 4096;

/// The last bytes an agent wrote to stderr.
#[derive(Default)]
struct Tail {
    buf: Vec<u8>,
}

impl Tail {
    fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
        if self.buf.len() > STDERR_TAIL {
            let cut = self.buf.len() - STDERR_TAIL;
            self.buf.drain(..cut);
        }
    }
}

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
    /// Start the agent of `plan`, offering it shared memory unless `RLSUITE_AGENT_SHM=off`.
    pub fn spawn(plan: &AgentPlan) -> Result<Process, AgentError> {
        Process::spawn_with(plan, shm::offered())
    }

    /// Start the agent of `plan`; `offer_shm`: whether to offer it shared memory.
    pub fn spawn_with(plan: &AgentPlan, offer_shm: bool) -> Result<Process, AgentError> {
        crate::exec::agent::limits::check(plan).map_err(AgentError::new)?;
        let mut launch = sandbox::prepare(plan)?;
        let mut cmd = Command::new(&launch.program);
        launch.environment(&mut cmd);
        cmd.args(&launch.args)
            .current_dir(&plan.cwd)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        limits(&mut cmd, plan);
        let region = if offer_shm {
            Region::create().ok()
        } else {
            None
        };
        if region.is_none() {
            // Not offered: no stale offer inherited from rlsuite's own environment either.
            cmd.env_remove(shm::ENV_FD);
        }
        if let Some(r) = &region {
            use std::os::unix::process::CommandExt;
            let fd = r.fd();
            cmd.env(shm::ENV_FD, fd.to_string());
            // SAFETY: fcntl is async-signal-safe; it makes the region's descriptor (the
            // same number in the child) survive `exec` in this child only.
            unsafe {
                cmd.pre_exec(move || {
                    if libc::fcntl(fd, libc::F_SETFD, 0) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        {
            use std::os::unix::process::CommandExt;
            // Its own process group, so a timeout or the end kills what it started too.
            cmd.process_group(0);
        }
        // Last: the confinement, just before `exec`.
        launch.confine(&mut cmd);
        let spawned = reap::spawn(&mut cmd);
        launch.spawned();
        let mut child = spawned.map_err(|e| {
            AgentError::new(format!(
                "cannot start the agent `{}` (in the suite's folder){}: {e}",
                plan.program.display(),
                if launch.sandboxed { ", sandboxed" } else { "" }
            ))
        })?;
        let (Some(stdin), Some(stdout), Some(mut err)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            let _ = child.wait();
            reap::forget(child.id());
            return Err(AgentError::new("cannot open the agent's pipes"));
        };
        let stderr = Arc::new(Mutex::new(Tail::default()));
        let stderr_done = Arc::new(AtomicBool::new(false));
        let (tail, done) = (stderr.clone(), stderr_done.clone());
        let spawned = std::thread::Builder::new()
            .name("agent-stderr".into())
            .spawn(move || {
                let mut chunk = [0u8; 4096];
                while let Ok(n) = err.read(&mut chunk) {
                    if n == 0 {
                        break;
                    }
                    if let Ok(mut t) = tail.lock() {
                        t.push(&chunk[..n]);
                    }
                }
                done.store(true, Ordering::Release);
            });
        if spawned.is_err() {
            let _ = child.kill();
            let _ = child.wait();
            reap::forget(child.id());
            return Err(AgentError::new(
                "cannot start a thread for the agent's stderr",
            ));
        }
        let watch = Arc::new(Watch {
            base: Instant::now(),
            deadline: AtomicU64::new(0),
            fired: AtomicBool::new(false),
            exited: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let (w, pid) = (watch.clone(), child.id() as i32);
        let watchdog = match std::thread::Builder::new()
            .name("agent-watchdog".into())
            .spawn(move || watchdog(w, pid))
        {
            Ok(h) => h,
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                reap::forget(child.id());
                return Err(AgentError::new("cannot start a thread watching the agent"));
            }
        };
        Ok(Process {
            plan: plan.clone(),
            child,
            stdin,
            stdout,
            buf: vec![0; 1 << 16],
            start: 0,
            end: 0,
            out: Vec::with_capacity(256),
            stderr,
            stderr_done,
            watch,
            watchdog: Some(watchdog),
            timeout: Duration::from_millis(plan.timeout_ms),
            params_json: String::new(),
            entries: 0,
            healthy: true,
            fresh: true,
            shm: region,
            shm_on: false,
            seq: 0,
            moved: false,
            answer: Vec::with_capacity(64),
            launch,
        })
    }

    /// Whether the current repetition's messages go through shared memory.
    pub fn uses_shm(&self) -> bool {
        self.shm_on
    }

    /// Set the params sent with the next `init` (compact JSON).
    pub fn set_params(&mut self, json: String) {
        self.params_json = json;
    }

    /// The agent's stderr since the last `init` (its last [`STDERR_TAIL`] bytes). After
    /// a failure, waits briefly for the agent's last words to arrive.
    pub fn stderr_tail(&mut self) -> String {
        if !self.healthy {
            let _ = self.child.kill();
            for _ in 0..50 {
                if self.stderr_done.load(Ordering::Acquire) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        let raw = self
            .stderr
            .lock()
            .map(|t| String::from_utf8_lossy(&t.buf).into_owned())
            .unwrap_or_default();
        sandbox::explain::portable(&raw, &self.plan.cwd, &self.launch.scratch.path)
    }

    /// What the sandbox refused, read from the agent's last words (`None`: nothing seen).
    pub fn refused(&self, stderr: &str) -> Option<String> {
        if !self.launch.sandboxed {
            return None;
        }
        sandbox::explain::refused(stderr, &self.plan.cwd, &self.launch.readable)
    }

    /// Send `line` as it is and read one answer expecting `ready` (conformance tests of
    /// an agent's handling of malformed or future messages).
    pub fn raw_exchange(&mut self, line: &str) -> Result<(), AgentError> {
        self.out.extend_from_slice(line.as_bytes());
        self.send()?;
        let r = protocol::parse_ready(self.line()?).map(|_| ());
        self.checked(r)
    }

    /// Write the pending message.
    fn send(&mut self) -> Result<(), AgentError> {
        let r = self
            .stdin
            .write_all(&self.out)
            .and_then(|_| self.stdin.flush());
        self.out.clear();
        r.map_err(|e| self.died(format!("cannot write to the agent: {e}")))
    }

    /// The agent is gone or broken: mark it and describe how it ended.
    fn died(&mut self, what: String) -> AgentError {
        self.healthy = false;
        // Give an exiting agent a moment so its exit status is known.
        let mut status = None;
        for _ in 0..20 {
            if let Ok(Some(s)) = self.child.try_wait() {
                status = Some(s);
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        AgentError::new(match status {
            Some(s) => format!("{what}; the agent exited ({s})"),
            None => what,
        })
    }

    /// Read one line of the agent's output, waiting at most the timeout.
    fn line(&mut self) -> Result<&[u8], AgentError> {
        let max = (self.entries * 32).max(1 << 16);
        let mut timeout = self.timeout;
        if self.fresh {
            timeout += STARTUP_GRACE;
        }
        let mut armed = false;
        loop {
            if let Some(pos) = self.buf[self.start..self.end]
                .iter()
                .position(|&b| b == b'\n')
            {
                if armed {
                    self.watch.disarm();
                }
                self.fresh = false;
                let line = self.start..self.start + pos;
                self.start += pos + 1;
                return Ok(&self.buf[line]);
            }
            if self.end - self.start > max {
                self.healthy = false;
                return Err(AgentError {
                    message: format!("the agent wrote a line longer than {max} bytes"),
                    line: Some(protocol::excerpt(&self.buf[self.start..self.start + 200])),
                });
            }
            if self.start > 0 {
                self.buf.copy_within(self.start..self.end, 0);
                self.end -= self.start;
                self.start = 0;
            }
            if self.end == self.buf.len() {
                let n = self.buf.len() * 2;
                self.buf.resize(n, 0);
            }
            if !armed {
                self.watch.arm(timeout);
                armed = true;
            }
            match self.stdout.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.watch.disarm();
                    let partial = (self.end > 0).then(|| protocol::excerpt(&self.buf[..self.end]));
                    let mut e = if self.watch.fired.load(Ordering::Acquire) {
                        self.healthy = false;
                        AgentError::new(format!(
                            "no answer within the timeout of {} s",
                            self.timeout.as_secs_f64()
                        ))
                    } else {
                        self.died("the agent closed its output before answering".into())
                    };
                    e.line = partial;
                    return Err(e);
                }
                Ok(n) => self.end += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    self.watch.disarm();
                    return Err(self.died(format!("cannot read from the agent: {e}")));
                }
            }
        }
    }

    fn action(&mut self) -> Result<usize, AgentError> {
        let r = protocol::parse_action(self.line()?);
        if r.is_err() {
            self.healthy = false;
        }
        r
    }

    fn checked<T>(&mut self, r: Result<T, AgentError>) -> Result<T, AgentError> {
        if r.is_err() {
            self.healthy = false;
        }
        r
    }
}

impl Agent for Process {
    fn init(&mut self, i: &AgentInit) -> Result<(), AgentError> {
        if let Ok(mut t) = self.stderr.lock() {
            t.buf.clear();
        }
        self.entries = i.n_states * i.n_actions;
        protocol::init(&mut self.out, i, &self.params_json);
        self.send()?;
        let r = protocol::parse_ready(self.line()?);
        self.shm_on = self.checked(r)?;
        if self.shm_on {
            self.take_shm()?;
        }
        Ok(())
    }

    #[inline]
    fn start(&mut self, s: usize) -> Result<usize, AgentError> {
        protocol::start(&mut self.out, s);
        if self.shm_on {
            return self.shm_action();
        }
        self.send()?;
        self.action()
    }

    #[inline]
    fn step(&mut self, r: f64, s: usize) -> Result<usize, AgentError> {
        protocol::step(&mut self.out, r, s);
        if self.shm_on {
            return self.shm_action();
        }
        self.send()?;
        self.action()
    }

    #[inline]
    fn end(&mut self, r: f64, s: usize, terminal: bool) -> Result<(), AgentError> {
        // No answer: the message goes out with the next one.
        protocol::end(&mut self.out, r, s, terminal);
        Ok(())
    }

    fn close(&mut self) -> Result<Option<Vec<f64>>, AgentError> {
        protocol::close(&mut self.out);
        if self.shm_on {
            // The answer to `close` (maybe a long Q-table) comes on stdout as always.
            self.shm_on = false;
            self.shm_send()?;
        } else {
            self.send()?;
        }
        let n = self.entries;
        let r = protocol::parse_close(self.line()?, n);
        self.checked(r)
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        // Stop the watchdog before reaping, so it can never signal a reused process id.
        self.watch.stop.store(true, Ordering::Release);
        if let Some(h) = self.watchdog.take() {
            h.thread().unpark();
            let _ = h.join();
        }
        // SAFETY: plain system call on the agent's own process group (not yet reaped).
        unsafe {
            libc::kill(-(self.child.id() as i32), libc::SIGKILL);
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        reap::forget(self.child.id());
        // Whatever it started that left its group is an orphan of rlsuite's now.
        reap::sweep();
    }
}
