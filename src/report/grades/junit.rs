//! `grades/junit.xml`: the grades as JUnit XML, the common subset GitLab's and the
//! GitHub actions' JUnit readers take: a `testsuites` root, a `testsuite` per agent
//! (`name`, `tests`, `failures`, `errors`, `skipped`), a `testcase` per check (`name`,
//! `classname` = `<suite>.<agent>`), with `failure` (the check failed: its evidence),
//! `error` (not evaluated because the agent failed: the failure, the offending line and
//! the stderr tail) or `skipped`. No `time` or `timestamp` attributes: outputs hold no
//! wall times. Text is XML-escaped; characters XML 1.0 cannot hold (control characters
//! other than tab and line breaks) become U+FFFD.

use super::{AgentGrades, failure_line, points, stderr_tail};
use crate::analysis::Results;
use crate::analysis::checks::{Grading, Outcome};

/// The XML text.
pub fn junit_xml(results: &Results, g: &Grading, agents: &[AgentGrades]) -> String {
    let count =
        |a: &AgentGrades, o: Outcome| a.checks.iter().flatten().filter(|c| c.outcome == o).count();
    let total = |o: Outcome| agents.iter().map(|a| count(a, o)).sum::<usize>();
    let tests: usize = agents
        .iter()
        .map(|a| a.checks.iter().flatten().count())
        .sum();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<testsuites name=\"{}\" tests=\"{tests}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\">\n",
        attr(&results.suite),
        total(Outcome::Failed),
        total(Outcome::AgentFailed),
        total(Outcome::Skipped)
    ));
    for a in agents {
        x.push_str(&format!(
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\">\n",
            attr(a.name),
            a.checks.iter().flatten().count(),
            count(a, Outcome::Failed),
            count(a, Outcome::AgentFailed),
            count(a, Outcome::Skipped)
        ));
        x.push_str("    <properties>\n");
        x.push_str(&format!(
            "      <property name=\"points\" value=\"{}\"/>\n      <property name=\"max_points\" value=\"{}\"/>\n",
            points(a.earned),
            points(g.max_points)
        ));
        x.push_str("    </properties>\n");
        let classname = attr(&format!("{}.{}", results.suite, a.name));
        for (j, name) in g.checks.iter().enumerate() {
            let Some(c) = a.checks.get(j).copied().flatten() else {
                continue;
            };
            let open = format!(
                "    <testcase name=\"{}\" classname=\"{classname}\"",
                attr(name)
            );
            match c.outcome {
                Outcome::Passed => x.push_str(&format!("{open}/>\n")),
                Outcome::Failed => x.push_str(&format!(
                    "{open}>\n      <failure message=\"{}\" type=\"check failed\">{}</failure>\n    </testcase>\n",
                    attr(&c.detail),
                    text(&c.detail)
                )),
                Outcome::Skipped => x.push_str(&format!(
                    "{open}>\n      <skipped message=\"{}\"/>\n    </testcase>\n",
                    attr(&c.detail)
                )),
                Outcome::AgentFailed => {
                    let mut body = c.detail.clone();
                    if let Some((label, f)) = a.failure {
                        body = format!("{label}: {}", failure_line(f));
                        if let Some(l) = &f.line {
                            body.push_str(&format!("\noffending line: {l}"));
                        }
                        let tail = stderr_tail(&f.stderr);
                        if !tail.trim().is_empty() {
                            body.push_str(&format!("\nstderr (its end):\n{}", tail.trim_end()));
                        }
                    }
                    x.push_str(&format!(
                        "{open}>\n      <error message=\"{}\" type=\"agent failed\">{}</error>\n    </testcase>\n",
                        attr(&super::one_line(&c.detail)),
                        text(&body)
                    ));
                }
            }
        }
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

/// A character XML 1.0 can hold.
fn allowed(c: char) -> bool {
    matches!(c, '\t' | '\n' | '\r')
        || matches!(c, '\u{20}'..='\u{D7FF}' | '\u{E000}'..='\u{FFFD}' | '\u{10000}'..)
}

/// Element text: `&`, `<`, `>` escaped, disallowed characters replaced.
pub fn text(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            c if !allowed(c) => o.push('\u{FFFD}'),
            c => o.push(c),
        }
    }
    o
}

/// An attribute value (double-quoted): also quotes escaped, and line breaks and tabs
/// as character references (attribute normalisation would turn them into spaces).
pub fn attr(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\n' => o.push_str("&#10;"),
            '\r' => o.push_str("&#13;"),
            '\t' => o.push_str("&#9;"),
            c => o.push_str(&text(&c.to_string())),
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_attributes_are_escaped() {
        assert_eq!(text("a < b && c > d"), "a &lt; b &amp;&amp; c &gt; d");
        assert_eq!(text("bell\u{7}\u{1b}[0m"), "bell\u{FFFD}\u{FFFD}[0m");
        assert_eq!(text("tab\tnl\n"), "tab\tnl\n");
        assert_eq!(
            attr("say \"x\"\n'y'"),
            "say &quot;x&quot;&#10;&apos;y&apos;"
        );
        assert_eq!(text("\u{FFFE}"), "\u{FFFD}");
    }
}
