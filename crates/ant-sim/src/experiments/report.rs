//! What an experiment hands back: a [`Report`] of the paper's values against the measured
//! ones, the checks of each claim, the plotted series and a description of the figure
//! (what to draw, not the drawing). Every type is serde-serialisable; `antcov experiment`
//! writes a report as `NAME.json` and renders it as a table, CSV, PNG and Markdown.
//!
//! A report is a function of the experiment's inputs alone (no wall clock, no thread
//! count), so the same seed gives byte-identical JSON.

use serde::{Deserialize, Serialize};

use super::Spec;

/// Version of the JSON layout; bumped when a field changes meaning.
pub const SCHEMA: u32 = 2;

/// The outcome of one experiment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// [`SCHEMA`].
    pub schema: u32,
    /// The antcov that ran it (empty in a report written before it was recorded).
    #[serde(default)]
    pub antcov_version: String,
    /// The experiment's name.
    pub experiment: String,
    /// One-line title (also the figure's title).
    pub title: String,
    /// Where the claim is in the paper.
    pub source: String,
    /// What the paper reports.
    pub claim: String,
    /// Master seed, trials per part, quick or full.
    pub settings: Settings,
    /// Every parameter that shapes the result, with its value and why it has it.
    pub parameters: Vec<Parameter>,
    /// The comparison table: paper value vs measured.
    pub rows: Vec<Row>,
    /// The direction of each claim, tested on the measurements.
    pub checks: Vec<Check>,
    /// The plotted data.
    pub series: Vec<Series>,
    /// How to draw the series.
    pub figure: Figure,
    /// Whether every planned trial ran (false after Ctrl-C).
    pub complete: bool,
    /// What an interrupted run did not measure.
    pub missing: Vec<String>,
    /// Definitions, caveats and where the result differs from the paper and why.
    pub notes: Vec<String>,
    /// Typed results for programs to read (none for most experiments).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub findings: Option<Findings>,
}

impl Report {
    /// A report from the JSON `text` of the file `origin` (named in the message), refusing
    /// another schema than this antcov writes.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, String> {
        let report: Self =
            serde_json::from_str(text).map_err(|e| format!("{origin}: not a report: {e}"))?;
        if report.schema != SCHEMA {
            return Err(format!(
                "{origin}: schema {} is not supported: expected {SCHEMA} (rerun the experiment)",
                report.schema
            ));
        }
        Ok(report)
    }

    /// The report in the file `path` (see [`Self::from_json`]).
    pub fn read(path: &std::path::Path) -> Result<Self, String> {
        let text = crate::world::read_text(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// An empty report of experiment `spec` (rows, checks, series and notes to be filled
    /// in), complete until [`Report::set_missing`] says otherwise.
    pub fn new(spec: &Spec, title: String, settings: Settings, figure: Figure) -> Self {
        Self {
            schema: SCHEMA,
            antcov_version: env!("CARGO_PKG_VERSION").to_string(),
            experiment: spec.name.to_string(),
            title,
            source: spec.source.to_string(),
            claim: spec.claim.to_string(),
            settings,
            parameters: Vec::new(),
            rows: Vec::new(),
            checks: Vec::new(),
            series: Vec::new(),
            figure,
            complete: true,
            missing: Vec::new(),
            notes: Vec::new(),
            findings: None,
        }
    }

    /// Records what an interrupted run did not measure (nothing: the report is complete).
    /// In an incomplete report a check whose figure was not measured is put down to the
    /// interruption; call it after the checks are in.
    pub fn set_missing(&mut self, missing: Vec<String>) {
        self.complete = missing.is_empty();
        self.missing = missing;
        if !self.complete {
            for c in &mut self.checks {
                if c.reason() == Some(&Reason::NotMeasured) {
                    *c = Check::not_evaluated(&c.claim);
                }
            }
        }
    }

    /// How many checks passed, failed and were not decided.
    pub fn tally(&self) -> Tally {
        let mut t = Tally::default();
        for c in &self.checks {
            match &c.verdict {
                Verdict::Pass => t.pass += 1,
                Verdict::Fail => t.fail += 1,
                Verdict::NotDecided {
                    reason: Reason::Interrupted,
                } => t.interrupted += 1,
                Verdict::NotDecided { .. } => t.not_decided += 1,
                Verdict::NotComparable { .. } => t.not_comparable += 1,
            }
        }
        t
    }
}

impl Figure {
    /// Lines with CI bands on linear axes, legend top left, no reference lines; the file is
    /// `NAME.png`.
    pub fn bands(name: &str, caption: String, x_label: &str, y_label: &str) -> Self {
        Self {
            file: format!("{name}.png"),
            caption,
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            log_y: false,
            style: FigureStyle::Bands,
            references: Vec::new(),
            legend: Corner::UpperLeft,
        }
    }
}

/// What an experiment measured as typed values, for programs: the rows and checks hold
/// the same numbers for people, under labels that may change.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Findings {
    /// The `saturation` experiment's (`antcov calibrate` fits k to them).
    Saturation(SaturationFindings),
}

