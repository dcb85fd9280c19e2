//! Resolving an external agent's command against the suite file's folder.
//!
//! The suite names files relative to itself; the plan carries them resolved
//! ([`AgentPlan`]) so the agent starts the same from any working directory, while
//! results keep the command as written (no absolute path reaches an output). Every file
//! the command names, and every file under `files`, is hashed into the agent's digest,
//! part of the cache key: editing the agent recomputes.

use crate::run::algo::external::ExternalParams;
use crate::suite::expand::Problem;
use crate::suite::path::{Path, Seg};
use crate::suite::plan::{AgentPlan, SandboxPlan};
use sha2::{Digest, Sha256};
use std::path::{Path as FsPath, PathBuf};

/// Extensions of script files: an argument ending in one must name an existing file.
const SCRIPTS: [&str; 8] = [".py", ".sh", ".jl", ".js", ".rb", ".R", ".pl", ".lua"];

/// Resolve `x` against `base` (the suite's folder). `at` maps a path relative to the
/// algorithm spec (`command[1]`) to its place in the suite.
pub fn resolve(
    x: &ExternalParams,
    base: &FsPath,
    at: &dyn Fn(&[Seg]) -> Path,
) -> Result<AgentPlan, Vec<Problem>> {
    let base = if base.as_os_str().is_empty() {
        FsPath::new(".")
    } else {
        base
    };
    let base = std::path::absolute(base).unwrap_or_else(|_| base.to_path_buf());
    let mut problems = Vec::new();
    let mut h = Sha256::new();
    h.update(b"rlsuite/agent/v1\n");
    // rlsuite's own Python helper, on every agent's path: its edits recompute too.
    h.update(Sha256::digest(include_str!(
        "../../python/rlsuite_agent.py"
    )));
    let mut files = Vec::new();
    let mut hash = |written: &str, path: &FsPath, seg: Vec<Seg>, problems: &mut Vec<Problem>| {
        match std::fs::read(path) {
            Ok(bytes) => {
                files.push(path.to_path_buf());
                h.update(written.as_bytes());
                h.update(b"\n");
                h.update(Sha256::digest(&bytes));
                true
            }
            Err(e) => {
                problems.push(Problem {
                    path: at(&seg),
                    message: format!(
                        "cannot read the agent file `{written}` (relative to the suite's folder): {e}"
                    ),
                });
                false
            }
        }
    };
    let Some(first) = x.command.first() else {
        return Err(problems);
    };
    let cmd = |i: usize| vec![Seg::Key("command".into()), Seg::Index(i)];
    let program = if first.contains('/') {
        let p = base.join(first);
        hash(first, &p, cmd(0), &mut problems);
        p
    } else {
        PathBuf::from(first)
    };
    let mut args = Vec::with_capacity(x.command.len() - 1);
    for (i, a) in x.command.iter().enumerate().skip(1) {
        let p = base.join(a);
        if !a.starts_with('-') && p.is_file() {
            hash(a, &p, cmd(i), &mut problems);
            args.push(p.to_string_lossy().into_owned());
        } else {
            if SCRIPTS.iter().any(|e| a.ends_with(e)) {
                problems.push(Problem {
                    path: at(&cmd(i)),
                    message: format!(
                        "no agent file `{a}`: paths in `command` are relative to the suite's folder"
                    ),
                });
            }
            args.push(a.clone());
        }
    }
    for (i, f) in x.files.iter().enumerate() {
        hash(
            f,
            &base.join(f),
            vec![Seg::Key("files".into()), Seg::Index(i)],
            &mut problems,
        );
    }
    let sandbox = x.sandbox.policy().map(|p| SandboxPlan {
        read: p.read.iter().map(|r| base.join(r)).collect(),
        network: p.network,
        children: p.children,
        require: p.require,
    });
    if let Some(s) = &sandbox {
        for (i, (written, path)) in x.sandbox.read_paths().iter().zip(&s.read).enumerate() {
            if std::fs::symlink_metadata(path).is_err() {
                problems.push(Problem {
                    path: at(&[
                        Seg::Key("sandbox".into()),
                        Seg::Key("read".into()),
                        Seg::Index(i),
                    ]),
                    message: format!(
                        "no file or folder `{written}` (paths are relative to the suite's folder)"
                    ),
                });
            }
        }
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    Ok(AgentPlan {
        files,
        sandbox,
        program,
        args,
        cwd: base,
        digest: crate::suite::seed::hex(&h.finalize()),
        timeout_ms: (x.timeout * 1000.0).round().max(1.0) as u64,
        cpu_seconds: x.cpu_seconds,
        memory_mb: x.memory_mb,
    })
}
