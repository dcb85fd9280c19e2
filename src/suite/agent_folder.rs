//! `--agents DIR`: a folder of agents (a class's hand-ins), one configuration each, in
//! every experiment of the suite whose algorithm is an external agent.
//!
//! The folder's entries are taken in file-name order: `*.py` files run as
//! `[python3, FILE]`, other executable regular files as `[FILE]`; hidden files, files
//! whose name starts with `_` (shared helpers), the protocol helper `rlsuite_agent.py`,
//! subfolders and other files are left out, and a symbolic link is refused (it is never
//! followed). The agents become `--set experiments[i].grid.algorithm.command=[...]`
//! overrides, with paths relative to the suite's folder as a suite names them, so the
//! results record them like any override and the reproducibility command repeats them.
//!
//! The relative path is computed between the real (symbolic links resolved) folders of the
//! suite and of the agents, so that the kernel, which resolves `..` after following links,
//! opens exactly the file listed, however the suite was reached. A name that looks like an
//! option (`-rf.py`) is written `./-rf.py`, so no program reads it as one.

use crate::error::{Error, Result};
use crate::suite::{LoadOptions, load_plan};
use std::path::{Path, PathBuf};

/// The most agents a folder may hold.
pub const MAX_AGENTS: usize = 10_000;

/// The overrides that make every external-agent experiment of `suite_file` sweep the
/// agents of `dir`.
pub fn overrides(suite_file: &str, dir: &Path, opts: &LoadOptions) -> Result<Vec<String>> {
    let plan = load_plan(suite_file, opts)?;
    let external: Vec<usize> = plan
        .experiments
        .iter()
        .enumerate()
        .filter(|(_, e)| e.configs.iter().any(|c| c.algorithm.external().is_some()))
        .map(|(i, _)| i)
        .collect();
    if external.is_empty() {
        return Err(Error::Usage(format!(
            "--agents {}: the suite {suite_file} has no experiment of external agents \
             (`algorithm: {{kind: external, ...}}`) to give them to",
            dir.display()
        )));
    }
    let agents = list(dir)?;
    let base = Path::new(suite_file).parent().unwrap_or(Path::new(""));
    let base = real(base)?;
    let commands: Vec<Vec<String>> = agents
        .iter()
        .map(|(file, python)| {
            let rel = relative(&base, file);
            let rel = rel.to_string_lossy().into_owned();
            // `./` keeps a name from being read as an option (`-rf.py`) and a bare
            // program name from being looked up on `PATH`.
            let rel = if rel.starts_with('-') {
                format!("./{rel}")
            } else {
                rel
            };
            if *python {
                vec!["python3".to_string(), rel]
            } else if rel.contains('/') {
                vec![rel]
            } else {
                vec![format!("./{rel}")]
            }
        })
        .collect();
    let value = serde_json::to_string(&commands)
        .map_err(|e| Error::Internal(format!("cannot write the agents' commands: {e}")))?;
    Ok(external
        .into_iter()
        .map(|i| format!("experiments[{i}].grid.algorithm.command={value}"))
        .collect())
}

/// The agents of `dir`: real paths (links of the folders above resolved) in file-name
/// order, and whether each is Python.
fn list(dir: &Path) -> Result<Vec<(PathBuf, bool)>> {
    let shown = dir.display();
    let meta = std::fs::symlink_metadata(dir)
        .map_err(|e| Error::Usage(format!("--agents {shown}: cannot read the folder: {e}")))?;
    if !meta.is_dir() {
        return Err(Error::Usage(format!(
            "--agents {shown}: expected a folder of agents, found {}",
            if meta.file_type().is_symlink() {
                "a symbolic link (not followed)"
            } else {
                "a file"
            }
        )));
    }
    let dir = real(dir)?;
    let entries = std::fs::read_dir(&dir)
        .map_err(|e| Error::Usage(format!("--agents {shown}: cannot list the folder: {e}")))?;
    let mut agents = Vec::new();
    for entry in entries {
        let entry = entry
            .map_err(|e| Error::Usage(format!("--agents {shown}: cannot list the folder: {e}")))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else {
            return Err(Error::Usage(format!(
                "--agents {shown}: the file name {:?} is not UTF-8 text",
                entry.file_name()
            )));
        };
        if name.starts_with('.') || name.starts_with('_') || name == "rlsuite_agent.py" {
            continue;
        }
        let ft = entry
            .file_type()
            .map_err(|e| Error::Usage(format!("--agents {shown}: cannot read `{name}`: {e}")))?;
        if ft.is_symlink() {
            return Err(Error::Usage(format!(
                "--agents {shown}: `{name}` is a symbolic link; agents must be regular files \
                 (links are not followed)"
            )));
        }
        if !ft.is_file() {
            continue;
        }
        let python = name.ends_with(".py");
        let executable = {
            use std::os::unix::fs::PermissionsExt;
            entry
                .metadata()
                .is_ok_and(|m| m.permissions().mode() & 0o111 != 0)
        };
        if python || executable {
            if agents.len() == MAX_AGENTS {
                return Err(Error::Usage(format!(
                    "--agents {shown}: more than {MAX_AGENTS} agents"
                )));
            }
            agents.push((dir.join(name), python));
        }
    }
    if agents.is_empty() {
        return Err(Error::Usage(format!(
            "--agents {shown}: no agents found; expected `*.py` files or executable files"
        )));
    }
    agents.sort();
    Ok(agents)
}

/// The real path of the folder `p`: absolute, links followed, `.` and `..` resolved the
/// way the kernel resolves them.
fn real(p: &Path) -> Result<PathBuf> {
    let p = if p.as_os_str().is_empty() {
        Path::new(".")
    } else {
        p
    };
    std::fs::canonicalize(p)
        .map_err(|e| Error::Usage(format!("cannot resolve {}: {e}", p.display())))
}

/// `to` relative to the folder `from` (both real paths: no link, `.` or `..` in them).
fn relative(from: &Path, to: &Path) -> PathBuf {
    let (f, t): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_made_relative_to_the_suite_folder() {
        let r = |a: &str, b: &str| relative(Path::new(a), Path::new(b));
        assert_eq!(
            r("/w/suites", "/w/class/alice.py"),
            Path::new("../class/alice.py")
        );
        assert_eq!(r("/w/suites", "/w/suites/a.py"), Path::new("a.py"));
        assert_eq!(r("/w", "/w/x/y/a.py"), Path::new("x/y/a.py"));
    }
}
