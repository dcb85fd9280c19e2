//! `grades/grades.csv`: one row per agent (named as in the agent x check table), one
//! column per check with the points earned (empty where a check is not about the
//! agent), then `total`, `max`, `status` (`ok` or `agent failed`) and `reason` (the
//! located failure). RFC 4180 quoting (a field with a comma, a quote or a line break
//! is quoted, quotes doubled); text fields that a spreadsheet would read as a formula
//! (starting with `=`, `+`, `-`, `@`, a tab or a carriage return) are prefixed with `'`.
//! Readable by gradebooks and by `pandas.read_csv`.

use super::{AgentGrades, one_line, points};
use crate::analysis::checks::Grading;

/// The CSV text (a header row, then a row per agent; `\n` line ends).
pub fn grades_csv(g: &Grading, agents: &[AgentGrades]) -> String {
    let mut out = String::new();
    let mut header = vec![text("agent")];
    header.extend(g.checks.iter().map(|c| text(c)));
    for h in ["total", "max", "status", "reason"] {
        header.push(h.to_string());
    }
    line(&mut out, &header);
    for a in agents {
        let mut row = vec![text(a.name)];
        for c in &a.checks {
            row.push(c.map(|c| points(c.earned)).unwrap_or_default());
        }
        row.push(points(a.earned));
        row.push(points(g.max_points));
        match &a.failure {
            Some((label, f)) => {
                row.push("agent failed".into());
                row.push(text(&format!(
                    "{}: {}",
                    one_line(label),
                    super::failure_line(f)
                )));
            }
            None => {
                row.push("ok".into());
                row.push(String::new());
            }
        }
        line(&mut out, &row);
    }
    out
}

fn line(out: &mut String, fields: &[String]) {
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(&quote(f));
    }
    out.push('\n');
}

/// A text field made safe from formula injection.
fn text(s: &str) -> String {
    if s.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        format!("'{s}")
    } else {
        s.to_string()
    }
}

/// RFC 4180 quoting.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.starts_with(' ') || s.ends_with(' ') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_quoted_and_formulas_defused() {
        assert_eq!(quote("plain"), "plain");
        assert_eq!(quote("a,b"), "\"a,b\"");
        assert_eq!(quote("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(quote("two\nlines"), "\"two\nlines\"");
        assert_eq!(text("=HYPERLINK(\"x\")"), "'=HYPERLINK(\"x\")");
        assert_eq!(text("-1"), "'-1");
        assert_eq!(text("alice.py"), "alice.py");
    }
}
