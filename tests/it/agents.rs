//! External agents end to end: failures of every kind are reported, never hang or
//! panic, and leave the other configurations intact; policies, paths and the cache key;
//! determinism and agreement of the example Python agents with the built-in learners.

use rlsuite::exec::executor::{self, Progress, RunOptions, RunStats};
use rlsuite::suite::{self, LoadOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A protocol-speaking agent misbehaving as `argv[1]` says (no helper, so every byte is
/// under the test's control).
const FAULTY: &str = r#"
import sys, time, os
mode = sys.argv[1]
n = 0
def say(x):
    sys.stdout.write(str(x) + "\n"); sys.stdout.flush()
for line in sys.stdin:
    tag = line.split()[0]
    if tag == "init":
        if mode == "hog":
            hoard = bytearray(1024 * 1024 * 1024)
        if mode == "pidfile":
            open(sys.argv[2], "w").write(str(os.getpid()))
        say("ready")
    elif tag in ("start", "step"):
        n += 1
        if mode == "crash" and n == 5:
            print("Traceback: something broke at step five", file=sys.stderr); sys.stderr.flush()
            sys.exit(3)
        if mode == "exit" and n == 1:
            sys.exit(0)
        if mode in ("hang", "pidfile") and n == 5:
            time.sleep(3600)
        if mode == "spin" and n == 5:
            while True:
                pass
        if mode == "garbage" and n == 5:
            say("hello world"); continue
        if mode == "range" and n == 5:
            say(7); continue
        say(n % 4)
    elif tag == "close":
        if mode == "noclose":
            time.sleep(3600)
        say("none")
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(d) = p.parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn load(file: &Path, overrides: &[&str]) -> rlsuite::error::Result<rlsuite::suite::plan::Plan> {
    let opts = LoadOptions {
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        allow_large: false,
    };
    suite::load_plan(file.to_str().unwrap(), &opts)
}

fn run(
    plan: &rlsuite::suite::plan::Plan,
    threads: usize,
    cache: Option<&Path>,
) -> (rlsuite::analysis::Results, RunStats) {
    let opts = RunOptions {
        threads: Some(threads),
        cache: cache.map(Path::to_path_buf),
        fresh: false,
        progress: Progress::Quiet,
    };
    executor::execute(plan, &opts).unwrap()
}

fn faulty_suite(dir: &Path, modes: &[&str]) -> PathBuf {
    write(dir, "agents/faulty.py", FAULTY);
    let commands: Vec<String> = modes
        .iter()
        .map(|m| format!("[python3, agents/faulty.py, {m}]"))
        .collect();
    let checks = "\
checks:
  - name: reaches some reward
    experiment: agents
    metric: final_mean
    above: -1000
";
    agents_suite(dir, "faulty", &commands, 3, checks)
}

/// A suite of one experiment sweeping `commands` (YAML flow lists) on the course's
/// gridworld, 300 steps per repetition and a 1 s answer timeout, then `more`.
fn agents_suite(dir: &Path, name: &str, commands: &[String], reps: u32, more: &str) -> PathBuf {
    let commands: Vec<String> = commands.iter().map(|c| format!("        - {c}")).collect();
    write(
        dir,
        "suite.yaml",
        &format!(
            "\
name: {name}
seed: 3
environments:
  windy: {{kind: windy_gridworld}}
defaults:
  environment: windy
  timesteps: 300
  repetitions: {reps}
experiments:
  - id: agents
    algorithm: {{kind: external, command: {}, timeout: 1.0}}
    grid:
      algorithm.command:
{}
{more}",
            commands[0].trim_start().trim_start_matches("- "),
            commands.join("\n")
        ),
    )
}

/// What a failed configuration must say: `(phase, step, part of the message, the
/// offending line)`.
type Expected<'a> = (&'a str, u64, &'a str, Option<&'a str>);

/// Configuration `c` (agent `mode`) against what it must show: with `None` it completed
/// `reps` repetitions of 300 steps; otherwise it failed where and how `expected` says
/// (returned for further checks).
fn located<'c>(
    c: &'c rlsuite::analysis::ConfigResult,
    mode: &str,
    reps: usize,
    expected: Option<Expected>,
) -> Option<&'c rlsuite::run::agent::AgentFailure> {
    let Some((phase, step, message, line)) = expected else {
        assert!(c.failure.is_none(), "{mode}: {:?}", c.failure);
        assert_eq!(
            c.metrics.as_ref().unwrap().per_repetition.timesteps,
            vec![300; reps]
        );
        return None;
    };
    let f = c
        .failure
        .as_ref()
        .unwrap_or_else(|| panic!("{mode} did not fail"));
    assert_eq!((f.phase.as_str(), f.step), (phase, step), "{mode}: {f:?}");
    assert!(f.message.contains(message), "{mode}: {f:?}");
    assert_eq!(f.line.as_deref(), line, "{mode}: {f:?}");
    Some(f)
}

