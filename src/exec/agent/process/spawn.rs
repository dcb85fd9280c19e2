//! Starting an agent process: its command (sandbox prepared, limits, pipes, the
//! shared-memory offer, its own process group, the confinement last), then the threads
//! that drain its stderr and watch its answers' deadlines.

use super::{Process, Tail};
use crate::exec::agent::limits::limits;
use crate::exec::agent::shm::{self, Region};
use crate::exec::agent::watch::{Watch, watchdog};
use crate::exec::agent::{reap, sandbox};
use crate::run::agent::AgentError;
use crate::suite::plan::AgentPlan;
use std::io::Read;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

impl Process {
    /// Start the agent of `plan`, offering it shared memory unless `RLSUITE_AGENT_SHM=off`.
    pub fn spawn(plan: &AgentPlan) -> Result<Process, AgentError> {
        Process::spawn_with(plan, shm::offered())
    }

    /// Start the agent of `plan`; `offer_shm`: whether to offer it shared memory.
    pub fn spawn_with(plan: &AgentPlan, offer_shm: bool) -> Result<Process, AgentError> {
        crate::exec::agent::limits::check(plan).map_err(AgentError::new)?;
        let mut launch = sandbox::prepare(plan)?;
        let mut cmd = Command::new(&launch.program);
        launch.environment(&mut cmd);
        cmd.args(&launch.args)
            .current_dir(&plan.cwd)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        limits(&mut cmd, plan);
        let region = if offer_shm {
            Region::create().ok()
        } else {
            None
        };
        if region.is_none() {
            // Not offered: no stale offer inherited from rlsuite's own environment either.
            cmd.env_remove(shm::ENV_FD);
        }
        if let Some(r) = &region {
            use std::os::unix::process::CommandExt;
            let fd = r.fd();
            cmd.env(shm::ENV_FD, fd.to_string());
            // SAFETY: fcntl is async-signal-safe; it makes the region's descriptor (the
            // same number in the child) survive `exec` in this child only.
            unsafe {
                cmd.pre_exec(move || {
                    if libc::fcntl(fd, libc::F_SETFD, 0) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        {
            use std::os::unix::process::CommandExt;
            // Its own process group, so a timeout or the end kills what it started too.
            cmd.process_group(0);
        }
        // Last: the confinement, just before `exec`.
        launch.confine(&mut cmd);
        let spawned = reap::spawn(&mut cmd);
        launch.spawned();
        let mut child = spawned.map_err(|e| {
            AgentError::new(format!(
                "cannot start the agent `{}` (in the suite's folder){}: {e}",
                plan.program.display(),
                if launch.sandboxed { ", sandboxed" } else { "" }
            ))
        })?;
        let (Some(stdin), Some(stdout), Some(mut err)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            let _ = child.wait();
            reap::forget(child.id());
            return Err(AgentError::new("cannot open the agent's pipes"));
        };
        let stderr = Arc::new(Mutex::new(Tail::default()));
        let stderr_done = Arc::new(AtomicBool::new(false));
        let (tail, done) = (stderr.clone(), stderr_done.clone());
        let spawned = std::thread::Builder::new()
            .name("agent-stderr".into())
            .spawn(move || {
                let mut chunk = [0u8; 4096];
                while let Ok(n) = err.read(&mut chunk) {
                    if n == 0 {
                        break;
                    }
                    if let Ok(mut t) = tail.lock() {
                        t.push(&chunk[..n]);
                    }
                }
                done.store(true, Ordering::Release);
            });
        if spawned.is_err() {
            let _ = child.kill();
            let _ = child.wait();
            reap::forget(child.id());
            return Err(AgentError::new(
                "cannot start a thread for the agent's stderr",
            ));
        }
        let watch = Arc::new(Watch {
            base: Instant::now(),
            deadline: AtomicU64::new(0),
            fired: AtomicBool::new(false),
            exited: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let (w, pid) = (watch.clone(), child.id() as i32);
        let watchdog = match std::thread::Builder::new()
            .name("agent-watchdog".into())
            .spawn(move || watchdog(w, pid))
        {
            Ok(h) => h,
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                reap::forget(child.id());
                return Err(AgentError::new("cannot start a thread watching the agent"));
            }
        };
        Ok(Process {
            plan: plan.clone(),
            child,
            stdin,
            stdout,
            buf: vec![0; 1 << 16],
            start: 0,
            end: 0,
            out: Vec::with_capacity(256),
            stderr,
            stderr_done,
            watch,
            watchdog: Some(watchdog),
            timeout: Duration::from_millis(plan.timeout_ms),
            params_json: String::new(),
            entries: 0,
            healthy: true,
            fresh: true,
            shm: region,
            shm_on: false,
            seq: 0,
            moved: false,
            answer: Vec::with_capacity(64),
            launch,
        })
    }
}
