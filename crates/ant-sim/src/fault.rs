//! Runtime faults (paper section VI-B): a robot moved without its knowledge, trails
//! erased under sheets of paper, a faint pen, a robot that stops, noisy and lossy
//! sensors — scheduled by the world file (`[[faults]]`, [`FaultSpec`]) at a simulated
//! time or a covered fraction, or injected and scheduled by a
//! [`Command`](crate::command::Command). This module holds the schedule, the range checks
//! and what a fault did ([`FaultEffect`]); the simulation applies them
//! (`crate::sim`'s `faults.rs`).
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
//!   [`EventKind::ErasedRecovered`](crate::sim::EventKind::ErasedRecovered) reports when every coverable patch under the sheets has
//!   been swept again (the paper's "covered the three areas again only 103 seconds
//!   later").
//! - **Faint pen**: the pen's ink level drops to `ink`.
//! - **Fail**: the robot stops for good (its tracks stop; it still blocks others).
//! - **Sensor noise**: the IR ranging noise grows to `hypot(robot.ir.noise_std, sigma)`,
//!   and each IR reading and each sensing proximeter is lost with the combined dropout.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::field::{self, FieldError};
use crate::geometry::Pose;
use crate::robot::RobotId;
use crate::schema::{FaultSpec, TriggerSpec};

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

impl FaultSchedule {
    /// Removes and returns, in schedule order, every fault whose trigger has come.
    pub fn take_due(
        &mut self,
        time: f64,
        completed: usize,
        covered_fraction: f64,
    ) -> Vec<FaultSpec> {
        let mut due = Vec::new();
        self.pending.retain(|f| {
            let now = is_due(trigger(f), time, completed, covered_fraction);
            if now {
                due.push(f.clone());
            }
            !now
        });
        due
    }
}

/// The robot a fault names, if any.
pub fn named_robot(fault: &FaultSpec) -> Option<u32> {
    match fault {
        FaultSpec::Kidnap { robot, .. } | FaultSpec::Fail { robot, .. } => Some(*robot),
        FaultSpec::FaintPen { robot, .. } | FaultSpec::SensorNoise { robot, .. } => *robot,
        FaultSpec::Erase { .. } => None,
    }
}

/// Most sheets one erase fault may lay.
pub const MAX_ERASE_SHEETS: u32 = 1000;

/// Most area one erase fault may wipe, in multiples of the terrain's bounding box: enough
/// to wipe the whole floor several times over, few enough that an erase never takes long.
pub const MAX_ERASE_AREA_FACTOR: f64 = 10.0;

/// The terrain a fault must fit: its bounding box's width and height, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultLimits {
    /// Width of the terrain's bounding box, metres.
    pub width: f64,
    /// Height of the terrain's bounding box, metres.
    pub height: f64,
    /// The trail model the robots carry: a pen-only fault is refused with drops.
    pub trail: crate::trail::TrailKind,
}

impl FaultLimits {
    /// The limits of `terrain`, for robots carrying the `trail` model.
    pub fn of(terrain: &crate::terrain::Terrain, trail: crate::trail::TrailKind) -> Self {
        let b = terrain.bounds();
        Self {
            width: b.max.x - b.min.x,
            height: b.max.y - b.min.y,
            trail,
        }
    }

    fn diagonal(&self) -> f64 {
        self.width.hypot(self.height)
    }
}

/// Checks every field of `fault` (named under `path`, e.g. `faults[2]`) against its range
/// and the terrain; `robot` checks a robot id the fault names (at its path). The world-file
/// loader and run-time commands both call this, so a value has one range whichever way it
/// comes in.
pub fn check(
    fault: &FaultSpec,
    path: &str,
    limits: FaultLimits,
    robot: &dyn Fn(&str, u32) -> Result<(), FieldError>,
) -> Result<(), FieldError> {
    check_trigger(trigger(fault), path)?;
    if let Some(r) = named_robot(fault) {
        robot(&format!("{path}.robot"), r)?;
    }
    match fault {
        FaultSpec::Kidnap {
            distance,
            direction,
            ..
        } => {
            let dp = format!("{path}.distance");
            field::positive(&dp, *distance, "metres")?;
            field::at_most(&dp, *distance, limits.diagonal(), "the terrain's diagonal")?;
            if let Some(d) = direction {
                field::finite(&format!("{path}.direction"), *d)?;
            }
        }
        FaultSpec::Erase {
            count,
            width,
            height,
            ..
        } => check_erase(path, *count, *width, *height, &limits)?,
        FaultSpec::FaintPen { ink, .. } => check_faint_pen(path, *ink, &limits)?,
        FaultSpec::Fail { .. } => {}
        FaultSpec::SensorNoise { sigma, dropout, .. } => {
            check_sensor_noise(path, *sigma, *dropout, &limits)?;
        }
    }
    Ok(())
}

