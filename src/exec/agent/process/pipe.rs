//! Talking to an agent process over its stdin and stdout: writing a message, reading one
//! line within the per-answer timeout, and the protocol's messages as the [`Agent`]
//! trait (through shared memory instead when the agent said `ready shm`).

use super::{Process, STARTUP_GRACE};
use crate::exec::agent::protocol;
use crate::run::agent::{Agent, AgentError, AgentInit};
use std::io::{Read, Write};
use std::sync::atomic::Ordering;

impl Process {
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

    /// Read one line of the agent's output, waiting at most the timeout.
    pub(super) fn line(&mut self) -> Result<&[u8], AgentError> {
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

    pub(super) fn checked<T>(&mut self, r: Result<T, AgentError>) -> Result<T, AgentError> {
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
