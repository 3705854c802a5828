//! World files: the terrain, the robots' start poses, the coverage rule, the fault
//! schedule and the run parameters of a simulation, as TOML (`worlds/*.toml`, documented
//! field by field in `worlds/README.md`).
//!
//! [`load`] reads a file, [`parse`] a string; both check everything a run relies on and
//! return a [`World`] or a [`WorldError`] that names the file, line, column and field path
//! and gives the valid range. [`check`] does the same for many files and summarises each,
//! for `antcov check`. Bundled worlds are compiled in ([`bundled`]), so the CLI and the
//! Python wheel find them by name without a file system path ([`resolve`]).
//!
//! ```
//! let world = ant_sim::world::World::bundled("arena-2x2.5").unwrap();
//! assert_eq!(world.robot_count(), 1);
//! let mut coverage = world.patches().coverage().unwrap();
//! let start = world.start_poses(world.spec().run.seed).unwrap()[0];
//! let body = world.body();
//! world.patches().sweep(&start, body.half_length, body.half_width, 0.0, &mut coverage);
//! assert!(coverage.covered_fraction() > 0.0);
//! ```

mod bundle;
mod check;
mod error;
mod setting;
mod validate;

use std::path::Path;
use std::sync::Arc;

use ant_core::controller::obstacle_avoidance::{SensorLayout, on_body};
use ant_core::rng::{self, Purpose};

pub use crate::robot::Body;
pub use crate::schema::{self, WorldSpec};
pub use crate::terrain::{Terrain, WallSource};
pub use bundle::{BUNDLED, bundled};
pub use check::{WorldSummary, check, summarize};
pub use error::WorldError;
pub use setting::{Setting, describe as describe_settings};

use crate::geometry::{OrientedRect, Point, Pose};
use crate::patches::{PatchGrid, REACH_HEADINGS};
use crate::wall_grid::WallGrid;
use error::SourceMap;

/// How many random poses are tried per randomly placed robot before giving up.
const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// A validated world: the file as written ([`Self::spec`]) plus what was derived from it.
///
/// The structures derived from the geometry alone — the coverage patches and the wall grid
/// the rays are cast against — are built once and shared (`Arc`) by every clone and every
/// trial, and by a world derived from this one ([`Self::with_run`],
/// [`Self::with_robot_count`], settings) whose geometry and coverage rule are unchanged.
#[derive(Debug, Clone)]
pub struct World {
    origin: String,
    spec: WorldSpec,
    terrain: Terrain,
    body: Body,
    listed: Vec<Pose>,
    patches: Arc<PatchGrid>,
    wall_grid: Arc<WallGrid>,
}

/// Reads and validates the world file at `path`.
pub fn load(path: impl AsRef<Path>) -> Result<World, WorldError> {
    load_with(path, &[])
}

/// [`load`] with `settings` applied ([`parse_with`]).
pub fn load_with(path: impl AsRef<Path>, settings: &[Setting]) -> Result<World, WorldError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = read_text(path).map_err(|io| WorldError::Read {
        file: file.clone(),
        io,
    })?;
    parse_with(&text, &file, settings)
}

/// The text of the regular file at `path` (following links). Anything else is refused
/// before it is opened: a directory, and above all a named pipe or a device, whose read
/// would wait for a writer for ever.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "a named pipe, socket or device"
        };
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("not a regular file but {what}"),
        ));
    }
    std::fs::read_to_string(path)
}

/// Parses and validates a world file's text; `origin` names it in errors (a path, or
/// `<bundled arena-2x2.5>`).
pub fn parse(text: &str, origin: &str) -> Result<World, WorldError> {
    parse_like(text, origin, None)
}

/// [`parse`], then with `settings` written into the text's tables (`robot.track_slip =
/// 0.1`), checked like the file's own fields. The file is checked on its own first, so
/// its errors keep their line numbers; what fails only with the settings is a
/// [`WorldError::Setting`].
pub fn parse_with(text: &str, origin: &str, settings: &[Setting]) -> Result<World, WorldError> {
    let world = parse(text, origin)?;
    if settings.is_empty() {
        return Ok(world);
    }
    let described = describe_settings(settings);
    let fail = |message: String| WorldError::Setting {
        file: origin.to_owned(),
        settings: described.clone(),
        path: None,
        message,
    };
    let mut table: toml::Table = toml::from_str(text).map_err(|e| fail(e.to_string()))?;
    for s in settings {
        s.apply(&mut table).map_err(&fail)?;
    }
    let changed = toml::to_string(&table).map_err(|e| fail(e.to_string()))?;
    parse_like(&changed, origin, Some(&world))
        .map_err(|e| e.under_settings(origin, described.clone()))
}

