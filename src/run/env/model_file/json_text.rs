//! A JSON reader that keeps the position of every value (RFC 8259), for the model
//! files' located errors ([`super::json`]).
//!
//! It is a pull reader: the caller asks for the value it expects (an object, a list, a
//! number, ...) and gets it with its line and column, or a located error saying what was
//! expected and what was found. Nothing is built but what the caller keeps, and the
//! nesting is the caller's: a value of the wrong kind is refused at its first character,
//! so `[[[[...` 100 000 deep where an object is expected costs one byte and no stack.
//! Every object refuses a key it has seen already (`key "0" appears twice, first at
//! line 2, column 9`), at the second key, where `serde_json` would keep the last.
//!
//! Columns count characters (not bytes) from 1; lines count `\n` from 1.

mod scalars;

use std::collections::HashMap;
use std::fmt::Display;

/// A place in a file: line and column from 1; line 0 when there is none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Pos {
    pub line: u32,
    pub col: u32,
}

/// The kind of the next value, for messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Found {
    Object,
    Array,
    String,
    Number,
    Bool,
    Null,
}

impl Found {
    fn describe(self) -> &'static str {
        match self {
            Found::Object => "an object",
            Found::Array => "a list",
            Found::String => "a string",
            Found::Number => "a number",
            Found::Bool => "a boolean",
            Found::Null => "null",
        }
    }
}

/// The text being read, and where the reader is.
pub(super) struct Text<'a> {
    b: &'a [u8],
    i: usize,
    line: u32,
    col: u32,
    name: &'a str,
}

/// Keys an object has had, to refuse one seen twice (a short list, then a map).
#[derive(Default)]
struct Seen {
    few: Vec<(String, Pos)>,
    many: HashMap<String, Pos>,
}

impl Seen {
    /// Where `key` was seen before, or `None` after recording it.
    fn first(&mut self, key: &str, at: Pos) -> Option<Pos> {
        if self.many.is_empty() {
            if let Some(&(_, p)) = self.few.iter().find(|(k, _)| k == key) {
                return Some(p);
            }
            if self.few.len() < 16 {
                self.few.push((key.to_string(), at));
                return None;
            }
            self.many.extend(self.few.drain(..));
        }
        match self.many.get(key) {
            Some(&p) => Some(p),
            None => {
                self.many.insert(key.to_string(), at);
                None
            }
        }
    }
}

