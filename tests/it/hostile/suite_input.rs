//! Hostile suite input, by class: agent files that are not regular files or are huge,
//! agent names that look like options, suites reached through symbolic links, bootstrap
//! resamples out of range, alias bombs, and dynamic programming beyond the size limits.
//! Every case runs the binary in a sandbox folder with a wall-clock timeout and (where
//! memory is the point) an address-space limit, and asserts the exit code and a located
//! message: the file, the line, the path in the suite, what was expected.

use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Seconds a command may take.
const TIMEOUT: u64 = 60;

struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Run rlsuite in `dir` with `args`, killed after [`TIMEOUT`] seconds (then `code` is
/// `None`), with at most `memory` bytes of address space.
fn rlsuite_in(dir: &Path, args: &[&str], memory: Option<u64>) -> Out {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rlsuite"));
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(bytes) = memory {
        // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                let l = libc::rlimit {
                    rlim_cur: bytes,
                    rlim_max: bytes,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &l) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    let mut child = cmd.spawn().expect("start rlsuite");
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut so, &mut s).ok();
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut se, &mut s).ok();
        s
    });
    let t = Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code();
        }
        if t.elapsed() > Duration::from_secs(TIMEOUT) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Out {
        code,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// The 1-based line of `text` holding `needle` (the first).
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("`{needle}` not in the suite"))
        + 1
}

fn mkfifo(p: &Path) {
    let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
    // SAFETY: creating a FIFO at a fresh path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

/// A suite of one external agent, `algorithm` written as given.
fn agent_suite(algorithm: &str) -> String {
    format!(
        "name: t\nseed: 1\nenvironments:\n  w: {{kind: windy_gridworld}}\n\
         experiments:\n  - id: a\n    environment: w\n    timesteps: 100\n    repetitions: 1\n    \
         algorithm: {algorithm}\n"
    )
}

/// An agent's program, a script among its arguments or an entry of `files:` that is not a
/// regular file (a FIFO, a folder, a device, a socket) is refused, by what it is, at its
/// place in the suite, without blocking `validate`, `plan` or `run`.
#[test]
fn agent_files_that_are_not_regular_files_are_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("agent.py"), "print('ready')\n").unwrap();
    mkfifo(&d.join("fifo_agent"));
    mkfifo(&d.join("fifo.py"));
    mkfifo(&d.join("fifo.dat"));
    std::fs::create_dir(d.join("folder.py")).unwrap();
    std::fs::create_dir(d.join("data")).unwrap();
    let _socket = std::os::unix::net::UnixListener::bind(d.join("agent.sock")).unwrap();
    let cases: [(&str, &str, &str); 8] = [
        ("[./fifo_agent]", "./fifo_agent", "a FIFO"),
        ("[python3, fifo.py]", "fifo.py", "a FIFO"),
        (
            "[python3, agent.py], files: [fifo.dat]",
            "fifo.dat",
            "a FIFO",
        ),
        ("[python3, agent.py], files: [data]", "data", "a folder"),
        ("[python3, folder.py]", "folder.py", "a folder"),
        (
            "[python3, agent.py], files: [/dev/zero]",
            "/dev/zero",
            "a character device",
        ),
        ("[/dev/zero]", "/dev/zero", "a character device"),
        (
            "[python3, agent.py], files: [agent.sock]",
            "agent.sock",
            "a socket",
        ),
    ];
    for (command, name, what) in cases {
        let suite = agent_suite(&format!("{{kind: external, command: {command}}}"));
        std::fs::write(d.join("s.yaml"), &suite).unwrap();
        let line = line_of(&suite, "kind: external");
        for cmd in [
            vec!["validate", "s.yaml"],
            vec!["plan", "s.yaml"],
            vec!["run", "s.yaml", "--out", "out", "--quiet"],
        ] {
            let t = Instant::now();
            let o = rlsuite_in(d, &cmd, None);
            let case = format!("{command} with {cmd:?}: {}", o.stderr);
            assert!(t.elapsed() < Duration::from_secs(20), "{case}");
            assert_eq!(o.code, Some(2), "{case}");
            assert!(o.stderr.contains(&format!("`{name}`")), "{case}");
            assert!(
                o.stderr.contains(&format!("not a regular file ({what})")),
                "{case}"
            );
            assert!(o.stderr.contains(&format!("s.yaml:{line}:")), "{case}");
            assert!(o.stderr.contains("experiments[0].algorithm."), "{case}");
        }
        assert!(!d.join("out").exists());
    }
}

