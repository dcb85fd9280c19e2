//! An agent's stderr: drained into a bounded tail (the last [`STDERR_TAIL`] bytes) by a
//! thread of its own, read back after a repetition, and what the sandbox refused found
//! in it.

use super::{Process, STDERR_TAIL};
use crate::exec::agent::sandbox;
use std::sync::atomic::Ordering;
use std::time::Duration;

/// The last bytes an agent wrote to stderr.
#[derive(Default)]
pub(super) struct Tail {
    pub(super) buf: Vec<u8>,
}

impl Tail {
    pub(super) fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
        if self.buf.len() > STDERR_TAIL {
            let cut = self.buf.len() - STDERR_TAIL;
            self.buf.drain(..cut);
        }
    }
}

impl Process {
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
}
