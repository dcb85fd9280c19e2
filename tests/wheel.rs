//! The Python package (`pyproject.toml`, docs/src/install.md): the wheel maturin builds holds
//! the `rlsuite` command and the `rlsuite_agent` module and nothing else; installed into a
//! fresh virtual environment, the venv's `rlsuite`, found on `PATH` by name, runs an
//! external-agent suite confined by the sandbox, with an agent that imports the helper by
//! name from the venv's `python3`, reads the venv's site-packages and finds the installed
//! helper identical to the one rlsuite puts on its path.
//!
//! Needs maturin (`RLSUITE_MATURIN`, the path `.ci/run` installs it to, or `maturin` on
//! `PATH`) and a `python3` with `venv`; skipped, with a notice, without them (failing
//! instead when `RLSUITE_MATURIN` names a maturin that does not run). The wheel is built
//! from the dev profile `cargo test` has just built, so only the stripped binary is linked;
//! that link replaces `target/debug/rlsuite` (the same program, stripped) for a moment,
//! so no test that runs the binary shares this crate (test crates run one at a time).

use rlsuite::exec::agent::sandbox::{PYTHON_HELPER, confinement};
use rlsuite::suite::plan::SandboxPlan;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const VERSION: &str = env!("CARGO_PKG_VERSION");

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(cmd: &mut Command) -> Output {
    let shown = format!("{cmd:?}");
    let o = cmd
        .output()
        .unwrap_or_else(|e| panic!("{shown}: cannot start: {e}"));
    assert!(
        o.status.success(),
        "{shown}: {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

/// The maturin to build with, or why there is none (the test is then skipped).
fn maturin() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("RLSUITE_MATURIN") {
        let p = PathBuf::from(p);
        let ok = Command::new(&p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            ok,
            "RLSUITE_MATURIN={} does not run `--version`",
            p.display()
        );
        return Ok(p);
    }
    match Command::new("maturin").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(PathBuf::from("maturin")),
        _ => Err("no maturin (RLSUITE_MATURIN, or on PATH: pip install maturin)".into()),
    }
}

fn python_with_venv() -> Result<(), String> {
    match Command::new("python3")
        .args(["-c", "import venv, ensurepip"])
        .output()
    {
        Ok(o) if o.status.success() => Ok(()),
        _ => Err("no python3 with venv and ensurepip on PATH".into()),
    }
}

/// A student's agent: Q-learning on the helper imported by name, which first checks that
/// it runs in a virtual environment, that the rlsuite installed there can be read (its
/// dist-info and files in site-packages) and that the helper it imported is the same as
/// the installed one. Any of these failing ends the agent, and so fails the suite.
const AGENT: &str = r#"
import importlib.metadata
import random
import sys

import rlsuite_agent
from rlsuite_agent import Agent, argmax, run

if sys.prefix == sys.base_prefix:
    sys.exit(f"not in a virtual environment: {sys.executable}")
dist = importlib.metadata.distribution("rlsuite")
installed = [f for f in dist.files if str(f).replace("\\", "/") == "rlsuite_agent/__init__.py"]
if not installed:
    sys.exit(f"rlsuite {dist.version} installed no rlsuite_agent/__init__.py")
with open(rlsuite_agent.__file__, encoding="utf-8") as f:
    if installed[0].read_text(encoding="utf-8") != f.read():
        sys.exit(f"{rlsuite_agent.__file__} differs from rlsuite {dist.version}'s helper")


class QLearning(Agent):
    def __init__(self, n_states, n_actions, epsilon=0.1, learning_rate=0.5, gamma=1.0):
        super().__init__(n_states, n_actions)
        self.epsilon, self.learning_rate, self.gamma = epsilon, learning_rate, gamma
        self.Q = [[0.0] * n_actions for _ in range(n_states)]

    def select_action(self, state):
        if random.random() < self.epsilon:
            return random.randrange(self.n_actions)
        return argmax(self.Q[state])

    def update(self, state, action, reward, next_state, done):
        target = reward if done else reward + self.gamma * max(self.Q[next_state])
        self.Q[state][action] += self.learning_rate * (target - self.Q[state][action])


