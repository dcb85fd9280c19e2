//! What of an output folder is rlsuite's: its manifest, and what the folder holds besides.
//!
//! rlsuite keeps its own state in `<out>/.rlsuite/`: the lock, the staging folder of a
//! generation being written, and `manifest`, the list of the files the last generation
//! wrote, each with its SHA-256 and length ([`Manifest`]). rlsuite deletes or replaces
//! only a file its manifest lists, and only while the file still holds the bytes listed
//! (a file changed since is the user's: replaced only with `--force`, never deleted).
//!
//! A folder without a manifest is rlsuite's only if it holds an rlsuite `results.json`
//! (a folder written before manifests existed): then rlsuite claims the files that
//! results file implies (`results.json`, `curves.csv`, `report.md`, `report.html` and
//! its figures), nothing else. Any other folder that holds anything ([`Survey::foreign`])
//! is refused unless `--force`, and even then nothing in it is deleted or replaced.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// rlsuite's own folder inside an output folder.
pub const PRIVATE: &str = ".rlsuite";
/// The manifest's name inside [`PRIVATE`].
pub const MANIFEST: &str = "manifest";
/// The first line of a manifest.
pub const HEADER: &str = "rlsuite outputs v1";
/// The largest manifest (or commit record) read.
pub const MAX_MANIFEST_BYTES: u64 = 16 << 20;
/// The files every generation writes at the top of the folder.
pub const FIXED: [&str; 4] = ["results.json", "curves.csv", "report.md", "report.html"];

/// A file as rlsuite wrote it: SHA-256 (64 hex digits) and length.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Written {
    pub sha: String,
    pub len: u64,
}

impl Written {
    /// The digest of bytes in memory.
    pub fn of(bytes: &[u8]) -> Self {
        Written {
            sha: crate::suite::seed::hex(&Sha256::digest(bytes)),
            len: bytes.len() as u64,
        }
    }
}

/// The files of a generation, by path relative to the output folder (`figures/a.svg`).
pub type Manifest = BTreeMap<String, Written>;

/// The manifest's text: [`HEADER`], then `<sha> <len> <path>` per file in path order.
pub fn render(m: &Manifest) -> String {
    let mut s = format!("{HEADER}\n");
    for (p, w) in m {
        s.push_str(&format!("{} {} {p}\n", w.sha, w.len));
    }
    s
}

/// Parse a manifest (`None` unless every line is well-formed).
pub fn parse(text: &str) -> Option<Manifest> {
    let mut lines = text.lines();
    if lines.next()? != HEADER {
        return None;
    }
    let mut m = Manifest::new();
    for l in lines {
        let (sha, rest) = l.split_once(' ')?;
        let (len, path) = rest.split_once(' ')?;
        if sha.len() != 64 || !sha.bytes().all(|b| b.is_ascii_hexdigit()) || path.is_empty() {
            return None;
        }
        m.insert(
            path.to_string(),
            Written {
                sha: sha.to_string(),
                len: len.parse().ok()?,
            },
        );
    }
    Some(m)
}

/// Open a regular file for reading without following a symlink or blocking on a FIFO.
pub fn open_regular(path: &Path) -> Option<(std::fs::File, u64)> {
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .ok()?;
    let m = f.metadata().ok()?;
    m.is_file().then_some((f, m.len()))
}

/// The digest of the regular file at `path` (`None`: absent, not a regular file, or
/// unreadable), streamed.
pub fn digest_file(path: &Path) -> Option<Written> {
    let (mut f, _) = open_regular(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut len = 0u64;
    loop {
        let n = f.read(&mut buf).ok()?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
        len += n as u64;
    }
    Some(Written {
        sha: crate::suite::seed::hex(&h.finalize()),
        len,
    })
}

/// Read a small text file of rlsuite's (regular, at most [`MAX_MANIFEST_BYTES`]).
pub fn read_small(path: &Path) -> Option<String> {
    let (f, len) = open_regular(path)?;
    if len > MAX_MANIFEST_BYTES {
        return None;
    }
    let mut s = String::new();
    f.take(MAX_MANIFEST_BYTES).read_to_string(&mut s).ok()?;
    Some(s)
}

/// How rlsuite knows what of a folder is its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Provenance {
    /// `.rlsuite/manifest` lists the files.
    Manifest,
    /// No manifest, but an rlsuite `results.json`: the files it implies are claimed.
    Results,
    /// Nothing of the folder is rlsuite's.
    None,
}

