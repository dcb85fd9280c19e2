//! Ending an agent process: how a process that broke off ended (its exit status), and on
//! drop its watchdog stopped, its process group killed, it reaped and its orphans swept.

use super::Process;
use crate::exec::agent::reap;
use crate::run::agent::AgentError;
use std::sync::atomic::Ordering;
use std::time::Duration;

impl Process {
    /// The agent is gone or broken: mark it and describe how it ended.
    pub(super) fn died(&mut self, what: String) -> AgentError {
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
