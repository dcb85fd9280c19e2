//! The expanded suite: every configuration resolved, labelled, identified, ready to run.
//!
//! A [`Plan`] is plain data produced by [`crate::suite::load_plan`] and consumed by the
//! runner, the analysis and the report. Nothing downstream reads the YAML again.

use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::EnvSpec;
use crate::run::policy::PolicySpec;
use crate::suite::model::{CheckSpec, FigureSpec, ReportOptions, Smoothing};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Identity and provenance of the suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteMeta {
    pub name: String,
    pub title: String,
    pub description: String,
    pub seed: u64,
    /// SHA-256 of the suite file's bytes, hex.
    pub digest: String,
    /// The suite file as the user named it (relative paths stay relative).
    pub file: String,
    /// The `--set` overrides applied, in order.
    pub overrides: Vec<String>,
    /// Notes for the console about the loading (a `--set` that replaced a sweep), shown
    /// by the commands before their work; never in an output.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// The whole expanded suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub suite: SuiteMeta,
    pub report: ReportOptions,
    pub experiments: Vec<PlannedExperiment>,
    pub checks: Vec<CheckSpec>,
}

/// One experiment with its expanded configurations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedExperiment {
    pub id: String,
    pub title: String,
    pub description: String,
    /// Parameter paths that vary across configurations, in grid order.
    pub swept: Vec<String>,
    /// Parameters shared by every configuration (path -> value).
    pub fixed: BTreeMap<String, serde_json::Value>,
    pub figures: Vec<FigureSpec>,
    /// The suite's `default_figure` (see `ExperimentDef`): whether the default figure
    /// comes before `figures`; unset, it does unless one of them plots curves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default_figure: Option<bool>,
    pub smoothing: Smoothing,
    /// Events recorded in every learning repetition (each a curve).
    #[serde(default)]
    pub indicators: Vec<crate::run::indicator::IndicatorSpec>,
    pub configs: Vec<RunConfig>,
    /// The evaluation stage (tune, then evaluate), when the experiment asks for one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluate: Option<crate::suite::model::EvaluateSpec>,
    /// Repetitions decided by the evidence: every learning configuration's `repetitions`
    /// is the spec's `max`, of which the executor runs as many as the tests ask for
    /// ([`crate::exec::adaptive`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<crate::suite::model::AdaptiveSpec>,
    /// Prediction experiments: the episodes whose RMS errors `rms_error_mean` averages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_episodes: Option<[u64; 2]>,
}

/// One configuration: everything that determines its numbers, plus its labels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Stable id: derived from the canonical parameters (not from the position in the grid).
    pub id: String,
    /// Readable label, e.g. `q_learning, epsilon_greedy epsilon=0.05, alpha=0.2`.
    pub label: String,
    /// Every parameter flattened to dotted paths (`algorithm.learning_rate`, ...).
    pub params: BTreeMap<String, serde_json::Value>,
    /// The environment's name in the suite.
    pub environment_name: String,
    pub environment: EnvSpec,
    pub algorithm: AlgorithmSpec,
    pub policy: Option<PolicySpec>,
    pub budget: Budget,
    pub repetitions: u32,
    /// The canonical string the run seeds and cache keys are derived from (excludes the
    /// repetition count, so 2 repetitions are the first 2 of 50).
    pub canonical: String,
    /// An external agent's process, resolved (absent for built-in algorithms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<AgentPlan>,
    /// Notes about the configuration shown in the report (e.g. an ignored inherited policy).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Which stage the repetitions belong to: tuning (the experiment's own) or the
    /// evaluation of the selected configuration on fresh seeds.
    #[serde(default, skip_serializing_if = "Stage::is_tuning")]
    pub stage: Stage,
}

/// The stage of an experiment a configuration's repetitions belong to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// The experiment's configurations on their own repetitions (selection happens here).
    #[default]
    Tuning,
    /// The selected configuration on fresh repetitions ([`crate::suite::seed::derive_evaluation`]).
    Evaluation,
}

impl Stage {
    pub fn is_tuning(&self) -> bool {
        *self == Stage::Tuning
    }
}

