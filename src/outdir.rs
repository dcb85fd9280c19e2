//! The output folder: its lock, its pre-flight checks, and the all-or-nothing switch of
//! a new set of outputs.
//!
//! A run (and `rlsuite report DIR`) holds an exclusive lock on `<out>/.lock` ([`lock`])
//! for as long as it writes; the lock file is opened without following a symlink.
//! Taking the lock also recovers from a killed writer ([`recover`]): a staged
//! generation is finished or discarded, and stale temporary files are removed.
//!
//! Outputs are replaced as a unit ([`commit`]): every file is first written and fsynced
//! into a fresh staging folder `<out>/.generation-<random>/` (exclusively created, so
//! nothing planted is followed), then a `MANIFEST` listing them is written there: the
//! commit point. Then each top-level file is renamed into place and the `figures/`
//! folder (like the grade files' `grades/` and `feedback/`, see [`FOLDERS`]) is swapped whole (the old one is moved into the staging folder; what it held
//! besides SVG files is carried over, its SVG files are stale figures and are deleted
//! with it; a `figures` entry that is a symlink or a file is moved away, never followed).
//! A failure before the manifest (disk full, permission denied, a file name too long)
//! removes the staging folder and leaves the previous outputs as they were. A kill
//! during the handful of renames after it is rolled forward by the next process that
//! takes the lock, so a folder never keeps a new `results.json` beside an old
//! `report.md`.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The staging folder's name prefix.
const STAGING_PREFIX: &str = ".generation-";
/// The staging folder's commit marker: the list of files it holds, one per line.
const MANIFEST: &str = "MANIFEST";
/// The output folders, each replaced whole: `figures/` (always), and the grade files'
/// `grades/` and `feedback/` (when the results grade agents; a generation without them
/// takes the old ones away).
const FOLDERS: [&str; 3] = ["figures", "grades", "feedback"];
/// The longest file name written (bytes); most file systems allow 255.
pub const MAX_NAME_BYTES: usize = 255;
/// The length of the pre-flight probe's name: longer than any name a valid suite makes
/// (experiment ids have at most 100 characters; a figure adds at most about 31), short
/// enough for file systems with a limit below 255 (eCryptfs: 143).
pub const PROBE_NAME_BYTES: usize = 140;

/// Serialises the switch with the signal handler: a process is never stopped half-way
/// through switching a generation into place.
pub static SWITCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// An exclusive lock on an output folder, released when dropped or when the process ends.
#[derive(Debug)]
pub struct OutputLock {
    _file: std::fs::File,
}

/// Create the output folder if needed, take its lock, and recover from a killed writer.
/// A folder another process is writing into, a `.lock` that is not a regular file, a
/// read-only folder or a path under a file is refused with a usage error.
pub fn lock(out: &Path) -> Result<OutputLock> {
    crate::report::check_output_folder(out)?;
    std::fs::create_dir_all(out).map_err(|e| {
        Error::Usage(format!(
            "cannot create the output folder {}: {e}",
            out.display()
        ))
    })?;
    let path = out.join(".lock");
    if let Ok(m) = std::fs::symlink_metadata(&path)
        && !m.is_file()
    {
        return Err(Error::Usage(format!(
            "{}: the lock file is not a regular file (a symlink or a folder); remove it",
            path.display()
        )));
    }
    let mut oo = std::fs::OpenOptions::new();
    oo.create(true).truncate(false).write(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        oo.custom_flags(libc::O_NOFOLLOW);
    }
    let file = oo.open(&path).map_err(|e| {
        Error::Usage(format!(
            "cannot write into the output folder {}: {e}",
            out.display()
        ))
    })?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(Error::Usage(format!(
                "another rlsuite run is writing into {} (a `run` or a `report`); wait for it or choose another --out",
                out.display()
            )));
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(Error::Usage(format!(
                "cannot lock the output folder {}: {e}",
                out.display()
            )));
        }
    }
    recover(out)?;
    unlink_cache_symlinks(out)?;
    preflight(out)?;
    Ok(OutputLock { _file: file })
}