/// Agent files are hashed in a stream: a file larger than the limit is refused from its
/// size (a sparse 3 GB file, in 512 MiB of address space), one just under it is hashed
/// in that space too, and an agent's files together have a limit of their own.
#[test]
fn agent_files_are_hashed_in_a_stream_within_their_limits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("agent.py"), "print('ready')\n").unwrap();
    let sparse = |name: &str, len: u64| {
        let f = std::fs::File::create(d.join(name)).unwrap();
        f.set_len(len).unwrap();
    };
    let limit = 256u64 << 20;
    sparse("huge.bin", 3 << 30);
    sparse("under_1.bin", limit - 1);
    sparse("under_2.bin", limit);
    for i in 3..=5 {
        sparse(&format!("under_{i}.bin"), limit - 7);
    }
    let memory = Some(512 << 20);
    let check = |files: &str, expect: Option<&str>| {
        let suite = agent_suite(&format!(
            "{{kind: external, command: [python3, agent.py], files: {files}}}"
        ));
        std::fs::write(d.join("s.yaml"), &suite).unwrap();
        let o = rlsuite_in(d, &["validate", "s.yaml"], memory);
        let case = format!("files {files}: {}{}", o.stdout, o.stderr);
        match expect {
            None => assert_eq!(o.code, Some(0), "{case}"),
            Some(m) => {
                assert_eq!(o.code, Some(2), "{case}");
                assert!(o.stderr.contains(m), "{case}");
                let line = line_of(&suite, "kind: external");
                assert!(o.stderr.contains(&format!("s.yaml:{line}:")), "{case}");
            }
        }
    };
    check(
        "[huge.bin]",
        Some(&format!(
            "`huge.bin` has {} bytes or more; an agent file may have at most {limit} bytes",
            3u64 << 30
        )),
    );
    check("[under_1.bin]", None);
    check("[under_2.bin, under_1.bin]", None);
    check(
        "[under_1.bin, under_2.bin, under_3.bin, under_4.bin, under_5.bin]",
        Some("an agent's files may have at most 1073741824 bytes in all"),
    );
}

/// Names that look like options: a `--agents` folder's `-rf.py`, `--help.py` and `-x`
/// run as the files they are (`./-rf.py`), and a suite that names such a file bare is
/// told to write `./`.
#[test]
fn agent_names_that_look_like_options_are_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("class")).unwrap();
    for name in ["-rf.py", "--help.py", "alice.py"] {
        std::fs::write(d.join("class").join(name), "print('ready')\n").unwrap();
    }
    let exe = d.join("class/-x");
    std::fs::write(&exe, "#!/bin/sh\n").unwrap();
    std::fs::set_permissions(
        &exe,
        <std::fs::Permissions as std::os::unix::fs::PermissionsExt>::from_mode(0o755),
    )
    .unwrap();
    std::fs::write(d.join("class/agent.py"), "print('ready')\n").unwrap();
    let suite = agent_suite("{kind: external, command: [python3, class/agent.py]}");
    std::fs::write(d.join("s.yaml"), &suite).unwrap();
    for agents in ["class", "./class"] {
        let o = rlsuite_in(d, &["plan", "s.yaml", "--agents", agents], None);
        assert_eq!(o.code, Some(0), "{}", o.stderr);
        for name in ["-rf.py", "--help.py", "alice.py", "-x"] {
            assert!(o.stdout.contains(name), "{name}: {}", o.stdout);
        }
        let o = rlsuite_in(d, &["validate", "s.yaml", "--agents", agents], None);
        assert_eq!(o.code, Some(0), "{}", o.stderr);
    }
    for (command, name) in [
        ("[python3, class/-rf.py]", None),
        ("[python3, ./class/-rf.py]", None),
        ("[python3, -rf.py]", Some("-rf.py")),
        ("[python3, --help.py]", Some("--help.py")),
        ("[python3, -u, class/alice.py]", None),
    ] {
        std::fs::copy(d.join("class/-rf.py"), d.join("-rf.py")).unwrap();
        std::fs::copy(d.join("class/--help.py"), d.join("--help.py")).unwrap();
        let suite = agent_suite(&format!("{{kind: external, command: {command}}}"));
        std::fs::write(d.join("s.yaml"), &suite).unwrap();
        let o = rlsuite_in(d, &["validate", "s.yaml"], None);
        match name {
            None => assert_eq!(o.code, Some(0), "{command}: {}", o.stderr),
            Some(n) => {
                assert_eq!(o.code, Some(2), "{command}: {}", o.stderr);
                assert!(
                    o.stderr.contains("starts with `-`")
                        && o.stderr.contains(&format!("write `./{n}`")),
                    "{command}: {}",
                    o.stderr
                );
                assert!(
                    o.stderr.contains("experiments[0].algorithm.command[1]"),
                    "{}",
                    o.stderr
                );
            }
        }
    }
}

