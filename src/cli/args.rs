//! The command line's definition (clap's derive): the commands, their flags and every
//! `--help` text (the doc comments here are those texts, word for word), and the exit
//! codes told after them. What each command does is in [`super::commands`]. The argument
//! structs of the commands carry no doc comment: a command's text is its variant's.
// `reports/<suite name>/` in a `--help` text is a placeholder for the terminal, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use crate::suite::{self, LoadOptions};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// The exit codes and environment variables, after every command's `--help`.
pub const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  a grading check or a verification failed, or repetitions are missing
     from the cache (run --merge, status)
  2  invalid input or usage (the errors name the file, line and path)
  3  an internal or I/O failure
  4  run: the report was written, but a configuration failed (an external agent
     crashed, timed out or broke the protocol) and no grading check failed
  130, 143  interrupted by SIGINT or SIGTERM (previous outputs and finished cache entries kept)

Environment:
  RLSUITE_AGENT_PIN=off  do not pin each worker thread and its external agent process to
                         one CPU (pinning makes the agent protocol several times faster on
                         many machines; results never depend on it)
  RLSUITE_AGENT_SHM=off  do not offer external agents the shared-memory transport (they
                         then speak over the pipes only; results never depend on it)

External agents run sandboxed (Landlock and seccomp, on Linux): they read only their own
files and the system's, write only a scratch folder of their own, have no network and
start no processes; `sandbox:` of an agent loosens it, --require-sandbox insists on it.";

/// The most worker threads `--threads` accepts.
pub const MAX_THREADS: i64 = 1024;

/// Declarative, deterministic benchmarks for tabular reinforcement learning.
///
/// A suite file (YAML) declares environments, algorithms, hyperparameter grids,
/// repetitions and a seed; `rlsuite run` expands it, runs every repetition in parallel
/// with seeded generators, and writes results.json, curves.csv and Markdown and HTML
/// reports. The same file gives byte-identical results on any machine and thread count.
#[derive(Parser)]
#[command(name = "rlsuite", version, after_help = EXIT_CODES)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Args, Clone)]
pub struct SuiteArgs {
    /// Override a value of the suite, validated like the file: `repetitions=2` (every
    /// experiment), `defaults.timesteps=1000`, `experiments[1].algorithm.learning_rate=0.1`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Accept a suite that expands to an unusually large number of runs or steps.
    #[arg(long)]
    pub allow_large: bool,
    /// A folder of agents (a class's hand-ins: `*.py` files, or executables), one
    /// configuration each in every experiment of external agents; recorded as `--set`
    /// overrides of `grid.algorithm.command`.
    #[arg(long, value_name = "DIR")]
    pub agents: Option<PathBuf>,
    /// Fail before any work unless every external agent is confined in full by the
    /// sandbox on this kernel (Landlock ABI 6 and seccomp), and none has `sandbox: off`.
    #[arg(long)]
    pub require_sandbox: bool,
}

