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
    total: AtomicU64,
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
            total: AtomicU64::new(total),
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
                self.total.load(Ordering::Relaxed),
                crate::cli::group(steps)
            );
            *last = (Instant::now(), done);
        }
    }

    /// The runs counted so far.
    pub(crate) fn done(&self) -> u64 {
        self.done.load(Ordering::Relaxed)
    }

    /// The count's end.
    pub(crate) fn total(&self) -> u64 {
        self.total.load(Ordering::Relaxed)
    }

    /// The count's end, once it is known exactly (the evaluation stage's repetitions).
    pub(crate) fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        if let Some(b) = &self.bar {
            b.set_length(total);
        }
    }

    /// The end: the bar is cleared; plain progress lines, if any were written, end with
    /// the final count (the total the summary line gives).
    pub(crate) fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        if let Some(p) = &self.plain
            && let Ok(last) = p.lock()
            && last.1 > 0
            && self.done() > last.1
        {
            eprintln!(
                "progress: {}/{} runs, {} environment steps",
                self.done(),
                self.total(),
                crate::cli::group(self.steps.load(Ordering::Relaxed))
            );
        }
    }
}
