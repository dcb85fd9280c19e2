//! Grades in the formats graders use, written next to the report whenever the results
//! grade agents (`Results::grading`: the suite has checks and external agents, one or
//! several):
//!
//! * `grades/grades.csv` ([`csv`]): one row per agent, one column of points per check,
//!   the total and the maximum, and for an agent that failed the reason;
//! * `grades/gradescope-<agent>.json` ([`gradescope`]): Gradescope's autograder
//!   `results.json`, one per agent (Gradescope grades one submission at a time);
//! * `grades/junit.xml` ([`junit`]): a `testsuite` per agent, a `testcase` per check;
//! * `feedback/<agent>.md` and `.html` (`report::feedback`): a page per agent.
//!
//! Everything here is a pure function of `results.json`, so `rlsuite report DIR` writes
//! the same files, and they are part of the output folder's all-or-nothing set. No
//! wall time is written (Gradescope's optional `execution_time` is left out; the
//! autograder script adds it outside rlsuite's outputs).

pub mod csv;
pub mod gradescope;
pub mod junit;

use crate::analysis::checks::{CheckResult, Grading, Outcome};
use crate::analysis::{ConfigResult, Results};
use crate::run::agent::AgentFailure;
use crate::suite::model::Visibility;

/// The most bytes of an agent's stderr tail the grade files quote.
pub const STDERR_BYTES: usize = 2000;

/// One graded agent: its checks in the table's order and how it failed, if it did.
pub struct AgentGrades<'a> {
    /// The agent's name, as in the agent x check table.
    pub name: &'a str,
    /// A file name stem for its files: the name with anything but letters, digits, `.`,
    /// `_` and `-` replaced, unique among the agents.
    pub stem: String,
    /// Its result for each check of the table (`None`: that check is not about it).
    pub checks: Vec<Option<&'a CheckResult>>,
    pub earned: f64,
    /// The first failure of the configurations its checks read, with the configuration's
    /// label.
    pub failure: Option<(&'a str, &'a AgentFailure)>,
    /// The configurations its checks read, in check order, each once.
    pub configs: Vec<&'a ConfigResult>,
}

/// The graded agents of `results`, with the table they come from (`None` when the
/// results grade no agent).
pub fn book(results: &Results) -> Option<(&Grading, Vec<AgentGrades<'_>>)> {
    let g = results.grading.as_ref()?;
    let stems = stems(&g.agents);
    let mut out = Vec::new();
    for (i, name) in g.agents.iter().enumerate() {
        let checks: Vec<Option<&CheckResult>> = g
            .checks
            .iter()
            .map(|c| {
                results
                    .checks
                    .iter()
                    .find(|r| r.agent.as_deref() == Some(name) && r.name == *c)
            })
            .collect();
        let mut configs: Vec<&ConfigResult> = Vec::new();
        for r in checks.iter().flatten() {
            let found = results
                .experiments
                .iter()
                .filter(|e| e.id == r.experiment)
                .flat_map(|e| &e.configs)
                .find(|c| Some(&c.id) == r.config.as_ref());
            if let Some(c) = found
                && !configs.iter().any(|x| x.id == c.id)
            {
                configs.push(c);
            }
        }
        let failure = configs
            .iter()
            .find_map(|c| c.failure.as_ref().map(|f| (c.label.as_str(), f)));
        out.push(AgentGrades {
            name,
            stem: stems[i].clone(),
            checks,
            earned: g.earned.get(i).copied().unwrap_or(0.0),
            failure,
            configs,
        });
    }
    Some((g, out))
}

/// File name stems for `names`: unsafe characters replaced by `_`, at most 100 bytes,
/// never hidden, made unique with `-2`, `-3`, ... in order.
pub fn stems(names: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        let mut s: String = n
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                    c
                } else {
                    '_'
                }
            })
            .take(100)
            .collect();
        if s.is_empty() || s.starts_with('.') {
            s.insert(0, '_');
        }
        let base = s.clone();
        let mut k = 2;
        while out.iter().any(|o| o.eq_ignore_ascii_case(&s)) {
            s = format!("{base}-{k}");
            k += 1;
        }
        out.push(s);
    }
    out
}

