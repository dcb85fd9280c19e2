//! A mapping of the shared region, on either side: rlsuite's creates the sealed memory
//! file and writes the header, the agent's maps the descriptor it was given and checks it;
//! the header's words (the busy-wait budget) and the unmapping on drop.

use super::{CAP, CAPACITY, ENV_FD, LAYOUT, MAGIC, MAX_SPIN_US, SIZE, SPIN};
use std::io;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

/// A mapping of the region.
pub struct Region {
    pub(super) base: *mut u8,
    fd: i32,
}

// SAFETY: the mapping is plain shared memory, accessed through atomics and byte copies.
unsafe impl Send for Region {}

impl Region {
    /// A new region (rlsuite's side): a sealed memory file with the header written.
    #[cfg(target_os = "linux")]
    pub fn create() -> io::Result<Region> {
        // SAFETY: plain system calls on a descriptor this function owns; the mapping is
        // exactly SIZE bytes of a file sealed at SIZE bytes.
        unsafe {
            let fd = libc::memfd_create(
                c"rlsuite-agent".as_ptr(),
                libc::MFD_CLOEXEC | libc::MFD_ALLOW_SEALING,
            );
            if fd < 0 {
                return Err(io::Error::last_os_error());
            }
            let seals = libc::F_SEAL_SHRINK | libc::F_SEAL_GROW | libc::F_SEAL_SEAL;
            if libc::ftruncate(fd, SIZE as libc::off_t) != 0
                || libc::fcntl(fd, libc::F_ADD_SEALS, seals) != 0
            {
                let e = io::Error::last_os_error();
                libc::close(fd);
                return Err(e);
            }
            let r = Region::map(fd)?;
            r.word(CAPACITY).store(CAP as u32, Ordering::Relaxed);
            r.word(4).store(LAYOUT, Ordering::Relaxed);
            r.word(0).store(MAGIC, Ordering::Release);
            Ok(r)
        }
    }

    #[cfg(not(target_os = "linux"))]
    pub fn create() -> io::Result<Region> {
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "shared memory is offered on Linux only",
        ))
    }

    /// The agent's side: the region named by [`ENV_FD`], if rlsuite offered one and it
    /// is what it should be (size, magic, layout).
    pub fn from_env() -> Option<Region> {
        let fd: i32 = std::env::var(ENV_FD).ok()?.trim().parse().ok()?;
        // SAFETY: fstat on a descriptor number only reads its status.
        let size = unsafe {
            let mut st: libc::stat = std::mem::zeroed();
            if libc::fstat(fd, &mut st) != 0 {
                return None;
            }
            st.st_size
        };
        if size != SIZE as libc::off_t {
            return None;
        }
        let r = Region::map(fd).ok()?;
        (r.word(0).load(Ordering::Acquire) == MAGIC && r.word(4).load(Ordering::Relaxed) == LAYOUT)
            .then_some(r)
    }

    pub(super) fn map(fd: i32) -> io::Result<Region> {
        // SAFETY: a fresh shared mapping of SIZE bytes; failure is checked.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                SIZE,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        if p == libc::MAP_FAILED {
            return Err(io::Error::last_os_error());
        }
        Ok(Region { base: p.cast(), fd })
    }

    /// The region's file descriptor (to hand to the agent).
    pub fn fd(&self) -> i32 {
        self.fd
    }

    pub(super) fn word(&self, offset: usize) -> &AtomicU32 {
        debug_assert!(offset.is_multiple_of(4) && offset + 4 <= SIZE);
        // SAFETY: in bounds and aligned (the mapping is page-aligned); shared memory is
        // only ever accessed as atomics at these offsets.
        unsafe { &*self.base.add(offset).cast::<AtomicU32>() }
    }

    /// Tell both sides how long to busy-wait before sleeping, microseconds.
    pub fn set_spin_us(&self, us: u32) {
        self.word(SPIN)
            .store(us.min(MAX_SPIN_US), Ordering::Relaxed);
    }

    /// How long to busy-wait before sleeping (clamped: the agent may have written it).
    pub fn spin(&self) -> Duration {
        Duration::from_micros(self.word(SPIN).load(Ordering::Relaxed).min(MAX_SPIN_US) as u64)
    }
}

impl Drop for Region {
    fn drop(&mut self) {
        // SAFETY: unmapping this mapping once; the descriptor is this region's.
        unsafe {
            libc::munmap(self.base.cast(), SIZE);
            libc::close(self.fd);
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn the_region_cannot_be_shrunk_by_the_agent() {
        let r = Region::create().unwrap();
        assert_ne!(unsafe { libc::ftruncate(r.fd(), 0) }, 0);
        assert_ne!(
            unsafe { libc::ftruncate(r.fd(), 2 * SIZE as libc::off_t) },
            0
        );
    }
}
