//! What the paper's arena experiments (VI-A, VI-B) share: the bundled 2 x 2.5 m arena, a
//! variant of it (another controller, a fault schedule), a regular run beside it from the
//! same seeds, and the rows and figure that compare the two first coverages.

use crate::world::{World, WorldSpec};

use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup, Sampling};
use super::report::{Check, Corner, Estimate, Figure, Reference, Report, Row, fmt_ci};
use super::{Context, ExperimentError, Spec};

/// The bundled world of the paper's arena.
pub const WORLD: &str = "arena-2x2.5";

/// The paper's regular first cover time, seconds (VI-A): the reference of every
/// error-condition experiment.
pub const PAPER_REGULAR: f64 = 320.0;

/// Simulated time cap per trial, seconds: over 20 times the paper's slowest first
/// coverage (573 s with the faint pen).
pub const MAX_TIME: f64 = 12_000.0;

/// Covered-fraction samples every second for the first 900 s (Fig. 7's range and more).
pub const SAMPLING: Sampling = Sampling {
    every: 1.0,
    until: 900.0,
};

/// How far a measured mean may lie from the paper's number for the same run and still
/// match it: ±25 %, the band the default robot is calibrated to on the regular 320 s
/// ([`super::regular::CALIBRATION_BAND`]). The paper's times are single runs of one physical
/// robot and ours are means of a model calibrated only to that band, so no closer match
/// can be claimed; a mean outside it is a different magnitude. Fixed before the checks
/// were first run.
pub const MAGNITUDE_TOLERANCE: f64 = super::regular::CALIBRATION_BAND;

/// The check that `e`'s mean lies within [`MAGNITUDE_TOLERANCE`] of the paper's `paper`
/// (in `unit`): `what` names the quantity.
pub fn magnitude_check(what: &str, paper: f64, unit: &str, e: Option<&Estimate>) -> Check {
    let (lo, hi) = (
        paper * (1.0 - MAGNITUDE_TOLERANCE),
        paper * (1.0 + MAGNITUDE_TOLERANCE),
    );
    Check::on(
        &format!(
            "{what}: the paper's {paper}{unit}, mean within ±{:.0} %",
            100.0 * MAGNITUDE_TOLERANCE
        ),
        e,
        |e| lo <= e.value && e.value <= hi,
        |e| {
            format!(
                "{}{unit}, band [{}, {}]{unit}",
                fmt_ci(e),
                super::report::fmt_num(lo),
                super::report::fmt_num(hi)
            )
        },
    )
}

/// Trials per part (regular and variant): physics trials in the arena take a fraction
/// of a second each in a release build.
pub const TRIALS: u64 = 100;

/// Trials per part in `--quick`.
pub const QUICK_TRIALS: u64 = 4;

/// The arena (with the `--set` settings) with `change` applied to its spec.
pub fn world(ctx: &Context, change: impl FnOnce(&mut WorldSpec)) -> Result<World, ExperimentError> {
    let base = ctx.world(WORLD)?;
    let mut spec = base.spec().clone();
    change(&mut spec);
    Ok(World::from_spec(spec, &format!("{WORLD} (modified)"))?)
}

/// A regular run and a variant, first coverage, the same trial seeds.
pub struct Comparison {
    /// The unchanged arena.
    pub regular: PhysicsPart,
    /// The arena with the variant's change.
    pub variant: PhysicsPart,
}

impl Comparison {
    /// Runs both parts for `coverages` coverages or `max_time` seconds (`trials` each
    /// unless `--trials`).
    pub fn run(
        ctx: &Context,
        variant_label: &str,
        change: impl FnOnce(&mut WorldSpec),
        coverages: usize,
        max_time: f64,
    ) -> Result<Self, ExperimentError> {
        let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
        let setup = |world| PhysicsSetup {
            world,
            coverages,
            max_time,
            sample: Some(SAMPLING),
            stop_when: None,
        };
        let regular = PhysicsPart::run(ctx, "regular", &setup(ctx.world(WORLD)?), trials)?;
        let variant = PhysicsPart::run(ctx, variant_label, &setup(world(ctx, change)?), trials)?;
        Ok(Self { regular, variant })
    }

    /// Trials planned per part.
    pub fn trials(&self) -> u64 {
        self.regular.planned
    }

