//! One message crossing the region: sent into a slot (bytes, length, then the sequence
//! number, waking a sleeping reader), read out of it (copied before anything looks at it),
//! and waited for (busy-wait, then `FUTEX_WAIT` with a look at the pipe every millisecond).

use super::futex;
use super::{CAP, Region, Slot};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// What ended a [`Region::wait`].
#[derive(Debug, PartialEq, Eq)]
pub enum Wake {
    /// The awaited sequence number arrived.
    Message,
    /// The pipe has something to read or was closed (the other side wrote there, died,
    /// or was killed).
    Pipe,
}

/// The longest sleep in `FUTEX_WAIT` before looking at the pipe, milliseconds.
const SLEEP_MS: i32 = 1;

impl Region {
    /// The slot's sequence number.
    #[inline]
    pub fn seq(&self, slot: Slot) -> u32 {
        self.word(slot.offset()).load(Ordering::Acquire)
    }

    /// Put `bytes` into `slot` as message `seq`. Err if longer than [`CAP`].
    #[inline]
    pub fn send(&self, slot: Slot, seq: u32, bytes: &[u8]) -> Result<(), usize> {
        if bytes.len() > CAP {
            return Err(bytes.len());
        }
        let o = slot.offset();
        // SAFETY: `bytes.len() <= CAP` bytes at the slot's data, inside the mapping.
        unsafe {
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), self.base.add(o + 8), bytes.len());
        }
        self.word(o + 4)
            .store(bytes.len() as u32, Ordering::Relaxed);
        self.word(o).store(seq, Ordering::Release);
        // The store before the load of the flag (the sleeper stores its flag, then loads
        // the sequence number): one of the two sees the other's, so no wake-up is lost.
        std::sync::atomic::fence(Ordering::SeqCst);
        if self.word(slot.sleeper()).load(Ordering::Relaxed) == 1 {
            futex::wake(self.word(o));
        }
        Ok(())
    }

    /// Copy the slot's bytes into `out` (replacing its contents). The other side may be
    /// hostile: the length is clamped to [`CAP`] and the bytes are copied before anything
    /// looks at them.
    #[inline]
    pub fn read(&self, slot: Slot, out: &mut Vec<u8>) {
        let o = slot.offset();
        let n = (self.word(o + 4).load(Ordering::Relaxed) as usize).min(CAP);
        out.clear();
        out.reserve(n);
        // SAFETY: n <= CAP bytes inside the mapping into `out`'s reserved capacity; any
        // byte value is a valid u8.
        unsafe {
            std::ptr::copy_nonoverlapping(self.base.add(o + 8), out.as_mut_ptr(), n);
            out.set_len(n);
        }
    }

    /// Wait until `slot` holds message `seq`, or `pipe` (a file descriptor) becomes
    /// readable or closed: busy-wait for the budget, then sleep in `FUTEX_WAIT` (woken by
    /// the writer, or after a millisecond to look at the pipe). `sleeping` is called once, when
    /// the wait starts sleeping (rlsuite arms its timeout there: the fast phases are
    /// bounded anyway).
    pub fn wait(&self, slot: Slot, seq: u32, pipe: i32, sleeping: &mut dyn FnMut()) -> Wake {
        if self.seq(slot) == seq {
            return Wake::Message;
        }
        let start = Instant::now();
        let spin = self.spin();
        while !spin.is_zero() {
            for _ in 0..64 {
                std::hint::spin_loop();
                if self.seq(slot) == seq {
                    return Wake::Message;
                }
            }
            if start.elapsed() >= spin {
                break;
            }
        }
        sleeping();
        let (flag, word) = (self.word(slot.sleeper()), self.word(slot.offset()));
        loop {
            flag.store(1, Ordering::Relaxed);
            std::sync::atomic::fence(Ordering::SeqCst);
            let now = word.load(Ordering::Acquire);
            if now != seq {
                futex::wait(word, now, SLEEP_MS);
            }
            flag.store(0, Ordering::Relaxed);
            if self.seq(slot) == seq {
                return Wake::Message;
            }
            let mut p = libc::pollfd {
                fd: pipe,
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one pollfd, as passed; no waiting.
            let n = unsafe { libc::poll(&mut p, 1, 0) };
            if n > 0 && p.revents != 0 {
                return Wake::Pipe;
            }
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::super::{AGENT_SLEEPS, MAGIC};
    use super::*;

    #[test]
    fn a_message_and_its_answer_cross_the_region_and_overlong_ones_are_refused() {
        let r = Region::create().unwrap();
        // A second mapping of the same file, as the agent has it.
        let fd = unsafe { libc::dup(r.fd()) };
        let agent = Region::map(fd).unwrap();
        assert_eq!(agent.word(0).load(Ordering::Acquire), MAGIC);
        r.send(Slot::ToAgent, 1, b"step -1 31\n").unwrap();
        let mut b = Vec::new();
        let mut never = || panic!("no sleep expected");
        assert_eq!(agent.wait(Slot::ToAgent, 1, 0, &mut never), Wake::Message);
        agent.read(Slot::ToAgent, &mut b);
        assert_eq!(b, b"step -1 31\n");
        agent.send(Slot::FromAgent, 1, b"3\n").unwrap();
        assert_eq!(r.wait(Slot::FromAgent, 1, 0, &mut never), Wake::Message);
        r.read(Slot::FromAgent, &mut b);
        assert_eq!(b, b"3\n");
        assert_eq!(r.send(Slot::ToAgent, 2, &[b'x'; CAP + 1]), Err(CAP + 1));
        // A hostile length is clamped to the slot.
        agent
            .word(Slot::FromAgent.offset() + 4)
            .store(u32::MAX, Ordering::Relaxed);
        r.read(Slot::FromAgent, &mut b);
        assert_eq!(b.len(), CAP);
    }

    #[test]
    fn a_sleeping_waiter_raises_its_flag_and_the_message_ends_the_sleep() {
        let r = Region::create().unwrap();
        r.set_spin_us(0);
        let agent = Region::map(unsafe { libc::dup(r.fd()) }).unwrap();
        let mut fds = [0i32; 2];
        assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
        // rlsuite's side sends once the agent's side sleeps (its flag raised).
        let sender = std::thread::spawn(move || {
            while r.word(AGENT_SLEEPS).load(Ordering::SeqCst) != 1 {
                std::hint::spin_loop();
            }
            r.send(Slot::ToAgent, 1, b"start 3\n").unwrap();
            r
        });
        let mut slept = false;
        let woke = agent.wait(Slot::ToAgent, 1, fds[0], &mut || slept = true);
        assert_eq!(woke, Wake::Message);
        assert!(slept);
        assert_eq!(agent.word(AGENT_SLEEPS).load(Ordering::SeqCst), 0);
        drop(sender.join().unwrap());
        unsafe {
            libc::close(fds[0]);
            libc::close(fds[1]);
        }
    }

    #[test]
    fn a_closed_pipe_ends_the_wait() {
        let r = Region::create().unwrap();
        let mut fds = [0i32; 2];
        assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
        unsafe { libc::close(fds[1]) };
        let mut slept = false;
        assert_eq!(
            r.wait(Slot::FromAgent, 7, fds[0], &mut || slept = true),
            Wake::Pipe
        );
        assert!(slept);
        unsafe { libc::close(fds[0]) };
    }
}
