//! Confinement of agent processes (`sandbox:` of an external agent; on by default).
//!
//! Before `exec`, in the child, with no root and no namespaces:
//! * Landlock (`landlock`) confines the filesystem: the agent may read its own files
//!   (the files its command and `files` name, the `_*` helpers and `rlsuite_agent.py`
//!   beside them, and list their folders), the interpreter's installation, the system's
//!   libraries and a few files of `/etc`, `/dev` and `/proc`; it may write only a scratch
//!   folder of its own ([`Scratch`], its `HOME` and `TMPDIR`, removed afterwards). TCP
//!   binds and connects are refused, and signals and abstract Unix sockets are scoped to
//!   the agent's own processes.
//! * seccomp (`seccomp`) refuses what Landlock does not cover: every socket (so no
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

mod scratch;
mod support;

pub use scratch::Scratch;
pub use support::{
    FULL_ABI, Kernel, TEST_ABI_ENV, confinement, kernel, record, require, shortfall,
};

use crate::run::agent::AgentError;
use crate::suite::plan::AgentPlan;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// rlsuite's Python helper, written into every agent's scratch folder (first on its
/// `PYTHONPATH`), so `from rlsuite_agent import Agent, run` works with no copying and
/// imports the helper this binary was built with, before any copy installed in
/// site-packages (the wheel's `rlsuite_agent` module is the same file: `pyproject.toml`,
/// docs/src/install.md).
pub const PYTHON_HELPER: &str = include_str!("../../../../python/rlsuite_agent/__init__.py");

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
    /// Set the environment (first: a sandboxed agent's is cleared to `KEPT_ENV`).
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
