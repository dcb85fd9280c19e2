//! Confinement of agent processes (`sandbox:` of an external agent; on by default).
//!
//! Before `exec`, in the child, with no root and no namespaces:
//! * Landlock ([`landlock`]) confines the filesystem: the agent may read its own files
//!   (the files its command and `files` name, the `_*` helpers and `rlsuite_agent.py`
//!   beside them, and list their folders), the interpreter's installation, the system's
//!   libraries and a few files of `/etc`, `/dev` and `/proc`; it may write only a scratch
//!   folder of its own ([`Scratch`], its `HOME` and `TMPDIR`, removed afterwards). TCP
//!   binds and connects are refused, and signals and abstract Unix sockets are scoped to
//!   the agent's own processes.
//! * seccomp ([`seccomp`]) refuses what Landlock does not cover: every socket (so no
//!   UDP, raw or Unix connection either), child processes (threads stay allowed),
//!   tracing other processes, io_uring, namespaces, mounts, kernel keys and modules.
//!
//! The policy is built in the parent ([`prepare`]: path descriptors, the ruleset, the
//! BPF programs); the child only makes the two system calls that apply it, which is all
//! that is safe between `fork` and `exec`. What the kernel offers is probed once
//! ([`kernel`]) and recorded per configuration ([`confinement`]); `--require-sandbox` or
//! `sandbox: {require: true}` refuses a run before any work where it falls short.
//! A refused access shows in the agent's failure as what it is ([`explain`]).

pub mod explain;
#[cfg(target_os = "linux")]
mod landlock;
pub mod python;
#[cfg(target_os = "linux")]
mod seccomp;

use crate::run::agent::AgentError;
use crate::suite::plan::{AgentPlan, Confinement, SandboxPlan};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// rlsuite's Python helper, written into every agent's scratch folder (first on its
/// `PYTHONPATH`), so `from rlsuite_agent import Agent, run` works with no copying and
/// imports the helper this binary was built with, before any copy installed in
/// site-packages (the wheel's `rlsuite_agent` module is the same file: `pyproject.toml`,
/// docs/src/install.md).
pub const PYTHON_HELPER: &str = include_str!("../../../../python/rlsuite_agent/__init__.py");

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

/// A scratch folder of one agent process (its `HOME` and `TMPDIR`), removed on drop.
pub struct Scratch {
    pub path: PathBuf,
}

