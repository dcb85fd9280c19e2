//! The `rlsuite` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use rlsuite::cli::guard;
use rlsuite::error::{EXIT_CHECK_FAILED, EXIT_INVALID, EXIT_OK, Error};
use rlsuite::exec::cache::Cache;
use rlsuite::exec::emit::Emit;
use rlsuite::exec::executor::{self, Progress, RunOptions};
use rlsuite::exec::shard::Shard;
use rlsuite::exec::status;
use rlsuite::suite::{self, LoadOptions};
use std::path::PathBuf;
use std::process::ExitCode;

const EXIT_CODES: &str = "\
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
const MAX_THREADS: i64 = 1024;

/// Declarative, deterministic benchmarks for tabular reinforcement learning.
///
/// A suite file (YAML) declares environments, algorithms, hyperparameter grids,
/// repetitions and a seed; `rlsuite run` expands it, runs every repetition in parallel
/// with seeded generators, and writes results.json, curves.csv and Markdown and HTML
/// reports. The same file gives byte-identical results on any machine and thread count.
#[derive(Parser)]
#[command(name = "rlsuite", version, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct SuiteArgs {
    /// Override a value of the suite, validated like the file: `repetitions=2` (every
    /// experiment), `defaults.timesteps=1000`, `experiments[1].algorithm.learning_rate=0.1`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Accept a suite that expands to an unusually large number of runs or steps.
    #[arg(long)]
    allow_large: bool,
    /// A folder of agents (a class's hand-ins: `*.py` files, or executables), one
    /// configuration each in every experiment of external agents; recorded as `--set`
    /// overrides of `grid.algorithm.command`.
    #[arg(long, value_name = "DIR")]
    agents: Option<PathBuf>,
    /// Fail before any work unless every external agent is confined in full by the
    /// sandbox on this kernel (Landlock ABI 6 and seccomp), and none has `sandbox: off`.
    #[arg(long)]
    require_sandbox: bool,
}

