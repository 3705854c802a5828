//! Runtime faults (paper section VI-B): a robot moved without its knowledge, trails
//! erased under sheets of paper, a faint pen, a robot that stops, noisy and lossy
//! sensors — scheduled by the world file (`[[faults]]`, [`FaultSpec`]) at a simulated
//! time or a covered fraction, or injected through [`Simulation::inject`].
//!
//! Placement draws come from the trial's `Purpose::Faults` stream, in the order the
//! faults fire, so a run with the same seed and schedule is repeated exactly.
//!
//! - **Kidnap**: the robot is lifted to a pose `distance` metres away (in `direction`, or
//!   a uniformly random one) whose body fits clear of walls and robots, in terrain the
//!   body can reach; its heading is kept when the body fits so, else a random one is
//!   tried. Its controller is not told; its pen, proximeters and cleaner do not sweep the
//!   jump. After [`KIDNAP_ATTEMPTS`] failed draws (half of them at up to half the
//!   distance), the fault is skipped with an event.
//! - **Erase**: `count` sheets of `width` × `height` metres, each centred on a random
//!   coverable patch (one visited in the current coverage when `over = "covered"`, the
//!   paper's choice) and turned by a random angle, wipe the trail raster beneath them. An
//!   [`Event::ErasedRecovered`] reports when every coverable patch under the sheets has
//!   been swept again (the paper's "covered the three areas again only 103 seconds
//!   later").
//! - **Faint pen**: the pen's ink level drops to `ink`.
//! - **Fail**: the robot stops for good (its tracks stop; it still blocks others).
//! - **Sensor noise**: the IR ranging noise grows to `hypot(robot.ir.noise_std, sigma)`,
//!   and each IR reading and each sensing proximeter is lost with the combined dropout.

use crate::geometry::Pose;
use crate::sim::{Event, RobotId, SimError, Simulation};
use crate::trail::WorldRect;
use crate::world::schema::{EraseOver, FaultSpec, TriggerSpec};
use ant_core::rng;
use std::f64::consts::{PI, TAU};

/// Draws of a kidnap target before the fault is skipped.
pub const KIDNAP_ATTEMPTS: u32 = 512;

/// Gap a kidnapped robot keeps from walls and other robots, metres.
pub const KIDNAP_CLEARANCE: f64 = 0.02;

/// Faults waiting for their trigger, in schedule order.
#[derive(Debug, Clone, Default)]
pub struct FaultSchedule {
    pending: Vec<FaultSpec>,
}

impl FaultSchedule {
    /// The world file's schedule.
    pub fn new(faults: &[FaultSpec]) -> Self {
        Self {
            pending: faults.to_vec(),
        }
    }

