//! `antcov replay LOG`: rebuild a logged run from its embedded scenario and commands (or,
//! for a grid log, its embedded run), check that it logs the same messages (`--verify`),
//! or write the rebuilt log (`--log`).

use std::io::{Cursor, Write as _};

use ant_sim::sim::{Recorder as _, Simulation};
use anyhow::Context as _;

use crate::cli::ReplayArgs;
use crate::error::Usage;
use crate::mcap_log::McapLog;
use crate::mcap_log::grid::{self, GridLogContents};
use crate::mcap_log::reader::{LogContents, Records, Stored};
use crate::mcap_log::writer::LogFile;

/// Runs `antcov replay`.
pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    if !args.verify && args.out.is_none() {
        return Err(Usage("replay: nothing to do: expected --verify or --log FILE".into()).into());
    }
    let bytes =
        std::fs::read(&args.log).with_context(|| format!("cannot read {}", args.log.display()))?;
    let records = Records::read(&bytes).with_context(|| format!("{}", args.log.display()))?;
    let out = match &args.out {
        Some(p) => {
            crate::output_file::refuse_special_log("--log", p)?;
            Some(LogFile::create(p, args.force)?)
        }
        None => None,
    };
    if GridLogContents::is_grid(&records) {
        let original = GridLogContents::from_records(records)
            .with_context(|| format!("{}", args.log.display()))?;
        let rebuilt = rebuild_grid(&original)?;
        if args.verify {
            verify_grid(&original, &bytes, &rebuilt)?;
            writeln!(
                crate::error::stdout(),
                "{}: replay identical ({} messages, {} rounds)",
                args.log.display(),
                original.messages.len(),
                original.last_round()
            )?;
        }
        return write_out(out, &rebuilt);
    }
    let original =
        LogContents::from_records(records).with_context(|| format!("{}", args.log.display()))?;
    let rebuilt = rebuild(&original)?;
    if args.verify {
        verify(&original, &bytes, &rebuilt)?;
        writeln!(
            crate::error::stdout(),
            "{}: replay identical ({} messages, {} steps)",
            args.log.display(),
            original.messages.len(),
            original.last_step()
        )?;
    }
    write_out(out, &rebuilt)
}

/// Writes the rebuilt log to the `--log` file, if one was asked for.
fn write_out(
    out: Option<(LogFile, std::io::BufWriter<std::fs::File>)>,
    rebuilt: &[u8],
) -> anyhow::Result<()> {
    if let Some((file, mut writer)) = out {
        std::io::Write::write_all(&mut writer, rebuilt)?;
        let path = file.commit(writer)?;
        writeln!(crate::error::stdout(), "wrote {}", path.display())?;
    }
    Ok(())
}

/// The grid log rebuilt from `log`'s run, in memory, played to the round the log ends at.
fn rebuild_grid(log: &GridLogContents) -> anyhow::Result<Vec<u8>> {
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
fn verify_grid(original: &GridLogContents, bytes: &[u8], rebuilt: &[u8]) -> anyhow::Result<()> {
    let again = GridLogContents::from_records(Records::read(rebuilt)?)?;
    if let Some(d) = first_difference(&original.messages, &again.messages) {
        anyhow::bail!(
            "replay differs at round {}, message {}: {}",
            d.log_time / 1_000_000_000,
            d.index,
            d.what
        );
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
fn rebuild(log: &LogContents) -> anyhow::Result<Vec<u8>> {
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
fn verify(original: &LogContents, bytes: &[u8], rebuilt: &[u8]) -> anyhow::Result<()> {
    let again = LogContents::read(rebuilt)?;
    let dt = original.scenario.world().spec().run.dt;
    let step = |ns: u64| (ns as f64 / 1e9 / dt).round() as u64;
    if let Some(d) = first_difference(&original.messages, &again.messages) {
        anyhow::bail!(
            "replay differs at step {} ({:.3} s), message {}: {}",
            step(d.log_time),
            d.log_time as f64 / 1e9,
            d.index,
            d.what
        );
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
) -> anyhow::Result<()> {
    let (n, m) = (original.messages, messages);
    if n > m || (n < m && !original.cut_short && original.end.is_some()) {
        anyhow::bail!("replay differs: the log has {n} messages, the replay {m}");
    }
    if original.end.is_some() && original.end != end {
        anyhow::bail!(
            "replay differs at its end: the log ended {:?}, the replay {:?}",
            original.end,
            end
        );
    }
    if original.end.is_some() && original.bytes != rebuilt {
        anyhow::bail!(
            "replay gives the same messages but other file bytes (written by antcov {}, this is {})",
            original.version,
            env!("CARGO_PKG_VERSION")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::io::{Cursor, Write as _};
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::mcap_log::grid::{GridLogOptions, GridRun};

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
