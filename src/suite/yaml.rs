//! Reading YAML: the one module that touches the YAML parser.
//!
//! The suite format is read with `serde_yaml` (archived upstream but stable). Everything
//! else in the crate sees a `serde_json::Value` tree, so a maintained fork could be
//! swapped in here without touching anything else.

use serde_json::{Map, Number, Value};

/// A YAML problem: message and 1-based (line, column) where known.
#[derive(Debug, Clone, PartialEq)]
pub struct YamlError {
    pub message: String,
    pub line: Option<(usize, usize)>,
    /// The path of the offending value (`a.b[2]`), for problems found after parsing.
    pub path: Option<String>,
}

fn at(path: &str, message: String) -> YamlError {
    YamlError {
        message,
        line: None,
        path: Some(path.to_string()),
    }
}

/// The deepest nesting of mappings and lists a suite may have.
pub const MAX_DEPTH: usize = 64;

/// Find flow collections (`[`, `{`) nested deeper than [`MAX_DEPTH`] with a linear scan,
/// before the parser (which takes very long on deep flow nesting) sees the text.
fn check_flow_depth(text: &str) -> Result<(), YamlError> {
    let (mut depth, mut quote, mut line, mut col) = (0usize, None::<char>, 1usize, 0usize);
    let mut prev = ' ';
    let mut comment = false;
    for c in text.chars() {
        col += 1;
        if c == '\n' {
            line += 1;
            col = 0;
            comment = false;
            prev = c;
            continue;
        }
        if comment {
            continue;
        }
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '#') if prev.is_whitespace() => comment = true,
            (None, '"' | '\'') if depth > 0 || prev.is_whitespace() || prev == ':' => {
                quote = Some(c)
            }
            (None, '[' | '{') => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(YamlError {
                        message: format!("lists and mappings nested more than {MAX_DEPTH} deep"),
                        line: Some((line, col)),
                        path: None,
                    });
                }
            }
            (None, ']' | '}') => depth = depth.saturating_sub(1),
            _ => {}
        }
        prev = c;
    }
    Ok(())
}

/// Parse YAML text into a JSON value tree (mapping keys become strings).
pub fn parse(text: &str) -> Result<Value, YamlError> {
    check_flow_depth(text)?;
    let v: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| {
        let line = e.location().map(|l| (l.line(), l.column()));
        // serde_yaml appends " at line L column C"; the location is reported separately.
        let mut message = e.to_string();
        if let Some(i) = message.find(" at line ") {
            message.truncate(i);
        }
        let (message, line) = explain(text, message, line);
        YamlError {
            message: format!("YAML syntax error: {message}"),
            line,
            path: None,
        }
    })?;
    to_json(v, "", 0)
}

/// The parser's message made actionable for the usual causes (tabs, mis-indented keys, a
/// key without `:`), with the location moved to the line at fault.
fn explain(
    text: &str,
    message: String,
    line: Option<(usize, usize)>,
) -> (String, Option<(usize, usize)>) {
    let lines: Vec<&str> = text.lines().collect();
    let upto = line.map_or(lines.len(), |(l, _)| l.min(lines.len()));
    // A tab in the indentation of any line up to the error is the cause.
    if let Some((i, col)) = lines[..upto].iter().enumerate().find_map(|(i, l)| {
        let lead = l.len() - l.trim_start_matches([' ', '\t']).len();
        l[..lead].find('\t').map(|c| (i, c))
    }) {
        return (
            "tabs are not allowed for indentation in YAML; use spaces".to_string(),
            Some((i + 1, col + 1)),
        );
    }
    let Some((l, c)) = line else {
        return (message, line);
    };
    let indent = |s: &str| s.len() - s.trim_start().len();
    let blank = |s: &str| s.trim().is_empty() || s.trim_start().starts_with('#');
    if message.starts_with("mapping values are not allowed") {
        if let Some(t) = lines.get(l - 1) {
            return (
                format!(
                    "{message}: the key on this line is likely indented wrongly; the keys of one mapping line up in one column, and a line indented deeper than the key above it continues that key's value"
                ),
                Some((l, indent(t) + 1)),
            );
        }
    } else if message.starts_with("could not find expected ':'") {
        // The parser notices on the next line; the key without `:` is the line before.
        if let Some(i) = (0..l.saturating_sub(1)).rev().find(|&i| !blank(lines[i])) {
            return (
                format!(
                    "{message}: this line is neither `key: value` nor a list item `- ...`; a key needs a `:` after it"
                ),
                Some((i + 1, indent(lines[i]) + 1)),
            );
        }
    } else if message.starts_with("did not find expected key")
        || message.starts_with("did not find expected '-' indicator")
    {
        return (
            format!(
                "{message}: the indentation is likely wrong here; the keys of one mapping (and the `- ` items of one list) line up in one column"
            ),
            Some((l, c)),
        );
    }
    (message, line)
}

