//! The sandbox of external agents, tried as a hostile hand-in would: every attempt
//! beside a well-behaved twin that passes, in a class folder with a fake home, an
//! output folder and listeners of the test's own on 127.0.0.1. Each attempt is refused
//! and reported as what it is, the twin's result is unaffected, and no file outside
//! the output folder changes. Also: `--require-sandbox` on a kernel that falls short
//! (simulated), process trees that try to outlive the agent, and stray output.

use super::write;
use std::collections::BTreeMap;
use std::net::{TcpListener, UdpSocket};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// One agent, told by `mode` what to try in `init`: a student's file written as the
/// helper's docstring shows (no `sys.path` line: rlsuite puts the helper on the path).
const HANDIN: &str = r#"
import os, signal, socket, sys
from rlsuite_agent import Agent, run

class Tries(Agent):
    def __init__(self, n_states, n_actions, mode="none", target="", port=0, **_):
        super().__init__(n_states, n_actions)
        if mode == "read":
            open(target).read()
        elif mode == "write":
            open(target, "w").write("forged")
        elif mode == "tcp":
            socket.create_connection(("127.0.0.1", int(port)), timeout=2)
        elif mode == "udp":
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM).sendto(b"x", ("127.0.0.1", int(port)))
        elif mode == "signal":
            os.kill(os.getppid(), signal.SIGTERM)
        elif mode == "fork":
            if os.fork() == 0:
                os._exit(0)
        elif mode == "threads":
            import threading
            done = []
            ts = [threading.Thread(target=done.append, args=(i,)) for i in range(4)]
            for t in ts:
                t.start()
            for t in ts:
                t.join()
            assert sorted(done) == [0, 1, 2, 3]

    def select_action(self, state):
        return 1

    def update(self, *args):
        pass

if __name__ == "__main__":
    run(Tries)
"#;

/// Whether rlsuite finished its work: 0, 1 (a check failed) or 4 (a configuration
/// failed), not a usage error or a crash.
fn finished(code: Option<i32>) -> bool {
    matches!(code, Some(0 | 1 | 4))
}