#[test]
fn every_failure_is_located_and_the_others_complete() {
    let dir = tempfile::tempdir().unwrap();
    let modes = [
        "good", "crash", "exit", "hang", "garbage", "range", "noclose",
    ];
    let file = faulty_suite(dir.path(), &modes);
    let plan = load(&file, &[]).unwrap();
    let start = std::time::Instant::now();
    let (results, _) = run(&plan, 2, None);
    // The hanging agents cost one timeout per worker, not one per repetition.
    assert!(start.elapsed().as_secs() < 20, "{:?}", start.elapsed());
    let configs = &results.experiments[0].configs;
    assert_eq!(configs.len(), modes.len());
    for (c, mode) in configs.iter().zip(modes) {
        let cmd = c.params["algorithm.command"].to_string();
        assert!(cmd.contains(mode), "{cmd}");
        let expected = match mode {
            "good" => None,
            "crash" => Some(("step", 4, "closed its output", None)),
            "exit" => Some(("start", 0, "closed its output", None)),
            "hang" => Some(("step", 4, "timeout of 1 s", None)),
            "garbage" => Some(("step", 4, "expected an action", Some("hello world"))),
            "range" => Some(("step", 4, "out of range", Some("7"))),
            "noclose" => Some(("close", 300, "timeout of 1 s", None)),
            _ => unreachable!(),
        };
        let Some(f) = located(c, mode, 3, expected) else {
            continue;
        };
        assert!(c.metrics.is_none() && c.curves.is_empty(), "{mode}");
        assert_eq!(f.repetition, 0, "{mode}: {f:?}");
        if mode == "crash" {
            assert!(f.message.contains("exit status: 3"), "{f:?}");
            assert!(f.stderr.contains("something broke at step five"), "{f:?}");
        }
    }
    // The check is evaluated per agent: the good one passes, every failed one fails.
    let checks = &results.checks;
    assert_eq!(checks.len(), modes.len());
    for r in checks {
        let good = r.agent.as_deref().unwrap().ends_with("good");
        assert_eq!(r.passed, good, "{r:?}");
        if !good {
            assert!(r.detail.contains("failed"), "{r:?}");
        }
    }
    let g = results.grading.as_ref().unwrap();
    assert_eq!(g.agents.len(), modes.len());
    assert_eq!(g.passed.iter().sum::<usize>(), 1);
}

/// An agent that takes the shared-memory transport (through the helper's own region
/// reader) and misbehaves there as `argv[1]` says.
const FAULTY_SHM: &str = r#"
import sys, time
sys.path.insert(0, sys.argv[2])
from rlsuite_agent import _SharedMemory
mode = sys.argv[1]
shm = _SharedMemory.offered()
def say(x):
    sys.stdout.write(str(x) + "\n"); sys.stdout.flush()
