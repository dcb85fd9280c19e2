//! The output folder: its lock, its pre-flight checks, what of it is rlsuite's, and the
//! all-or-nothing switch of a new set of outputs.
//!
//! rlsuite keeps its state in `<out>/.rlsuite/` ([`owned::PRIVATE`]): `.lock`, the
//! staging folder `staging/` of a generation being written, and `manifest`, the files
//! the last generation wrote with their digests ([`owned`]). rlsuite deletes or replaces
//! only files its manifest lists, and only while they hold the bytes it wrote; nothing
//! outside `.rlsuite/` is removed because of its name, and no symlink is followed.
//!
//! A run (and `rlsuite report DIR`) holds an exclusive lock on `.rlsuite/.lock` ([`lock`])
//! for as long as it writes. Before anything is created, a folder that holds entries and
//! is not rlsuite's (no manifest, no rlsuite `results.json`) is refused unless
//! [`set_force`]; a file rlsuite would write over that it did not write (a user's
//! `report.md`, a symlink, a folder) is refused even then; a file of rlsuite's changed
//! since it was written is replaced only with `--force`. Taking the lock also finishes
//! or discards a generation a killed writer left in `.rlsuite/staging` ([`recover`]).
//!
//! Outputs are replaced as a unit ([`commit`]): every file is first written and fsynced
//! into `.rlsuite/staging/`, then a `MANIFEST` (the commit record: the new files with
//! their digests, and the previous generation's files to replace or delete with the
//! digests they must still have) is written there: the commit point. Then each file is
//! renamed into place, the previous generation's files that the new one lacks are
//! deleted (a figure of a configuration that no longer exists), the manifest is
//! replaced, and the staging folder removed. A failure before the commit record (disk
//! full, permission denied, a name in the way) leaves the previous outputs as they were;
//! a kill after it is rolled forward by the next process that takes the lock.

pub mod owned;
mod switch;

use switch::{RECORD, switch};
pub use switch::{commit, commit_with};

use crate::error::{Error, Result};
use owned::{MANIFEST, PRIVATE};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The lock file inside [`PRIVATE`].
const LOCK: &str = ".lock";
/// The staging folder inside [`PRIVATE`].
pub(crate) const STAGING: &str = "staging";
/// The output subfolders files may be written in: `figures/`, the grade files'
/// `grades/` and `feedback/`, and the large DP tables' `tables/`.
pub(crate) const FOLDERS: [&str; 4] = ["figures", "grades", "feedback", "tables"];
/// The longest file name written (bytes); most file systems allow 255.
pub const MAX_NAME_BYTES: usize = 255;
/// The length of the pre-flight probe's name: longer than any name a valid suite makes
/// (experiment ids have at most 100 characters; a figure adds at most about 31), short
/// enough for file systems with a limit below 255 (eCryptfs: 143).
pub const PROBE_NAME_BYTES: usize = 140;

/// Serialises the switch with the signal handler: a process is never stopped half-way
/// through switching a generation into place.
pub static SWITCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `--force`: write into a folder that holds other files, and replace rlsuite's files
/// changed since it wrote them (set once by the command line).
static FORCE: AtomicBool = AtomicBool::new(false);

/// Set `--force` for this process (see [`lock`] and [`commit`]).
pub fn set_force(force: bool) {
    FORCE.store(force, Ordering::SeqCst);
}

pub(crate) fn forced() -> bool {
    FORCE.load(Ordering::SeqCst)
}

/// An exclusive lock on an output folder, released when dropped or when the process ends.
#[derive(Debug)]
pub struct OutputLock {
    _file: std::fs::File,
}

