//! The watchdog of an agent process: the deadline of the pending answer, shared with a
//! small thread that kills the agent's process group when the answer is overdue (which
//! ends the blocking read on its stdout).

use crate::exec::agent::reap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The per-answer deadline shared with the watchdog thread.
pub struct Watch {
    pub base: Instant,
    /// Nanoseconds since `base` after which the pending answer is overdue; 0: none pending.
    pub deadline: AtomicU64,
    /// The watchdog killed the agent for an overdue answer.
    pub fired: AtomicBool,
    /// The watchdog saw the agent exit (its process group was then killed and its
    /// orphans swept, so nothing it started can hold its output open).
    pub exited: AtomicBool,
    pub stop: AtomicBool,
}

impl Watch {
    pub fn now(&self) -> u64 {
        self.base.elapsed().as_nanos() as u64
    }

    /// An answer is pending: overdue `timeout` from now.
    pub fn arm(&self, timeout: Duration) {
        let ns = timeout.as_nanos().min(u64::MAX as u128 / 2) as u64;
        let d = self.now().saturating_add(ns).max(1);
        self.deadline.store(d, Ordering::Release);
    }

    /// No answer pending.
    pub fn disarm(&self) {
        self.deadline.store(0, Ordering::Release);
    }
}

/// Watch `pid`'s process group until told to stop: kill it when an answer is overdue,
/// and when the agent has exited, kill what is left of its group and sweep its orphans
/// ([`reap::sweep`]), so that a descendant holding the agent's pipes cannot keep a read
/// waiting.
pub fn watchdog(watch: Arc<Watch>, pid: i32) {
    const TICK: u64 = 50_000_000;
    let mut sweeps = 0;
    while !watch.stop.load(Ordering::Acquire) {
        let (d, now) = (watch.deadline.load(Ordering::Acquire), watch.now());
        if d != 0 && now >= d && !watch.fired.load(Ordering::Acquire) {
            watch.fired.store(true, Ordering::Release);
            // SAFETY: plain system call; the group's leader is not reaped before this
            // thread is joined (Process::drop), so the id cannot have been reused.
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
        }
        if !watch.exited.load(Ordering::Acquire) && reap::exited(pid as u32) {
            watch.exited.store(true, Ordering::Release);
            // SAFETY: as above (the leader is a zombie until Process::drop reaps it).
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
        }
        if watch.exited.load(Ordering::Acquire) && sweeps < 20 {
            reap::sweep();
            sweeps += 1;
        }
        let d = watch.deadline.load(Ordering::Acquire);
        let wait = if d == 0 || watch.fired.load(Ordering::Acquire) {
            TICK
        } else {
            d.saturating_sub(now).min(TICK)
        };
        std::thread::park_timeout(Duration::from_nanos(wait.max(1_000_000)));
    }
}