impl Scratch {
    /// A new, empty folder under the system's temporary folder, only for this user.
    pub fn create() -> std::io::Result<Scratch> {
        use std::os::unix::fs::DirBuilderExt;
        use std::sync::atomic::{AtomicU64, Ordering};
        static N: AtomicU64 = AtomicU64::new(0);
        let base = std::env::temp_dir();
        let mut last = None;
        for _ in 0..16 {
            let mut b = [0u8; 8];
            getrandom(&mut b);
            let name = format!(
                "rlsuite-agent-{}-{}-{:016x}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed),
                u64::from_le_bytes(b)
            );
            let path = base.join(name);
            match std::fs::DirBuilder::new().mode(0o700).create(&path) {
                Ok(()) => return Ok(Scratch { path }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(e),
            }
        }
        Err(last.unwrap_or_else(|| std::io::Error::other("no free scratch folder name")))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        // remove_dir_all never follows a symbolic link an agent left there.
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

fn getrandom(b: &mut [u8]) {
    #[cfg(target_os = "linux")]
    // SAFETY: writes at most b.len() bytes into b.
    unsafe {
        libc::getrandom(b.as_mut_ptr().cast(), b.len(), 0);
    }
}

/// How to start one agent process: its program and arguments, environment, scratch
/// folder and (when sandboxed) the prepared confinement.
pub struct Launch {
    pub program: PathBuf,
    pub args: Vec<String>,
    pub scratch: Scratch,
    /// What the agent may read and write (for [`explain`]); empty when not sandboxed.
    pub readable: Vec<PathBuf>,
    pub writable: Vec<PathBuf>,
    pub sandboxed: bool,
    env: Vec<(OsString, OsString)>,
    clear_env: bool,
    #[cfg(target_os = "linux")]
    confine: Option<Prepared>,
}

#[cfg(target_os = "linux")]
struct Prepared {
    ruleset: Option<std::os::fd::OwnedFd>,
    filters: Vec<seccompiler::BpfProgram>,
}

/// Environment variables an agent keeps when sandboxed (everything else is cleared).
const KEPT_ENV: [&str; 14] = [
    "PATH",
    "LANG",
    "LANGUAGE",
    "LC_ALL",
    "LC_CTYPE",
    "LC_NUMERIC",
    "TZ",
    "PYTHONHASHSEED",
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_CORETYPE",
    "OPENBLAS_L2_SIZE",
    "VIRTUAL_ENV",
];

/// Everything a process of `plan` needs before it is spawned.
pub fn prepare(plan: &AgentPlan) -> Result<Launch, AgentError> {
    let scratch = Scratch::create()
        .map_err(|e| AgentError::new(format!("cannot create the agent's scratch folder: {e}")))?;
    std::fs::write(scratch.path.join("rlsuite_agent.py"), PYTHON_HELPER)
        .map_err(|e| AgentError::new(format!("cannot write the Python helper: {e}")))?;
    let user_pythonpath = std::env::var_os("PYTHONPATH");
    let mut pythonpath = scratch.path.clone().into_os_string();
    if let Some(p) = &user_pythonpath
        && !p.is_empty()
    {
        pythonpath.push(":");
        pythonpath.push(p);
    }
    let mut env: Vec<(OsString, OsString)> = vec![("PYTHONPATH".into(), pythonpath)];
    let Some(policy) = &plan.sandbox else {
        return Ok(Launch {
            program: plan.program.clone(),
            args: plan.args.clone(),
            scratch,
            readable: vec![],
            writable: vec![],
            sandboxed: false,
            env,
            clear_env: false,
            #[cfg(target_os = "linux")]
            confine: None,
        });
    };
    // The program as it will be executed: a Python interpreter (named, or a script's
    // `#!` line) is replaced by the interpreter it resolves to, so a version manager's
    // shim (a shell script that starts processes) is not run inside the sandbox.
    let (program, args, py) = python::resolve(plan)?;
    let mut readable: Vec<PathBuf> = Vec::new();
    readable.extend(plan.files.iter().cloned());
    readable.push(program.clone());
    readable.extend(policy.read.iter().cloned());
    if let Some(py) = &py {
        readable.extend(py.paths.iter().cloned());
        if let Some(u) = &py.user_base {
            env.push(("PYTHONUSERBASE".into(), u.clone().into_os_string()));
        }
    }
    if let Some(p) = &user_pythonpath {
        readable.extend(std::env::split_paths(p).filter(|p| p.is_absolute()));
    }
    // The helpers beside each agent file: `_*` entries and rlsuite_agent.py.
    let mut folders: Vec<PathBuf> = Vec::new();
    for f in &plan.files {
        if let Some(dir) = f.parent()
            && !folders.iter().any(|d| d == dir)
        {
            folders.push(dir.to_path_buf());
            readable.extend(helpers(dir));
        }
    }
    for k in KEPT_ENV {
        if let Some(v) = std::env::var_os(k) {
            env.push((k.into(), v));
        }
    }
    env.push(("HOME".into(), scratch.path.clone().into_os_string()));
    env.push(("TMPDIR".into(), scratch.path.clone().into_os_string()));
    env.push(("PYTHONDONTWRITEBYTECODE".into(), "1".into()));
    let writable = vec![scratch.path.clone()];
    #[cfg(target_os = "linux")]
    let confine = {
        let k = kernel();
        let ruleset = if k.landlock_abi >= 1 {
            Some(
                landlock::ruleset(k.landlock_abi, policy, &readable, &folders, &writable)
                    .map_err(|e| AgentError::new(format!("cannot prepare the sandbox: {e}")))?,
            )
        } else {
            None
        };
        let filters = if k.seccomp {
            seccomp::filters(policy)
                .map_err(|e| AgentError::new(format!("cannot prepare the sandbox: {e}")))?
        } else {
            vec![]
        };
        Some(Prepared { ruleset, filters })
    };
    Ok(Launch {
        program,
        args,
        scratch,
        readable,
        writable,
        sandboxed: true,
        env,
        clear_env: true,
        #[cfg(target_os = "linux")]
        confine,
    })
}

/// The `_*` files and folders and `rlsuite_agent.py` of `dir` (shared helpers).
fn helpers(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return vec![];
    };
    let mut out: Vec<PathBuf> = entries
        .flatten()
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            (n.starts_with('_') || n == "rlsuite_agent.py")
                && e.file_type().is_ok_and(|t| !t.is_symlink())
        })
        .map(|e| e.path())
        .collect();
    out.sort();
    out
}

impl Launch {
    /// Set the environment (first: a sandboxed agent's is cleared to [`KEPT_ENV`]).
    pub fn environment(&self, cmd: &mut Command) {
        if self.clear_env {
            cmd.env_clear();
        }
        for (k, v) in &self.env {
            cmd.env(k, v);
        }
    }

    /// When sandboxed, apply the confinement in the child just before `exec` (last:
    /// after the limits and the descriptors have been set up).
    pub fn confine(&mut self, cmd: &mut Command) {
        #[cfg(target_os = "linux")]
        if let Some(p) = &self.confine {
            use std::os::fd::AsRawFd;
            use std::os::unix::process::CommandExt;
            let fd = p.ruleset.as_ref().map(|f| f.as_raw_fd());
            let filters = p.filters.clone();
            // SAFETY: the closure makes only async-signal-safe system calls (prctl,
            // landlock_restrict_self, seccomp) on memory prepared before the fork.
            unsafe {
                cmd.pre_exec(move || {
                    if libc::prctl(libc::PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    if let Some(fd) = fd
                        && libc::syscall(libc::SYS_landlock_restrict_self, fd, 0u32) != 0
                    {
                        return Err(std::io::Error::last_os_error());
                    }
                    for f in &filters {
                        seccompiler::apply_filter(f).map_err(|e| match e {
                            seccompiler::Error::Seccomp(io) | seccompiler::Error::Prctl(io) => io,
                            _ => std::io::Error::from_raw_os_error(libc::EINVAL),
                        })?;
                    }
                    Ok(())
                });
            }
        }
    }

    /// Close the parent's copies of the prepared descriptors (after the spawn).
    pub fn spawned(&mut self) {
        #[cfg(target_os = "linux")]
        if let Some(p) = &mut self.confine {
            p.ruleset = None;
        }
    }
}
