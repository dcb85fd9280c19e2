//! What the kernel offers of the sandbox (Landlock's ABI, seccomp; probed once), how a
//! policy is confined on it (the level recorded per configuration in the results), and
//! the refusal, before any work, of runs that require more than it can enforce.

use crate::suite::plan::{Confinement, SandboxPlan};
use std::sync::OnceLock;

/// Tests only: pretend the kernel offers this Landlock ABI (0: none), to check what a
/// run on an older kernel records and refuses.
pub const TEST_ABI_ENV: &str = "RLSUITE_TEST_LANDLOCK_ABI";

/// The Landlock ABI that enforces the whole policy (TCP from 4, signal scoping from 6).
pub const FULL_ABI: i32 = 6;

/// What this kernel offers.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    /// Landlock's ABI version (0: none).
    pub landlock_abi: i32,
    /// Whether seccomp filters can be installed.
    pub seccomp: bool,
}

/// The kernel's Landlock ABI and seccomp support, probed once.
pub fn kernel() -> Kernel {
    static K: OnceLock<Kernel> = OnceLock::new();
    *K.get_or_init(|| {
        #[cfg(target_os = "linux")]
        let (mut abi, seccomp) = {
            // SAFETY: plain system calls with no pointers (the version query, PR_GET_SECCOMP).
            let abi = unsafe {
                libc::syscall(
                    libc::SYS_landlock_create_ruleset,
                    std::ptr::null::<u8>(),
                    0usize,
                    1u32,
                )
            };
            let seccomp = unsafe { libc::prctl(libc::PR_GET_SECCOMP, 0, 0, 0, 0) } >= 0;
            (abi.max(0) as i32, seccomp)
        };
        #[cfg(not(target_os = "linux"))]
        let (mut abi, seccomp) = (0, false);
        if let Some(t) = std::env::var(TEST_ABI_ENV)
            .ok()
            .and_then(|v| v.parse::<i32>().ok())
        {
            abi = abi.min(t.max(0));
        }
        Kernel {
            landlock_abi: abi,
            seccomp,
        }
    })
}

/// How a process with this policy is confined on this kernel.
pub fn confinement(policy: Option<&SandboxPlan>) -> Confinement {
    let Some(p) = policy else {
        return Confinement {
            level: "none".into(),
            loosened: vec!["off".into()],
            missing: vec![],
        };
    };
    let k = kernel();
    let mut loosened = Vec::new();
    if p.network {
        loosened.push("network".into());
    }
    if p.children {
        loosened.push("children".into());
    }
    if !p.read.is_empty() {
        loosened.push("read".into());
    }
    let mut missing: Vec<String> = Vec::new();
    let abi = k.landlock_abi;
    if abi < 1 {
        missing.push("Landlock (the filesystem, TCP and signals are not confined)".into());
    } else {
        if abi < 3 {
            missing.push(format!(
                "truncating files (Landlock ABI 3; the kernel has {abi})"
            ));
        }
        if abi < 4 && !p.network && !k.seccomp {
            missing.push(format!("TCP (Landlock ABI 4; the kernel has {abi})"));
        }
        if abi < 5 {
            missing.push(format!(
                "device ioctls (Landlock ABI 5; the kernel has {abi})"
            ));
        }
        if abi < 6 {
            missing.push(format!(
                "signals to other processes and abstract Unix sockets (Landlock ABI 6; the kernel has {abi})"
            ));
        }
    }
    if !k.seccomp {
        missing.push("seccomp (sockets, child processes and tracing are not refused)".into());
    }
    let level = if abi < 1 && !k.seccomp {
        "none"
    } else if missing.is_empty() {
        "full"
    } else {
        "partial"
    };
    Confinement {
        level: level.into(),
        loosened,
        missing,
    }
}

/// Record in `results` how every external agent's processes are confined here.
pub fn record(plan: &crate::suite::plan::Plan, results: &mut crate::analysis::Results) {
    for (e, re) in plan.experiments.iter().zip(&mut results.experiments) {
        for c in &e.configs {
            let Some(a) = &c.agent else { continue };
            for rc in re.configs.iter_mut().filter(|rc| rc.id == c.id) {
                rc.sandbox = Some(confinement(a.sandbox.as_ref()));
            }
            if let Some(rc) = re.evaluation.as_mut().and_then(|ev| ev.result.as_mut())
                && rc.id == c.id
            {
                rc.sandbox = Some(confinement(a.sandbox.as_ref()));
            }
        }
    }
}

/// Before any work: every external agent that requires the sandbox (`require` here,
/// `--require-sandbox` for all) gets the whole of it on this kernel, or an error naming
/// the configurations and what the kernel lacks.
pub fn require(plan: &crate::suite::plan::Plan, all: bool) -> crate::error::Result<()> {
    let mut bad = Vec::new();
    for e in &plan.experiments {
        for c in &e.configs {
            let Some(a) = &c.agent else { continue };
            let wanted = all || a.sandbox.as_ref().is_some_and(|s| s.require);
            if !wanted {
                continue;
            }
            if let Some(why) = shortfall(&confinement(a.sandbox.as_ref())) {
                bad.push(format!("  {} / {}: {why}", e.id, c.label));
            }
        }
    }
    if bad.is_empty() {
        return Ok(());
    }
    bad.truncate(20);
    Err(crate::error::Error::Usage(format!(
        "the sandbox is required ({}) but cannot be enforced in full; nothing was run:\n{}",
        if all {
            "--require-sandbox"
        } else {
            "`sandbox: {require: true}`"
        },
        bad.join("\n")
    )))
}

/// Why a run that requires the sandbox cannot have it here (`None`: it can).
pub fn shortfall(c: &Confinement) -> Option<String> {
    match c.level.as_str() {
        "full" => None,
        "none" if c.loosened.iter().any(|l| l == "off") => {
            Some("the agent's `sandbox` is `off`".into())
        }
        _ => Some(format!(
            "the kernel cannot enforce the whole sandbox: it lacks {}",
            c.missing.join("; ")
        )),
    }
}