/// Check that rlsuite may write into `out` (see the module doc); nothing is created.
pub fn check_ours(out: &Path, force: bool) -> Result<()> {
    let owned = owned::owned(out);
    let s = owned::survey(out, &owned);
    let shown = |n: &[String]| owned::few(n);
    if owned.how == owned::Provenance::None && !s.foreign.is_empty() && !force {
        let results = owned::results_problem(out)
            .map(|why| format!(" (its results.json: {why})"))
            .unwrap_or_default();
        return Err(Error::Usage(format!(
            "{} holds {} {} that rlsuite did not write ({}) and no rlsuite outputs{results}; rlsuite writes into an empty or new folder or one of its own output folders: choose another --out, or pass --force to write beside them (nothing of them is deleted or replaced)",
            out.display(),
            s.foreign.len(),
            if s.foreign.len() == 1 {
                "entry"
            } else {
                "entries"
            },
            shown(&s.foreign)
        )));
    }
    if !s.in_the_way.is_empty() {
        return Err(Error::Usage(format!(
            "{}: {} {} where rlsuite writes its outputs, and rlsuite did not write {} (or it is a symlink, a folder or a device): rlsuite never replaces what it did not write, even with --force; move {} away or choose another --out",
            out.display(),
            shown(&s.in_the_way),
            if s.in_the_way.len() == 1 { "is" } else { "are" },
            if s.in_the_way.len() == 1 {
                "it"
            } else {
                "them"
            },
            if s.in_the_way.len() == 1 {
                "it"
            } else {
                "them"
            },
        )));
    }
    if !s.changed.is_empty() && !force {
        return Err(Error::Usage(format!(
            "{}: {} changed since rlsuite wrote {} and would be replaced: keep a copy elsewhere and pass --force, or choose another --out",
            out.display(),
            shown(&s.changed),
            if s.changed.len() == 1 { "it" } else { "them" },
        )));
    }
    Ok(())
}

/// Create `.rlsuite/` in `out` if needed; refuse one that is not a folder.
pub(crate) fn private_dir(out: &Path) -> Result<PathBuf> {
    let p = out.join(PRIVATE);
    match std::fs::create_dir(&p) {
        Ok(()) => Ok(p),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir()) {
                Ok(p)
            } else {
                Err(Error::Usage(format!(
                    "{}: rlsuite's folder is not a folder (a symlink or a file), so it is not rlsuite's; move it away or choose another --out",
                    p.display()
                )))
            }
        }
        Err(e) => Err(Error::Usage(format!(
            "cannot write into the output folder {}: {e}",
            out.display()
        ))),
    }
}

/// Check the folder ([`check_ours`]), create it if needed, take its lock, recover from a
/// killed writer, check again and probe it. A folder another process is writing into, a
/// read-only folder or a path under a file is refused with a usage error.
pub fn lock(out: &Path) -> Result<OutputLock> {
    lock_with(out, forced())
}

/// [`lock`] with `--force` given explicitly.
pub fn lock_with(out: &Path, force: bool) -> Result<OutputLock> {
    crate::report::check_output_folder(out)?;
    // Refused before anything is created in a folder rlsuite has not written into (one
    // it has is checked once a killed writer's generation is finished, below).
    if std::fs::symlink_metadata(out.join(PRIVATE)).is_err() {
        check_ours(out, force)?;
    }
    std::fs::create_dir_all(out).map_err(|e| {
        Error::Usage(format!(
            "cannot create the output folder {}: {e}",
            out.display()
        ))
    })?;
    let private = private_dir(out)?;
    let path = private.join(LOCK);
    let mut oo = std::fs::OpenOptions::new();
    oo.create(true).truncate(false).write(true);
    {
        use std::os::unix::fs::OpenOptionsExt;
        oo.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    let file = oo.open(&path).map_err(|e| {
        Error::Usage(format!(
            "cannot lock the output folder {} ({}: {e}; a symlink there is refused)",
            out.display(),
            path.display()
        ))
    })?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Err(Error::Usage(format!(
            "{}: the lock file is not a regular file; remove it",
            path.display()
        )));
    }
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
    check_ours(out, force)?;
    preflight(out)?;
    Ok(OutputLock { _file: file })
}

