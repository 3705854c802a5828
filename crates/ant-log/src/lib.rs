//! MCAP logs of antcov runs that open in Foxglove, read back, summarised and replayed.
//!
//! This is the library that the `antcov` binary, its server and the Python wheel share, so a
//! run logged from any of them reads and replays the same way. It depends on `ant-sim` for
//! the runs and keeps MCAP and Foxglove out of it.
//!
//! [`McapLog`] is a [`Recorder`](ant_sim::sim::Recorder): it logs a run through a Foxglove
//! SDK `Context` (so a live WebSocket server can be a second sink of the same topics) into
//! an MCAP file, in simulated time. The file embeds what replays the run: the antcov
//! version and the [`Scenario`](ant_sim::scenario::Scenario) as metadata, every event as
//! JSON on [`topics::EVENTS`] (the commands among them, with their steps), and at the end
//! the step the run stopped at. Log times are simulated nanoseconds and the writer
//! compresses on its own thread, so the same run gives the same bytes.
//!
//! - [`topics`]: the topics, their rates and the messages on them.
//! - [`publisher`]: the topics published on a context at their rates, to any sink.
//! - [`writer`]: the recorder and its file (written under a temporary name, renamed when
//!   finished).
//! - [`reader`]: what a log holds, read back with the `mcap` crate.
//! - [`grid`]: logs of grid runs, their topics and reading them back.
//! - [`replay`]: a log's run rebuilt from what it embeds, and compared with the log.
//! - [`info`]: the summary of a log that `antcov info` prints.
//! - [`error`]: [`LogError`], this crate's error.

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod error;
pub mod grid;
pub mod info;
pub mod publisher;
pub mod reader;
pub mod replay;
pub mod topics;
pub mod writer;

pub use error::{LogError, Result};
pub use topics::LogOptions;
pub use writer::McapLog;

/// Metadata record holding the version and the scenario.
pub const META_RUN: &str = "antcov.run";

/// Metadata record written when the run ends: its last step and why it stopped.
pub const META_END: &str = "antcov.end";

#[cfg(test)]
mod tests {
    use std::io::Cursor;

    use ant_sim::command::Command;
    use ant_sim::scenario::Scenario;
    use ant_sim::sim::{Simulation, Until};
    use ant_sim::world::World;
    use ant_sim::world::schema::{EraseOver, FaultSpec, TriggerSpec};

    use super::reader::LogContents;
    use super::topics::{EVENTS, TickMsg, Topic};
    use super::*;

    /// Every topic's log times never go back, and every channel carries its schema
    /// (mcap's own reader sees it).
    pub(crate) fn assert_ordered_with_schemas(messages: &[reader::Stored], bytes: &[u8]) {
        let mut last = std::collections::BTreeMap::new();
        for m in messages {
            let t = last.entry(m.topic.clone()).or_insert(0);
            assert!(m.log_time >= *t, "{} goes back in time", m.topic);
            *t = m.log_time;
        }
        let summary = mcap::Summary::read(bytes).unwrap().unwrap();
        for c in summary.channels.values() {
            assert!(c.schema.is_some(), "{}", c.topic);
        }
    }

    /// The control ticks of `/robots/readings`.
    fn ticks(log: &LogContents) -> Vec<TickMsg> {
        log.messages
            .iter()
            .filter(|m| m.topic == "/robots/readings")
            .map(|m| serde_json::from_slice(&m.data).unwrap())
            .collect()
    }

    fn scenario() -> Scenario {
        let w = World::bundled("arena-3x4.5")
            .unwrap()
            .with_robot_count(2)
            .unwrap();
        let mut spec = w.spec().clone();
        spec.run.dt = 0.1;
        Scenario::new(World::from_spec(spec, "test").unwrap(), 4, 1)
    }

    /// A run with commands between its steps, logged into memory.
    fn logged(scenario: &Scenario, options: &LogOptions) -> Vec<u8> {
        let mut sim = Simulation::new(scenario).unwrap();
        let mut log = McapLog::create(Cursor::new(Vec::new()), scenario, options).unwrap();
        use ant_sim::sim::Recorder as _;
        log.on_begin(&sim);
        sim.run(&Until::time(20.0), &mut log);
        let commands = [
            Command::AddRobot { at: None },
            Command::InjectFault {
                fault: FaultSpec::Kidnap {
                    at: TriggerSpec::default(),
                    robot: 0,
                    distance: 1.0,
                    direction: None,
                },
            },
            Command::SetSpeedFactor { factor: 0.5 },
        ];
        for c in commands {
            sim.apply(c).unwrap();
        }
        sim.run(&Until::time(40.0), &mut log);
        sim.apply(Command::RemoveRobot { robot: 1 }).unwrap();
        sim.apply(Command::InjectFault {
            fault: FaultSpec::Erase {
                at: TriggerSpec::default(),
                count: 2,
                width: 0.3,
                height: 0.3,
                over: EraseOver::Anywhere,
            },
        })
        .unwrap();
        sim.run(&Until::time(60.0), &mut log);
        log.finish(&sim, "time_cap").unwrap().into_inner()
    }

