//! Resource limits (`setrlimit`) and the parent-death signal of an agent process,
//! applied in the child between `fork` and `exec`.

use crate::suite::plan::AgentPlan;
use std::process::Command;

/// Whether the limits of `plan` fit under rlsuite's own hard limits (a process cannot
/// raise a hard limit without privileges); an error names the limit and both values.
#[allow(clippy::unnecessary_cast)] // rlim_t is u64 on Linux, not everywhere
pub fn check(plan: &AgentPlan) -> Result<(), String> {
    let hard = |resource| {
        let mut l = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes into `l`.
        (unsafe { libc::getrlimit(resource, &mut l) } == 0).then_some(l.rlim_max)
    };
    let asks = [
        (
            "memory_mb",
            libc::RLIMIT_AS,
            plan.memory_mb.map(|m| m.saturating_mul(1 << 20)),
            1u64 << 20,
            "MiB",
        ),
        ("cpu_seconds", libc::RLIMIT_CPU, plan.cpu_seconds, 1, "s"),
    ];
    for (name, resource, want, unit, shown) in asks {
        let (Some(want), Some(max)) = (want, hard(resource)) else {
            continue;
        };
        if max != libc::RLIM_INFINITY && want as libc::rlim_t > max {
            return Err(format!(
                "`{name}: {}` is above the hard limit of this session ({} {shown}, `ulimit -H{}`): an unprivileged process cannot raise it; lower `{name}` or the hard limit",
                want / unit,
                max as u64 / unit,
                if name == "memory_mb" { "v" } else { "t" }
            ));
        }
    }
    Ok(())
}

/// Resource limits and the parent-death signal, applied in the child before `exec`.
pub fn limits(cmd: &mut Command, plan: &AgentPlan) {
    use std::os::unix::process::CommandExt;
    let cpu = plan.cpu_seconds;
    let mem = plan.memory_mb.map(|m| m.saturating_mul(1 << 20));
    // SAFETY: the closure only calls async-signal-safe functions (prctl, setrlimit).
    unsafe {
        cmd.pre_exec(move || {
            #[cfg(target_os = "linux")]
            {
                // Killed when the thread that started it (an rlsuite worker) ends, so
                // no agent outlives rlsuite even if rlsuite is killed.
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            }
            if let Some(c) = cpu {
                let l = libc::rlimit {
                    rlim_cur: c as libc::rlim_t,
                    rlim_max: c as libc::rlim_t,
                };
                if libc::setrlimit(libc::RLIMIT_CPU, &l) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
            }
            if let Some(m) = mem {
                let l = libc::rlimit {
                    rlim_cur: m as libc::rlim_t,
                    rlim_max: m as libc::rlim_t,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &l) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
            }
            Ok(())
        });
    }
}
