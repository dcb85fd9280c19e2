//! The switch of a generation into place ([`commit`]; the protocol is in the doc of
//! [`crate::outdir`]): staging, the commit record, the renames and deletions, each only
//! of a file that holds the bytes the record names, and the new manifest.

use super::owned::{self, MANIFEST, Manifest, PRIVATE, Written};
use super::{STAGING, SWITCH, check_relative, forced, private_dir};
use crate::error::{Error, Result};
use crate::outdir::FOLDERS;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The commit record inside the staging folder.
pub(crate) const RECORD: &str = "MANIFEST";
/// The first line of a commit record.
pub(crate) const RECORD_HEADER: &str = "rlsuite generation v1";

/// Replace the outputs in `out` by `files` (paths relative to `out`) as a unit; returns
/// the paths written. Needs the lock (tests and tools that write a folder of their own
/// may go without). On an error the previous outputs are untouched.
pub fn commit<B: AsRef<[u8]>>(out: &Path, files: &[(PathBuf, B)]) -> Result<Vec<PathBuf>> {
    commit_with(out, files, forced())
}

/// [`commit`] with `--force` given explicitly.
pub fn commit_with<B: AsRef<[u8]>>(
    out: &Path,
    files: &[(PathBuf, B)],
    force: bool,
) -> Result<Vec<PathBuf>> {
    for (rel, _) in files {
        check_relative(rel)?;
    }
    let new: BTreeMap<String, Written> = files
        .iter()
        .map(|(rel, text)| {
            (
                rel.to_string_lossy().into_owned(),
                Written::of(text.as_ref()),
            )
        })
        .collect();
    let old = previous(out, &new, force)?;
    let private = private_dir(out)?;
    let staging = private.join(STAGING);
    let io = |p: &Path, e: std::io::Error| Error::io(p, e);
    let _ = std::fs::remove_dir_all(&staging);
    std::fs::create_dir(&staging).map_err(|e| io(&staging, e))?;
    let staged = (|| -> Result<()> {
        for d in FOLDERS {
            if d == "figures" || files.iter().any(|(rel, _)| rel.starts_with(d)) {
                let p = staging.join(d);
                std::fs::create_dir(&p).map_err(|e| io(&p, e))?;
            }
        }
        for (rel, text) in files {
            let p = staging.join(rel);
            let mut f = crate::atomic::create_exclusive(&p).map_err(|e| io(&out.join(rel), e))?;
            f.write_all(text.as_ref())
                .and_then(|_| f.sync_all())
                .map_err(|e| io(&out.join(rel), e))?;
        }
        for d in FOLDERS {
            sync_dir(&staging.join(d));
        }
        let mut record = format!("{RECORD_HEADER}\n");
        for (rel, w) in &new {
            record.push_str(&format!("new {} {} {rel}\n", w.sha, w.len));
        }
        for (rel, w) in &old {
            record.push_str(&format!("old {} {} {rel}\n", w.sha, w.len));
        }
        let m = staging.join(RECORD);
        let mut f = crate::atomic::create_exclusive(&m).map_err(|e| io(&m, e))?;
        f.write_all(record.as_bytes())
            .and_then(|_| f.sync_all())
            .map_err(|e| io(&m, e))?;
        sync_dir(&staging);
        Ok(())
    })();
    if let Err(e) = staged {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    switch(out, &staging)?;
    Ok(files.iter().map(|(rel, _)| out.join(rel)).collect())
}

/// The previous generation's files this commit replaces or deletes, with the bytes they
/// hold now; an error when a new file would replace something that is not rlsuite's,
/// or (without `--force`) one of rlsuite's files changed since it was written.
fn previous(out: &Path, new: &Manifest, force: bool) -> Result<Manifest> {
    let owned = owned::owned(out);
    let mut old = Manifest::new();
    let mut in_the_way = Vec::new();
    let mut changed = Vec::new();
    for d in FOLDERS {
        if std::fs::symlink_metadata(out.join(d)).is_ok_and(|m| !m.is_dir()) {
            in_the_way.push(d.to_string());
        }
    }
    for (rel, w) in new {
        let p = out.join(rel);
        if std::fs::symlink_metadata(&p).is_err() {
            continue;
        }
        match owned::digest_file(&p) {
            None => in_the_way.push(rel.clone()),
            // The very bytes: replacing them loses nothing.
            Some(now) if now == *w => {
                old.insert(rel.clone(), now);
            }
            Some(now) => match owned.files.get(rel) {
                None => in_the_way.push(rel.clone()),
                Some(Some(was)) if *was != now && !force => changed.push(rel.clone()),
                Some(_) => {
                    old.insert(rel.clone(), now);
                }
            },
        }
    }
    for (rel, was) in &owned.files {
        if new.contains_key(rel) || check_relative(Path::new(rel)).is_err() {
            continue;
        }
        // A stale file is deleted only while it holds what rlsuite wrote.
        if let Some(now) = owned::digest_file(&out.join(rel))
            && was.as_ref().is_none_or(|w| *w == now)
        {
            old.insert(rel.clone(), now);
        }
    }
    if !in_the_way.is_empty() {
        return Err(Error::Usage(format!(
            "{}: {} in the way of rlsuite's outputs and not written by rlsuite (or a symlink, a folder or a device); nothing was written (computed repetitions are in the cache): move it away or choose another --out",
            out.display(),
            owned::few(&in_the_way)
        )));
    }
    if !changed.is_empty() {
        return Err(Error::Usage(format!(
            "{}: {} changed since rlsuite wrote it; nothing was written: keep a copy elsewhere and pass --force, or choose another --out",
            out.display(),
            owned::few(&changed)
        )));
    }
    Ok(old)
}

/// A commit record's new files and previous files.
fn parse_record(text: &str) -> Option<(Manifest, Manifest)> {
    let mut lines = text.lines();
    if lines.next()? != RECORD_HEADER {
        return None;
    }
    let (mut new, mut old) = (Manifest::new(), Manifest::new());
    for l in lines {
        let (kind, rest) = l.split_once(' ')?;
        let m = owned::parse(&format!("{}\n{rest}\n", owned::HEADER))?;
        let (rel, w) = m.into_iter().next()?;
        check_relative(Path::new(&rel)).ok()?;
        match kind {
            "new" => new.insert(rel, w),
            "old" => old.insert(rel, w),
            _ => return None,
        };
    }
    Some((new, old))
}

/// Move a committed generation's files into place (idempotent: a kill half-way is
/// finished by calling it again), delete the previous generation's files it lacks,
/// replace the manifest and delete the staging folder. A file is replaced or deleted
/// only while it holds the bytes the commit record says.
pub(crate) fn switch(out: &Path, staging: &Path) -> Result<()> {
    let _guard = SWITCH.lock().unwrap_or_else(|p| p.into_inner());
    let m = staging.join(RECORD);
    let text = owned::read_small(&m).ok_or_else(|| {
        Error::Internal(format!("{}: cannot read the commit record", m.display()))
    })?;
    let Some((new, old)) = parse_record(&text) else {
        // Not a record of this version: the generation is discarded.
        let _ = std::fs::remove_dir_all(staging);
        return Ok(());
    };
    for d in FOLDERS {
        let p = out.join(d);
        if new.keys().any(|r| r.starts_with(&format!("{d}/")))
            && std::fs::symlink_metadata(&p).is_err()
        {
            std::fs::create_dir(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    for (rel, w) in &new {
        let from = staging.join(rel);
        if !std::fs::symlink_metadata(&from).is_ok_and(|m| m.is_file()) {
            continue;
        }
        let to = out.join(rel);
        if std::fs::symlink_metadata(&to).is_ok() {
            let now = owned::digest_file(&to);
            if now.as_ref() != old.get(rel) && now.as_ref() != Some(w) {
                // Put there since the commit: not rlsuite's to replace.
                continue;
            }
        }
        std::fs::rename(&from, &to).map_err(|e| Error::io(&to, e))?;
    }
    for (rel, w) in &old {
        let p = out.join(rel);
        if !new.contains_key(rel) && owned::digest_file(&p).as_ref() == Some(w) {
            let _ = std::fs::remove_file(&p);
        }
    }
    for d in FOLDERS {
        let p = out.join(d);
        // The grade folders of a generation that grades nobody go when nothing is left
        // in them (a folder holding anything else stays: remove_dir needs it empty).
        if d != "figures" && !new.keys().any(|r| r.starts_with(&format!("{d}/"))) {
            let _ = std::fs::remove_dir(&p);
        }
        sync_dir(&p);
    }
    sync_dir(out);
    let private = out.join(PRIVATE);
    let next = private.join(format!("{MANIFEST}.new"));
    let _ = std::fs::remove_file(&next);
    let written = (|| -> std::io::Result<()> {
        let mut f = crate::atomic::create_exclusive(&next)?;
        f.write_all(owned::render(&new).as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&next, private.join(MANIFEST))
    })();
    written.map_err(|e| Error::io(&private.join(MANIFEST), e))?;
    sync_dir(&private);
    // The generation is in place; `remove_dir_all` never follows symlinks.
    let _ = std::fs::remove_file(&m);
    let _ = std::fs::remove_dir_all(staging);
    Ok(())
}

fn sync_dir(d: &Path) {
    if let Ok(f) = std::fs::File::open(d) {
        let _ = f.sync_all();
    }
}
