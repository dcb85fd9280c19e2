//! The hostile-input corpus: suite files, templates, output folders, results files,
//! cache forgeries and flag combinations a stranger may hand in. Every case runs the
//! binary in a sandbox folder and asserts a clean exit (0, 1, or 2 with a located
//! message), no panic, no write outside the output folder, and bounded time and memory
//! (an address-space limit and a wall-clock timeout).
//!
//! A property test (`mutated_suites_never_panic`) mutates the committed suites at random
//! and asserts the same of the loader.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "hostile/cache.rs"]
mod cache;
#[path = "hostile/outdir.rs"]
mod outdir;
#[path = "hostile/sampled.rs"]
mod sampled;
#[path = "hostile/suite_input.rs"]
mod suite_input;

const BASE: &str = r#"name: t
seed: 1
environments:
  c:
    kind: grid_map
    rows: ["....", "SCCG"]
    step_reward: -1
defaults:
  environment: c
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  timesteps: 300
  repetitions: 2
report:
  points: 10
experiments:
  - id: dp
    algorithm: { kind: q_value_iteration, rollout_episodes: 5, rollout_max_length: 50 }
  - id: td
    algorithm: { kind: q_learning, learning_rate: 0.5 }
"#;

/// Seconds a case may take.
const TIMEOUT: u64 = 60;
/// Address space a case may use.
const MEMORY: u64 = 4 << 30;

#[derive(Clone, Default)]
struct Case {
    name: String,
    /// Files to create under `work/` (relative path, bytes).
    files: Vec<(String, Vec<u8>)>,
    /// Symlinks under `work/`: (link, target; `@victim` is replaced by the victim folder).
    links: Vec<(String, String)>,
    /// Arguments; `@out` is replaced by the output folder, `@work` by the work folder.
    args: Vec<String>,
    /// Run `run` once before the case (an existing output folder).
    prepare_run: bool,
}

fn case(name: &str, suite: &str, args: &[&str]) -> Case {
    Case {
        name: name.into(),
        files: vec![("s.yaml".into(), suite.as_bytes().to_vec())],
        args: args.iter().map(|s| s.to_string()).collect(),
        ..Case::default()
    }
}

fn validate(name: &str, suite: &str) -> Case {
    case(name, suite, &["validate", "s.yaml"])
}

fn run(name: &str, suite: &str) -> Case {
    case(name, suite, &["run", "s.yaml", "--out", "@out", "--quiet"])
}

fn replaced(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

/// Every file under `dir` with its bytes (symlinks as their targets), skipping `skip`.
fn tree(dir: &Path, skip: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p == skip {
            continue;
        }
        let t = e.file_type().unwrap();
        if t.is_symlink() {
            let target = std::fs::read_link(&p).unwrap();
            out.insert(p, target.to_string_lossy().as_bytes().to_vec());
        } else if t.is_dir() {
            out.insert(p.clone(), b"<dir>".to_vec());
            tree(&p, skip, out);
        } else if t.is_file() {
            out.insert(p.clone(), std::fs::read(&p).unwrap_or_default());
        } else {
            out.insert(p, b"<special>".to_vec());
        }
    }
}