    /// The variant's mean first cover time over the regular one's (independent samples:
    /// the same seeds drive different runs once the variant changes anything).
    pub fn slowdown(&self, seed: u64) -> Option<Estimate> {
        bootstrap::ratio_of_means(
            &self.variant.column(1),
            &self.regular.column(1),
            &mut bootstrap::rng(seed, 20),
            "x",
        )
    }

    /// Rows: the variant's and the regular first cover times and their ratio, each beside
    /// the paper's number, and the variant's trials that hit the cap `max_time`.
    pub fn rows(&self, seed: u64, paper_variant: f64, max_time: f64) -> Vec<Row> {
        vec![
            Row {
                quantity: format!("first cover time, {}", self.variant.label),
                paper: format!("{paper_variant} s"),
                paper_value: Some(paper_variant),
                measured: bootstrap::mean(&self.variant.column(1), "s"),
            },
            Row {
                quantity: "first cover time, regular".into(),
                paper: format!("{PAPER_REGULAR} s"),
                paper_value: Some(PAPER_REGULAR),
                measured: bootstrap::mean(&self.regular.column(1), "s"),
            },
            Row {
                quantity: format!("{} / regular", self.variant.label),
                paper: format!("{:.2}x", paper_variant / PAPER_REGULAR),
                paper_value: Some(paper_variant / PAPER_REGULAR),
                measured: self.slowdown(seed),
            },
            Row {
                quantity: format!(
                    "trials not completing coverage 1 in {max_time} s, {}",
                    self.variant.label
                ),
                paper: "none".into(),
                paper_value: Some(0.0),
                measured: bootstrap::proportion(
                    self.variant.not_completed(1),
                    self.variant.trials.len(),
                ),
            },
        ]
    }

    /// A report of experiment `spec` with both covered-fraction curves drawn (legend lower
    /// right, a dashed line at each of `references`), the run's settings and what an
    /// interruption left out. `what` says what the variant is, for the caption.
    pub fn report(
        &self,
        spec: &Spec,
        ctx: &Context,
        title: &str,
        what: &str,
        references: Vec<Reference>,
    ) -> Report {
        let slowdown = self.slowdown(ctx.seed);
        let mut figure = Figure::bands(
            spec.name,
            format!(
                "Covered fraction of the 2 x 2.5 m arena during the first coverage vs time, \
                 regular and {what}, mean over {} trials each with shaded 95 % CI bands; \
                 dashed: the paper's times.{}",
                self.trials(),
                slowdown
                    .as_ref()
                    .map(|r| format!(
                        " The {} runs take {}x as long.",
                        self.variant.label,
                        fmt_ci(r)
                    ))
                    .unwrap_or_default()
            ),
            "time (s)",
            "covered (%)",
        );
        figure.references = references;
        figure.legend = Corner::LowerRight;
        let mut r = Report::new(spec, title.to_string(), ctx.settings(self.trials()), figure);
        r.series = vec![
            self.regular.fraction_series(),
            self.variant.fraction_series(),
        ];
        r.set_missing(self.missing());
        r
    }

    /// The magnitude checks of the variant's first cover time against the paper's
    /// `paper_variant` seconds, and of its ratio to the regular one against the paper's
    /// ratio to 320 s.
    pub fn magnitude_checks(&self, seed: u64, paper_variant: f64) -> Vec<Check> {
        vec![
            magnitude_check(
                &format!("first cover time, {}", self.variant.label),
                paper_variant,
                " s",
                bootstrap::mean(&self.variant.column(1), "s").as_ref(),
            ),
            magnitude_check(
                &format!("{} / regular", self.variant.label),
                (paper_variant / PAPER_REGULAR * 100.0).round() / 100.0,
                "x",
                self.slowdown(seed).as_ref(),
            ),
        ]
    }

    /// The check that every variant trial completed its first coverage.
    pub fn completes(&self, claim: &str) -> Check {
        let n = self.variant.trials.len();
        Check::on(
            claim,
            (n > 0).then(|| self.variant.not_completed(1)),
            |&k| k == 0,
            |k| format!("{k} of {n} did not"),
        )
    }

    /// What an interrupted run did not measure.
    pub fn missing(&self) -> Vec<String> {
        [self.regular.missing(), self.variant.missing()]
            .into_iter()
            .flatten()
            .collect()
    }
}