/// What `antcov calibrate` and other programs read of a saturation run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SaturationFindings {
    /// The coverage index where the mean cover-time curve from a clean terrain saturates:
    /// its peak if prominent, else where it first reaches 90 % of its settled level
    /// ([`super::peak::saturation_estimate`]); `None` without a completed coverage.
    pub saturation_index: Option<Estimate>,
    /// Whether every trial with two coverages peaked before its last completed one (the
    /// unfinished coverage shorter than the largest); `None` without such a trial. If not,
    /// `saturation_index` is only a lower bound of the peak.
    pub peaked: Option<bool>,
    /// Trials from a clean terrain whose coverage in progress stalled, %.
    pub stalled: Option<Estimate>,
}

/// The checks of a report counted by outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    /// Passed.
    pub pass: usize,
    /// Failed.
    pub fail: usize,
    /// Not decided for a reason other than an interruption.
    pub not_decided: usize,
    /// Not decided because the run was interrupted.
    pub interrupted: usize,
    /// Shown beside the paper's number on another scale, decided on neither.
    pub not_comparable: usize,
}

/// Run settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Settings {
    /// Master seed.
    pub seed: u64,
    /// Trials planned per part (each rule or variant is one part).
    pub trials: u64,
    /// Whether this is the small `--quick` version.
    pub quick: bool,
    /// `--set` settings applied to every world (none in the default runs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
}

/// A named parameter value with the reason for it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameter {
    /// Name.
    pub name: String,
    /// Value as text (with its unit).
    pub value: String,
    /// Why it has this value (a paper section, or our reasoning).
    pub why: String,
}

impl Parameter {
    /// A parameter from anything printable.
    pub fn new(name: &str, value: impl std::fmt::Display, why: &str) -> Self {
        Self {
            name: name.to_string(),
            value: value.to_string(),
            why: why.to_string(),
        }
    }
}

/// One line of the comparison table.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// What is compared.
    pub quantity: String,
    /// What the paper says (a number with its unit, or a qualitative statement).
    pub paper: String,
    /// The paper's number, when it gives one in the same unit as `measured`.
    pub paper_value: Option<f64>,
    /// What we measured (None if the run was interrupted before it).
    pub measured: Option<Estimate>,
}

/// A measured value with its uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Point estimate (a mean, a ratio, an index).
    pub value: f64,
    /// 95 % confidence interval, `[low, high]`.
    pub ci95: [f64; 2],
    /// Number of independent trials it rests on, or of coverages where its method says
    /// so (a mean or trend over every coverage of the trials).
    pub n: usize,
    /// Unit (`rounds`, `x`, `coverage index`, …).
    pub unit: String,
    /// How the interval was obtained.
    pub method: String,
}

/// A claim of the paper, tested on the measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What must hold.
    pub claim: String,
    /// Whether it held, or why it could not be decided.
    pub verdict: Verdict,
    /// The numbers it was decided on (or what was missing).
    pub detail: String,
}

/// The outcome of a [`Check`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "kebab-case")]
pub enum Verdict {
    /// The measurements show the claim.
    Pass,
    /// They show it does not hold (or fail to show a direction the claim needs).
    Fail,
    /// They cannot decide it, for `reason`.
    NotDecided {
        /// Why.
        reason: Reason,
    },
    /// The paper's number and ours are on different scales (`scale`): the check shows
    /// both and decides nothing, so it neither passes nor fails, and no more trials
    /// would decide it.
    NotComparable {
        /// Whose scale the paper's number is on.
        scale: Scale,
    },
}