/// Check that files can be created, written and renamed in `out` (a read-only folder is
/// found here, before any computing): a probe file with a name of [`PROBE_NAME_BYTES`]
/// is created exclusively, renamed and removed.
pub fn preflight(out: &Path) -> Result<()> {
    let tag = crate::atomic::random_hex();
    let mut name = format!(".probe{}{tag}", crate::atomic::TEMP_MARKER);
    while name.len() < PROBE_NAME_BYTES {
        name.push('x');
    }
    let probe = out.join(&name);
    let res = (|| -> std::io::Result<()> {
        let mut f = crate::atomic::create_exclusive(&probe)?;
        f.write_all(b"probe")?;
        drop(f);
        let moved = out.join(format!("{}-", &name[..PROBE_NAME_BYTES - 1]));
        std::fs::rename(&probe, &moved)?;
        std::fs::remove_file(&moved)
    })();
    let _ = std::fs::remove_file(&probe);
    res.map_err(|e| {
        Error::Usage(format!(
            "cannot write into the output folder {}: {e}",
            out.display()
        ))
    })
}

/// Finish or discard a generation a killed writer left in `out`, and remove stale
/// temporary files (in `out`, `out/figures` and the cache). Needs the lock.
pub fn recover(out: &Path) -> Result<()> {
    if let Ok(entries) = std::fs::read_dir(out) {
        let mut staged: Vec<PathBuf> = Vec::new();
        for e in entries.flatten() {
            if !e.file_name().to_string_lossy().starts_with(STAGING_PREFIX) {
                continue;
            }
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                staged.push(e.path());
            } else {
                // Not one of ours (a planted symlink or file): removed, never followed.
                let _ = std::fs::remove_file(e.path());
            }
        }
        staged.sort();
        for s in staged {
            if std::fs::symlink_metadata(s.join(MANIFEST)).is_ok_and(|m| m.is_file()) {
                switch(out, &s)?;
            } else {
                let _ = std::fs::remove_dir_all(&s);
            }
        }
    }
    for d in [out.to_path_buf(), out.join("figures"), out.join(".cache")] {
        if std::fs::symlink_metadata(&d).is_ok_and(|m| m.is_dir()) {
            crate::atomic::remove_stale_temporaries(&d);
        }
    }
    Ok(())
}

/// The cache folder and its subfolders belong to rlsuite: a symlink planted there (which
/// would make cache writes land outside the output folder) is removed, never followed;
/// a `.cache` that is a file is refused.
fn unlink_cache_symlinks(out: &Path) -> Result<()> {
    let cache = out.join(".cache");
    match std::fs::symlink_metadata(&cache) {
        Ok(m) if m.file_type().is_symlink() => {
            std::fs::remove_file(&cache).map_err(|e| Error::io(&cache, e))?;
        }
        Ok(m) if !m.is_dir() => {
            return Err(Error::Usage(format!(
                "{}: the cache folder is not a folder; remove it",
                cache.display()
            )));
        }
        Ok(_) => {
            if let Ok(entries) = std::fs::read_dir(&cache) {
                for e in entries.flatten() {
                    if e.file_type().is_ok_and(|t| t.is_symlink()) {
                        let _ = std::fs::remove_file(e.path());
                    }
                }
            }
        }
        Err(_) => {}
    }
    Ok(())
}

/// Check a path relative to the output folder: a file name, or `figures/<name>`, each
/// name plain (no separators, no `..`) and at most [`MAX_NAME_BYTES`] long.
fn check_relative(rel: &Path) -> Result<()> {
    let parts: Vec<_> = rel.components().collect();
    let plain = |c: &std::path::Component| match c {
        std::path::Component::Normal(n) => {
            let s = n.to_string_lossy();
            !s.is_empty() && s.len() <= MAX_NAME_BYTES && s != MANIFEST && !s.starts_with('.')
        }
        _ => false,
    };
    let ok = match &parts[..] {
        [f] => plain(f),
        [d, f] => FOLDERS.iter().any(|x| d.as_os_str() == *x) && plain(f),
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(Error::Usage(format!(
            "refusing to write `{}`: expected a plain file name of at most {MAX_NAME_BYTES} bytes in the output folder or in figures/",
            rel.display()
        )))
    }
}

