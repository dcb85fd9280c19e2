//! Reading YAML: the one module that touches the YAML parser.
//!
//! The suite format is read with `serde_yaml` (archived upstream but stable). Everything
//! else in the crate sees a `serde_json::Value` tree, so a maintained fork could be
//! swapped in here without touching anything else.

use serde_json::{Map, Number, Value};
use std::cell::RefCell;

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

/// The most values anchors and aliases may add to a document beyond those written in it:
/// an alias repeats its anchor's values, so a few lines of aliases of aliases (an "alias
/// bomb") could otherwise expand to billions.
pub const MAX_ALIAS_VALUES: u64 = 1_000_000;

/// Parse YAML text into a JSON value tree (mapping keys become strings).
///
/// The tree is built straight from the parser's events (`Node`), counting values: a
/// document may hold the values written in it (at most one per byte) plus
/// [`MAX_ALIAS_VALUES`], and a refusal names the path being built, so it is located at the
/// alias that went over.
pub fn parse(text: &str) -> Result<Value, YamlError> {
    check_flow_depth(text)?;
    let state = RefCell::new(State {
        path: Vec::new(),
        values: 0,
        budget: (text.len() as u64).saturating_add(MAX_ALIAS_VALUES),
        failed: None,
    });
    let de = serde_yaml::Deserializer::from_str(text);
    let r = serde::de::DeserializeSeed::deserialize(Node { state: &state }, de);
    let st = state.into_inner();
    match r {
        Ok(v) => Ok(v.unwrap_or(Value::Null)),
        Err(e) => {
            if let Some((path, message)) = st.failed {
                return Err(at(&path, message));
            }
            let line = e.location().map(|l| (l.line(), l.column()));
            // serde_yaml appends " at line L column C"; the location is reported separately.
            let mut message = e.to_string();
            if let Some(i) = message.find(" at line ") {
                message.truncate(i);
            }
            if message.starts_with("repetition limit exceeded") {
                // The parser's own alias limit: located at the path being built.
                return Err(at(
                    &show(&st.path),
                    format!(
                        "YAML aliases repeat their anchors too often (an alias bomb?); a suite's aliases may add at most {MAX_ALIAS_VALUES} values"
                    ),
                ));
            }
            let (message, line) = explain(text, message, line);
            Err(YamlError {
                message: format!("YAML syntax error: {message}"),
                line,
                path: None,
            })
        }
    }
}

/// The parse's shared state: the path being built, the values so far, and the problem
/// found by a `Node` (its path and message), if any.
struct State {
    path: Vec<Seg>,
    values: u64,
    budget: u64,
    failed: Option<(String, String)>,
}

enum Seg {
    Key(String),
    Index(usize),
}

fn show(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// One value of the document, at the state's path; `None` for an empty document.
struct Node<'a> {
    state: &'a RefCell<State>,
}

