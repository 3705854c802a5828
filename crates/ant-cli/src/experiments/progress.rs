//! The progress of a running experiment as bars on stderr (one per part), and the test
//! hook that interrupts it after a number of trials as if Ctrl-C had been pressed.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ant_sim::experiments::Observer;
use indicatif::ProgressBar;

/// A bar per running part, and `--interrupt-after-trials`.
pub struct Bars<'a> {
    bar: Mutex<Option<ProgressBar>>,
    /// Set once `stop_after` trials have finished.
    stop: &'a AtomicBool,
    /// Set `stop` once this many trials have finished, counted over every part of
    /// every experiment run.
    stop_after: Option<u64>,
    /// Trials finished so far.
    done: AtomicU64,
}

impl<'a> Bars<'a> {
    /// Bars that set `stop` after `stop_after` finished trials, if given.
    pub fn new(stop: &'a AtomicBool, stop_after: Option<u64>) -> Self {
        Self {
            bar: Mutex::new(None),
            stop,
            stop_after,
            done: AtomicU64::new(0),
        }
    }
}

impl Observer for Bars<'_> {
    fn part_started(&self, label: &str, trials: u64) {
        if let Ok(mut bar) = self.bar.lock() {
            *bar = Some(crate::progress::bar(trials, label));
        }
    }

    fn trial_finished(&self) {
        if let Ok(bar) = self.bar.lock()
            && let Some(bar) = bar.as_ref()
        {
            bar.inc(1);
        }
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if self.stop_after.is_some_and(|n| done >= n) {
            self.stop.store(true, Ordering::Relaxed);
        }
    }

    fn part_finished(&self, _label: &str) {
        if let Ok(mut bar) = self.bar.lock()
            && let Some(bar) = bar.take()
        {
            bar.finish_and_clear();
        }
    }
}
