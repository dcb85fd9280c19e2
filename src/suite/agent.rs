//! Resolving an external agent's command against the suite file's folder.
//!
//! The suite names files relative to itself; the plan carries them resolved
//! ([`AgentPlan`]) so the agent starts the same from any working directory, while
//! results keep the command as written (no absolute path reaches an output). Every file
//! the command names, and every file under `files`, is hashed into the agent's digest,
//! part of the cache key: editing the agent recomputes.
//!
//! The program is a file when it contains a `/` (resolved against the suite's folder),
//! the running rlsuite executable when it is the placeholder [`RLSUITE`] (so a suite can
//! run `rlsuite native-agent` wherever cargo or `cargo install` put the binary), and a
//! program looked up on `PATH` otherwise (not hashed). An argument is a file when one of
//! that name exists in the suite's folder; an argument starting with `-` is an option,
//! and one that also names a file is refused (the program would read it as an option:
//! `./-x.py` says it is a file).
//!
//! Agent files are opened like suite files ([`crate::suite::file`]): regular files only,
//! without blocking, hashed in a stream of at most [`MAX_AGENT_FILE_BYTES`] each and
//! [`MAX_AGENT_BYTES`] in all; each file is hashed once per load ([`FileDigests`]).

use crate::run::algo::external::ExternalParams;
use crate::suite::expand::Problem;
use crate::suite::file::{self, FileError};
use crate::suite::limits::{MAX_AGENT_BYTES, MAX_AGENT_FILE_BYTES};
use crate::suite::path::{Path, Seg};
use crate::suite::plan::{AgentPlan, SandboxPlan};
use sha2::{Digest, Sha256};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path as FsPath, PathBuf};

/// Extensions of script files: an argument ending in one must name an existing file.
const SCRIPTS: [&str; 8] = [".py", ".sh", ".jl", ".js", ".rb", ".R", ".pl", ".lua"];

/// The program placeholder for the running rlsuite executable.
pub const RLSUITE: &str = "{rlsuite}";

/// The digests of the agent files read during one load: (SHA-256, size) or the error, by
/// resolved path.
pub type FileDigests = RefCell<BTreeMap<PathBuf, Result<([u8; 32], u64), FileError>>>;

/// The first of `plan`'s files whose bytes are no longer those hashed into its digest
/// (a file that looks unchanged by length and time is hashed again when it is at most
/// 1 MiB, so an agent script is always compared by content).
pub fn changed_file(plan: &AgentPlan) -> Option<PathBuf> {
    plan.files.iter().zip(&plan.stamps).find_map(|(p, s)| {
        let now = crate::suite::plan::FileStamp::of(p, s.digest);
        if now == *s && s.len > 1 << 20 {
            return None;
        }
        match file::sha256(p, MAX_AGENT_FILE_BYTES) {
            Ok((d, _)) if d == s.digest => None,
            _ => Some(p.clone()),
        }
    })
}