    /// Whether any fault still waits.
    pub fn has_pending(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Adds a fault to wait for its own trigger.
    pub fn schedule(&mut self, fault: FaultSpec) {
        self.pending.push(fault);
    }
}

/// A fault's trigger.
pub fn trigger(fault: &FaultSpec) -> &TriggerSpec {
    match fault {
        FaultSpec::Kidnap { at, .. }
        | FaultSpec::Erase { at, .. }
        | FaultSpec::FaintPen { at, .. }
        | FaultSpec::Fail { at, .. }
        | FaultSpec::SensorNoise { at, .. } => at,
    }
}

/// Whether `at` has come: its time has passed, or the covered fraction of its coverage
/// (1-based, default the first) has reached its fraction, or that coverage is complete.
/// A trigger with neither fires at once.
pub fn is_due(at: &TriggerSpec, time: f64, completed: usize, covered_fraction: f64) -> bool {
    if let Some(t) = at.time {
        return time >= t;
    }
    if let Some(f) = at.covered {
        let c = at.coverage.unwrap_or(1) as usize;
        return completed >= c || (completed + 1 == c && covered_fraction >= f);
    }
    true
}

/// Applies every pending fault whose trigger has come, in schedule order.
pub(crate) fn fire_due(sim: &mut Simulation) {
    let (time, completed, fraction) = (
        sim.time(),
        sim.coverage().completed(),
        sim.coverage().covered_fraction(),
    );
    let schedule = sim.faults_mut();
    let mut due = Vec::new();
    schedule.pending.retain(|f| {
        let now = is_due(trigger(f), time, completed, fraction);
        if now {
            due.push(f.clone());
        }
        !now
    });
    for f in &due {
        apply(sim, f);
    }
}

/// The robot a fault names, if any.
fn named_robot(fault: &FaultSpec) -> Option<u32> {
    match fault {
        FaultSpec::Kidnap { robot, .. } | FaultSpec::Fail { robot, .. } => Some(*robot),
        FaultSpec::FaintPen { robot, .. } | FaultSpec::SensorNoise { robot, .. } => *robot,
        FaultSpec::Erase { .. } => None,
    }
}

/// `Err(UnknownRobot)` if `fault` names a robot that is not in the run.
pub(crate) fn check_robot(sim: &Simulation, fault: &FaultSpec) -> Result<(), SimError> {
    match named_robot(fault) {
        Some(n) if sim.robot_index(RobotId(n)).is_none() => Err(SimError::UnknownRobot(n)),
        _ => Ok(()),
    }
}

/// The indices of the robots `robot` selects (`None` = all).
fn selected(sim: &Simulation, robot: Option<u32>) -> Vec<usize> {
    match robot {
        Some(n) => sim.robot_index(RobotId(n)).into_iter().collect(),
        None => (0..sim.robot_slots()).collect(),
    }
}

/// Applies `fault` now and records what it did as an event.
pub(crate) fn apply(sim: &mut Simulation, fault: &FaultSpec) {
    let time = sim.time();
    let outcome = match fault {
        FaultSpec::Kidnap {
            robot,
            distance,
            direction,
            ..
        } => kidnap(sim, RobotId(*robot), *distance, *direction),
        FaultSpec::Erase {
            count,
            width,
            height,
            over,
            ..
        } => erase(sim, *count, *width, *height, *over),
        FaultSpec::FaintPen { robot, ink, .. } => {
            // Omitted: the trail model's own faint level, so one number describes "faint".
            let ink = ink.unwrap_or(f64::from(sim.models().trail.pen.faint_ink_level));
            let which = selected(sim, *robot);
            for &i in &which {
                sim.set_ink(i, ink);
            }
            nonempty(
                &which,
                format!("ink level {ink} for {}", robots(sim, &which)),
            )
        }
        FaultSpec::Fail { robot, .. } => {
            let which = selected(sim, Some(*robot));
            for &i in &which {
                sim.fail_robot(i);
            }
            nonempty(&which, format!("{} stopped", robots(sim, &which)))
        }
        FaultSpec::SensorNoise {
            robot,
            sigma,
            dropout,
            ..
        } => {
            let which = selected(sim, *robot);
            for &i in &which {
                sim.set_sensor_noise(i, *sigma, *dropout);
            }
            nonempty(
                &which,
                format!(
                    "IR noise +{sigma} m, dropout {dropout} for {}",
                    robots(sim, &which)
                ),
            )
        }
    };
    sim.push_event(match outcome {
        Ok(detail) => Event::Fault {
            time,
            fault: fault.clone(),
            detail,
        },
        Err(reason) => Event::FaultSkipped {
            time,
            fault: fault.clone(),
            reason,
        },
    });
}

fn nonempty(which: &[usize], detail: String) -> Result<String, String> {
    if which.is_empty() {
        Err("the robot it names is not in the run".to_owned())
    } else {
        Ok(detail)
    }
}

fn robots(sim: &Simulation, which: &[usize]) -> String {
    if which.len() == 1 {
        format!("robot {}", sim.robot_id_at(which[0]).0)
    } else {
        format!("{} robots", which.len())
    }
}

fn kidnap(
    sim: &mut Simulation,
    id: RobotId,
    distance: f64,
    direction_deg: Option<f64>,
) -> Result<String, String> {
    let Some(i) = sim.robot_index(id) else {
        return Err("the robot it names is not in the run".to_owned());
    };
    let Some(from) = sim.pose(id) else {
        return Err("the robot it names is not in the run".to_owned());
    };
    for attempt in 0..KIDNAP_ATTEMPTS {
        let rng = sim.fault_rng();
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
        if sim.is_free(to, KIDNAP_CLEARANCE, Some(id)) {
            sim.teleport(i, to);
            return Ok(format!(
                "robot {} moved {:.2} m to ({:.2}, {:.2})",
                id.0, d, to.x, to.y
            ));
        }
    }
    Err(format!(
        "no free pose about {distance} m from robot {} after {KIDNAP_ATTEMPTS} draws",
        id.0
    ))
}

fn erase(
    sim: &mut Simulation,
    count: u32,
    width: f64,
    height: f64,
    over: EraseOver,
) -> Result<String, String> {
    let time = sim.time();
    let candidates: Vec<usize> = {
        let cov = sim.coverage();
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
        return Err("no coverable patch to erase over".to_owned());
    }
    let mut sheets = Vec::with_capacity(count as usize);
    for _ in 0..count {
        let rng = sim.fault_rng();
        let p = candidates[rng::below(rng, candidates.len() as u32) as usize];
        let angle = PI * rng::unit(rng);
        let c = sim.world().patches().centre(p);
        sheets.push(Pose::new(c.x, c.y, angle));
    }
    let group = sim.erased.open(time);
    for s in &sheets {
        let rect = WorldRect {
            center: [s.x as f32, s.y as f32],
            size: [width as f32, height as f32],
            angle: s.heading as f32,
        };
        for raster in sim.rasters_mut() {
            raster.erase_rect(&rect);
        }
        sim.mark_erased(s, 0.5 * width, 0.5 * height, group);
    }
    // A robot standing on an erased patch sweeps it at the next step.
    sim.full_sweep = true;
    let at: Vec<String> = sheets
        .iter()
        .map(|s| format!("({:.2}, {:.2})", s.x, s.y))
        .collect();
    Ok(format!(
        "{count} sheets of {width} × {height} m erased at {}",
        at.join(", ")
    ))
}

/// Patches erased by erase faults that have not been swept since.
#[derive(Debug, Clone)]
pub struct ErasedPatches {
    /// Per patch: the group (1-based) waiting for it, 0 for none.
    owner: Vec<u32>,
    /// Per group: erase time and patches still waiting.
    groups: Vec<(f64, u32)>,
    /// Groups whose last patch was just swept, oldest first.
    recovered: Vec<f64>,
}

impl ErasedPatches {
    /// Nothing erased, over `patches` patches.
    pub fn new(patches: usize) -> Self {
        Self {
            owner: vec![0; patches],
            groups: Vec::new(),
            recovered: Vec::new(),
        }
    }

