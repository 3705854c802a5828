//! The progress of a running experiment as bars on stderr (one per part: trials for a
//! grid part, simulated seconds for a physics part, so that a few long trials move too),
//! and the test hook that interrupts it after a number of trials as if Ctrl-C had been
//! pressed.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ant_sim::experiments::Observer;
use indicatif::ProgressBar;

/// A bar per running part, and `--interrupt-after-trials`.
pub struct Bars<'a> {
    bar: Mutex<Option<Part>>,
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

/// The running part's bar.
struct Part {
    bar: ProgressBar,
    /// `Some((finished, planned))` trials when the bar counts simulated seconds (its
    /// message counts the trials); `None` when it counts trials.
    trials: Option<(u64, u64)>,
}

impl Observer for Bars<'_> {
    fn part_started(&self, label: &str, trials: u64) {
        if let Ok(mut part) = self.bar.lock() {
            *part = Some(Part {
                bar: crate::progress::bar(trials, label),
                trials: None,
            });
        }
    }

    fn physics_part_started(&self, label: &str, trials: u64, seconds: f64) {
        if let Ok(mut part) = self.bar.lock() {
            *part = Some(Part {
                bar: crate::progress::sim_time_bar(trials, seconds, label),
                trials: Some((0, trials)),
            });
        }
    }

    fn simulated(&self, seconds: u64) {
        if let Ok(part) = self.bar.lock()
            && let Some(part) = part.as_ref()
        {
            part.bar.inc(seconds);
        }
    }

    fn trial_finished(&self) {
        if let Ok(mut part) = self.bar.lock()
            && let Some(part) = part.as_mut()
        {
            match &mut part.trials {
                None => part.bar.inc(1),
                Some((done, planned)) => {
                    *done += 1;
                    part.bar.set_message(format!("{done}/{planned} trials"));
                }
            }
        }
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if self.stop_after.is_some_and(|n| done >= n) {
            self.stop.store(true, Ordering::Relaxed);
        }
    }

    fn part_finished(&self, _label: &str) {
        if let Ok(mut part) = self.bar.lock()
            && let Some(part) = part.take()
        {
            part.bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn position(bars: &Bars<'_>) -> (u64, Option<u64>, String) {
        let part = bars.bar.lock().unwrap();
        let bar = &part.as_ref().unwrap().bar;
        (bar.position(), bar.length(), bar.message())
    }

    #[test]
    fn grid_parts_count_trials_and_physics_parts_simulated_seconds() {
        let stop = AtomicBool::new(false);
        let bars = Bars::new(&stop, None);
        bars.part_started("grid", 4);
        bars.trial_finished();
        assert_eq!(position(&bars).0, 1);
        assert_eq!(position(&bars).1, Some(4));
        bars.part_finished("grid");

        bars.physics_part_started("physics", 2, 9.5);
        assert_eq!(position(&bars), (0, Some(20), "0/2 trials".to_string()));
        bars.simulated(7);
        bars.trial_finished();
        assert_eq!(position(&bars), (7, Some(20), "1/2 trials".to_string()));
        bars.part_finished("physics");
        assert!(bars.bar.lock().unwrap().is_none());
    }

    #[test]
    fn the_test_hook_stops_after_the_given_number_of_trials() {
        let stop = AtomicBool::new(false);
        let bars = Bars::new(&stop, Some(2));
        bars.physics_part_started("physics", 3, 1.0);
        bars.trial_finished();
        assert!(!stop.load(Ordering::Relaxed));
        bars.trial_finished();
        assert!(stop.load(Ordering::Relaxed));
    }
}