/// Parse a single value given on the command line (`--set path=VALUE`): YAML scalar or
/// flow syntax, so `0.1`, `true`, `[1, 2]` and `{kind: greedy}` all work.
pub fn parse_value(text: &str) -> Result<Value, YamlError> {
    if text.trim().is_empty() {
        return Ok(Value::String(String::new()));
    }
    parse(text)
}

fn to_json(v: serde_yaml::Value, path: &str, depth: usize) -> Result<Value, YamlError> {
    use serde_yaml::Value as Y;
    if depth > MAX_DEPTH {
        return Err(at(
            path,
            format!("lists and mappings nested more than {MAX_DEPTH} deep"),
        ));
    }
    Ok(match v {
        Y::Null => Value::Null,
        Y::Bool(b) => Value::Bool(b),
        Y::Number(n) => {
            if let Some(i) = n.as_u64() {
                Value::Number(i.into())
            } else if let Some(i) = n.as_i64() {
                Value::Number(i.into())
            } else {
                let f = n.as_f64().unwrap_or(f64::NAN);
                match Number::from_f64(f) {
                    Some(n) => Value::Number(n),
                    None => {
                        return Err(at(path, format!("expected a finite number, found {f}")));
                    }
                }
            }
        }
        Y::String(s) => Value::String(s),
        Y::Sequence(items) => {
            let mut out = Vec::with_capacity(items.len());
            for (i, item) in items.into_iter().enumerate() {
                out.push(to_json(item, &format!("{path}[{i}]"), depth + 1)?);
            }
            Value::Array(out)
        }
        Y::Mapping(m) => {
            let mut out = Map::new();
            for (k, v) in m {
                let key = match k {
                    Y::String(s) => s,
                    Y::Number(n) => n.to_string(),
                    Y::Bool(b) => b.to_string(),
                    other => {
                        return Err(at(
                            path,
                            format!("mapping keys must be plain strings, found {other:?}"),
                        ));
                    }
                };
                if key == "<<" {
                    return Err(at(
                        path,
                        "YAML merge keys (`<<`) are not supported; write the keys out".into(),
                    ));
                }
                let child = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                let value = to_json(v, &child, depth + 1)?;
                out.insert(key, value);
            }
            Value::Object(out)
        }
        Y::Tagged(t) => {
            return Err(at(
                path,
                format!("YAML tags are not supported, found `{}`", t.tag),
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_documents() {
        let v = parse("a: 1\nb: [0.5, x]\nc: {d: true}\n").unwrap();
        assert_eq!(v["a"], 1);
        assert_eq!(v["b"][0], 0.5);
        assert_eq!(v["b"][1], "x");
        assert_eq!(v["c"]["d"], true);
    }

    #[test]
    fn syntax_errors_have_a_line() {
        let e = parse("a: 1\nb: [1, 2\nc: 3\n").unwrap_err();
        assert!(e.line.is_some(), "{e:?}");
        assert!(e.message.starts_with("YAML syntax error"), "{e:?}");
    }

    #[test]
    fn deep_nesting_is_refused_quickly() {
        let t = std::time::Instant::now();
        let deep = format!("a: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
        let e = parse(&deep).unwrap_err();
        assert!(e.message.contains("nested more than"), "{e:?}");
        assert_eq!(e.line, Some((1, 4 + MAX_DEPTH)));
        let mut block = String::new();
        for i in 0..200 {
            block.push_str(&" ".repeat(i));
            block.push_str("k:\n");
        }
        assert!(parse(&block).is_err());
        assert!(t.elapsed().as_secs() < 5);
        // Brackets in quotes and comments do not count.
        let q = format!("a: \"{}\" # {}\nb: [1]\n", "[".repeat(100), "{".repeat(100));
        assert!(parse(&q).is_ok());
    }

    #[test]
    fn syntax_errors_are_explained_at_the_line_at_fault() {
        let e = parse("a: 1\nb:\n\tc: 2\n").unwrap_err();
        assert!(e.message.contains("tabs are not allowed"), "{e:?}");
        assert_eq!(e.line, Some((3, 1)));
        let e = parse("a: 1\nb: 2\n  c: 3\n").unwrap_err();
        assert!(e.message.contains("likely indented wrongly"), "{e:?}");
        assert_eq!(e.line, Some((3, 3)));
        let e = parse("a: 1\nfoo\n\nb: 2\n").unwrap_err();
        assert!(e.message.contains("a key needs a `:`"), "{e:?}");
        assert_eq!(e.line.map(|l| l.0), Some(2));
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        assert!(parse("a: .nan\n").is_err());
        assert!(parse("a: .inf\n").is_err());
    }
}
