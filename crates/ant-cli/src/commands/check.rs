//! `antcov check WORLD...`: validate world files, one line per file; exit 1 if any is bad.

use std::io::Write;

use ant_sim::world;
use serde_json::json;

use crate::cli::CheckArgs;

/// Runs `antcov check`.
pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    let results = world::check(&args.worlds);
    let bad = results.iter().filter(|r| r.is_err()).count();
    let mut out = crate::error::stdout();
    if args.json {
        let list: Vec<_> = results
            .iter()
            .map(|r| match r {
                Ok(summary) => json!({ "ok": true, "summary": summary }),
                Err(e) => json!({ "ok": false, "file": e.file(), "line": e.line(), "field": e.path(), "error": e.to_string() }),
            })
            .collect();
        serde_json::to_writer_pretty(&mut out, &list)?;
        writeln!(out)?;
    } else {
        for r in &results {
            match r {
                Ok(summary) => writeln!(out, "{summary}")?,
                Err(e) => crate::error::warn(e),
            }
        }
    }
    if bad > 0 {
        anyhow::bail!("{bad} of {} world file(s) have errors", results.len());
    }
    Ok(())
}
