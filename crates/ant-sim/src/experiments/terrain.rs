//! What `saturation` and `cleaning` share: the paper's obstacle-free 10 x 10 m terrain of
//! section VII (the small arena in `--quick`), one robot covering it again and again, and
//! the measures both report of such a long run — how saturated the terrain got, and
//! whether the robot got stuck.

use crate::world::World;

use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup};
use super::report::{Check, Estimate, Row};
use super::{Context, ExperimentError};

/// The paper's terrain.
pub const WORLD: &str = "terrain-10x10";

/// The small world of `--quick`.
pub const QUICK_WORLD: &str = "arena-2x2.5";

/// Trials per part in `--quick`.
pub const QUICK_TRIALS: u64 = 4;

/// Simulated time cap per trial in `--quick`, seconds: about 15 first cover times of the
/// arena.
pub const QUICK_MAX_TIME: f64 = 4000.0;

/// The bundled world's name for `ctx` (the terrain, or the arena in `--quick`).
pub fn world_name(ctx: &Context) -> &'static str {
    if ctx.quick { QUICK_WORLD } else { WORLD }
}

/// What the runs cover, for titles and captions.
pub fn described(ctx: &Context) -> &'static str {
    if ctx.quick {
        "2 x 2.5 m arena (quick)"
    } else {
        "10 x 10 m terrain"
    }
}

/// Edge of the squares the stuck summary counts places in for the rooms of a few metres
/// (the arenas, the L and U rooms, the offices), metres.
pub const SMALL_ROOM_SQUARE: f64 = 0.5;

/// Edge of the squares the stuck summary counts places in for `ctx`, metres: a fifth of
/// the world's side (the arena's 2.5 m, the terrain's 10 m, rounded down).
pub fn stuck_square(ctx: &Context) -> f64 {
    if ctx.quick { 0.5 } else { 2.0 }
}

/// A long run of the world for `ctx`, with the robot's cleaning areas on or off, until
/// `coverages` coverages or `max_time` seconds.
pub fn setup(
    ctx: &Context,
    cleaning: bool,
    coverages: usize,
    max_time: f64,
) -> Result<PhysicsSetup, ExperimentError> {
    let name = world_name(ctx);
    let mut spec = ctx.simulated_pebbles_world(name)?.spec().clone();
    spec.trail.cleaning.enabled = cleaning;
    let origin = if cleaning {
        format!("{name} with cleaning")
    } else {
        name.to_string()
    };
    Ok(PhysicsSetup {
        world: World::from_spec(spec, &origin)?,
        coverages,
        max_time,
        sample: None,
        stop_when: None,
    })
}

/// The share of the terrain that reads as trail at the end of each trial of `part`, %.
pub fn trail_share(part: &PhysicsPart) -> Option<Estimate> {
    let shares: Vec<f64> = part.trials.iter().map(|t| 100.0 * t.trail_share).collect();
    bootstrap::mean(&shares, "%")
}

/// The row of [`trail_share`] for `part`, labelled `what`.
pub fn trail_share_row(part: &PhysicsPart, what: &str, paper: &str) -> Row {
    Row {
        quantity: format!("terrain that reads as trail at the end, {what}"),
        paper: paper.into(),
        paper_value: None,
        measured: trail_share(part),
    }
}

/// The row "trials in which the robot got stuck" of `part`.
pub fn stuck_row(part: &PhysicsPart) -> Row {
    Row {
        quantity: "trials in which the robot got stuck".into(),
        paper: "none".into(),
        paper_value: Some(0.0),
        measured: bootstrap::proportion(part.trials_with_stuck(), part.trials.len()),
    }
}

/// The check "no trial with a robot stuck" over `parts` (the paper's robots never got
/// stuck, section VIII), each part's count in the detail; not evaluated without a trial.
pub fn no_stuck_check(parts: &[&PhysicsPart]) -> Check {
    let n: usize = parts.iter().map(|p| p.trials.len()).sum();
    let with: usize = parts.iter().map(|p| p.trials_with_stuck()).sum();
    Check::on(
        "no trial with a robot stuck",
        (n > 0).then_some(with),
        |&k| k == 0,
        |&k| {
            let each: Vec<String> = parts
                .iter()
                .map(|p| {
                    format!(
                        "{}: {} of {}",
                        p.label,
                        p.trials_with_stuck(),
                        p.trials.len()
                    )
                })
                .collect();
            format!("{k} of {n} trials had a stuck robot ({})", each.join("; "))
        },
    )
}

