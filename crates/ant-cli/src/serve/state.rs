//! What the server shows of its run between requests: the status, refreshed by the
//! simulation thread, a bounded history of events, paged by `GET /events`, and a bounded
//! history of the commands applied, shown by `GET /snapshot/state.json`.

use std::collections::VecDeque;

use ant_sim::command::Command;
use ant_sim::sim::{Event, EventKind, Simulation};
use serde::Serialize;

use super::live::{LiveCounts, LiveRates};
use super::pace::Rate;

/// Events kept for `GET /events`: enough for a client polling every few seconds on a
/// busy run; older ones are dropped and counted.
pub const EVENT_HISTORY: usize = 10_000;

/// Most events one `GET /events` returns.
pub const EVENT_PAGE_MAX: usize = 1_000;

/// Commands kept for `GET /snapshot/state.json`, the newest: a served run can take
/// commands for good, and memory must not grow with them. Older ones are counted; the
/// recording (which spills every command to disk) still rebuilds the whole run.
pub const COMMAND_HISTORY: usize = 10_000;

/// One robot as `GET /status` shows it.
#[derive(Debug, Clone, Serialize)]
pub struct RobotStatus {
    /// Robot id.
    pub id: u32,
    /// Centre, metres.
    pub x: f64,
    /// Centre, metres.
    pub y: f64,
    /// Heading, degrees counter-clockwise from +x.
    pub heading_deg: f64,
    /// Whether a fault stopped it.
    pub failed: bool,
    /// Whether it is stuck.
    pub stuck: bool,
}

/// The recording as `GET /status` shows it.
#[derive(Debug, Clone, Serialize)]
pub struct RecordingStatus {
    /// The file being written (its final name).
    pub file: String,
    /// Bytes written to it so far.
    pub bytes: u64,
    /// Files finished before it.
    pub finished: Vec<String>,
}

/// `GET /status`.
#[derive(Debug, Clone, Serialize)]
pub struct Status {
    /// Simulated time, seconds.
    pub time: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Whether the run is paused.
    pub paused: bool,
    /// Simulation rate asked for.
    pub rate: Rate,
    /// Simulated seconds per wall second, measured over the last second or so.
    pub sim_speed: f64,
    /// The robots' speed factor (1 = as commanded).
    pub speed_factor: f64,
    /// Coverages completed.
    pub coverages: usize,
    /// Duration of each completed coverage, seconds.
    pub cover_times: Vec<f64>,
    /// Covered fraction of the coverage in progress.
    pub covered_fraction: f64,
    /// The robots.
    pub robots: Vec<RobotStatus>,
    /// Times a robot became stuck, in all.
    pub stuck_events: u64,
    /// Events so far, in all (`GET /events` pages them).
    pub events: u64,
    /// Foxglove WebSocket clients connected.
    pub clients: usize,
    /// Requests refused because the simulation thread was busy.
    pub busy_refusals: u64,
    /// The recording, if the run is recorded.
    pub recording: Option<RecordingStatus>,
    /// Wall-clock seconds since the server started.
    pub wall_seconds: f64,
    /// The live topics' wall-clock rates, Hz.
    pub live_rates: Option<LiveRates>,
    /// Messages sent to live clients so far, per topic (each message once, however many
    /// clients take it; what each client dropped is not known).
    pub live_sent: Option<LiveCounts>,
}

impl Status {
    /// The parts of the status read off `sim`; the rest are the engine's to fill in.
    pub fn of(sim: &Simulation, stuck_events: u64, events: u64) -> Self {
        let robots = sim
            .poses()
            .map(|(id, p)| RobotStatus {
                id: id.0,
                x: p.x,
                y: p.y,
                heading_deg: p.heading.to_degrees(),
                failed: sim.has_failed(id).unwrap_or(false),
                stuck: sim.is_stuck(id).unwrap_or(false),
            })
            .collect();
        Self {
            time: sim.time(),
            steps: sim.steps(),
            paused: false,
            rate: Rate::RealTime(1.0),
            sim_speed: 0.0,
            speed_factor: sim.speed_factor(),
            coverages: sim.coverage().completed(),
            cover_times: sim.coverage().cover_times(),
            covered_fraction: sim.coverage().covered_fraction(),
            robots,
            stuck_events,
            events,
            clients: 0,
            busy_refusals: 0,
            recording: None,
            wall_seconds: 0.0,
            live_rates: None,
            live_sent: None,
        }
    }
}

