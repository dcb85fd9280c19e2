//! `grades/gradescope-<agent>.json`: one agent's grade in Gradescope's autograder
//! `results.json` format (<https://gradescope-autograders.readthedocs.io/en/latest/specs/>):
//! the top-level `score` (points earned), `output` (a summary in Markdown, with
//! `output_format: md`) and `tests[]`, one per check of the agent x check table, each
//! with `name`, `score`, `max_score`, `status` (`passed` or `failed`), `output` (the
//! check's evidence in Markdown), `output_format: md` and `visibility` (the check's:
//! Gradescope hides what it says to hide). A check that was not evaluated because the
//! agent failed, or was skipped, is `failed` with no points, and says why.
//!
//! `execution_time` is optional in the format and left out: outputs hold no wall times
//! (the autograder script may add the run's time when it copies the file).

use super::{AgentGrades, failure_line, points, round_points, stderr_tail};
use crate::analysis::Results;
use crate::analysis::checks::{CheckResult, Grading, Outcome};
use crate::report::view::markdown::{md_code, md_fence, md_text};
use serde_json::{Value, json};

/// The JSON text (indented, a final newline).
pub fn gradescope_json(results: &Results, g: &Grading, a: &AgentGrades) -> String {
    let tests: Vec<Value> = g
        .checks
        .iter()
        .enumerate()
        .filter_map(|(j, name)| {
            let c = a.checks.get(j).copied().flatten()?;
            Some(json!({
                "name": name,
                "score": round_points(c.earned),
                "max_score": round_points(c.points),
                "status": if c.outcome == Outcome::Passed { "passed" } else { "failed" },
                "output": evidence(c, a),
                "output_format": "md",
                "visibility": c.visibility.as_str(),
            }))
        })
        .collect();
    let max: f64 = a.checks.iter().flatten().map(|c| c.points).sum();
    let passed = a
        .checks
        .iter()
        .flatten()
        .filter(|c| c.outcome == Outcome::Passed)
        .count();
    let mut output = format!(
        "rlsuite graded {} with the suite {}: {} of {} points.",
        md_code(a.name),
        md_code(&results.suite),
        points(a.earned),
        points(max)
    );
    if let Some((label, f)) = a.failure {
        output.push_str(&format!(
            "\n\nThe agent failed in {}, so the checks on it earn no points: {}",
            md_code(label),
            md_text(&failure_line(f))
        ));
    } else {
        output.push_str(&format!(
            " Checks passed: {passed} of {}.",
            a.checks.iter().flatten().count()
        ));
    }
    let v = json!({
        "score": round_points(a.earned),
        "output": output,
        "output_format": "md",
        "tests": tests,
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// A check's evidence in Markdown: its outcome, what was compared, and for a failed
/// agent the offending line and the tail of its stderr.
pub fn evidence(c: &CheckResult, a: &AgentGrades) -> String {
    let mut s = format!(
        "**{}** ({} of {} points). {}",
        super::outcome_words(c.outcome),
        points(c.earned),
        points(c.points),
        md_text(&c.detail)
    );
    if c.outcome == Outcome::AgentFailed
        && let Some((_, f)) = a.failure
    {
        if let Some(line) = &f.line {
            let line = super::one_line(line);
            let fence = md_fence(&line);
            s.push_str(&format!(
                "\n\nThe offending line:\n\n{fence}\n{line}\n{fence}"
            ));
        }
        let tail = stderr_tail(&f.stderr);
        if !tail.trim().is_empty() {
            let fence = md_fence(&tail);
            s.push_str(&format!(
                "\n\nThe end of its stderr:\n\n{fence}\n{}\n{fence}",
                tail.trim_end()
            ));
        }
    }
    s
}
