//! The simulation rate: a multiple of real time or as fast as possible, and the clock
//! that keeps a run at it.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// Fastest multiple of real time a user may ask for; beyond it, ask for `max`.
pub const MAX_RATE: f64 = 100_000.0;

/// Slowest multiple of real time a user may ask for.
pub const MIN_RATE: f64 = 0.001;

/// How far behind its rate a run may fall before the clock gives up catching up: a run
/// slower than asked runs as fast as it can, without bursts after a stall.
const MAX_LAG: Duration = Duration::from_millis(500);

/// How fast the simulation runs against the wall clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Rate {
    /// Simulated seconds per wall second.
    RealTime(f64),
    /// As fast as possible: always `"max"`.
    Max(MaxTag),
}

/// The word `max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MaxTag {
    /// As fast as possible.
    Max,
}

impl Rate {
    /// As fast as possible.
    pub const MAX: Rate = Rate::Max(MaxTag::Max);

    /// `max` or a multiple of real time, checked; the error names the valid range.
    pub fn parse(s: &str) -> Result<Rate, String> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("max") {
            return Ok(Rate::MAX);
        }
        let v: f64 = s
            .parse()
            .map_err(|_| format!("{s} is not a rate: expected max or a number"))?;
        Rate::RealTime(v).checked()
    }

    /// The rate if in range.
    pub fn checked(self) -> Result<Rate, String> {
        match self {
            Rate::Max(_) => Ok(self),
            Rate::RealTime(v) if v.is_finite() && (MIN_RATE..=MAX_RATE).contains(&v) => Ok(self),
            Rate::RealTime(v) => Err(format!(
                "{v} is out of range: expected max or {MIN_RATE} to {MAX_RATE} times real time"
            )),
        }
    }
}

/// Keeps a run at its rate: how many steps are due now, and how long to wait otherwise.
#[derive(Debug, Clone)]
pub struct Clock {
    rate: Rate,
    dt: f64,
    wall: Instant,
    sim: f64,
}

impl Clock {
    /// A clock for steps of `dt` seconds at `rate`, starting now at simulated time `sim`.
    pub fn new(rate: Rate, dt: f64, sim: f64) -> Self {
        Self {
            rate,
            dt,
            wall: Instant::now(),
            sim,
        }
    }

    /// The rate.
    pub fn rate(&self) -> Rate {
        self.rate
    }

    /// Starts counting again from now at simulated time `sim` (after a pause, a change of
    /// rate, or single steps).
    pub fn restart(&mut self, rate: Rate, sim: f64) {
        *self = Self::new(rate, self.dt, sim);
    }

    /// Steps due at simulated time `sim` (`u64::MAX` as fast as possible), and how long
    /// to wait for the next one when none is.
    pub fn due(&mut self, sim: f64) -> (u64, Duration) {
        let Rate::RealTime(rate) = self.rate else {
            return (u64::MAX, Duration::ZERO);
        };
        let elapsed = self.wall.elapsed();
        let target = self.sim + rate * elapsed.as_secs_f64();
        if target - sim > rate * MAX_LAG.as_secs_f64() {
            // Too far behind to catch up: carry on from here at full speed.
            self.restart(self.rate, sim);
            return (u64::MAX, Duration::ZERO);
        }
        let behind = target - sim;
        if behind >= self.dt {
            return ((behind / self.dt).floor() as u64, Duration::ZERO);
        }
        let wait = (self.dt - behind) / rate;
        (0, Duration::from_secs_f64(wait.clamp(0.0, 0.05)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_parse_and_are_checked() {
        assert_eq!(Rate::parse("max"), Ok(Rate::MAX));
        assert_eq!(Rate::parse(" 10 "), Ok(Rate::RealTime(10.0)));
        assert!(Rate::parse("0").unwrap_err().contains("0.001 to 100000"));
        assert!(Rate::parse("nan").is_err());
        assert!(Rate::parse("fast").unwrap_err().contains("expected max"));
        let json: Rate = serde_json::from_str("\"max\"").unwrap();
        assert_eq!(json, Rate::MAX);
        assert_eq!(serde_json::to_string(&Rate::RealTime(2.5)).unwrap(), "2.5");
    }

    #[test]
    fn a_real_time_clock_waits_and_then_gives_steps() {
        let mut c = Clock::new(Rate::RealTime(1.0), 0.01, 0.0);
        let (n, wait) = c.due(0.0);
        // Nothing is due the instant it starts; the wait is at most one step.
        assert!(n <= 1, "{n}");
        assert!(wait <= Duration::from_millis(10));
        let mut max = Clock::new(Rate::MAX, 0.01, 0.0);
        assert_eq!(max.due(123.0).0, u64::MAX);
    }
}