impl SuiteArgs {
    /// The load options of a suite file: the `--set` overrides, and those of `--agents DIR`.
    pub fn load(&self, suite_file: &str) -> crate::error::Result<LoadOptions> {
        let mut opts = LoadOptions {
            overrides: self.set.clone(),
            allow_large: self.allow_large,
        };
        if let Some(dir) = &self.agents {
            let more = suite::agent_folder::overrides(suite_file, dir, &opts)?;
            opts.overrides.extend(more);
        }
        Ok(opts)
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a suite and write its results and reports (default folder: reports/<suite name>/;
    /// with --agents DIR, reports/<suite name>-<DIR's name>/).
    #[command(after_help = EXIT_CODES)]
    Run(RunArgs),
    /// How many repetitions of each experiment the cache holds, and which shards miss some:
    /// exit 0 when complete, 1 when repetitions are missing.
    #[command(after_help = EXIT_CODES)]
    Status(StatusArgs),
    /// Manage the result cache.
    #[command(after_help = EXIT_CODES)]
    Cache {
        #[command(subcommand)]
        action: CacheCommand,
    },
    /// Check suite files against the schema and semantically; exit 0, or 2 with the errors.
    #[command(after_help = EXIT_CODES)]
    Validate(ValidateArgs),
    /// Print the JSON schema of suite files (committed as suites/schema.json).
    #[command(after_help = EXIT_CODES)]
    Schema,
    /// Show a suite's expanded runs without running them: labels, repetitions, total steps;
    /// or (--emit) a Slurm script or GNU parallel command line running it in shards.
    #[command(after_help = EXIT_CODES)]
    Plan(PlanArgs),
    /// Write a suite environment's exact model on stdout: Gymnasium's `P` table as JSON
    /// (`gymnasium-json`) or one line per outcome (`csv`:
    /// state,action,probability,next_state,reward,terminal), to check your own code against
    /// the model rlsuite uses.
    #[command(name = "export-model", after_help = EXIT_CODES)]
    ExportModel(ExportModelArgs),
    /// List environments, algorithms and policies with their parameters and defaults.
    #[command(after_help = EXIT_CODES)]
    List(ListArgs),
    /// The native reference agent (tabular Q-learning) speaking the agent protocol on stdin
    /// and stdout; a suite runs it as `command: ["{rlsuite}", native-agent]`.
    NativeAgent(NativeAgentArgs),
    /// Re-render the reports of an output folder from its results.json.
    #[command(after_help = EXIT_CODES)]
    Report(ReportArgs),
    /// Rerun a suite from scratch (no cache) and compare with committed results: exit 0 if
    /// identical, 1 with the list of differences if not.
    #[command(after_help = EXIT_CODES)]
    Verify(VerifyArgs),
}

impl Command {
    /// The suite file whose lines an error of this command is shown against.
    pub fn suite_file(&self) -> Option<&str> {
        match self {
            Command::Run(RunArgs { suite, .. })
            | Command::Plan(PlanArgs { suite, .. })
            | Command::ExportModel(ExportModelArgs { suite, .. })
            | Command::Verify(VerifyArgs { suite, .. }) => Some(suite),
            _ => None,
        }
    }
}

// The arguments of `rlsuite run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The suite file.
    pub suite: String,
    /// Output folder (default: reports/<suite name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS))]
    pub threads: Option<u32>,
    /// No progress output (the one summary line still goes to stderr).
    #[arg(long)]
    pub quiet: bool,
    /// Recompute everything, ignoring the cache in the output folder.
    #[arg(long)]
    pub fresh: bool,
    /// Folder of Tera templates overriding the built-in (and the suite's) templates.
    #[arg(long)]
    pub templates: Option<PathBuf>,
    /// Replace results in the output folder that came from another suite file or other
    /// `--set` overrides, or files of rlsuite's changed since it wrote them; write into
    /// a folder holding files rlsuite did not write (nothing of them is deleted or
    /// replaced, even with it).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub scale: ScaleArgs,
    #[command(flatten)]
    pub args: SuiteArgs,
}

// The arguments of `rlsuite status`.
#[derive(clap::Args)]
pub struct StatusArgs {
    /// The suite file.
    pub suite: String,
    /// The cache folder (default: <out>/.cache).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Output folder whose cache to look at (default: reports/<suite name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also report shards of an N-way division (shard runs' own marks are always read).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub shards: Option<u32>,
    #[command(flatten)]
    pub args: SuiteArgs,
}

// The arguments of `rlsuite validate`.
#[derive(clap::Args)]
pub struct ValidateArgs {
    /// Suite files.
    #[arg(required = true)]
    pub suites: Vec<String>,
    #[command(flatten)]
    pub args: SuiteArgs,
}

// The arguments of `rlsuite plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// The suite file.
    pub suite: String,
    /// Print a script instead: `slurm` (a job array and a dependent merge job) or
    /// `parallel` (a GNU parallel command line and the merge).
    #[arg(long, value_enum)]
    pub emit: Option<EmitKind>,
    /// Number of shards of --emit.
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub shards: u32,
    /// The cache folder the shards write into, shared by every machine (with --emit).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Output folder of the merge (with --emit; default: reports/<suite name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads of each shard (with --emit).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: u32,
    #[command(flatten)]
    pub args: SuiteArgs,
}

