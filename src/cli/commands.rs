//! What each command does, over the library's stages: one function per command of
//! [`super::args::Command`], each returning the exit code of a command that did its work
//! (an `Err` is rendered with [`render`] and exits with its own code).

use super::args::{
    CacheCommand, Command, EmitKind, ExportModelArgs, PlanArgs, ReportArgs, RunArgs, StatusArgs,
    SuiteArgs, ValidateArgs, VerifyArgs,
};
use super::guard;
use crate::error::{EXIT_CHECK_FAILED, EXIT_INVALID, EXIT_OK, Error};
use crate::exec::cache::Cache;
use crate::exec::emit::Emit;
use crate::exec::executor::{self, Progress, RunOptions};
use crate::exec::shard::Shard;
use crate::exec::status;
use crate::suite;
use std::path::PathBuf;

/// An error as printed: located problems of the suite file show its line with a caret;
/// control characters and bidirectional overrides (in a quoted line, a file name) are
/// written as visible escapes.
pub fn render(e: &Error, suite_file: Option<&str>) -> String {
    // Only a located error needs the text, and only a file of reasonable size is read again.
    let located = matches!(e, Error::Invalid(ds) if ds.iter().any(|d| d.line.is_some()));
    let source = suite_file.filter(|_| located).and_then(|f| {
        let bytes = suite::file::read(std::path::Path::new(f), 4 << 20).ok()?;
        Some((suite::display_path(f), String::from_utf8(bytes).ok()?))
    });
    crate::text::visible(&e.render(source.as_slice()), true).into_owned()
}

/// Load a suite with the command's `--set` and `--agents` and tell its notes on stderr
/// (`note: --set ... replaces the sweep ...`).
fn load_plan_noted(file: &str, args: &SuiteArgs) -> Result<suite::plan::Plan, Error> {
    let plan = suite::load_plan(file, &args.load(file)?)?;
    for n in &plan.suite.notes {
        eprintln!("note: {}", crate::text::visible(n, true));
    }
    Ok(plan)
}

/// Carry out a parsed command.
pub fn dispatch(command: Command) -> Result<i32, Error> {
    match command {
        Command::Schema => {
            print!("{}", suite::schema::suite_schema_text());
            Ok(EXIT_OK)
        }
        Command::ExportModel(a) => export_model(a),
        Command::List(a) => {
            if a.markdown {
                print!("{}", super::reference::list_markdown());
            } else {
                print!("{}", super::list_text());
            }
            Ok(EXIT_OK)
        }
        Command::NativeAgent(a) => {
            crate::native_agent::serve(a.pipes);
            Ok(EXIT_OK)
        }
        Command::Validate(a) => validate(a),
        Command::Plan(a) => plan(a),
        Command::Status(a) => status(a),
        Command::Cache {
            action:
                CacheCommand::Prune {
                    suites,
                    cache,
                    dry_run,
                    args,
                },
        } => prune(&suites, cache, dry_run, &args),
        Command::Run(a) => run(a),
        Command::Report(a) => report(a),
        Command::Verify(a) => verify(a),
    }
}

/// `rlsuite export-model`.
fn export_model(a: ExportModelArgs) -> Result<i32, Error> {
    let ExportModelArgs {
        suite: s,
        environment,
        format,
        args,
    } = a;
    let plan = load_plan_noted(&s, &args)?;
    print!(
        "{}",
        super::export::export_model(&plan, &environment, format)?
    );
    Ok(EXIT_OK)
}

