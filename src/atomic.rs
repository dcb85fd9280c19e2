//! Atomic file writes, shared by the cache and the report writer.
//!
//! A file is written to a temporary sibling and renamed over its path, so readers see the
//! old file or the new one, never a partial one. A durable write also fsyncs the file
//! and (where the platform allows) its folder; the cache skips that, as its entries carry
//! a checksum and a damaged one is recomputed.

use std::io::Write;
use std::path::{Path, PathBuf};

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
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if durable {
            f.flush()?;
            f.sync_all()?;
        }
        drop(f);
        std::fs::rename(&tmp, path)?;
        // Persist the rename (best effort: not every platform can open a folder).
        if durable && let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        super::write(&p, b"one", true).unwrap();
        super::write(&p, b"two", false).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(super::write(&dir.path().join("missing/a.txt"), b"x", true).is_err());
    }
}
