//! Reading one line of block-style YAML: whether it starts with a key (`key:`, quoted or
//! not), where an inline value starts after it, and the children of a flow collection
//! (`[0.1, 0.2]`, `{kind: greedy}`).

use super::Seg;

pub(super) fn looks_like_key(s: &str) -> bool {
    key_end(s).is_some()
}

/// If `s` starts with `key:`, the byte length of the key part.
fn key_end(s: &str) -> Option<usize> {
    let bytes = s.as_bytes();
    if bytes.first() == Some(&b'"') || bytes.first() == Some(&b'\'') {
        let q = bytes[0];
        let close = s[1..].find(q as char)? + 1;
        if s[close + 1..].starts_with(':') {
            return Some(close + 1);
        }
        return None;
    }
    let i = s.find(':')?;
    let rest = &s[i + 1..];
    if rest.is_empty() || rest.starts_with(' ') {
        if s[..i].contains(['[', '{', ',', '#']) {
            return None;
        }
        Some(i)
    } else {
        None
    }
}

pub(super) fn key_matches(s: &str, k: &str) -> bool {
    match key_end(s) {
        Some(e) => s[..e].trim_matches(|c| c == '"' || c == '\'') == k,
        None => false,
    }
}

/// Column where an inline value starts after `key:` at `col`, or `None` for a block value.
pub(super) fn value_col(text: &str, col: usize) -> Option<usize> {
    let s = &text[col..];
    let e = key_end(s)?;
    let after = &s[e + 1..];
    let trimmed = after.trim_start();
    if trimmed.is_empty()
        || trimmed.starts_with('#')
        || trimmed.starts_with('|')
        || trimmed.starts_with('>')
    {
        return None;
    }
    Some(col + e + 1 + (after.len() - trimmed.len()))
}

/// Within a flow collection starting at `col`, the child `seg`: the column to point at
/// (a mapping's key, as for block mappings, so an unknown key is shown where it is
/// written; a sequence's item) and the column where its value starts.
pub(super) fn flow_child(text: &str, col: usize, seg: &Seg) -> Option<(usize, usize)> {
    let bytes = text.as_bytes();
    let open = *bytes.get(col)?;
    if open != b'[' && open != b'{' {
        return None;
    }
    let mut depth = 0i32;
    let mut item = 0usize;
    let mut item_start = col + 1;
    let mut quote: Option<u8> = None;
    let mut i = col;
    let check = |start: usize, idx: usize| -> Option<(usize, usize)> {
        let mut s = start;
        while s < bytes.len() && bytes[s] == b' ' {
            s += 1;
        }
        match seg {
            Seg::Index(n) if open == b'[' && *n == idx => Some((s, s)),
            Seg::Key(k) if open == b'{' => {
                let rest = &text[s..];
                if key_matches(rest, k) {
                    let e = key_end(rest)?;
                    let mut v = s + e + 1;
                    while v < bytes.len() && bytes[v] == b' ' {
                        v += 1;
                    }
                    Some((s, v))
                } else {
                    None
                }
            }
            _ => None,
        }
    };
    while i < bytes.len() {
        let b = bytes[i];
        if let Some(q) = quote {
            if b == q {
                quote = None;
            }
        } else {
            match b {
                b'"' | b'\'' => quote = Some(b),
                b'[' | b'{' => depth += 1,
                b']' | b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        return check(item_start, item);
                    }
                }
                b',' if depth == 1 => {
                    if let Some(c) = check(item_start, item) {
                        return Some(c);
                    }
                    item += 1;
                    item_start = i + 1;
                }
                _ => {}
            }
        }
        i += 1;
    }
    None
}