impl Node<'_> {
    /// Fail with `message` at the current path.
    fn fail<E: serde::de::Error>(&self, message: String) -> E {
        let mut st = self.state.borrow_mut();
        let path = show(&st.path);
        st.failed = Some((path, message.clone()));
        E::custom(message)
    }

    /// Refuse a string (a value or a key) holding a control character or a
    /// bidirectional override ([`crate::text::is_unsafe`]; newlines and tabs are text):
    /// it would reach terminals, reports and figures.
    fn printable<E: serde::de::Error>(&self, s: &str) -> Result<(), E> {
        match crate::text::first_unsafe(s, true) {
            None => Ok(()),
            Some(c) => Err(self.fail(format!(
                "a string holds the control character or bidirectional override U+{:04X}, which would reach terminals, reports and figures as it is; remove it",
                c as u32
            ))),
        }
    }

    /// Count one more value against the budget.
    fn count<E: serde::de::Error>(&self) -> Result<(), E> {
        let over = {
            let mut st = self.state.borrow_mut();
            st.values += 1;
            st.values > st.budget
        };
        if over {
            return Err(self.fail(format!(
                "YAML aliases expand to too many values (an alias bomb?); a suite's aliases may add at most {MAX_ALIAS_VALUES} values to those written"
            )));
        }
        Ok(())
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Node<'_> {
    type Value = Option<Value>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        if self.state.borrow().path.len() > MAX_DEPTH {
            return Err(self.fail(format!(
                "lists and mappings nested more than {MAX_DEPTH} deep"
            )));
        }
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Node<'_> {
    type Value = Option<Value>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a YAML value")
    }
    fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<Self::Value, E> {
        self.count()?;
        Ok(Some(Value::Bool(b)))
    }
    fn visit_i64<E: serde::de::Error>(self, i: i64) -> Result<Self::Value, E> {
        self.count()?;
        Ok(Some(Value::Number(i.into())))
    }
    fn visit_u64<E: serde::de::Error>(self, u: u64) -> Result<Self::Value, E> {
        self.count()?;
        Ok(Some(Value::Number(u.into())))
    }
    fn visit_i128<E: serde::de::Error>(self, i: i128) -> Result<Self::Value, E> {
        self.visit_f64(i as f64)
    }
    fn visit_u128<E: serde::de::Error>(self, u: u128) -> Result<Self::Value, E> {
        self.visit_f64(u as f64)
    }
    fn visit_f64<E: serde::de::Error>(self, f: f64) -> Result<Self::Value, E> {
        self.count()?;
        match Number::from_f64(f) {
            Some(n) => Ok(Some(Value::Number(n))),
            None => Err(self.fail(format!("expected a finite number, found {f}"))),
        }
    }
    fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Self::Value, E> {
        self.count()?;
        self.printable(s)?;
        Ok(Some(Value::String(s.to_string())))
    }
    fn visit_string<E: serde::de::Error>(self, s: String) -> Result<Self::Value, E> {
        self.count()?;
        self.printable(&s)?;
        Ok(Some(Value::String(s)))
    }
    fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
        self.count()?;
        Ok(Some(Value::Null))
    }
    fn visit_none<E: serde::de::Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        serde::de::DeserializeSeed::deserialize(self, d)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        self.count()?;
        let mut out = Vec::new();
        loop {
            self.state.borrow_mut().path.push(Seg::Index(out.len()));
            let Some(item) = seq.next_element_seed(Node { state: self.state })? else {
                self.state.borrow_mut().path.pop();
                break;
            };
            self.state.borrow_mut().path.pop();
            out.push(item.unwrap_or(Value::Null));
        }
        Ok(Some(Value::Array(out)))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        self.count()?;
        let mut out = Map::new();
        while let Some(key) = map.next_key_seed(Node { state: self.state })? {
            let key = match key.unwrap_or(Value::Null) {
                Value::String(s) => s,
                Value::Number(n) => n.to_string(),
                Value::Bool(b) => b.to_string(),
                other => {
                    return Err(self.fail(format!(
                        "mapping keys must be plain strings, found {}",
                        match other {
                            Value::Null => "null",
                            Value::Array(_) => "a list",
                            _ => "a mapping",
                        }
                    )));
                }
            };
            if key == "<<" {
                return Err(self
                    .fail("YAML merge keys (`<<`) are not supported; write the keys out".into()));
            }
            self.state.borrow_mut().path.push(Seg::Key(key.clone()));
            if out.contains_key(&key) {
                return Err(self.fail(format!(
                    "duplicate key `{key}`: a mapping names each key once"
                )));
            }
            let value = map.next_value_seed(Node { state: self.state })?;
            self.state.borrow_mut().path.pop();
            out.insert(key, value.unwrap_or(Value::Null));
        }
        Ok(Some(Value::Object(out)))
    }
    fn visit_enum<A: serde::de::EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
        let (tag, _) = data.variant::<String>()?;
        let tag = if tag.starts_with('!') {
            tag
        } else {
            format!("!{tag}")
        };
        Err(self.fail(format!("YAML tags are not supported, found `{tag}`")))
    }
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