if __name__ == "__main__":
    run(QLearning)
"#;

/// Two repetitions of 20 000 steps. Reward -1 a step and 35 at the goal: a final mean
/// above 0 means episodes shorter than 36 steps, which a policy that has not learned the
/// way (an episode of hundreds of steps) does not reach; every one of 24 repetitions
/// under six other seeds ended between 0.15 and 0.66.
const SUITE: &str = "
name: wheel
seed: 7
environments:
  windy: { kind: windy_gridworld }
defaults: { environment: windy, timesteps: 20000, repetitions: 2 }
experiments:
  - id: installed
    algorithm:
      kind: external
      command: [python3, agent.py]
      params: { epsilon: 0.1, learning_rate: 0.5 }
checks:
  - name: the agent learns to reach the goal
    experiment: installed
    metric: final_mean
    above: 0.0
";

#[test]
fn the_wheel_installs_the_command_and_the_helper_and_runs_a_confined_python_agent() {
    let maturin = match maturin().and_then(|m| python_with_venv().map(|()| m)) {
        Ok(m) => m,
        Err(why) => {
            println!("wheel test skipped: {why}");
            return;
        }
    };
    let d = tempfile::tempdir().unwrap();
    let dist = d.path().join("dist");

    // The wheel, from the profile `cargo test` built.
    run(Command::new(&maturin)
        .current_dir(repo())
        .args(["build", "--profile", "dev", "--out"])
        .arg(&dist));
    let wheels: Vec<PathBuf> = std::fs::read_dir(&dist)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(wheels.len(), 1, "{wheels:?}");
    let wheel = &wheels[0];
    let name = wheel.file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with(&format!("rlsuite-{VERSION}-py3-none-")) && name.ends_with(".whl"),
        "the wheel's name carries Cargo.toml's version {VERSION}: {name}"
    );

    // A fresh virtual environment, the wheel installed with no index.
    let venv = d.path().join("venv");
    run(Command::new("python3").args(["-m", "venv"]).arg(&venv));
    let bin = venv.join("bin");
    run(Command::new(bin.join("python"))
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-index",
            "--disable-pip-version-check",
        ])
        .arg(wheel));

    // What the wheel holds: the command and the helper, and its metadata.
    let listing = text(&run(Command::new(bin.join("python"))
        .args([
            "-c",
            "import sys, zipfile; print('\\n'.join(sorted(zipfile.ZipFile(sys.argv[1]).namelist())))",
        ])
        .arg(wheel)));
    let payload: Vec<&str> = listing
        .lines()
        .filter(|l| !l.starts_with(&format!("rlsuite-{VERSION}.dist-info/")))
        .collect();
    assert_eq!(
        payload,
        [
            format!("rlsuite-{VERSION}.data/scripts/rlsuite").as_str(),
            "rlsuite_agent/__init__.py"
        ],
        "{listing}"
    );

    // Installed: the command on the venv's PATH, the module importable from anywhere
    // (isolated mode, another folder: no sys.path line, no copy), the same helper as the
    // binary's, the version from Cargo.toml.
    let shown = text(&run(Command::new(bin.join("rlsuite")).arg("--version")));
    assert_eq!(shown, format!("rlsuite {VERSION}"));
    let imported = text(&run(Command::new(bin.join("python"))
        .current_dir(d.path())
        .env_remove("PYTHONPATH")
        .args([
            "-I",
            "-c",
            "import importlib.metadata as m, rlsuite_agent\n\
             from rlsuite_agent import Agent, run\n\
             print(rlsuite_agent.__file__)\nprint(m.version('rlsuite'))",
        ])));
    let mut lines = imported.lines();
    let file = PathBuf::from(lines.next().unwrap());
    assert!(
        file.starts_with(&venv) && file.ends_with("site-packages/rlsuite_agent/__init__.py"),
        "{imported}"
    );
    assert_eq!(lines.next(), Some(VERSION));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), PYTHON_HELPER);

    // The venv's rlsuite, by name on PATH (as after `source venv/bin/activate`), runs a
    // suite whose agent is `python3 agent.py`: the venv's interpreter, confined.
    let class = d.path().join("class");
    std::fs::create_dir(&class).unwrap();
    std::fs::write(class.join("agent.py"), AGENT).unwrap();
    std::fs::write(class.join("suite.yaml"), SUITE).unwrap();
    let path = std::env::join_paths(std::iter::once(bin.clone()).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    // What this kernel enforces of the default policy (`full` on Linux 6.12 or later).
    let expected = confinement(Some(&SandboxPlan::default())).level;
    let full = expected == "full";
    let mut cmd = Command::new("rlsuite");
    cmd.current_dir(&class)
        .env("PATH", &path)
        .env("VIRTUAL_ENV", &venv)
        .env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME")
        .args(["run", "suite.yaml", "--out", "out", "--quiet"]);
    if full {
        cmd.arg("--require-sandbox");
    }
    let o = run(&mut cmd);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("checks: 1 of 1 passed"), "{stderr}");
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(class.join("out/results.json")).unwrap()).unwrap();
    let c = &results["experiments"][0]["configs"][0];
    assert!(c.get("failure").is_none(), "{c}");
    assert_eq!(results["rlsuite_version"], VERSION);
    assert_eq!(c["sandbox"]["level"], expected.as_str(), "{c}");
    if !full {
        println!("wheel test: this kernel confines agents only in part ({expected})");
    }

    // Nothing of the source tree is read at run time: the report's templates and the
    // Python helper are in the binary.
    let binary = std::fs::read(bin.join("rlsuite")).unwrap();
    for dir in ["templates", "python"] {
        let needle = repo().join(dir);
        let needle = needle.to_string_lossy();
        assert!(
            !binary.windows(needle.len()).any(|w| w == needle.as_bytes()),
            "the installed binary names {needle}"
        );
    }
    assert!(Path::new(&class.join("out/report.html")).is_file());
}

