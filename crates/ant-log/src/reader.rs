//! What a log holds, read back with the `mcap` crate: the scenario and options it embeds,
//! how it ended, its events and its messages per topic. Reading goes record by record, so
//! a log whose writer was killed (no footer) still gives every message before the cut.
//!
//! No file can make the reader crash, hang or blow up: only regular files are read, of
//! at most [`MAX_LOG_FILE`] bytes; every record and chunk (compressed and decompressed)
//! is at most [`MAX_RECORD`] bytes, and no more is read than the file holds; every chunk's CRC is
//! checked before its records are used. What stops the reading is kept as a [`Damage`]
//! with the byte offset it was found at: a [`Damage::Cut`] (the bytes end before the
//! footer, as a killed writer leaves them) leaves a readable prefix, anything else
//! ([`Damage::Corrupt`]: a bad CRC, a malformed record, an unknown compression, bytes
//! after the end) means the log cannot be trusted from there on.

use std::collections::BTreeMap;

use ant_sim::command::Command;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Event, recorded_commands};
use mcap::McapError;
use mcap::records::{Record, op};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::topics::{EVENTS, LogOptions};
use super::writer::Start;
use super::{META_END, META_RUN};
use crate::error::{LogError, Result};

/// Largest record read, bytes, a chunk compressed or decompressed included: antcov's
/// chunks are about a megabyte, so this is far above any it writes and small enough that
/// a record's stated length cannot make the reader allocate without bound.
pub const MAX_RECORD: usize = 256 << 20;

/// Largest log file read, bytes.
pub const MAX_LOG_FILE: u64 = 8 << 30;

/// What stopped the reading of a log before its end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Damage {
    /// The bytes end before the footer: what came before is intact.
    Cut {
        /// The file's length, where it ends.
        at: u64,
        /// The reader's message.
        what: String,
    },
    /// The file is damaged from about here on.
    Corrupt {
        /// The byte offset (the end of the bytes read when it was found).
        at: u64,
        /// What is wrong.
        what: String,
    },
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Cut { at, what } => write!(f, "cut short at byte {at} ({what})"),
            Self::Corrupt { at, what } => write!(f, "damaged at byte {at}: {what}"),
        }
    }
}

impl Damage {
    /// Whether the log is cut short, not corrupt.
    pub fn is_cut(&self) -> bool {
        matches!(self, Self::Cut { .. })
    }
}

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
    /// What stopped the reading, if anything did.
    pub damage: Option<Damage>,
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
    /// What stopped the reading before the footer and end magic, if anything did.
    pub damage: Option<Damage>,
}

/// Feeds `bytes` to mcap's reader with the bounds in the module docs, calling `each` on
/// every record (those inside chunks included, after their chunk's CRC is checked).
/// Returns what stopped it before the end, if anything did.
fn each_record(bytes: &[u8], mut each: impl FnMut(Record<'_>)) -> Option<Damage> {
    // Not the file's length: a chunk decompresses to more than its file holds. A record
    // that says it is longer than the bytes left ends at the end of the file, as no more
    // is fed than there is.
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_check_finishes_after_end_magic(true),
    );
    let mut fed = 0usize;
    let corrupt = |at: usize, what: String| Damage::Corrupt {
        at: at as u64,
        what,
    };
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let len = need.min(bytes.len() - fed);
                reader.insert(len).copy_from_slice(&bytes[fed..fed + len]);
                reader.notify_read(len);
                fed += len;
            }
            // Only the records antcov reads are parsed, and only once every length in
            // them fits the record: mcap's parser allocates what a length says first.
            Ok(LinearReadEvent::Record { data, opcode }) if READ.contains(&opcode) => {
                let parsed = lengths_fit(opcode, data).and_then(|()| {
                    mcap::read::parse_record(opcode, data).map_err(|e| e.to_string())
                });
                match parsed {
                    Ok(r) => each(r),
                    Err(e) => return Some(corrupt(fed, format!("a malformed record: {e}"))),
                }
            }
            Ok(LinearReadEvent::Record { .. }) => {}
            // Every byte read and a record or chunk still open: the file ends early.
            Err(e @ (McapError::UnexpectedEof | McapError::UnexpectedEoc))
                if fed == bytes.len() =>
            {
                return Some(Damage::Cut {
                    at: fed as u64,
                    what: e.to_string(),
                });
            }
            Err(e) => {
                return Some(match placeholder_chunk(bytes, fed) {
                    Some(at) => Damage::Cut {
                        at: at as u64,
                        what: "a chunk still being written".into(),
                    },
                    None => corrupt(fed, e.to_string()),
                });
            }
        }
    }
    None
}

