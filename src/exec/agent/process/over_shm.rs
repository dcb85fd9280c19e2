//! The per-step exchange of a [`Process`] over its shared-memory region (after the agent
//! answered `init` with `ready shm`).

use super::Process;
use crate::exec::agent::shm::{Slot, Wake};
use crate::exec::agent::{pin, protocol};
use crate::run::agent::AgentError;
use std::os::fd::AsRawFd;

impl Process {
    /// The agent answered `ready shm`: check the region was offered, and place the agent
    /// (once per process) and tell both sides how long to busy-wait.
    pub(super) fn take_shm(&mut self) -> Result<(), AgentError> {
        let Some(region) = &self.shm else {
            self.healthy = false;
            return Err(AgentError {
                message: "the agent answered `ready shm`, but no shared memory was offered \
                          (RLSUITE_AGENT_SHM=off, or not on Linux)"
                    .into(),
                line: Some("ready shm".into()),
            });
        };
        if !self.moved {
            self.moved = true;
            region.set_spin_us(pin::place_shm_agent(self.child.id() as i32));
        }
        Ok(())
    }

    /// Send the pending message through shared memory (as message `seq + 1`).
    pub(super) fn shm_send(&mut self) -> Result<(), AgentError> {
        self.seq = self.seq.wrapping_add(1);
        let sent = match &self.shm {
            Some(r) => r.send(Slot::ToAgent, self.seq, &self.out),
            None => Err(0),
        };
        self.out.clear();
        sent.map_err(|n| {
            self.healthy = false;
            AgentError::new(format!(
                "a message of {n} bytes does not fit the shared memory (internal error)"
            ))
        })
    }

    /// Send the pending message through shared memory and wait for the action there.
    pub(super) fn shm_action(&mut self) -> Result<usize, AgentError> {
        self.shm_send()?;
        let (Some(r), watch) = (&self.shm, &self.watch) else {
            return Err(AgentError::new("no shared memory (internal error)"));
        };
        let (timeout, mut armed) = (self.timeout, false);
        let mut arm = || {
            watch.arm(timeout);
            armed = true;
        };
        let wake = r.wait(Slot::FromAgent, self.seq, self.stdout.as_raw_fd(), &mut arm);
        if armed {
            self.watch.disarm();
        }
        let r = match wake {
            Wake::Message => {
                r.read(Slot::FromAgent, &mut self.answer);
                let a = self.answer.strip_suffix(b"\n").unwrap_or(&self.answer);
                protocol::parse_action(a)
            }
            // The agent wrote on its stdout instead, or its output ended.
            Wake::Pipe => {
                let line = self.line()?;
                match protocol::parse_action(line) {
                    Ok(_) => Err(AgentError {
                        message: "expected the action in shared memory (the agent said \
                                  `ready shm`), found it on stdout"
                            .into(),
                        line: Some(protocol::excerpt(line)),
                    }),
                    Err(e) => Err(e),
                }
            }
        };
        self.checked(r)
    }
}
