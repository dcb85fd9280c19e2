//! Conformance of the agent protocol (docs/src/agent-protocol.md): the messages rlsuite
//! writes are those of the document's example, and the example agents (Python helper
//! with Q-learning and SARSA, the native agent) answer every message as the document
//! says, reset on `init`, and refuse an unknown version.

use rlsuite::exec::agent::process::Process;
use rlsuite::exec::agent::protocol;
use rlsuite::run::agent::{Agent, AgentInit};
use rlsuite::suite::plan::AgentPlan;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_documented_example_is_what_rlsuite_writes() {
    let doc = std::fs::read_to_string(repo().join("docs/src/agent-protocol.md")).unwrap();
    let block = doc
        .split("```text\n")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let sent: Vec<&str> = block.lines().filter_map(|l| l.strip_prefix("> ")).collect();
    let mut b = Vec::new();
    let init = AgentInit {
        n_states: 70,
        n_actions: 4,
        seed: 9876543210,
        repetition: 0,
        gamma: Some(1.0),
    };
    protocol::init(&mut b, &init, r#"{"epsilon":0.05,"learning_rate":0.25}"#);
    protocol::start(&mut b, 3);
    protocol::step(&mut b, -1.0, 10);
    protocol::end(&mut b, -1.0, 17, false);
    protocol::start(&mut b, 3);
    protocol::step(&mut b, -1.0, 4);
    protocol::end(&mut b, -1.0, 11, false);
    protocol::close(&mut b);
    let written = String::from_utf8(b).unwrap();
    assert_eq!(written.lines().collect::<Vec<_>>(), sent);
}

fn agents() -> Vec<(String, AgentPlan)> {
    // Sandboxed as a suite's agents are: they may read the files they are given.
    let plan = |program: PathBuf, args: Vec<String>| AgentPlan {
        files: args
            .iter()
            .map(PathBuf::from)
            .chain(program.is_absolute().then(|| program.clone()))
            .collect(),
        program,
        args,
        cwd: repo(),
        digest: String::new(),
        timeout_ms: 10_000,
        cpu_seconds: None,
        memory_mb: None,
        stamps: vec![],
        sandbox: Some(Default::default()),
    };
    let py = |f: &str| {
        plan(
            PathBuf::from("python3"),
            vec![repo().join(f).to_string_lossy().into_owned()],
        )
    };
    vec![
        ("python q_learning".into(), py("agents/q_learning.py")),
        ("python sarsa".into(), py("agents/sarsa.py")),
        (
            "native".into(),
            plan(PathBuf::from(env!("CARGO_BIN_EXE_native_agent")), vec![]),
        ),
    ]
}

/// One scripted repetition; returns the actions answered and the Q-table handed back.
fn script(p: &mut Process, seed: u64) -> (Vec<usize>, Vec<f64>) {
    let init = AgentInit {
        n_states: 70,
        n_actions: 4,
        seed,
        repetition: 0,
        gamma: Some(1.0),
    };
    p.init(&init).unwrap();
    let mut actions = vec![p.start(3).unwrap()];
    for t in 0..30 {
        actions.push(p.step(-1.0, (t * 7) % 70).unwrap());
    }
    p.end(35.0, 52, true).unwrap();
    actions.push(p.start(3).unwrap());
    actions.push(p.step(-0.1 - 0.2, 4).unwrap());
    p.end(-1e-300, 11, false).unwrap();
    let q = p
        .close()
        .unwrap()
        .expect("the example agents hand back their Q-table");
    assert_eq!(q.len(), 280);
    assert!(q.iter().any(|&v| v != 0.0), "the agent learned nothing");
    (actions, q)
}

#[test]
fn example_agents_conform() {
    for (name, plan) in agents() {
        let mut p = Process::spawn(&plan).unwrap();
        p.set_params(r#"{"epsilon":0.5,"learning_rate":0.5}"#.into());
        let a = script(&mut p, 1);
        assert!(a.0.iter().all(|&x| x < 4), "{name}: {a:?}");
        // `init` resets: the same seed replays the same actions in the same process.
        let b = script(&mut p, 1);
        assert_eq!(a, b, "{name}");
        let c = script(&mut p, 2);
        assert_ne!(a, c, "{name}: the seed is ignored");
        assert!(p.healthy, "{name}");
    }
}

#[test]
fn both_transports_carry_the_same_repetition() {
    // Python agents take shared memory on x86-64 only (memory ordering), the native one
    // wherever rlsuite offers it (Linux).
    let linux = cfg!(target_os = "linux");
    let x86 = cfg!(target_arch = "x86_64");
    for (name, plan) in agents() {
        let mut actions = Vec::new();
        for offer in [false, true] {
            let mut p = Process::spawn_with(&plan, offer).unwrap();
            p.set_params(r#"{"epsilon":0.5,"learning_rate":0.5}"#.into());
            let a = script(&mut p, 7);
            // Still on the agreed transport for the next repetition, and after it.
            let b = script(&mut p, 7);
            assert_eq!(a, b, "{name}");
            let expected = offer && linux && (x86 || name == "native");
            p.init(&AgentInit {
                n_states: 70,
                n_actions: 4,
                seed: 7,
                repetition: 1,
                gamma: None,
            })
            .unwrap();
            assert_eq!(p.uses_shm(), expected, "{name}, offered: {offer}");
            actions.push(a);
        }
        assert_eq!(
            actions[0], actions[1],
            "{name}: pipes and shared memory differ"
        );
    }
}

#[test]
fn example_agents_refuse_an_unknown_version() {
    for (name, plan) in agents() {
        let mut p = Process::spawn(&plan).unwrap();
        p.set_params("{}".into());
        // A version-2 init, written by hand.
        let init = AgentInit {
            n_states: 70,
            n_actions: 4,
            seed: 1,
            repetition: 0,
            gamma: None,
        };
        let mut line = Vec::new();
        protocol::init(&mut line, &init, "{}");
        let line = String::from_utf8(line)
            .unwrap()
            .replacen("init 1 ", "init 2 ", 1);
        let e = p.raw_exchange(&line).unwrap_err();
        assert!(e.message.contains("reported an error"), "{name}: {e:?}");
        assert!(e.message.contains("version"), "{name}: {e:?}");
    }
}

#[test]
fn taking_shared_memory_that_was_not_offered_is_refused() {
    let plan = AgentPlan {
        program: PathBuf::from("python3"),
        args: vec![
            "-c".into(),
            "import sys\nfor l in sys.stdin: print('ready shm', flush=True)".into(),
        ],
        cwd: repo(),
        digest: String::new(),
        timeout_ms: 10_000,
        cpu_seconds: None,
        memory_mb: None,
        files: vec![],
        stamps: vec![],
        sandbox: Some(Default::default()),
    };
    let mut p = Process::spawn_with(&plan, false).unwrap();
    p.set_params("{}".into());
    let e = p
        .init(&AgentInit {
            n_states: 70,
            n_actions: 4,
            seed: 1,
            repetition: 0,
            gamma: None,
        })
        .unwrap_err();
    assert!(e.message.contains("no shared memory was offered"), "{e:?}");
    assert!(!p.healthy);
}
