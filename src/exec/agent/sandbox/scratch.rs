//! The scratch folder of one agent process (its `HOME` and `TMPDIR`, the only place a
//! sandboxed agent may write): created fresh for this user only, removed on drop.

use std::path::PathBuf;

/// A scratch folder of one agent process (its `HOME` and `TMPDIR`), removed on drop.
pub struct Scratch {
    pub path: PathBuf,
}

impl Scratch {
    /// A new, empty folder under the system's temporary folder, only for this user.
    pub fn create() -> std::io::Result<Scratch> {
        use std::os::unix::fs::DirBuilderExt;
        use std::sync::atomic::{AtomicU64, Ordering};
        static N: AtomicU64 = AtomicU64::new(0);
        let base = std::env::temp_dir();
        let mut last = None;
        for _ in 0..16 {
            let mut b = [0u8; 8];
            getrandom(&mut b);
            let name = format!(
                "rlsuite-agent-{}-{}-{:016x}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed),
                u64::from_le_bytes(b)
            );
            let path = base.join(name);
            match std::fs::DirBuilder::new().mode(0o700).create(&path) {
                Ok(()) => return Ok(Scratch { path }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(e),
            }
        }
        Err(last.unwrap_or_else(|| std::io::Error::other("no free scratch folder name")))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        // remove_dir_all never follows a symbolic link an agent left there.
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

fn getrandom(b: &mut [u8]) {
    #[cfg(target_os = "linux")]
    // SAFETY: writes at most b.len() bytes into b.
    unsafe {
        libc::getrandom(b.as_mut_ptr().cast(), b.len(), 0);
    }
}
