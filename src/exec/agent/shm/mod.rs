//! The shared-memory transport of the agent protocol (`docs/src/agent-protocol.md`,
//! "Shared memory"): the same lines as on the pipes, carried between `ready shm` and the
//! answer to `close` through two message slots in a sealed memory file, so a step costs
//! no system call when the worker and its agent each have a CPU to wait on.
//!
//! The region ([`SIZE`] bytes, a `memfd` sealed against shrinking and growing, so an agent
//! can never make rlsuite's mapping fault): a header, then one slot per direction. A slot
//! is a sequence number, a length and up to [`CAP`] bytes. The writer fills the bytes and
//! the length, then stores the next sequence number (release); the reader waits for it
//! (acquire) and copies the bytes out before looking at them. rlsuite numbers its
//! messages 1, 2, ...; the agent answers message `k` by storing `k` in its slot.
//!
//! Both sides wait the same way ([`Region::wait`]): busy-wait for as long as the header
//! says, then sleep in `FUTEX_WAIT` on the slot's sequence number with a flag raised, so
//! the writer wakes it (a system call only then), looking every millisecond at a pipe
//! (the agent's stdout for rlsuite, stdin for the agent) for the other side going away
//! or writing there instead. rlsuite offers the region only when the worker pool leaves
//! a CPU for each agent (`pin::room_for_agents`): a pair sharing one CPU does better on
//! the pipes, whose wake-ups hand the CPU over directly.
//!
//! The agent side is in this module too (`Region::from_env`), for agents written in Rust
//! (`src/bin/native_agent.rs`).

use std::io;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// Bytes of the region.
pub const SIZE: usize = 8192;
/// Bytes a message or an answer may hold.
pub const CAP: usize = 4024;
/// `RLSM`, little-endian, at offset 0.
pub const MAGIC: u32 = u32::from_le_bytes(*b"RLSM");
/// The layout's version, at offset 4.
pub const LAYOUT: u32 = 1;
/// The environment variable that gives the agent the region's file descriptor.
pub const ENV_FD: &str = "RLSUITE_AGENT_SHM_FD";
/// rlsuite's own switch: `RLSUITE_AGENT_SHM=off` offers no shared memory.
pub const SWITCH: &str = "RLSUITE_AGENT_SHM";

/// Offset of the busy-wait budget, microseconds (before sleeping).
const SPIN: usize = 8;
/// The longest busy-wait budget either side honours, microseconds.
pub const MAX_SPIN_US: u32 = 1000;
/// Offset of the slot capacity (informative, [`CAP`]).
const CAPACITY: usize = 12;
/// Offsets of the sleeping flags: 1 while rlsuite sleeps waiting for an answer (16), or
/// the agent waiting for a message (20), in `FUTEX_WAIT` on that slot's sequence number.
const RLSUITE_SLEEPS: usize = 16;
const AGENT_SLEEPS: usize = 20;

/// The two slots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// rlsuite's messages (offset 64).
    ToAgent,
    /// The agent's answers (offset 4160).
    FromAgent,
}

impl Slot {
    fn offset(self) -> usize {
        match self {
            Slot::ToAgent => 64,
            Slot::FromAgent => 4096 + 64,
        }
    }

    /// The flag of the side that waits on this slot.
    fn sleeper(self) -> usize {
        match self {
            Slot::ToAgent => AGENT_SLEEPS,
            Slot::FromAgent => RLSUITE_SLEEPS,
        }
    }
}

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

/// A mapping of the region.
pub struct Region {
    base: *mut u8,
    fd: i32,
}

// SAFETY: the mapping is plain shared memory, accessed through atomics and byte copies.
unsafe impl Send for Region {}

impl Region {
    /// A new region (rlsuite's side): a sealed memory file with the header written.
    #[cfg(target_os = "linux")]
    pub fn create() -> io::Result<Region> {
        // SAFETY: plain system calls on a descriptor this function owns; the mapping is
        // exactly SIZE bytes of a file sealed at SIZE bytes.
        unsafe {
            let fd = libc::memfd_create(
                c"rlsuite-agent".as_ptr(),
                libc::MFD_CLOEXEC | libc::MFD_ALLOW_SEALING,
            );
            if fd < 0 {
                return Err(io::Error::last_os_error());
            }
            let seals = libc::F_SEAL_SHRINK | libc::F_SEAL_GROW | libc::F_SEAL_SEAL;
            if libc::ftruncate(fd, SIZE as libc::off_t) != 0
                || libc::fcntl(fd, libc::F_ADD_SEALS, seals) != 0
            {
                let e = io::Error::last_os_error();
                libc::close(fd);
                return Err(e);
            }
            let r = Region::map(fd)?;
            r.word(CAPACITY).store(CAP as u32, Ordering::Relaxed);
            r.word(4).store(LAYOUT, Ordering::Relaxed);
            r.word(0).store(MAGIC, Ordering::Release);
            Ok(r)
        }
    }

