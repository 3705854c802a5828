//! What an experiment hands back ([`Report`]) and how it reaches the user: the
//! paper-vs-measured table on stdout, `NAME.json` (everything, for machines and for the
//! Markdown summary), `NAME.csv` (the plotted series) and the Markdown summary of many
//! reports. Existing files are never overwritten without `--force`.
//!
//! A report is a function of the experiment's inputs alone (no wall clock, no thread
//! count), so the same seed gives byte-identical JSON and CSV.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde::{Deserialize, Serialize};

use crate::error::Usage;

/// Version of the JSON layout; bumped when a field changes meaning.
pub const SCHEMA: u32 = 1;

/// The outcome of one experiment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// [`SCHEMA`].
    pub schema: u32,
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
}

impl Report {
    /// An empty report of experiment `spec` (rows, checks, series and notes to be filled
    /// in), complete until [`Report::set_missing`] says otherwise.
    pub fn new(spec: &super::Spec, title: String, settings: Settings, figure: Figure) -> Self {
        Self {
            schema: SCHEMA,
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
        }
    }

    /// Records what an interrupted run did not measure (nothing: the report is complete).
    pub fn set_missing(&mut self, missing: Vec<String>) {
        self.complete = missing.is_empty();
        self.missing = missing;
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

/// `, --set a=1 --set b=2` for a header line, or nothing.
fn set_suffix(set: &[String]) -> String {
    set.iter().map(|s| format!(", --set {s}")).collect()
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
    /// Number of independent trials it rests on.
    pub n: usize,
    /// Unit (`rounds`, `x`, `coverage index`, …).
    pub unit: String,
    /// How the interval was obtained.
    pub method: String,
}

/// A claim's direction, tested.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Check {
    /// What must hold.
    pub claim: String,
    /// Whether it held (None: not evaluated, the run was interrupted first).
    pub passed: Option<bool>,
    /// The numbers it was decided on.
    pub detail: String,
}

impl Check {
    /// The check `claim` decided by `passed` on `e`, with `detail` saying on what; not
    /// evaluated if `e` was not measured.
    pub fn on<E>(
        claim: &str,
        e: Option<E>,
        passed: impl FnOnce(&E) -> bool,
        detail: impl FnOnce(&E) -> String,
    ) -> Self {
        match e {
            Some(e) => Self {
                claim: claim.to_string(),
                passed: Some(passed(&e)),
                detail: detail(&e),
            },
            None => Self::not_evaluated(claim),
        }
    }

