//! A logged run rebuilt from what its log embeds (the scenario and the recorded commands,
//! or for a grid log its run), and compared with the log message by message.
//!
//! A replay is bounded by what the log can hold: a damaged log (a bad CRC, a malformed
//! record, an unknown compression, bytes after its end) is refused with where it is
//! damaged; the steps (or rounds) it asks for are at most [`MAX_REPLAY_STEPS`] and agree
//! with its end record, its start, commands and message times lie within them; the log
//! rebuilt in memory may grow to at most [`max_rebuilt`] of the original's size. A log
//! that is cut short (a killed writer's) is checked as a prefix and said to be one.

use std::io::Cursor;

use ant_sim::sim::{Recorder as _, Simulation};

use crate::McapLog;
use crate::error::{LogError, Result};
use crate::grid::{self, GridLogContents};
use crate::reader::{Damage, LogContents, Records, Stored};

/// Most physics steps (or grid rounds) a replay runs: about a year of simulated time at
/// the default 30 steps a second, far past any run's, so that an end record saying 10^18
/// is refused instead of replayed for good.
pub const MAX_REPLAY_STEPS: u64 = 1_000_000_000;

/// Most bytes the rebuilt log may reach for an original of `original` bytes: a faithful
/// replay writes the same bytes, a cut log's replay a little more (its footer and index).
pub fn max_rebuilt(original: usize) -> usize {
    original.saturating_mul(2).saturating_add(1 << 20)
}

/// A writer into memory that refuses to grow past its limit, so that a small log asking
/// for many messages cannot fill the memory while it is rebuilt.
struct Bounded {
    inner: Cursor<Vec<u8>>,
    limit: usize,
}