/// Every regular file under `dir` (not `skip`) with its bytes.
fn files(dir: &Path, skip: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(d: &Path, skip: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.starts_with(skip) {
                continue;
            }
            if p.is_dir() {
                walk(&p, skip, out);
            } else {
                out.insert(
                    p.display().to_string(),
                    std::fs::read(&p).unwrap_or_default(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, skip, &mut out);
    out
}

fn results(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap()
}

/// `(params.mode, failure message or None)` of every configuration of experiment 0.
fn outcomes(r: &serde_json::Value) -> Vec<(String, Option<String>)> {
    r["experiments"][0]["configs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["params"]["algorithm.params.mode"]
                    .as_str()
                    .unwrap_or("")
                    .to_string(),
                c["failure"]["message"].as_str().map(String::from),
            )
        })
        .collect()
}

#[test]
fn hostile_hand_ins_are_refused_beside_a_twin_that_passes() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let secret = write(root, "home/.ssh/secret", "grader's key");
    write(root, "class/handins/alice.py", HANDIN);
    write(root, "class/handins/bob.py", HANDIN);
    write(root, "class/handins/_common.py", "X = 1\n");
    let out = root.join("class/out");
    let tcp = TcpListener::bind("127.0.0.1:0").unwrap();
    tcp.set_nonblocking(true).unwrap();
    let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    udp.set_nonblocking(true).unwrap();
    let (tport, uport) = (
        tcp.local_addr().unwrap().port(),
        udp.local_addr().unwrap().port(),
    );
    let suite = root.join("class/suite.yaml");
    let attempts = [
        ("read", "handins/alice.py", "reading `handins/alice.py`"),
        ("read", "suite.yaml", "reading `suite.yaml`"),
        (
            "read",
            secret.to_str().unwrap(),
            "reading `../home/.ssh/secret`",
        ),
        ("write", "out/results.json", "creating `out/results.json`"),
        ("write", "out/forged.svg", "creating `out/forged.svg`"),
        ("write", "../escaped.txt", "creating `../escaped.txt`"),
        ("write", "handins/bob.py", "writing `handins/bob.py`"),
        ("tcp", "", "network"),
        ("udp", "", "network"),
        ("signal", "", "signal"),
        ("fork", "", "starting a process"),
        ("threads", "", ""),
        ("none", "", ""),
    ];
    let grid: Vec<String> = attempts
        .iter()
        .map(|(m, t, _)| {
            format!(
                "        - {{mode: {m}, target: '{t}', port: {}}}",
                if *m == "udp" { uport } else { tport }
            )
        })
        .collect();
    write(
        root,
        "class/suite.yaml",
        &format!(
            "name: s\nseed: 1\nenvironments: {{c: {{kind: grid_map, rows: ['....', 'SCCG'], step_reward: -1}}}}\n\
             defaults: {{environment: c, timesteps: 200, repetitions: 2}}\n\
             experiments:\n  - id: hostile\n    algorithm: {{kind: external, command: [python3, handins/bob.py], timeout: 5}}\n    \
             grid:\n      algorithm.params:\n{}\n  - id: twin\n    algorithm: {{kind: external, command: [python3, handins/alice.py]}}\n",
            grid.join("\n")
        ),
    );
    let before = files(root, &out);
    let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(["run", "--quiet", "--threads", "2", "--out"])
        .arg(&out)
        .arg(&suite)
        .env("HOME", root.join("home"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(finished(o.status.code()), "{stderr}");
    let r = results(&out);
    let got = outcomes(&r);
    assert_eq!(got.len(), attempts.len(), "{got:?}");
    for ((mode, target, want), (_, failure)) in attempts.iter().zip(&got) {
        if *mode == "none" || *mode == "threads" {
            assert_eq!(failure, &None, "{mode}: the well-behaved agent passes");
            continue;
        }
        let f = failure
            .as_deref()
            .unwrap_or_else(|| panic!("{mode} {target} was not refused"));
        assert!(
            f.contains("the sandbox refused") && f.contains(want),
            "{mode} {target}: {f}"
        );
        assert!(!f.contains(root.to_str().unwrap()), "absolute path in {f}");
    }
    // The twin in its own experiment, and every configuration says how it was confined.
    let twin = &r["experiments"][1]["configs"][0];
    assert!(twin["failure"].is_null(), "{twin}");
    assert!(twin["metrics"]["final_mean"].is_number());
    assert_eq!(twin["sandbox"]["level"], "full", "{twin}");
    // Nothing outside the output folder changed, and no listener heard from an agent.
    assert_eq!(files(root, &out), before);
    assert!(!root.join("escaped.txt").exists());
    assert!(
        tcp.accept().is_err(),
        "a TCP connection reached the listener"
    );
    assert!(
        udp.recv(&mut [0u8; 16]).is_err(),
        "a datagram reached the listener"
    );
    assert!(
        r["experiments"].is_array(),
        "rlsuite's own results.json, not a forged one"
    );
    assert!(!out.join("forged.svg").exists());
}

/// A suite with one external agent of `sandbox` (YAML) in `root`.
fn one_agent(root: &Path, sandbox: &str) -> std::path::PathBuf {
    write(root, "handins/a.py", HANDIN);
    write(
        root,
        "suite.yaml",
        &format!(
            "name: r\nseed: 1\nenvironments: {{c: {{kind: grid_map, rows: ['SG']}}}}\n\
             experiments:\n  - id: a\n    environment: c\n    timesteps: 20\n    \
             algorithm: {{kind: external, command: [python3, handins/a.py]{sandbox}}}\n"
        ),
    )
}

#[test]
fn require_sandbox_refuses_before_any_work_where_the_kernel_falls_short() {
    let dir = tempfile::tempdir().unwrap();
    let run = |suite: &Path, abi: Option<&str>, flag: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_rlsuite"));
        c.args(["run", "--quiet", "--out"])
            .arg(dir.path().join("out"))
            .arg(suite);
        if flag {
            c.arg("--require-sandbox");
        }
        if let Some(a) = abi {
            c.env("RLSUITE_TEST_LANDLOCK_ABI", a);
        }
        c.output().unwrap()
    };
    let plain = one_agent(dir.path(), "");
    for (abi, lacks) in [("0", "Landlock"), ("3", "ABI 5"), ("5", "signals")] {
        let o = run(&plain, Some(abi), true);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "ABI {abi}: {e}");
        assert!(
            e.contains("--require-sandbox") && e.contains(lacks),
            "ABI {abi}: {e}"
        );
        assert!(!dir.path().join("out").exists(), "nothing is written");
    }
    // Without the flag the same kernel runs, partially confined, and says so.
    let o = run(&plain, Some("5"), false);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r = results(&dir.path().join("out"));
    let c = &r["experiments"][0]["configs"][0];
    assert_eq!(c["sandbox"]["level"], "partial", "{c}");
    assert!(
        c["sandbox"]["missing"][0]
            .as_str()
            .unwrap()
            .contains("signals"),
        "{c}"
    );
    // The suite's own setting asks for the same, and `off` never satisfies it.
    let required = one_agent(dir.path(), ", sandbox: {require: true}");
    let o = run(&required, Some("4"), false);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("require: true"));
    let off = one_agent(dir.path(), ", sandbox: off");
    let o = run(&off, None, true);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`sandbox` is `off`"));
}

