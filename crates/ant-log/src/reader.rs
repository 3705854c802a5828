//! What a log holds, read back with the `mcap` crate: the scenario and options it embeds,
//! how it ended, its events and its messages per topic. Reading goes record by record, so
//! a log whose writer was killed (no footer) still gives every message before the cut.

use std::collections::BTreeMap;

use ant_sim::command::Command;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Event, recorded_commands};
use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;

use super::topics::{EVENTS, LogOptions};
use super::writer::Start;
use super::{META_END, META_RUN};
use crate::error::{LogError, Result};

/// How a logged run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct End {
    /// Physics steps taken.
    pub steps: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Why it stopped.
    pub reason: String,
}

/// One message as stored: its topic, log time and bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stored {
    /// Topic.
    pub topic: String,
    /// Log time, simulated nanoseconds.
    pub log_time: u64,
    /// The encoded message.
    pub data: Vec<u8>,
}

/// Everything a log holds.
#[derive(Debug)]
pub struct LogContents {
    /// The antcov version that wrote it.
    pub version: String,
    /// The run's scenario.
    pub scenario: Scenario,
    /// What was logged and how often.
    pub options: LogOptions,
    /// Where the log starts in its run, if not at the run's start.
    pub start: Option<Start>,
    /// How the run ended; `None` if the writer was stopped before it could say.
    pub end: Option<End>,
    /// The run's events, in order.
    pub events: Vec<Event>,
    /// Every message, in file order.
    pub messages: Vec<Stored>,
    /// Why reading stopped before the end of the file, if it did (a truncated log).
    pub truncated: Option<String>,
}

/// The records of a log file that antcov reads: metadata by name and every message, read
/// record by record so that a file cut short gives everything before the cut.
#[derive(Debug, Default)]
pub struct Records {
    /// Metadata records by name (the last of a name wins).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Every message, in file order.
    pub messages: Vec<Stored>,
    /// Why reading stopped before the end of the file, if it did.
    pub truncated: Option<String>,
}

impl Records {
    /// Reads `bytes`.
    pub fn read(bytes: &[u8]) -> Result<Self> {
        let mut topics: BTreeMap<u16, String> = BTreeMap::new();
        let mut out = Records::default();
        let records = ChunkFlattener::new_with_options(bytes, Options::IgnoreEndMagic.into())?;
        for record in records {
            let record = match record {
                Ok(r) => r,
                Err(e) => {
                    out.truncated = Some(e.to_string());
                    break;
                }
            };
            match record {
                Record::Channel(c) => {
                    topics.insert(c.id, c.topic);
                }
                Record::Message { header, data } => out.messages.push(Stored {
                    topic: topics
                        .get(&header.channel_id)
                        .cloned()
                        .unwrap_or_else(|| format!("<channel {}>", header.channel_id)),
                    log_time: header.log_time,
                    data: data.into_owned(),
                }),
                Record::Metadata(m) => {
                    out.metadata.insert(m.name, m.metadata);
                }
                _ => {}
            }
        }
        Ok(out)
    }
}

impl LogContents {
    /// Reads a whole log.
    pub fn read(bytes: &[u8]) -> Result<Self> {
        Self::from_records(Records::read(bytes)?)
    }

    /// The physics log in `records`.
    pub fn from_records(records: Records) -> Result<Self> {
        let Records {
            mut metadata,
            messages,
            truncated,
        } = records;
        let run = metadata.remove(META_RUN);
        let end = metadata.get(META_END).map(parse_end).transpose()?;
        let run = run.ok_or_else(|| {
            LogError::Format(format!(
                "not an antcov log: no `{META_RUN}` metadata record"
            ))
        })?;
        let field = |k: &str| {
            run.get(k)
                .ok_or_else(|| LogError::Format(format!("the `{META_RUN}` record has no `{k}`")))
        };
        let scenario = Scenario::from_json(field("scenario")?)?;
        let options: LogOptions = serde_json::from_str(field("options")?)?;
        let start = run
            .get("start")
            .map(|s| serde_json::from_str::<Start>(s))
            .transpose()?;
        let mut events = Vec::new();
        for m in messages.iter().filter(|m| m.topic == EVENTS) {
            events.push(serde_json::from_slice::<Event>(&m.data)?);
        }
        Ok(Self {
            version: field("antcov")?.clone(),
            scenario,
            options,
            start,
            end,
            events,
            messages,
            truncated,
        })
    }

    /// The commands the run took while the log was written, with their steps (those
    /// before a log's [`Start`] are in it).
    pub fn commands(&self) -> Vec<(u64, Command)> {
        recorded_commands(&self.events)
    }

    /// The last step the log covers: the end record's, or (for a log cut short) that of
    /// its last message.
    pub fn last_step(&self) -> u64 {
        match &self.end {
            Some(e) => e.steps,
            None => {
                let dt = self.scenario.world().spec().run.dt;
                let last = self.messages.iter().map(|m| m.log_time).max().unwrap_or(0);
                (last as f64 / 1e9 / dt).round() as u64
            }
        }
    }

    /// Messages per topic.
    pub fn counts(&self) -> BTreeMap<&str, u64> {
        counts(&self.messages)
    }
}

fn parse_end(m: &BTreeMap<String, String>) -> Result<End> {
    let get = |k: &str| {
        m.get(k)
            .ok_or_else(|| LogError::Format(format!("the `{META_END}` record has no `{k}`")))
    };
    Ok(End {
        steps: get("steps")?
            .parse()
            .map_err(|e| LogError::Format(format!("the `{META_END}` record's steps: {e}")))?,
        time: get("time")?
            .parse()
            .map_err(|e| LogError::Format(format!("the `{META_END}` record's time: {e}")))?,
        reason: get("reason")?.clone(),
    })
}

/// Messages per topic.
pub fn counts(messages: &[Stored]) -> BTreeMap<&str, u64> {
    let mut c = BTreeMap::new();
    for m in messages {
        *c.entry(m.topic.as_str()).or_insert(0) += 1;
    }
    c
}

/// The bytes of the log file `path`.
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| LogError::file(path, "cannot read", e))
}