impl std::io::Write for Bounded {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.get_ref().len() + buf.len() > self.limit {
            return Err(std::io::Error::other(format!(
                "the replay's log grows past {} bytes, twice the original's and more: \
                 not the run the log holds",
                self.limit
            )));
        }
        self.inner.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Bounded {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// Refuses a corrupt log, naming where it is damaged.
fn intact(damage: Option<&Damage>) -> Result<()> {
    match damage {
        Some(d @ Damage::Corrupt { .. }) => Err(LogError::Format(format!(
            "the log is {d}: it cannot be replayed or verified"
        ))),
        _ => Ok(()),
    }
}

/// Refuses `steps` (of `unit`, from `from`) beyond [`MAX_REPLAY_STEPS`].
fn within(steps: u64, unit: &str, from: &str) -> Result<()> {
    if steps > MAX_REPLAY_STEPS {
        return Err(LogError::Format(format!(
            "{from} says {steps} {unit}: more than the {MAX_REPLAY_STEPS} a replay runs"
        )));
    }
    Ok(())
}

/// Checks that what `log` asks a replay to run lies within what it holds (see the
/// module docs).
fn bounded_physics(log: &LogContents) -> Result<()> {
    let dt = log.scenario.world().spec().run.dt;
    let last_ns = log.messages.iter().map(|m| m.log_time).max().unwrap_or(0);
    if let Some(e) = &log.end {
        within(e.steps, "steps", "its end record")?;
        if !(e.time.is_finite() && (e.steps as f64 * dt - e.time).abs() <= dt) {
            return Err(LogError::Format(format!(
                "its end record says {} steps at {} s, which do not agree at {dt} s a step",
                e.steps, e.time
            )));
        }
    }
    within(
        (last_ns as f64 / 1e9 / dt).round() as u64,
        "steps",
        "its last message's time",
    )?;
    let last = log.last_step();
    if let Some(e) = &log.end
        && (last_ns as f64 / 1e9) > (e.steps as f64 + 1.0) * dt
    {
        return Err(LogError::Format(format!(
            "a message at {:.3} s lies after its end record's {} s",
            last_ns as f64 / 1e9,
            e.time
        )));
    }
    if let Some(start) = &log.start
        && start.step > last
    {
        return Err(LogError::Format(format!(
            "it starts at step {} but ends at step {last}",
            start.step
        )));
    }
    let commands = log.commands();
    let earlier = log.start.as_ref().map_or(&[][..], |s| &s.commands[..]);
    if let Some((step, _)) = commands.iter().chain(earlier).find(|(s, _)| *s > last) {
        return Err(LogError::Format(format!(
            "a command at step {step} lies after its last step {last}"
        )));
    }
    Ok(())
}

/// What a replay rebuilt: the log's kind, how far it reaches, and the rebuilt file.
#[derive(Debug)]
pub struct Replayed {
    /// `"physics"` or `"grid"`.
    pub kind: &'static str,
    /// Messages in the original log.
    pub messages: usize,
    /// The last physics step (or, for a grid log, round) the log covers.
    pub steps: u64,
    /// The rebuilt log's bytes.
    pub rebuilt: Vec<u8>,
    /// Where the original is cut short, if it is (it was checked as a prefix).
    pub cut: Option<Damage>,
}

impl Replayed {
    /// What `antcov replay --verify` prints of a replay that agrees: identical for a
    /// whole log, a prefix for one cut short.
    pub fn summary(&self) -> String {
        let unit = if self.kind == "grid" {
            "rounds"
        } else {
            "steps"
        };
        match &self.cut {
            None => format!(
                "replay identical ({} messages, {} {unit})",
                self.messages, self.steps
            ),
            Some(d) => format!(
                "replay agrees with the log's {} messages up to {} {}, but the log is {d}, \
                 before its end record: only that prefix was checked",
                self.messages,
                unit.trim_end_matches('s'),
                self.steps
            ),
        }
    }
}

/// Rebuilds the run of the log in `bytes` and, if `verify`, checks that it gives the same
/// messages, end and file bytes, failing with [`LogError::Differs`] at the first difference.
pub fn replay(bytes: &[u8], verify: bool) -> Result<Replayed> {
    let records = Records::read(bytes)?;
    intact(records.damage.as_ref())?;
    // Cut short, or ended without its end record: either way not the whole run.
    let cut = |damage: Option<Damage>, ended: bool| match damage {
        Some(d) => Some(d),
        None if !ended => Some(Damage::Cut {
            at: bytes.len() as u64,
            what: "no end record".into(),
        }),
        None => None,
    };
    let limit = max_rebuilt(bytes.len());
    if GridLogContents::is_grid(&records) {
        let original = GridLogContents::from_records(records)?;
        within(original.last_round(), "rounds", "the log")?;
        if original.end.is_none() {
            within(original.run.max_steps, "rounds", "its run's step cap")?;
        }
        let rebuilt = rebuild_grid(&original, limit)?;
        if verify {
            verify_grid(&original, bytes, &rebuilt)?;
        }
        return Ok(Replayed {
            kind: "grid",
            messages: original.messages.len(),
            steps: original.last_round(),
            rebuilt,
            cut: cut(original.damage.clone(), original.end.is_some()),
        });
    }
    let original = LogContents::from_records(records)?;
    bounded_physics(&original)?;
    let rebuilt = rebuild(&original, limit)?;
    if verify {
        self::verify(&original, bytes, &rebuilt)?;
    }
    Ok(Replayed {
        kind: "physics",
        messages: original.messages.len(),
        steps: original.last_step(),
        rebuilt,
        cut: cut(original.damage.clone(), original.end.is_some()),
    })
}

/// The grid log rebuilt from `log`'s run, in memory, played to the round the log ends at.
fn rebuild_grid(log: &GridLogContents, limit: usize) -> Result<Vec<u8>> {
    let never = std::sync::atomic::AtomicBool::new(false);
    let until = match &log.end {
        Some(e) if e.reason == "interrupted" => e.rounds,
        Some(_) => u64::MAX,
        None => log.last_round(),
    };
    let (writer, _) = grid::log_run(
        &log.run,
        &log.options,
        Bounded {
            inner: Cursor::new(Vec::new()),
            limit,
        },
        &never,
        until,
    )?;
    Ok(writer.inner.into_inner())
}

/// As [`verify`], for grid logs (their times are rounds).
fn verify_grid(original: &GridLogContents, bytes: &[u8], rebuilt: &[u8]) -> Result<()> {
    let again = GridLogContents::from_records(Records::read(rebuilt)?)?;
    if let Some(d) = first_difference(&original.messages, &again.messages) {
        return Err(LogError::Differs(format!(
            "replay differs at round {}, message {}: {}",
            d.log_time / 1_000_000_000,
            d.index,
            d.what
        )));
    }
    same_ending(
        Ending {
            messages: original.messages.len(),
            cut_short: original.truncated.is_some(),
            end: original.end.as_ref(),
            version: &original.version,
            bytes,
        },
        again.messages.len(),
        again.end.as_ref(),
        rebuilt,
    )
}

/// Where two message lists first differ.
struct Difference {
    index: usize,
    log_time: u64,
    what: String,
}

fn first_difference(a: &[Stored], b: &[Stored]) -> Option<Difference> {
    let (i, (a, b)) = a.iter().zip(b).enumerate().find(|(_, (a, b))| a != b)?;
    let what = if a.topic != b.topic || a.log_time != b.log_time {
        format!(
            "the log has {} at {:.3} s, the replay {} at {:.3} s",
            a.topic,
            a.log_time as f64 / 1e9,
            b.topic,
            b.log_time as f64 / 1e9
        )
    } else {
        format!(
            "{} differs ({} bytes in the log, {} in the replay)",
            a.topic,
            a.data.len(),
            b.data.len()
        )
    };
    Some(Difference {
        index: i,
        log_time: a.log_time,
        what,
    })
}

/// The log of the run rebuilt from `log`'s scenario and commands, in memory. A log that
/// starts in the middle of its run is replayed unseen up to its first step.
fn rebuild(log: &LogContents, limit: usize) -> Result<Vec<u8>> {
    let mut rec = McapLog::create_at(
        Bounded {
            inner: Cursor::new(Vec::new()),
            limit,
        },
        &log.scenario,
        &log.options,
        log.start.as_ref(),
    )?;
    let sim = match &log.start {
        None => Simulation::replay(&log.scenario, &log.commands(), log.last_step(), &mut rec)?,
        Some(start) => {
            let mut sim = Simulation::replay(&log.scenario, &start.commands, start.step, &mut ())?;
            rec.on_begin(&sim);
            sim.replay_more(&log.commands(), log.last_step(), &mut rec)?;
            sim
        }
    };
    let reason = log
        .end
        .as_ref()
        .map_or("interrupted", |e| e.reason.as_str());
    Ok(rec.finish(&sim, reason)?.inner.into_inner())
}

/// Compares the original log with the rebuilt one message by message, naming the first
/// difference; a log cut short must be a prefix of the rebuilt one.
fn verify(original: &LogContents, bytes: &[u8], rebuilt: &[u8]) -> Result<()> {
    let again = LogContents::read(rebuilt)?;
    let dt = original.scenario.world().spec().run.dt;
    let step = |ns: u64| (ns as f64 / 1e9 / dt).round() as u64;
    if let Some(d) = first_difference(&original.messages, &again.messages) {
        return Err(LogError::Differs(format!(
            "replay differs at step {} ({:.3} s), message {}: {}",
            step(d.log_time),
            d.log_time as f64 / 1e9,
            d.index,
            d.what
        )));
    }
    same_ending(
        Ending {
            messages: original.messages.len(),
            cut_short: original.truncated.is_some(),
            end: original.end.as_ref(),
            version: &original.version,
            bytes,
        },
        again.messages.len(),
        again.end.as_ref(),
        rebuilt,
    )
}

/// What the checks after the messages need of the original log.
struct Ending<'a, E> {
    messages: usize,
    cut_short: bool,
    end: Option<&'a E>,
    version: &'a str,
    bytes: &'a [u8],
}

/// The checks once the messages agree: as many messages (a log cut short may have fewer),
/// the same end record and, for a finished log, the same bytes.
fn same_ending<E: PartialEq + std::fmt::Debug>(
    original: Ending<'_, E>,
    messages: usize,
    end: Option<&E>,
    rebuilt: &[u8],
) -> Result<()> {
    let (n, m) = (original.messages, messages);
    if n > m || (n < m && !original.cut_short && original.end.is_some()) {
        return Err(LogError::Differs(format!(
            "replay differs: the log has {n} messages, the replay {m}"
        )));
    }
    if original.end.is_some() && original.end != end {
        return Err(LogError::Differs(format!(
            "replay differs at its end: the log ended {:?}, the replay {:?}",
            original.end, end
        )));
    }
    // A log cut short cannot have the same bytes; its summary says it is cut.
    if original.end.is_some() && !original.cut_short && original.bytes != rebuilt {
        return Err(LogError::Differs(format!(
            "replay gives the same messages but other file bytes (written by antcov {}, this is {})",
            original.version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::grid::{GridLogOptions, GridRun};

    fn grid_log(seed: u64) -> Vec<u8> {
        let run = GridRun {
            rule: "modified-node-counting".into(),
            k: Some(170),
            map: "......\n......\n......\n".into(),
            connectivity: 4,
            robots: 1,
            shared: true,
            start: "corner".into(),
            seed: 1,
            trial_seed: seed,
            coverages: 2,
            max_steps: 100_000,
        };
        let never = AtomicBool::new(false);
        let (w, _) = grid::log_run(
            &run,
            &GridLogOptions::default(),
            Cursor::new(Vec::new()),
            &never,
            u64::MAX,
        )
        .unwrap();
        w.into_inner()
    }

    #[test]
    fn a_grid_replay_is_identical_and_names_the_round_where_another_run_differs() {
        let bytes = grid_log(5);
        let original = GridLogContents::from_records(Records::read(&bytes).unwrap()).unwrap();
        let rebuilt = rebuild_grid(&original, max_rebuilt(bytes.len())).unwrap();
        assert_eq!(rebuilt, bytes);
        verify_grid(&original, &bytes, &rebuilt).unwrap();
        // Another trial's seed: the robots part ways after a few rounds.
        let other = grid_log(6);
        let e = verify_grid(&original, &bytes, &other)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("replay differs at round "), "{e}");
    }
}