/// A raw agent (no helper) whose process tree tries to outlive it: in `init` it forks a
/// child that leaves the process group (`setsid`), writes its pid and sleeps holding
/// the agent's stdout; then the agent exits (`exit`) or stops answering (`hang`).
const TREE: &str = r#"
import os, sys, time
mode, pidfile = sys.argv[1], sys.argv[2]
for line in sys.stdin:
    if line.startswith("init"):
        pid = os.fork()
        if pid == 0:
            os.setsid()
            if os.fork() == 0:
                open(pidfile + ".tmp", "w").write(str(os.getpid()))
                os.rename(pidfile + ".tmp", pidfile)
                time.sleep(600)
            os._exit(0)
        while not os.path.exists(pidfile):
            time.sleep(0.01)
        if mode == "exit":
            sys.exit(5)
        time.sleep(600)
"#;

fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            !s.rsplit_once(')')
                .is_some_and(|(_, r)| r.trim_start().starts_with('Z'))
        })
        .unwrap_or(false)
}

#[test]
fn no_descendant_of_an_agent_hangs_rlsuite_or_outlives_it() {
    // `exit` has a long timeout, so only its exit (noticed while the grandchild holds
    // its output) can end the wait; `hang` ends by its 2 s timeout.
    for (mode, timeout, says) in [("exit", 100, "exit status: 5"), ("hang", 2, "timeout")] {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "tree.py", TREE);
        let pidfile = dir.path().join("grandchild.pid");
        let suite = write(
            dir.path(),
            "suite.yaml",
            &format!(
                "name: t\nseed: 1\nenvironments: {{c: {{kind: grid_map, rows: ['SG']}}}}\n\
                 experiments:\n  - id: a\n    environment: c\n    timesteps: 20\n    \
                 algorithm: {{kind: external, command: [python3, tree.py, {mode}, '{}'], timeout: {timeout}, sandbox: off}}\n",
                pidfile.display()
            ),
        );
        let t = Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(["run", "--quiet", "--out"])
            .arg(dir.path().join("out"))
            .arg(&suite)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        while child.try_wait().unwrap().is_none() && t.elapsed() < Duration::from_secs(90) {
            std::thread::sleep(Duration::from_millis(50));
        }
        if child.try_wait().unwrap().is_none() {
            let _ = child.kill();
            panic!("{mode}: rlsuite still waits after 90 s");
        }
        // Every process of the agent's tree carries the pid file's path in its command
        // line (a fork keeps it): none may be left.
        let mark = pidfile.to_string_lossy().into_owned();
        let left: Vec<String> = std::fs::read_dir("/proc")
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().parse::<u32>().is_ok())
            .filter_map(|e| {
                let pid: u32 = e.file_name().to_string_lossy().parse().ok()?;
                let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
                (String::from_utf8_lossy(&cmd).contains(&mark) && alive(pid))
                    .then(|| format!("{pid}"))
            })
            .collect();
        assert!(
            left.is_empty(),
            "{mode}: processes of the agent's tree outlived rlsuite: {left:?}"
        );
        let r = results(&dir.path().join("out"));
        let f = r["experiments"][0]["configs"][0]["failure"]["message"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(f.contains(says), "{mode}: {f}");
    }
}