/// What the rows and checks in TeamBots' clock say in place of a verdict.
pub const NOT_COMPARABLE: &str = "not comparable: TeamBots' clock";

/// Why a paper's number and a measurement of ours do not compare ([`Verdict::NotComparable`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Scale {
    /// The paper's number is in the simulated seconds of TeamBots, which "does not
    /// correspond to actual time" (paper VII); ours are the physics' seconds, fixed by
    /// the robot's speed in metres per second.
    #[serde(rename = "teambots-clock")]
    TeamBotsClock,
}

impl Scale {
    /// A few words for a table: `TeamBots' clock`.
    pub fn describe(self) -> &'static str {
        match self {
            Scale::TeamBotsClock => "TeamBots' clock",
        }
    }
}

/// Why a [`Check`] was not decided.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Reason {
    /// The run was interrupted before it measured what the check needs.
    Interrupted,
    /// The figure the check rests on was not measured, though the run was complete
    /// (no trial got that far).
    NotMeasured,
    /// Too few trials for the test: `n` ran (or finished), and its interval is too wide
    /// to lie inside or outside the claim's margin (`needed`: the fewest the test can
    /// use at all, when `n` is below it).
    TooFewTrials {
        /// Trials the figure rests on.
        n: usize,
        /// The fewest the test works with, if `n` is below it.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        needed: Option<usize>,
    },
    /// Too many trials did not finish within the time cap for the estimate to decide.
    Unfinished {
        /// Trials that did not finish.
        unfinished: usize,
        /// Trials that ran.
        n: usize,
    },
    /// The check does not apply to this run (the detail says why).
    NotApplicable,
}

impl Reason {
    /// A few words for a table: `too few trials (n = 4)`.
    pub fn describe(&self) -> String {
        match self {
            Reason::Interrupted => "interrupted".to_string(),
            Reason::NotMeasured => "not measured".to_string(),
            // The interval reaches across the margin's edge: the estimate lies near it,
            // and only more trials can narrow the interval enough to decide.
            Reason::TooFewTrials { n, needed: None } => {
                format!("its 95 % CI straddles the margin's edge at n = {n}")
            }
            Reason::TooFewTrials { n, needed: Some(k) } => {
                format!("too few trials (n = {n}, the test needs {k})")
            }
            Reason::Unfinished { unfinished, n } => {
                format!("{unfinished} of {n} trials did not finish")
            }
            Reason::NotApplicable => "not applicable".to_string(),
        }
    }
}

impl Check {
    /// The check `claim` decided by `passed` on `e`, with `detail` saying on what; not
    /// decided ([`Reason::NotMeasured`]) if `e` was not measured.
    pub fn on<E>(
        claim: &str,
        e: Option<E>,
        passed: impl FnOnce(&E) -> bool,
        detail: impl FnOnce(&E) -> String,
    ) -> Self {
        match e {
            Some(e) => Self {
                claim: claim.to_string(),
                verdict: if passed(&e) {
                    Verdict::Pass
                } else {
                    Verdict::Fail
                },
                detail: detail(&e),
            },
            None => Self::not_decided(claim, Reason::NotMeasured, "not measured".to_string()),
        }
    }

    /// The check `claim` with the verdict `decide` gives `e` (not decided, not measured,
    /// if `e` was not measured).
    pub fn decided<E>(
        claim: &str,
        e: Option<E>,
        decide: impl FnOnce(&E) -> Verdict,
        detail: impl FnOnce(&E) -> String,
    ) -> Self {
        match e {
            Some(e) => Self {
                claim: claim.to_string(),
                verdict: decide(&e),
                detail: detail(&e),
            },
            None => Self::not_decided(claim, Reason::NotMeasured, "not measured".to_string()),
        }
    }

    /// A check not decided for `reason`, `detail` saying more.
    pub fn not_decided(claim: &str, reason: Reason, detail: String) -> Self {
        Self {
            claim: claim.to_string(),
            verdict: Verdict::NotDecided { reason },
            detail,
        }
    }