/// Where a chunk header that its writer has not filled in yet starts, if one ends just
/// before `fed`: mcap writes a chunk's header with every size and its CRC all ones and
/// fills them in when the chunk is done, so a writer killed meanwhile leaves one as its
/// last record. (A damaged length alone does not look like it: the sizes and CRC are
/// apart.)
fn placeholder_chunk(bytes: &[u8], fed: usize) -> Option<usize> {
    let from = fed.saturating_sub(256);
    (from..fed).rev().find(|&at| {
        bytes.get(at) == Some(&op::CHUNK)
            && bytes
                .get(at + 1..at + 9)
                .is_some_and(|b| b.iter().all(|&x| x == 0xff))
            && bytes
                .get(at + 25..at + 37)
                .is_some_and(|b| b.iter().all(|&x| x == 0xff))
    })
}

/// The records [`Records::read`] uses.
const READ: [u8; 3] = [op::CHANNEL, op::MESSAGE, op::METADATA];

/// Checks that every length-prefixed field of a channel or metadata record lies inside
/// `body` (a message record has none: its data is the rest of it).
fn lengths_fit(opcode: u8, body: &[u8]) -> std::result::Result<(), String> {
    /// Skips `n` bytes of `rest`, or fails naming `what`.
    fn skip<'a>(rest: &'a [u8], n: usize, what: &str) -> std::result::Result<&'a [u8], String> {
        rest.get(n..)
            .ok_or_else(|| format!("its {what} runs past the record's end"))
    }
    /// Skips a `u32` length and that many bytes.
    fn prefixed<'a>(rest: &'a [u8], what: &str) -> std::result::Result<&'a [u8], String> {
        let len = rest
            .get(..4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
            .ok_or_else(|| format!("its {what} runs past the record's end"))?;
        skip(&rest[4..], len as usize, what)
    }
    /// Skips a map: its `u32` byte length, then string pairs that fill it exactly.
    fn map(rest: &[u8]) -> std::result::Result<&[u8], String> {
        let after = prefixed(rest, "metadata map")?;
        let mut inner = &rest[4..rest.len() - after.len()];
        while !inner.is_empty() {
            inner = prefixed(inner, "metadata key")?;
            inner = prefixed(inner, "metadata value")?;
        }
        Ok(after)
    }
    match opcode {
        op::CHANNEL => {
            let rest = skip(body, 4, "ids")?;
            let rest = prefixed(rest, "topic")?;
            let rest = prefixed(rest, "message encoding")?;
            map(rest).map(drop)
        }
        op::METADATA => map(prefixed(body, "name")?).map(drop),
        _ => Ok(()),
    }
}

impl Records {
    /// Reads `bytes`.
    pub fn read(bytes: &[u8]) -> Result<Self> {
        let mut topics: BTreeMap<u16, String> = BTreeMap::new();
        let mut out = Records::default();
        let damage = each_record(bytes, |record| match record {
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
        });
        out.truncated = damage.as_ref().map(ToString::to_string);
        out.damage = damage;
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
            damage,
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
            damage,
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

/// The bytes of the log file `path`: a regular file (a FIFO would block, a device could
/// be endless) of at most [`MAX_LOG_FILE`] bytes.
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>> {
    use std::io::Read as _;
    let failed = |e| LogError::file(path, "cannot read", e);
    let regular = |m: &std::fs::Metadata| {
        if m.is_file() {
            Ok(())
        } else {
            Err(failed(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a regular file (a directory, FIFO, socket or device)",
            )))
        }
    };
    // Checked before it is opened (opening a FIFO waits for a writer) and on the file
    // opened.
    regular(&std::fs::metadata(path).map_err(failed)?)?;
    let file = std::fs::File::open(path).map_err(failed)?;
    let meta = file.metadata().map_err(failed)?;
    regular(&meta)?;
    if meta.len() > MAX_LOG_FILE {
        return Err(failed(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} bytes, more than the {MAX_LOG_FILE} a log may have",
                meta.len()
            ),
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_LOG_FILE + 1)
        .read_to_end(&mut bytes)
        .map_err(failed)?;
    Ok(bytes)
}