/// What of a folder is rlsuite's: files with the bytes written (`None`: claimed from a
/// results file, bytes unknown).
#[derive(Clone, Debug)]
pub struct Owned {
    pub files: BTreeMap<String, Option<Written>>,
    pub how: Provenance,
}

/// Read what of `out` is rlsuite's.
pub fn owned(out: &Path) -> Owned {
    let private = out.join(PRIVATE);
    if std::fs::symlink_metadata(&private).is_ok_and(|m| m.is_dir())
        && let Some(m) = read_small(&private.join(MANIFEST)).and_then(|t| parse(&t))
    {
        return Owned {
            files: m
                .into_iter()
                .filter(|(p, _)| super::is_plain(p))
                .map(|(p, w)| (p, Some(w)))
                .collect(),
            how: Provenance::Manifest,
        };
    }
    match claimed_by_results(out) {
        Some(files) => Owned {
            files: files.into_iter().map(|p| (p, None)).collect(),
            how: Provenance::Results,
        },
        None => Owned {
            files: BTreeMap::new(),
            how: Provenance::None,
        },
    }
}

/// The files an rlsuite `results.json` in `out` implies (`None` without one).
fn claimed_by_results(out: &Path) -> Option<Vec<String>> {
    claim(out).ok()
}

/// Why `out/results.json` is not an rlsuite results file, if it is not (`None`: it is,
/// or there is none).
pub fn results_problem(out: &Path) -> Option<String> {
    if std::fs::symlink_metadata(out.join("results.json")).is_err() {
        return None;
    }
    claim(out).err()
}

fn claim(out: &Path) -> Result<Vec<String>, String> {
    let (f, len) = open_regular(&out.join("results.json"))
        .ok_or("not a regular file (a symlink, a folder or a device)")?;
    if len > crate::report::MAX_RESULTS_BYTES {
        return Err(format!("{len} bytes, more than a results file may have"));
    }
    let results: crate::analysis::Results = serde_json::from_reader(std::io::BufReader::new(f))
        .map_err(|e| format!("invalid results file: {e}"))?;
    let mut files: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    // Every file rlsuite writes from these results with its own templates: figures,
    // grade files, feedback pages and their figures, large DP tables.
    if let Ok(rendered) = crate::report::render_outputs(&results, None) {
        files.extend(
            rendered
                .into_iter()
                .map(|(p, _)| p.to_string_lossy().into_owned()),
        );
        files.sort();
        files.dedup();
        return Ok(files);
    }
    for f in crate::report::build_figures(&results).iter().flatten() {
        files.push(f.path.clone());
    }
    for e in &results.experiments {
        for (ci, c) in e.configs.iter().enumerate() {
            if c.dp.as_ref().is_some_and(|d| d.tables.is_some()) {
                files.push(crate::report::tables::file_name(&e.id, ci));
            }
        }
    }
    Ok(files)
}

/// What a folder holds besides rlsuite's files.
#[derive(Clone, Debug, Default)]
pub struct Survey {
    /// Entries that are not rlsuite's (`notes.txt`, `figures/mine.svg`, `figures/`).
    pub foreign: Vec<String>,
    /// rlsuite's files whose bytes changed since it wrote them.
    pub changed: Vec<String>,
    /// Entries at the names every generation writes that are not rlsuite's.
    pub in_the_way: Vec<String>,
}

