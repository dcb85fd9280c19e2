//! The `rlsuite` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use rlsuite::error::{EXIT_CHECK_FAILED, EXIT_INVALID, EXIT_OK, Error};
use rlsuite::exec::executor::{self, Progress, RunOptions};
use rlsuite::suite::{self, LoadOptions};
use std::path::PathBuf;
use std::process::ExitCode;

const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  a grading check or a verification failed
  2  invalid input or usage (the errors name the file, line and path)
  3  an internal or I/O failure";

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
}

impl SuiteArgs {
    fn load(&self) -> LoadOptions {
        LoadOptions {
            overrides: self.set.clone(),
            allow_large: self.allow_large,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a suite and write its results and reports (default folder: reports/<suite name>/).
    #[command(after_help = EXIT_CODES)]
    Run {
        /// The suite file.
        suite: String,
        /// Output folder (default: reports/<suite name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: one per core). Results do not depend on it.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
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
        /// `--set` overrides (refused without it).
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        args: SuiteArgs,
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
    /// Show a suite's expanded runs without running them: labels, repetitions, total steps.
    #[command(after_help = EXIT_CODES)]
    Plan {
        /// The suite file.
        suite: String,
        #[command(flatten)]
        args: SuiteArgs,
    },
    /// List environments, algorithms and policies with their parameters and defaults.
    #[command(after_help = EXIT_CODES)]
    List,
    /// Re-render the reports of an output folder from its results.json.
    #[command(after_help = EXIT_CODES)]
    Report {
        /// An output folder of `rlsuite run`.
        dir: PathBuf,
        /// Folder of Tera templates overriding the built-in ones.
        #[arg(long)]
        templates: Option<PathBuf>,
    },
    /// Rerun a suite from scratch (no cache) and compare with committed results: exit 0 if
    /// identical, 1 with the list of differences if not.
    #[command(after_help = EXIT_CODES)]
    Verify {
        /// The suite file.
        suite: String,
        /// The folder holding the results to compare with (default: reports/<suite name>/).
        #[arg(long)]
        against: Option<PathBuf>,
        /// Worker threads (default: one per core).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        threads: Option<u32>,
        /// No progress output (the one summary line still goes to stderr).
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        args: SuiteArgs,
    },
}

fn main() -> ExitCode {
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

/// An error as printed: located problems of the suite file show its line with a caret.
fn render(e: &Error, suite_file: Option<&str>) -> String {
    // Only a located error needs the text, and only a file of reasonable size is read again.
    let located = matches!(e, Error::Invalid(ds) if ds.iter().any(|d| d.line.is_some()));
    let source = suite_file
        .filter(|_| located)
        .filter(|f| std::fs::metadata(f).is_ok_and(|m| m.len() <= 4 << 20))
        .and_then(|f| Some((suite::display_path(f), std::fs::read_to_string(f).ok()?)));
    e.render(source.as_slice())
}

fn dispatch(command: Command) -> Result<i32, Error> {
    match command {
        Command::Schema => {
            print!("{}", suite::schema::suite_schema_text());
            Ok(EXIT_OK)
        }
        Command::List => {
            print!("{}", rlsuite::cli::list_text());
            Ok(EXIT_OK)
        }
        Command::Validate { suites, args } => {
            let mut failed = false;
            for s in &suites {
                match suite::load_plan(s, &args.load()) {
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
        Command::Plan { suite: s, args } => {
            let plan = suite::load_plan(&s, &args.load())?;
            print!("{}", rlsuite::cli::plan_text(&plan));
            Ok(EXIT_OK)
        }
        Command::Run {
            suite: s,
            out,
            threads,
            quiet,
            fresh,
            templates,
            force,
            args,
        } => {
            let plan = suite::load_plan(&s, &args.load())?;
            let out = out.unwrap_or_else(|| PathBuf::from("reports").join(&plan.suite.name));
            let templates = templates.or_else(|| suite_templates(&plan, &s));
            // Everything that can fail without computing is checked before computing.
            rlsuite::report::check_templates(templates.as_deref())?;
            let _lock = lock_output(&out)?;
            if !force {
                check_same_origin(&plan, &out)?;
            }
            let opts = RunOptions {
                threads: threads.map(|t| t as usize),
                cache: Some(rlsuite::exec::cache::dir_for(&out)),
                fresh,
                progress: if quiet {
                    Progress::Quiet
                } else {
                    Progress::Auto
                },
            };
            let (results, stats) = executor::execute(&plan, &opts)?;
            eprintln!("{}", stats.summary());
            rlsuite::report::write_outputs(&results, &out, templates.as_deref())?;
            eprintln!("report: {}", out.join("report.html").display());
            let failed: Vec<_> = results
                .checks
                .iter()
                .filter(|c| !c.passed && !c.skipped)
                .collect();
            for c in results.checks.iter().filter(|c| c.skipped) {
                eprintln!("check skipped: {} ({})", c.name, c.detail);
            }
            if !results.checks.is_empty() {
                let passed = results.checks.iter().filter(|c| c.passed).count();
                eprintln!("checks: {passed} of {} passed", results.checks.len());
            }
            for c in &failed {
                eprintln!("check failed: {} ({}: {})", c.name, c.experiment, c.detail);
            }
            Ok(if failed.is_empty() {
                EXIT_OK
            } else {
                EXIT_CHECK_FAILED
            })
        }
        Command::Report { dir, templates } => {
            let dir = results_folder(dir)?;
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
            let plan = suite::load_plan(&s, &args.load())?;
            let dir = against.unwrap_or_else(|| PathBuf::from("reports").join(&plan.suite.name));
            // Fail before computing when there is nothing to compare with.
            rlsuite::verify::read_results(&dir)?;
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

/// Create the output folder and take its lock for the run: two runs writing into one
/// folder would mix their outputs. The lock is released when the process ends, however
/// it ends.
fn lock_output(out: &std::path::Path) -> Result<std::fs::File, Error> {
    if out.exists() && !out.is_dir() {
        return Err(Error::Usage(format!(
            "cannot use {} as the output folder: it exists and is not a folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| {
        Error::Usage(format!(
            "cannot create the output folder {}: {e}",
            out.display()
        ))
    })?;
    let path = out.join(".lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| {
            Error::Usage(format!(
                "cannot write into the output folder {}: {e}",
                out.display()
            ))
        })?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::Usage(format!(
            "another rlsuite run is writing into {}; wait for it or choose another --out",
            out.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::Usage(format!(
            "cannot lock the output folder {}: {e}",
            out.display()
        ))),
    }
}

/// `rlsuite report` takes an output folder; its `results.json` named instead is accepted.
fn results_folder(dir: PathBuf) -> Result<PathBuf, Error> {
    if !dir.is_file() {
        return Ok(dir);
    }
    if dir.file_name().is_some_and(|n| n == "results.json") {
        let parent = dir.parent().unwrap_or(std::path::Path::new(""));
        return Ok(if parent.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            parent.to_path_buf()
        });
    }
    Err(Error::Usage(format!(
        "{} is a file; `rlsuite report` takes the output folder of a run, the one holding results.json (e.g. `cargo run -- report reports/assignment1`)",
        dir.display()
    )))
}

/// Refuse to replace results that came from another suite file or other `--set`
/// overrides (a copy of a suite that kept its `name`, or `--set repetitions=2` without
/// `--out`, would otherwise overwrite a committed report); `--force` skips this.
fn check_same_origin(
    plan: &rlsuite::suite::plan::Plan,
    out: &std::path::Path,
) -> Result<(), Error> {
    let path = out.join("results.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let theirs: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let file = theirs.get("file").and_then(|v| v.as_str());
    let overrides: Option<Vec<String>> = theirs
        .get("overrides")
        .and_then(|v| serde_json::from_value(v.clone()).ok());
    let ours = &plan.suite;
    if file == Some(ours.file.as_str()) && overrides.as_ref() == Some(&ours.overrides) {
        return Ok(());
    }
    let describe = |file: Option<&str>, overrides: Option<&Vec<String>>| {
        let sets = match overrides {
            Some(o) if !o.is_empty() => o
                .iter()
                .map(|x| format!("--set {x}"))
                .collect::<Vec<_>>()
                .join(" "),
            Some(_) => "no overrides".to_string(),
            None => "unknown overrides".to_string(),
        };
        format!("{} ({sets})", file.unwrap_or("an unknown suite file"))
    };
    // Where to write instead: a folder named after the suite file, or after the overrides.
    let slug = |s: &str| {
        let mut x: String = s
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        while x.contains("--") {
            x = x.replace("--", "-");
        }
        x.trim_matches('-').chars().take(40).collect::<String>()
    };
    let stem = std::path::Path::new(&ours.file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| ours.name.clone());
    let mut name = if file != Some(ours.file.as_str()) {
        slug(&stem)
    } else {
        format!("{}-{}", ours.name, slug(&ours.overrides.join("-")))
    };
    let parent = out.parent().unwrap_or(std::path::Path::new("reports"));
    if parent.join(&name) == out {
        name.push_str("-2");
    }
    Err(Error::Usage(format!(
        "{} holds the results of {}; this run is of {} and would replace them. Write elsewhere with `--out {}`, or pass `--force` to replace them",
        out.display(),
        describe(file, overrides.as_ref()),
        describe(Some(&ours.file), Some(&ours.overrides)),
        parent.join(name).display()
    )))
}

/// The suite's own template folder (`report.templates`), relative to the suite file.
fn suite_templates(plan: &rlsuite::suite::plan::Plan, suite_file: &str) -> Option<PathBuf> {
    let t = plan.report.templates.as_ref()?;
    let base = std::path::Path::new(suite_file)
        .parent()
        .unwrap_or(std::path::Path::new("."));
    Some(base.join(t))
}