impl RunConfig {
    /// What identifies the configuration's numbers for the cache: the canonical
    /// parameters, plus the digest of an external agent's files and of a model file.
    pub fn cache_identity(&self) -> std::borrow::Cow<'_, str> {
        let base: std::borrow::Cow<'_, str> = match &self.agent {
            Some(a) => format!(
                "{}\nagent={}{}",
                self.canonical,
                a.digest,
                a.sandbox_identity()
            )
            .into(),
            None => self.canonical.as_str().into(),
        };
        // A model read from a file: its content, so editing the file recomputes.
        let base = match self.environment.model_digest() {
            Some(d) => format!("{base}\nmodel={d}").into(),
            None => base,
        };
        match self.stage {
            Stage::Tuning => base,
            // Evaluation repetitions have their own seeds, so their own entries.
            Stage::Evaluation => format!("{base}\nstage=evaluation").into(),
        }
    }

    /// The 16 seed bytes of repetition `rep`: tuning repetitions from
    /// [`crate::suite::seed::derive`], evaluation ones from
    /// [`crate::suite::seed::derive_evaluation`] (a different tag, so disjoint).
    pub fn seed(&self, suite_seed: u64, experiment_id: &str, rep: u32) -> [u8; 16] {
        match self.stage {
            Stage::Tuning => {
                crate::suite::seed::derive(suite_seed, experiment_id, &self.canonical, rep)
            }
            Stage::Evaluation => crate::suite::seed::derive_evaluation(
                suite_seed,
                experiment_id,
                &self.canonical,
                rep,
            ),
        }
    }
}

/// How to start an external agent: the command with its file arguments resolved
/// against the suite's folder. Never written to results (it holds absolute paths).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct AgentPlan {
    /// The program (resolved when it names a file, else looked up on `PATH`).
    pub program: std::path::PathBuf,
    /// The arguments, file arguments resolved.
    pub args: Vec<String>,
    /// The working directory: the suite file's folder.
    pub cwd: std::path::PathBuf,
    /// SHA-256 of the agent's files (command files and `files`), hex; part of the cache key.
    pub digest: String,
    /// Per-answer timeout in milliseconds.
    pub timeout_ms: u64,
    pub cpu_seconds: Option<u64>,
    pub memory_mb: Option<u64>,
    /// Every file the agent's command and `files` name, resolved (what it may read).
    #[serde(default)]
    pub files: Vec<std::path::PathBuf>,
    /// What each of `files` held when it was hashed, to tell whether it changed while it
    /// ran (a repetition of a changed agent is never stored under the old digest).
    #[serde(default)]
    pub stamps: Vec<FileStamp>,
    /// How the process is confined; `None`: `sandbox: off`.
    #[serde(default)]
    pub sandbox: Option<SandboxPlan>,
}

impl AgentPlan {
    /// The sandbox policy's part of the cache identity: results computed under one
    /// policy are never served for another.
    fn sandbox_identity(&self) -> String {
        match &self.sandbox {
            None => "\nsandbox=off".into(),
            Some(s) => format!(
                "\nsandbox=on network={} children={} read={:?}",
                s.network, s.children, s.read
            ),
        }
    }
}

/// One agent file as it was hashed: its digest, and its length and modification time.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FileStamp {
    pub digest: [u8; 32],
    pub len: u64,
    /// Modification time in nanoseconds since the epoch (0 where unknown).
    pub modified_ns: u128,
}

impl FileStamp {
    /// The length and modification time of `path` now, with `digest`.
    pub fn of(path: &std::path::Path, digest: [u8; 32]) -> FileStamp {
        let meta = std::fs::symlink_metadata(path).ok();
        FileStamp {
            digest,
            len: meta.as_ref().map_or(0, |m| m.len()),
            modified_ns: meta
                .and_then(|m| m.modified().ok())
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos()),
        }
    }
}

/// An agent's sandbox policy with its paths resolved (`sandbox:` of an external agent).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SandboxPlan {
    /// More paths the agent may read.
    pub read: Vec<std::path::PathBuf>,
    pub network: bool,
    pub children: bool,
    /// Fail before any work unless the kernel enforces the whole policy.
    pub require: bool,
}

/// How an agent process was confined, as recorded in results and the report.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Confinement {
    /// `full` (every part of the policy enforced), `partial` or `none`.
    pub level: String,
    /// What the policy allows beyond the default (`network`, `children`, `read`), or
    /// `off` for `sandbox: off`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loosened: Vec<String>,
    /// What the kernel could not enforce, in words.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing: Vec<String>,
}