/// The sheets of an erase fault: how many, each side within the terrain, all of them
/// within [`MAX_ERASE_AREA_FACTOR`] times its bounding box.
fn check_erase(
    path: &str,
    count: u32,
    width: f64,
    height: f64,
    limits: &FaultLimits,
) -> Result<(), FieldError> {
    let cp = format!("{path}.count");
    if !(1..=MAX_ERASE_SHEETS).contains(&count) {
        return Err(FieldError::new(
            &cp,
            format!("{cp} = {count} is out of range: expected 1..={MAX_ERASE_SHEETS}"),
        ));
    }
    let wp = format!("{path}.width");
    let hp = format!("{path}.height");
    field::positive(&wp, width, "metres")?;
    field::positive(&hp, height, "metres")?;
    let side = limits.width.max(limits.height);
    field::at_most(&wp, width, side, "the terrain's larger side")?;
    field::at_most(&hp, height, side, "the terrain's larger side")?;
    let area = f64::from(count) * width * height;
    let most = MAX_ERASE_AREA_FACTOR * limits.width * limits.height;
    if area > most {
        return Err(FieldError::new(
            &cp,
            format!(
                "{cp} = {count} sheets of {width} × {height} m cover {} m²: \
                 expected at most {MAX_ERASE_AREA_FACTOR} times the terrain's \
                 bounding box ({most:.1} m²)",
                field::short(area)
            ),
        ));
    }
    Ok(())
}

/// A faint pen: only on the pen trail model, with an ink level in (0, 1].
fn check_faint_pen(path: &str, ink: Option<f64>, limits: &FaultLimits) -> Result<(), FieldError> {
    if limits.trail != crate::trail::TrailKind::Pen {
        return Err(FieldError::new(
            format!("{path}.kind"),
            format!(
                "{path}.kind = \"faint_pen\" needs the pen: this run's trail.kind is \"drops\", whose robots have no pen to run faint (expected trail.kind = \"pen\", or another fault)"
            ),
        ));
    }
    if let Some(ink) = ink {
        let ip = format!("{path}.ink");
        field::finite(&ip, ink)?;
        if !(ink > 0.0 && ink <= 1.0) {
            return Err(FieldError::new(
                &ip,
                format!(
                    "{ip} = {ink} is out of range: expected 0 < ink ≤ 1 (the pen's ink level; 1 = a fresh pen)"
                ),
            ));
        }
    }
    Ok(())
}

/// Sensor noise: a spread within the terrain, a dropout probability, and not both zero.
fn check_sensor_noise(
    path: &str,
    sigma: f64,
    dropout: f64,
    limits: &FaultLimits,
) -> Result<(), FieldError> {
    let sp = format!("{path}.sigma");
    field::non_negative(&sp, sigma, "metres")?;
    field::at_most(&sp, sigma, limits.diagonal(), "the terrain's diagonal")?;
    let dp = format!("{path}.dropout");
    field::finite(&dp, dropout)?;
    if !(0.0..=1.0).contains(&dropout) {
        return Err(FieldError::new(
            &dp,
            format!("{dp} = {dropout} is out of range: expected 0 ≤ dropout ≤ 1"),
        ));
    }
    if sigma == 0.0 && dropout == 0.0 {
        return Err(FieldError::new(
            path,
            format!(
                "{path}: sigma and dropout are both 0, so the fault does nothing: expected sigma > 0 or dropout > 0"
            ),
        ));
    }
    Ok(())
}

/// Checks a trigger: exactly one of `time` and `covered`, each in range.
pub fn check_trigger(at: &TriggerSpec, path: &str) -> Result<(), FieldError> {
    let ap = format!("{path}.at");
    match (at.time, at.covered) {
        (Some(_), Some(_)) => Err(FieldError::new(
            &ap,
            format!("{ap} gives both time and covered: expected exactly one"),
        )),
        (Some(t), None) => {
            field::non_negative(&format!("{ap}.time"), t, "seconds")?;
            if at.coverage.is_some() {
                return Err(FieldError::new(
                    format!("{ap}.coverage"),
                    format!("{ap}.coverage only applies with covered: remove it or use covered"),
                ));
            }
            Ok(())
        }
        (None, Some(f)) => {
            let fp = format!("{ap}.covered");
            field::finite(&fp, f)?;
            if !(f > 0.0 && f <= 1.0) {
                return Err(FieldError::new(
                    &fp,
                    format!("{fp} = {f} is out of range: expected 0 < covered ≤ 1"),
                ));
            }
            if at.coverage == Some(0) {
                return Err(FieldError::new(
                    format!("{ap}.coverage"),
                    format!(
                        "{ap}.coverage = 0 is out of range: expected ≥ 1 (1 = the first coverage)"
                    ),
                ));
            }
            Ok(())
        }
        (None, None) if at.coverage.is_some() => Err(FieldError::new(
            format!("{ap}.coverage"),
            format!("{ap}.coverage only applies with covered: add covered or remove it"),
        )),
        (None, None) => Ok(()), // at time 0
    }
}

