//! `antcov replay LOG`: rebuild a logged run from its embedded scenario and commands,
//! check that it logs the same messages (`--verify`), or write the rebuilt log (`--log`).

use std::io::Cursor;

use ant_sim::sim::{Recorder as _, Simulation};
use anyhow::Context as _;

use crate::cli::ReplayArgs;
use crate::error::Usage;
use crate::mcap_log::McapLog;
use crate::mcap_log::reader::LogContents;
use crate::mcap_log::writer::LogFile;

/// Runs `antcov replay`.
pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    if !args.verify && args.out.is_none() {
        return Err(Usage("replay: nothing to do: expected --verify or --log FILE".into()).into());
    }
    let bytes =
        std::fs::read(&args.log).with_context(|| format!("cannot read {}", args.log.display()))?;
    let original = LogContents::read(&bytes).with_context(|| format!("{}", args.log.display()))?;
    let out = match &args.out {
        Some(p) => Some(LogFile::create(p, args.force)?),
        None => None,
    };
    let rebuilt = rebuild(&original)?;
    if args.verify {
        verify(&original, &bytes, &rebuilt)?;
        println!(
            "{}: replay identical ({} messages, {} steps)",
            args.log.display(),
            original.messages.len(),
            original.last_step()
        );
    }
    if let Some((file, mut writer)) = out {
        std::io::Write::write_all(&mut writer, &rebuilt)?;
        let path = file.commit(writer)?;
        println!("wrote {}", path.display());
    }
    Ok(())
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
    for (i, (a, b)) in original.messages.iter().zip(&again.messages).enumerate() {
        if a != b {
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
            anyhow::bail!(
                "replay differs at step {} ({:.3} s), message {i}: {what}",
                step(a.log_time),
                a.log_time as f64 / 1e9
            );
        }
    }
    let (n, m) = (original.messages.len(), again.messages.len());
    if n > m || (n < m && original.truncated.is_none() && original.end.is_some()) {
        anyhow::bail!("replay differs: the log has {n} messages, the replay {m}");
    }
    if original.end != again.end && original.end.is_some() {
        anyhow::bail!(
            "replay differs at its end: the log ended {:?}, the replay {:?}",
            original.end,
            again.end
        );
    }
    if original.end.is_some() && bytes != rebuilt {
        anyhow::bail!(
            "replay gives the same messages but other file bytes (written by antcov {}, this is {})",
            original.version,
            env!("CARGO_PKG_VERSION")
        );
    }
    Ok(())
}
