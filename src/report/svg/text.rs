//! Text metrics: estimated advance widths (no font is measured, so output cannot depend
//! on the machine's fonts).

/// Advance width, in em, of `c` in DejaVu Sans (the first and widest of the figures'
/// fonts; Helvetica and Arial are narrower), rounded up; other characters count as wide.
fn char_em(c: char) -> f64 {
    match c {
        ' ' | ',' | '.' => 0.32,
        '\'' | 'i' | 'j' | 'l' | '|' => 0.28,
        'I' | 'J' => 0.30,
        ':' | ';' | '/' | '\\' => 0.34,
        'f' => 0.36,
        '-' => 0.37,
        '(' | ')' | '[' | ']' | 't' => 0.40,
        '!' | 'r' => 0.42,
        '"' => 0.46,
        '*' | '_' | '`' => 0.50,
        's' => 0.53,
        'z' | '?' | 'ε' => 0.54,
        'c' | 'L' | 'τ' => 0.56,
        'F' | 'k' => 0.58,
        'v' | 'x' | 'y' | 'γ' => 0.60,
        'P' | 'T' | 'Y' => 0.62,
        'a' | 'e' | 'o' | 'E' | 'α' => 0.62,
        '0'..='9' | 'b' | 'd' | 'g' | 'h' | 'n' | 'p' | 'q' | 'u' | '$' | '{' | '}' => 0.64,
        'S' => 0.64,
        'K' => 0.66,
        'A' | 'B' | 'R' | 'V' | 'X' | 'Z' => 0.70,
        'C' | 'U' | 'H' | 'N' => 0.76,
        'D' | 'G' | 'O' | 'Q' | '&' => 0.79,
        'w' => 0.82,
        '#' | '+' | '<' | '=' | '>' | '^' | '~' | '−' => 0.84,
        'M' => 0.87,
        'm' | '%' => 0.98,
        'W' | '@' => 1.0,
        _ => 0.9,
    }
}

/// Estimated text width in pixels for the figures' sans-serif font of `size` px (no font
/// is measured: per-character widths of DejaVu Sans, the widest of the listed fonts).
pub fn text_width(s: &str, size: f64) -> f64 {
    s.chars().map(char_em).sum::<f64>() * size
}

/// [`text_width`] for bold text (DejaVu Sans Bold is about 12% wider).
pub fn bold_text_width(s: &str, size: f64) -> f64 {
    text_width(s, size) * 1.12
}

/// `s` cut at a word boundary (with `…`) so that it fits `max_px` at `size`.
pub fn fit(s: &str, size: f64, max_px: f64) -> String {
    if text_width(s, size) <= max_px {
        return s.to_string();
    }
    let mut out = String::new();
    for c in s.chars() {
        if text_width(&out, size) + text_width(&format!("{c}…"), size) > max_px {
            break;
        }
        out.push(c);
    }
    format!("{}…", out.trim_end())
}

/// Word-wrap `s` into lines of at most `max_px` at `size`.
pub fn wrap(s: &str, size: f64, max_px: f64) -> Vec<String> {
    let mut lines = vec![String::new()];
    for w in s.split_whitespace() {
        let cur = lines.last_mut().unwrap();
        let cand = if cur.is_empty() {
            w.to_string()
        } else {
            format!("{cur} {w}")
        };
        if text_width(&cand, size) > max_px && !cur.is_empty() {
            lines.push(w.to_string());
        } else {
            *cur = cand;
        }
    }
    lines.retain(|l| !l.is_empty());
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths() {
        // A bold title of this length is ~760 px.
        assert!((bold_text_width("One learner with a rather long experiment title to test clipping: episodes completed", 16.0) - 762.0).abs() < 10.0);
        assert!(text_width("Wm", 10.0) > text_width("il", 10.0) * 3.0);
        let f = fit("a rather long legend entry that does not fit", 12.0, 100.0);
        assert!(f.ends_with('…') && text_width(&f, 12.0) <= 100.0, "{f}");
        assert_eq!(fit("short", 12.0, 100.0), "short");
    }
}
