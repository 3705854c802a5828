//! `antcov info LOG`: what a user wants to know first about an MCAP log.

use std::io::Write;

use anyhow::Context as _;

use crate::cli::InfoArgs;

/// Runs `antcov info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    crate::budget::guard()?;
    if let Ok(m) = std::fs::metadata(&args.log) {
        crate::budget::Estimate::default()
            .add(
                format!("{} and its messages", args.log.display()),
                3.0 * m.len() as f64,
            )
            .check()?;
    }
    let bytes = ant_log::reader::read_file(&args.log)?;
    let file = args.log.display().to_string();
    let info = ant_log::info::summarize(&file, &bytes).with_context(|| file.clone())?;
    let mut out = crate::error::stdout();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &info)?;
        writeln!(out)?;
    } else {
        write!(out, "{info}")?;
    }
    Ok(())
}