/// Points as people write them: `1`, `2.5`, `0.3333` (rounded to 4 decimals; sums of
/// decimal points are rounded first, so `0.1 + 0.2` is `0.3`).
pub fn points(x: f64) -> String {
    let r = round_points(x);
    if r.fract() == 0.0 && r.abs() < 1e15 {
        format!("{}", r as i64)
    } else {
        let s = format!("{r:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Points rounded to 6 decimals (floating-point sums of decimal points made exact).
pub fn round_points(x: f64) -> f64 {
    if x.is_finite() {
        (x * 1e6).round() / 1e6
    } else {
        0.0
    }
}

/// The outcome in words.
pub fn outcome_words(o: Outcome) -> &'static str {
    match o {
        Outcome::Passed => "passed",
        Outcome::Failed => "failed",
        Outcome::AgentFailed => "not evaluated: the agent failed",
        Outcome::Skipped => "skipped",
    }
}

/// How a student's feedback shows a check of this visibility whose outcome it hides.
pub fn hidden_words(v: Visibility) -> Option<&'static str> {
    match v {
        Visibility::Visible => None,
        Visibility::Hidden => Some("hidden: counted in the grade, shown to the instructor only"),
        Visibility::AfterDueDate => Some("shown after the due date"),
        Visibility::AfterPublished => Some("shown when the grades are published"),
    }
}

/// A failure in one line: `repetition 2, step 14 (step): the agent answered ...`
/// (repetitions counted from 0, as in the checks' details and `results.json`).
pub fn failure_line(f: &AgentFailure) -> String {
    one_line(&format!(
        "repetition {}, step {} ({}): {}",
        f.repetition, f.step, f.phase, f.message
    ))
}

/// `s` on one line: line breaks and other control characters as spaces, runs of spaces
/// collapsed, trimmed.
pub fn one_line(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        let c = if c.is_control() { ' ' } else { c };
        if c == ' ' && (out.is_empty() || out.ends_with(' ')) {
            continue;
        }
        out.push(c);
    }
    out.trim_end().to_string()
}

/// The last [`STDERR_BYTES`] of `s` (cut at a character boundary), control characters
/// but line breaks and tabs replaced by `?`.
pub fn stderr_tail(s: &str) -> String {
    let mut start = s.len().saturating_sub(STDERR_BYTES);
    while !s.is_char_boundary(start) {
        start += 1;
    }
    s[start..]
        .chars()
        .map(|c| {
            if c.is_control() && c != '\n' && c != '\t' {
                '?'
            } else {
                c
            }
        })
        .collect()
}

/// The grade files of `results`: `(path relative to the output folder, content)`, empty
/// when the results grade no agent.
pub fn files(results: &Results) -> Vec<(std::path::PathBuf, String)> {
    let Some((g, agents)) = book(results) else {
        return vec![];
    };
    let mut out = vec![
        (
            std::path::PathBuf::from("grades/grades.csv"),
            csv::grades_csv(g, &agents),
        ),
        (
            std::path::PathBuf::from("grades/junit.xml"),
            junit::junit_xml(results, g, &agents),
        ),
    ];
    for a in &agents {
        out.push((
            std::path::PathBuf::from(format!("grades/gradescope-{}.json", a.stem)),
            gradescope::gradescope_json(results, g, a),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_are_safe_and_unique() {
        let names: Vec<String> = ["alice.py", "bob smith.py", ".x", "", "ALICE.py", "a/b"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            stems(&names),
            ["alice.py", "bob_smith.py", "_.x", "_", "ALICE.py-2", "a_b"]
        );
    }

    #[test]
    fn points_print_as_people_write_them() {
        assert_eq!(points(1.0), "1");
        assert_eq!(points(0.1 + 0.2), "0.3");
        assert_eq!(points(2.5), "2.5");
        assert_eq!(points(1.0 / 3.0), "0.3333");
        assert_eq!(points(f64::NAN), "0");
    }

    #[test]
    fn text_is_cleaned_for_one_line_and_tails() {
        assert_eq!(one_line("a\n\tb\r\n  c\u{7}"), "a b c");
        let long = format!("{}é{}", "x".repeat(STDERR_BYTES), "\u{1b}[31mred\n");
        let t = stderr_tail(&long);
        assert!(t.len() <= STDERR_BYTES && t.ends_with("?[31mred\n"), "{t}");
    }
}