    fn rebuilt(log: &LogContents) -> Vec<u8> {
        let mut rec =
            McapLog::create(Cursor::new(Vec::new()), &log.scenario, &log.options).unwrap();
        let sim =
            Simulation::replay(&log.scenario, &log.commands(), log.last_step(), &mut rec).unwrap();
        rec.finish(&sim, "time_cap").unwrap().into_inner()
    }

    #[test]
    fn a_log_reads_back_with_its_scenario_topics_and_monotonic_times() {
        let s = scenario();
        let bytes = logged(&s, &LogOptions::default());
        let log = LogContents::read(&bytes).unwrap();
        assert_eq!(log.scenario.world().spec(), s.world().spec());
        assert_eq!((log.scenario.seed(), log.scenario.trial()), (4, 1));
        assert_eq!(log.end.as_ref().map(|e| e.steps), Some(600));
        assert!(log.truncated.is_none());
        let counts = log.counts();
        for t in Topic::ALL {
            assert!(counts.get(t.name()).copied().unwrap_or(0) > 0, "{t:?}");
        }
        // 2 Hz poses over 60 s, from time 0.
        assert_eq!(counts["/tf"], 121);
        assert_eq!(log.commands().len(), 5);
        assert_ordered_with_schemas(&log.messages, &bytes);
        let ticks = ticks(&log);
        // Every control tick (5 Hz over 60 s), each with every robot there was then: two,
        // three after the robot added at 20 s, two after one is removed at 40 s.
        assert_eq!(ticks.len(), 300);
        for t in &ticks {
            let ids: Vec<u32> = t.robots.iter().map(|r| r.robot).collect();
            let expected: &[u32] = if t.time <= 20.0 {
                &[0, 1]
            } else if t.time <= 40.0 {
                &[0, 1, 2]
            } else {
                &[0, 2]
            };
            assert_eq!(ids, expected, "at {} s", t.time);
        }
        assert!(log.messages.iter().any(|m| m.topic == EVENTS));
    }

    #[test]
    fn the_same_run_gives_the_same_bytes_and_replays_identically() {
        let s = scenario();
        let options = LogOptions::default();
        let a = logged(&s, &options);
        assert_eq!(a, logged(&s, &options));
        let log = LogContents::read(&a).unwrap();
        assert_eq!(rebuilt(&log), a);
        // An edited scenario replays differently.
        let mut spec = s.world().spec().clone();
        spec.robot.track_slip = 0.2;
        let edited = Scenario::new(World::from_spec(spec, "test").unwrap(), 4, 1);
        let mut log = log;
        log.scenario = edited;
        assert_ne!(rebuilt(&log), a);
    }

    #[test]
    fn a_log_cut_short_still_reads_up_to_the_cut() {
        let s = scenario();
        let bytes = logged(&s, &LogOptions::default());
        let cut = &bytes[..bytes.len() / 2];
        let log = LogContents::read(cut).unwrap();
        assert!(log.end.is_none());
        // Read as far as the last whole chunk: a chunk cut short is not used, as its CRC
        // cannot be checked.
        assert!(
            log.damage.as_ref().is_some_and(|d| d.is_cut()),
            "{:?}",
            log.damage
        );
        assert!(log.messages.len() < LogContents::read(&bytes).unwrap().messages.len());
    }

    #[test]
    fn the_drop_models_readings_carry_the_sensor_fields_markings() {
        let s = scenario();
        let mut spec = s.world().spec().clone();
        spec.trail.switch_to(ant_sim::trail::TrailModel::drops());
        let drops = Scenario::new(World::from_spec(spec, "test").unwrap(), 4, 1);
        let log = LogContents::read(&logged(&drops, &LogOptions::default())).unwrap();
        let ticks = ticks(&log);
        let fields: Vec<[f64; 4]> = ticks
            .iter()
            .flat_map(|t| t.robots.iter().map(|r| r.field.expect("a field reading")))
            .collect();
        assert!(fields.iter().flatten().all(|&m| m >= 0.0));
        // The robots lay drops and then sense them.
        assert!(fields.iter().flatten().any(|&m| m > 0.0));
        // The pen's readings have none.
        let pen = LogContents::read(&logged(&s, &LogOptions::default())).unwrap();
        let first = pen
            .messages
            .iter()
            .find(|m| m.topic == "/robots/readings")
            .unwrap();
        assert!(!String::from_utf8_lossy(&first.data).contains("field"));
    }

    #[test]
    fn topics_can_be_left_out() {
        let s = scenario();
        let options = LogOptions {
            topics: vec![Topic::Tf],
            ..LogOptions::default()
        };
        let log = LogContents::read(&logged(&s, &options)).unwrap();
        let topics: Vec<&str> = log.counts().keys().copied().collect();
        assert_eq!(topics, vec![EVENTS, "/tf"]);
    }
}