    /// Starts the group of an erase at `time`; returns its number.
    pub fn open(&mut self, time: f64) -> u32 {
        self.groups.push((time, 0));
        self.groups.len() as u32
    }

    /// Patch `p` was erased by `group`; an older group stops waiting for it.
    pub fn mark(&mut self, p: usize, group: u32) {
        let old = self.owner[p];
        if old == group {
            return;
        }
        if old != 0 {
            self.release(old);
        }
        self.owner[p] = group;
        self.groups[group as usize - 1].1 += 1;
    }

    fn release(&mut self, group: u32) {
        let g = &mut self.groups[group as usize - 1];
        g.1 -= 1;
        if g.1 == 0 {
            self.recovered.push(g.0);
        }
    }

    /// Patch `p` was swept.
    #[inline]
    pub fn visit(&mut self, p: usize) {
        let g = self.owner[p];
        if g != 0 {
            self.owner[p] = 0;
            self.release(g);
        }
    }

    /// The erase time of a group that has just been fully swept again, if any.
    pub fn take_recovered(&mut self) -> Option<f64> {
        if self.recovered.is_empty() {
            None
        } else {
            Some(self.recovered.remove(0))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triggers_fire_by_time_or_by_fraction_of_their_coverage() {
        let t = |time, covered, coverage| TriggerSpec {
            time,
            covered,
            coverage,
        };
        assert!(is_due(&t(None, None, None), 0.0, 0, 0.0));
        assert!(!is_due(&t(Some(10.0), None, None), 9.9, 0, 0.0));
        assert!(is_due(&t(Some(10.0), None, None), 10.0, 0, 0.0));
        let at90 = t(None, Some(0.9), None);
        assert!(!is_due(&at90, 5.0, 0, 0.89));
        assert!(is_due(&at90, 5.0, 0, 0.9));
        // Coverage 1 already done (the fraction restarted): still fires.
        assert!(is_due(&at90, 5.0, 1, 0.1));
        let second = t(None, Some(0.5), Some(2));
        assert!(!is_due(&second, 5.0, 0, 0.95));
        assert!(is_due(&second, 5.0, 1, 0.5));
    }

    #[test]
    fn erased_groups_recover_when_their_last_patch_is_swept() {
        let mut e = ErasedPatches::new(10);
        let g = e.open(3.0);
        for p in [1, 2, 3] {
            e.mark(p, g);
        }
        e.mark(2, g); // twice under one erase counts once
        e.visit(1);
        e.visit(5);
        e.visit(2);
        assert_eq!(e.take_recovered(), None);
        let h = e.open(4.0);
        e.mark(3, h); // the newer erase takes patch 3 over, completing the first
        assert_eq!(e.take_recovered(), Some(3.0));
        e.visit(3);
        assert_eq!(e.take_recovered(), Some(4.0));
        assert_eq!(e.take_recovered(), None);
    }
}
