//! An external agent: a program of the user's that speaks the agent protocol
//! (`docs/src/agent-protocol.md`) and chooses its own actions. rlsuite owns the environment,
//! the episode loop, the budget, truncation and the recording ([`crate::run::agent`]);
//! the process side (spawning, the line protocol, timeouts) lives in
//! `crate::exec::agent`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Parameters of an external agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExternalParams {
    /// The program and its arguments, e.g. `[python3, agents/q_learning.py]`. Paths are
    /// relative to the suite file; every argument naming a file is hashed into the cache
    /// key, so editing the agent recomputes. The program `{rlsuite}` is the running
    /// rlsuite executable (`["{rlsuite}", native-agent]`: the native reference agent).
    pub command: Vec<String>,
    /// Free-form parameters (numbers, strings, booleans) passed to the agent verbatim.
    #[serde(default)]
    pub params: BTreeMap<String, serde_json::Value>,
    /// Extra files the agent depends on (relative to the suite file), hashed into the
    /// cache key with the files of `command`.
    #[serde(default)]
    pub files: Vec<String>,
    /// Seconds the agent may take to answer one message (default 10).
    #[serde(default = "default_timeout")]
    pub timeout: f64,
    /// Discount passed to the agent (it may ignore it).
    #[serde(default)]
    pub gamma: Option<f64>,
    /// CPU-time limit of the agent process in seconds (setrlimit RLIMIT_CPU).
    #[serde(default)]
    pub cpu_seconds: Option<u64>,
    /// Address-space limit of the agent process in MiB (setrlimit RLIMIT_AS).
    #[serde(default)]
    pub memory_mb: Option<u64>,
    /// How the agent process is confined (on by default: it reads only its own files and
    /// the system's, writes only a scratch folder of its own, has no network and starts
    /// no processes). `off`, or a mapping that loosens or requires it.
    #[serde(default, skip_serializing_if = "Sandbox::is_default")]
    pub sandbox: Sandbox,
}

/// `sandbox:` of an external agent: `on` (the default), `off`, or a policy.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Sandbox {
    /// `on` or `off`.
    Switch(SandboxSwitch),
    /// The default confinement, loosened or required.
    Policy(SandboxPolicy),
}

/// `sandbox: on` (the default confinement) or `sandbox: off` (none at all).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SandboxSwitch {
    On,
    Off,
}

/// The default confinement, loosened where an agent needs more, or required in full.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SandboxPolicy {
    /// More files or folders the agent may read (relative to the suite file), e.g. a
    /// data set or a virtual environment outside the usual places.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub read: Vec<String>,
    /// Allow network connections (TCP, UDP and every other socket).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub network: bool,
    /// Allow child processes (a shell wrapper that does not `exec`, `subprocess`). They
    /// stay in the agent's process group, which rlsuite kills when the agent ends.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub children: bool,
    /// Fail before any work where the kernel cannot enforce the whole policy (as
    /// `--require-sandbox` does for every agent).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub require: bool,
}

impl Default for Sandbox {
    fn default() -> Sandbox {
        Sandbox::Switch(SandboxSwitch::On)
    }
}

impl Sandbox {
    fn is_default(&self) -> bool {
        matches!(self, Sandbox::Switch(SandboxSwitch::On))
            || matches!(self, Sandbox::Policy(p) if *p == SandboxPolicy::default())
    }

    /// The extra readable paths as written.
    pub fn read_paths(&self) -> &[String] {
        match self {
            Sandbox::Policy(p) => &p.read,
            Sandbox::Switch(_) => &[],
        }
    }

    /// The policy, or `None` for `sandbox: off`.
    pub fn policy(&self) -> Option<SandboxPolicy> {
        match self {
            Sandbox::Switch(SandboxSwitch::On) => Some(SandboxPolicy::default()),
            Sandbox::Switch(SandboxSwitch::Off) => None,
            Sandbox::Policy(p) => Some(p.clone()),
        }
    }
}

fn default_timeout() -> f64 {
    10.0
}

/// Settings of an external agent that do not change its numbers; they are kept out of
/// the configuration's canonical parameters (and so out of its seed and cache key).
pub const OPERATIONAL: [&str; 5] = [
    "algorithm.timeout",
    "algorithm.files",
    "algorithm.cpu_seconds",
    "algorithm.memory_mb",
    "algorithm.sandbox",
];

