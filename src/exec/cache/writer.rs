//! This process's pack: created under a name of its own, locked, stamped and renamed
//! before anything is appended to it, and closed past [`PACK_MAX`].

use super::Cache;
use super::folder::{real_dir, tag};
use crate::exec::pack::{self, MAGIC};
use std::fs::File;
use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;

/// A pack is closed and a new one begun past this size.
pub(super) const PACK_MAX: u64 = 1 << 28;

/// This process's pack being appended to.
pub(super) struct Writer {
    pub(super) file: File,
    pub(super) path: PathBuf,
    pub(super) len: u64,
    /// Its number in the index, once the index exists.
    pub(super) pack: Option<usize>,
}

impl Cache {
    /// Create this process's pack (and the folders, refusing symlinked ones). The pack
    /// is created as `<name>.pack.new`, a name neither readers nor `cache prune` look
    /// at, locked, stamped with [`MAGIC`], and only then renamed to `<name>.pack`: a
    /// pack prune can see is always locked while its process writes it.
    pub(super) fn begin_pack(&self) -> std::io::Result<Writer> {
        real_dir(&self.dir)?;
        tag(&self.dir);
        let dir = self.packs_dir();
        real_dir(&dir)?;
        let name = crate::atomic::random_hex();
        let new = dir.join(format!("{name}{}", pack::NEW_SUFFIX));
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&new)?;
        let begun = (|| {
            test_delay();
            // Held while this process writes: `cache prune` leaves locked packs alone.
            file.lock()?;
            (&file).write_all(MAGIC)?;
            let path = dir.join(format!("{name}.pack"));
            std::fs::rename(&new, &path)?;
            Ok(path)
        })();
        let path = match begun {
            Ok(p) => p,
            Err(e) => {
                let _ = std::fs::remove_file(&new);
                return Err(e);
            }
        };
        Ok(Writer {
            file,
            path,
            len: MAGIC.len() as u64,
            pack: None,
        })
    }
}

/// A test seam: `RLSUITE_TEST_PACK_DELAY_MS` widens the moment between a pack's creation
/// and its lock (the window `cache prune` must never see), for the tests only.
fn test_delay() {
    if let Some(ms) =
        std::env::var_os("RLSUITE_TEST_PACK_DELAY_MS").and_then(|v| v.to_str()?.parse::<u64>().ok())
    {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(60_000)));
    }
}
