//! Progress bars on stderr, drawn only when stderr is a terminal and not under CI, so
//! that stdout carries results alone and logs stay clean.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar counting `total` items (trials), or a hidden one when nobody can see it.
pub fn bar(total: u64, what: &str) -> ProgressBar {
    let visible = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
    let target = if visible {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_prefix(what.to_string());
    bar
}

/// A bar named `what` counting simulated seconds over `trials` trials of at most
/// `duration` seconds each, so that a long single trial moves too; its message counts
/// finished trials.
pub fn sim_time_bar(trials: u64, duration: f64, what: &str) -> ProgressBar {
    let bar = bar(trials.saturating_mul(duration.ceil() as u64), what);
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {human_pos}/{human_len} simulated s, {msg} ({elapsed}, eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(format!("0/{trials} trials"));
    bar
}

/// Moves a [`sim_time_bar`] as one trial advances, a whole simulated second at a time.
pub struct SimTime {
    bar: ProgressBar,
    /// Whole simulated seconds already added to the bar.
    shown: u64,
}

impl SimTime {
    /// Starts counting a trial at simulated time 0 (on a handle of the shared `bar`).
    pub fn new(bar: &ProgressBar) -> Self {
        Self {
            bar: bar.clone(),
            shown: 0,
        }
    }

    /// The trial has reached simulated time `time`.
    pub fn at(&mut self, time: f64) {
        let whole = time as u64;
        if whole > self.shown {
            self.bar.inc(whole - self.shown);
            self.shown = whole;
        }
    }

    /// The trial has ended (at its time cap or with its coverages done): the rest of its
    /// `duration` counts as done.
    pub fn finish(mut self, duration: f64) {
        self.at(duration.ceil());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_time_counts_whole_simulated_seconds_and_the_rest_of_a_finished_trial() {
        let bar = ProgressBar::hidden();
        bar.set_length(2 * 10);
        let mut first = SimTime::new(&bar);
        first.at(0.9);
        assert_eq!(bar.position(), 0);
        first.at(3.2);
        assert_eq!(bar.position(), 3);
        first.at(3.9);
        assert_eq!(bar.position(), 3);
        // Its coverages done at 4.5 s: the trial's other 6 s of its 10 s budget count too.
        first.at(4.5);
        first.finish(10.0);
        assert_eq!(bar.position(), 10);
        let mut second = SimTime::new(&bar);
        second.at(7.0);
        assert_eq!(bar.position(), 17);
        second.finish(9.5);
        assert_eq!(bar.position(), 20);
    }
}
