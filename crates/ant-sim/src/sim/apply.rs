//! [`Simulation::apply`]: a [`Command`] checked, recorded and carried out.

use super::{EventKind, RobotId, Simulation};
use crate::command::{Applied, Command, CommandError, MAX_SPEED_FACTOR};
use crate::fault::{self, FaultLimits};
use crate::field::{self, FieldError};
use crate::geometry::Pose;

impl Simulation {
    /// Applies `command` now, between steps: checks it, records it as an event with the
    /// current step, and makes the change. A refused command changes nothing and leaves
    /// no event.
    pub fn apply(&mut self, command: Command) -> Result<Applied, CommandError> {
        self.check_command(&command)?;
        // Everything that can still fail happens before the event: a new robot's pose
        // (the one check that needs a draw) and its body, and the controllers a
        // SetController builds.
        let added = match &command {
            Command::AddRobot { at } => Some(self.new_robot(at.as_ref())?),
            _ => None,
        };
        if let Command::SetController {
            controller, params, ..
        } = &command
        {
            let params = params.as_deref().unwrap_or(&self.models.controller);
            Self::new_control(*controller, params)
                .map_err(|e| CommandError::Params(e.to_string()))?;
        }
        self.push(EventKind::Command {
            command: command.clone(),
        });
        Ok(match command {
            Command::InjectFault { fault } => Applied::FaultApplied {
                skipped: !self.apply_fault(&fault),
            },
            Command::ScheduleFault { fault } => {
                self.faults.schedule(fault);
                Applied::Scheduled
            }
            Command::AddRobot { .. } => match added {
                Some((id, pose)) => {
                    self.robot_added(id, pose);
                    Applied::RobotAdded(id)
                }
                None => Applied::Done,
            },
            Command::RemoveRobot { robot } => {
                self.remove_robot(RobotId(robot));
                Applied::Done
            }
            Command::SetSpeedFactor { factor } => {
                self.speed_factor = factor;
                Applied::Done
            }
            Command::SetController {
                robot,
                controller,
                params,
            } => {
                let params = params.map_or_else(|| self.models.controller.clone(), |p| *p);
                self.set_controllers(robot.map(RobotId), controller, &params)
                    .map_err(|e| CommandError::Params(e.to_string()))?;
                Applied::Done
            }
            Command::Drive {
                robot,
                heading,
                speed,
                reverse,
                at_tick,
            } => {
                let command = ant_core::controller::Command {
                    heading,
                    speed,
                    reverse,
                };
                if at_tick {
                    self.hold(RobotId(robot), command);
                } else {
                    self.drive(RobotId(robot), command);
                }
                Applied::Done
            }
            Command::FillTrails { darkness } => {
                for raster in &mut self.rasters {
                    raster.fill(darkness as f32);
                }
                Applied::Done
            }
        })
    }

    /// Everything [`Self::apply`] checks before it changes anything.
    fn check_command(&self, command: &Command) -> Result<(), CommandError> {
        let robot_in_run = |path: &str, r: u32| {
            if self.index(RobotId(r)).is_some() {
                Ok(())
            } else {
                Err(FieldError::new(
                    path,
                    format!(
                        "{path} = {r} is not a robot in the run: expected one of {}",
                        self.ids_text()
                    ),
                ))
            }
        };
        match command {
            Command::InjectFault { fault } | Command::ScheduleFault { fault } => {
                let limits =
                    FaultLimits::of(self.scenario.world().terrain(), self.models.trail.kind());
                fault::check(fault, "fault", limits, &robot_in_run)?;
            }
            Command::AddRobot { at: Some(p) } => {
                field::finite("at.x", p.x)?;
                field::finite("at.y", p.y)?;
                field::finite("at.heading", p.heading)?;
            }
            Command::AddRobot { at: None } => {}
            Command::RemoveRobot { robot } => robot_in_run("robot", *robot)?,
            Command::SetSpeedFactor { factor } => {
                field::non_negative("factor", *factor, "")?;
                field::at_most(
                    "factor",
                    *factor,
                    MAX_SPEED_FACTOR,
                    "ten times as commanded",
                )?;
            }
            Command::SetController { robot, params, .. } => {
                if let Some(r) = robot {
                    robot_in_run("robot", *r)?;
                }
                if let Some(p) = params {
                    p.validate()
                        .map_err(|e| CommandError::Params(format!("params: {e}")))?;
                    crate::command::check_controller(p, "params")?;
                }
            }
            Command::Drive {
                robot,
                heading,
                speed,
                ..
            } => {
                robot_in_run("robot", *robot)?;
                field::finite("heading", *heading)?;
                field::finite("speed", *speed)?;
            }
            Command::FillTrails { darkness } => {
                field::non_negative("darkness", *darkness, "")?;
                field::at_most("darkness", *darkness, 1.0, "fully dark")?;
            }
        }
        Ok(())
    }

    /// A new robot's body placed at [`Self::new_robot_pose`], with its id; a failure
    /// leaves the placement stream as it was.
    fn new_robot(
        &mut self,
        at: Option<&crate::world::schema::RobotStart>,
    ) -> Result<(RobotId, Pose), CommandError> {
        let saved = self.place_rng.clone();
        let pose = self.new_robot_pose(at)?;
        match self.spawn(pose) {
            Ok(id) => Ok((id, pose)),
            Err(e) => {
                self.place_rng = saved;
                Err(CommandError::Params(e.to_string()))
            }
        }
    }

    /// The pose for a new robot: `at` if the body fits there, else a random free pose;
    /// a failed draw leaves the placement stream as it was, so a refused command leaves
    /// no trace in later draws.
    fn new_robot_pose(
        &mut self,
        at: Option<&crate::world::schema::RobotStart>,
    ) -> Result<Pose, CommandError> {
        match at {
            Some(p) => {
                let pose = Pose::new(p.x, p.y, p.heading.to_radians());
                if self.is_free(pose, 0.0, None) {
                    Ok(pose)
                } else {
                    Err(CommandError::NoFreePose(format!(
                        "at = ({}, {}): a robot's body does not fit there (walls, other robots, or terrain it cannot reach)",
                        p.x, p.y
                    )))
                }
            }
            None => {
                let saved = self.place_rng.clone();
                self.random_free_pose().map_err(|e| {
                    self.place_rng = saved;
                    CommandError::NoFreePose(e.to_string())
                })
            }
        }
    }

    fn ids_text(&self) -> String {
        let ids: Vec<String> = self.robots.iter().map(|r| r.id.0.to_string()).collect();
        if ids.is_empty() {
            "none (no robot is in the run)".to_owned()
        } else {
            ids.join(", ")
        }
    }
}