/// A suite reached through a symbolic link (its folder, a folder above it, `..` after a
/// link) with `--agents`: the command names the agent so that the kernel, which resolves
/// `..` after following links, opens the file listed. A FIFO planted where a textual
/// `..` would land makes any other resolution fail.
#[test]
fn agents_of_a_suite_reached_through_symbolic_links_are_the_files_listed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let real = d.join("real/deep/suites");
    std::fs::create_dir_all(&real).unwrap();
    std::fs::create_dir_all(d.join("class")).unwrap();
    std::fs::write(d.join("class/alice.py"), "print('ready')\n").unwrap();
    std::fs::write(real.join("agent.py"), "print('ready')\n").unwrap();
    let suite = agent_suite("{kind: external, command: [python3, agent.py]}");
    std::fs::write(real.join("s.yaml"), &suite).unwrap();
    // Where `link/..` lands if `..` is taken as text: decoys that are not regular files.
    for decoy in ["real/deep/class", "real/class", "class2"] {
        std::fs::create_dir_all(d.join(decoy)).unwrap();
        mkfifo(&d.join(decoy).join("alice.py"));
    }
    std::os::unix::fs::symlink(&real, d.join("s")).unwrap();
    std::os::unix::fs::symlink(d.join("real/deep"), d.join("up")).unwrap();
    for suite_file in [
        "s/s.yaml",
        "up/suites/s.yaml",
        "s/../suites/s.yaml",
        "real/deep/suites/s.yaml",
    ] {
        for agents in ["class", "s/../../../class"] {
            assert!(d.join(agents).join("alice.py").is_file());
            let o = rlsuite_in(d, &["validate", suite_file, "--agents", agents], None);
            let case = format!("{suite_file} --agents {agents}: {}", o.stderr);
            assert_eq!(o.code, Some(0), "{case}");
            let o = rlsuite_in(d, &["plan", suite_file, "--agents", agents], None);
            assert_eq!(o.code, Some(0), "{case}");
            assert!(o.stdout.contains("alice.py"), "{case}: {}", o.stdout);
        }
    }
}

/// `report.statistics.resamples` and `band_resamples` are bounded (1 to 100 000), with
/// the line and the path, before anything is computed.
#[test]
fn bootstrap_resamples_out_of_range_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = "name: t\nseed: 1\nenvironments:\n  w: {kind: windy_gridworld}\n\
                experiments:\n  - id: a\n    environment: w\n    timesteps: 100\n    repetitions: 2\n    \
                algorithm: {kind: q_learning}\n    policy: {kind: epsilon_greedy, epsilon: 0.1}\n";
    for (stats, bad) in [
        ("resamples: 0", Some("resamples")),
        ("resamples: 4294967295", Some("resamples")),
        ("resamples: 100001", Some("resamples")),
        ("interval: bootstrap, resamples: 0", Some("resamples")),
        (
            "bands: bootstrap, band_resamples: 0",
            Some("band_resamples"),
        ),
        (
            "bands: bootstrap, band_resamples: 4294967295",
            Some("band_resamples"),
        ),
        ("resamples: 1", None),
        ("interval: bootstrap, resamples: 100000", None),
    ] {
        let suite = format!("{base}report:\n  statistics: {{{stats}}}\n");
        std::fs::write(d.join("s.yaml"), &suite).unwrap();
        let t = Instant::now();
        let o = rlsuite_in(d, &["run", "s.yaml", "--out", "out", "--quiet"], None);
        let case = format!("{stats}: {}", o.stderr);
        match bad {
            Some(key) => {
                assert_eq!(o.code, Some(2), "{case}");
                assert!(
                    o.stderr
                        .contains(&format!("s.yaml:{}:", line_of(&suite, "statistics"))),
                    "{case}"
                );
                assert!(
                    o.stderr.contains(&format!(
                        "report.statistics.{key}: expected between 1 and 100000"
                    )),
                    "{case}"
                );
                assert!(!d.join("out").exists(), "{case}");
            }
            None => {
                assert_eq!(o.code, Some(0), "{case}");
                std::fs::remove_dir_all(d.join("out")).unwrap();
            }
        }
        assert!(t.elapsed() < Duration::from_secs(30), "{case}");
    }
}

