//! Containing agent process trees: no descendant of an agent outlives it.
//!
//! An agent runs in a process group of its own, killed whole when the agent ends, times
//! out or fails. A descendant can leave the group (`setsid`); the sandbox refuses child
//! processes by default, and `children: true` refuses `setsid`/`setpgid`, but with
//! `sandbox: off` nothing stops it. So the `rlsuite` binary makes itself a child
//! subreaper ([`become_subreaper`]): an orphaned descendant of an agent is re-parented
//! to rlsuite instead of to init, and [`sweep`] kills and reaps every child of rlsuite
//! that rlsuite did not start itself ([`spawn`] registers those). A sweep follows every
//! agent's end and the watchdog's noticing that an agent exited, so a grandchild that
//! holds an agent's output open cannot keep rlsuite waiting.
//!
//! Limit: after `kill -9` of rlsuite itself, agents die (their parent-death signal) but
//! the orphans of an unsandboxed agent go to init; only a cgroup could hold them.

use std::collections::BTreeMap;
use std::process::{Child, Command, Output};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// Process ids of the children rlsuite started (with a count: an id can be reused
/// between a reap and its `forget`).
static LIVE: Mutex<BTreeMap<u32, u32>> = Mutex::new(BTreeMap::new());

/// Whether this process is a subreaper whose unknown children are agents' orphans.
static SWEEPING: AtomicBool = AtomicBool::new(false);

/// Make this process a child subreaper and sweep its orphans from now on. Only for a
/// process that starts no children of its own except through [`spawn`] (the binary).
pub fn become_subreaper() {
    #[cfg(target_os = "linux")]
    // SAFETY: plain prctl with integer arguments.
    if unsafe { libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) } == 0 {
        SWEEPING.store(true, Ordering::Release);
    }
}

/// Start `cmd`, registered as one of rlsuite's own children.
pub fn spawn(cmd: &mut Command) -> std::io::Result<Child> {
    let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    let child = cmd.spawn()?;
    *live.entry(child.id()).or_insert(0) += 1;
    Ok(child)
}

/// `pid`, started by [`spawn`], has been reaped.
pub fn forget(pid: u32) {
    let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(n) = live.get_mut(&pid) {
        *n -= 1;
        if *n == 0 {
            live.remove(&pid);
        }
    }
}

/// Run `cmd` to its end with its output captured (registered while it runs).
pub fn output(cmd: &mut Command) -> std::io::Result<Output> {
    use std::process::Stdio;
    let child = spawn(
        cmd.stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )?;
    let pid = child.id();
    let out = child.wait_with_output();
    forget(pid);
    out
}

/// Kill and reap every child of rlsuite that it did not start (agents' orphans), and
/// theirs as they become orphans in turn. Does nothing unless [`become_subreaper`].
pub fn sweep() {
    if !SWEEPING.load(Ordering::Acquire) {
        return;
    }
    let live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    for _ in 0..64 {
        let orphans: Vec<u32> = children()
            .into_iter()
            .filter(|p| !live.contains_key(p))
            .collect();
        if orphans.is_empty() {
            return;
        }
        for &p in &orphans {
            // SAFETY: `p` is our own child and not yet reaped, so the id is its.
            unsafe {
                libc::kill(p as i32, libc::SIGKILL);
            }
        }
        for &p in &orphans {
            reap(p);
        }
    }
}

/// Wait (at most about a second) for child `p` after SIGKILL.
fn reap(p: u32) {
    for _ in 0..200 {
        let mut status = 0;
        // SAFETY: waits for our own child `p` only.
        let r = unsafe { libc::waitpid(p as i32, &mut status, libc::WNOHANG) };
        if r != 0 {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// The process ids whose parent is this process (from `/proc`).
fn children() -> Vec<u32> {
    let me = std::process::id();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return vec![];
    };
    let mut out = Vec::new();
    for e in dir.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        // `pid (comm) state ppid ...`; comm may hold spaces and parentheses.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|s| s.parse::<u32>().ok());
        if ppid == Some(me) {
            out.push(pid);
        }
    }
    out
}

/// Whether `pid` (our child) has exited, without reaping it.
pub fn exited(pid: u32) -> bool {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: siginfo_t is plain data; waitid with WNOWAIT leaves the child unreaped.
        let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
        let r = unsafe {
            libc::waitid(
                libc::P_PID,
                pid as libc::id_t,
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            )
        };
        // SAFETY: si_pid is set by waitid (0 when the child is still running).
        r == 0 && unsafe { info.si_pid() } != 0
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = pid;
        false
    }
}
