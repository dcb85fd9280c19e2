//! Finding the interpreter a sandboxed agent really runs, and what of it the agent
//! must read: a Python named in the command (`python3`, or a script's `#!` line) is
//! asked once, outside the sandbox and in isolated mode (`-I`: no agent code, no
//! current folder on its path), for its executable, prefixes and site-packages. The
//! agent is then started with that executable directly, so a version manager's shim
//! (pyenv's is a shell script that starts processes) is not run inside the sandbox, and
//! a virtual environment or a pyenv installation under the home folder stays readable.

use crate::run::agent::AgentError;
use crate::suite::plan::AgentPlan;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What a Python installation needs readable.
#[derive(Clone, Debug)]
pub struct Python {
    pub executable: PathBuf,
    /// Prefixes, site-packages, the user's site-packages and the rest of `sys.path`.
    pub paths: Vec<PathBuf>,
    /// The user's base (`site.USER_BASE`), kept although `HOME` changes.
    pub user_base: Option<PathBuf>,
}

const PROBE: &str = "import sys, site, json; print(json.dumps([sys.executable, \
    [sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix] + sys.path + \
    site.getsitepackages() + [site.getusersitepackages()], site.getuserbase()]))";

/// Whether `name` (a file name) is a Python interpreter's.
fn is_python(name: &str) -> bool {
    let n = name.rsplit('/').next().unwrap_or(name);
    (n.starts_with("python") || n.starts_with("pypy"))
        && n.chars()
            .skip(4)
            .all(|c| c.is_ascii_alphanumeric() || c == '.')
}

/// `program` looked up on `PATH` when it names no folder.
pub fn which(program: &Path) -> Option<PathBuf> {
    if program.components().count() > 1 || program.is_absolute() {
        return Some(program.to_path_buf());
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(program))
        .find(|p| std::fs::metadata(p).is_ok_and(|m| m.is_file()))
}

/// The interpreter named by a script's `#!` line, if it is a Python:
/// `#!/usr/bin/env python3` gives `python3`, `#!/opt/py/bin/python3 -u` that path.
fn shebang_python(script: &Path) -> Option<PathBuf> {
    use std::io::Read;
    let mut f = std::fs::File::open(script).ok()?;
    let mut head = [0u8; 256];
    let n = f.read(&mut head).ok()?;
    let line = std::str::from_utf8(&head[..n]).ok()?.lines().next()?;
    let words: Vec<&str> = line.strip_prefix("#!")?.split_whitespace().collect();
    let interp = match words.as_slice() {
        [env, name, ..] if env.ends_with("/env") => *name,
        [path, ..] => *path,
        [] => return None,
    };
    is_python(interp).then(|| PathBuf::from(interp))
}

/// The program, arguments and Python installation a sandboxed process of `plan` runs.
pub fn resolve(plan: &AgentPlan) -> Result<(PathBuf, Vec<String>, Option<Python>), AgentError> {
    let name = plan.program.to_string_lossy();
    let (interp, args) = if is_python(&name) {
        (Some(plan.program.clone()), plan.args.clone())
    } else if let Some(i) = shebang_python(&plan.program) {
        let mut args = vec![plan.program.to_string_lossy().into_owned()];
        args.extend(plan.args.iter().cloned());
        (Some(i), args)
    } else {
        (None, plan.args.clone())
    };
    let Some(interp) = interp else {
        let program = which(&plan.program).ok_or_else(|| {
            AgentError::new(format!(
                "cannot start the agent `{}`: no such program on PATH",
                plan.program.display()
            ))
        })?;
        return Ok((program, args, None));
    };
    let py = probe(&interp)?;
    Ok((py.executable.clone(), args, Some(py)))
}

/// Ask `interp` (once per interpreter) where it lives.
fn probe(interp: &Path) -> Result<Python, AgentError> {
    static SEEN: Mutex<BTreeMap<PathBuf, Result<Python, String>>> = Mutex::new(BTreeMap::new());
    if let Some(r) = SEEN.lock().ok().and_then(|m| m.get(interp).cloned()) {
        return r.map_err(AgentError::new);
    }
    let r = ask(interp);
    if let Ok(mut m) = SEEN.lock() {
        m.insert(interp.to_path_buf(), r.clone());
    }
    r.map_err(AgentError::new)
}

fn ask(interp: &Path) -> Result<Python, String> {
    let shown = interp.display();
    let out = crate::exec::agent::reap::output(
        std::process::Command::new(interp)
            .args(["-I", "-c", PROBE])
            .current_dir(std::env::temp_dir()),
    )
    .map_err(|e| format!("cannot start the agent's interpreter `{shown}`: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "the agent's interpreter `{shown}` did not say where it is installed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("the agent's interpreter `{shown}` answered oddly: {e}"))?;
    let s = |v: &serde_json::Value| v.as_str().filter(|s| !s.is_empty()).map(PathBuf::from);
    let executable =
        s(&v[0]).ok_or_else(|| format!("the agent's interpreter `{shown}` names no executable"))?;
    let mut paths: Vec<PathBuf> = v[1]
        .as_array()
        .map(|a| a.iter().filter_map(s).filter(|p| p.is_absolute()).collect())
        .unwrap_or_default();
    if let Some(d) = executable.parent() {
        paths.push(d.to_path_buf());
    }
    paths.sort();
    paths.dedup();
    Ok(Python {
        executable,
        paths,
        user_base: s(&v[2]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_names() {
        for n in [
            "python",
            "python3",
            "python3.11",
            "/usr/bin/python3",
            "pypy3",
        ] {
            assert!(is_python(n), "{n}");
        }
        for n in ["pythonista-run", "bash", "./agent", "py", "python3-config"] {
            assert!(!is_python(n), "{n}");
        }
    }

    #[test]
    fn shebang_lines() {
        let d = tempfile::tempdir().unwrap();
        let cases = [
            ("#!/usr/bin/env python3\n", Some("python3")),
            (
                "#!/opt/py/bin/python3.12 -u\n",
                Some("/opt/py/bin/python3.12"),
            ),
            ("#!/bin/sh\nexec python3 x.py\n", None),
            ("print('no shebang')\n", None),
        ];
        for (i, (text, want)) in cases.iter().enumerate() {
            let p = d.path().join(format!("a{i}"));
            std::fs::write(&p, text).unwrap();
            assert_eq!(shebang_python(&p), want.map(PathBuf::from), "{text}");
        }
    }
}
