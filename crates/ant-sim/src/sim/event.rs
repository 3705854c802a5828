//! What a run reports while it goes: [`Event`]s, each with its step and simulated time and
//! the data of what happened; prose is rendered from that data only when printed
//! ([`std::fmt::Display`]).

use serde::{Deserialize, Serialize};

use super::RobotId;
use crate::command::Command;
use crate::fault::{FaultEffect, SkipReason};
use crate::schema::{FaultSpec, fault_name};

/// Something that happened in a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Physics steps taken when it happened (a command applied between steps `s` and
    /// `s + 1` has step `s`).
    pub step: u64,
    /// Simulated time then, seconds.
    pub time: f64,
    /// What happened.
    #[serde(flatten)]
    pub kind: EventKind,
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// Coverage `index` (1-based) completed.
    CoverageCompleted {
        /// Which coverage, 1-based.
        index: usize,
        /// How long it took, seconds.
        cover_time: f64,
    },
    /// A command was applied (what follows from it has events of its own).
    Command {
        /// The command.
        command: Command,
    },
    /// A fault was applied.
    Fault {
        /// The fault as scheduled or injected.
        fault: FaultSpec,
        /// What it did.
        effect: FaultEffect,
    },
    /// A fault could not be applied.
    FaultSkipped {
        /// The fault.
        fault: FaultSpec,
        /// Why.
        reason: SkipReason,
    },
    /// Every patch under the rectangles of an erase fault has been swept again.
    ErasedRecovered {
        /// When the patches were erased, seconds.
        erased_at: f64,
    },
    /// A robot's net displacement over the stuck window fell below the stuck distance.
    Stuck {
        /// Which robot.
        robot: RobotId,
        /// Where it was, metres.
        at: [f64; 2],
    },
    /// A stuck robot moved far enough again.
    Unstuck {
        /// Which robot.
        robot: RobotId,
    },
    /// A robot joined the run.
    RobotAdded {
        /// Its id.
        robot: RobotId,
        /// Where, heading in degrees: the units of [`Command::AddRobot`]'s `at` and of
        /// the world file's starts.
        ///
        /// [`Command::AddRobot`]: crate::command::Command::AddRobot
        at: crate::world::schema::RobotStart,
    },
    /// A robot left the run.
    RobotRemoved {
        /// Its id.
        robot: RobotId,
    },
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.2} s: {}", self.time, self.kind)
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::CoverageCompleted { index, cover_time } => {
                write!(f, "coverage {index} completed in {cover_time:.1} s")
            }
            Self::Command { command } => write!(f, "command: {command}"),
            Self::Fault { effect, .. } => write!(f, "fault: {effect}"),
            Self::FaultSkipped { fault, reason } => {
                write!(f, "fault {} skipped: {reason}", fault_name(fault))
            }
            Self::ErasedRecovered { erased_at } => {
                write!(f, "patches erased at {erased_at:.1} s swept again")
            }
            Self::Stuck { robot, at } => {
                write!(f, "robot {} stuck at ({:.2}, {:.2})", robot.0, at[0], at[1])
            }
            Self::Unstuck { robot } => write!(f, "robot {} moving again", robot.0),
            Self::RobotAdded { robot, at } => write!(
                f,
                "robot {} added at ({:.2}, {:.2}), heading {:.0}°",
                robot.0, at.x, at.y, at.heading
            ),
            Self::RobotRemoved { robot } => write!(f, "robot {} removed", robot.0),
        }
    }
}

/// The events of a run, kept in order, with an optional cap so that a long run with a
/// live consumer keeps flat memory: past the cap the oldest are dropped (and counted).
#[derive(Debug, Clone, Default)]
pub(crate) struct EventLog {
    kept: Vec<Event>,
    /// Events dropped from the front (by the cap or by draining).
    dropped: u64,
    cap: Option<usize>,
}

impl EventLog {
    pub(crate) fn push(&mut self, e: Event) {
        self.kept.push(e);
        if let Some(cap) = self.cap
            && self.kept.len() >= 2 * cap.max(1)
        {
            // Drop in halves, so the cost per event stays constant.
            let n = self.kept.len() - cap;
            self.kept.drain(..n);
            self.dropped += n as u64;
        }
    }

    /// Puts `e` at index `i` of the kept events (at the end if past it).
    pub(crate) fn insert(&mut self, i: usize, e: Event) {
        let i = i.min(self.kept.len());
        self.kept.insert(i, e);
    }

    pub(crate) fn kept(&self) -> &[Event] {
        &self.kept
    }

    pub(crate) fn get(&self, i: usize) -> Option<&Event> {
        self.kept.get(i)
    }

    pub(crate) fn len(&self) -> usize {
        self.kept.len()
    }

    pub(crate) fn dropped(&self) -> u64 {
        self.dropped
    }

    pub(crate) fn set_cap(&mut self, cap: Option<usize>) {
        self.cap = cap;
        if let Some(cap) = cap
            && self.kept.len() > cap
        {
            let n = self.kept.len() - cap;
            self.kept.drain(..n);
            self.dropped += n as u64;
        }
    }

    pub(crate) fn drain(&mut self) -> Vec<Event> {
        self.dropped += self.kept.len() as u64;
        std::mem::take(&mut self.kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(step: u64) -> Event {
        Event {
            step,
            time: step as f64,
            kind: EventKind::Unstuck { robot: RobotId(0) },
        }
    }

    #[test]
    fn a_capped_log_keeps_the_newest_and_counts_the_rest() {
        let mut log = EventLog::default();
        log.set_cap(Some(3));
        for s in 0..100 {
            log.push(e(s));
            assert!(log.len() < 6);
        }
        assert_eq!(log.dropped() + log.len() as u64, 100);
        assert_eq!(log.kept().last().map(|e| e.step), Some(99));
        let drained = log.drain();
        assert_eq!(log.len(), 0);
        assert_eq!(log.dropped(), 100);
        assert_eq!(drained.last().map(|e| e.step), Some(99));
    }

    #[test]
    fn events_serialise_flat_with_their_kind_and_read_back() {
        let ev = Event {
            step: 30,
            time: 1.0,
            kind: EventKind::CoverageCompleted {
                index: 1,
                cover_time: 1.0,
            },
        };
        let j = serde_json::to_string(&ev).unwrap();
        assert_eq!(
            j,
            r#"{"step":30,"time":1.0,"kind":"coverage_completed","index":1,"cover_time":1.0}"#
        );
        assert_eq!(serde_json::from_str::<Event>(&j).unwrap(), ev);
        assert_eq!(ev.to_string(), "1.00 s: coverage 1 completed in 1.0 s");
    }
}