    /// A check that an interrupted run could not decide.
    pub fn not_evaluated(claim: &str) -> Self {
        Self {
            claim: claim.to_string(),
            passed: None,
            detail: "not measured (interrupted)".to_string(),
        }
    }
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

impl From<ant_sim::monte_carlo::CoverageSummary> for Point {
    /// The cover time of one coverage index across trials, as a plotted point.
    fn from(c: ant_sim::monte_carlo::CoverageSummary) -> Self {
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

/// The three files an experiment writes, in `out`.
pub fn files(out: &Path, name: &str) -> [PathBuf; 3] {
    ["json", "csv", "png"].map(|ext| out.join(format!("{name}.{ext}")))
}

/// Creates `out` if needed and makes sure files can be written there; then, unless
/// `force`, refuses (as a usage error naming the file) if any of `paths` exists.
/// Done before any experiment runs, so a long run never ends in a refusal.
pub fn prepare(out: &Path, paths: &[PathBuf], force: bool) -> anyhow::Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let probe = out.join(".antcov-write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("cannot write to output directory {}", out.display()))?;
    // A probe that cannot be removed is harmless; the write above is what mattered.
    let _ = std::fs::remove_file(&probe);
    if let Some(p) = paths.iter().find(|p| !force && p.exists()) {
        return Err(Usage(format!(
            "{} exists: pass --force to overwrite it, or choose another --out",
            p.display()
        ))
        .into());
    }
    Ok(())
}

/// Writes `report` as pretty JSON.
pub fn write_json(path: &Path, report: &Report) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(report)?;
    text.push('\n');
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Reads a report written by [`write_json`].
pub fn read_json(path: &Path) -> anyhow::Result<Report> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let report: Report =
        serde_json::from_str(&text).with_context(|| format!("{}: not a report", path.display()))?;
    if report.schema != SCHEMA {
        anyhow::bail!(
            "{}: schema {} is not supported: expected {SCHEMA} (rerun the experiment)",
            path.display(),
            report.schema
        );
    }
    Ok(report)
}

/// Writes the series of `report` as CSV, one row per point:
/// `series,x,mean,ci_low,ci_high,n,not_completed` (empty cells where nothing was measured).
pub fn write_csv(path: &Path, report: &Report) -> anyhow::Result<()> {
    let mut text = String::from("series,x,mean,ci_low,ci_high,n,not_completed\n");
    let num = |v: f64| {
        if v.is_finite() {
            v.to_string()
        } else {
            String::new()
        }
    };
    for s in &report.series {
        for p in &s.points {
            let _ = writeln!(
                text,
                "{},{},{},{},{},{},{}",
                csv_field(&s.name),
                num(p.x),
                num(p.mean),
                num(p.ci95[0]),
                num(p.ci95[1]),
                p.n,
                p.not_completed
            );
        }
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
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

/// `value [low, high] unit, n = N`, or `not measured`.
pub fn fmt_estimate(e: Option<&Estimate>) -> String {
    match e {
        Some(e) => {
            // Indices and counts print as whole numbers.
            let whole = [e.value, e.ci95[0], e.ci95[1]]
                .iter()
                .all(|v| v.fract() == 0.0 && v.abs() < 1e15);
            let num = |v: f64| {
                if whole { format!("{v:.0}") } else { fmt_num(v) }
            };
            format!(
                "{} [{}, {}] {}, n = {}",
                num(e.value),
                num(e.ci95[0]),
                num(e.ci95[1]),
                e.unit,
                e.n
            )
        }
        None => "not measured".to_string(),
    }
}

fn mark(passed: Option<bool>) -> &'static str {
    match passed {
        Some(true) => "pass",
        Some(false) => "FAIL",
        None => "not evaluated",
    }
}

/// Prints the paper-vs-measured table, the checks and what is missing.
pub fn print_table(out: &mut impl Write, r: &Report) -> std::io::Result<()> {
    let quick = if r.settings.quick { ", quick" } else { "" };
    writeln!(out, "{}: {} ({})", r.experiment, r.title, r.source)?;
    writeln!(
        out,
        "seed {}, {} trials per part{quick}{}",
        r.settings.seed,
        r.settings.trials,
        set_suffix(&r.settings.set)
    )?;
    let w = r
        .rows
        .iter()
        .map(|row| row.quantity.chars().count())
        .max()
        .unwrap_or(8)
        .max(8);
    let pw = r
        .rows
        .iter()
        .map(|row| row.paper.chars().count())
        .max()
        .unwrap_or(5)
        .clamp(5, 40);
    writeln!(
        out,
        "  {:<w$}  {:<pw$}  measured: mean [95 % CI], n",
        "quantity", "paper"
    )?;
    for row in &r.rows {
        writeln!(
            out,
            "  {:<w$}  {:<pw$}  {}",
            row.quantity,
            row.paper,
            fmt_estimate(row.measured.as_ref())
        )?;
    }
    for c in &r.checks {
        writeln!(out, "  [{}] {}: {}", mark(c.passed), c.claim, c.detail)?;
    }
    if !r.complete {
        writeln!(out, "  INTERRUPTED, not measured: {}", r.missing.join("; "))?;
    }
    Ok(())
}

/// Markdown for the reports in `reports` (in the order given), with figure links relative
/// to `base` (the directory of the Markdown file) and a line for each experiment that has
/// no report.
pub fn markdown(
    reports: &[(&'static str, Option<(Report, PathBuf)>)],
    base: &Path,
    command: &str,
) -> String {
    let mut md = format!(
        "# Results: the paper's claims, checked\n\n\
         Generated by `{command}` from the `NAME.json` files of `antcov experiment`; every \
         number below was measured by those runs (seed, trials and parameters are listed \
         with each). Rerun one experiment with `antcov experiment NAME`, or all with \
         `antcov experiment all`. A FAIL is a claim of the paper that our model does not \
         reproduce; it is reported, not tuned away.\n\n\
         | experiment | paper | measured | checks |\n|---|---|---|---|\n",
    );
    for (name, entry) in reports {
        match entry {
            Some((r, _)) => {
                let first = r.rows.first();
                let passed = r.checks.iter().filter(|c| c.passed == Some(true)).count();
                let decided = r.checks.iter().filter(|c| c.passed.is_some()).count();
                let open = r.checks.len() - decided;
                let open = if open > 0 {
                    format!(", {open} not evaluated")
                } else {
                    String::new()
                };
                let measured =
                    first.map_or("-".to_string(), |row| fmt_estimate(row.measured.as_ref()));
                let _ = writeln!(
                    md,
                    "| [{name}](#{name}) | {} | {} | {passed}/{decided} pass{open}{} |",
                    escape(first.map_or("", |row| row.paper.as_str())),
                    escape(&measured),
                    if r.complete { "" } else { ", interrupted" }
                );
            }
            None => {
                let _ = writeln!(md, "| {name} | | not run | |");
            }
        }
    }
    for (_, entry) in reports {
        let Some((r, png)) = entry else { continue };
        let _ = write!(
            md,
            "\n## {}\n\n**{}** ({}). Paper: {}\n\n",
            r.experiment, r.title, r.source, r.claim
        );
        let _ = writeln!(md, "| quantity | paper | measured: mean [95 % CI], n |");
        let _ = writeln!(md, "|---|---|---|");
        for row in &r.rows {
            let _ = writeln!(
                md,
                "| {} | {} | {} |",
                escape(&row.quantity),
                escape(&row.paper),
                escape(&fmt_estimate(row.measured.as_ref()))
            );
        }
        md.push('\n');
        for c in &r.checks {
            let _ = writeln!(md, "- **{}**: {} ({})", mark(c.passed), c.claim, c.detail);
        }
        if !r.complete {
            let _ = writeln!(
                md,
                "- **interrupted**, not measured: {}",
                r.missing.join("; ")
            );
        }
        let link = relative(png, base);
        let _ = write!(
            md,
            "\n![{}]({link})\n\n*{}*\n\n",
            escape(&r.title),
            r.figure.caption
        );
        for n in &r.notes {
            let _ = writeln!(md, "- {n}");
        }
        let _ = writeln!(
            md,
            "\nParameters (seed {}, {} trials per part{}{}):\n",
            r.settings.seed,
            r.settings.trials,
            if r.settings.quick { ", quick" } else { "" },
            set_suffix(&r.settings.set)
        );
        for p in &r.parameters {
            let _ = writeln!(md, "- `{}` = {}: {}", p.name, p.value, p.why);
        }
    }
    md
}

fn escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// `path` relative to the directory `base`, with `/` separators (for Markdown links).
fn relative(path: &Path, base: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (path, base) = (abs(path), abs(base));
    let p: Vec<_> = path.components().collect();
    let b: Vec<_> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); b.len() - common];
    parts.extend(
        p[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_links() {
        assert_eq!(
            relative(Path::new("docs/results/team.png"), Path::new("docs")),
            "results/team.png"
        );
        assert_eq!(
            relative(Path::new("results/team.png"), Path::new("docs")),
            "../results/team.png"
        );
    }

    #[test]
    fn numbers_and_csv_fields() {
        assert_eq!(fmt_num(12345.6), "12346");
        assert_eq!(fmt_num(2.345), "2.35");
        assert_eq!(fmt_num(f64::NAN), "-");
        assert_eq!(csv_field("a, b"), "\"a, b\"");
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
}