/// Resolve `x` against `base` (the suite's folder). `at` maps a path relative to the
/// algorithm spec (`command[1]`) to its place in the suite; `seen` remembers the files
/// hashed so far.
pub fn resolve(
    x: &ExternalParams,
    base: &FsPath,
    seen: &FileDigests,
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
        "../../python/rlsuite_agent/__init__.py"
    )));
    let mut files = Vec::new();
    let mut stamps = Vec::new();
    let mut total = 0u64;
    let mut hash = |written: &str, path: &FsPath, seg: Vec<Seg>, problems: &mut Vec<Problem>| {
        let r = seen
            .borrow_mut()
            .entry(path.to_path_buf())
            .or_insert_with(|| file::sha256(path, MAX_AGENT_FILE_BYTES))
            .clone();
        let problem = match r {
            Ok((digest, n)) => {
                files.push(path.to_path_buf());
                stamps.push(crate::suite::plan::FileStamp::of(path, digest));
                h.update(written.as_bytes());
                h.update(b"\n");
                h.update(digest);
                total = total.saturating_add(n);
                if total <= MAX_AGENT_BYTES {
                    return;
                }
                format!(
                    "the agent's files have {total} bytes or more with `{written}`; an agent's files may have at most {MAX_AGENT_BYTES} bytes in all"
                )
            }
            Err(FileError::TooBig(n, limit)) => format!(
                "the agent file `{written}` has {n} bytes or more; an agent file may have at most {limit} bytes (it is hashed into the cache key)"
            ),
            Err(e) => format!(
                "cannot read the agent file `{written}` (relative to the suite's folder): {e}"
            ),
        };
        problems.push(Problem {
            path: at(&seg),
            message: problem,
        });
    };
    let Some(first) = x.command.first() else {
        return Err(problems);
    };
    let cmd = |i: usize| vec![Seg::Key("command".into()), Seg::Index(i)];
    let program = if first == RLSUITE {
        match std::env::current_exe() {
            Ok(exe) => {
                hash(first, &exe, cmd(0), &mut problems);
                exe
            }
            Err(e) => {
                problems.push(Problem {
                    path: at(&cmd(0)),
                    message: format!("cannot find the rlsuite executable for `{RLSUITE}`: {e}"),
                });
                PathBuf::from(first)
            }
        }
    } else if first.starts_with('{') {
        problems.push(Problem {
            path: at(&cmd(0)),
            message: format!(
                "unknown placeholder `{first}`; the one placeholder is `{RLSUITE}` (the rlsuite executable, e.g. `[\"{RLSUITE}\", native-agent]`)"
            ),
        });
        PathBuf::from(first)
    } else if first.contains('/') {
        let p = base.join(first);
        hash(first, &p, cmd(0), &mut problems);
        p
    } else {
        PathBuf::from(first)
    };
    let mut args = Vec::with_capacity(x.command.len().saturating_sub(1));
    for (i, a) in x.command.iter().enumerate().skip(1) {
        let p = base.join(a);
        // `symlink_metadata` of the link itself would differ from what the program opens.
        let what = std::fs::metadata(&p).ok().map(|m| m.file_type());
        let script = SCRIPTS.iter().any(|e| a.ends_with(e));
        match what {
            _ if a == RLSUITE => problems.push(Problem {
                path: at(&cmd(i)),
                message: format!(
                    "`{RLSUITE}` stands for the rlsuite executable only as the program (`command[0]`)"
                ),
            }),
            Some(t) if a.starts_with('-') && !t.is_dir() => problems.push(Problem {
                path: at(&cmd(i)),
                message: format!(
                    "`{a}` names a file of the suite's folder but starts with `-`, so the program would read it as an option; write `./{a}`"
                ),
            }),
            _ if a.starts_with('-') => {}
            Some(t) if t.is_file() => {
                hash(a, &p, cmd(i), &mut problems);
                args.push(p.to_string_lossy().into_owned());
                continue;
            }
            Some(t) if !t.is_dir() || script => problems.push(Problem {
                path: at(&cmd(i)),
                message: format!(
                    "the agent file `{a}` is not a regular file ({}); paths in `command` are relative to the suite's folder",
                    file::kind(&t)
                ),
            }),
            None if script => problems.push(Problem {
                path: at(&cmd(i)),
                message: format!(
                    "no agent file `{a}`: paths in `command` are relative to the suite's folder"
                ),
            }),
            _ => {}
        }
        args.push(a.clone());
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
        stamps,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn params(command: &[&str], files: &[&str]) -> ExternalParams {
        serde_json::from_value(serde_json::json!({"command": command, "files": files})).unwrap()
    }

    fn at(p: &[Seg]) -> Path {
        Path(p.to_vec())
    }

    #[test]
    fn the_placeholder_is_the_running_executable_and_nothing_else() {
        let seen = FileDigests::default();
        let base = FsPath::new(".");
        let a = resolve(&params(&[RLSUITE, "native-agent"], &[]), base, &seen, &at).unwrap();
        assert_eq!(a.program, std::env::current_exe().unwrap());
        assert_eq!(a.args, ["native-agent"]);
        for (command, message) in [
            (
                vec!["{rlsuite_bin_dir}/native_agent"],
                "unknown placeholder",
            ),
            (vec!["{rlsuite"], "unknown placeholder"),
            (vec!["python3", RLSUITE], "only as the program"),
        ] {
            let e = resolve(&params(&command, &[]), base, &seen, &at).unwrap_err();
            assert!(e[0].message.contains(message), "{command:?}: {e:?}");
            assert_eq!(
                e[0].path,
                at(&[Seg::Key("command".into()), Seg::Index(command.len() - 1)])
            );
        }
    }

    #[test]
    fn files_are_hashed_once_per_load() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("agent.py");
        std::fs::write(&f, "one").unwrap();
        let p = params(&["python3", "agent.py"], &["agent.py"]);
        let seen = FileDigests::default();
        let first = resolve(&p, dir.path(), &seen, &at).unwrap().digest;
        std::fs::write(&f, "two").unwrap();
        // The same load sees the file as it first read it; a new load reads it again.
        assert_eq!(resolve(&p, dir.path(), &seen, &at).unwrap().digest, first);
        let fresh = FileDigests::default();
        assert_ne!(resolve(&p, dir.path(), &fresh, &at).unwrap().digest, first);
        assert_eq!(seen.borrow().len(), 1);
    }
}