/// What an applied fault did: the data behind its event, rendered as prose only when
/// printed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "effect", rename_all = "snake_case")]
pub enum FaultEffect {
    /// A robot was lifted to another pose.
    Kidnapped {
        /// Which robot.
        robot: RobotId,
        /// Where it was.
        from: Pose,
        /// Where it was put.
        to: Pose,
        /// How far it moved, metres.
        distance: f64,
    },
    /// Sheets wiped the trails beneath them.
    Erased {
        /// Each sheet's centre and angle (radians).
        sheets: Vec<Pose>,
        /// Sheet width, metres.
        width: f64,
        /// Sheet height, metres.
        height: f64,
    },
    /// Pens' ink level changed.
    Ink {
        /// Which robots.
        robots: Vec<RobotId>,
        /// The new ink level.
        ink: f64,
    },
    /// Robots stopped for good.
    Failed {
        /// Which robots.
        robots: Vec<RobotId>,
    },
    /// Sensors got noisier and lossier.
    Noise {
        /// Which robots.
        robots: Vec<RobotId>,
        /// Added IR noise, metres.
        sigma: f64,
        /// Added dropout probability.
        dropout: f64,
    },
}

fn which(robots: &[RobotId]) -> String {
    match robots {
        [one] => format!("robot {}", one.0),
        _ => format!("{} robots", robots.len()),
    }
}

impl std::fmt::Display for FaultEffect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Kidnapped {
                robot,
                to,
                distance,
                ..
            } => write!(
                f,
                "robot {} moved {distance:.2} m to ({:.2}, {:.2})",
                robot.0, to.x, to.y
            ),
            Self::Erased {
                sheets,
                width,
                height,
            } => {
                let at: Vec<String> = sheets
                    .iter()
                    .map(|s| format!("({:.2}, {:.2})", s.x, s.y))
                    .collect();
                write!(
                    f,
                    "{} sheets of {width} × {height} m erased at {}",
                    sheets.len(),
                    at.join(", ")
                )
            }
            Self::Ink { robots, ink } => write!(f, "ink level {ink} for {}", which(robots)),
            Self::Failed { robots } => write!(f, "{} stopped", which(robots)),
            Self::Noise {
                robots,
                sigma,
                dropout,
            } => write!(
                f,
                "IR noise +{sigma} m, dropout {dropout} for {}",
                which(robots)
            ),
        }
    }
}

/// Why a fault could not be applied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum SkipReason {
    /// The robot it names is not (or no longer) in the run.
    NoSuchRobot,
    /// No free pose about `distance` from the robot.
    NoFreePose {
        /// Which robot.
        robot: RobotId,
        /// The distance asked for, metres.
        distance: f64,
    },
    /// Nothing coverable to lay a sheet over.
    NothingToErase,
    /// A faint-pen fault where the robots carry drops, not a pen.
    NoPen,
}

impl std::fmt::Display for SkipReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoSuchRobot => write!(f, "the robot it names is not in the run"),
            Self::NoFreePose { robot, distance } => write!(
                f,
                "no free pose about {distance} m from robot {} after {KIDNAP_ATTEMPTS} draws",
                robot.0
            ),
            Self::NothingToErase => write!(f, "no coverable patch to erase over"),
            Self::NoPen => write!(f, "the robots carry drops (trail.kind = \"drops\"), no pen"),
        }
    }
}

/// Patches erased by erase faults that have not been swept since.
#[derive(Debug, Clone)]
pub struct ErasedPatches {
    /// Per patch: the group (1-based) waiting for it, 0 for none.
    owner: Vec<u32>,
    /// Per group: erase time and patches still waiting.
    groups: Vec<(f64, u32)>,
    /// Groups whose last patch was just swept, oldest first.
    recovered: VecDeque<f64>,
}

impl ErasedPatches {
    /// Nothing erased, over `patches` patches.
    pub fn new(patches: usize) -> Self {
        Self {
            owner: vec![0; patches],
            groups: Vec::new(),
            recovered: VecDeque::new(),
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
            self.recovered.push_back(g.0);
        }
    }

    /// Patch `p` was swept.
    #[inline]
    pub fn visit(&mut self, p: usize) {
        // Without any erase every owner is 0: skip the load, a cache miss on a large floor.
        if self.groups.is_empty() {
            return;
        }
        let g = self.owner[p];
        if g != 0 {
            self.owner[p] = 0;
            self.release(g);
        }
    }

    /// The erase time of a group that has just been fully swept again, if any.
    pub fn take_recovered(&mut self) -> Option<f64> {
        self.recovered.pop_front()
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
