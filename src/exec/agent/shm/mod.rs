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
//!
//! The parts: the layout's constants and the two slots (here), the mapping of the region
//! on either side (`region.rs`), a message sent, read and waited for (`message.rs`), the
//! futex beneath the waits (`futex.rs`).

mod futex;
mod message;
mod region;

pub use message::Wake;
pub use region::Region;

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
