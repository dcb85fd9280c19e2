//! SIGINT and SIGTERM: stop promptly and cleanly.
//!
//! [`install`] replaces the default handlers with one that only records the signal; a
//! watcher thread notices it within a few milliseconds and then, while no generation is
//! being switched into place ([`crate::outdir::SWITCH`]), removes the temporary files in
//! flight ([`crate::atomic::remove_in_flight`]) and an uncommitted generation (the output
//! folder's `.rlsuite/staging/`, only rlsuite's own), and
//! exits with 130 (SIGINT) or 143 (SIGTERM). Workers stop with the process; finished
//! cache entries, each written atomically when its repetition ends, stay; the previous
//! outputs stay as they were unless the new set was already committed.

use std::path::PathBuf;
use std::sync::atomic::{AtomicI32, Ordering};

static RECEIVED: AtomicI32 = AtomicI32::new(0);

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    RECEIVED.store(sig, Ordering::SeqCst);
}

/// Install the handlers; `out` is the output folder being written, if any.
pub fn install(out: Option<PathBuf>) {
    #[cfg(unix)]
    {
        // SAFETY: `sigaction` with a handler that only stores to an atomic.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut sa.sa_mask);
            sa.sa_flags = libc::SA_RESTART;
            libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut());
            libc::sigaction(libc::SIGTERM, &sa, std::ptr::null_mut());
        }
        let _ = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                loop {
                    let sig = RECEIVED.load(Ordering::SeqCst);
                    if sig != 0 {
                        stop(sig, out.as_deref());
                    }
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
            });
    }
    #[cfg(not(unix))]
    let _ = out;
}

#[cfg(unix)]
fn stop(sig: i32, out: Option<&std::path::Path>) -> ! {
    // Never in the middle of a switch: wait for it to finish.
    let _guard = crate::outdir::SWITCH
        .lock()
        .unwrap_or_else(|p| p.into_inner());
    crate::atomic::remove_in_flight();
    if let Some(out) = out {
        crate::outdir::discard_uncommitted(out);
    }
    let name = if sig == libc::SIGINT {
        "SIGINT"
    } else {
        "SIGTERM"
    };
    eprintln!(
        "interrupted ({name}): finished repetitions stay in the cache; previous outputs are unchanged"
    );
    std::process::exit(128 + sig);
}
