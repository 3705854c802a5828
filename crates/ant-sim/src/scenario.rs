//! The one value that says what a run is: a [`Scenario`].
//!
//! A scenario is the resolved world (terrain, robots, coverage rule, fault schedule, run
//! parameters and the robot, controller and trail models, with every `--set` already
//! applied), the master seed and the trial index. A [`Simulation`](crate::sim::Simulation)
//! is built from a scenario and nothing else, so a saved scenario plus the commands applied
//! while it ran ([`crate::command`]) rebuild the run exactly.
//!
//! It serialises to TOML and JSON with a schema version ([`SCENARIO_SCHEMA`]); reading one
//! back validates the world again, with the same checks and messages as a world file. The
//! world is shared (`Arc`): every trial of a Monte Carlo run holds the same one.
//!
//! ```
//! use ant_sim::scenario::Scenario;
//! use ant_sim::world::World;
//! let world = World::bundled("arena-2x2.5").unwrap();
//! let scenario = Scenario::new(world, 7, 3);
//! let back = Scenario::from_json(&scenario.to_json().unwrap()).unwrap();
//! assert_eq!(back.world().spec(), scenario.world().spec());
//! assert_eq!(back.trial_seed(), scenario.trial_seed());
//! ```

use std::sync::Arc;

use ant_core::rng::trial_seed;
use serde::{Deserialize, Serialize};

use crate::world::{World, WorldError, WorldSpec};

/// Version of the scenario layout; a file with another version is refused.
pub const SCENARIO_SCHEMA: u32 = 1;

/// What a run is: the resolved world, the master seed and the trial index.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ScenarioFile", into = "ScenarioFile")]
pub struct Scenario {
    world: Arc<World>,
    seed: u64,
    trial: u64,
}

/// The serialised form of a [`Scenario`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    /// [`SCENARIO_SCHEMA`].
    schema: u32,
    /// Where the world came from (a path or `<bundled NAME>`), for messages.
    origin: String,
    /// Master seed.
    seed: u64,
    /// Trial index; the trial's streams come from `trial_seed(seed, trial)`.
    trial: u64,
    /// The world as resolved (every setting applied).
    world: WorldSpec,
}

/// Why a scenario could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Not valid JSON or TOML, or a field of the wrong type.
    #[error("scenario: {0}")]
    Syntax(String),
    /// Another schema version.
    #[error("scenario: schema = {0} is not supported: expected {SCENARIO_SCHEMA}")]
    Schema(u32),
    /// The world inside is not valid.
    #[error(transparent)]
    World(#[from] Box<WorldError>),
}

impl TryFrom<ScenarioFile> for Scenario {
    type Error = ScenarioError;

    fn try_from(f: ScenarioFile) -> Result<Self, Self::Error> {
        if f.schema != SCENARIO_SCHEMA {
            return Err(ScenarioError::Schema(f.schema));
        }
        let world = World::from_spec(f.world, &f.origin).map_err(Box::new)?;
        Ok(Self {
            world: Arc::new(world),
            seed: f.seed,
            trial: f.trial,
        })
    }
}

impl From<Scenario> for ScenarioFile {
    fn from(s: Scenario) -> Self {
        Self {
            schema: SCENARIO_SCHEMA,
            origin: s.world.origin().to_owned(),
            seed: s.seed,
            trial: s.trial,
            world: s.world.spec().clone(),
        }
    }
}

impl Scenario {
    /// Trial `trial` of `world` under master seed `seed`.
    pub fn new(world: impl Into<Arc<World>>, seed: u64, trial: u64) -> Self {
        Self {
            world: world.into(),
            seed,
            trial,
        }
    }

    /// The same world and seed, trial `trial` (shares the world).
    pub fn with_trial(&self, trial: u64) -> Self {
        Self {
            world: Arc::clone(&self.world),
            seed: self.seed,
            trial,
        }
    }

    /// The resolved world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The shared world.
    pub fn world_arc(&self) -> &Arc<World> {
        &self.world
    }

    /// Master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Trial index.
    pub fn trial(&self) -> u64 {
        self.trial
    }

    /// The seed every random stream of this trial derives from: `trial_seed(seed, trial)`.
    pub fn trial_seed(&self) -> u64 {
        trial_seed(self.seed, self.trial)
    }

    /// As pretty-printed JSON.
    pub fn to_json(&self) -> Result<String, ScenarioError> {
        serde_json::to_string_pretty(self).map_err(|e| ScenarioError::Syntax(e.to_string()))
    }

