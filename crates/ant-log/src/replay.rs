//! A logged run rebuilt from what its log embeds (the scenario and the recorded commands,
//! or for a grid log its run), and compared with the log message by message.

use std::io::Cursor;

use ant_sim::sim::{Recorder as _, Simulation};

use crate::McapLog;
use crate::error::{LogError, Result};
use crate::grid::{self, GridLogContents};
use crate::reader::{LogContents, Records, Stored};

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
}

impl Replayed {
    /// What `antcov replay --verify` prints of an identical replay.
    pub fn summary(&self) -> String {
        let unit = if self.kind == "grid" {
            "rounds"
        } else {
            "steps"
        };
        format!(
            "replay identical ({} messages, {} {unit})",
            self.messages, self.steps
        )
    }
}

/// Rebuilds the run of the log in `bytes` and, if `verify`, checks that it gives the same
/// messages, end and file bytes, failing with [`LogError::Differs`] at the first difference.
pub fn replay(bytes: &[u8], verify: bool) -> Result<Replayed> {
    let records = Records::read(bytes)?;
    if GridLogContents::is_grid(&records) {
        let original = GridLogContents::from_records(records)?;
        let rebuilt = rebuild_grid(&original)?;
        if verify {
            verify_grid(&original, bytes, &rebuilt)?;
        }
        return Ok(Replayed {
            kind: "grid",
            messages: original.messages.len(),
            steps: original.last_round(),
            rebuilt,
        });
    }
    let original = LogContents::from_records(records)?;
    let rebuilt = rebuild(&original)?;
    if verify {
        self::verify(&original, bytes, &rebuilt)?;
    }
    Ok(Replayed {
        kind: "physics",
        messages: original.messages.len(),
        steps: original.last_step(),
        rebuilt,
    })
}

/// The grid log rebuilt from `log`'s run, in memory, played to the round the log ends at.
fn rebuild_grid(log: &GridLogContents) -> Result<Vec<u8>> {
    let never = std::sync::atomic::AtomicBool::new(false);
    let until = match &log.end {
        Some(e) if e.reason == "interrupted" => e.rounds,
        Some(_) => u64::MAX,
        None => log.last_round(),
    };
    let (writer, _) = grid::log_run(
        &log.run,
        &log.options,
        Cursor::new(Vec::new()),
        &never,
        until,
    )?;
    Ok(writer.into_inner())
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
fn rebuild(log: &LogContents) -> Result<Vec<u8>> {
    let mut rec = McapLog::create_at(
        Cursor::new(Vec::new()),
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
    Ok(rec.finish(&sim, reason)?.into_inner())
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
    if original.end.is_some() && original.bytes != rebuilt {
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
        let rebuilt = rebuild_grid(&original).unwrap();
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
