//! The cache folder as a folder: created without following symlinks, marked with
//! rlsuite's `CACHEDIR.TAG` (how rlsuite knows a folder is its cache), and the small files
//! written into it whole through temporaries of unpredictable names.

use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// Create `dir` if needed and refuse it unless it is a real folder (not a symlink).
pub(super) fn real_dir(dir: &Path) -> std::io::Result<()> {
    match std::fs::create_dir(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            if std::fs::symlink_metadata(dir)?.is_dir() {
                Ok(())
            } else {
                Err(std::io::Error::other(format!(
                    "{} is not a folder (a symlink or a file); refusing to write through it",
                    dir.display()
                )))
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(dir)?;
            real_dir(dir)
        }
        Err(e) => Err(e),
    }
}

/// The `CACHEDIR.TAG` rlsuite writes (<https://bford.info/cachedir/>).
const TAG: &[u8] = b"Signature: 8a477f597d28d172789f06886806bc55\n# rlsuite's result cache: entries are recomputed when missing.\n";
/// The tag's name.
pub const TAG_NAME: &str = "CACHEDIR.TAG";

/// Mark the folder as a cache, once.
pub(crate) fn tag(dir: &Path) {
    let p = dir.join(TAG_NAME);
    if std::fs::symlink_metadata(&p).is_err() {
        let _ = write_exclusive(dir, &p, TAG);
    }
}

/// Whether `dir` is an rlsuite cache: a folder (not a symlink) holding the
/// `CACHEDIR.TAG` rlsuite writes, a regular file. rlsuite writes into, and `cache prune`
/// deletes from, no other folder that holds anything.
pub fn is_rlsuite_cache(dir: &Path) -> bool {
    use std::io::Read;
    if !std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir()) {
        return false;
    }
    let Ok(f) = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(dir.join(TAG_NAME))
    else {
        return false;
    };
    if !f.metadata().is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut head = Vec::new();
    let _ = f.take(4096).read_to_end(&mut head);
    head.starts_with(&TAG[..44]) && head.windows(7).any(|w| w == b"rlsuite")
}

/// Write `bytes` to a fresh, exclusively created temporary file of `dir` with an
/// unpredictable name, then rename it to `path`.
pub(crate) fn write_exclusive(dir: &Path, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp-{}", crate::atomic::random_hex()));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&tmp)?;
        f.write_all(bytes)?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Whether a file name is one of the temporary files [`write_exclusive`] makes
/// (`.<name>.tmp-<32 hex>`; only looked for inside an rlsuite cache).
pub(crate) fn is_temporary(name: &str) -> bool {
    name.starts_with('.')
        && name
            .rsplit_once(".tmp-")
            .is_some_and(|(_, r)| is_temporary_tail(&format!(".tmp-{r}")))
}

/// Whether `tail` is the end rlsuite gives a temporary file's name in a cache (`.tmp-<32 hex>`).
pub fn is_temporary_tail(tail: &str) -> bool {
    tail.strip_prefix(".tmp-").is_some_and(|r| {
        r.len() == 32
            && r.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    })
}