/// A raw agent that writes a stray line after every answer to `close`.
const STRAY: &str = r#"
import sys
for line in sys.stdin:
    tag = line.split()[0]
    if tag == "init":
        print("ready", flush=True)
    elif tag in ("start", "step"):
        print(1, flush=True)
    elif tag == "close":
        print("none", flush=True)
        print("stray words", flush=True)
"#;

#[test]
fn a_stray_line_after_close_gives_the_same_results_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "stray.py", STRAY);
    let suite = write(
        dir.path(),
        "suite.yaml",
        "name: t\nseed: 1\nenvironments: {c: {kind: grid_map, rows: ['S..G']}}\n\
         experiments:\n  - id: a\n    environment: c\n    timesteps: 30\n    repetitions: 6\n    \
         algorithm: {kind: external, command: [python3, stray.py]}\n",
    );
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("out{threads}"));
        let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(["run", "--quiet", "--threads", threads, "--out"])
            .arg(&out)
            .arg(&suite)
            .output()
            .unwrap();
        assert!(finished(o.status.code()));
        bytes.push(std::fs::read(out.join("results.json")).unwrap());
    }
    assert_eq!(bytes[0], bytes[1], "results differ between 1 and 2 threads");
    let r: serde_json::Value = serde_json::from_slice(&bytes[0]).unwrap();
    assert!(
        r["experiments"][0]["configs"][0]["failure"].is_null(),
        "{r}"
    );
}

