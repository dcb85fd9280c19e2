//! Finding the line and column of a path in a suite's source: its lines with their `- `
//! markers resolved, block mappings and sequences followed entry by entry, flow
//! collections handed to `text.rs`, the longest locatable prefix when the rest is not found.

use super::text::{flow_child, key_matches, looks_like_key, value_col};
use super::{Path, Seg};

/// A line of the source with its structure markers resolved.
struct Line<'a> {
    /// Column (0-based) where the content starts after any `- ` markers.
    content_col: usize,
    /// Columns of the `- ` markers on this line, outermost first.
    dashes: Vec<usize>,
    text: &'a str,
}

fn lines(src: &str) -> Vec<Option<Line<'_>>> {
    src.lines()
        .map(|text| {
            let bytes = text.as_bytes();
            let mut col = 0;
            while col < bytes.len() && bytes[col] == b' ' {
                col += 1;
            }
            if col >= bytes.len() || bytes[col] == b'#' {
                return None;
            }
            let mut dashes = Vec::new();
            while col < bytes.len()
                && bytes[col] == b'-'
                && (col + 1 == bytes.len() || bytes[col + 1] == b' ')
            {
                dashes.push(col);
                col += 1;
                while col < bytes.len() && bytes[col] == b' ' {
                    col += 1;
                }
            }
            if text.trim_start().starts_with("---") {
                return None;
            }
            Some(Line {
                content_col: col,
                dashes,
                text,
            })
        })
        .collect()
}

/// The 1-based (line, column) of `path` in `src`, or of its longest locatable prefix.
pub fn locate(src: &str, path: &Path) -> Option<(usize, usize)> {
    let ls = lines(src);
    // The current node: a block spanning lines [start, end) whose entries sit at `indent`,
    // or an inline (flow or scalar) value at (line, col).
    enum Node {
        Block { start: usize, end: usize },
        Inline { line: usize, col: usize },
    }
    let mut node = Node::Block {
        start: 0,
        end: ls.len(),
    };
    let mut found: Option<(usize, usize)> = None;
    for seg in &path.0 {
        match node {
            Node::Inline { line, col } => {
                let text = ls[line].as_ref()?.text;
                match flow_child(text, col, seg) {
                    Some((at, c)) => {
                        found = Some((line + 1, at + 1));
                        node = Node::Inline { line, col: c };
                    }
                    None => return found,
                }
            }
            Node::Block { start, end } => {
                let Some(first) = (start..end).find(|&i| ls[i].is_some()) else {
                    return found;
                };
                let fl = ls[first].as_ref().unwrap();
                match seg {
                    Seg::Key(k) => {
                        // Entries of this mapping start at the first line's content column.
                        let indent = fl.content_col;
                        let mut hit = None;
                        for (i, l) in ls.iter().enumerate().take(end).skip(first) {
                            let Some(l) = l else { continue };
                            if l.content_col < indent && l.dashes.is_empty() && i > first {
                                break;
                            }
                            if l.content_col == indent && key_matches(&l.text[indent..], k) {
                                hit = Some(i);
                                break;
                            }
                        }
                        let Some(i) = hit else {
                            // A flow mapping on the first line?
                            if fl.text[fl.content_col..].starts_with('{')
                                && let Some((at, c)) = flow_child(fl.text, fl.content_col, seg)
                            {
                                found = Some((first + 1, at + 1));
                                node = Node::Inline {
                                    line: first,
                                    col: c,
                                };
                                continue;
                            }
                            return found;
                        };
                        let l = ls[i].as_ref().unwrap();
                        found = Some((i + 1, indent + 1));
                        let after = value_col(l.text, indent);
                        node = match after {
                            Some(c) => Node::Inline { line: i, col: c },
                            None => {
                                let mut j = i + 1;
                                while j < end {
                                    if let Some(m) = &ls[j] {
                                        let lead =
                                            m.dashes.first().copied().unwrap_or(m.content_col);
                                        // A line at or left of the key ends its block,
                                        // except a `- ` item at the key's own indent.
                                        if lead < indent || (lead == indent && m.dashes.is_empty())
                                        {
                                            break;
                                        }
                                    }
                                    j += 1;
                                }
                                Node::Block {
                                    start: i + 1,
                                    end: j,
                                }
                            }
                        };
                    }
                    Seg::Index(n) => {
                        if fl.dashes.is_empty() {
                            if fl.text[fl.content_col..].starts_with('[') {
                                match flow_child(fl.text, fl.content_col, seg) {
                                    Some((at, c)) => {
                                        found = Some((first + 1, at + 1));
                                        node = Node::Inline {
                                            line: first,
                                            col: c,
                                        };
                                        continue;
                                    }
                                    None => return found,
                                }
                            }
                            return found;
                        }
                        let dash_col = fl.dashes[0];
                        let items: Vec<usize> = (first..end)
                            .filter(|&i| {
                                ls[i]
                                    .as_ref()
                                    .is_some_and(|l| l.dashes.first() == Some(&dash_col))
                            })
                            .collect();
                        let Some(&i) = items.get(*n) else {
                            return found;
                        };
                        let item_end = items.get(n + 1).copied().unwrap_or(end);
                        let l = ls[i].as_ref().unwrap();
                        found = Some((i + 1, dash_col + 1));
                        // Strip this item's dash: the item's content is what follows it.
                        node = if l.dashes.len() == 1
                            && value_col(l.text, l.content_col).is_none()
                            && !looks_like_key(&l.text[l.content_col..])
                        {
                            Node::Inline {
                                line: i,
                                col: l.content_col,
                            }
                        } else {
                            Node::Block {
                                start: i,
                                end: item_end,
                            }
                        };
                        if let Node::Block { .. } = node {
                            // Re-read the item line without its outer dash so nested lookups
                            // see its content column.
                            return locate_in_item(
                                &ls,
                                i,
                                item_end,
                                &path.0[path
                                    .0
                                    .iter()
                                    .position(|s| std::ptr::eq(s, seg))
                                    .unwrap()
                                    + 1..],
                                found,
                            );
                        }
                    }
                }
            }
        }
    }
    found
}

