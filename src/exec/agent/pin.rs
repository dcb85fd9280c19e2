//! Where a worker thread and its agent process run: both on one CPU over the pipes, a
//! CPU each over shared memory.
//!
//! The protocol is strictly alternating: while the agent thinks, its worker waits, and
//! the other way round, so the pair never needs two CPUs at once. Left to the scheduler,
//! the two often land on different CPUs, and every answer then wakes a sleeping CPU
//! (on a virtual machine a costly exit and an inter-processor interrupt each way). On the
//! project's 2-core machine a pipe round trip costs about 5 µs with both ends on one CPU
//! and about 40 µs across two, which is the whole difference between ~160 000 and
//! ~25 000 steps per second for the native agent. So when a worker starts an agent, it
//! pins itself to one CPU of the process's allowed set (workers take the CPUs in turn; a
//! worker keeps its CPU), and the agent inherits that CPU when it is forked from the
//! worker.
//!
//! An agent that takes the shared-memory transport ([`super::shm`]) wants the opposite:
//! with no system call per step, the pair is fastest when each busy-waits on a CPU of its
//! own. So shared memory is offered only when the pool's workers leave a CPU for each
//! agent (`2 x workers <= CPUs`, [`room_for_agents`]), and an agent that takes it is
//! moved to a CPU no worker uses ([`place_shm_agent`]); both sides busy-wait up to
//! [`SPIN_OWN_US`] before sleeping. On a fuller machine the agents speak over the pipes:
//! measured on 2 cores with 2 workers, a pair sharing one CPU by yielding made 512 000
//! steps per second in all for the native agent when idle but fell to 103 000 beside two
//! busy processes, where the pipes (whose wake-ups hand the CPU straight over) made
//! 160 000.
//!
//! Results never depend on it. `RLSUITE_AGENT_PIN=off` in the environment turns it off
//! (for a machine where other work competes for the CPUs).

use std::cell::Cell;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

thread_local! {
    /// Worker threads of the pool this thread belongs to.
    static POOL: Cell<usize> = const { Cell::new(0) };
    /// The position in the allowed CPUs this worker pinned itself to.
    static SLOT: Cell<Option<usize>> = const { Cell::new(None) };
}

/// Called by each worker thread as it starts: the size of its pool.
pub fn enter_pool(workers: usize) {
    POOL.with(|p| p.set(workers));
}

/// Busy-wait budget (microseconds) of a shared-memory agent and its worker.
pub const SPIN_OWN_US: u32 = 50;

/// Whether the calling worker's pool leaves a CPU for each agent (`2 x workers <=
/// CPUs`): only then is an agent offered shared memory.
pub fn room_for_agents() -> bool {
    let workers = POOL.with(Cell::get);
    workers > 0 && imp::room(workers)
}

/// Place agent process `pid`, which has taken shared memory, on a CPU of its own (when
/// pinning is on); returns how long both sides busy-wait before sleeping (microseconds).
pub fn place_shm_agent(pid: i32) -> u32 {
    if let Some(slot) = SLOT.with(Cell::get) {
        imp::move_to(pid, slot, POOL.with(Cell::get));
    }
    SPIN_OWN_US
}

/// The environment variable that turns pinning off (`off`, `0`, `no` or `false`).
pub const ENV: &str = "RLSUITE_AGENT_PIN";

/// Pin the calling worker thread to the next CPU of the process's allowed set; returns
/// the CPU, or `None` when pinning is off, unsupported, or there is one CPU anyway.
pub fn pin_this_worker() -> Option<usize> {
    if !enabled() {
        return None;
    }
    imp::pin()
}

fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        std::env::var(ENV).map_or(true, |v| {
            !matches!(
                v.trim().to_ascii_lowercase().as_str(),
                "off" | "0" | "no" | "false"
            )
        })
    })
}

/// The next worker's turn among the allowed CPUs.
static NEXT: AtomicUsize = AtomicUsize::new(0);

#[cfg(target_os = "linux")]
mod imp {
    use super::{NEXT, Ordering};
    use std::sync::OnceLock;

    /// The CPUs the process may use, read once (before any worker narrowed its own set).
    fn allowed() -> &'static [usize] {
        static CPUS: OnceLock<Vec<usize>> = OnceLock::new();
        CPUS.get_or_init(|| {
            // SAFETY: `set` is a plain bit set of the size passed; 0 is the calling thread.
            unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0
                {
                    return Vec::new();
                }
                (0..libc::CPU_SETSIZE as usize)
                    .filter(|&c| libc::CPU_ISSET(c, &set))
                    .collect()
            }
        })
    }

    pub fn pin() -> Option<usize> {
        let cpus = allowed();
        if cpus.len() < 2 {
            return None;
        }
        // A worker keeps its CPU for every agent it starts.
        let slot = super::SLOT
            .with(|s| s.get())
            .unwrap_or_else(|| NEXT.fetch_add(1, Ordering::Relaxed) % cpus.len());
        let ok = set(0, cpus[slot]);
        if ok {
            super::SLOT.with(|s| s.set(Some(slot)));
        }
        ok.then_some(cpus[slot])
    }

    /// Whether `2 x workers <= CPUs`.
    pub fn room(workers: usize) -> bool {
        2 * workers <= allowed().len()
    }

    /// The agent of the worker at `slot` goes `workers` CPUs further on, which no worker
    /// of the pool takes when `2 x workers <= CPUs`.
    pub fn move_to(pid: i32, slot: usize, workers: usize) -> bool {
        let cpus = allowed();
        if workers == 0 || !room(workers) {
            return false;
        }
        set(pid, cpus[(slot + workers) % cpus.len()])
    }

    /// Pin thread or process `pid` (0: the calling thread) to `cpu`.
    fn set(pid: i32, cpu: usize) -> bool {
        // SAFETY: as above; changes only the affinity of `pid`.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(pid, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    pub fn pin() -> Option<usize> {
        let _ = (&super::NEXT, &super::SLOT);
        None
    }

    pub fn move_to(_pid: i32, _slot: usize, _workers: usize) -> bool {
        false
    }

    pub fn room(workers: usize) -> bool {
        std::thread::available_parallelism().map_or(1, |n| n.get()) >= 2 * workers
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn a_pinned_worker_runs_on_its_cpu_only_and_other_threads_are_untouched() {
        let before = imp_cpus_of_this_thread();
        let pinned = std::thread::spawn(|| (imp::pin(), imp_cpus_of_this_thread()))
            .join()
            .unwrap();
        match pinned {
            (Some(cpu), cpus) => assert_eq!(cpus, vec![cpu]),
            (None, _) => assert!(before.len() < 2, "pinning failed with {before:?} allowed"),
        }
        assert_eq!(imp_cpus_of_this_thread(), before);
    }

    fn imp_cpus_of_this_thread() -> Vec<usize> {
        // SAFETY: as in `imp`.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            assert_eq!(
                libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set),
                0
            );
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect()
        }
    }
}
