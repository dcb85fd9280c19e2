//! A sandboxed agent's failure, told as what it is: the access the sandbox refused,
//! read from the error its interpreter printed (`PermissionError: [Errno 13]
//! Permission denied: '../bob.py'`, `[Errno 1] Operation not permitted` from a socket or
//! a fork), and its stderr made portable (paths relative to the suite's folder, the
//! scratch folder by name), so failure records are the same on every machine.

use std::path::{Path, PathBuf};

/// `stderr` with the scratch folder named `$HOME` and paths under the suite's folder,
/// or under its ancestors below the top level, made relative to it (`agents/a.py`,
/// `../handins/bob.py`).
pub fn portable(stderr: &str, cwd: &Path, scratch: &Path) -> String {
    let mut s = stderr.to_string();
    let scratch = scratch.to_string_lossy();
    if !scratch.is_empty() {
        s = s
            .replace(&format!("{scratch}/"), "$HOME/")
            .replace(&*scratch, "$HOME");
    }
    let mut up = String::new();
    for a in cwd.ancestors() {
        if a.components().count() < 3 {
            break;
        }
        s = s.replace(&format!("{}/", a.to_string_lossy()), &up);
        up.push_str("../");
    }
    s
}

/// `p` relative to `cwd` (with `..`), as [`portable`] writes it.
fn relative(p: &Path, cwd: &Path) -> String {
    portable(&p.to_string_lossy(), cwd, Path::new(""))
}

/// What the sandbox refused, judged from the agent's stderr and the policy's readable
/// paths; `None` when the stderr shows no refused access.
pub fn refused(stderr: &str, cwd: &Path, readable: &[PathBuf]) -> Option<String> {
    let denied =
        |l: &&str| l.contains("Permission denied") || l.contains("Operation not permitted");
    let lines: Vec<&str> = stderr.lines().collect();
    let at = lines.iter().rposition(denied)?;
    if let Some(path) = quoted_path(lines[at]) {
        let full = cwd.join(&path);
        // The source line the interpreter printed above the error, if it opens to write.
        let source = lines[..at]
            .iter()
            .rev()
            .find(|l| !l.trim().is_empty() && !l.trim().chars().all(|c| c == '^' || c == '~'))
            .copied()
            .unwrap_or("");
        let writes = [
            "\"w", "'w", "\"a", "'a", "\"x", "'x", "write", "mkdir", "touch",
        ]
        .iter()
        .any(|w| source.contains(w));
        let what = if std::fs::symlink_metadata(&full).is_err() {
            "creating"
        } else if writes || readable.iter().any(|r| full.starts_with(r)) {
            "writing"
        } else {
            "reading"
        };
        let shown = relative(&full, cwd);
        return Some(format!(
            "the sandbox refused {what} `{shown}` (an agent reads only its own files and writes only its scratch folder)"
        ));
    }
    let text = stderr.to_ascii_lowercase();
    let near = |w: &str| text.contains(w);
    let what = if near("socket") || near("connect") || near("urlopen") || near("http") {
        "a network connection (agents have no network)"
    } else if near("fork")
        || near("subprocess")
        || near("popen")
        || near("spawn")
        || near("os.system")
    {
        "starting a process (agents may start threads, not processes)"
    } else if near("kill") || near("signal") {
        "a signal to a process outside the agent"
    } else {
        "an operation (see the agent's stderr)"
    };
    Some(format!("the sandbox refused {what}"))
}

/// The path in `... : 'path'` at the end of an error line, as Python prints it.
fn quoted_path(line: &str) -> Option<String> {
    let end = line.trim_end();
    let q = end.chars().last().filter(|c| *c == '\'' || *c == '"')?;
    let body = &end[..end.len() - 1];
    let start = body.rfind(q)?;
    let p = &body[start + 1..];
    (!p.is_empty()).then(|| p.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refused_files_are_named_relative_to_the_suite() {
        let d = tempfile::tempdir().unwrap();
        let cwd = d.path();
        std::fs::create_dir(cwd.join("handins")).unwrap();
        std::fs::write(cwd.join("handins/bob.py"), "x").unwrap();
        std::fs::write(cwd.join("handins/alice.py"), "x").unwrap();
        let readable = vec![cwd.join("handins/alice.py")];
        let err = |p: &str| {
            format!(
                "Traceback (most recent call last):\n  ...\nPermissionError: [Errno 13] Permission denied: '{p}'\n"
            )
        };
        let bob = cwd.join("handins/bob.py").to_string_lossy().into_owned();
        for (p, want) in [
            ("handins/bob.py", "reading `handins/bob.py`"),
            (bob.as_str(), "reading `handins/bob.py`"),
            ("handins/alice.py", "writing `handins/alice.py`"),
            ("results.json", "creating `results.json`"),
        ] {
            let why = refused(&err(p), cwd, &readable).unwrap();
            assert!(why.contains(want), "{p}: {why}");
        }
    }

    #[test]
    fn refused_operations_are_named() {
        let cwd = Path::new("/nonexistent-suite-folder");
        let sock = "  File \"a.py\", line 3, in <module>\n    s.connect(('127.0.0.1', 9))\n    s = socket.socket()\nPermissionError: [Errno 1] Operation not permitted\n";
        assert!(refused(sock, cwd, &[]).unwrap().contains("network"));
        let fork = "    pid = os.fork()\nPermissionError: [Errno 1] Operation not permitted\n";
        assert!(
            refused(fork, cwd, &[])
                .unwrap()
                .contains("starting a process")
        );
        assert_eq!(refused("ValueError: bad\n", cwd, &[]), None);
    }

    #[test]
    fn stderr_is_made_portable() {
        let s = "  File \"/home/u/suite/agents/a.py\", line 2\n  File \"/tmp/rlsuite-agent-1-0-ab/rlsuite_agent.py\", line 9\n";
        let p = portable(
            s,
            Path::new("/home/u/suite"),
            Path::new("/tmp/rlsuite-agent-1-0-ab"),
        );
        assert_eq!(
            p,
            "  File \"agents/a.py\", line 2\n  File \"$HOME/rlsuite_agent.py\", line 9\n"
        );
        let up =
            "open('/home/u/course/handins/bob.py') in /home/u/course/suites/x.yaml; /usr/lib/p.py";
        assert_eq!(
            portable(up, Path::new("/home/u/course/suites"), Path::new("")),
            "open('../handins/bob.py') in x.yaml; /usr/lib/p.py"
        );
    }
}