n = 0
for line in sys.stdin:
    if not line.startswith("init"):
        say("error unexpected " + line.split()[0]); sys.exit(1)
    last = shm.last()
    say("ready shm")
    while True:
        want = (last + 1) & 0xFFFFFFFF
        msg = shm.wait(want)
        if msg is None:
            sys.exit(0)
        last = want
        tag = msg.splitlines()[-1].split()[0]
        if tag == b"close":
            if mode == "noclose":
                time.sleep(3600)
            say("none")
            break
        n += 1
        if n == 5:
            if mode == "crash":
                print("Traceback: broke in shared memory", file=sys.stderr); sys.stderr.flush()
                sys.exit(3)
            if mode == "hang":
                time.sleep(3600)
            if mode == "garbage":
                shm.answer(want, b"hello world\n"); continue
            if mode == "range":
                shm.answer(want, b"7\n"); continue
            if mode == "stdout":
                say("error the state is cursed"); time.sleep(3600)
            if mode == "pipe":
                say(1); time.sleep(3600)
        shm.answer(want, b"%d\n" % (n % 4))
"#;

#[test]
fn failures_over_shared_memory_are_located_like_those_on_the_pipes() {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        return; // the Python helper takes shared memory on x86-64 Linux only
    }
    if std::thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
        return; // offered only when the agent can have a CPU of its own
    }
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "agents/faulty_shm.py", FAULTY_SHM);
    let helper = repo().join("python");
    let modes = [
        "good", "crash", "hang", "garbage", "range", "stdout", "pipe", "noclose",
    ];
    let commands: Vec<String> = modes
        .iter()
        .map(|m| {
            format!(
                "[python3, agents/faulty_shm.py, {m}, '{}']",
                helper.display()
            )
        })
        .collect();
    let file = agents_suite(dir.path(), "faulty_shm", &commands, 2, "");
    let plan = load(&file, &[]).unwrap();
    // One worker: the pool leaves a CPU for its agent, so shared memory is offered.
    let (results, _) = run(&plan, 1, None);
    let configs = &results.experiments[0].configs;
    assert_eq!(configs.len(), modes.len());
    for (c, mode) in configs.iter().zip(modes) {
        let expected = match mode {
            "good" => None,
            "crash" => Some(("step", 4, "closed its output", None)),
            "hang" => Some(("step", 4, "timeout of 1 s", None)),
            "garbage" => Some(("step", 4, "expected an action", Some("hello world"))),
            "range" => Some(("step", 4, "out of range", Some("7"))),
            "stdout" => Some((
                "step",
                4,
                "reported an error: the state is cursed",
                Some("error the state is cursed"),
            )),
            "pipe" => Some(("step", 4, "expected the action in shared memory", Some("1"))),
            "noclose" => Some(("close", 300, "timeout of 1 s", None)),
            _ => unreachable!(),
        };
        let Some(f) = located(c, mode, 2, expected) else {
            continue;
        };
        if mode == "crash" {
            assert!(f.message.contains("exit status: 3"), "{f:?}");
            assert!(f.stderr.contains("broke in shared memory"), "{f:?}");
        }
    }
}

#[test]
fn the_cli_exits_1_and_the_report_shows_the_failure() {
    let dir = tempfile::tempdir().unwrap();
    let file = faulty_suite(dir.path(), &["good", "crash"]);
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("failed"), "{md}");
    assert!(md.contains("something broke at step five"), "{md}");
    let json = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert!(json.contains("\"failure\""));
    assert!(
        !json.contains(dir.path().to_str().unwrap()),
        "absolute path in results"
    );
}