/// The recent events, numbered from the run's first.
#[derive(Debug, Default)]
pub struct EventLog {
    first: u64,
    events: VecDeque<Event>,
    stuck: u64,
}

/// One page of `GET /events`.
#[derive(Debug, Serialize)]
pub struct EventPage {
    /// Number of the first event returned (`since`, or the oldest kept if later).
    pub first: u64,
    /// Number to ask for next (`since` of the next page).
    pub next: u64,
    /// Events asked for that are no longer kept.
    pub dropped: u64,
    /// The events, in order.
    pub events: Vec<Event>,
}

impl EventLog {
    /// Adds `e`, dropping the oldest beyond [`EVENT_HISTORY`].
    pub fn push(&mut self, e: Event) {
        if matches!(e.kind, EventKind::Stuck { .. }) {
            self.stuck += 1;
        }
        if self.events.len() == EVENT_HISTORY {
            self.events.pop_front();
            self.first += 1;
        }
        self.events.push_back(e);
    }

    /// Events in all so far.
    pub fn total(&self) -> u64 {
        self.first + self.events.len() as u64
    }

    /// Stuck events in all so far.
    pub fn stuck(&self) -> u64 {
        self.stuck
    }

    /// Up to `limit` (at most [`EVENT_PAGE_MAX`]) events from number `since` on.
    pub fn page(&self, since: u64, limit: usize) -> EventPage {
        let from = since.max(self.first);
        let skip = (from - self.first) as usize;
        let events: Vec<Event> = self
            .events
            .iter()
            .skip(skip)
            .take(limit.min(EVENT_PAGE_MAX))
            .cloned()
            .collect();
        EventPage {
            first: from.min(self.total()),
            next: from.min(self.total()) + events.len() as u64,
            dropped: self.first.saturating_sub(since),
            events,
        }
    }
}

/// The newest [`COMMAND_HISTORY`] commands applied, with their steps, and how many came
/// before them.
#[derive(Debug, Default)]
pub struct CommandHistory {
    kept: VecDeque<(u64, Command)>,
    dropped: u64,
}

impl CommandHistory {
    /// Adds `command`, applied at `step`, dropping the oldest beyond [`COMMAND_HISTORY`].
    pub fn push(&mut self, step: u64, command: Command) {
        if self.kept.len() == COMMAND_HISTORY {
            self.kept.pop_front();
            self.dropped += 1;
        }
        self.kept.push_back((step, command));
    }

    /// The commands kept, oldest first.
    pub fn kept(&self) -> impl ExactSizeIterator<Item = &(u64, Command)> + Clone {
        self.kept.iter()
    }

    /// Commands applied before the oldest kept one (no longer kept).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Commands applied in all.
    pub fn total(&self) -> u64 {
        self.dropped + self.kept.len() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(step: u64) -> Event {
        Event {
            step,
            time: step as f64,
            kind: EventKind::CoverageCompleted {
                index: 0,
                cover_time: 1.0,
            },
        }
    }

    #[test]
    fn pages_follow_on_and_name_what_was_dropped() {
        let mut log = EventLog::default();
        for i in 0..(EVENT_HISTORY as u64 + 5) {
            log.push(event(i));
        }
        assert_eq!(log.total(), EVENT_HISTORY as u64 + 5);
        let p = log.page(0, 3);
        assert_eq!((p.first, p.next, p.dropped), (5, 8, 5));
        assert_eq!(p.events[0].step, 5);
        let q = log.page(p.next, usize::MAX);
        assert_eq!(q.events.len(), EVENT_PAGE_MAX);
        assert_eq!(q.first, 8);
        let end = log.page(log.total() + 10, 5);
        assert!(end.events.is_empty());
        assert_eq!(end.next, log.total());
    }

    #[test]
    fn the_command_history_keeps_the_newest_and_counts_the_rest() {
        let mut h = CommandHistory::default();
        let n = COMMAND_HISTORY as u64 + 7;
        for i in 0..n {
            h.push(i, Command::SetSpeedFactor { factor: 1.0 });
        }
        assert_eq!(
            (h.total(), h.dropped(), h.kept().len()),
            (n, 7, COMMAND_HISTORY)
        );
        assert_eq!(h.kept().next().map(|c| c.0), Some(7));
        assert_eq!(h.kept().last().map(|c| c.0), Some(n - 1));
    }
}
