//! `kidnap` (paper VI-B2): Pebbles is moved twice "by a couple of meters in a random
//! direction" in the middle of a run without being told. The paper's run took 385 s
//! instead of 320 s, "but the difference is not significant".

use crate::schema::DEFAULT_KIDNAP_DISTANCE;
use crate::schema::{FaultSpec, TriggerSpec};

use super::arena::{self, Comparison, MAX_TIME, PAPER_REGULAR, WORLD};
use super::physics_part::PhysicsPart;
use super::report::{Check, Parameter, Reference, Report, Verdict};
use super::{Context, ExperimentError, spec};

/// The paper's first cover time with two kidnaps, seconds.
pub const PAPER_KIDNAP: f64 = 385.0;

/// When the robot is moved: at these covered fractions of the first coverage. The paper
/// says only "in the middle of a run"; a third and two thirds of the way split it evenly
/// and do not depend on how fast our robot is.
pub const AT_COVERED: [f64; 2] = [1.0 / 3.0, 2.0 / 3.0];

/// Largest slowdown still called "small": the paper's kidnapped run was 1.2x its regular
/// one and called the difference not significant; half as slow again is clearly more.
pub const SMALL_SLOWDOWN: f64 = 1.5;

/// Most kidnaps that may be skipped (for want of a free pose) with the claim still tested:
/// a tenth of those scheduled. Past it the kidnapped runs are mostly undisturbed ones, and
/// a check that they cope would pass on nothing.
pub const MAX_SKIPPED_SHARE: f64 = 0.1;

/// Kidnaps skipped in `part`'s trials, and kidnaps scheduled ([`AT_COVERED`] per trial).
pub(super) fn skipped_kidnaps(part: &PhysicsPart) -> (usize, usize) {
    let skipped = part
        .trials
        .iter()
        .flat_map(|t| &t.events)
        .filter(|e| {
            matches!(
                &e.kind,
                crate::sim::EventKind::FaultSkipped {
                    fault: FaultSpec::Kidnap { .. },
                    ..
                }
            )
        })
        .count();
    (skipped, AT_COVERED.len() * part.trials.len())
}

/// `check` failed if more than [`MAX_SKIPPED_SHARE`] of the `scheduled` kidnaps were
/// skipped (too few happened to test it); its detail says how many were.
pub(super) fn unless_skipped(mut check: Check, skipped: usize, scheduled: usize) -> Check {
    let too_many = skipped as f64 > MAX_SKIPPED_SHARE * scheduled as f64;
    check.detail += &format!(
        "; {skipped} of {scheduled} kidnaps skipped{}",
        if too_many {
            format!(
                ", more than {:.0} %: too few kidnaps to test the claim",
                100.0 * MAX_SKIPPED_SHARE
            )
        } else {
            String::new()
        }
    );
    if too_many {
        check.verdict = Verdict::Fail;
    }
    check
}

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("kidnap")?;
    let cmp = Comparison::run(ctx, "kidnapped twice", add_kidnaps, 1, MAX_TIME)?;
    let slowdown = cmp.slowdown(ctx.seed);
    let (skipped, scheduled) = skipped_kidnaps(&cmp.variant);
    let mut r = cmp.report(
        spec,
        ctx,
        "Kidnapped twice: cover time of the 2 x 2.5 m arena",
        &format!("moved {DEFAULT_KIDNAP_DISTANCE} m in a random direction at 1/3 and 2/3 covered"),
        vec![
            Reference::vertical(PAPER_REGULAR, "paper: regular 320 s"),
            Reference::vertical(PAPER_KIDNAP, "paper: kidnapped 385 s"),
        ],
    );
    r.parameters = parameters();
    r.rows = cmp.rows(ctx.seed, PAPER_KIDNAP, MAX_TIME);
    r.checks = vec![
        cmp.completes("copes: every kidnapped trial completes the first coverage"),
        arena::band_check(
            &format!(
                "the difference is small: kidnapped / regular median's 95 % CI below \
                 {SMALL_SLOWDOWN}x"
            ),
            slowdown.as_ref(),
            [0.0, SMALL_SLOWDOWN],
            "x",
        ),
    ];
    r.checks
        .extend(cmp.magnitude_checks(ctx.seed, PAPER_KIDNAP));
    r.checks = r
        .checks
        .into_iter()
        .map(|c| unless_skipped(c, skipped, scheduled))
        .collect();
    let missing = std::mem::take(&mut r.missing);
    r.set_missing(missing);
    r.notes = vec![
        "A kidnap lifts the body to a free pose the given distance away, keeping the heading \
         if the body fits so; its controller, pen and proximeters are not told and do not \
         sweep the jump (ant_sim::fault). Where no pose that far fits in the small arena, \
         half the distance is tried; if nothing fits the move is skipped and counted."
            .to_string(),
        format!(
            "Kidnaps skipped for want of a free pose: {skipped} of {scheduled}; every check \
             fails if more than {:.0} % are.",
            100.0 * MAX_SKIPPED_SHARE
        ),
    ];
    Ok(r)
}