/// Replace the outputs in `out` by `files` (paths relative to `out`) as a unit; returns
/// the paths written. Needs the lock. On an error the previous outputs are untouched.
pub fn commit(out: &Path, files: &[(PathBuf, String)]) -> Result<Vec<PathBuf>> {
    for (rel, _) in files {
        check_relative(rel)?;
    }
    let staging = out.join(format!("{STAGING_PREFIX}{}", crate::atomic::random_hex()));
    let io = |p: &Path, e: std::io::Error| Error::io(p, e);
    std::fs::create_dir(&staging).map_err(|e| io(&staging, e))?;
    let staged = (|| -> Result<()> {
        let figs = staging.join("figures");
        std::fs::create_dir(&figs).map_err(|e| io(&figs, e))?;
        for d in &FOLDERS[1..] {
            if files.iter().any(|(rel, _)| rel.starts_with(d)) {
                std::fs::create_dir(staging.join(d)).map_err(|e| io(&staging.join(d), e))?;
            }
        }
        let mut manifest = String::new();
        let mut top: Vec<String> = Vec::new();
        for (rel, text) in files {
            let p = staging.join(rel);
            let mut f = crate::atomic::create_exclusive(&p).map_err(|e| io(&out.join(rel), e))?;
            f.write_all(text.as_bytes())
                .and_then(|_| f.sync_all())
                .map_err(|e| io(&out.join(rel), e))?;
            if rel.components().count() == 1 {
                top.push(rel.to_string_lossy().into_owned());
            }
        }
        for d in FOLDERS {
            sync_dir(&staging.join(d));
        }
        for t in &top {
            manifest.push_str(t);
            manifest.push('\n');
        }
        for d in FOLDERS {
            if staging.join(d).is_dir() {
                manifest.push_str(&format!("{d}/\n"));
            }
        }
        let m = staging.join(MANIFEST);
        let mut f = crate::atomic::create_exclusive(&m).map_err(|e| io(&m, e))?;
        f.write_all(manifest.as_bytes())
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

/// Move a committed staging folder's files into place (idempotent: a kill half-way is
/// finished by calling it again), then delete the staging folder.
fn switch(out: &Path, staging: &Path) -> Result<()> {
    let _guard = SWITCH.lock().unwrap_or_else(|p| p.into_inner());
    let m = staging.join(MANIFEST);
    let manifest = std::fs::read_to_string(&m).map_err(|e| Error::io(&m, e))?;
    for line in manifest.lines() {
        if line.ends_with('/') || line.is_empty() {
            continue;
        }
        if check_relative(Path::new(line)).is_err() || line.contains('/') {
            continue;
        }
        let from = staging.join(line);
        if std::fs::symlink_metadata(&from).is_ok() {
            // A folder in the way (only planted) is moved aside; rename replaces files
            // and symlinks themselves.
            let to = out.join(line);
            if std::fs::symlink_metadata(&to).is_ok_and(|m| m.is_dir()) {
                let aside = staging.join(format!("old-{line}"));
                std::fs::rename(&to, &aside).map_err(|e| Error::io(&to, e))?;
            }
            std::fs::rename(&from, &to).map_err(|e| Error::io(&to, e))?;
        }
    }
    for d in &FOLDERS[1..] {
        // Not in this generation: the old folder goes with the staging folder.
        let to = out.join(d);
        if !manifest.lines().any(|l| l == format!("{d}/")) && std::fs::symlink_metadata(&to).is_ok()
        {
            let aside = staging.join(format!("old-{d}"));
            std::fs::rename(&to, &aside).map_err(|e| Error::io(&to, e))?;
        }
    }
    for d in FOLDERS {
        let figs = staging.join(d);
        if !std::fs::symlink_metadata(&figs).is_ok_and(|m| m.is_dir()) {
            continue;
        }
        let to = out.join(d);
        let old = staging.join(format!("old-{d}"));
        if std::fs::symlink_metadata(&to).is_ok() {
            if std::fs::symlink_metadata(&old).is_ok() {
                let _ = std::fs::remove_dir_all(&old).or_else(|_| std::fs::remove_file(&old));
            }
            std::fs::rename(&to, &old).map_err(|e| Error::io(&to, e))?;
        }
        std::fs::rename(&figs, &to).map_err(|e| Error::io(&to, e))?;
    }
    // What the old `figures/` held besides SVG files (a user's notes) is carried over;
    // old SVG files are stale figures and go. A planted symlink is not looked into.
    let old = staging.join("old-figures");
    let to = out.join("figures");
    if std::fs::symlink_metadata(&old).is_ok_and(|m| m.is_dir())
        && std::fs::symlink_metadata(&to).is_ok_and(|m| m.is_dir())
        && let Ok(entries) = std::fs::read_dir(&old)
    {
        for e in entries.flatten() {
            let p = e.path();
            let svg = e.file_type().is_ok_and(|t| t.is_file())
                && p.extension().is_some_and(|x| x == "svg");
            let dest = to.join(e.file_name());
            if !svg && std::fs::symlink_metadata(&dest).is_err() {
                let _ = std::fs::rename(&p, &dest);
            }
        }
    }
    sync_dir(out);
    // The generation is in place; the staging folder now holds only what it replaced.
    // `remove_dir_all` never follows symlinks.
    let _ = std::fs::remove_file(&m);
    let _ = std::fs::remove_dir_all(staging);
    Ok(())
}

fn sync_dir(d: &Path) {
    if let Ok(f) = std::fs::File::open(d) {
        let _ = f.sync_all();
    }
}

/// Remove every staging folder in `out` that has no manifest yet (for a signal handler:
/// a generation not yet committed is discarded, the previous outputs stay).
pub fn discard_uncommitted(out: &Path) {
    let Ok(entries) = std::fs::read_dir(out) else {
        return;
    };
    for e in entries.flatten() {
        if e.file_name().to_string_lossy().starts_with(STAGING_PREFIX)
            && e.file_type().is_ok_and(|t| t.is_dir())
            && std::fs::symlink_metadata(e.path().join(MANIFEST)).is_err()
        {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(tag: &str) -> Vec<(PathBuf, String)> {
        vec![
            (PathBuf::from("results.json"), format!("results {tag}")),
            (PathBuf::from("report.md"), format!("md {tag}")),
            (PathBuf::from("figures/a.svg"), format!("svg {tag}")),
        ]
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn commit_replaces_the_set_and_the_figures_folder() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        let _l = lock(out).unwrap();
        commit(out, &set("1")).unwrap();
        std::fs::write(out.join("figures/stale.svg"), "old").unwrap();
        std::fs::write(out.join("figures/notes.txt"), "mine").unwrap();
        commit(out, &set("2")).unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("figures/notes.txt")).unwrap(),
            "mine"
        );
        std::fs::remove_file(out.join("figures/notes.txt")).unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("report.md")).unwrap(),
            "md 2"
        );
        assert_eq!(names(&out.join("figures")), ["a.svg"]);
        assert_eq!(
            names(out),
            [".lock", "figures", "report.md", "results.json"]
        );
    }

    #[test]
    fn a_failure_half_way_leaves_the_previous_set() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        let _l = lock(out).unwrap();
        commit(out, &set("1")).unwrap();
        // The third file cannot be written (the same name twice: the exclusive creation
        // fails after two files are staged), as a full disk would fail it.
        let mut bad = set("2");
        bad.push((PathBuf::from("report.md"), "again".into()));
        assert!(commit(out, &bad).is_err());
        assert_eq!(
            std::fs::read_to_string(out.join("report.md")).unwrap(),
            "md 1"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("results.json")).unwrap(),
            "results 1"
        );
        assert_eq!(
            names(out),
            [".lock", "figures", "report.md", "results.json"]
        );
    }

    #[test]
    fn hostile_relative_paths_are_refused_before_writing() {
        let d = tempfile::tempdir().unwrap();
        for bad in [
            "../x",
            "/etc/x",
            "figures/../../x",
            "a/b",
            "figures/sub/x.svg",
            ".lock",
            "MANIFEST",
        ] {
            let e = commit(d.path(), &[(PathBuf::from(bad), "x".into())]).unwrap_err();
            assert!(matches!(e, Error::Usage(_)), "{bad}: {e}");
        }
        let long = format!("figures/{}.svg", "x".repeat(300));
        assert!(commit(d.path(), &[(PathBuf::from(long), "x".into())]).is_err());
        assert!(names(d.path()).is_empty());
    }

    #[test]
    fn an_uncommitted_generation_is_discarded_and_a_committed_one_finished() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        {
            let _l = lock(out).unwrap();
            commit(out, &set("1")).unwrap();
        }
        // A writer killed before its manifest: discarded.
        let s = out.join(format!("{STAGING_PREFIX}dead"));
        std::fs::create_dir_all(s.join("figures")).unwrap();
        std::fs::write(s.join("report.md"), "md half").unwrap();
        // And one killed half-way through the switch: results.json already moved.
        let s2 = out.join(format!("{STAGING_PREFIX}half"));
        std::fs::create_dir_all(s2.join("figures")).unwrap();
        std::fs::write(s2.join("figures/a.svg"), "svg 3").unwrap();
        std::fs::write(s2.join("report.md"), "md 3").unwrap();
        std::fs::write(out.join("results.json"), "results 3").unwrap();
        std::fs::write(s2.join(MANIFEST), "results.json\nreport.md\nfigures/\n").unwrap();
        std::fs::write(out.join(".report.md.tmp-abc"), "x").unwrap();
        let _l = lock(out).unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("report.md")).unwrap(),
            "md 3"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("figures/a.svg")).unwrap(),
            "svg 3"
        );
        assert_eq!(
            names(out),
            [".lock", "figures", "report.md", "results.json"]
        );
    }

    #[cfg(unix)]
    #[test]
    fn planted_symlinks_are_replaced_never_followed() {
        let d = tempfile::tempdir().unwrap();
        let victim = tempfile::tempdir().unwrap();
        std::fs::write(victim.path().join("a.svg"), "victim").unwrap();
        std::fs::write(victim.path().join("file"), "victim").unwrap();
        let out = d.path();
        std::os::unix::fs::symlink(victim.path(), out.join("figures")).unwrap();
        std::os::unix::fs::symlink(victim.path().join("file"), out.join("report.md")).unwrap();
        let _l = lock(out).unwrap();
        commit(out, &set("1")).unwrap();
        assert_eq!(
            std::fs::read_to_string(victim.path().join("a.svg")).unwrap(),
            "victim"
        );
        assert_eq!(
            std::fs::read_to_string(victim.path().join("file")).unwrap(),
            "victim"
        );
        assert!(
            !std::fs::symlink_metadata(out.join("figures"))
                .unwrap()
                .is_symlink()
        );
        assert_eq!(
            std::fs::read_to_string(out.join("figures/a.svg")).unwrap(),
            "svg 1"
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_lock_and_a_read_only_folder_are_refused() {
        use std::os::unix::fs::PermissionsExt;
        let d = tempfile::tempdir().unwrap();
        let victim = d.path().join("victim");
        let out = d.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::os::unix::fs::symlink(&victim, out.join(".lock")).unwrap();
        let e = lock(&out).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert!(!victim.exists());

        let ro = d.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::write(ro.join(".lock"), "").unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        // Root ignores permissions; the check only means something for other users.
        let writable = std::fs::File::create(ro.join("t")).is_ok();
        let r = lock(&ro);
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
        if !writable {
            let e = r.unwrap_err();
            assert!(matches!(e, Error::Usage(_)), "{e}");
            assert!(e.to_string().contains("cannot write into"), "{e}");
        }
    }

    #[test]
    fn the_lock_excludes_a_second_writer_and_a_stale_lock_file_is_fine() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join(".lock"), "stale").unwrap();
        let l = lock(d.path()).unwrap();
        let e = lock(d.path()).unwrap_err();
        assert!(
            e.to_string().contains("another rlsuite run is writing"),
            "{e}"
        );
        drop(l);
        lock(d.path()).unwrap();
    }
}
