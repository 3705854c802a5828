//! `antcov replay LOG`: rebuild a logged run from its embedded scenario and commands (or,
//! for a grid log, its embedded run), check that it logs the same messages (`--verify`),
//! or write the rebuilt log (`--log`).

use std::io::Write as _;

use anyhow::Context as _;

use ant_log::writer::LogFile;

use crate::cli::ReplayArgs;
use crate::error::Usage;

/// Runs `antcov replay`.
pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    crate::budget::guard()?;
    if !args.verify && args.out.is_none() {
        return Err(Usage("replay: nothing to do: expected --verify or --log FILE".into()).into());
    }
    // The file whole, its messages decoded, and the rebuilt log at its largest.
    if let Ok(m) = std::fs::metadata(&args.log) {
        let len = m.len() as f64;
        crate::budget::Estimate::default()
            .add(
                format!("{} and its messages", args.log.display()),
                3.0 * len,
            )
            .add(
                "the rebuilt log",
                ant_log::replay::max_rebuilt(m.len() as usize) as f64,
            )
            .check()?;
    }
    let bytes = ant_log::reader::read_file(&args.log)?;
    let out = match &args.out {
        Some(p) => {
            crate::output_file::refuse_special_log("--log", p)?;
            Some(LogFile::create(p, args.force).context("--log")?)
        }
        None => None,
    };
    let replayed = ant_log::replay::replay(&bytes, args.verify)
        .with_context(|| args.log.display().to_string())?;
    // The rebuilt log is in place before anything is printed: a closed stdout (which
    // ends the command quietly) must not lose it.
    let wrote = match out {
        Some((file, mut writer)) => {
            std::io::Write::write_all(&mut writer, &replayed.rebuilt)
                .with_context(|| format!("--log {}: cannot write", file.path().display()))?;
            Some(file.commit(writer).context("--log")?)
        }
        None => None,
    };
    let mut stdout = crate::error::stdout();
    if args.verify {
        writeln!(stdout, "{}: {}", args.log.display(), replayed.summary())?;
    }
    if let Some(path) = wrote {
        writeln!(stdout, "wrote {}", path.display())?;
    }
    Ok(())
}