impl ExternalParams {
    /// Semantic problems: `(path relative to the spec, message)`.
    pub fn problems(&self, out: &mut Vec<(String, String)>) {
        if self.command.is_empty() || self.command[0].is_empty() {
            out.push((
                "command".into(),
                "expected a program and its arguments, e.g. [python3, agents/my_agent.py]; found an empty command".into(),
            ));
        }
        if !(self.timeout > 0.0 && self.timeout <= 86_400.0) {
            out.push((
                "timeout".into(),
                format!("must be in (0, 86400] seconds, found {}", self.timeout),
            ));
        }
        if let Some(g) = self.gamma
            && !(0.0..=1.0).contains(&g)
        {
            out.push(("gamma".into(), format!("must be in [0, 1], found {g}")));
        }
        for (k, v) in &self.params {
            if v.is_object() || v.is_array() || v.is_null() {
                out.push((
                    format!("params.{k}"),
                    format!("expected a number, a string or a boolean, found {v}"),
                ));
            } else if k.is_empty() || k.chars().any(char::is_whitespace) {
                out.push((
                    format!("params.{k}"),
                    "parameter names may not be empty or contain spaces".into(),
                ));
            }
        }
        if self.memory_mb == Some(0) || self.cpu_seconds == Some(0) {
            out.push((
                if self.memory_mb == Some(0) {
                    "memory_mb"
                } else {
                    "cpu_seconds"
                }
                .into(),
                "a resource limit must be at least 1".into(),
            ));
        }
    }

    /// The agent's name (see [`agent_name`]).
    pub fn agent_name(&self) -> String {
        agent_name(&self.command)
    }
}

/// An agent's name from its command: the file name of the first argument that names a
/// script (has an extension) followed by the arguments after it, else the file name of
/// the program: `[python3, agents/q_learning.py]` is `q_learning.py`.
pub fn agent_name(command: &[String]) -> String {
    // `{rlsuite}` (the running rlsuite executable) is named `rlsuite`.
    let base = |s: &str| {
        s.rsplit('/')
            .next()
            .unwrap_or(s)
            .trim_matches(['{', '}'])
            .to_string()
    };
    let script = command
        .iter()
        .enumerate()
        .skip(1)
        .find(|(_, a)| !a.starts_with('-') && a.contains('.'))
        .map_or(0, |(i, _)| i);
    let mut name = command.get(script).map(|s| base(s)).unwrap_or_default();
    for a in command.iter().skip(script + 1) {
        name.push(' ');
        name.push_str(a);
    }
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(words: &[&str]) -> Vec<String> {
        words.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn agents_are_named_by_their_script_and_its_arguments() {
        assert_eq!(
            agent_name(&cmd(&["python3", "../agents/q_learning.py"])),
            "q_learning.py"
        );
        assert_eq!(
            agent_name(&cmd(&["python3", "-u", "alice/agent.py", "fast"])),
            "agent.py fast"
        );
        assert_eq!(
            agent_name(&cmd(&["../target/release/native_agent"])),
            "native_agent"
        );
        assert_eq!(
            agent_name(&cmd(&["{rlsuite}", "native-agent"])),
            "rlsuite native-agent"
        );
    }

    #[test]
    fn problems_are_found() {
        let mut p: ExternalParams = serde_json::from_value(serde_json::json!({
            "command": [],
            "timeout": 0.0,
            "gamma": 2.0,
            "params": {"nested": {"a": 1}, "ok": 0.1},
            "memory_mb": 0
        }))
        .unwrap();
        let mut out = Vec::new();
        p.problems(&mut out);
        let fields: Vec<&str> = out.iter().map(|(f, _)| f.as_str()).collect();
        assert_eq!(
            fields,
            ["command", "timeout", "gamma", "params.nested", "memory_mb"]
        );
        p.command = vec!["python3".into()];
        p.timeout = 10.0;
        p.gamma = None;
        p.params.remove("nested");
        p.memory_mb = None;
        out.clear();
        p.problems(&mut out);
        assert!(out.is_empty(), "{out:?}");
    }
}
