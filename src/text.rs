//! Text that came from outside (a suite, an agent's output) made safe to show anywhere:
//! control characters and bidirectional overrides replaced by visible escapes, so that
//! nothing a suite or an agent supplies can move a terminal's cursor, set its title,
//! make an SVG or XML file malformed, or reorder what a reader sees. Each destination
//! still escapes its own syntax (Markdown, HTML, XML, CSV) on top of this.

use std::borrow::Cow;

/// Whether `c` must not reach an output as it is: C0 and C1 controls and DEL (except
/// newline and tab when `lines`), and the bidirectional embeddings, overrides and
/// isolates (U+202A-U+202E, U+2066-U+2069).
pub fn is_unsafe(c: char, lines: bool) -> bool {
    match c {
        '\n' | '\t' => !lines,
        '\u{0}'..='\u{1f}' | '\u{7f}'..='\u{9f}' => true,
        '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' => true,
        _ => false,
    }
}

/// `s` with every unsafe character written as a visible escape (`\u{1b}`); newlines
/// and tabs kept when `lines`.
pub fn visible(s: &str, lines: bool) -> Cow<'_, str> {
    if !s.chars().any(|c| is_unsafe(c, lines)) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_unsafe(c, lines) {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// The first unsafe character of `s` (`\n` and `\t` allowed when `lines`), for a
/// located refusal.
pub fn first_unsafe(s: &str, lines: bool) -> Option<char> {
    s.chars().find(|&c| is_unsafe(c, lines))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_and_overrides_become_visible() {
        let cases = [
            ("plain", "plain"),
            ("\u{1b}]0;pwned\u{7}", "\\u{1b}]0;pwned\\u{7}"),
            ("a\u{0}b", "a\\u{0}b"),
            ("evil\u{202e}txt.exe", "evil\\u{202e}txt.exe"),
            ("iso\u{2066}x\u{2069}", "iso\\u{2066}x\\u{2069}"),
            ("del\u{7f} c1\u{9b}", "del\\u{7f} c1\\u{9b}"),
            ("line\nnext\ttab", "line\\u{a}next\\u{9}tab"),
            ("naïve é 日本", "naïve é 日本"),
        ];
        for (s, want) in cases {
            assert_eq!(visible(s, false), want, "{s:?}");
        }
        assert_eq!(visible("a\nb\tc\u{1b}", true), "a\nb\tc\\u{1b}");
        assert_eq!(first_unsafe("ok\nfine", true), None);
        assert_eq!(first_unsafe("x\u{202e}", true), Some('\u{202e}'));
    }
}