/// [`parse`], sharing the derived structures of `prior` where they would come out the same.
fn parse_like(text: &str, origin: &str, prior: Option<&World>) -> Result<World, WorldError> {
    let map = SourceMap::new(origin, text);
    validate::schema_version(&map)?;
    // The tables first: a table of the other trail model is named at its own line,
    // before reading the spec refuses it at the trail table's.
    let table: toml::Table = toml::from_str(text).map_err(|e| map.parse_error(&e))?;
    validate::trail_model(&map, &table)?;
    let spec: WorldSpec = toml::from_str(text).map_err(|e| map.parse_error(&e))?;
    World::build(spec, &map, prior)
}

/// A world by file path or, when no such file exists and the name has no `/`, by bundled
/// name (`arena-2x2.5`, with or without `.toml`).
pub fn resolve(name_or_path: &str) -> Result<World, WorldError> {
    resolve_with(name_or_path, &[])
}

/// [`resolve`] with `settings` applied ([`parse_with`]).
pub fn resolve_with(name_or_path: &str, settings: &[Setting]) -> Result<World, WorldError> {
    resolve_path(Path::new(name_or_path), settings)
}

/// [`resolve_with`] for a path that need not be UTF-8 (only a UTF-8 one can name a
/// bundled world).
pub fn resolve_path(path: &Path, settings: &[Setting]) -> Result<World, WorldError> {
    match path.to_str().filter(|n| !n.contains('/')) {
        Some(name) if path.symlink_metadata().is_err() => {
            World::bundled_with(name.trim_end_matches(".toml"), settings)
        }
        _ => load_with(path, settings),
    }
}

impl World {
    /// A world from a spec built in code (no file, so errors carry no line numbers).
    pub fn from_spec(spec: WorldSpec, origin: &str) -> Result<Self, WorldError> {
        Self::build(spec, &SourceMap::new(origin, ""), None)
    }

    /// [`Self::from_spec`] for a spec derived from this world's: what depends only on
    /// unchanged parts (terrain, body, coverage rule, listed starts) is shared, not rebuilt.
    fn derive(&self, spec: WorldSpec) -> Result<Self, WorldError> {
        Self::build(spec, &SourceMap::new(&self.origin, ""), Some(self))
    }

    /// A bundled world by name (see [`BUNDLED`]).
    pub fn bundled(name: &str) -> Result<Self, WorldError> {
        Self::bundled_with(name, &[])
    }

    /// [`Self::bundled`] with `settings` applied ([`parse_with`]).
    pub fn bundled_with(name: &str, settings: &[Setting]) -> Result<Self, WorldError> {
        match bundled(name) {
            Some(text) => parse_with(text, &format!("<bundled {name}>"), settings),
            None => Err(WorldError::Read {
                file: name.to_owned(),
                io: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!(
                        "no such file and no bundled world of that name: expected a path or one of {}",
                        BUNDLED
                            .iter()
                            .map(|(n, _)| *n)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ),
            }),
        }
    }