#[test]
fn killing_rlsuite_leaves_no_agent_behind() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "agents/faulty.py", FAULTY);
    let pidfile = dir.path().join("agent.pid");
    let file = write(
        dir.path(),
        "suite.yaml",
        &format!(
            "name: k\nseed: 1\nenvironments: {{windy: {{kind: windy_gridworld}}}}\n\
             experiments:\n  - id: a\n    environment: windy\n    timesteps: 100\n    \
             algorithm: {{kind: external, command: [python3, agents/faulty.py, pidfile, '{}'], timeout: 600, sandbox: off}}\n",
            pidfile.display()
        ),
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(["run", "--quiet", "--out"])
        .arg(dir.path().join("out"))
        .arg(&file)
        .spawn()
        .unwrap();
    let mut pid = None;
    for _ in 0..200 {
        if let Ok(s) = std::fs::read_to_string(&pidfile)
            && let Ok(p) = s.trim().parse::<u32>()
        {
            pid = Some(p);
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let pid = pid.expect("the agent started");
    std::thread::sleep(std::time::Duration::from_millis(200));
    child.kill().unwrap(); // SIGKILL: no destructor runs in rlsuite
    child.wait().unwrap();
    let alive = |p: u32| {
        std::fs::read_to_string(format!("/proc/{p}/stat"))
            .map(|s| !s.contains(") Z "))
            .unwrap_or(false)
    };
    for _ in 0..100 {
        if !alive(pid) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    panic!("agent {pid} outlived rlsuite");
}

#[test]
fn policies_paths_and_files_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "agents/faulty.py", FAULTY);
    let base = "name: p\nseed: 1\nenvironments: {windy: {kind: windy_gridworld}}\n";
    // An explicit policy on an external agent is an error at its place.
    let f = write(
        dir.path(),
        "a.yaml",
        &format!(
            "{base}experiments:\n  - id: a\n    environment: windy\n    timesteps: 10\n    algorithm: {{kind: external, command: [python3, agents/faulty.py, good]}}\n    policy: {{kind: epsilon_greedy}}\n"
        ),
    );
    let e = load(&f, &[]).unwrap_err().to_string();
    assert!(
        e.contains("experiments[0].policy") && e.contains("takes no `policy`"),
        "{e}"
    );
    // An inherited one is ignored, and the configuration says so.
    let f = write(
        dir.path(),
        "b.yaml",
        &format!(
            "{base}defaults: {{policy: {{kind: epsilon_greedy}}}}\nexperiments:\n  - id: a\n    environment: windy\n    timesteps: 10\n    algorithm: {{kind: external, command: [python3, agents/faulty.py, good]}}\n"
        ),
    );
    let plan = load(&f, &[]).unwrap();
    let c = &plan.experiments[0].configs[0];
    assert!(c.policy.is_none());
    assert!(c.notes[0].contains("own behaviour policy"), "{:?}", c.notes);
    let (results, _) = run(&plan, 1, None);
    assert!(results.experiments[0].configs[0].notes[0].contains("ignored"));
    // Missing agent files are located.
    let f = write(
        dir.path(),
        "c.yaml",
        &format!(
            "{base}experiments:\n  - id: a\n    environment: windy\n    timesteps: 10\n    algorithm: {{kind: external, command: [python3, agents/missing.py], files: [lib/nope.py]}}\n"
        ),
    );
    let e = load(&f, &[]).unwrap_err().to_string();
    assert!(
        e.contains("experiments[0].algorithm.command[1]") && e.contains("missing.py"),
        "{e}"
    );
    assert!(
        e.contains("experiments[0].algorithm.files[0]") && e.contains("nope.py"),
        "{e}"
    );
    // Paths are relative to the suite's folder, not the working directory.
    let plan = load(&dir.path().join("b.yaml"), &[]).unwrap();
    let agent = plan.experiments[0].configs[0].agent.as_ref().unwrap();
    assert_eq!(
        PathBuf::from(&agent.args[0]),
        std::path::absolute(dir.path().join("agents/faulty.py")).unwrap()
    );
}

#[test]
fn editing_the_agent_recomputes_and_an_unchanged_agent_is_cached() {
    let dir = tempfile::tempdir().unwrap();
    let file = faulty_suite(dir.path(), &["good"]);
    let cache = dir.path().join("cache");
    let plan = load(&file, &[]).unwrap();
    let (first, s1) = run(&plan, 1, Some(&cache));
    assert_eq!(s1.computed, 3);
    let (again, s2) = run(&load(&file, &[]).unwrap(), 1, Some(&cache));
    assert_eq!(s2.computed, 0);
    assert_eq!(
        serde_json::to_string(&first).unwrap(),
        serde_json::to_string(&again).unwrap()
    );
    // Same behaviour, new bytes: recomputed (the digest covers the file's content).
    write(
        dir.path(),
        "agents/faulty.py",
        &format!("{FAULTY}\n# edited\n"),
    );
    let (_, s3) = run(&load(&file, &[]).unwrap(), 1, Some(&cache));
    assert_eq!(s3.computed, 3);
}

/// The repository's folder (suites/, agents/, python/).
fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn example_agents_give_the_same_bytes_on_any_thread_count() {
    let file = repo().join("suites/assignment1_external.yaml");
    let sets = ["repetitions=3", "defaults.timesteps=2000"];
    let plan = load(&file, &sets).unwrap();
    let (one, _) = run(&plan, 1, None);
    let (two, _) = run(&plan, 2, None);
    let (one, two) = (
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap(),
    );
    assert_eq!(one, two);
    assert!(!one.contains("\"failure\""), "{one}");
}

#[test]
fn verify_passes_and_fails_when_the_agent_changes_behaviour() {
    let dir = tempfile::tempdir().unwrap();
    for f in [
        "suites/assignment1_external.yaml",
        "agents/q_learning.py",
        "agents/sarsa.py",
        "python/rlsuite_agent/__init__.py",
    ] {
        let text = std::fs::read_to_string(repo().join(f)).unwrap();
        write(dir.path(), f, &text);
    }
    let suite = dir.path().join("suites/assignment1_external.yaml");
    let out = dir.path().join("out");
    let cli = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(args)
            .args([
                "--quiet",
                "--set",
                "repetitions=2",
                "--set",
                "defaults.timesteps=1500",
            ])
            .arg(&suite)
            .current_dir(dir.path().join("suites"))
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
        )
    };
    let out_s = out.to_str().unwrap();
    // Exit 1 is the suite's own check (the agents barely learn in 1 500 steps).
    let (code, text) = cli(&["run", "--out", out_s]);
    assert!(matches!(code, Some(0 | 1)), "{text}");
    assert!(out.join("results.json").is_file());
    let (code, text) = cli(&["verify", "--against", out_s]);
    assert_eq!(code, Some(0), "{text}");
    // The student "fixes" their agent: greedy ties now go to the first action.
    let q = dir.path().join("agents/q_learning.py");
    let text = std::fs::read_to_string(&q).unwrap();
    let changed = text.replace(
        "return argmax(self.Q[state])",
        "return self.Q[state].index(max(self.Q[state]))",
    );
    assert_ne!(text, changed);
    std::fs::write(&q, changed).unwrap();
    let (code, text) = cli(&["verify", "--against", out_s]);
    assert_eq!(code, Some(1), "{text}");
    // The differences name the agent's configurations, not the other agent's.
    assert!(text.contains("(q_learning.py"), "{text}");
    assert!(!text.contains("(sarsa.py"), "{text}");
    // A summary line for the agent whose results changed, before the numbers.
    assert!(text.contains("\n  agent q_learning.py: "), "{text}");
    assert!(!text.contains("agent sarsa.py: "), "{text}");
}

