//! `antcov check WORLD...`: validate world files, one line per file; exit 1 if any is bad.
//!
//! A world passes only if `antcov sim` would run it: it loads, its run fits the memory
//! cap (`ANTCOV_MAX_MEMORY`), and the simulation builds from it (robots placed, the
//! physics step, the robot's, controller's and trail's parameters checked).

use std::io::Write;
use std::path::Path;

use ant_sim::scenario::Scenario;
use ant_sim::sim::{SimError, Simulation};
use ant_sim::world::{self, WorldSummary};
use serde_json::json;

use crate::cli::CheckArgs;

/// Why a world file fails, as `check` reports it.
#[derive(Debug)]
struct Bad {
    file: String,
    line: Option<usize>,
    field: Option<String>,
    error: String,
}

impl From<world::WorldError> for Bad {
    fn from(e: world::WorldError) -> Self {
        Self {
            file: e.file().to_owned(),
            line: e.line(),
            field: e.path().map(str::to_owned),
            error: e.to_string(),
        }
    }
}

/// The field a refusal of [`Simulation::new`] is about, where it names one.
fn sim_field(e: &SimError) -> Option<String> {
    match e {
        SimError::Dt { .. } => Some("run.dt".to_owned()),
        SimError::World(w) => w.path().map(str::to_owned),
        _ => None,
    }
}

/// Checks the world at `path` as `antcov sim` would before its first step.
fn check_one(path: &Path) -> Result<WorldSummary, Bad> {
    let name = path.display().to_string();
    let world = world::resolve_path(path, &[])?;
    let refused = |field: Option<String>, error: String| Bad {
        file: name.clone(),
        line: None,
        field,
        error: format!("{name}: {error}"),
    };
    crate::budget::world_estimate(&world)
        .check()
        .map_err(|e| refused(None, crate::error::one_line(&e)))?;
    let summary = world::summarize(&world, &name);
    let seed = world.spec().run.seed;
    let scenario = Scenario::new(world, seed, 0);
    match Simulation::new(&scenario) {
        Ok(_) => Ok(summary),
        Err(SimError::World(w)) => Err(w.into()),
        Err(e) => Err(refused(sim_field(&e), e.to_string())),
    }
}

/// Runs `antcov check`.
pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    crate::budget::guard()?;
    let results: Vec<Result<WorldSummary, Bad>> =
        args.worlds.iter().map(|p| check_one(p)).collect();
    let bad = results.iter().filter(|r| r.is_err()).count();
    let mut out = crate::error::stdout();
    if args.json {
        let list: Vec<_> = results
            .iter()
            .map(|r| match r {
                Ok(summary) => json!({ "ok": true, "summary": summary }),
                Err(e) => json!({ "ok": false, "file": e.file, "line": e.line, "field": e.field, "error": e.error }),
            })
            .collect();
        serde_json::to_writer_pretty(&mut out, &list)?;
        writeln!(out)?;
    } else {
        for r in &results {
            match r {
                Ok(summary) => writeln!(out, "{summary}")?,
                Err(e) => crate::error::warn(&e.error),
            }
        }
    }
    if bad > 0 {
        anyhow::bail!("{bad} of {} world file(s) have errors", results.len());
    }
    Ok(())
}
