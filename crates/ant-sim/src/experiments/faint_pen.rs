//! `faint-pen` (paper VI-B1): a nearly exhausted pen lays faint, uneven trails. The
//! paper's Pebbles still covered the arena, in 573 s instead of 320 s, "since the
//! intensity of the trails adds up over time".

use crate::schema::{FaultSpec, TriggerSpec};

use super::arena::{self, Comparison, MAX_TIME, PAPER_REGULAR, WORLD};
use super::report::{Parameter, Reference, Report};
use super::{Context, ExperimentError, spec};

/// The paper's first cover time with the faint pen, seconds.
pub const PAPER_FAINT: f64 = 573.0;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("faint-pen")?;
    let cmp = Comparison::run(
        ctx,
        "faint pen",
        |w| {
            // From the start, every robot, the trail model's faint ink level.
            w.faults.push(FaultSpec::FaintPen {
                at: TriggerSpec {
                    time: Some(0.0),
                    ..TriggerSpec::default()
                },
                robot: None,
                ink: None,
            })
        },
        1,
        MAX_TIME,
    )?;
    let slowdown = cmp.slowdown(ctx.seed);
    let mut r = cmp.report(
        spec,
        ctx,
        "Faint pen: cover time of the 2 x 2.5 m arena",
        "with a faint pen from the start",
        vec![
            Reference::vertical(PAPER_REGULAR, "paper: regular 320 s"),
            Reference::vertical(PAPER_FAINT, "paper: faint pen 573 s"),
        ],
    );
    r.parameters = parameters();
    r.rows = cmp.rows(ctx.seed, PAPER_FAINT, MAX_TIME);
    r.checks = vec![
        cmp.completes("still covers: every faint-pen trial completes the first coverage"),
        arena::above_check(
            "slower than with the regular pen: faint / regular median's 95 % CI above 1",
            slowdown.as_ref(),
            1.0,
            |e| format!("faint / regular = {e}"),
        ),
    ];
    r.checks.extend(cmp.magnitude_checks(ctx.seed, PAPER_FAINT));
    let missing = std::mem::take(&mut r.missing);
    r.set_missing(missing);
    r.notes = vec![
        "The faint pen is the trail model's: lower ink, pressure that varies with speed and \
         along the line (ant_sim::trail::pen), so trails are faint and uneven as the paper \
         describes. Regular and faint-pen runs use the same trial seeds."
            .to_string(),
    ];
    let paper_ratio = PAPER_FAINT / PAPER_REGULAR;
    if let Some(e) = slowdown
        .as_ref()
        .and_then(|e| e.estimate("x"))
        .filter(|e| e.ci95[1] < paper_ratio)
    {
        r.notes.push(format!(
            "Why {:.2}x and not the paper's {paper_ratio:.2}x: the faint ink level is set by a \
             rule, not fitted to 573 s: one faint pass reads below the proximeters' threshold \
             and two above it (trail.pen.faint_ink_level, worlds/README.md). The paper does \
             not say how faint its pen was; a drier pen that needs more passes before a \
             trail is sensed is slower (`antcov experiment faint-pen --set \
             trail.pen.faint_ink_level=0.2` measures it). Choosing the level to match 573 s \
             would tune the output, so the rule stays.",
            e.value
        ));
    }
    Ok(r)
}

/// The run's inputs as the report lists them: the arena, the ink, when the fault starts.
fn parameters() -> Vec<Parameter> {
    vec![
        Parameter::new("world", WORLD, "the paper's arena (VI-A)"),
        Parameter::new(
            "ink",
            "trail.pen.faint_ink_level of the world",
            "the trail model's calibrated faint level, one place for the number",
        ),
        Parameter::new(
            "fault time",
            "0 s, every robot",
            "the pen was nearly exhausted for the whole run",
        ),
    ]
}