    /// From JSON written by [`Self::to_json`] (or by hand), validated.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        Self::check_schema(
            serde_json::from_str::<serde_json::Value>(text)
                .ok()
                .and_then(|v| v.get("schema").and_then(serde_json::Value::as_u64)),
        )?;
        serde_json::from_str(text).map_err(|e| unwrap_world_error(e.to_string(), text))
    }

    /// As TOML.
    pub fn to_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|e| ScenarioError::Syntax(e.to_string()))
    }

    /// From TOML written by [`Self::to_toml`] (or by hand), validated.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::check_schema(
            toml::from_str::<toml::Table>(text)
                .ok()
                .and_then(|t| t.get("schema").and_then(toml::Value::as_integer))
                .map(|v| v as u64),
        )?;
        let file: ScenarioFile =
            toml::from_str(text).map_err(|e| ScenarioError::Syntax(e.to_string()))?;
        Self::try_from(file)
    }

    /// A hash of the serialised scenario (FNV-1a over its JSON): a short name for "the
    /// same run input", printed beside results.
    pub fn hash(&self) -> Result<u64, ScenarioError> {
        let text = serde_json::to_string(self).map_err(|e| ScenarioError::Syntax(e.to_string()))?;
        Ok(fnv1a(text.as_bytes()))
    }

    fn check_schema(schema: Option<u64>) -> Result<(), ScenarioError> {
        match schema {
            Some(s) if s != u64::from(SCENARIO_SCHEMA) => {
                Err(ScenarioError::Schema(u32::try_from(s).unwrap_or(u32::MAX)))
            }
            _ => Ok(()),
        }
    }
}

/// serde reports a failed `try_from` as a message; the world's own error, with its field
/// path, is more useful, so the world is validated again to get it.
fn unwrap_world_error(message: String, text: &str) -> ScenarioError {
    match serde_json::from_str::<ScenarioFile>(text) {
        Ok(file) => match World::from_spec(file.world, &file.origin) {
            Err(e) => ScenarioError::World(Box::new(e)),
            Ok(_) => ScenarioError::Syntax(message),
        },
        Err(_) => ScenarioError::Syntax(message),
    }
}

/// 64-bit FNV-1a: stable across platforms and versions, unlike `std`'s hasher.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::BUNDLED;

    #[test]
    fn every_bundled_world_round_trips_through_json_and_toml() {
        for (name, _) in BUNDLED {
            let s = Scenario::new(World::bundled(name).unwrap(), 11, 2);
            let j = Scenario::from_json(&s.to_json().unwrap()).unwrap();
            let t = Scenario::from_toml(&s.to_toml().unwrap()).unwrap();
            for back in [&j, &t] {
                assert_eq!(back.world().spec(), s.world().spec(), "{name}");
                assert_eq!((back.seed(), back.trial()), (11, 2));
                assert_eq!(back.hash().unwrap(), s.hash().unwrap());
                assert_eq!(
                    back.world().listed_starts(),
                    s.world().listed_starts(),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn other_schemas_and_invalid_worlds_are_refused_with_the_field() {
        let s = Scenario::new(World::bundled("arena-2x2.5").unwrap(), 1, 0);
        let json = s.to_json().unwrap();
        let wrong = json.replacen("\"schema\": 1", "\"schema\": 9", 1);
        assert!(matches!(
            Scenario::from_json(&wrong),
            Err(ScenarioError::Schema(9))
        ));
        let bad = json.replacen("\"dt\": ", "\"dt\": -", 1);
        let e = Scenario::from_json(&bad).unwrap_err().to_string();
        assert!(e.contains("run.dt"), "{e}");
        let unknown = json.replacen("\"seed\": 1", "\"seed\": 1, \"sede\": 2", 1);
        assert!(Scenario::from_json(&unknown).is_err());
        assert!(Scenario::from_toml("schema = 1\nseed = \"x\"").is_err());
    }

    #[test]
    fn the_trial_seed_is_the_monte_carlo_seed_of_that_trial() {
        let s = Scenario::new(World::bundled("arena-2x2.5").unwrap(), 5, 9);
        assert_eq!(s.trial_seed(), trial_seed(5, 9));
        assert_eq!(s.with_trial(3).trial_seed(), trial_seed(5, 3));
        assert!(Arc::ptr_eq(s.world_arc(), s.with_trial(3).world_arc()));
    }
}