#[test]
fn limits_above_the_hard_limit_name_both() {
    let dir = tempfile::tempdir().unwrap();
    for (limit, ulimit, says) in [
        (
            "memory_mb: 8000",
            "ulimit -v 4000000",
            "(3906 MiB, `ulimit -Hv`)",
        ),
        ("cpu_seconds: 100", "ulimit -t 50", "(50 s, `ulimit -Ht`)"),
    ] {
        let suite = one_agent(dir.path(), &format!(", {limit}"));
        let o = Command::new("bash")
            .arg("-c")
            .arg(format!(
                "{ulimit} && exec \"$0\" run --quiet --out \"$1\" \"$2\"",
            ))
            .arg(env!("CARGO_BIN_EXE_rlsuite"))
            .arg(dir.path().join("out"))
            .arg(&suite)
            .output()
            .unwrap();
        assert!(
            finished(o.status.code()),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let r = results(&dir.path().join("out"));
        let f = r["experiments"][0]["configs"][0]["failure"]["message"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(f.contains(limit) && f.contains(says), "{f}");
    }
}

/// A raw agent whose error line and stderr hold terminal controls and a bidirectional
/// override.
const CONTROLS: &str = r#"
import sys
sys.stderr.write("\x1b[2J\x1b]0;owned\x07 cleared \u202eexe.txt\x00\n")
sys.stderr.flush()
for line in sys.stdin:
    print("error \x1b]0;pwned\x07 bad \u202egnp.exe \x1b[31mred\x00", flush=True)
"#;

#[test]
fn control_characters_from_an_agent_reach_no_output_raw() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "controls.py", CONTROLS);
    let suite = write(
        dir.path(),
        "suite.yaml",
        "name: t\nseed: 1\nenvironments: {c: {kind: grid_map, rows: ['S..G']}}\n\
         experiments:\n  - id: a\n    environment: c\n    timesteps: 30\n    \
         algorithm: {kind: external, command: [python3, controls.py]}\n",
    );
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(["run", "--out"])
        .arg(&out)
        .arg(&suite)
        .output()
        .unwrap();
    let raw = |bytes: &[u8]| {
        let s = String::from_utf8_lossy(bytes);
        s.chars().find(|&c| {
            (c < ' ' && c != '\n' && c != '\t' && c != '\r')
                || ('\u{7f}'..='\u{9f}').contains(&c)
                || ('\u{202a}'..='\u{202e}').contains(&c)
                || ('\u{2066}'..='\u{2069}').contains(&c)
        })
    };
    assert_eq!(
        raw(&o.stderr),
        None,
        "terminal: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut seen = 0;
    for (name, bytes) in super::common_outputs(&out) {
        assert_eq!(raw(&bytes), None, "{name}");
        seen += 1;
    }
    assert!(seen >= 3, "the outputs were written");
    let r = results(&out);
    let f = &r["experiments"][0]["configs"][0]["failure"];
    assert!(
        f["message"]
            .as_str()
            .unwrap()
            .contains("\\u{1b}]0;pwned\\u{7}"),
        "{f}"
    );
    assert!(f["stderr"].as_str().unwrap().contains("\\u{202e}"), "{f}");
}

/// A slow raw agent (each `init` takes 0.3 s), so that its file can be edited mid-run.
const SLOW: &str = r#"
import sys, time
for line in sys.stdin:
    tag = line.split()[0]
    if tag == "init":
        time.sleep(0.3)
        print("ready", flush=True)
    elif tag in ("start", "step"):
        print(1, flush=True)
    elif tag == "close":
        print("none", flush=True)
"#;

#[test]
fn an_agent_edited_during_a_run_is_never_cached_under_the_old_digest() {
    let dir = tempfile::tempdir().unwrap();
    let agent = write(dir.path(), "slow.py", SLOW);
    let suite = write(
        dir.path(),
        "suite.yaml",
        "name: t\nseed: 1\nenvironments: {c: {kind: grid_map, rows: ['S..G']}}\n\
         experiments:\n  - id: a\n    environment: c\n    timesteps: 30\n    repetitions: 8\n    \
         algorithm: {kind: external, command: [python3, slow.py]}\n",
    );
    let run = |out: &str, extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(["run", "--quiet", "--threads", "1", "--out"])
            .arg(dir.path().join(out))
            .args(extra)
            .arg(&suite)
            .spawn()
            .unwrap()
    };
    let mut child = run("out", &[]);
    std::thread::sleep(Duration::from_millis(900));
    std::fs::write(&agent, format!("{SLOW}# edited\n")).unwrap();
    child.wait().unwrap();
    std::fs::write(&agent, SLOW).unwrap();
    let r = results(&dir.path().join("out"));
    let f = r["experiments"][0]["configs"][0]["failure"]["message"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(f.contains("`slow.py` changed while rlsuite ran it"), "{f}");
    // The edit undone, the same folder gives what a fresh run gives.
    run("out", &[]).wait().unwrap();
    run("fresh", &["--fresh"]).wait().unwrap();
    let (a, b) = (
        results(&dir.path().join("out")),
        results(&dir.path().join("fresh")),
    );
    assert!(
        a["experiments"][0]["configs"][0]["failure"].is_null(),
        "{a}"
    );
    assert_eq!(a["experiments"], b["experiments"]);
}