/// Survey `out` against what of it is rlsuite's.
pub fn survey(out: &Path, owned: &Owned) -> Survey {
    let mut s = Survey::default();
    let Ok(rd) = std::fs::read_dir(out) else {
        return s;
    };
    let mut names: Vec<(String, std::fs::FileType)> = rd
        .flatten()
        .filter_map(|e| {
            Some((
                e.file_name().to_string_lossy().into_owned(),
                e.file_type().ok()?,
            ))
        })
        .collect();
    names.sort_by(|a, b| a.0.cmp(&b.0));
    for (name, t) in names {
        let p = out.join(&name);
        if name == PRIVATE && t.is_dir() {
            continue;
        }
        if name == ".cache" && t.is_dir() && crate::exec::cache::is_rlsuite_cache(&p) {
            continue;
        }
        // The (empty) lock file that earlier versions kept at the top of the folder.
        if name == ".lock" && t.is_file() && std::fs::metadata(&p).is_ok_and(|m| m.len() == 0) {
            continue;
        }
        if crate::outdir::FOLDERS.contains(&name.as_str()) && t.is_dir() {
            let mut inner: Vec<String> = std::fs::read_dir(&p)
                .map(|rd| {
                    rd.flatten()
                        .map(|e| format!("{name}/{}", e.file_name().to_string_lossy()))
                        .collect()
                })
                .unwrap_or_default();
            inner.sort();
            s.foreign
                .extend(inner.into_iter().filter(|f| !owned.files.contains_key(f)));
            continue;
        }
        if !owned.files.contains_key(&name) {
            if FIXED.contains(&name.as_str()) || crate::outdir::FOLDERS.contains(&name.as_str()) {
                s.in_the_way.push(name.clone());
            }
            s.foreign
                .push(if t.is_dir() { format!("{name}/") } else { name });
        }
    }
    for (rel, w) in &owned.files {
        let p = out.join(rel);
        let Ok(m) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if !m.is_file() {
            // A symlink, a folder or a FIFO put there: never replaced, never followed.
            s.in_the_way.push(rel.clone());
        } else if w
            .as_ref()
            .is_some_and(|w| digest_file(&p).as_ref() != Some(w))
        {
            s.changed.push(rel.clone());
        }
    }
    s
}

/// `a, b, c and 7 more`: a few names of a list and a count.
pub fn few(names: &[String]) -> String {
    const SHOWN: usize = 5;
    let mut s = names
        .iter()
        .take(SHOWN)
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manifest_round_trips_and_malformed_ones_are_refused() {
        let mut m = Manifest::new();
        m.insert("report.md".into(), Written::of(b"md"));
        m.insert("figures/a.svg".into(), Written::of(b"<svg/>"));
        assert_eq!(parse(&render(&m)), Some(m.clone()));
        let text = render(&m);
        assert!(text.starts_with(HEADER));
        for bad in [
            "",
            "rlsuite outputs v0\n",
            &format!("{HEADER}\nxyz 1 a\n"),
            &format!("{HEADER}\n{} x a\n", "0".repeat(64)),
            &format!("{HEADER}\n{} 1\n", "0".repeat(64)),
        ] {
            assert_eq!(parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn a_survey_names_foreign_changed_and_in_the_way_entries() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        std::fs::create_dir_all(out.join("figures")).unwrap();
        std::fs::write(out.join("report.md"), "mine").unwrap();
        std::fs::write(out.join("figures/a.svg"), "ours, changed").unwrap();
        std::fs::write(out.join("figures/mine.svg"), "mine").unwrap();
        std::fs::write(out.join("results.json"), "ours").unwrap();
        let mut files = BTreeMap::new();
        files.insert("results.json".to_string(), Some(Written::of(b"ours")));
        files.insert("figures/a.svg".to_string(), Some(Written::of(b"ours")));
        let o = Owned {
            files,
            how: Provenance::Manifest,
        };
        let s = survey(out, &o);
        assert_eq!(s.foreign, ["figures/mine.svg", "report.md"]);
        assert_eq!(s.in_the_way, ["report.md"]);
        assert_eq!(s.changed, ["figures/a.svg"]);
        assert_eq!(
            few(&(0..7).map(|i| i.to_string()).collect::<Vec<_>>()),
            "`0`, `1`, `2`, `3`, `4` and 2 more"
        );
    }
}
