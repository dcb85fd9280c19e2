//! Paths inside a suite (`experiments[2].grid.policy.epsilon[1]`) and finding their line.
//!
//! Locating works on the source text of block-style YAML (the style suite files are
//! written in), with flow collections (`[0.1, 0.2]`, `{kind: greedy}`) on one line
//! understood too. It is best effort: when a path cannot be followed to the end, the
//! line of its longest locatable prefix is given; every diagnostic names the path anyway.
//!
//! This file holds the path itself (`Seg`, `Path`: built, parsed, printed); `locate.rs`
//! follows a path through the source's lines and block structure; `text.rs` reads keys,
//! inline values and flow collections within one line.

mod locate;
mod text;

pub use locate::locate;

use std::fmt;

/// One step of a path.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A path from the root of a document.
#[derive(Clone, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Path(pub Vec<Seg>);

impl Path {
    pub fn root() -> Self {
        Path(Vec::new())
    }

    pub fn key(&self, k: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }

    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }

    pub fn join(&self, other: &Path) -> Self {
        let mut p = self.clone();
        p.0.extend(other.0.iter().cloned());
        p
    }

    pub fn starts_with(&self, prefix: &Path) -> bool {
        self.0.len() >= prefix.0.len() && self.0[..prefix.0.len()] == prefix.0[..]
    }

    /// Parse `a.b[2].c` (used for `--set` and grid keys).
    pub fn parse(s: &str) -> Option<Path> {
        let mut segs = Vec::new();
        for part in s.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if name.is_empty() && (segs.is_empty() || rest.is_empty()) {
                return None;
            }
            if !name.is_empty() {
                segs.push(Seg::Key(name.to_string()));
            }
            while !rest.is_empty() {
                let close = rest.find(']')?;
                let idx: usize = rest[1..close].parse().ok()?;
                segs.push(Seg::Index(idx));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return None;
                }
            }
        }
        if segs.is_empty() {
            None
        } else {
            Some(Path(segs))
        }
    }
}

impl fmt::Display for Path {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_paths() {
        let p = Path::parse("experiments[2].grid.x[1]").unwrap();
        assert_eq!(p.to_string(), "experiments[2].grid.x[1]");
        assert_eq!(p.0.len(), 5);
        assert!(Path::parse("a..b").is_none());
        assert!(Path::parse("a[x]").is_none());
    }
}