    /// A check that shows `detail` (the paper's number and ours) and decides nothing,
    /// since the two are on different scales.
    pub fn not_comparable(claim: &str, scale: Scale, detail: String) -> Self {
        Self {
            claim: claim.to_string(),
            verdict: Verdict::NotComparable { scale },
            detail,
        }
    }

    /// A check that an interrupted run could not decide.
    pub fn not_evaluated(claim: &str) -> Self {
        Self::not_decided(
            claim,
            Reason::Interrupted,
            "not measured (interrupted)".to_string(),
        )
    }

    /// `Some(true)` if it passed, `Some(false)` if it failed, `None` if not decided or
    /// not comparable.
    pub fn passed(&self) -> Option<bool> {
        match self.verdict {
            Verdict::Pass => Some(true),
            Verdict::Fail => Some(false),
            Verdict::NotDecided { .. } | Verdict::NotComparable { .. } => None,
        }
    }

    /// Why it was not decided, if it was not.
    pub fn reason(&self) -> Option<&Reason> {
        match &self.verdict {
            Verdict::NotDecided { reason } => Some(reason),
            _ => None,
        }
    }
}

/// Whether an interval `ci` lies inside the margin `[lo, hi]` of an equality claim: pass
/// if it lies wholly inside (equivalent within the margin), fail if wholly outside (a
/// different magnitude), else not decided: more trials narrow it (`n` it rests on).
pub fn equivalence(ci: [f64; 2], lo: f64, hi: f64, n: usize) -> Verdict {
    if lo <= ci[0] && ci[1] <= hi {
        Verdict::Pass
    } else if ci[1] < lo || ci[0] > hi {
        Verdict::Fail
    } else {
        Verdict::NotDecided {
            reason: Reason::TooFewTrials { n, needed: None },
        }
    }
}

/// The verdict on "the value is above `threshold`" from its 95 % CI `ci` on `n` trials:
/// pass when the CI lies above it, fail when the CI lies wholly at or below it, else not
/// decided (the CI straddles it, and more trials may decide).
pub fn above(ci: [f64; 2], threshold: f64, n: usize) -> Verdict {
    if ci[0] > threshold {
        Verdict::Pass
    } else if ci[1] <= threshold {
        Verdict::Fail
    } else {
        Verdict::NotDecided {
            reason: Reason::TooFewTrials { n, needed: None },
        }
    }
}

/// The verdict on "the value is below `threshold`": [`above`] mirrored.
pub fn below(ci: [f64; 2], threshold: f64, n: usize) -> Verdict {
    above([-ci[1], -ci[0]], -threshold, n)
}

/// One plotted series.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points in x order.
    pub points: Vec<Point>,
}

/// One point of a series: the mean over trials and its 95 % CI.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Point {
    /// x (a coverage index, a time, …).
    pub x: f64,
    /// Mean over the trials that reached this point (NaN, written as null, if none).
    #[serde(with = "nan_as_null")]
    pub mean: f64,
    /// 95 % CI of the mean.
    #[serde(with = "nan_pair_as_null")]
    pub ci95: [f64; 2],
    /// Trials that reached this point.
    pub n: usize,
    /// Trials that did not (hit the step cap).
    pub not_completed: usize,
}

impl From<crate::monte_carlo::CoverageSummary> for Point {
    /// The cover time of one coverage index across trials, as a plotted point.
    fn from(c: crate::monte_carlo::CoverageSummary) -> Self {
        Self {
            x: c.index as f64,
            mean: c.mean,
            ci95: c.ci95,
            n: c.n,
            not_completed: c.not_completed,
        }
    }
}

/// How the figure is drawn.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Figure {
    /// File name inside the output directory.
    pub file: String,
    /// What the figure shows, in one or two sentences (also the Markdown caption).
    pub caption: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Lines with shaded CI bands, or points with error bars.
    pub style: FigureStyle,
    /// Dashed reference lines (the paper's value, a baseline level).
    #[serde(default)]
    pub references: Vec<Reference>,
    /// Where the legend goes (a corner the data leaves free).
    #[serde(default)]
    pub legend: Corner,
}

/// A corner of the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Corner {
    /// Top left.
    #[default]
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
}

/// A dashed line across the plot at a fixed x or y, with a label.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reference {
    /// Vertical line at this x, or horizontal line at this y.
    pub axis: Axis,
    /// Where.
    pub at: f64,
    /// Legend label.
    pub label: String,
}

