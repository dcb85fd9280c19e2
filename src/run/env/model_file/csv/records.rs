//! The records of a CSV text, one at a time (RFC 4180, as [`super`] describes):
//! each field's text with its quotes removed and trimmed, and where it starts, the line
//! and column of every refusal (an unclosed quote, a quote inside an unquoted field, text
//! after a closing quote).

use super::super::here;
use super::super::json_text::Pos;
use std::borrow::Cow;

/// One field of a record: its text (quotes removed, doubled quotes made single, white
/// space trimmed) and where it starts (a later line than its record's after a line
/// break inside quotes).
pub(super) struct Field<'a> {
    pub(super) text: Cow<'a, str>,
    pub(super) at: Pos,
}

/// The records of a CSV text, one at a time, with their positions.
pub(super) struct Records<'a> {
    s: &'a str,
    i: usize,
    line: u32,
    /// A byte of the current line and its column, the last asked for: columns are
    /// counted on from there, so a long line is counted once, not once per field.
    mark: (usize, u32),
    /// Fields of the current record past the seventh: counted, not kept.
    extra: usize,
    name: &'a str,
}

impl<'a> Records<'a> {
    /// The records of `s`, a text of the file named `name`, from its start.
    pub(super) fn new(s: &'a str, name: &'a str) -> Self {
        Records {
            s,
            i: 0,
            line: 1,
            mark: (0, 1),
            extra: 0,
            name,
        }
    }

    /// The column of byte `at` of the current line (at or after the last one asked for).
    fn col(&mut self, at: usize) -> u32 {
        let (from, col) = self.mark;
        let more = self.s.get(from..at).map_or(0, |t| t.chars().count());
        let col = col.saturating_add(u32::try_from(more).unwrap_or(u32::MAX));
        self.mark = (at, col);
        col
    }

    fn newline(&mut self, after: usize) {
        self.line = self.line.saturating_add(1);
        self.mark = (after, 1);
    }

    /// Keep a field, or count it past the seventh (a record of millions of commas is
    /// refused by its count, without holding its fields).
    fn keep(&mut self, fields: &mut Vec<Field<'a>>, f: Field<'a>) {
        if fields.len() < 7 {
            fields.push(f);
        } else {
            self.extra += 1;
        }
    }

    fn error(&self, line: u32, col: u32, message: &str) -> String {
        here(self.name, Pos { line, col }, "", message)
    }

    /// The next record's fields into `fields` (the first seven), and its line and number
    /// of fields; `None` at the end.
    pub(super) fn next(
        &mut self,
        fields: &mut Vec<Field<'a>>,
    ) -> Result<Option<(u32, usize)>, String> {
        fields.clear();
        self.extra = 0;
        let b = self.s.as_bytes();
        if self.i >= b.len() {
            return Ok(None);
        }
        let line = self.line;
        loop {
            // White space before the field.
            let mut j = self.i;
            while j < b.len() && matches!(b[j], b' ' | b'\t') {
                j += 1;
            }
            if b.get(j) == Some(&b'"') {
                let (open_line, open_col) = (self.line, self.col(j));
                let mut k = j + 1;
                let mut doubled = false;
                loop {
                    match b.get(k) {
                        None => {
                            return Err(self.error(
                                open_line,
                                open_col,
                                "the quote opened here is not closed: expected a closing `\"` (a quote inside a quoted field is written `\"\"`)",
                            ));
                        }
                        Some(b'"') if b.get(k + 1) == Some(&b'"') => {
                            doubled = true;
                            k += 2;
                        }
                        Some(b'"') => break,
                        Some(b'\n') => {
                            k += 1;
                            self.newline(k);
                        }
                        Some(_) => k += 1,
                    }
                }
                let inner = &self.s[j + 1..k];
                let text = if doubled {
                    Cow::Owned(inner.replace("\"\"", "\"").trim().to_string())
                } else {
                    Cow::Borrowed(inner.trim())
                };
                self.keep(
                    fields,
                    Field {
                        text,
                        at: Pos {
                            line: open_line,
                            col: open_col,
                        },
                    },
                );
                k += 1;
                while k < b.len() && matches!(b[k], b' ' | b'\t') {
                    k += 1;
                }
                self.i = k;
                match b.get(k) {
                    None | Some(b'\n') | Some(b',') => {}
                    Some(b'\r') if b.get(k + 1) == Some(&b'\n') => {}
                    Some(_) => {
                        let c = self.s[k..].chars().next().unwrap_or(' ');
                        let col = self.col(k);
                        return Err(self.error(
                            self.line,
                            col,
                            &format!(
                                "expected `,` or the end of the line after the closing quote of the field opened at line {open_line}, column {open_col}, found `{}` (is a closing quote missing in that field?)",
                                crate::text::visible(&c.to_string(), false),
                            ),
                        ));
                    }
                }
            } else {
                let mut k = j;
                while k < b.len() && !matches!(b[k], b',' | b'\n') {
                    if b[k] == b'"' {
                        let col = self.col(k);
                        return Err(self.error(
                            self.line,
                            col,
                            "a quote inside an unquoted field: quote the whole field (`\"...\"`), writing a quote inside it as `\"\"`",
                        ));
                    }
                    k += 1;
                }
                let at = Pos {
                    line: self.line,
                    col: self.col(j),
                };
                let text = Cow::Borrowed(self.s[self.i..k].trim());
                self.keep(fields, Field { text, at });
                self.i = k;
            }
            // After the field: a comma, the end of the record or of the text.
            match b.get(self.i) {
                Some(b',') => self.i += 1,
                Some(b'\r') => {
                    // `\r\n` (checked above for a quoted field).
                    self.i += 2;
                    self.newline(self.i);
                    return Ok(Some((line, fields.len() + self.extra)));
                }
                Some(b'\n') => {
                    self.i += 1;
                    self.newline(self.i);
                    return Ok(Some((line, fields.len() + self.extra)));
                }
                _ => return Ok(Some((line, fields.len() + self.extra))),
            }
        }
    }
}
