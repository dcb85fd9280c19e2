//! What `rlsuite run` says after its work, and the exit code that follows: whether a
//! `--merge` finds every repetition in the cache, how the grading checks went, and
//! whether a configuration failed.

use crate::analysis::Results;
use crate::error::{EXIT_CHECK_FAILED, EXIT_CONFIG_FAILED, EXIT_OK, Result};
use crate::exec::cache::Cache;
use crate::exec::status;
use crate::suite::plan::Plan;

/// `--merge N`: whether every tuning (with every adaptive batch) and evaluation repetition of `plan` is in `cache`.
/// If not, says on stderr which shards miss which (with `rerun`, the command line that
/// computes them) and that no report is written.
pub fn merge_complete(plan: &Plan, cache: &Cache, n: u32, rerun: &str) -> Result<bool> {
    let st = status::scan(plan, cache, &[n]);
    let stages = crate::exec::evaluate::scan(plan, cache, &[n])?;
    if !st.complete() {
        eprint!("{}", st.text(cache.dir(), rerun));
        eprint!("{}", stages.text(rerun));
        eprintln!(
            "error: cannot merge: {} of {} repetitions are missing from {}; no report written",
            st.total() - st.done(),
            st.total(),
            cache.dir().display()
        );
        return Ok(false);
    }
    // Adaptive experiments: every batch their tests asked for.
    let batches = crate::exec::adaptive::scan(plan, cache, &[n])?;
    if !batches.complete() {
        eprint!("{}", batches.text(rerun));
        eprintln!(
            "error: cannot merge: an adaptive experiment's later batches are missing from {} (each depends on the tests of the one before: run the shards again to compute them); no report written",
            cache.dir().display()
        );
        return Ok(false);
    }
    // Tune, then evaluate: the evaluation repetitions too.
    if !stages.complete() {
        eprint!("{}", stages.text(rerun));
        eprintln!(
            "error: cannot merge: {} evaluation repetitions are missing from {} (every tuning repetition is there: run the shards again to compute them); no report written",
            stages.missing(),
            cache.dir().display()
        );
        return Ok(false);
    }
    Ok(true)
}

/// `--merge N --verify-sample K`: recompute `k` random entries of the cache and compare;
/// on a mismatch say on stderr which configurations' entries differ and that no report
/// is written.
pub fn sample_verified(plan: &Plan, cache: &Cache, k: u32) -> Result<bool> {
    let (checked, bad) = status::verify_sample(plan, cache, k as usize)?;
    if bad.is_empty() {
        eprintln!("verified: {checked} cache entries chosen at random match their recomputation");
        return Ok(true);
    }
    eprint!("{}", status::mismatch_text(&bad));
    eprintln!(
        "error: {} of {checked} cache entries chosen at random are not what rlsuite computes for them (in {}: forged, or from another program); no report written. Recompute everything with --fresh, or remove the packs they came from",
        bad.len(),
        cache.dir().display()
    );
    Ok(false)
}

/// Say on stderr how the checks went (skipped ones, the count passed, every failed one
/// with its evidence); the exit code: [`EXIT_CHECK_FAILED`] when one failed.
pub fn checks_outcome(results: &Results) -> i32 {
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
        match &c.agent {
            Some(a) => eprintln!(
                "check failed: {} [agent {a}] ({}: {})",
                c.name, c.experiment, c.detail
            ),
            None => eprintln!("check failed: {} ({}: {})", c.name, c.experiment, c.detail),
        }
    }
    if failed.is_empty() {
        EXIT_OK
    } else {
        EXIT_CHECK_FAILED
    }
}

/// The lines of an agent's stderr shown under its failure on the terminal (the end of
/// a traceback).
pub const STDERR_LINES: usize = 8;

/// The configurations of `results` that failed (tuning or evaluation), as
/// `experiment / label: repetition R, phase: message` lines, each followed by the last
/// [`STDERR_LINES`] lines of the agent's stderr (indented, `| `).
pub fn failed_configurations(results: &Results) -> Vec<String> {
    let mut v = Vec::new();
    for e in &results.experiments {
        let evaluated = e.evaluation.iter().filter_map(|ev| ev.result.as_ref());
        for (c, stage) in e
            .configs
            .iter()
            .map(|c| (c, ""))
            .chain(evaluated.map(|c| (c, " (evaluation)")))
        {
            if let Some(f) = &c.failure {
                let mut text = format!(
                    "{} / {}{stage}: repetition {}, {}: {}",
                    e.id, c.label, f.repetition, f.phase, f.message
                );
                let lines: Vec<&str> = f.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
                for l in &lines[lines.len().saturating_sub(STDERR_LINES)..] {
                    text.push_str("\n    | ");
                    text.push_str(&crate::text::visible(l, false));
                }
                v.push(text);
            }
        }
    }
    v
}

/// Say on stderr how `run` went: the checks ([`checks_outcome`]), then every failed
/// configuration. The exit code: [`EXIT_CHECK_FAILED`] when a check failed, else
/// [`EXIT_CONFIG_FAILED`] when a configuration failed, else [`EXIT_OK`].
pub fn run_outcome(results: &Results) -> i32 {
    let checks = checks_outcome(results);
    let failed = failed_configurations(results);
    for f in &failed {
        eprintln!("configuration failed: {f}");
    }
    if !failed.is_empty() {
        eprintln!(
            "error: {} configuration{} failed (results.json and the report say why)",
            failed.len(),
            if failed.len() == 1 { "" } else { "s" }
        );
    }
    match (checks, failed.is_empty()) {
        (EXIT_OK, false) => EXIT_CONFIG_FAILED,
        (c, _) => c,
    }
}