/// 95% CI of a metric of a configuration.
fn ci(c: &rlsuite::analysis::ConfigResult, metric: &str) -> [f64; 2] {
    let m = c.metrics.as_ref().unwrap();
    match metric {
        "auc" => m.auc_ci95.unwrap(),
        _ => m.final_ci95.unwrap(),
    }
}

/// Science: the example Python agents and the built-in learners are the same
/// algorithms. 50 repetitions of the on/off-policy configurations (epsilon 0.05,
/// learning rates 0.05, 0.2, 0.4) on the course's environment, with a budget of 10 000
/// steps to keep the test short: the 95% CIs of `auc_mean` and `final_mean` overlap.
/// The 95% Wilson score interval of a proportion `k / n`.
fn wilson(k: u32, n: u32) -> [f64; 2] {
    let (k, n, z) = (k as f64, n as f64, 1.96f64);
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    [c - h, c + h]
}

#[test]
fn python_agents_agree_with_the_built_in_learners() {
    // The agents copied beside the suite and named relative to it, so the configurations
    // (and so their seeds) are the same wherever the repository is checked out.
    let dir = tempfile::tempdir().unwrap();
    for f in ["agents/q_learning.py", "agents/sarsa.py"] {
        write(
            dir.path(),
            f,
            &std::fs::read_to_string(repo().join(f)).unwrap(),
        );
    }
    let (q, s) = ("agents/q_learning.py", "agents/sarsa.py");
    let file = write(
        dir.path(),
        "agree.yaml",
        &format!(
            "\
name: agree
seed: 11
environments:
  windy: {{kind: windy_gridworld}}
defaults:
  environment: windy
  timesteps: 10000
  repetitions: 50
experiments:
  - id: builtin
    policy: {{kind: epsilon_greedy, epsilon: 0.05}}
    algorithm: {{kind: q_learning, gamma: 1.0}}
    grid:
      algorithm.kind: [q_learning, sarsa]
      algorithm.learning_rate: [0.05, 0.2, 0.4]
  - id: python
    algorithm: {{kind: external, command: [python3, '{}'], params: {{epsilon: 0.05, gamma: 1.0}}}}
    grid:
      algorithm.command: [[python3, '{}'], [python3, '{}']]
      algorithm.params.learning_rate: [0.05, 0.2, 0.4]
",
            q, q, s
        ),
    );
    let plan = load(&file, &[]).unwrap();
    let (results, _) = run(&plan, 2, None);
    let (b, p) = (
        &results.experiments[0].configs,
        &results.experiments[1].configs,
    );
    assert_eq!((b.len(), p.len()), (6, 6));
    for (cb, cp) in b.iter().zip(p) {
        assert!(cp.failure.is_none(), "{:?}", cp.failure);
        for metric in ["auc", "final"] {
            let ([lo1, hi1], [lo2, hi2]) = (ci(cb, metric), ci(cp, metric));
            assert!(
                lo1 <= hi2 && lo2 <= hi1,
                "{metric}: {} [{lo1}, {hi1}] vs {} [{lo2}, {hi2}]",
                cb.label,
                cp.label
            );
        }
        // The agents' returned Q-tables are evaluated exactly on the model like the
        // built-in learners' tables, and their greedy policies agree too.
        let (lb, lp) = (cb.learned.as_ref().unwrap(), cp.learned.as_ref().unwrap());
        assert_eq!((lb.evaluated, lp.evaluated), (50, 50), "{}", cp.label);
        // The fractions of repetitions whose greedy policy reaches the goal agree (95%
        // Wilson intervals overlap), and so do the exact rewards per timestep of those
        // policies where both have enough of them.
        let ([lo1, hi1], [lo2, hi2]) = (
            wilson(lb.terminating, lb.evaluated),
            wilson(lp.terminating, lp.evaluated),
        );
        assert!(
            lo1 <= hi2 && lo2 <= hi1,
            "greedy policies reaching the goal: {} {} vs {} {}",
            cb.label,
            lb.terminating,
            cp.label,
            lp.terminating
        );
        if lb.terminating >= 10 && lp.terminating >= 10 {
            let ([lo1, hi1], [lo2, hi2]) = (
                lb.reward_per_step_ci95.unwrap(),
                lp.reward_per_step_ci95.unwrap(),
            );
            assert!(
                lo1 <= hi2 && lo2 <= hi1,
                "greedy reward per step: {} [{lo1}, {hi1}] vs {} [{lo2}, {hi2}]",
                cb.label,
                cp.label
            );
        }
    }
}