fn locate_in_item(
    ls: &[Option<Line<'_>>],
    start: usize,
    end: usize,
    rest: &[Seg],
    found: Option<(usize, usize)>,
) -> Option<(usize, usize)> {
    if rest.is_empty() {
        return found;
    }
    // Build a virtual source for the item where its first dash is replaced by spaces.
    let mut src = String::new();
    for l in ls.iter().take(end).skip(start) {
        if let Some(l) = l {
            src.push_str(l.text)
        }
        src.push('\n');
    }
    let first = ls[start].as_ref().unwrap();
    let d = first.dashes[0];
    let mut bytes = src.into_bytes();
    bytes[d] = b' ';
    let src = String::from_utf8(bytes).unwrap_or_default();
    match locate(&src, &Path(rest.to_vec())) {
        Some((l, c)) => Some((l + start, c)),
        None => found,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "\
# comment
name: demo
seed: 3
environments:
  windy:
    kind: windy_gridworld
    wind: [0, 1, 2]
experiments:
  - id: first
    algorithm: {kind: q_learning, learning_rate: 0.2}
  - id: second
    grid:
      policy.epsilon: [0.1, 0.2, 0.3]
      repetitions:
        - 2
        - 50
";

    fn at(p: &str) -> Option<(usize, usize)> {
        locate(SRC, &Path::parse(p).unwrap())
    }

    #[test]
    fn locates_keys_items_and_flow_values() {
        assert_eq!(at("seed"), Some((3, 1)));
        assert_eq!(at("environments.windy.kind"), Some((6, 5)));
        assert_eq!(at("environments.windy.wind[2]"), Some((7, 18)));
        assert_eq!(at("experiments[0]"), Some((9, 3)));
        assert_eq!(at("experiments[1].id"), Some((11, 5)));
        // A key of a flow mapping is pointed at where the key is, as in a block mapping.
        assert_eq!(at("experiments[0].algorithm.learning_rate"), Some((10, 35)));
        // A grid key is one segment even though it contains a dot.
        let p = Path::parse("experiments[1].grid")
            .unwrap()
            .key("policy.epsilon")
            .index(1);
        assert_eq!(p.to_string(), "experiments[1].grid.policy.epsilon[1]");
        assert_eq!(locate(SRC, &p), Some((13, 29)));
        assert_eq!(at("experiments[1].grid.repetitions[1]"), Some((16, 9)));
    }

    #[test]
    fn unknown_tails_fall_back_to_the_prefix() {
        assert_eq!(at("experiments[1].grid.nothing"), Some((12, 5)));
        assert_eq!(at("experiments[7]"), Some((8, 1)));
    }
}