impl<'a> Text<'a> {
    /// The text of `bytes` (UTF-8, as RFC 8259 requires; a leading byte-order mark is
    /// skipped), named `name` in messages.
    pub fn new(bytes: &'a [u8], name: &'a str) -> Result<Text<'a>, String> {
        if let Err(e) = std::str::from_utf8(bytes) {
            let mut t = Text {
                b: bytes,
                i: 0,
                line: 1,
                col: 1,
                name,
            };
            while t.i < e.valid_up_to() {
                t.bump();
            }
            return Err(t.syntax("not valid UTF-8 text".into()));
        }
        let i = if bytes.starts_with("\u{feff}".as_bytes()) {
            3
        } else {
            0
        };
        Ok(Text {
            b: bytes,
            i,
            line: 1,
            col: 1,
            name,
        })
    }

    /// `name:line:column: at `path`: message` (the path left out when empty).
    pub fn at(&self, pos: Pos, path: &dyn Display, message: &str) -> String {
        super::here(self.name, pos, &path.to_string(), message)
    }

    fn pos(&self) -> Pos {
        Pos {
            line: self.line,
            col: self.col,
        }
    }

    fn bump(&mut self) {
        match self.b[self.i] {
            b'\n' => {
                self.line = self.line.saturating_add(1);
                self.col = 1;
            }
            // A continuation byte is part of the character before.
            0x80..=0xbf => {}
            _ => self.col = self.col.saturating_add(1),
        }
        self.i += 1;
    }

    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.bump();
        }
    }

    /// What is at the reader, shown: the next character, or the end of the file.
    fn next_shown(&self) -> String {
        match std::str::from_utf8(&self.b[self.i..])
            .ok()
            .and_then(|s| s.chars().next())
        {
            Some(c) => format!("`{}`", crate::text::visible(&c.to_string(), false)),
            None => "the end of the file".into(),
        }
    }

    /// A syntax error here.
    fn syntax(&self, message: String) -> String {
        self.at(
            self.pos(),
            &"",
            &format!("not the JSON expected: {message}"),
        )
    }

    fn expected(&self, what: &str) -> String {
        self.syntax(format!("expected {what}, found {}", self.next_shown()))
    }

    /// The kind of the next value, and its position (after white space).
    pub fn peek(&mut self) -> Result<(Found, Pos), String> {
        self.ws();
        let k = match self.b.get(self.i) {
            Some(b'{') => Found::Object,
            Some(b'[') => Found::Array,
            Some(b'"') => Found::String,
            Some(b'-' | b'0'..=b'9') => Found::Number,
            Some(b't' | b'f') => Found::Bool,
            Some(b'n') => Found::Null,
            _ => return Err(self.expected("a value")),
        };
        Ok((k, self.pos()))
    }

    /// The next value is not of the kind expected: say what it is.
    fn wrong(&mut self, path: &dyn Display, expected: &str) -> String {
        match self.peek() {
            Ok((k, at)) => {
                let found = match k {
                    Found::Number | Found::Bool | Found::Null => {
                        let s = self.i;
                        let mut e = s;
                        while e < self.b.len()
                            && e - s < 40
                            && !matches!(
                                self.b[e],
                                b',' | b']' | b'}' | b' ' | b'\n' | b'\r' | b'\t'
                            )
                        {
                            e += 1;
                        }
                        format!(
                            "{} `{}`",
                            k.describe(),
                            String::from_utf8_lossy(&self.b[s..e])
                        )
                    }
                    k => k.describe().to_string(),
                };
                self.at(at, path, &format!("expected {expected}, found {found}"))
            }
            Err(e) => e,
        }
    }

    /// Consume `word` (`true`, `false`, `null`).
    fn word(&mut self, word: &str) -> Result<(), String> {
        if self.b[self.i..].starts_with(word.as_bytes()) {
            for _ in 0..word.len() {
                self.bump();
            }
            Ok(())
        } else {
            Err(self.expected(&format!("`{word}`")))
        }
    }

    /// `null`, consumed, if that is the next value (an optional field left unset).
    pub fn null(&mut self) -> Result<bool, String> {
        if self.peek()?.0 == Found::Null {
            self.word("null")?;
            return Ok(true);
        }
        Ok(false)
    }

    /// An object: `each(text, key, key's position)` reads each key's value; a key seen
    /// twice is refused. Returns the object's position.
    pub fn object(
        &mut self,
        path: &dyn Display,
        expected: &str,
        mut each: impl FnMut(&mut Self, String, Pos) -> Result<(), String>,
    ) -> Result<Pos, String> {
        let (k, at) = self.peek()?;
        if k != Found::Object {
            return Err(self.wrong(path, expected));
        }
        self.bump();
        let mut seen = Seen::default();
        self.ws();
        if self.b.get(self.i) == Some(&b'}') {
            self.bump();
            return Ok(at);
        }
        loop {
            self.ws();
            if self.b.get(self.i) != Some(&b'"') {
                return Err(self.expected("a key in double quotes"));
            }
            let kpos = self.pos();
            let key = self.string_body()?;
            if let Some(first) = seen.first(&key, kpos) {
                return Err(self.at(
                    kpos,
                    path,
                    &format!(
                        "key \"{}\" appears twice, first at line {}, column {}",
                        crate::text::visible(&key, false),
                        first.line,
                        first.col
                    ),
                ));
            }
            self.ws();
            if self.b.get(self.i) != Some(&b':') {
                return Err(self.expected("`:` after the key"));
            }
            self.bump();
            each(self, key, kpos)?;
            self.ws();
            match self.b.get(self.i) {
                Some(b',') => self.bump(),
                Some(b'}') => {
                    self.bump();
                    return Ok(at);
                }
                _ => return Err(self.expected("`,` or `}`")),
            }
        }
    }

    /// A list: `each(text, index)` reads each element. Returns the list's position and length.
    pub fn array(
        &mut self,
        path: &dyn Display,
        expected: &str,
        mut each: impl FnMut(&mut Self, usize) -> Result<(), String>,
    ) -> Result<(Pos, usize), String> {
        let (k, at) = self.peek()?;
        if k != Found::Array {
            return Err(self.wrong(path, expected));
        }
        self.bump();
        self.ws();
        if self.b.get(self.i) == Some(&b']') {
            self.bump();
            return Ok((at, 0));
        }
        let mut n = 0;
        loop {
            each(self, n)?;
            n += 1;
            self.ws();
            match self.b.get(self.i) {
                Some(b',') => self.bump(),
                Some(b']') => {
                    self.bump();
                    return Ok((at, n));
                }
                _ => return Err(self.expected("`,` or `]`")),
            }
        }
    }

    /// Only white space is left.
    pub fn end(&mut self) -> Result<(), String> {
        self.ws();
        if self.i < self.b.len() {
            return Err(self.syntax(format!(
                "expected the end of the file after the value, found {}",
                self.next_shown()
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> Text<'_> {
        Text::new(s.as_bytes(), "f.json").unwrap()
    }

    #[test]
    fn values_come_with_their_line_and_column_in_characters() {
        let mut t = text("{\n  \"é\": [1.5, \"x\\u00e9\\ud83d\\ude00\",\n true, null]}");
        let mut got = Vec::new();
        t.object(&"", "an object", |t, k, kp| {
            got.push(format!("{k}@{}:{}", kp.line, kp.col));
            t.array(&"", "a list", |t, i| {
                match i {
                    0 => {
                        let (x, p) = t.number(&"", "a number")?;
                        got.push(format!("{x}@{}:{}", p.line, p.col));
                    }
                    1 => {
                        let (s, p) = t.string(&"", "a string")?;
                        got.push(format!("{s}@{}:{}", p.line, p.col));
                    }
                    2 => {
                        let (b, p) = t.boolean(&"", "a boolean")?;
                        got.push(format!("{b}@{}:{}", p.line, p.col));
                    }
                    _ => assert!(t.null()?),
                }
                Ok(())
            })?;
            Ok(())
        })
        .unwrap();
        t.end().unwrap();
        assert_eq!(got, ["é@2:3", "1.5@2:9", "xé😀@2:14", "true@3:2"]);
    }

    #[test]
    fn a_key_seen_twice_is_refused_at_the_second_with_the_first() {
        // Past the short list too: the map keeps the first position.
        let body: Vec<String> = (0..40).map(|i| format!("\"{i}\": 0")).collect();
        for (doc, second) in [
            ("{\"a\": 1,\n \"a\": 2}".to_string(), "2:2"),
            (format!("{{{}, \"30\": 1}}", body.join(", ")), "1:"),
            // The same key once escaped.
            ("{\"0\": 1, \"\\u0030\": 2}".to_string(), "1:10"),
        ] {
            let mut t = text(&doc);
            let e = t
                .object(&"P", "an object", |t, _, _| t.number(&"", "n").map(drop))
                .unwrap_err();
            assert!(e.contains("appears twice, first at line 1"), "{e}");
            assert!(e.starts_with(&format!("f.json:{second}")), "{e}");
            assert!(e.contains("at `P`"), "{e}");
        }
    }

    #[test]
    fn syntax_and_kind_errors_are_located() {
        let cases = [
            (
                "{\"a\" 1}",
                "f.json:1:6: not the JSON expected: expected `:` after the key, found `1`",
            ),
            (
                "{\"a\": 1,}",
                "f.json:1:9: not the JSON expected: expected a key in double quotes",
            ),
            (
                "[1 2]",
                "f.json:1:4: not the JSON expected: expected `,` or `]`",
            ),
            (
                "\n\n  [\"abc",
                "f.json:3:4: not the JSON expected: the string opened here is not closed",
            ),
            ("[01]", "a number may not start with `0`"),
            ("[1.]", "expected a digit after `.`"),
            ("[-]", "expected a digit, found `]`"),
            (
                "[NaN]",
                "f.json:1:2: not the JSON expected: expected a value, found `N`",
            ),
            ("[\"a\nb\"]", "a control character"),
            ("[\"\\ud800\"]", "lone leading surrogate"),
            ("[tru]", "expected `true`"),
        ];
        for (doc, needle) in cases {
            let mut t = text(doc);
            let read = if doc.starts_with('{') {
                t.object(&"", "o", |t, _, _| t.number(&"", "n").map(drop))
                    .map(drop)
            } else {
                t.array(&"x", "a list", |t, _| match t.peek()?.0 {
                    Found::String => t.string(&"", "s").map(drop),
                    Found::Bool => t.boolean(&"", "b").map(drop),
                    _ => t.number(&"", "n").map(drop),
                })
                .map(drop)
            };
            let e = read.and_then(|_| t.end()).unwrap_err();
            assert!(e.contains(needle), "{doc:?}: {needle:?} not in {e:?}");
        }
        let mut t = text("  [1]");
        let e = t
            .object(&"P", "an object of states", |_, _, _| Ok(()))
            .unwrap_err();
        assert_eq!(
            e,
            "f.json:1:3: at `P`: expected an object of states, found a list"
        );
        let mut t = text("[-3]");
        let e = t
            .array(&"", "", |t, _| t.index(&"P.0.0[0][1]", "a state").map(drop))
            .unwrap_err();
        assert_eq!(
            e,
            "f.json:1:2: at `P.0.0[0][1]`: expected a state, found `-3`"
        );
        let mut t = text("[99999999999999999999999]");
        let e = t
            .array(&"", "", |t, _| t.index(&"n", "a count").map(drop))
            .unwrap_err();
        assert!(e.ends_with("which is too large"), "{e}");
        let e = Text::new(b"{\n\xff}", "f.json").err().unwrap();
        assert_eq!(e, "f.json:2:1: not the JSON expected: not valid UTF-8 text");
    }

    #[test]
    fn numbers_are_read_exactly() {
        for s in [
            "0.1",
            "-0.0",
            "1e-320",
            "0.30000000000000004",
            "2.2250738585072014e-308",
            "123456789012345678901234567890",
        ] {
            let doc = format!("[{s}]");
            let mut t = text(&doc);
            let mut x = 0.0;
            t.array(&"", "", |t, _| {
                x = t.number(&"", "n")?.0;
                Ok(())
            })
            .unwrap();
            assert_eq!(x.to_bits(), s.parse::<f64>().unwrap().to_bits(), "{s}");
        }
    }

    #[test]
    fn deep_nesting_is_refused_at_its_first_character_without_recursion() {
        let deep = "[".repeat(100_000);
        let mut t = text(&deep);
        let e = t
            .object(&"", "an object with `P` and `start`", |_, _, _| Ok(()))
            .unwrap_err();
        assert_eq!(
            e,
            "f.json:1:1: expected an object with `P` and `start`, found a list"
        );
    }
}