/// The stuck episodes of `part` in one note, instead of one line each: how many, in how
/// many trials, their total and longest time flagged stuck, how many lasted to the end,
/// and where (the `square`-metre squares holding most of them, and the longest one's
/// place); `None` without any.
pub fn stuck_summary(part: &PhysicsPart, square: f64) -> Option<String> {
    let episodes: Vec<(usize, &super::physics_part::StuckEpisode, f64)> = part
        .trials
        .iter()
        .enumerate()
        .flat_map(|(i, t)| t.stuck.0.iter().map(move |e| (i, e, t.stuck_for(e))))
        .collect();
    // The first of the longest, in trial order.
    let &(longest_trial, longest, longest_for) =
        episodes.iter().rev().max_by(|a, b| a.2.total_cmp(&b.2))?;
    let total: f64 = episodes.iter().map(|e| e.2).sum();
    let trials = part.trials_with_stuck();
    let open = episodes.iter().filter(|e| e.1.until.is_none()).count();
    let mut counts: std::collections::BTreeMap<(i64, i64), usize> = Default::default();
    for (_, e, _) in &episodes {
        let key = (
            (e.at[0] / square).floor() as i64,
            (e.at[1] / square).floor() as i64,
        );
        *counts.entry(key).or_default() += 1;
    }
    let mut top: Vec<((i64, i64), usize)> = counts.into_iter().collect();
    top.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let places: Vec<String> = top
        .iter()
        .take(STUCK_PLACES)
        .map(|&((x, y), k)| {
            format!(
                "x {:.2}-{:.2} m, y {:.2}-{:.2} m: {k}",
                x as f64 * square,
                (x + 1) as f64 * square,
                y as f64 * square,
                (y + 1) as f64 * square
            )
        })
        .collect();
    Some(format!(
        "Stuck episodes ({}): {} in {} of {} trials, {:.0} s flagged stuck in all, the \
         longest {:.0} s (trial {}, robot {} at ({:.2}, {:.2}) m from {:.0} s{}), {} still \
         stuck at the end; most in {}.",
        part.label,
        episodes.len(),
        trials,
        part.trials.len(),
        total,
        longest_for,
        longest_trial + 1,
        longest.robot,
        longest.at[0],
        longest.at[1],
        longest.since,
        if longest.until.is_none() {
            ", to the end"
        } else {
            ""
        },
        open,
        places.join("; ")
    ))
}

/// How many of the squares holding most stuck episodes [`stuck_summary`] names.
const STUCK_PLACES: usize = 3;

/// `e` with value and interval multiplied by 100 (a share as a percentage).
pub fn percent(e: &Estimate) -> Estimate {
    Estimate {
        value: e.value * 100.0,
        ci95: [e.ci95[0] * 100.0, e.ci95[1] * 100.0],
        unit: "%".to_string(),
        ..e.clone()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::experiments::physics_part::{PhysicsTrial, StuckLog};
    use crate::sim::{Event, EventKind, RobotId};

    /// A trial of `end` seconds with robots stuck at `(time, robot, x, y)` and moving off
    /// again at `(time, robot)`.
    pub(crate) fn trial(
        stuck: &[(f64, u32, f64, f64)],
        unstuck: &[(f64, u32)],
        end: f64,
    ) -> PhysicsTrial {
        let mut events: Vec<Event> = stuck
            .iter()
            .map(|&(time, robot, x, y)| Event {
                step: 0,
                time,
                kind: EventKind::Stuck {
                    robot: RobotId(robot),
                    at: [x, y],
                },
            })
            .chain(unstuck.iter().map(|&(time, robot)| Event {
                step: 0,
                time,
                kind: EventKind::Unstuck {
                    robot: RobotId(robot),
                },
            }))
            .collect();
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        PhysicsTrial {
            cover_times: Vec::new(),
            fraction: Vec::new(),
            stuck: StuckLog::of(&events),
            events,
            final_fraction: 0.0,
            end_time: end,
            last_progress: 0.0,
            stalled: false,
            tail_start: Vec::new(),
            tail_patches: Vec::new(),
            uncovered: Vec::new(),
            trail_share: 0.0,
            uncovered_trail_share: 0.0,
        }
    }

    pub(crate) fn part(label: &str, trials: Vec<PhysicsTrial>) -> PhysicsPart {
        PhysicsPart {
            label: label.into(),
            planned: trials.len() as u64,
            trials,
            sample: None,
        }
    }

    #[test]
    fn the_stuck_summary_counts_totals_and_places_episodes() {
        let p = part(
            "p",
            vec![
                trial(
                    &[(100.0, 0, 0.3, 1.1), (500.0, 0, 0.2, 1.3)],
                    &[(160.0, 0)],
                    1000.0,
                ),
                trial(&[], &[], 1000.0),
                trial(&[(900.0, 2, 1.7, 0.4)], &[(950.0, 2)], 1000.0),
            ],
        );
        let s = stuck_summary(&p, 0.5).unwrap();
        // 60 + 500 (to the end) + 50 s; the longest is trial 1's second episode.
        assert!(
            s.starts_with(
                "Stuck episodes (p): 3 in 2 of 3 trials, 610 s flagged stuck in all, the longest \
                 500 s (trial 1, robot 0 at (0.20, 1.30) m from 500 s, to the end), 1 still stuck \
                 at the end; most in x 0.00-0.50 m, y 1.00-1.50 m: 2; x 1.50-2.00 m, y 0.00-0.50 m: 1."
            ),
            "{s}"
        );
        assert_eq!(
            stuck_summary(&part("q", vec![trial(&[], &[], 10.0)]), 0.5),
            None
        );
    }

    #[test]
    fn the_stuck_check_fails_on_any_stuck_trial_and_needs_a_trial() {
        let clean = part("a", vec![trial(&[], &[], 10.0); 3]);
        let stuck = part("b", vec![trial(&[(5.0, 1, 0.0, 0.0)], &[], 10.0)]);
        let c = no_stuck_check(&[&clean]);
        assert_eq!(c.passed(), Some(true));
        let c = no_stuck_check(&[&clean, &stuck]);
        assert_eq!(c.passed(), Some(false));
        assert_eq!(
            c.detail,
            "1 of 4 trials had a stuck robot (a: 0 of 3; b: 1 of 1)"
        );
        assert_eq!(no_stuck_check(&[&part("e", Vec::new())]).passed(), None);
    }
}
