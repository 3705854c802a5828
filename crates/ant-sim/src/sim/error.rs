//! What can go wrong setting up or changing a run.

use super::PLACEMENT_ATTEMPTS;
use crate::trail::TrailError;
use ant_core::CoreError;
use thiserror::Error;

/// Everything that can go wrong setting up or changing a run.
#[derive(Debug, Error)]
pub enum SimError {
    /// A parameter of the robot, the controller or the run is out of range.
    #[error(transparent)]
    Params(#[from] CoreError),
    /// The trail parameters are out of range or the raster would be too large.
    #[error(transparent)]
    Trail(#[from] TrailError),
    /// The world could not place its robots.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// The physics step does not divide the control period.
    #[error(
        "run.dt = {dt} does not divide the 0.2 s control period: expected 0.2 / n for a whole n from 1 to 1000 (e.g. 1/60, 0.05, 0.1)"
    )]
    Dt {
        /// The rejected step, seconds.
        dt: f64,
    },
    /// No robot has this id (never existed or was removed).
    #[error("no robot {0}: expected the id of a robot in the run")]
    UnknownRobot(u32),
    /// No free pose was found for a new robot.
    #[error(
        "no free pose for a new robot after {PLACEMENT_ATTEMPTS} attempts: the terrain is full"
    )]
    NoFreePose,
}
