//! Atomic file writes, shared by the cache and the report writer.
//!
//! A file is written to a temporary sibling and renamed over its path, so readers see the
//! old file or the new one, never a partial one. A durable write also fsyncs the file
//! and (where the platform allows) its folder; the cache skips that, as its entries carry
//! a checksum and a damaged one is recomputed.
//!
//! Temporary files are named `.<name>.tmp-<random>` with 128 unpredictable bits and are
//! created exclusively (`create_new`, which never follows a symlink planted at that
//! name). A rename replaces the final path component itself: a symlink planted at the
//! destination is replaced, never followed. Every temporary file in flight is
//! registered, so a signal handler can remove them before the process exits
//! ([`remove_in_flight`]). Nothing is ever removed because its name looks like a
//! temporary file: the outputs are staged in the output folder's own `.rlsuite/`
//! ([`crate::outdir`]), and `cache prune` looks for temporaries only in rlsuite's caches.

use std::collections::BTreeSet;
use std::hash::{BuildHasher, Hasher};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The marker every temporary file name carries.
pub const TEMP_MARKER: &str = ".tmp-";

/// Temporary files currently being written (removed by a signal handler on exit).
static IN_FLIGHT: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

/// 32 hex digits nobody can predict: keyed SipHash (the standard library seeds its keys
/// from the operating system's generator) over the process id, a counter and the clock.
pub fn random_hex() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let mut out = String::with_capacity(32);
    for salt in 0..2u64 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u64(std::process::id() as u64);
        h.write_u64(n);
        h.write_u64(t);
        h.write_u64(salt);
        out.push_str(&format!("{:016x}", h.finish()));
    }
    out
}

/// Create a new file at `path`, failing if anything (a file, a symlink) is already there.
pub fn create_exclusive(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
}

/// Write `bytes` to `path` atomically; `durable` also fsyncs.
pub fn write(path: &Path, bytes: &[u8], durable: bool) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other(format!("{}: not a file path", path.display())))?
        .to_string_lossy()
        .into_owned();
    // Keep the temporary name within the usual 255-byte limit whatever the file name.
    let short: String = name.chars().take(64).collect();
    let tmp = dir.join(format!(".{short}{TEMP_MARKER}{}", random_hex()));
    let mut f = create_exclusive(&tmp)?;
    register(&tmp);
    let result = (|| -> std::io::Result<()> {
        f.write_all(bytes)?;
        if durable {
            f.flush()?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)?;
        // Persist the rename (best effort: not every platform can open a folder).
        if durable && let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    drop(f);
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    unregister(&tmp);
    result
}

fn register(p: &Path) {
    if let Ok(mut s) = IN_FLIGHT.lock() {
        s.insert(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut s) = IN_FLIGHT.lock() {
        s.remove(p);
    }
}

/// Remove every temporary file being written right now (for a signal handler, just
/// before the process exits).
pub fn remove_in_flight() {
    let paths: Vec<PathBuf> = match IN_FLIGHT.lock() {
        Ok(s) => s.iter().cloned().collect(),
        Err(p) => p.into_inner().iter().cloned().collect(),
    };
    for p in paths {
        let _ = std::fs::remove_file(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write(&p, b"one", true).unwrap();
        write(&p, b"two", false).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(write(&dir.path().join("missing/a.txt"), b"x", true).is_err());
        // No temporary of this test is still registered (other tests write beside it).
        assert!(
            !IN_FLIGHT
                .lock()
                .unwrap()
                .iter()
                .any(|t| t.starts_with(dir.path()))
        );
    }

    #[test]
    fn temporary_names_are_unpredictable() {
        let a = random_hex();
        let b = random_hex();
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_at_the_destination_is_replaced_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "keep").unwrap();
        let p = dir.path().join("out.txt");
        std::os::unix::fs::symlink(&victim, &p).unwrap();
        write(&p, b"new", true).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        assert!(!std::fs::symlink_metadata(&p).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
    }

    #[cfg(unix)]
    #[test]
    fn exclusive_creation_refuses_a_planted_symlink() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        let p = dir.path().join(".x.tmp-1");
        std::os::unix::fs::symlink(&victim, &p).unwrap();
        assert!(create_exclusive(&p).is_err());
        assert!(!victim.exists());
    }
}