fn parameters() -> Vec<Parameter> {
    vec![
        Parameter::new("world", WORLD, "the paper's arena (VI-A)"),
        Parameter::new(
            "distance",
            format!("{DEFAULT_KIDNAP_DISTANCE} m, random direction"),
            "paper: \"a couple of meters in a random direction\"",
        ),
        Parameter::new(
            "at",
            "1/3 and 2/3 of the first coverage covered",
            "paper: \"in the middle of a run\"",
        ),
        Parameter::new(
            "small_slowdown",
            format!("{SMALL_SLOWDOWN}x"),
            "the paper's 1.2x was not significant",
        ),
    ]
}

/// Kidnaps robot 0 of `w` at each of [`AT_COVERED`] of its first coverage.
pub(super) fn add_kidnaps(w: &mut crate::world::WorldSpec) {
    for f in AT_COVERED {
        w.faults.push(FaultSpec::Kidnap {
            at: TriggerSpec {
                time: None,
                covered: Some(f),
                coverage: Some(1),
            },
            robot: 0,
            distance: DEFAULT_KIDNAP_DISTANCE,
            direction: None,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::physics_part::PhysicsTrial;

    #[test]
    fn kidnap_checks_fail_when_too_many_kidnaps_were_skipped() {
        let passing = || Check::on("copes", Some(0), |&k| k == 0, |k| format!("{k} did not"));
        // 2 of 20 skipped: a tenth, still tested.
        let c = unless_skipped(passing(), 2, 20);
        assert_eq!(c.verdict, Verdict::Pass);
        assert!(
            c.detail.ends_with("; 2 of 20 kidnaps skipped"),
            "{}",
            c.detail
        );
        // 3 of 20: too few kidnaps happened for the claim to be tested.
        let c = unless_skipped(passing(), 3, 20);
        assert_eq!(c.verdict, Verdict::Fail);
        assert!(
            c.detail.contains("too few kidnaps to test the claim"),
            "{}",
            c.detail
        );
        // Every kidnap skipped fails even a check that was not decided.
        let undecided = Check::on("small", None::<f64>, |_| true, |_| String::new());
        assert_eq!(unless_skipped(undecided, 8, 8).verdict, Verdict::Fail);
    }

    #[test]
    fn skipped_kidnaps_are_counted_from_the_events() {
        let kidnap = FaultSpec::Kidnap {
            at: TriggerSpec::default(),
            robot: 0,
            distance: 2.0,
            direction: None,
        };
        let event = |kind| crate::sim::Event {
            step: 0,
            time: 1.0,
            kind,
        };
        let skipped = |fault: &FaultSpec| {
            event(crate::sim::EventKind::FaultSkipped {
                fault: fault.clone(),
                reason: crate::fault::SkipReason::NoSuchRobot,
            })
        };
        let faint = FaultSpec::FaintPen {
            at: TriggerSpec::default(),
            robot: None,
            ink: None,
        };
        let trial = |events| PhysicsTrial {
            cover_times: vec![],
            fraction: vec![],
            stuck: crate::experiments::physics_part::StuckLog::default(),
            events,
            final_fraction: 0.0,
            end_time: 1.0,
            last_progress: 0.0,
            stalled: false,
            tail_start: vec![],
            tail_patches: vec![],
            uncovered: vec![],
            trail_share: 0.0,
            uncovered_trail_share: 0.0,
        };
        let part = PhysicsPart {
            label: "k".into(),
            planned: 3,
            trials: vec![
                trial(vec![skipped(&kidnap), skipped(&kidnap)]),
                trial(vec![skipped(&faint)]),
                trial(vec![]),
            ],
            sample: None,
        };
        // Two kidnaps skipped of six scheduled; the skipped faint pen is not a kidnap.
        assert_eq!(skipped_kidnaps(&part), (2, 6));
    }
}
