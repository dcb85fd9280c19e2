//! Progress of a run on stderr: a bar on a terminal, a plain line every ten seconds
//! otherwise, nothing with `--quiet`. Never written into any output.

use crate::exec::executor::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Progress on stderr.
pub(crate) struct Reporter {
    bar: Option<ProgressBar>,
    plain: Option<Mutex<(Instant, u64)>>,
    total: u64,
    done: AtomicU64,
    steps: AtomicU64,
    start: Instant,
}

impl Reporter {
    pub(crate) fn new(mode: Progress, total: u64) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (mode == Progress::Auto && tty).then(|| {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} runs  {msg}  eta {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        let plain = (mode == Progress::Auto && !tty).then(|| Mutex::new((Instant::now(), 0)));
        Reporter {
            bar,
            plain,
            total,
            done: AtomicU64::new(0),
            steps: AtomicU64::new(0),
            start: Instant::now(),
        }
    }

    pub(crate) fn inc(&self, n: u64, steps: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        let steps = self.steps.fetch_add(steps, Ordering::Relaxed) + steps;
        if let Some(b) = &self.bar {
            b.inc(n);
            let secs = self.start.elapsed().as_secs_f64();
            if secs > 0.0 {
                b.set_message(crate::cli::rate(steps as f64 / secs));
            }
        }
        if let Some(p) = &self.plain
            && let Ok(mut last) = p.lock()
            && last.0.elapsed() >= Duration::from_secs(10)
            && done > last.1
        {
            eprintln!(
                "progress: {done}/{} runs, {} environment steps",
                self.total,
                crate::cli::group(steps)
            );
            *last = (Instant::now(), done);
        }
    }

    pub(crate) fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