/// Alias bombs of every shape (nested lists, nested mappings, block style, one large
/// anchor repeated) are refused quickly, in bounded memory, at a line of the file and a
/// path; ordinary anchors still work.
#[test]
fn alias_bombs_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut bombs: Vec<(String, String)> = Vec::new();
    let head = "name: t\nseed: 1\n";
    let mut nested = format!("{head}a: &a [x, x, x, x, x, x, x, x, x]\n");
    let mut maps = format!("{head}a: &a {{k: x, l: x, m: x, n: x, o: x, p: x}}\n");
    let mut block = format!("{head}a: &a\n");
    for _ in 0..9 {
        block.push_str("  - x\n");
    }
    let mut prev = 'a';
    for c in 'b'..='k' {
        nested.push_str(&format!(
            "{c}: &{c} [{}]\n",
            vec![format!("*{prev}"); 9].join(", ")
        ));
        maps.push_str(&format!(
            "{c}: &{c} {{{}}}\n",
            (0..6)
                .map(|i| format!("k{i}: *{prev}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        block.push_str(&format!("{c}: &{c}\n"));
        for _ in 0..9 {
            block.push_str(&format!("  - *{prev}\n"));
        }
        prev = c;
    }
    bombs.push(("nested lists".into(), nested));
    bombs.push(("nested mappings".into(), maps));
    bombs.push(("block style".into(), block));
    let big = vec!["1"; 200_000].join(",");
    let mut wide = format!("{head}big: &b [{big}]\nuse:\n");
    for _ in 0..2000 {
        wide.push_str("  - *b\n");
    }
    bombs.push(("one large anchor repeated".into(), wide));
    for (name, text) in &bombs {
        std::fs::write(d.join("s.yaml"), text).unwrap();
        let t = Instant::now();
        let o = rlsuite_in(d, &["validate", "s.yaml"], Some(1 << 30));
        let case = format!("{name}: {}", o.stderr);
        assert_eq!(o.code, Some(2), "{case}");
        assert!(t.elapsed() < Duration::from_secs(20), "{case}");
        assert!(o.stderr.contains("alias"), "{case}");
        // `s.yaml:LINE:COLUMN: PATH: ...` with a line past the anchors' definition.
        let located = o
            .stderr
            .lines()
            .find(|l| l.starts_with("error: s.yaml:"))
            .unwrap_or_else(|| panic!("{case}"));
        let line: usize = located["error: s.yaml:".len()..]
            .split(':')
            .next()
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{case}"));
        assert!(line > 3, "{case}");
        assert!(
            located.contains("]: YAML aliases") || located.contains(": YAML aliases"),
            "{case}"
        );
    }
    // Anchors within reason are fine.
    let ok = "name: t\nseed: 1\nenvironments:\n  w: &w {kind: windy_gridworld}\n  v: *w\n\
              experiments:\n  - id: a\n    environment: w\n    timesteps: 100\n    repetitions: 2\n    \
              algorithm: {kind: q_learning}\n    policy: &p {kind: epsilon_greedy, epsilon: 0.1}\n  \
              - id: b\n    environment: v\n    timesteps: 100\n    algorithm: {kind: sarsa}\n    policy: *p\n";
    std::fs::write(d.join("s.yaml"), ok).unwrap();
    let o = rlsuite_in(d, &["validate", "s.yaml"], None);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
}

/// Q-value iteration's work (the model's transitions times `max_sweeps`) is bounded like
/// environment steps: `plan` shows it, a suite beyond the limit is refused at the
/// algorithm's line naming the limit, and `--allow-large` confirms it.
#[test]
fn dynamic_programming_work_is_bounded_by_the_size_limits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rows = |n: usize| {
        let mut r: Vec<String> = (0..n).map(|_| ".".repeat(n)).collect();
        r[n - 1] = format!("S{}G", ".".repeat(n - 2));
        format!(
            "[{}]",
            r.iter()
                .map(|x| format!("\"{x}\""))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let suite = |env: &str, algorithm: &str| {
        format!(
            "name: t\nseed: 1\nenvironments:\n  e: {env}\nexperiments:\n  - id: dp\n    environment: e\n    \
             algorithm: {algorithm}\n"
        )
    };
    let cases = [
        // (environment, algorithm, refused)
        (
            "{kind: windy_gridworld}",
            "{kind: q_value_iteration, max_sweeps: 4294967295}",
            true,
        ),
        (
            &*format!("{{kind: grid_map, rows: {}}}", rows(1000)),
            "{kind: q_value_iteration}",
            true,
        ),
        (
            &*format!("{{kind: grid_map, rows: {}}}", rows(1000)),
            "{kind: q_value_iteration, max_sweeps: 50}",
            false,
        ),
        (
            "{kind: random_mdp, n_states: 100000, n_actions: 4, branching: 10}",
            "{kind: q_value_iteration}",
            true,
        ),
        // Two states with 20 000 transitions each (10 000 copies of two outcomes), each
        // transition reading 10 000 next actions: 4e8 operations a sweep, even with the
        // default `max_sweeps`.
        (
            "{kind: tabular_mdp, start: a, states: [{name: a, actions: [{name: x, copies: 10000, outcomes: [{next: a, probability: 0.5}, {next: b, probability: 0.5}]}]}, {name: b, actions: [{name: y, copies: 10000, outcomes: [{next: a, probability: 0.5}, {next: b, probability: 0.5}]}]}]}",
            "{kind: q_value_iteration}",
            true,
        ),
        (
            "{kind: tabular_mdp, start: a, states: [{name: a, actions: [{name: x, copies: 10000, outcomes: [{next: a, probability: 0.5}, {next: b, probability: 0.5}]}]}, {name: b, actions: [{name: y, copies: 10000, outcomes: [{next: a, probability: 0.5}, {next: b, probability: 0.5}]}]}]}",
            "{kind: q_value_iteration, max_sweeps: 4294967295}",
            true,
        ),
        // One state of 10 000 actions whose outcomes read 10 001 values: 1e8 a sweep.
        (
            "{kind: tabular_mdp, start: a, states: [{name: a, actions: [{name: x, copies: 10000, outcomes: [{next: a, probability: 0.5}, {next: b, probability: 0.5}]}]}, {name: b, terminal: true}]}",
            "{kind: q_value_iteration, max_sweeps: 10}",
            false,
        ),
        (
            "{kind: tabular_mdp, start: a, states: [{name: a, actions: [{name: x, copies: 10000, outcomes: [{next: a, probability: 0.5}, {next: b, probability: 0.5}]}]}, {name: b, terminal: true}]}",
            "{kind: q_value_iteration, max_sweeps: 1000}",
            true,
        ),
        (
            "{kind: windy_gridworld}",
            "{kind: q_value_iteration}",
            false,
        ),
    ];
    for (env, algorithm, refused) in cases {
        let text = suite(env, algorithm);
        std::fs::write(d.join("s.yaml"), &text).unwrap();
        let t = Instant::now();
        let o = rlsuite_in(d, &["plan", "s.yaml"], Some(4 << 30));
        let case = format!("{algorithm} on {}: {}", &env[..env.len().min(60)], o.stderr);
        assert!(t.elapsed() < Duration::from_secs(30), "{case}");
        if refused {
            assert_eq!(o.code, Some(2), "{case}");
            let line = line_of(&text, "algorithm:");
            assert!(o.stderr.contains(&format!("s.yaml:{line}:")), "{case}");
            assert!(
                o.stderr.contains("experiments[0].algorithm.max_sweeps"),
                "{case}"
            );
            assert!(o.stderr.contains("operations (max_sweeps"), "{case}");
            assert!(
                o.stderr
                    .contains("the limit on dynamic programming work is 5000000000 operations"),
                "{case}"
            );
            assert!(o.stderr.contains("--allow-large"), "{case}");
            let o = rlsuite_in(d, &["plan", "s.yaml", "--allow-large"], Some(4 << 30));
            assert_eq!(o.code, Some(0), "{case}: {}", o.stderr);
            assert!(
                o.stdout.contains("dynamic programming: at most"),
                "{}",
                o.stdout
            );
        } else {
            assert_eq!(o.code, Some(0), "{case}");
            assert!(
                o.stdout.contains("dynamic programming: at most"),
                "{}",
                o.stdout
            );
            assert!(o.stdout.contains("operations"), "{}", o.stdout);
        }
    }
}

/// A suite whose strings hold control characters or bidirectional overrides (escaped in
/// YAML, or raw where YAML allows them) is refused at the string, and nothing raw reaches
/// the terminal.
#[test]
fn control_characters_in_suite_strings_are_refused_where_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("title: \"evil \\e]0;pwned\\a title\"", "title", "U+001B"),
        ("title: \"bell \\a\"", "title", "U+0007"),
        (
            "title: \"right-to-left \u{202e}txt.exe\"",
            "title",
            "U+202E",
        ),
        ("title: \"isolate \\u2066x\"", "title", "U+2066"),
        ("title: \"nul \\0\"", "title", "U+0000"),
        ("title: \"c1 \\x9b\"", "title", "U+009B"),
    ];
    for (i, (line, path, code)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("s{i}.yaml"));
        std::fs::write(
            &f,
            format!(
                "name: t\n{line}\nseed: 1\nenvironments:\n  c: {{kind: grid_map, rows: [\"SG\"]}}\nexperiments:\n  - id: a\n    environment: c\n"
            ),
        )
        .unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .arg("validate")
            .arg(&f)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {e}");
        assert!(
            e.contains(&format!("{path}:")) && e.contains(code) && e.contains(":2:"),
            "{line}: {e}"
        );
        assert!(
            !e.chars().any(|c| rlsuite::text::is_unsafe(c, true)),
            "{line}: raw control character on the terminal: {e:?}"
        );
    }
    // Newlines and tabs are text.
    let ok = dir.path().join("ok.yaml");
    std::fs::write(
        &ok,
        "name: t\ndescription: \"two\\nlines\\tand a tab\"\nseed: 1\nenvironments:\n  c: {kind: grid_map, rows: [\"SG\"]}\nexperiments:\n  - id: a\n    environment: c\n    algorithm: {kind: q_value_iteration}\n",
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .arg("validate")
        .arg(&ok)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn winds_at_the_ends_of_their_type_run_and_winds_beyond_it_are_refused_at_their_line() {
    // A windy gridworld's wind strengths are the suite's only signed integers: every value
    // the type holds is a wind (clipped at the grid's edge), steady or stochastic, in the
    // departure or arrival column; one beyond the type is refused where it is written.
    let dir = tempfile::tempdir().unwrap();
    let suite = |wind: &str, extra: &str| {
        format!(
            "name: w\nseed: 1\nenvironments:\n  w:\n    kind: windy_gridworld\n    width: 3\n    height: 2\n    start: [0, 0]\n    goals: [{{at: [2, 1], reward: 1}}]\n    wind: [0, {wind}, 0]\n{extra}defaults:\n  environment: w\n  timesteps: 200\n  repetitions: 2\nexperiments:\n  - id: q\n    algorithm: {{kind: q_learning}}\n    policy: {{kind: epsilon_greedy, epsilon: 0.1}}\n"
        )
    };
    let mut failures = Vec::new();
    for wind in ["2147483647", "-2147483648", "2147483646", "-2147483647"] {
        for extra in [
            "",
            "    stochastic_wind: true\n",
            "    stochastic_wind: true\n    wind_column: departure\n",
        ] {
            std::fs::write(dir.path().join("s.yaml"), suite(wind, extra)).unwrap();
            let o = rlsuite_in(
                dir.path(),
                &["run", "s.yaml", "--out", "out", "--quiet", "--force"],
                None,
            );
            if o.code != Some(0) {
                failures.push(format!("wind {wind} {extra:?}: {:?}: {}", o.code, o.stderr));
            }
        }
    }
    for wind in ["2147483648", "-2147483649", "1e30"] {
        let text = suite(wind, "");
        std::fs::write(dir.path().join("s.yaml"), &text).unwrap();
        let o = rlsuite_in(dir.path(), &["validate", "s.yaml"], None);
        let at = format!("s.yaml:{}:", line_of(&text, "wind:"));
        if o.code != Some(2) || !o.stderr.contains(&at) || o.stderr.contains("panicked") {
            failures.push(format!("wind {wind}: {:?}: {}", o.code, o.stderr));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
