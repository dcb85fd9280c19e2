//! The scalars of JSON for [`super::Text`]: numbers (JSON's grammar, read as the
//! nearest double), whole numbers, booleans and strings with their escapes.

use super::{Found, Pos, Text};
use std::fmt::Display;

impl<'a> Text<'a> {
    /// The text of a number (JSON's grammar, checked), and whether it is a whole number
    /// written without fraction or exponent.
    fn number_text(&mut self) -> Result<(&'a str, bool), String> {
        let b = self.b;
        let s = self.i;
        let digits = |t: &mut Self| {
            let from = t.i;
            while t.i < b.len() && b[t.i].is_ascii_digit() {
                t.bump();
            }
            t.i > from
        };
        if b.get(self.i) == Some(&b'-') {
            self.bump();
        }
        let lead = self.i;
        if !digits(self) {
            return Err(self.expected("a digit"));
        }
        if b[lead] == b'0' && self.i > lead + 1 {
            return Err(self.at(
                self.pos(),
                &"",
                "not the JSON expected: a number may not start with `0` followed by digits",
            ));
        }
        let mut whole = true;
        if b.get(self.i) == Some(&b'.') {
            whole = false;
            self.bump();
            if !digits(self) {
                return Err(self.expected("a digit after `.`"));
            }
        }
        if matches!(b.get(self.i), Some(b'e' | b'E')) {
            whole = false;
            self.bump();
            if matches!(b.get(self.i), Some(b'+' | b'-')) {
                self.bump();
            }
            if !digits(self) {
                return Err(self.expected("a digit in the exponent"));
            }
        }
        // The grammar above is ASCII.
        let text = std::str::from_utf8(&b[s..self.i]).unwrap_or_default();
        Ok((text, whole))
    }

    /// A number (read exactly: the nearest double, as Rust and Python read it).
    pub fn number(&mut self, path: &dyn Display, expected: &str) -> Result<(f64, Pos), String> {
        let (k, at) = self.peek()?;
        if k != Found::Number {
            return Err(self.wrong(path, expected));
        }
        let (text, _) = self.number_text()?;
        match text.parse::<f64>() {
            Ok(x) => Ok((x, at)),
            Err(_) => Err(self.at(at, path, &format!("expected {expected}, found `{text}`"))),
        }
    }

    /// A whole number >= 0 written without fraction or exponent.
    pub fn index(&mut self, path: &dyn Display, expected: &str) -> Result<(u64, Pos), String> {
        let (k, at) = self.peek()?;
        if k != Found::Number {
            return Err(self.wrong(path, expected));
        }
        let (text, whole) = self.number_text()?;
        match text.parse::<u64>() {
            Ok(x) if whole => Ok((x, at)),
            _ => {
                let shown: String = text.chars().take(40).collect();
                Err(self.at(
                    at,
                    path,
                    &format!(
                        "expected {expected}, found `{shown}`{}",
                        if whole && !text.starts_with('-') {
                            ", which is too large"
                        } else {
                            ""
                        }
                    ),
                ))
            }
        }
    }

    /// `true` or `false`.
    pub fn boolean(&mut self, path: &dyn Display, expected: &str) -> Result<(bool, Pos), String> {
        let (k, at) = self.peek()?;
        if k != Found::Bool {
            return Err(self.wrong(path, expected));
        }
        if self.b[self.i] == b't' {
            self.word("true")?;
            Ok((true, at))
        } else {
            self.word("false")?;
            Ok((false, at))
        }
    }

    /// A string.
    pub fn string(&mut self, path: &dyn Display, expected: &str) -> Result<(String, Pos), String> {
        let (k, at) = self.peek()?;
        if k != Found::String {
            return Err(self.wrong(path, expected));
        }
        Ok((self.string_body()?, at))
    }

    /// The string at the reader (at its opening quote), its escapes decoded.
    pub(super) fn string_body(&mut self) -> Result<String, String> {
        let open = self.pos();
        self.bump();
        let mut out = String::new();
        loop {
            let run = self.i;
            while self.i < self.b.len() && !matches!(self.b[self.i], b'"' | b'\\' | 0..=0x1f) {
                self.bump();
            }
            // Whole characters: the run stops only at ASCII bytes.
            out.push_str(std::str::from_utf8(&self.b[run..self.i]).unwrap_or_default());
            match self.b.get(self.i) {
                None => {
                    return Err(self.at(
                        open,
                        &"",
                        "not the JSON expected: the string opened here is not closed",
                    ));
                }
                Some(b'"') => {
                    self.bump();
                    return Ok(out);
                }
                Some(b'\\') => {
                    self.bump();
                    let c = self.escape()?;
                    out.push(c);
                }
                Some(_) => {
                    return Err(self.syntax(
                        "a control character (such as a line break) inside a string; write it as an escape (`\\n`)".into(),
                    ));
                }
            }
        }
    }

    /// The character of an escape (after its backslash).
    fn escape(&mut self) -> Result<char, String> {
        let c = match self.b.get(self.i) {
            Some(b'"') => '"',
            Some(b'\\') => '\\',
            Some(b'/') => '/',
            Some(b'b') => '\u{8}',
            Some(b'f') => '\u{c}',
            Some(b'n') => '\n',
            Some(b'r') => '\r',
            Some(b't') => '\t',
            Some(b'u') => {
                self.bump();
                let hi = self.hex4()?;
                if (0xdc00..0xe000).contains(&hi) {
                    return Err(self.syntax("a lone trailing surrogate in `\\u` escapes".into()));
                }
                if (0xd800..0xdc00).contains(&hi) {
                    if !self.b[self.i..].starts_with(b"\\u") {
                        return Err(self.syntax("a lone leading surrogate in `\\u` escapes".into()));
                    }
                    self.bump();
                    self.bump();
                    let lo = self.hex4()?;
                    if !(0xdc00..0xe000).contains(&lo) {
                        return Err(self.syntax("a lone leading surrogate in `\\u` escapes".into()));
                    }
                    let c = 0x10000 + ((hi - 0xd800) << 10) + (lo - 0xdc00);
                    return char::from_u32(c)
                        .ok_or_else(|| self.syntax("an invalid escape".into()));
                }
                return char::from_u32(hi).ok_or_else(|| self.syntax("an invalid escape".into()));
            }
            _ => return Err(self.expected("an escape (`\\\"`, `\\\\`, `\\n`, `\\u0030`, ...)")),
        };
        self.bump();
        Ok(c)
    }

    fn hex4(&mut self) -> Result<u32, String> {
        let mut v = 0u32;
        for _ in 0..4 {
            let d = match self.b.get(self.i) {
                Some(c) if c.is_ascii_hexdigit() => (*c as char).to_digit(16).unwrap_or(0),
                _ => return Err(self.expected("four hexadecimal digits after `\\u`")),
            };
            v = v * 16 + d;
            self.bump();
        }
        Ok(v)
    }
}
