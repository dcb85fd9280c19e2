//! Sleeping on a word of the shared region until it changes (`FUTEX_WAIT`, shared
//! between processes), and waking its sleeper; elsewhere a plain sleep.

use std::sync::atomic::AtomicU32;

/// Sleep while `word` holds `value`, at most `ms` milliseconds.
#[cfg(target_os = "linux")]
pub fn wait(word: &AtomicU32, value: u32, ms: i32) {
    let t = libc::timespec {
        tv_sec: 0,
        tv_nsec: ms as libc::c_long * 1_000_000,
    };
    // SAFETY: FUTEX_WAIT on a valid, aligned word of a shared mapping, with a
    // timeout; the kernel only reads the word and the timespec.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT,
            value,
            &t as *const libc::timespec,
            std::ptr::null::<u32>(),
            0u32,
        );
    }
}

/// Wake the sleeper on `word`.
#[cfg(target_os = "linux")]
pub fn wake(word: &AtomicU32) {
    // SAFETY: FUTEX_WAKE on a valid word; wakes at most one waiter.
    unsafe {
        libc::syscall(libc::SYS_futex, word.as_ptr(), libc::FUTEX_WAKE, 1i32);
    }
}

#[cfg(not(target_os = "linux"))]
pub fn wait(_word: &AtomicU32, _value: u32, ms: i32) {
    std::thread::sleep(std::time::Duration::from_millis(ms as u64));
}

#[cfg(not(target_os = "linux"))]
pub fn wake(_word: &AtomicU32) {}