/// Without maturin, what keeps the package in step with the crate: `[project]` names no
/// version of its own (maturin takes Cargo.toml's), the helper module is the file the
/// binary embeds, and `.ci/run` installs the maturin the build backend asks for.
#[test]
fn the_package_takes_its_version_and_helper_from_the_crate() {
    let pyproject = std::fs::read_to_string(repo().join("pyproject.toml")).unwrap();
    let project: Vec<&str> = pyproject
        .lines()
        .skip_while(|l| l.trim() != "[project]")
        .skip(1)
        .take_while(|l| !l.starts_with('['))
        .collect();
    assert!(
        project
            .iter()
            .any(|l| l.starts_with("dynamic = ") && l.contains("\"version\"")),
        "{project:?}"
    );
    assert!(
        !project.iter().any(|l| l.starts_with("version")),
        "{project:?}"
    );
    for line in [
        "bindings = \"bin\"",
        "python-source = \"python\"",
        "module-name = \"rlsuite_agent\"",
    ] {
        assert!(
            pyproject.lines().any(|l| l == line),
            "pyproject.toml lacks {line}"
        );
    }
    let module = repo().join("python/rlsuite_agent/__init__.py");
    assert_eq!(std::fs::read_to_string(module).unwrap(), PYTHON_HELPER);
    let requires = pyproject
        .lines()
        .find_map(|l| l.strip_prefix("requires = [\"")?.strip_suffix("\"]"))
        .expect("pyproject.toml's build-system requires one package");
    let ci = std::fs::read_to_string(repo().join(".ci/run")).unwrap();
    assert!(
        ci.contains(&format!("'{requires}'")),
        ".ci/run installs another maturin than {requires}"
    );
}