/// Which axis a [`Reference`] value is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// A vertical line at an x value.
    X,
    /// A horizontal line at a y value.
    Y,
}

impl Reference {
    /// A horizontal line at `y`.
    pub fn horizontal(y: f64, label: &str) -> Self {
        Self {
            axis: Axis::Y,
            at: y,
            label: label.to_string(),
        }
    }

    /// A vertical line at `x`.
    pub fn vertical(x: f64, label: &str) -> Self {
        Self {
            axis: Axis::X,
            at: x,
            label: label.to_string(),
        }
    }
}

/// How series are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FigureStyle {
    /// A line through the means with a shaded 95 % CI band (many x values).
    Bands,
    /// Points with 95 % CI error bars, series side by side (few x values).
    ErrorBars,
}

mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

mod nan_pair_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
        let f = |x: f64| x.is_finite().then_some(x);
        [f(v[0]), f(v[1])].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let [a, b] = <[Option<f64>; 2]>::deserialize(d)?;
        Ok([a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN)])
    }
}

/// A number with a sensible number of digits for a table.
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return "-".to_string();
    }
    let a = v.abs();
    if a >= 1000.0 {
        format!("{v:.0}")
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// `value [low, high]`.
pub fn fmt_ci(e: &Estimate) -> String {
    format!(
        "{} [{}, {}]",
        fmt_num(e.value),
        fmt_num(e.ci95[0]),
        fmt_num(e.ci95[1])
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_sensible_digits() {
        assert_eq!(fmt_num(12345.6), "12346");
        assert_eq!(fmt_num(2.345), "2.35");
        assert_eq!(fmt_num(f64::NAN), "-");
    }

    /// A report of the first experiment with no rows, checks or findings yet.
    fn empty_report() -> Report {
        let settings = Settings {
            seed: 1,
            trials: 2,
            quick: true,
            set: Vec::new(),
        };
        let figure = Figure::bands("t", String::new(), "x", "y");
        Report::new(&super::super::EXPERIMENTS[0], "t".into(), settings, figure)
    }

    #[test]
    fn findings_are_written_only_when_there_are_some() {
        let mut r = empty_report();
        let text = serde_json::to_string(&r).unwrap();
        assert!(!text.contains("findings"), "{text}");
        r.findings = Some(Findings::Saturation(SaturationFindings {
            saturation_index: None,
            peaked: Some(false),
            stalled: None,
        }));
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains(r#""findings":{"saturation":{"#), "{text}");
        let back: Report = serde_json::from_str(&text).unwrap();
        let Some(Findings::Saturation(f)) = back.findings else {
            panic!("findings lost: {text}")
        };
        assert_eq!(f.peaked, Some(false));
    }

    #[test]
    fn nan_round_trips_as_null() {
        let p = Point {
            x: 1.0,
            mean: f64::NAN,
            ci95: [f64::NAN, 2.0],
            n: 0,
            not_completed: 3,
        };
        let text = serde_json::to_string(&p).unwrap();
        assert!(text.contains("\"mean\":null"), "{text}");
        let back: Point = serde_json::from_str(&text).unwrap();
        assert!(back.mean.is_nan() && back.ci95[1] == 2.0);
    }

    #[test]
    fn verdicts_round_trip_with_their_reasons() {
        let checks = vec![
            Check::on("a", Some(2), |&x| x > 1, |x| format!("{x}")),
            Check::on("b", Some(0), |&x| x > 1, |x| format!("{x}")),
            Check::on("c", None::<i32>, |&x| x > 1, |x| format!("{x}")),
            Check::not_decided(
                "d",
                Reason::TooFewTrials {
                    n: 4,
                    needed: Some(6),
                },
                "median 300 s".into(),
            ),
        ];
        let text = serde_json::to_string(&checks).unwrap();
        assert!(text.contains(r#""verdict":{"outcome":"pass"}"#), "{text}");
        assert!(text.contains(r#""verdict":{"outcome":"fail"}"#), "{text}");
        assert!(
            text.contains(r#"{"outcome":"not-decided","reason":{"kind":"not-measured"}}"#),
            "{text}"
        );
        assert!(
            text.contains(r#""reason":{"kind":"too-few-trials","n":4,"needed":6}"#),
            "{text}"
        );
        let back: Vec<Check> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, checks);
        assert_eq!(
            back.iter().map(Check::passed).collect::<Vec<_>>(),
            [Some(true), Some(false), None, None]
        );
        assert_eq!(
            checks[3].reason().map(Reason::describe).as_deref(),
            Some("too few trials (n = 4, the test needs 6)")
        );
        assert_eq!(
            Reason::TooFewTrials {
                n: 200,
                needed: None
            }
            .describe(),
            "its 95 % CI straddles the margin's edge at n = 200"
        );
    }

    #[test]
    fn a_missing_figure_is_put_down_to_an_interruption_only_in_an_incomplete_report() {
        let mut r = empty_report();
        r.checks = vec![
            Check::on("measured", Some(1), |_| true, |_| String::new()),
            Check::on("absent", None::<i32>, |_| true, |_| String::new()),
        ];
        r.set_missing(Vec::new());
        assert_eq!(r.checks[1].reason(), Some(&Reason::NotMeasured));
        assert_eq!(
            r.tally(),
            Tally {
                pass: 1,
                not_decided: 1,
                ..Tally::default()
            }
        );
        r.set_missing(vec!["part: 1 of 2 trials".into()]);
        assert_eq!(r.checks[1].reason(), Some(&Reason::Interrupted));
        assert_eq!(r.checks[0].verdict, Verdict::Pass);
        assert_eq!(
            r.tally(),
            Tally {
                pass: 1,
                interrupted: 1,
                ..Tally::default()
            }
        );
    }

    #[test]
    fn not_comparable_checks_are_counted_apart_and_survive_an_interruption() {
        let mut r = empty_report();
        r.checks = vec![
            Check::on("measured", Some(1), |_| true, |_| String::new()),
            Check::not_comparable("clock", Scale::TeamBotsClock, "35 vs 14".into()),
        ];
        r.set_missing(vec!["part: 1 of 2 trials".into()]);
        assert_eq!(
            r.checks[1].verdict,
            Verdict::NotComparable {
                scale: Scale::TeamBotsClock
            }
        );
        assert_eq!(
            r.tally(),
            Tally {
                pass: 1,
                not_comparable: 1,
                ..Tally::default()
            }
        );
        assert_eq!(r.checks[1].passed(), None);
        assert_eq!(Scale::TeamBotsClock.describe(), "TeamBots' clock");
        assert!(NOT_COMPARABLE.ends_with(Scale::TeamBotsClock.describe()));
    }

    #[test]
    fn one_sided_verdicts_pass_beyond_fail_short_and_wait_across() {
        let straddles = Verdict::NotDecided {
            reason: Reason::TooFewTrials { n: 9, needed: None },
        };
        assert_eq!(above([1.1, 1.4], 1.0, 9), Verdict::Pass);
        assert_eq!(above([0.6, 1.0], 1.0, 9), Verdict::Fail);
        assert_eq!(above([0.9, 1.4], 1.0, 9), straddles);
        assert_eq!(below([-0.3, -0.1], 0.0, 9), Verdict::Pass);
        assert_eq!(below([0.0, 0.2], 0.0, 9), Verdict::Fail);
        assert_eq!(below([-0.26, 0.15], 0.0, 9), straddles);
    }

    #[test]
    fn equivalence_passes_inside_fails_outside_and_waits_on_the_edge() {
        assert_eq!(equivalence([0.95, 1.05], 0.9, 1.1, 50), Verdict::Pass);
        assert_eq!(equivalence([1.2, 1.3], 0.9, 1.1, 50), Verdict::Fail);
        assert_eq!(equivalence([0.5, 0.8], 0.9, 1.1, 50), Verdict::Fail);
        assert_eq!(
            equivalence([1.0, 1.2], 0.9, 1.1, 8),
            Verdict::NotDecided {
                reason: Reason::TooFewTrials { n: 8, needed: None }
            }
        );
        // A CI as wide as the margin's both sides is not a pass either.
        assert!(matches!(
            equivalence([0.8, 1.2], 0.9, 1.1, 3),
            Verdict::NotDecided { .. }
        ));
    }
}
