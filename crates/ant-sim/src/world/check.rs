//! `antcov check WORLD...`: validate world files and summarise each in one line (or as
//! JSON), so that a user sees the coverage rule before spending hours on a run.

use std::fmt;
use std::path::Path;

use serde::Serialize;

use super::{World, WorldError};
use crate::patches::PatchCounts;

/// What `check` reports about a valid world file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorldSummary {
    /// The file as given.
    pub file: String,
    /// The world's `name`.
    pub name: String,
    /// The world's `description`.
    pub description: String,
    /// Bounding box width, metres.
    pub width: f64,
    /// Bounding box height, metres.
    pub height: f64,
    /// Wall segments (boundary edges, obstacle edges and thin walls).
    pub wall_segments: usize,
    /// Robots (listed plus random).
    pub robots: usize,
    /// Scheduled faults.
    pub faults: usize,
    /// Patch side, metres.
    pub patch: f64,
    /// Wall margin, metres.
    pub wall_margin: f64,
    /// Patches per class.
    pub patches: PatchCounts,
    /// The coverage rule in words.
    pub rule: String,
}

impl fmt::Display for WorldSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: ok: {} ({} × {} m, {} wall segments, {} robot{}, {} fault{}); {}",
            self.file,
            self.name,
            self.width,
            self.height,
            self.wall_segments,
            self.robots,
            if self.robots == 1 { "" } else { "s" },
            self.faults,
            if self.faults == 1 { "" } else { "s" },
            self.rule
        )
    }
}

/// The summary of a loaded world, reported under the name `file`.
pub fn summarize(world: &World, file: &str) -> WorldSummary {
    let b = world.terrain().bounds();
    let p = world.patches();
    WorldSummary {
        file: file.to_owned(),
        name: world.spec().name.clone(),
        description: world.spec().description.clone(),
        width: b.width(),
        height: b.height(),
        wall_segments: world.terrain().walls().len(),
        robots: world.robot_count(),
        faults: world.spec().faults.len(),
        patch: p.patch_size(),
        wall_margin: p.wall_margin(),
        patches: p.counts(),
        rule: p.rule(),
    }
}

/// Loads each file and returns its summary or its error, in the order given. A name that
/// is not a file but a bundled world's name checks the bundled world (see
/// [`super::resolve`]).
pub fn check<P: AsRef<Path>>(paths: &[P]) -> Vec<Result<WorldSummary, WorldError>> {
    paths
        .iter()
        .map(|p| {
            let name = p.as_ref().display().to_string();
            super::resolve_path(p.as_ref(), &[]).map(|w| summarize(&w, &name))
        })
        .collect()
}
