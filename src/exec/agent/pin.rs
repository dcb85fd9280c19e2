//! Pairing each worker thread with its agent process on one CPU.
//!
//! The protocol is strictly alternating: while the agent thinks, its worker waits, and
//! the other way round, so the pair never needs two CPUs at once. Left to the scheduler,
//! the two often land on different CPUs, and every answer then wakes a sleeping CPU
//! (on a virtual machine a costly exit and an inter-processor interrupt each way). On the
//! project's 2-core machine a pipe round trip costs about 5 µs with both ends on one CPU
//! and about 40 µs across two, which is the whole difference between ~160 000 and
//! ~25 000 steps per second for the native agent. So the first time a worker starts an
//! agent, it pins itself to one CPU of the process's allowed set (workers take the CPUs
//! in turn), and the agent inherits that CPU when it is forked from the worker.
//!
//! Results never depend on it. `RLSUITE_AGENT_PIN=off` in the environment turns it off
//! (for a machine where other work competes for the CPUs).

use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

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
        let cpu = cpus[NEXT.fetch_add(1, Ordering::Relaxed) % cpus.len()];
        // SAFETY: as above; pins only the calling thread.
        let ok = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
        };
        ok.then_some(cpu)
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    pub fn pin() -> Option<usize> {
        let _ = &super::NEXT;
        None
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
