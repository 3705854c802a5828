//! How the simulation carries out a fault (see [`crate::fault`] for what each one is):
//! its own methods, each recording what it did as an event.

use std::f64::consts::{PI, TAU};

use ant_core::rng;

use super::{EventKind, RobotId, Simulation};
use crate::fault::{FaultEffect, KIDNAP_ATTEMPTS, KIDNAP_CLEARANCE, SkipReason};
use crate::geometry::Pose;
use crate::trail::WorldRect;
use crate::world::schema::{EraseOver, FaultSpec};

impl Simulation {
    /// Applies every scheduled fault whose trigger has come, in schedule order.
    pub(super) fn fire_due_faults(&mut self) {
        let due = self.faults.take_due(
            self.time(),
            self.coverage.completed(),
            self.coverage.covered_fraction(),
        );
        for f in &due {
            self.apply_fault(f);
        }
    }

    /// Applies `fault` now and records what it did (or why it could not) as an event;
    /// true if it was applied.
    pub(super) fn apply_fault(&mut self, fault: &FaultSpec) -> bool {
        let outcome = match fault {
            FaultSpec::Kidnap {
                robot,
                distance,
                direction,
                ..
            } => self.kidnap(RobotId(*robot), *distance, *direction),
            FaultSpec::Erase {
                count,
                width,
                height,
                over,
                ..
            } => self.erase(*count, *width, *height, *over),
            FaultSpec::FaintPen { robot, ink, .. } => {
                // Omitted: the trail model's own faint level, so one number describes "faint".
                // Checking the fault refuses a faint pen under drops; a schedule built
                // past that check skips it.
                match self.models.trail.pen() {
                    Some(pen) => {
                        let ink = ink.unwrap_or(f64::from(pen.faint_ink_level));
                        self.for_selected(*robot, |r| {
                            if let Some(pen) = r.rig.pen_mut() {
                                pen.set_ink_level(ink as f32);
                            }
                        })
                        .map(|robots| FaultEffect::Ink { robots, ink })
                    }
                    None => Err(SkipReason::NoPen),
                }
            }
            FaultSpec::Fail { robot, .. } => self
                .for_selected(Some(*robot), |r| {
                    r.failed = true;
                    r.target = (0.0, 0.0);
                    // A failed robot stands still by design: it is failed, not stuck.
                    r.stuck.reset();
                })
                .map(|robots| FaultEffect::Failed { robots }),
            FaultSpec::SensorNoise {
                robot,
                sigma,
                dropout,
                ..
            } => {
                let base = self.models.robot.ir;
                self.for_selected(*robot, |r| {
                    r.noise_std = base.noise_std.hypot(*sigma);
                    r.dropout = 1.0 - (1.0 - base.dropout) * (1.0 - dropout);
                })
                .map(|robots| FaultEffect::Noise {
                    robots,
                    sigma: *sigma,
                    dropout: *dropout,
                })
            }
        };
        let applied = outcome.is_ok();
        self.push(match outcome {
            Ok(effect) => EventKind::Fault {
                fault: fault.clone(),
                effect,
            },
            Err(reason) => EventKind::FaultSkipped {
                fault: fault.clone(),
                reason,
            },
        });
        applied
    }

    /// Calls `f` on the robot `robot` names, or on every robot when `None`; their ids.
    fn for_selected(
        &mut self,
        robot: Option<u32>,
        mut f: impl FnMut(&mut super::RobotState),
    ) -> Result<Vec<RobotId>, SkipReason> {
        let mut ids = Vec::new();
        for r in &mut self.robots {
            if robot.is_none_or(|n| r.id.0 == n) {
                f(r);
                ids.push(r.id);
            }
        }
        if ids.is_empty() {
            Err(SkipReason::NoSuchRobot)
        } else {
            Ok(ids)
        }
    }

    fn kidnap(
        &mut self,
        id: RobotId,
        distance: f64,
        direction_deg: Option<f64>,
    ) -> Result<FaultEffect, SkipReason> {
        let Some(i) = self.index(id) else {
            return Err(SkipReason::NoSuchRobot);
        };
        let from = self.robots[i].pose;
        for attempt in 0..KIDNAP_ATTEMPTS {
            let rng = &mut self.fault_rng;
            let angle = match direction_deg {
                Some(d) => d.to_radians(),
                None => TAU * rng::unit(rng),
            };
            let d = if attempt < KIDNAP_ATTEMPTS / 2 {
                distance
            } else {
                distance * (0.5 + 0.5 * rng::unit(rng))
            };
            let heading = if attempt % 2 == 0 {
                from.heading
            } else {
                TAU * rng::unit(rng) - PI
            };
            let to = Pose::new(from.x + d * angle.cos(), from.y + d * angle.sin(), heading);
            if self.is_free(to, KIDNAP_CLEARANCE, Some(id)) {
                self.teleport(i, to);
                return Ok(FaultEffect::Kidnapped {
                    robot: id,
                    from,
                    to,
                    distance: d,
                });
            }
        }
        Err(SkipReason::NoFreePose {
            robot: id,
            distance,
        })
    }

    /// Moves robot `i` to `pose` without telling its controller.
    fn teleport(&mut self, i: usize, pose: Pose) {
        let r = &mut self.robots[i];
        self.physics.set_pose(r.body, pose);
        r.pose = pose;
        r.tracks = Default::default();
        r.bump = None;
        // The stroke up to where it was lifted is drawn; nothing sweeps the jump.
        r.rig.flush(&mut self.rasters[r.raster]);
        r.rig.reset_path();
        r.stuck.reset();
        self.sweep(i, true);
    }

    fn erase(
        &mut self,
        count: u32,
        width: f64,
        height: f64,
        over: EraseOver,
    ) -> Result<FaultEffect, SkipReason> {
        let time = self.time();
        let candidates: Vec<usize> = {
            let cov = &self.coverage;
            (0..cov.len())
                .filter(|&p| {
                    cov.coverable()[p]
                        && match over {
                            EraseOver::Covered => cov.visited_in_current(p),
                            EraseOver::Anywhere => true,
                        }
                })
                .collect()
        };
        if candidates.is_empty() {
            return Err(SkipReason::NothingToErase);
        }
        // `count` is bounded by the fault's check (`fault::MAX_ERASE_SHEETS`).
        let mut sheets = Vec::with_capacity(count as usize);
        for _ in 0..count {
            let rng = &mut self.fault_rng;
            let p = candidates[rng::below(rng, candidates.len() as u32) as usize];
            let angle = PI * rng::unit(rng);
            let c = self.scenario.world().patches().centre(p);
            sheets.push(Pose::new(c.x, c.y, angle));
        }
        let group = self.erased.open(time);
        let coverable = self.coverage.coverable();
        for s in &sheets {
            let rect = WorldRect {
                center: [s.x as f32, s.y as f32],
                size: [width as f32, height as f32],
                angle: s.heading as f32,
            };
            for raster in &mut self.rasters {
                raster.erase_rect(&rect);
            }
            let erased = &mut self.erased;
            self.scenario
                .world()
                .patches()
                .for_each_under(s, 0.5 * width, 0.5 * height, |p| {
                    if coverable[p] {
                        erased.mark(p, group);
                    }
                });
        }
        // A robot standing on an erased patch sweeps it at the next step.
        self.full_sweep = true;
        Ok(FaultEffect::Erased {
            sheets,
            width,
            height,
        })
    }
}