#[test]
fn resource_limits_stop_a_runaway_agent() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "agents/faulty.py", FAULTY);
    let file = write(
        dir.path(),
        "suite.yaml",
        "name: r\nseed: 1\nenvironments: {windy: {kind: windy_gridworld}}\n\
         defaults: {environment: windy, timesteps: 100}\nexperiments:\n  \
         - id: mem\n    algorithm: {kind: external, command: [python3, agents/faulty.py, hog], memory_mb: 256}\n  \
         - id: cpu\n    algorithm: {kind: external, command: [python3, agents/faulty.py, spin], cpu_seconds: 1, timeout: 60}\n",
    );
    let plan = load(&file, &[]).unwrap();
    let (results, _) = run(&plan, 2, None);
    let mem = results.experiments[0].configs[0].failure.as_ref().unwrap();
    assert_eq!(mem.phase, "init", "{mem:?}");
    assert!(mem.stderr.contains("MemoryError"), "{mem:?}");
    let cpu = results.experiments[1].configs[0].failure.as_ref().unwrap();
    assert_eq!((cpu.phase.as_str(), cpu.step), ("step", 4), "{cpu:?}");
    assert!(cpu.message.contains("signal"), "{cpu:?}");
}

#[test]
fn a_folder_of_agents_is_graded_agent_by_agent() {
    let dir = tempfile::tempdir().unwrap();
    let helper = repo().join("python");
    let student = |example: &str| {
        std::fs::read_to_string(repo().join("agents").join(example))
            .unwrap()
            .replace(
                r#"os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python")"#,
                &format!("{:?}", helper.display().to_string()),
            )
    };
    write(dir.path(), "class/bob.py", &student("sarsa.py"));
    write(dir.path(), "class/alice.py", &student("q_learning.py"));
    // left out: notes, shared helpers, hidden files
    write(dir.path(), "class/README.txt", "hand-ins of week 3");
    write(dir.path(), "class/_shared.py", "X = 1");
    write(dir.path(), "class/.alice.py.swp", "");
    let suite = write(
        dir.path(),
        "suites/grade.yaml",
        &format!(
            "\
name: grade
seed: 5
environments:
  windy: {{kind: windy_gridworld}}
defaults:
  environment: windy
  timesteps: 2000
  repetitions: 2
experiments:
  - id: week3
    algorithm:
      kind: external
      command: [python3, '{}']
      params: {{epsilon: 0.05, learning_rate: 0.25}}
checks:
  - name: completes episodes
    experiment: week3
    metric: episodes_mean
    above: 0
",
            repo().join("agents/q_learning.py").display()
        ),
    );
    let rlsuite = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap()
    };
    let o = rlsuite(&[
        "run",
        suite.to_str().unwrap(),
        "--agents",
        "class",
        "--quiet",
        "--out",
        "out",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/results.json")).unwrap())
            .unwrap();
    // One configuration per agent, in file-name order, named by the file, with the
    // command relative to the suite's folder; the grading table has a row each.
    let labels: Vec<&str> = results["experiments"][0]["configs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["alice.py", "bob.py"]);
    assert_eq!(
        results["grading"]["agents"],
        serde_json::json!(["alice.py", "bob.py"])
    );
    assert_eq!(
        results["overrides"][0],
        r#"experiments[0].grid.algorithm.command=[["python3","../class/alice.py"],["python3","../class/bob.py"]]"#
    );
    // A symbolic link in the folder is refused, not followed; so is a folder without agents.
    std::os::unix::fs::symlink("/etc/passwd", dir.path().join("class/mallory.py")).unwrap();
    let o = rlsuite(&["plan", suite.to_str().unwrap(), "--agents", "class"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`mallory.py` is a symbolic link"), "{err}");
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    let o = rlsuite(&["plan", suite.to_str().unwrap(), "--agents", "empty"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no agents found"));
}

#[path = "agents/sandbox.rs"]
mod sandbox;

#[allow(dead_code)]
use crate::common;

/// Every output file of a report folder with its bytes.
fn common_outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    common::outputs(dir)
}
