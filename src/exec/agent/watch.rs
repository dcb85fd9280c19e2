//! The watchdog of an agent process: the deadline of the pending answer, shared with a
//! small thread that kills the agent's process group when the answer is overdue (which
//! ends the blocking read on its stdout).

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

/// Watch `pid`'s process group until told to stop; kill it when an answer is overdue.
pub fn watchdog(watch: Arc<Watch>, pid: i32) {
    const TICK: u64 = 50_000_000;
    while !watch.stop.load(Ordering::Acquire) {
        let (d, now) = (watch.deadline.load(Ordering::Acquire), watch.now());
        if d != 0 && now >= d {
            watch.fired.store(true, Ordering::Release);
            // SAFETY: plain system call; the group's leader is not reaped before this
            // thread is joined (Process::drop), so the id cannot have been reused.
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
            return;
        }
        let wait = if d == 0 { TICK } else { (d - now).min(TICK) };
        std::thread::park_timeout(Duration::from_nanos(wait.max(1_000_000)));
    }
}