fn run_case(c: &Case) -> Result<(), String> {
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("work");
    let victim = root.path().join("victim");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("secret.txt"), "secret").unwrap();
    std::fs::write(victim.join("a.svg"), "victim").unwrap();
    let out = work.join("out");
    let subst = |s: &str| {
        s.replace("@out", out.to_str().unwrap())
            .replace("@work", work.to_str().unwrap())
            .replace("@victim", victim.to_str().unwrap())
    };
    if c.prepare_run {
        let base = work.join("base.yaml");
        std::fs::write(&base, BASE).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args([
                "run",
                "base.yaml",
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ])
            .current_dir(&work)
            .output()
            .unwrap();
        assert!(o.status.code().is_some_and(|c| c <= 1));
    }
    for (rel, bytes) in &c.files {
        // A plant that cannot be made (its parent is a file) is skipped.
        let p = work.join(subst(rel));
        let _ = std::fs::create_dir_all(p.parent().unwrap());
        let _ = std::fs::write(&p, bytes);
    }
    #[cfg(unix)]
    for (link, target) in &c.links {
        let p = work.join(subst(link));
        let _ = std::fs::create_dir_all(p.parent().unwrap());
        let _ = std::fs::remove_file(&p);
        let _ = std::fs::remove_dir_all(&p);
        let _ = std::os::unix::fs::symlink(subst(target), &p);
    }
    let mut before = BTreeMap::new();
    tree(root.path(), &out, &mut before);

    let args: Vec<String> = c.args.iter().map(|a| subst(a)).collect();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rlsuite"));
    cmd.args(&args)
        .current_dir(&work)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: only setrlimit between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                let lim = libc::rlimit {
                    rlim_cur: MEMORY,
                    rlim_max: MEMORY,
                };
                libc::setrlimit(libc::RLIMIT_AS, &lim);
                Ok(())
            });
        }
    }
    let start = Instant::now();
    let mut child = cmd.spawn().unwrap();
    let (stdout, stderr) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let read = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let (so, se) = (read(Box::new(stdout)), read(Box::new(stderr)));
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(TIMEOUT) {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("timed out after {TIMEOUT} s: {args:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let _ = so.join();
    let stderr = String::from_utf8_lossy(&se.join().unwrap()).into_owned();
    let code = status.code();
    let ctx = || format!("{args:?} exited {code:?}; stderr:\n{stderr}");
    if std::env::var_os("CORPUS_LOG").is_some() {
        let first = stderr.lines().next().unwrap_or("");
        eprintln!("{}: exit {code:?}: {first}", c.name);
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        return Err(format!("panic: {}", ctx()));
    }
    match code {
        Some(0 | 1) => {}
        Some(2) => {
            // The message names the suite, a flag, a folder or one of the arguments.
            let located = [
                "s.yaml",
                "--set",
                "--",
                "out",
                "templates",
                "tpl",
                "results.json",
            ]
            .iter()
            .any(|l| stderr.contains(l))
                || args.iter().skip(1).any(|a| stderr.contains(a.as_str()));
            if !stderr.contains("error") || !located {
                return Err(format!("exit 2 without a located error: {}", ctx()));
            }
        }
        _ => return Err(format!("unclean exit: {}", ctx())),
    }
    let mut after = BTreeMap::new();
    tree(root.path(), &out, &mut after);
    if before != after {
        let changed: Vec<_> = after
            .keys()
            .chain(before.keys())
            .filter(|k| before.get(*k) != after.get(*k))
            .collect();
        return Err(format!(
            "wrote outside the output folder: {changed:?}: {}",
            ctx()
        ));
    }
    // No temporary files or staging folders stay in the output folder (but what the
    // case planted under such names is the user's, and stays).
    let mut outs = BTreeMap::new();
    tree(&out, Path::new(""), &mut outs);
    let planted: Vec<PathBuf> = (c.files.iter().map(|f| &f.0))
        .chain(c.links.iter().map(|l| &l.0))
        .map(|r| work.join(subst(r)))
        .collect();
    for p in outs.keys() {
        let n = p.file_name().unwrap().to_string_lossy();
        if (n.contains(".tmp-") || n.starts_with(".generation-") || n == "staging")
            && !planted.iter().any(|q| q.starts_with(p))
        {
            return Err(format!("left {}: {}", p.display(), ctx()));
        }
    }
    // Whatever `run` wrote, `report` reads back.
    if args.first().is_some_and(|a| a == "run")
        && matches!(code, Some(0 | 1))
        && out.join("results.json").is_file()
    {
        let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(["report", out.to_str().unwrap()])
            .current_dir(&work)
            .output()
            .unwrap();
        if o.status.code() != Some(0) {
            return Err(format!(
                "report cannot read what run wrote: {}: {}",
                String::from_utf8_lossy(&o.stderr),
                ctx()
            ));
        }
        let text = std::fs::read_to_string(out.join("results.json")).unwrap();
        if text.contains("NaN") || text.contains("Infinity") {
            return Err(format!("results.json holds a non-number: {}", ctx()));
        }
    }
    Ok(())
}

fn malformed_yaml() -> Vec<Case> {
    let mut v = Vec::new();
    let texts: Vec<(&str, String)> = vec![
        ("empty", String::new()),
        ("only comments", "# nothing\n".into()),
        ("only a document marker", "---\n".into()),
        ("two documents", format!("{BASE}---\n{BASE}")),
        ("a list at the top", "- a\n- b\n".into()),
        ("a scalar at the top", "42\n".into()),
        ("unclosed flow list", "name: [t\n".into()),
        ("unclosed flow mapping", "name: {a: 1\n".into()),
        ("unclosed quote", "name: \"t\nseed: 1\n".into()),
        ("tabs for indentation", BASE.replace("  kind", "\tkind")),
        (
            "bad indentation",
            BASE.replace("    kind: grid_map", " kind: grid_map"),
        ),
        ("duplicate key", format!("{BASE}seed: 2\n")),
        ("merge key", format!("{BASE}x: &a {{b: 1}}\ny:\n  <<: *a\n")),
        ("binary tag", format!("{BASE}x: !!binary aGVsbG8=\n")),
        (
            "custom tag",
            BASE.replace("kind: grid_map", "kind: !evil grid_map"),
        ),
        ("complex key", format!("{BASE}? [a, b]\n: 1\n")),
        ("null key", format!("{BASE}~: 1\n")),
        ("alias loop bomb", {
            let mut s = String::from("a: &a [x, x, x, x, x, x, x, x, x]\n");
            let mut prev = 'a';
            for c in 'b'..='k' {
                s.push_str(&format!(
                    "{c}: &{c} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
                ));
                prev = c;
            }
            s
        }),
        ("undefined alias", format!("{BASE}x: *nope\n")),
        (
            "deep flow nesting",
            format!("x: {}{}\n", "[".repeat(200_000), "]".repeat(200_000)),
        ),
        (
            "deep flow mappings",
            format!("x: {}1{}\n", "{a: ".repeat(10_000), "}".repeat(10_000)),
        ),
        ("deep block nesting", {
            let mut s = String::new();
            for i in 0..300 {
                s.push_str(&" ".repeat(i));
                s.push_str("k:\n");
            }
            s
        }),
        (
            "a very long line",
            format!("{BASE}description: {}\n", "x".repeat(4 << 20)),
        ),
        ("a million keys", {
            let mut s = String::from(BASE);
            s.push_str("extra:\n");
            for i in 0..200_000 {
                s.push_str(&format!("  k{i}: {i}\n"));
            }
            s
        }),
        ("a NUL byte", format!("{BASE}x: \"a\0b\"\n")),
        ("control characters", format!("{BASE}\u{1}\u{2}\n")),
        ("CRLF line ends", BASE.replace('\n', "\r\n")),
        ("a byte-order mark", format!("\u{feff}{BASE}")),
        ("two byte-order marks", format!("\u{feff}\u{feff}{BASE}")),
        ("truncated", BASE[..BASE.len() / 2].to_string()),
        (
            "keys that are numbers",
            BASE.replace("  c:\n", "  1:\n")
                .replace("environment: c", "environment: 1"),
        ),
        ("a boolean key", format!("{BASE}true: 1\n")),
        ("unknown top-level key", format!("{BASE}evil: 1\n")),
        (
            "a mapping where a list belongs",
            BASE.replace("experiments:\n", "experiments: {}\nx:\n"),
        ),
        (
            "a list where a mapping belongs",
            BASE.replace("environments:\n", "environments: []\nx:\n"),
        ),
    ];
    for (n, t) in texts {
        v.push(validate(&format!("yaml: {n}"), &t));
    }
    v.push(Case {
        name: "yaml: invalid UTF-8".into(),
        files: vec![("s.yaml".into(), b"name: \xff\xfe\n".to_vec())],
        args: vec!["validate".into(), "s.yaml".into()],
        ..Case::default()
    });
    v.push(Case {
        name: "yaml: over 16 MB".into(),
        files: vec![(
            "s.yaml".into(),
            format!("{BASE}description: \"{}\"\n", "x".repeat(17 << 20)).into_bytes(),
        )],
        args: vec!["validate".into(), "s.yaml".into()],
        ..Case::default()
    });
    v.push(Case {
        name: "yaml: pure garbage bytes".into(),
        files: vec![(
            "s.yaml".into(),
            (0..4096u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
                .collect(),
        )],
        args: vec!["validate".into(), "s.yaml".into()],
        ..Case::default()
    });
    v
}

fn extreme_numbers() -> Vec<Case> {
    let mut v = Vec::new();
    let subs: &[(&str, &[&str])] = &[
        (
            "seed: 1",
            &[
                "seed: -1",
                "seed: 1e308",
                "seed: 18446744073709551616",
                "seed: abc",
                "seed: .nan",
                "seed: 0x10",
                "seed: ~",
                "seed: 1.5",
            ],
        ),
        (
            "timesteps: 300",
            &[
                "timesteps: 0",
                "timesteps: -1",
                "timesteps: 1e30",
                "timesteps: 18446744073709551615",
                "timesteps: 3.5",
                "timesteps: \"300\"",
                "timesteps: [1]",
                "timesteps: 10000000000000",
            ],
        ),
        (
            "repetitions: 2",
            &[
                "repetitions: 0",
                "repetitions: -1",
                "repetitions: 4294967296",
                "repetitions: 1000000000",
                "repetitions: 1",
                "repetitions: 1e9",
            ],
        ),
        (
            "learning_rate: 0.5",
            &[
                "learning_rate: 1e308",
                "learning_rate: -1e308",
                "learning_rate: .inf",
                "learning_rate: .nan",
                "learning_rate: 1e-320",
                "learning_rate: 0",
                "learning_rate: 2",
                "learning_rate: -0.0",
            ],
        ),
        (
            "epsilon: 0.1",
            &[
                "epsilon: 1.5",
                "epsilon: -0.1",
                "epsilon: .nan",
                "epsilon: 1e308",
                "epsilon: 0",
                "epsilon: 1",
            ],
        ),
        (
            "points: 10",
            &[
                "points: 0",
                "points: 1",
                "points: 1000000000000",
                "points: 18446744073709551615",
                "points: -3",
                "points: 2",
            ],
        ),
        (
            "step_reward: -1",
            &[
                "step_reward: 1e308",
                "step_reward: -1e308",
                "step_reward: 1e300",
                "step_reward: 9223372036854775807",
                "step_reward: -9223372036854775808",
                "step_reward: 1e-308",
                "step_reward: .inf",
            ],
        ),
        (
            "rollout_episodes: 5",
            &[
                "rollout_episodes: 0",
                "rollout_episodes: 18446744073709551615",
                "rollout_episodes: 1000000000000",
                "rollout_episodes: 100000000",
            ],
        ),
        (
            "rollout_max_length: 50",
            &[
                "rollout_max_length: 0",
                "rollout_max_length: 18446744073709551615",
                "rollout_max_length: 1000000000000",
            ],
        ),
    ];
    for (from, tos) in subs {
        for to in *tos {
            let t = replaced(from, to);
            v.push(run(&format!("number: {to}"), &t));
        }
    }
    let more = [
        (
            "softmax tau 1e300",
            "policy: { kind: epsilon_greedy, epsilon: 0.1 }",
            "policy: { kind: softmax, tau: 1e300 }",
        ),
        (
            "softmax tau 1e-300",
            "policy: { kind: epsilon_greedy, epsilon: 0.1 }",
            "policy: { kind: softmax, tau: 1e-300 }",
        ),
        (
            "softmax tau 0",
            "policy: { kind: epsilon_greedy, epsilon: 0.1 }",
            "policy: { kind: softmax, tau: 0 }",
        ),
        (
            "gamma above 1",
            "learning_rate: 0.5 }",
            "learning_rate: 0.5, gamma: 1.5 }",
        ),
        (
            "gamma negative",
            "learning_rate: 0.5 }",
            "learning_rate: 0.5, gamma: -0.5 }",
        ),
        (
            "episodes without a length",
            "timesteps: 300",
            "timesteps: null\n  episodes: 10",
        ),
        (
            "huge episodes",
            "timesteps: 300",
            "timesteps: null\n  episodes: 18446744073709551615\n  max_episode_length: 18446744073709551615",
        ),
        (
            "final fraction 0",
            "points: 10",
            "points: 10\n  final_fraction: 0",
        ),
        (
            "final fraction 2",
            "points: 10",
            "points: 10\n  final_fraction: 2",
        ),
        (
            "smoothing window huge",
            "points: 10",
            "points: 10\n  smoothing: { method: moving_average, window: 18446744073709551615 }",
        ),
        (
            "smoothing order huge",
            "points: 10",
            "points: 10\n  smoothing: { method: savitzky_golay, window: 11, order: 4294967295 }",
        ),
        (
            "smoothing window even",
            "points: 10",
            "points: 10\n  smoothing: { method: savitzky_golay, window: 10, order: 1 }",
        ),
        (
            "max sweeps huge",
            "rollout_episodes: 5",
            "max_sweeps: 4294967295, threshold: 1e-300, rollout_episodes: 5",
        ),
        (
            "threshold 0",
            "rollout_episodes: 5",
            "threshold: 0, rollout_episodes: 5",
        ),
        (
            "n-step huge n",
            "algorithm: { kind: q_learning, learning_rate: 0.5 }",
            "algorithm: { kind: n_step_q_learning, n: 18446744073709551615 }",
        ),
        (
            "ucb huge c",
            "policy: { kind: epsilon_greedy, epsilon: 0.1 }",
            "policy: { kind: ucb, c: 1e300 }",
        ),
    ];
    for (n, from, to) in more {
        v.push(run(&format!("number: {n}"), &replaced(from, to)));
    }
    v
}

fn huge_sizes() -> Vec<Case> {
    let mut v = Vec::new();
    let big_row = ".".repeat(999);
    let rows: Vec<String> = (0..1000)
        .map(|i| {
            if i == 999 {
                format!("S{}", ".".repeat(998)).replacen('.', "G", 1)
            } else {
                big_row.clone() + "."
            }
        })
        .collect();
    let map = format!(
        "rows: [{}]",
        rows.iter()
            .map(|r| format!("\"{r}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    v.push(case(
        "size: a 1000 x 1000 map in plan",
        &replaced("rows: [\"....\", \"SCCG\"]", &map),
        &["plan", "s.yaml"],
    ));
    v.push(validate(
        "size: a 100000-wide row",
        &replaced(
            "rows: [\"....\", \"SCCG\"]",
            &format!("rows: [\"S{}G\"]", ".".repeat(100_000)),
        ),
    ));
    v.push(validate(
        "size: no rows",
        &replaced("rows: [\"....\", \"SCCG\"]", "rows: []"),
    ));
    v.push(validate(
        "size: ragged rows",
        &replaced("rows: [\"....\", \"SCCG\"]", "rows: [\"..\", \"SCCG\"]"),
    ));
    v.push(validate(
        "size: no start",
        &replaced("rows: [\"....\", \"SCCG\"]", "rows: [\"....\", \"CCCG\"]"),
    ));
    v.push(validate(
        "size: unicode cells",
        &replaced("rows: [\"....\", \"SCCG\"]", "rows: [\"ééé\", \"S☃CG\"]"),
    ));
    v.push(validate(
        "size: windy width huge",
        &replaced(
            "kind: grid_map\n    rows: [\"....\", \"SCCG\"]\n    step_reward: -1",
            "kind: windy_gridworld\n    width: 4294967295\n    height: 4294967295",
        ),
    ));
    v.push(validate(
        "size: windy negative",
        &replaced(
            "kind: grid_map\n    rows: [\"....\", \"SCCG\"]\n    step_reward: -1",
            "kind: windy_gridworld\n    width: -1",
        ),
    ));
    let grid = |n: usize, k: usize| {
        let vals: Vec<String> = (0..n)
            .map(|i| format!("{}", (i + 1) as f64 / (n + 1) as f64))
            .collect();
        let list = format!("[{}]", vals.join(", "));
        let keys = [
            "algorithm.learning_rate",
            "algorithm.gamma",
            "policy.epsilon",
            "policy.epsilon",
        ];
        let mut s = replaced(
            "algorithm: { kind: q_learning, learning_rate: 0.5 }",
            "algorithm: { kind: q_learning, learning_rate: 0.5 }\n    grid:",
        );
        for key in keys.iter().take(k) {
            s.push_str(&format!("      {key}: {list}\n"));
        }
        s
    };
    v.push(case(
        "size: grid of 10^6",
        &grid(100, 3),
        &["plan", "s.yaml"],
    ));
    v.push(case(
        "size: grid of 10^6 allowed",
        &grid(100, 3),
        &["plan", "s.yaml", "--allow-large"],
    ));
    v.push(case(
        "size: grid of 25 000",
        &grid(158, 2),
        &["plan", "s.yaml"],
    ));
    v.push(case(
        "size: runs over the limit",
        &replaced("repetitions: 2", "repetitions: 100000"),
        &["plan", "s.yaml"],
    ));
    v.push(case(
        "size: steps over the limit",
        &replaced("timesteps: 300", "timesteps: 10000000000"),
        &["validate", "s.yaml"],
    ));
    v.push(case(
        "size: steps over the hard limit allowed",
        &replaced("repetitions: 2", "repetitions: 4000000000"),
        &["plan", "s.yaml", "--allow-large"],
    ));
    let many: String = (0..3000)
        .map(|i| format!("  - id: e{i}\n    algorithm: {{ kind: q_learning }}\n"))
        .collect();
    v.push(case(
        "size: 3000 experiments",
        &format!("{BASE}{many}"),
        &["validate", "s.yaml"],
    ));
    let envs: String = (0..5000)
        .map(|i| format!("  e{i}: {{ kind: windy_gridworld }}\n"))
        .collect();
    v.push(validate(
        "size: 5000 environments",
        &BASE.replace("environments:\n", &format!("environments:\n{envs}")),
    ));
    v.push(validate(
        "size: a 200-character experiment id",
        &replaced("id: td", &format!("id: {}", "x".repeat(200))),
    ));
    v.push(validate(
        "size: a 300-character suite name",
        &replaced("name: t", &format!("name: {}", "n".repeat(300))),
    ));
    v
}

fn hostile_paths_and_templates() -> Vec<Case> {
    let mut v = Vec::new();
    for name in ["../../evil", "/etc/x", "a/b", ".", "..", "", "x\ny", "con"] {
        v.push(run(
            &format!("path: suite name {name:?}"),
            &replaced(
                "name: t",
                &format!("name: \"{}\"", name.replace('\n', "\\n")),
            ),
        ));
    }
    for id in ["../../evil", "a/b", "..", "x y", "é"] {
        v.push(run(
            &format!("path: experiment id {id:?}"),
            &replaced("id: td", &format!("id: \"{id}\"")),
        ));
    }
    let with_tpl = |t: &str| replaced("points: 10", &format!("points: 10\n  templates: {t}"));
    for t in ["../victim", "/etc", "tpl/../../victim", "missing", "s.yaml"] {
        v.push(run(
            &format!("templates: report.templates {t}"),
            &with_tpl(t),
        ));
    }
    let mut linked = run(
        "templates: report.templates is a symlink outside",
        &with_tpl("tpl"),
    );
    linked.links.push(("tpl".into(), "@victim".into()));
    v.push(linked);
    let tpls: &[(&str, &str)] = &[
        ("get_env", "{{ get_env(name=\"HOME\") }}"),
        ("include an absolute path", "{% include \"/etc/passwd\" %}"),
        (
            "include a parent path",
            "{% include \"../victim/secret.txt\" %}",
        ),
        ("self include", "{% include \"report.md.tera\" %}"),
        (
            "recursive macro",
            "{% macro f() %}{{ self::f() }}{% endmacro f %}{{ self::f() }}",
        ),
        (
            "huge literal range",
            "{% for i in range(end=1000000000) %}x{% endfor %}",
        ),
        (
            "huge computed range",
            "{% set n = 1000000000 %}{% for i in range(end=n) %}x{% endfor %}",
        ),
        (
            "nested ranges",
            "{% for i in range(end=5000) %}{% for j in range(end=5000) %}x{% endfor %}{% endfor %}",
        ),
        (
            "string doubling",
            "{% set s = \"x\" %}{% for i in range(end=60) %}{% set_global s = s ~ s %}{% endfor %}{{ s }}",
        ),
        ("syntax error", "{% if %}"),
        ("unknown variable", "{{ nope }}"),
        ("unknown filter", "{{ title | nope }}"),
        ("throw", "{{ throw(message=\"boom\") }}"),
        (
            "deep loops",
            "{% for a in experiments %}{% for b in experiments %}{% for c in experiments %}{% for d in experiments %}{% for e in experiments %}x{% endfor %}{% endfor %}{% endfor %}{% endfor %}{% endfor %}",
        ),
        ("extends itself", "{% extends \"report.md.tera\" %}"),
        ("a fine template", "# {{ title }}\n"),
    ];
    for (n, t) in tpls {
        let mut c = run(&format!("templates: {n}"), &with_tpl("tpl"));
        c.files
            .push(("tpl/report.md.tera".into(), t.as_bytes().to_vec()));
        v.push(c);
        let mut c = case(
            &format!("templates: {n} via --templates"),
            BASE,
            &[
                "run",
                "s.yaml",
                "--out",
                "@out",
                "--quiet",
                "--templates",
                "tpl2",
            ],
        );
        c.files
            .push(("tpl2/report.html.tera".into(), t.as_bytes().to_vec()));
        v.push(c);
    }
    let mut c = run("templates: a symlinked template", &with_tpl("tpl"));
    c.files.push(("tpl/x.txt".into(), b"".to_vec()));
    c.links
        .push(("tpl/report.md.tera".into(), "@victim/secret.txt".into()));
    v.push(c);
    let mut c = run("templates: a symlinked partial", &with_tpl("tpl"));
    c.files.push(("tpl/x.txt".into(), b"".to_vec()));
    c.links
        .push(("tpl/_leak.tera".into(), "@victim/secret.txt".into()));
    v.push(c);
    let mut c = run("templates: a huge template", &with_tpl("tpl"));
    c.files
        .push(("tpl/report.md.tera".into(), vec![b'x'; 2 << 20]));
    v.push(c);
    // Output folders with plants.
    let plants: &[(&str, &[(&str, &str)])] = &[
        ("figures is a symlink", &[("out/figures", "@victim")]),
        (
            "report.md is a symlink",
            &[("out/report.md", "@victim/secret.txt")],
        ),
        (
            "results.json is a symlink",
            &[("out/results.json", "@victim/secret.txt")],
        ),
        (
            "a figure is a symlink",
            &[("out/figures/td-1.svg", "@victim/a.svg")],
        ),
        (".lock is a symlink", &[("out/.lock", "@victim/lock")]),
        (".cache is a symlink", &[("out/.cache", "@victim")]),
        (
            "a temporary name is a symlink",
            &[("out/.report.md.tmp-0", "@victim/secret.txt")],
        ),
        (
            "a staging folder is a symlink",
            &[("out/.generation-x", "@victim")],
        ),
        ("out is a dangling symlink", &[("out", "@victim/nothing")]),
    ];
    for (n, links) in plants {
        for prepare in [false, true] {
            let mut c = run(
                &format!(
                    "plant: {n}{}",
                    if prepare { " (existing outputs)" } else { "" }
                ),
                BASE,
            );
            c.prepare_run = prepare;
            c.links = links
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect();
            v.push(c);
        }
    }
    let files: &[(&str, &str, &[u8])] = &[
        ("out is a file", "out", b"x"),
        ("figures is a file", "out/figures", b"x"),
        ("report.md is a folder", "out/report.md/x", b"x"),
        ("a stale lock", "out/.lock", b"12345"),
        ("stale temporaries", "out/.results.json.tmp-123", b"half"),
        (
            "a half-written staging folder",
            "out/.generation-dead/report.md",
            b"half",
        ),
        (
            "a staging folder with a forged manifest",
            "out/.generation-forged/MANIFEST",
            b"../../victim/secret.txt\n/etc/passwd\nfigures/\n",
        ),
        ("the cache is a file", "out/.cache", b"x"),
        (
            "a garbage cache entry",
            "out/.cache/ab/abcd.bin",
            b"garbage",
        ),
        (
            "a garbage cache pack",
            "out/.cache/packs/0123456789abcdef0123456789abcdef.pack",
            b"garbage",
        ),
        (
            "a cache pack whose record claims 4 GB",
            "out/.cache/packs/00000000000000000000000000000000.pack",
            b"rlsp-v3\nrec3\x01\x02\x03\x04\x05\x06\x07\x08\x09\x0a\x0b\x0c\x0d\x0e\x0f\x10\x11\x12\x13\x14\x15\x16\x17\x18\x19\x1a\x1b\x1c\x1d\x1e\x1f\x20\xff\xff\xff\xff0123456789abcdef",
        ),
        (
            "a cache packs folder that is a file",
            "out/.cache/packs",
            b"x",
        ),
    ];
    for (n, rel, bytes) in files {
        let mut c = run(&format!("plant: {n}"), BASE);
        c.prepare_run = !rel.starts_with("out/figures") && *rel != "out";
        c.files.push((rel.to_string(), bytes.to_vec()));
        v.push(c);
    }
    v
}

fn flags_and_results() -> Vec<Case> {
    let mut v = Vec::new();
    let sets = [
        "x",
        "=",
        "seed=",
        "seed=1e400",
        "seed=-1",
        "experiments[99].timesteps=1",
        "repetitions=-1",
        "repetitions=1000000000000",
        "timesteps=[1, 2]",
        "a.b.c.d=1",
        "experiments[0].grid=1",
        "experiments[-1].id=x",
        "experiments[0]=[",
        "name=../../x",
        "report.templates=/etc",
        "environments.c.rows=[]",
        "defaults.timesteps=1e300",
        "experiments[1].algorithm.learning_rate=1e300",
        "policy={kind: softmax, tau: 1e-300}",
        "environment=nope",
        "repetitions=1",
        "experiments[1].grid.algorithm.learning_rate=[0.1, 0.2]",
    ];
    for s in sets {
        v.push(case(
            &format!("flag: --set {s}"),
            BASE,
            &["run", "s.yaml", "--out", "@out", "--quiet", "--set", s],
        ));
    }
    let argsets: &[&[&str]] = &[
        &["run", "s.yaml", "--threads", "0"],
        &["run", "s.yaml", "--threads", "99999"],
        &["run", "s.yaml", "--threads", "abc"],
        &["run", "s.yaml", "--nope"],
        &["run"],
        &["run", "missing.yaml"],
        &["run", "s.yaml", "--out", "@victim/../work/out", "--quiet"],
        &["validate", "s.yaml", "s.yaml", "missing.yaml"],
        &["validate", "."],
        &["validate", "/dev/null"],
        &["plan", "/dev/zero"],
        &["report", "@out"],
        &["report", "missing"],
        &["report", "s.yaml"],
        &["verify", "s.yaml", "--against", "@out", "--quiet"],
        &["verify", "s.yaml", "--against", "missing", "--quiet"],
        &["schema"],
        &["list"],
        &["nope"],
        &[
            "run",
            "s.yaml",
            "--out",
            "@out",
            "--quiet",
            "--fresh",
            "--threads",
            "1",
        ],
    ];
    for a in argsets {
        v.push(case(&format!("flag: {}", a.join(" ")), BASE, a));
    }
    // Forged results.json for `rlsuite report`.
    let forged: &[(&str, &str)] = &[
        ("garbage", "{"),
        ("an empty object", "{}"),
        ("a number", "1"),
        (
            "nulls",
            "{\"suite\": null, \"seed\": null, \"experiments\": null}",
        ),
        (
            "deep nesting",
            "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]",
        ),
    ];
    for (n, text) in forged {
        let mut c = case(&format!("results: {n}"), BASE, &["report", "@out"]);
        c.files
            .push(("out/results.json".into(), text.as_bytes().to_vec()));
        v.push(c);
    }
    // Edits of a real results.json: extreme numbers, hostile ids, missing keys.
    let edits: &[(&str, &str, &str)] = &[
        (
            "an experiment id with ..",
            "\"id\": \"td\"",
            "\"id\": \"../../victim/x\"",
        ),
        (
            "an experiment id with /",
            "\"id\": \"td\"",
            "\"id\": \"a/b\"",
        ),
        (
            "a long experiment id",
            "\"id\": \"td\"",
            "\"id\": \"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx\"",
        ),
        (
            "an HTML title",
            "\"title\": \"t\"",
            "\"title\": \"<script>alert(1)</script>\"",
        ),
        ("seed as a string", "\"seed\": 1", "\"seed\": \"1\""),
        (
            "a huge number",
            "\"repetitions\": 2",
            "\"repetitions\": 1e308",
        ),
        (
            "a negative count",
            "\"repetitions\": 2",
            "\"repetitions\": -2",
        ),
    ];
    for (n, from, to) in edits {
        let mut c = case(&format!("results: {n}"), BASE, &["report", "@out"]);
        c.prepare_run = true;
        // The edit is applied by a pre-step: a Python-free sed in Rust, see `edit_results`.
        c.files
            .push(("edit".into(), format!("{from}\n{to}").into_bytes()));
        v.push(c);
    }
    v
}

/// Apply the `edit` file of a results case (`from` newline `to`) to `out/results.json`.
fn run_with_edit(c: &Case) -> Result<(), String> {
    let Some((_, edit)) = c.files.iter().find(|(n, _)| n == "edit") else {
        return run_case(c);
    };
    let edit = String::from_utf8(edit.clone()).unwrap();
    let (from, to) = edit.split_once('\n').unwrap();
    // Run once to get real results, edit them, then run the case on that folder.
    let root = tempfile::tempdir().unwrap();
    std::fs::write(root.path().join("base.yaml"), BASE).unwrap();
    let out = root.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args([
            "run",
            "base.yaml",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .current_dir(root.path())
        .output()
        .unwrap();
    assert!(o.status.code().is_some_and(|c| c <= 1));
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    let edited = text.replacen(from, to, 1);
    let mut c = c.clone();
    c.prepare_run = false;
    c.files.retain(|(n, _)| n != "edit");
    c.files
        .push(("out/results.json".into(), edited.into_bytes()));
    run_case(&c)
}

fn corpus() -> Vec<Case> {
    let mut v = Vec::new();
    v.extend(malformed_yaml());
    v.extend(extreme_numbers());
    v.extend(huge_sizes());
    v.extend(hostile_paths_and_templates());
    v.extend(flags_and_results());
    v
}

#[test]
fn the_corpus_is_large_enough() {
    let n = corpus().len();
    assert!(n >= 150, "{n} cases");
}

#[test]
fn hostile_inputs_exit_cleanly() {
    let cases = corpus();
    let failures = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(c) = cases.get(i) else { break };
                    let r = std::panic::catch_unwind(|| run_with_edit(c))
                        .unwrap_or_else(|_| Err("the harness panicked".into()));
                    if let Err(e) = r {
                        failures.lock().unwrap().push(format!("{}: {e}", c.name));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

mod mutations {
    use proptest::prelude::*;
    use rlsuite::error::Error;
    use rlsuite::suite::{LoadOptions, load_plan_from_str};

    const SUITES: &[&str] = &[
        include_str!("../../suites/assignment1.yaml"),
        include_str!("../../suites/quick.yaml"),
        include_str!("../../suites/sutton_barto_ch6.yaml"),
        include_str!("../suites/snapshot.yaml"),
    ];
    const EXTREMES: &[&str] = &[
        "0",
        "-1",
        "1e308",
        "-1e308",
        "18446744073709551616",
        ".nan",
        ".inf",
        "1e-320",
        "4294967296",
        "~",
        "[]",
        "{}",
        "\"x\"",
        "[[[[1]]]]",
        "*a",
        "&a",
        "!!str",
        "1.5",
    ];

    #[derive(Debug, Clone)]
    enum Mutation {
        DeleteLine(usize),
        DuplicateLine(usize),
        SwapLines(usize, usize),
        Truncate(usize),
        ReplaceNumber(usize, usize),
        InsertChar(usize, char),
        Indent(usize),
    }

    fn mutation() -> impl Strategy<Value = Mutation> {
        prop_oneof![
            any::<usize>().prop_map(Mutation::DeleteLine),
            any::<usize>().prop_map(Mutation::DuplicateLine),
            (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
            any::<usize>().prop_map(Mutation::Truncate),
            (any::<usize>(), 0..EXTREMES.len()).prop_map(|(a, b)| Mutation::ReplaceNumber(a, b)),
            (
                any::<usize>(),
                prop::sample::select(vec![
                    ':', '-', '[', '{', '"', '\'', '#', '\t', ' ', '\n', '*', '&', '!', '|', '>',
                    '\u{0}', 'é'
                ])
            )
                .prop_map(|(a, c)| Mutation::InsertChar(a, c)),
            any::<usize>().prop_map(Mutation::Indent),
        ]
    }

    fn apply(text: &str, m: &Mutation) -> String {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let n = lines.len().max(1);
        match *m {
            Mutation::DeleteLine(i) => {
                if !lines.is_empty() {
                    lines.remove(i % n);
                }
            }
            Mutation::DuplicateLine(i) => {
                if !lines.is_empty() {
                    let l = lines[i % n].clone();
                    lines.insert(i % n, l);
                }
            }
            Mutation::SwapLines(a, b) => {
                if !lines.is_empty() {
                    lines.swap(a % n, b % n);
                }
            }
            Mutation::Truncate(i) => {
                let cut = text
                    .char_indices()
                    .nth(i % text.len().max(1))
                    .map_or(0, |(k, _)| k);
                return text[..cut].to_string();
            }
            Mutation::ReplaceNumber(i, e) => {
                // The i-th number-looking token becomes an extreme value.
                let mut seen = 0;
                let count: usize = lines
                    .iter()
                    .flat_map(|l| l.split_whitespace())
                    .filter(|w| w.trim_end_matches(',').parse::<f64>().is_ok())
                    .count();
                if count > 0 {
                    let target = i % count;
                    'outer: for l in lines.iter_mut() {
                        let words: Vec<&str> = l.split_whitespace().collect();
                        for w in words {
                            let t = w.trim_end_matches([',', ']', '}']);
                            if t.parse::<f64>().is_ok() {
                                if seen == target {
                                    *l = l.replacen(t, EXTREMES[e], 1);
                                    break 'outer;
                                }
                                seen += 1;
                            }
                        }
                    }
                }
            }
            Mutation::InsertChar(i, c) => {
                let at = text
                    .char_indices()
                    .nth(i % text.len().max(1))
                    .map_or(0, |(k, _)| k);
                return format!("{}{c}{}", &text[..at], &text[at..]);
            }
            Mutation::Indent(i) => {
                if !lines.is_empty() {
                    lines[i % n].insert_str(0, "  ");
                }
            }
        }
        lines.join("\n") + "\n"
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]
        #[test]
        fn mutated_suites_never_panic(s in 0..SUITES.len(), ms in prop::collection::vec(mutation(), 1..4), large in any::<bool>()) {
            let mut text = SUITES[s].to_string();
            for m in &ms {
                text = apply(&text, m);
            }
            let opts = LoadOptions { overrides: vec![], allow_large: large };
            let t = std::time::Instant::now();
            let r = std::panic::catch_unwind(|| load_plan_from_str("m.yaml", &text, &opts));
            prop_assert!(t.elapsed().as_secs() < 20, "slow: {:?}", t.elapsed());
            match r {
                Err(_) => prop_assert!(false, "panicked on:\n{text}"),
                Ok(Ok(plan)) => {
                    let (runs, _) = plan.size();
                    prop_assert!(runs > 0 || plan.experiments.iter().all(|e| e.configs.is_empty()));
                    // Whatever validates, plan prints.
                    let _ = rlsuite::cli::plan_text(&plan);
                }
                Ok(Err(Error::Invalid(ds))) => {
                    prop_assert!(!ds.is_empty());
                    for d in &ds {
                        prop_assert!(d.file == "m.yaml" || d.file == "--set", "{d}");
                        prop_assert!(!d.message.is_empty());
                        prop_assert!(d.line.is_some() || !d.path.is_empty() || d.message.len() > 10, "unlocated: {d}");
                    }
                }
                Ok(Err(e)) => prop_assert!(false, "not a suite error: {e}"),
            }
        }
    }
}
