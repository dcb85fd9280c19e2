//! Errors shared across the pipeline and the process exit codes they map to.
//!
//! Exit codes (documented in `--help` and the README):
//! * `0` success;
//! * `1` a check or verification failed (grading checks, `verify` differences);
//! * `2` invalid input or usage (bad suite file, bad flag, unreadable file);
//! * `3` an internal or I/O failure not caused by the input (a disk that fills up while
//!   writing outputs, say);
//! * `4` `run` finished and wrote its report, but a configuration failed (an external
//!   agent that crashed, timed out or broke the protocol) and no grading check failed
//!   (a failed check on it gives `1`).

use std::fmt;

/// Exit code: success.
pub const EXIT_OK: i32 = 0;
/// Exit code: a grading check or a verification failed.
pub const EXIT_CHECK_FAILED: i32 = 1;
/// Exit code: invalid input or usage.
pub const EXIT_INVALID: i32 = 2;
/// Exit code: an internal or I/O failure not caused by the input.
pub const EXIT_INTERNAL: i32 = 3;
/// Exit code: a run's configuration failed (an external agent), no check failed.
pub const EXIT_CONFIG_FAILED: i32 = 4;

/// One problem found in a suite file, with enough context to fix it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Diagnostic {
    /// The file the problem is in (as the user named it).
    pub file: String,
    /// 1-based line and column, where the problem has one.
    pub line: Option<(usize, usize)>,
    /// The path inside the suite, like `experiments[2].grid.learning_rate[1]`.
    pub path: String,
    /// What is wrong: what was expected and what was found.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((l, c)) = self.line {
            write!(f, ":{l}:{c}")?;
        }
        if self.path.is_empty() {
            write!(f, ": {}", self.message)
        } else {
            write!(f, ": {}: {}", self.path, self.message)
        }
    }
}

/// The error type of the library.
#[derive(Debug)]
pub enum Error {
    /// The suite (or a `--set` override) is invalid; every problem found is listed.
    Invalid(Vec<Diagnostic>),
    /// Bad usage or input that is not a suite problem (a missing results file, say).
    Usage(String),
    /// An I/O or internal failure.
    Internal(String),
}

impl Error {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Invalid(_) | Error::Usage(_) => EXIT_INVALID,
            Error::Internal(_) => EXIT_INTERNAL,
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        Error::Internal(format!("{}: {e}", path.display()))
    }
}

impl Diagnostic {
    /// The line this diagnostic points at, from `source` (the text of its file), with a
    /// caret under the column, rustc style:
    ///
    /// ```text
    ///    |
    /// 16 |         policy.epsilon: [0.01, 1.5]
    ///    |                                ^
    /// ```
    pub fn snippet(&self, source: &str) -> Option<String> {
        let (l, c) = self.line?;
        let text = source.lines().nth(l.checked_sub(1)?)?;
        // Tabs are shown as one space so that the caret lines up.
        let shown: String = text
            .chars()
            .map(|ch| if ch == '\t' { ' ' } else { ch })
            .collect();
        let gutter = " ".repeat(l.to_string().len());
        let caret_at = c.saturating_sub(1).min(shown.chars().count());
        Some(format!(
            "{gutter} |\n{l} | {shown}\n{gutter} | {}^",
            " ".repeat(caret_at)
        ))
    }
}

impl Error {
    /// The error as printed for a person: like `Display`, with the offending line and a
    /// caret under every located diagnostic whose file is one of `sources` (file as named
    /// in diagnostics, its text).
    pub fn render(&self, sources: &[(String, String)]) -> String {
        let Error::Invalid(ds) = self else {
            return self.to_string();
        };
        let mut out = String::new();
        for (i, d) in ds.iter().enumerate() {
            if i > 0 {
                out.push('\n');
            }
            out.push_str(&format!("error: {d}"));
            if let Some(snippet) = sources
                .iter()
                .find(|(f, _)| *f == d.file)
                .and_then(|(_, text)| d.snippet(text))
            {
                out.push('\n');
                out.push_str(&snippet);
            }
        }
        out
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid(ds) => {
                for (i, d) in ds.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "error: {d}")?;
                }
                Ok(())
            }
            Error::Usage(m) => write!(f, "error: {m}"),
            Error::Internal(m) => write!(f, "error: {m}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn located_errors_show_their_line_with_a_caret() {
        let d = Diagnostic {
            file: "s.yaml".into(),
            line: Some((2, 7)),
            path: "b".into(),
            message: "expected a number".into(),
        };
        let e = Error::Invalid(vec![d]);
        let sources = [("s.yaml".to_string(), "a: 1\nb:    x\n".to_string())];
        assert_eq!(
            e.render(&sources),
            "error: s.yaml:2:7: b: expected a number\n  |\n2 | b:    x\n  |       ^"
        );
        // Without the source (or a line), the plain form.
        assert_eq!(e.render(&[]), e.to_string());
    }
}