impl SuiteArgs {
    fn load(&self, suite_file: &str) -> rlsuite::error::Result<LoadOptions> {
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
enum Command {
    /// Run a suite and write its results and reports (default folder: reports/<suite name>/;
    /// with --agents DIR, reports/<suite name>-<DIR's name>/).
    #[command(after_help = EXIT_CODES)]
    Run {
        /// The suite file.
        suite: String,
        /// Output folder (default: reports/<suite name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: one per core). Results do not depend on it.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS))]
        threads: Option<u32>,
        /// No progress output (the one summary line still goes to stderr).
        #[arg(long)]
        quiet: bool,
        /// Recompute everything, ignoring the cache in the output folder.
        #[arg(long)]
        fresh: bool,
        /// Folder of Tera templates overriding the built-in (and the suite's) templates.
        #[arg(long)]
        templates: Option<PathBuf>,
        /// Replace results in the output folder that came from another suite file or other
        /// `--set` overrides, or files of rlsuite's changed since it wrote them; write into
        /// a folder holding files rlsuite did not write (nothing of them is deleted or
        /// replaced, even with it).
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        scale: ScaleArgs,
        #[command(flatten)]
        args: SuiteArgs,
    },
    /// How many repetitions of each experiment the cache holds, and which shards miss some:
    /// exit 0 when complete, 1 when repetitions are missing.
    #[command(after_help = EXIT_CODES)]
    Status {
        /// The suite file.
        suite: String,
        /// The cache folder (default: <out>/.cache).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Output folder whose cache to look at (default: reports/<suite name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also report shards of an N-way division (shard runs' own marks are always read).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
        shards: Option<u32>,
        #[command(flatten)]
        args: SuiteArgs,
    },
    /// Manage the result cache.
    #[command(after_help = EXIT_CODES)]
    Cache {
        #[command(subcommand)]
        action: CacheCommand,
    },
    /// Check suite files against the schema and semantically; exit 0, or 2 with the errors.
    #[command(after_help = EXIT_CODES)]
    Validate {
        /// Suite files.
        #[arg(required = true)]
        suites: Vec<String>,
        #[command(flatten)]
        args: SuiteArgs,
    },
    /// Print the JSON schema of suite files (committed as suites/schema.json).
    #[command(after_help = EXIT_CODES)]
    Schema,
    /// Show a suite's expanded runs without running them: labels, repetitions, total steps;
    /// or (--emit) a Slurm script or GNU parallel command line running it in shards.
    #[command(after_help = EXIT_CODES)]
    Plan {
        /// The suite file.
        suite: String,
        /// Print a script instead: `slurm` (a job array and a dependent merge job) or
        /// `parallel` (a GNU parallel command line and the merge).
        #[arg(long, value_enum)]
        emit: Option<EmitKind>,
        /// Number of shards of --emit.
        #[arg(long, value_name = "N", default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=100_000))]
        shards: u32,
        /// The cache folder the shards write into, shared by every machine (with --emit).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Output folder of the merge (with --emit; default: reports/<suite name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads of each shard (with --emit).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: u32,
        #[command(flatten)]
        args: SuiteArgs,
    },
    /// Write a suite environment's exact model on stdout: Gymnasium's `P` table as JSON
    /// (`gymnasium-json`) or one line per outcome (`csv`:
    /// state,action,probability,next_state,reward,terminal), to check your own code against
    /// the model rlsuite uses.
    #[command(name = "export-model", after_help = EXIT_CODES)]
    ExportModel {
        /// The suite file.
        suite: String,
        /// The environment's name in the suite (under `environments:`).
        #[arg(long, value_name = "NAME")]
        environment: String,
        /// The format.
        #[arg(long, value_enum, default_value = "gymnasium-json")]
        format: rlsuite::cli::export::ModelFormat,
        #[command(flatten)]
        args: SuiteArgs,
    },
    /// List environments, algorithms and policies with their parameters and defaults.
    #[command(after_help = EXIT_CODES)]
    List {
        /// Print the docs book's reference chapter (Markdown tables) instead:
        /// `rlsuite list --markdown > docs/src/reference.md`.
        #[arg(long)]
        markdown: bool,
    },
    /// The native reference agent (tabular Q-learning) speaking the agent protocol on stdin
    /// and stdout; a suite runs it as `command: ["{rlsuite}", native-agent]`.
    NativeAgent {
        /// Stay on the pipes (do not take the shared-memory transport).
        #[arg(long)]
        pipes: bool,
    },
    /// Re-render the reports of an output folder from its results.json.
    #[command(after_help = EXIT_CODES)]
    Report {
        /// An output folder of `rlsuite run`.
        dir: PathBuf,
        /// Folder of Tera templates overriding the built-in ones.
        #[arg(long)]
        templates: Option<PathBuf>,
        /// Replace files of rlsuite's changed since it wrote them (a report.md edited by
        /// hand); files rlsuite did not write are never deleted or replaced.
        #[arg(long)]
        force: bool,
    },
    /// Rerun a suite from scratch (no cache) and compare with committed results: exit 0 if
    /// identical, 1 with the list of differences if not.
    #[command(after_help = EXIT_CODES)]
    Verify {
        /// The suite file.
        suite: String,
        /// The folder holding the results to compare with (default: reports/<suite name>/;
        /// with --agents DIR, reports/<suite name>-<DIR's name>/).
        #[arg(long)]
        against: Option<PathBuf>,
        /// Worker threads (default: one per core).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS))]
        threads: Option<u32>,
        /// No progress output (the one summary line still goes to stderr).
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        args: SuiteArgs,
    },
}

/// Where the cache lives and which part of the plan to compute.
#[derive(clap::Args, Clone)]
struct ScaleArgs {
    /// The cache folder (default: <out>/.cache); any folder, shared by shards on many machines.
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Compute only shard I of N (0-based) into the cache and write no report; `slurm` takes
    /// I and N from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "I/N|slurm", conflicts_with = "merge")]
    shard: Option<String>,
    /// Merge N shards: compute nothing; fail (exit 1) naming every shard with repetitions
    /// missing from the cache, else write the report.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    merge: Option<u32>,
    /// With --merge: recompute K cache entries chosen at random and compare them with the
    /// cache's (a cache from elsewhere is input like any other); fail (exit 1) naming
    /// every configuration whose entries differ.
    #[arg(long, value_name = "K", requires = "merge", value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    verify_sample: Option<u32>,
}

#[derive(Subcommand)]
enum CacheCommand {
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

#[derive(clap::ValueEnum, Clone, Copy)]
enum EmitKind {
    Slurm,
    Parallel,
}

fn main() -> ExitCode {
    // Orphans of agent processes come to rlsuite, which kills them (exec::agent::reap).
    rlsuite::exec::agent::reap::become_subreaper();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() {
                EXIT_INVALID
            } else {
                EXIT_OK
            };
            let _ = e.print();
            return ExitCode::from(code as u8);
        }
    };
    let suite_file = match &cli.command {
        Command::Run { suite, .. }
        | Command::Plan { suite, .. }
        | Command::ExportModel { suite, .. }
        | Command::Verify { suite, .. } => Some(suite.clone()),
        _ => None,
    };
    match dispatch(cli.command) {
        Ok(code) => ExitCode::from(code as u8),
        Err(e) => {
            eprintln!("{}", render(&e, suite_file.as_deref()));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// An error as printed: located problems of the suite file show its line with a caret;
/// control characters and bidirectional overrides (in a quoted line, a file name) are
/// written as visible escapes.
fn render(e: &Error, suite_file: Option<&str>) -> String {
    // Only a located error needs the text, and only a file of reasonable size is read again.
    let located = matches!(e, Error::Invalid(ds) if ds.iter().any(|d| d.line.is_some()));
    let source = suite_file.filter(|_| located).and_then(|f| {
        let bytes = suite::file::read(std::path::Path::new(f), 4 << 20).ok()?;
        Some((suite::display_path(f), String::from_utf8(bytes).ok()?))
    });
    rlsuite::text::visible(&e.render(source.as_slice()), true).into_owned()
}

/// Load a suite and tell its notes on stderr (`note: --set ... replaces the sweep ...`).
fn load_plan_noted(file: &str, opts: &suite::LoadOptions) -> Result<suite::plan::Plan, Error> {
    let plan = suite::load_plan(file, opts)?;
    for n in &plan.suite.notes {
        eprintln!("note: {}", rlsuite::text::visible(n, true));
    }
    Ok(plan)
}

fn dispatch(command: Command) -> Result<i32, Error> {
    match command {
        Command::Schema => {
            print!("{}", suite::schema::suite_schema_text());
            Ok(EXIT_OK)
        }
        Command::ExportModel {
            suite: s,
            environment,
            format,
            args,
        } => {
            let plan = load_plan_noted(&s, &args.load(&s)?)?;
            print!(
                "{}",
                rlsuite::cli::export::export_model(&plan, &environment, format)?
            );
            Ok(EXIT_OK)
        }
        Command::List { markdown } => {
            if markdown {
                print!("{}", rlsuite::cli::reference::list_markdown());
            } else {
                print!("{}", rlsuite::cli::list_text());
            }
            Ok(EXIT_OK)
        }
        Command::NativeAgent { pipes } => {
            rlsuite::native_agent::serve(pipes);
            Ok(EXIT_OK)
        }
        Command::Validate { suites, args } => {
            let mut failed = false;
            for s in &suites {
                match args
                    .load(s)
                    .and_then(|o| load_plan_noted(s, &o))
                    .and_then(|p| {
                        rlsuite::exec::agent::sandbox::require(&p, args.require_sandbox).map(|_| p)
                    }) {
                    Ok(plan) => {
                        let (runs, steps) = plan.size();
                        println!(
                            "{s}: ok ({} experiments, {runs} runs, {} environment steps)",
                            plan.experiments.len(),
                            rlsuite::cli::group(steps)
                        );
                    }
                    Err(e @ (Error::Invalid(_) | Error::Usage(_))) => {
                        eprintln!("{}", render(&e, Some(s)));
                        failed = true;
                    }
                    Err(e) => return Err(e),
                }
            }
            Ok(if failed { EXIT_INVALID } else { EXIT_OK })
        }
        Command::Plan {
            suite: s,
            emit,
            shards,
            cache,
            out,
            threads,
            args,
        } => {
            let plan = load_plan_noted(&s, &args.load(&s)?)?;
            let Some(kind) = emit else {
                print!("{}", rlsuite::cli::plan_text(&plan));
                return Ok(EXIT_OK);
            };
            let out_dir = out.clone().unwrap_or_else(|| {
                rlsuite::cli::default_out(&plan.suite.name, args.agents.as_deref())
            });
            let cache = cache.unwrap_or_else(|| rlsuite::exec::cache::dir_for(&out_dir));
            let e = Emit {
                suite: &s,
                overrides: &args.set,
                allow_large: args.allow_large,
                shards,
                cache: &cache,
                out: out.as_deref(),
                threads,
            };
            match kind {
                EmitKind::Slurm => print!("{}", e.slurm(&plan)),
                EmitKind::Parallel => print!("{}", e.parallel(&plan)),
            }
            Ok(EXIT_OK)
        }
        Command::Status {
            suite: s,
            cache,
            out,
            shards,
            args,
        } => {
            let plan = load_plan_noted(&s, &args.load(&s)?)?;
            let out = out.unwrap_or_else(|| {
                rlsuite::cli::default_out(&plan.suite.name, args.agents.as_deref())
            });
            let cache = Cache::new(cache.unwrap_or_else(|| rlsuite::exec::cache::dir_for(&out)));
            guard::check_cache_dir(cache.dir())?;
            let mut counts = status::marked_counts(&cache, &plan);
            counts.extend(shards);
            counts.sort_unstable();
            counts.dedup();
            let st = status::scan(&plan, &cache, &counts);
            let rerun = guard::rerun_prefix(&s, &args.set, args.allow_large, cache.dir());
            print!("{}", st.text(cache.dir(), &rerun));
            let batches = rlsuite::exec::adaptive::scan(&plan, &cache, &counts)?;
            print!("{}", batches.text(&rerun));
            let stages = rlsuite::exec::evaluate::scan(&plan, &cache, &counts)?;
            print!("{}", stages.text(&rerun));
            let (files, bytes) = status::size_of(cache.dir());
            println!("cache size: {files} files, {bytes} bytes");
            Ok(
                if st.complete() && batches.complete() && stages.complete() {
                    EXIT_OK
                } else {
                    EXIT_CHECK_FAILED
                },
            )
        }
        Command::Cache {
            action:
                CacheCommand::Prune {
                    suites,
                    cache,
                    dry_run,
                    args,
                },
        } => {
            let plans = suites
                .iter()
                .map(|s| args.load(s).and_then(|o| load_plan_noted(s, &o)))
                .collect::<Result<Vec<_>, _>>()?;
            let dir = cache.unwrap_or_else(|| {
                rlsuite::exec::cache::dir_for(&PathBuf::from("reports").join(&plans[0].suite.name))
            });
            guard::check_cache_dir(&dir)?;
            let refs: Vec<_> = plans.iter().collect();
            let p = status::prune(&dir, &refs, dry_run).map_err(|e| Error::io(&dir, e))?;
            println!(
                "{}{}: {} entries ({} bytes) {}removed, {} entries ({} bytes) kept",
                if dry_run { "dry run: " } else { "" },
                dir.display(),
                p.removed,
                p.removed_bytes,
                if dry_run { "would be " } else { "" },
                p.kept,
                p.kept_bytes
            );
            Ok(EXIT_OK)
        }
        Command::Run {
            suite: s,
            out,
            threads,
            quiet,
            fresh,
            templates,
            scale,
            force,
            args,
        } => {
            let plan = load_plan_noted(&s, &args.load(&s)?)?;
            rlsuite::exec::agent::sandbox::require(&plan, args.require_sandbox)?;
            let out = out.unwrap_or_else(|| {
                rlsuite::cli::default_out(&plan.suite.name, args.agents.as_deref())
            });
            let cache_dir = scale
                .cache
                .clone()
                .unwrap_or_else(|| rlsuite::exec::cache::dir_for(&out));
            guard::check_cache_dir(&cache_dir)?;
            let opts = RunOptions {
                threads: threads.map(|t| t as usize),
                cache: Some(cache_dir.clone()),
                fresh,
                progress: if quiet {
                    Progress::Quiet
                } else {
                    Progress::Auto
                },
            };
            if let Some(spec) = &scale.shard {
                // A shard writes cache entries only (atomically): no output folder, no lock.
                let shard = Shard::parse(spec)?;
                let cache = Cache::new(&cache_dir);
                status::mark_shards(&cache, &plan, shard.count)
                    .map_err(|e| Error::io(&cache_dir, e))?;
                rlsuite::signals::install(None);
                let stats = executor::compute_shard(&plan, &opts, shard)?;
                eprintln!("shard {shard}: {}", stats.summary());
                return Ok(EXIT_OK);
            }
            let templates = match templates {
                Some(t) => Some(t),
                None => guard::suite_templates(&plan, &s)?,
            };
            // Everything that can fail without computing is checked before computing.
            rlsuite::report::check_templates(templates.as_deref())?;
            rlsuite::outdir::set_force(force);
            let _lock = rlsuite::outdir::lock(&out)?;
            rlsuite::signals::install(Some(out.clone()));
            if !force {
                guard::check_same_origin(&plan, &out)?;
            }
            if let Some(n) = scale.merge {
                let rerun = guard::rerun_prefix(&s, &args.set, args.allow_large, &cache_dir);
                if !rlsuite::cli::outcome::merge_complete(
                    &plan,
                    &Cache::new(&cache_dir),
                    n,
                    &rerun,
                )? {
                    return Ok(EXIT_CHECK_FAILED);
                }
                if let Some(k) = scale.verify_sample
                    && !rlsuite::cli::outcome::sample_verified(&plan, &Cache::new(&cache_dir), k)
                {
                    return Ok(EXIT_CHECK_FAILED);
                }
            }
            let (results, stats) = executor::execute(&plan, &opts)?;
            eprintln!("{}", stats.summary());
            rlsuite::report::write_outputs(&results, &out, templates.as_deref())?;
            eprintln!("report: {}", out.join("report.html").display());
            Ok(rlsuite::cli::outcome::run_outcome(&results))
        }
        Command::Report {
            dir,
            templates,
            force,
        } => {
            let dir = guard::results_folder(dir)?;
            rlsuite::outdir::set_force(force);
            rlsuite::signals::install(Some(dir.clone()));
            rlsuite::report::render_from_dir(&dir, templates.as_deref())?;
            eprintln!("report: {}", dir.join("report.html").display());
            Ok(EXIT_OK)
        }
        Command::Verify {
            suite: s,
            against,
            threads,
            quiet,
            args,
        } => {
            let plan = load_plan_noted(&s, &args.load(&s)?)?;
            rlsuite::exec::agent::sandbox::require(&plan, args.require_sandbox)?;
            let dir = against.unwrap_or_else(|| {
                rlsuite::cli::default_out(&plan.suite.name, args.agents.as_deref())
            });
            // Fail before computing when there is nothing to compare with, or when the
            // results were computed with other overrides (other agents, other --set).
            if let Some(why) = rlsuite::verify::other_overrides(&plan.suite.overrides, &dir)? {
                println!(
                    "{} differs from a fresh run of {s}:",
                    dir.join("results.json").display()
                );
                println!("  {why}");
                return Ok(EXIT_CHECK_FAILED);
            }
            rlsuite::signals::install(None);
            // Never trust a cache for verification: recompute everything.
            let opts = RunOptions {
                threads: threads.map(|t| t as usize),
                cache: None,
                fresh: true,
                progress: if quiet {
                    Progress::Quiet
                } else {
                    Progress::Auto
                },
            };
            let (results, stats) = executor::execute(&plan, &opts)?;
            eprintln!("{}", stats.summary());
            let diffs = rlsuite::verify::compare(&results, &dir)?;
            if diffs.is_empty() {
                println!(
                    "verified: {} matches the suite {s}",
                    dir.join("results.json").display()
                );
                Ok(EXIT_OK)
            } else {
                println!(
                    "{} differs from a fresh run of {s}:",
                    dir.join("results.json").display()
                );
                for d in &diffs {
                    println!("  {d}");
                }
                Ok(EXIT_CHECK_FAILED)
            }
        }
    }
}