    #[cfg(not(target_os = "linux"))]
    pub fn create() -> io::Result<Region> {
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "shared memory is offered on Linux only",
        ))
    }

    /// The agent's side: the region named by [`ENV_FD`], if rlsuite offered one and it
    /// is what it should be (size, magic, layout).
    pub fn from_env() -> Option<Region> {
        let fd: i32 = std::env::var(ENV_FD).ok()?.trim().parse().ok()?;
        // SAFETY: fstat on a descriptor number only reads its status.
        let size = unsafe {
            let mut st: libc::stat = std::mem::zeroed();
            if libc::fstat(fd, &mut st) != 0 {
                return None;
            }
            st.st_size
        };
        if size != SIZE as libc::off_t {
            return None;
        }
        let r = Region::map(fd).ok()?;
        (r.word(0).load(Ordering::Acquire) == MAGIC && r.word(4).load(Ordering::Relaxed) == LAYOUT)
            .then_some(r)
    }

    fn map(fd: i32) -> io::Result<Region> {
        // SAFETY: a fresh shared mapping of SIZE bytes; failure is checked.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                SIZE,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        if p == libc::MAP_FAILED {
            return Err(io::Error::last_os_error());
        }
        Ok(Region { base: p.cast(), fd })
    }

    /// The region's file descriptor (to hand to the agent).
    pub fn fd(&self) -> i32 {
        self.fd
    }

    fn word(&self, offset: usize) -> &AtomicU32 {
        debug_assert!(offset.is_multiple_of(4) && offset + 4 <= SIZE);
        // SAFETY: in bounds and aligned (the mapping is page-aligned); shared memory is
        // only ever accessed as atomics at these offsets.
        unsafe { &*self.base.add(offset).cast::<AtomicU32>() }
    }

    /// Tell both sides how long to busy-wait before sleeping, microseconds.
    pub fn set_spin_us(&self, us: u32) {
        self.word(SPIN)
            .store(us.min(MAX_SPIN_US), Ordering::Relaxed);
    }

    /// How long to busy-wait before sleeping (clamped: the agent may have written it).
    pub fn spin(&self) -> Duration {
        Duration::from_micros(self.word(SPIN).load(Ordering::Relaxed).min(MAX_SPIN_US) as u64)
    }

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

/// Sleeping on a word of the shared region until it changes (`FUTEX_WAIT`, shared
/// between processes), and waking its sleeper; elsewhere a plain sleep.
mod futex {
    use std::sync::atomic::AtomicU32;

    /// Sleep while `word` holds `value`, at most `ms` milliseconds.
    #[cfg(target_os = "linux")]
    pub fn wait(word: &AtomicU32, value: u32, ms: i32) {
        let t = libc::timespec {
            tv_sec: 0,
            tv_nsec: ms as libc::c_long * 1_000_000,
        };
        // SAFETY: FUTEX_WAIT on a valid, aligned word of a shared mapping, with a
        // timeout; the kernel only reads the word and the timespec.
        unsafe {
            libc::syscall(
                libc::SYS_futex,
                word.as_ptr(),
                libc::FUTEX_WAIT,
                value,
                &t as *const libc::timespec,
                std::ptr::null::<u32>(),
                0u32,
            );
        }
    }

    /// Wake the sleeper on `word`.
    #[cfg(target_os = "linux")]
    pub fn wake(word: &AtomicU32) {
        // SAFETY: FUTEX_WAKE on a valid word; wakes at most one waiter.
        unsafe {
            libc::syscall(libc::SYS_futex, word.as_ptr(), libc::FUTEX_WAKE, 1i32);
        }
    }

    #[cfg(not(target_os = "linux"))]
    pub fn wait(_word: &AtomicU32, _value: u32, ms: i32) {
        std::thread::sleep(std::time::Duration::from_millis(ms as u64));
    }

    #[cfg(not(target_os = "linux"))]
    pub fn wake(_word: &AtomicU32) {}
}

impl Drop for Region {
    fn drop(&mut self) {
        // SAFETY: unmapping this mapping once; the descriptor is this region's.
        unsafe {
            libc::munmap(self.base.cast(), SIZE);
            libc::close(self.fd);
        }
    }
}

/// Whether rlsuite offers shared memory (not `RLSUITE_AGENT_SHM=off`).
pub fn offered() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| {
        cfg!(target_os = "linux")
            && std::env::var(SWITCH).map_or(true, |v| {
                !matches!(
                    v.trim().to_ascii_lowercase().as_str(),
                    "off" | "0" | "no" | "false"
                )
            })
    })
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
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
    fn the_region_cannot_be_shrunk_by_the_agent() {
        let r = Region::create().unwrap();
        assert_ne!(unsafe { libc::ftruncate(r.fd(), 0) }, 0);
        assert_ne!(
            unsafe { libc::ftruncate(r.fd(), 2 * SIZE as libc::off_t) },
            0
        );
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