    fn build(
        mut spec: WorldSpec,
        map: &SourceMap<'_>,
        prior: Option<&World>,
    ) -> Result<Self, WorldError> {
        // The default ranger layout sits on the default 0.41 × 0.30 m body; a world that
        // resizes the robot but keeps that layout gets it moved onto its own body.
        if spec.controller.layout == SensorLayout::default() {
            spec.controller.layout = on_body(spec.robot.length, spec.robot.width);
        }
        let terrain = validate::terrain(map, &spec)?;
        validate::embedded(map, &spec, &terrain)?;
        let body = Body::of(&spec.robot);
        let listed = validate::robots(map, &spec, &terrain, body)?;
        validate::parameters(map, &spec, &terrain)?;
        let robots = spec.robots.len() as u64
            + spec
                .random_robots
                .as_ref()
                .map_or(0, |r| u64::from(r.count));
        validate::faults(
            map,
            &spec,
            &terrain,
            u32::try_from(robots).unwrap_or(u32::MAX),
        )?;
        // The patch grid is a function of these four alone (and costs more to build than
        // the rest of a world together), the wall grid of the terrain alone.
        let same_terrain = prior.filter(|w| w.terrain == terrain);
        let patches = match same_terrain {
            Some(w) if w.body == body && w.listed == listed && w.spec.coverage == spec.coverage => {
                Arc::clone(&w.patches)
            }
            _ => Arc::new(PatchGrid::new(&terrain, &spec.coverage, body, &listed)),
        };
        let wall_grid = match same_terrain {
            Some(w) => Arc::clone(&w.wall_grid),
            None => Arc::new(WallGrid::new(terrain.walls())),
        };
        if patches.counts().coverable == 0 {
            return Err(map.invalid(
                "coverage",
                format!(
                    "no patch is left to cover ({}): expected a smaller coverage.wall_margin \
                     or a larger terrain",
                    patches.rule()
                ),
            ));
        }
        let world = Self {
            origin: map.file().to_owned(),
            spec,
            terrain,
            body,
            listed,
            patches,
            wall_grid,
        };
        if world.spec.random_robots.is_some() {
            world.place(world.spec.run.seed, map)?;
        }
        Ok(world)
    }

    /// The file (or name) the world came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The world file as written (degrees, `[x, y]` arrays); write it back with `toml`.
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// The walls and free space.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// The robot body's footprint.
    pub fn body(&self) -> Body {
        self.body
    }

    /// The coverage patches and their rule.
    pub fn patches(&self) -> &PatchGrid {
        &self.patches
    }

    /// The walls bucketed for ray casts ([`crate::physics::Physics::with_walls`]), shared.
    pub fn wall_grid(&self) -> &Arc<WallGrid> {
        &self.wall_grid
    }

    /// The listed start poses (radians).
    pub fn listed_starts(&self) -> &[Pose] {
        &self.listed
    }

    /// How many robots a run has: the listed ones plus the random ones.
    pub fn robot_count(&self) -> usize {
        self.listed.len()
            + self
                .spec
                .random_robots
                .as_ref()
                .map_or(0, |r| r.count as usize)
    }

    /// The same world with `n` robots (`--robots N`): the first `n` listed ones, then
    /// random ones for the rest. The coverage rule follows the remaining listed robots.
    pub fn with_robot_count(&self, n: u32) -> Result<Self, WorldError> {
        let mut spec = self.spec.clone();
        let listed = spec.robots.len();
        if (n as usize) <= listed {
            spec.robots.truncate(n as usize);
            spec.random_robots = None;
        } else {
            let clearance = spec
                .random_robots
                .as_ref()
                .map_or(schema::DEFAULT_PLACEMENT_CLEARANCE, |r| r.clearance);
            spec.random_robots = Some(schema::RandomRobots {
                count: n - listed as u32,
                clearance,
            });
        }
        self.derive(spec)
    }

    /// The same world with another controller and/or trail sharing (`--controller`,
    /// `--trails`); the world itself when both are `None`.
    pub fn with_run(
        &self,
        controller: Option<schema::ControllerKind>,
        trails: Option<schema::TrailSharing>,
    ) -> Result<Self, WorldError> {
        if controller.is_none() && trails.is_none() {
            return Ok(self.clone());
        }
        let mut spec = self.spec.clone();
        if let Some(c) = controller {
            spec.run.controller = c;
        }
        if let Some(t) = trails {
            spec.run.trails = t;
        }
        self.derive(spec)
    }

    /// Every robot's start pose for a trial whose seed is `seed`: the listed poses, then
    /// the random ones drawn from `seed`'s [`Purpose::Start`] stream among the reachable
    /// configurations (so the coverage rule does not depend on the draw), clear of walls
    /// and of each other by `random_robots.clearance`.
    pub fn start_poses(&self, seed: u64) -> Result<Vec<Pose>, WorldError> {
        self.place(seed, &SourceMap::new(&self.origin, ""))
    }