// The arguments of `rlsuite export-model`.
#[derive(clap::Args)]
pub struct ExportModelArgs {
    /// The suite file.
    pub suite: String,
    /// The environment's name in the suite (under `environments:`).
    #[arg(long, value_name = "NAME")]
    pub environment: String,
    /// The format.
    #[arg(long, value_enum, default_value = "gymnasium-json")]
    pub format: super::export::ModelFormat,
    #[command(flatten)]
    pub args: SuiteArgs,
}

// The arguments of `rlsuite list`.
#[derive(clap::Args)]
pub struct ListArgs {
    /// Print the docs book's reference chapter (Markdown tables) instead:
    /// `rlsuite list --markdown > docs/src/reference.md`.
    #[arg(long)]
    pub markdown: bool,
}

// The arguments of `rlsuite native-agent`.
#[derive(clap::Args)]
pub struct NativeAgentArgs {
    /// Stay on the pipes (do not take the shared-memory transport).
    #[arg(long)]
    pub pipes: bool,
}

// The arguments of `rlsuite report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// An output folder of `rlsuite run`.
    pub dir: PathBuf,
    /// Folder of Tera templates overriding the built-in ones.
    #[arg(long)]
    pub templates: Option<PathBuf>,
    /// Replace files of rlsuite's changed since it wrote them (a report.md edited by
    /// hand); files rlsuite did not write are never deleted or replaced.
    #[arg(long)]
    pub force: bool,
}

// The arguments of `rlsuite verify`.
#[derive(clap::Args)]
pub struct VerifyArgs {
    /// The suite file.
    pub suite: String,
    /// The folder holding the results to compare with (default: reports/<suite name>/;
    /// with --agents DIR, reports/<suite name>-<DIR's name>/).
    #[arg(long)]
    pub against: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS))]
    pub threads: Option<u32>,
    /// No progress output (the one summary line still goes to stderr).
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub args: SuiteArgs,
}

/// Where the cache lives and which part of the plan to compute.
#[derive(clap::Args, Clone)]
pub struct ScaleArgs {
    /// The cache folder (default: <out>/.cache); any folder, shared by shards on many machines.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Compute only shard I of N (0-based) into the cache and write no report; `slurm` takes
    /// I and N from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "I/N|slurm", conflicts_with = "merge")]
    pub shard: Option<String>,
    /// Merge N shards: compute nothing; fail (exit 1) naming every shard with repetitions
    /// missing from the cache, else write the report.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub merge: Option<u32>,
    /// With --merge: recompute K cache entries chosen at random among every entry the
    /// merged run reads (tuning repetitions, every adaptive batch, evaluation stages) and
    /// compare them with the cache's (a cache from elsewhere is input like any other);
    /// fail (exit 1) naming every configuration whose entries differ.
    #[arg(long, value_name = "K", requires = "merge", value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub verify_sample: Option<u32>,
}

#[derive(Subcommand)]
pub enum CacheCommand {
    /// Remove the entries no given suite refers to (and stale temporary files).
    Prune {
        /// The suites whose entries to keep.
        #[arg(required = true)]
        suites: Vec<String>,
        /// The cache folder (default: reports/<first suite's name>/.cache).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Only say what would be removed.
        #[arg(long)]
        dry_run: bool,
        #[command(flatten)]
        args: SuiteArgs,
    },
}

// The scripts of `rlsuite plan --emit`.
#[derive(clap::ValueEnum, Clone, Copy)]
pub enum EmitKind {
    Slurm,
    Parallel,
}