/// `rlsuite validate`: every file checked; exit 2 when one is invalid.
fn validate(a: ValidateArgs) -> Result<i32, Error> {
    let ValidateArgs { suites, args } = a;
    let mut failed = false;
    for s in &suites {
        match load_plan_noted(s, &args)
            .and_then(|p| crate::exec::agent::sandbox::require(&p, args.require_sandbox).map(|_| p))
        {
            Ok(plan) => {
                let (runs, steps) = plan.size();
                println!(
                    "{s}: ok ({} experiments, {runs} runs, {} environment steps)",
                    plan.experiments.len(),
                    super::group(steps)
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

/// `rlsuite plan`: the expanded runs, or (`--emit`) the script running them in shards.
fn plan(a: PlanArgs) -> Result<i32, Error> {
    let PlanArgs {
        suite: s,
        emit,
        shards,
        cache,
        out,
        threads,
        args,
    } = a;
    let plan = load_plan_noted(&s, &args)?;
    let Some(kind) = emit else {
        print!("{}", super::plan_text(&plan));
        return Ok(EXIT_OK);
    };
    let out_dir = out
        .clone()
        .unwrap_or_else(|| super::default_out(&plan.suite.name, args.agents.as_deref()));
    let cache = cache.unwrap_or_else(|| crate::exec::cache::dir_for(&out_dir));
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

/// `rlsuite status`: exit 0 when the cache holds everything, 1 when not.
fn status(a: StatusArgs) -> Result<i32, Error> {
    let StatusArgs {
        suite: s,
        cache,
        out,
        shards,
        args,
    } = a;
    let plan = load_plan_noted(&s, &args)?;
    let out = out.unwrap_or_else(|| super::default_out(&plan.suite.name, args.agents.as_deref()));
    let cache = Cache::new(cache.unwrap_or_else(|| crate::exec::cache::dir_for(&out)));
    guard::check_cache_dir(cache.dir())?;
    let mut counts = status::marked_counts(&cache, &plan);
    counts.extend(shards);
    counts.sort_unstable();
    counts.dedup();
    let st = status::scan(&plan, &cache, &counts);
    let rerun = guard::rerun_prefix(&s, &args.set, args.allow_large, cache.dir());
    print!("{}", st.text(cache.dir(), &rerun));
    let batches = crate::exec::adaptive::scan(&plan, &cache, &counts)?;
    print!("{}", batches.text(&rerun));
    let stages = crate::exec::evaluate::scan(&plan, &cache, &counts)?;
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

/// `rlsuite cache prune`.
fn prune(
    suites: &[String],
    cache: Option<PathBuf>,
    dry_run: bool,
    args: &SuiteArgs,
) -> Result<i32, Error> {
    let plans = suites
        .iter()
        .map(|s| load_plan_noted(s, args))
        .collect::<Result<Vec<_>, _>>()?;
    let dir = cache.unwrap_or_else(|| {
        crate::exec::cache::dir_for(&PathBuf::from("reports").join(&plans[0].suite.name))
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

/// `rlsuite run`: a shard's cache entries, or the results and reports (after a merge's
/// checks); the exit code of [`super::outcome::run_outcome`].
fn run(a: RunArgs) -> Result<i32, Error> {
    let RunArgs {
        suite: s,
        out,
        threads,
        quiet,
        fresh,
        templates,
        scale,
        force,
        args,
    } = a;
    let plan = load_plan_noted(&s, &args)?;
    crate::exec::agent::sandbox::require(&plan, args.require_sandbox)?;
    let out = out.unwrap_or_else(|| super::default_out(&plan.suite.name, args.agents.as_deref()));
    let cache_dir = scale
        .cache
        .clone()
        .unwrap_or_else(|| crate::exec::cache::dir_for(&out));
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
        status::mark_shards(&cache, &plan, shard.count).map_err(|e| Error::io(&cache_dir, e))?;
        crate::signals::install(None);
        let stats = executor::compute_shard(&plan, &opts, shard)?;
        eprintln!("shard {shard}: {}", stats.summary());
        return Ok(EXIT_OK);
    }
    let templates = match templates {
        Some(t) => Some(t),
        None => guard::suite_templates(&plan, &s)?,
    };
    // Everything that can fail without computing is checked before computing.
    crate::report::check_templates(templates.as_deref())?;
    crate::outdir::set_force(force);
    let _lock = crate::outdir::lock(&out)?;
    crate::signals::install(Some(out.clone()));
    if !force {
        guard::check_same_origin(&plan, &out)?;
    }
    if let Some(n) = scale.merge {
        let rerun = guard::rerun_prefix(&s, &args.set, args.allow_large, &cache_dir);
        if !super::outcome::merge_complete(&plan, &Cache::new(&cache_dir), n, &rerun)? {
            return Ok(EXIT_CHECK_FAILED);
        }
        if let Some(k) = scale.verify_sample
            && !super::outcome::sample_verified(&plan, &Cache::new(&cache_dir), k)?
        {
            return Ok(EXIT_CHECK_FAILED);
        }
    }
    let (results, stats) = executor::execute(&plan, &opts)?;
    eprintln!("{}", stats.summary());
    crate::report::write_outputs(&results, &out, templates.as_deref())?;
    eprintln!("report: {}", out.join("report.html").display());
    Ok(super::outcome::run_outcome(&results))
}

/// `rlsuite report`: the reports of a folder rendered again from its `results.json`.
fn report(a: ReportArgs) -> Result<i32, Error> {
    let ReportArgs {
        dir,
        templates,
        force,
    } = a;
    let dir = guard::results_folder(dir)?;
    crate::outdir::set_force(force);
    crate::signals::install(Some(dir.clone()));
    crate::report::render_from_dir(&dir, templates.as_deref())?;
    eprintln!("report: {}", dir.join("report.html").display());
    Ok(EXIT_OK)
}

/// `rlsuite verify`: a fresh run compared with committed results; exit 1 when they differ.
fn verify(a: VerifyArgs) -> Result<i32, Error> {
    let VerifyArgs {
        suite: s,
        against,
        threads,
        quiet,
        args,
    } = a;
    let plan = load_plan_noted(&s, &args)?;
    crate::exec::agent::sandbox::require(&plan, args.require_sandbox)?;
    let dir =
        against.unwrap_or_else(|| super::default_out(&plan.suite.name, args.agents.as_deref()));
    // Fail before computing when there is nothing to compare with, or when the
    // results were computed with other overrides (other agents, other --set).
    if let Some(why) = crate::verify::other_overrides(&plan.suite.overrides, &dir)? {
        println!(
            "{} differs from a fresh run of {s}:",
            dir.join("results.json").display()
        );
        println!("  {why}");
        return Ok(EXIT_CHECK_FAILED);
    }
    crate::signals::install(None);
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
    let diffs = crate::verify::compare(&results, &dir)?;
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