    fn place(&self, seed: u64, map: &SourceMap<'_>) -> Result<Vec<Pose>, WorldError> {
        let mut poses = self.listed.clone();
        let Some(rr) = &self.spec.random_robots else {
            return Ok(poses);
        };
        let cells = self.patches.reachable_cells();
        let mut rng = rng::stream(seed, Purpose::Start);
        let (l, w) = (self.body.half_length, self.body.half_width);
        let size = self.patches.patch_size();
        for placed in 0..rr.count {
            let mut pose = None;
            for _ in 0..PLACEMENT_ATTEMPTS {
                if cells.is_empty() {
                    break;
                }
                let p = cells[rng::below(&mut rng, cells.len() as u32) as usize] as usize;
                let bits = self.patches.reach()[p];
                let k = (0..REACH_HEADINGS)
                    .filter(|k| bits & (1 << k) != 0)
                    .nth(rng::below(&mut rng, bits.count_ones()) as usize);
                let Some(k) = k else { continue };
                let c = self.patches.centre(p);
                let step = std::f64::consts::PI / REACH_HEADINGS as f64;
                let flip = if rng::below(&mut rng, 2) == 1 {
                    std::f64::consts::PI
                } else {
                    0.0
                };
                let candidate = Pose::new(
                    c.x + (rng::unit(&mut rng) - 0.5) * size,
                    c.y + (rng::unit(&mut rng) - 0.5) * size,
                    k as f64 * step + (rng::unit(&mut rng) - 0.5) * step + flip,
                );
                if !self.terrain.is_free(Point::new(candidate.x, candidate.y))
                    || self
                        .terrain
                        .body_hits(candidate, l + rr.clearance, w + rr.clearance)
                        .is_some()
                {
                    continue;
                }
                let grown = OrientedRect::new(candidate, l + rr.clearance, w + rr.clearance);
                if poses
                    .iter()
                    .any(|&q| grown.intersects(&OrientedRect::new(q, l, w)))
                {
                    continue;
                }
                pose = Some(candidate);
                break;
            }
            match pose {
                Some(p) => poses.push(p),
                None => {
                    return Err(map.invalid(
                        "random_robots.count",
                        format!(
                            "could not place random robot {placed} of {} after {PLACEMENT_ATTEMPTS} \
                             tries: expected fewer robots or a larger clearance-free area",
                            rr.count
                        ),
                    ));
                }
            }
        }
        Ok(poses)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::ControllerKind;

    /// The patch grid's classes and reached configurations.
    fn grid_of(w: &World) -> (Vec<crate::patches::PatchClass>, Vec<u8>) {
        let p = w.patches();
        (
            (0..p.len()).map(|i| p.class(i)).collect(),
            p.reach().to_vec(),
        )
    }

    /// A fresh build of `w`'s spec, sharing nothing.
    fn fresh(w: &World) -> World {
        World::from_spec(w.spec().clone(), "fresh").unwrap()
    }

    #[test]
    fn derived_worlds_share_the_grids_only_when_their_inputs_are_unchanged() {
        let w = World::bundled("offices").unwrap();
        let run = w.with_run(Some(ControllerKind::NoTrails), None).unwrap();
        assert!(Arc::ptr_eq(&w.patches, &run.patches));
        assert!(Arc::ptr_eq(&w.wall_grid, &run.wall_grid));
        assert!(Arc::ptr_eq(&w.patches, &w.clone().patches));

        // One listed robot fewer: another reachability fill, the same walls.
        let one = w.with_robot_count(1).unwrap();
        assert!(!Arc::ptr_eq(&w.patches, &one.patches));
        assert!(Arc::ptr_eq(&w.wall_grid, &one.wall_grid));
        assert_eq!(grid_of(&one), grid_of(&fresh(&one)));

        // A setting of the coverage rule is applied to a second parse of the file, which
        // must not take the first parse's patches.
        let margin: Setting = "coverage.wall_margin=0.5".parse().unwrap();
        let m = World::bundled_with("offices", &[margin]).unwrap();
        assert_ne!(m.patches().counts(), w.patches().counts());
        assert_eq!(grid_of(&m), grid_of(&fresh(&m)));
        let slip: Setting = "robot.track_slip=0.1".parse().unwrap();
        let s = World::bundled_with("offices", &[slip]).unwrap();
        assert_eq!(grid_of(&s), grid_of(&w));
        assert_eq!(s.wall_grid, w.wall_grid);
    }
}