/// Check that files can be created, written and renamed beside the outputs (a read-only
/// folder is found here, before any computing): a probe file with a name of
/// [`PROBE_NAME_BYTES`] is created exclusively in `.rlsuite/`, renamed and removed, and
/// the folder itself must be writable.
pub fn preflight(out: &Path) -> Result<()> {
    let private = out.join(PRIVATE);
    let mut name = format!("probe-{}", crate::atomic::random_hex());
    while name.len() < PROBE_NAME_BYTES {
        name.push('x');
    }
    let probe = private.join(&name);
    let res = (|| -> std::io::Result<()> {
        let mut f = crate::atomic::create_exclusive(&probe)?;
        f.write_all(b"probe")?;
        drop(f);
        let moved = private.join(format!("{}-", &name[..PROBE_NAME_BYTES - 1]));
        std::fs::rename(&probe, &moved)?;
        std::fs::remove_file(&moved)?;
        let c = std::ffi::CString::new(out.as_os_str().as_encoded_bytes())
            .map_err(std::io::Error::other)?;
        // SAFETY: a valid NUL-terminated path.
        if unsafe { libc::access(c.as_ptr(), libc::W_OK) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(())
    })();
    let _ = std::fs::remove_file(&probe);
    res.map_err(|e| {
        Error::Usage(format!(
            "cannot write into the output folder {}: {e}",
            out.display()
        ))
    })
}

/// Finish or discard a generation a killed writer left in `.rlsuite/staging`. Only
/// rlsuite's own folder is looked into. Needs the lock.
pub fn recover(out: &Path) -> Result<()> {
    let private = out.join(PRIVATE);
    if !std::fs::symlink_metadata(&private).is_ok_and(|m| m.is_dir()) {
        return Ok(());
    }
    let staging = private.join(STAGING);
    if std::fs::symlink_metadata(&staging).is_ok_and(|m| m.is_dir()) {
        if std::fs::symlink_metadata(staging.join(RECORD)).is_ok_and(|m| m.is_file()) {
            switch(out, &staging)?;
        } else {
            let _ = std::fs::remove_dir_all(&staging);
        }
    } else if std::fs::symlink_metadata(&staging).is_ok() {
        let _ = std::fs::remove_file(&staging);
    }
    let _ = std::fs::remove_file(private.join(format!("{MANIFEST}.new")));
    Ok(())
}

/// Check a path relative to the output folder: a file name, or `figures/<name>`, each
/// name plain (no separators, no `..`, not hidden) and at most [`MAX_NAME_BYTES`] long.
pub(crate) fn check_relative(rel: &Path) -> Result<()> {
    let parts: Vec<_> = rel.components().collect();
    let plain = |c: &std::path::Component| match c {
        std::path::Component::Normal(n) => {
            let s = n.to_string_lossy();
            !s.is_empty() && s.len() <= MAX_NAME_BYTES && s != RECORD && !s.starts_with('.')
        }
        _ => false,
    };
    let ok = match &parts[..] {
        [f] => plain(f),
        [d, f] => FOLDERS.iter().any(|x| d.as_os_str() == *x) && plain(f),
        _ => false,
    };
    if ok && rel.to_str().is_some() {
        Ok(())
    } else {
        Err(Error::Usage(format!(
            "refusing to write `{}`: expected a plain file name of at most {MAX_NAME_BYTES} bytes in the output folder or in figures/",
            rel.display()
        )))
    }
}

/// Whether `rel` is a path rlsuite writes (a plain name, or `figures/<plain name>`).
pub(crate) fn is_plain(rel: &str) -> bool {
    check_relative(Path::new(rel)).is_ok()
}

/// Remove a staging folder that has no commit record yet (for a signal handler: a
/// generation not yet committed is discarded, the previous outputs stay).
pub fn discard_uncommitted(out: &Path) {
    let staging = out.join(PRIVATE).join(STAGING);
    if std::fs::symlink_metadata(&staging).is_ok_and(|m| m.is_dir())
        && std::fs::symlink_metadata(staging.join(RECORD)).is_err()
    {
        let _ = std::fs::remove_dir_all(&staging);
    }
}

#[cfg(test)]
mod tests {
    use super::owned::Written;
    use super::switch::RECORD_HEADER;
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

    fn read(p: &Path) -> String {
        std::fs::read_to_string(p).unwrap()
    }

    #[test]
    fn commit_replaces_rlsuites_files_and_keeps_everything_else() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        let _l = lock(out).unwrap();
        let mut first = set("1");
        first.push((PathBuf::from("figures/b.svg"), "svg b".into()));
        commit(out, &first).unwrap();
        std::fs::write(out.join("figures/mine.svg"), "mine").unwrap();
        std::fs::write(out.join("figures/notes.txt"), "mine").unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        commit(out, &set("2")).unwrap();
        assert_eq!(read(&out.join("report.md")), "md 2");
        // b.svg was rlsuite's and the new generation lacks it; the user's files stay.
        assert_eq!(
            names(&out.join("figures")),
            ["a.svg", "mine.svg", "notes.txt"]
        );
        assert_eq!(read(&out.join("figures/mine.svg")), "mine");
        assert_eq!(
            names(out),
            [
                ".rlsuite",
                "figures",
                "notes.txt",
                "report.md",
                "results.json"
            ]
        );
        let m = owned::owned(out);
        assert_eq!(m.how, owned::Provenance::Manifest);
        assert_eq!(
            m.files.keys().collect::<Vec<_>>(),
            ["figures/a.svg", "report.md", "results.json"]
        );
    }

    #[test]
    fn a_file_changed_since_it_was_written_is_replaced_only_with_force_and_never_deleted() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        let mut first = set("1");
        first.push((PathBuf::from("figures/b.svg"), "svg b".into()));
        commit(out, &first).unwrap();
        std::fs::write(out.join("report.md"), "my edit").unwrap();
        std::fs::write(out.join("figures/b.svg"), "my figure now").unwrap();
        let e = commit_with(out, &set("2"), false).unwrap_err();
        assert!(e.to_string().contains("changed since rlsuite wrote"), "{e}");
        assert!(check_ours(out, false).is_err());
        assert_eq!(read(&out.join("report.md")), "my edit");
        commit_with(out, &set("2"), true).unwrap();
        assert_eq!(read(&out.join("report.md")), "md 2");
        // The stale figure holds other bytes now: the user's, kept (and no longer listed).
        assert_eq!(read(&out.join("figures/b.svg")), "my figure now");
        assert!(!owned::owned(out).files.contains_key("figures/b.svg"));
    }

    #[test]
    fn a_folder_of_someone_else_is_refused_and_with_force_nothing_of_it_is_replaced() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        std::fs::create_dir_all(out.join("figures")).unwrap();
        std::fs::create_dir_all(out.join(".generation-x")).unwrap();
        std::fs::write(out.join(".generation-x/MANIFEST"), "report.md\n").unwrap();
        std::fs::write(out.join(".r.tmp-1"), "mine").unwrap();
        std::fs::write(out.join("figures/a.svg"), "mine").unwrap();
        let e = lock_with(out, false).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("3 entries") && msg.contains("figures/a.svg"),
            "{msg}"
        );
        assert!(
            !out.join(PRIVATE).exists(),
            "created something before refusing"
        );
        let l = lock_with(out, true).unwrap();
        // Its figures/a.svg is in the way of rlsuite's: refused, nothing written.
        let e = commit_with(out, &set("1"), true).unwrap_err();
        assert!(e.to_string().contains("figures/a.svg"), "{e}");
        assert_eq!(read(&out.join("figures/a.svg")), "mine");
        assert!(!out.join("report.md").exists());
        drop(l);
        std::fs::rename(out.join("figures/a.svg"), out.join("figures/mine.svg")).unwrap();
        let _l = lock_with(out, true).unwrap();
        commit_with(out, &set("1"), true).unwrap();
        assert_eq!(read(&out.join(".r.tmp-1")), "mine");
        assert_eq!(read(&out.join(".generation-x/MANIFEST")), "report.md\n");
        assert_eq!(read(&out.join("figures/mine.svg")), "mine");
        assert_eq!(read(&out.join("report.md")), "md 1");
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
        assert_eq!(read(&out.join("report.md")), "md 1");
        assert_eq!(read(&out.join("results.json")), "results 1");
        assert_eq!(
            names(out),
            [".rlsuite", "figures", "report.md", "results.json"]
        );
        assert_eq!(names(&out.join(PRIVATE)), [LOCK, "manifest"]);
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
            ".rlsuite",
            "MANIFEST",
        ] {
            let e = commit(d.path(), &[(PathBuf::from(bad), "x")]).unwrap_err();
            assert!(matches!(e, Error::Usage(_)), "{bad}: {e}");
        }
        let long = format!("figures/{}.svg", "x".repeat(300));
        assert!(commit(d.path(), &[(PathBuf::from(long), "x")]).is_err());
        assert!(names(d.path()).is_empty());
    }

    /// A commit record for `files` replacing `old` (as a killed writer leaves it).
    fn record(files: &[(&str, &str)], old: &[(&str, &str)]) -> String {
        let mut r = format!("{RECORD_HEADER}\n");
        for (kind, list) in [("new", files), ("old", old)] {
            for (p, t) in list {
                let w = Written::of(t.as_bytes());
                r.push_str(&format!("{kind} {} {} {p}\n", w.sha, w.len));
            }
        }
        r
    }

    #[test]
    fn an_uncommitted_generation_is_discarded_and_a_committed_one_finished() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        {
            let _l = lock(out).unwrap();
            commit(out, &set("1")).unwrap();
        }
        let staging = out.join(PRIVATE).join(STAGING);
        // A writer killed before its commit record: discarded.
        std::fs::create_dir_all(staging.join("figures")).unwrap();
        std::fs::write(staging.join("report.md"), "md half").unwrap();
        drop(lock(out).unwrap());
        assert!(!staging.exists());
        assert_eq!(read(&out.join("report.md")), "md 1");
        // One killed half-way through the switch: results.json already moved.
        std::fs::create_dir_all(staging.join("figures")).unwrap();
        std::fs::write(staging.join("figures/a.svg"), "svg 3").unwrap();
        std::fs::write(staging.join("report.md"), "md 3").unwrap();
        std::fs::write(out.join("results.json"), "results 3").unwrap();
        let r = record(
            &[
                ("results.json", "results 3"),
                ("report.md", "md 3"),
                ("figures/a.svg", "svg 3"),
            ],
            &[
                ("results.json", "results 1"),
                ("report.md", "md 1"),
                ("figures/a.svg", "svg 1"),
            ],
        );
        std::fs::write(staging.join(RECORD), r).unwrap();
        let _l = lock(out).unwrap();
        assert_eq!(read(&out.join("report.md")), "md 3");
        assert_eq!(read(&out.join("figures/a.svg")), "svg 3");
        assert_eq!(
            names(out),
            [".rlsuite", "figures", "report.md", "results.json"]
        );
        assert_eq!(
            owned::owned(out).files["report.md"],
            Some(Written::of(b"md 3"))
        );
    }

    #[test]
    fn rolling_forward_replaces_nothing_that_changed_since_the_commit() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        commit(out, &set("1")).unwrap();
        let staging = out.join(PRIVATE).join(STAGING);
        std::fs::create_dir_all(staging.join("figures")).unwrap();
        std::fs::write(staging.join("report.md"), "md 3").unwrap();
        std::fs::write(
            staging.join(RECORD),
            record(
                &[("report.md", "md 3"), ("notes.txt", "x")],
                &[("report.md", "md 1"), ("results.json", "other bytes")],
            ),
        )
        .unwrap();
        // The user edited report.md after the kill, and wrote notes.txt.
        std::fs::write(out.join("report.md"), "edited").unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        recover(out).unwrap();
        assert_eq!(read(&out.join("report.md")), "edited");
        assert_eq!(read(&out.join("notes.txt")), "mine");
        // results.json does not hold the bytes the record names: not deleted.
        assert_eq!(read(&out.join("results.json")), "results 1");
        assert!(!staging.exists());
    }

    #[test]
    fn planted_symlinks_are_refused_never_followed() {
        let d = tempfile::tempdir().unwrap();
        let victim = tempfile::tempdir().unwrap();
        std::fs::write(victim.path().join("a.svg"), "victim").unwrap();
        std::fs::write(victim.path().join("file"), "victim").unwrap();
        let out = d.path();
        commit(out, &set("1")).unwrap();
        std::fs::remove_dir_all(out.join("figures")).unwrap();
        std::os::unix::fs::symlink(victim.path(), out.join("figures")).unwrap();
        let e = commit(out, &set("2")).unwrap_err();
        assert!(e.to_string().contains("figures"), "{e}");
        std::fs::remove_file(out.join("figures")).unwrap();
        std::fs::remove_file(out.join("report.md")).unwrap();
        std::os::unix::fs::symlink(victim.path().join("file"), out.join("report.md")).unwrap();
        assert!(lock(out).is_err());
        assert!(commit(out, &set("2")).is_err());
        assert_eq!(read(&victim.path().join("a.svg")), "victim");
        assert_eq!(read(&victim.path().join("file")), "victim");
        assert!(
            std::fs::symlink_metadata(out.join("report.md"))
                .unwrap()
                .is_symlink()
        );
    }

    #[test]
    fn a_symlinked_private_folder_or_lock_and_a_read_only_folder_are_refused() {
        use std::os::unix::fs::PermissionsExt;
        let d = tempfile::tempdir().unwrap();
        let victim = d.path().join("victim");
        std::fs::create_dir(&victim).unwrap();
        let out = d.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::os::unix::fs::symlink(&victim, out.join(PRIVATE)).unwrap();
        assert!(lock_with(&out, true).is_err());
        std::fs::remove_file(out.join(PRIVATE)).unwrap();
        std::fs::create_dir(out.join(PRIVATE)).unwrap();
        std::os::unix::fs::symlink(victim.join("lock"), out.join(PRIVATE).join(LOCK)).unwrap();
        let e = lock(&out).unwrap_err();
        assert!(e.to_string().contains("symlink"), "{e}");
        assert_eq!(std::fs::read_dir(&victim).unwrap().count(), 0);

        let ro = d.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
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
        std::fs::create_dir(d.path().join(PRIVATE)).unwrap();
        std::fs::write(d.path().join(PRIVATE).join(LOCK), "stale").unwrap();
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
