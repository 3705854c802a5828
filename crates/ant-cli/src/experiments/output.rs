//! How an experiment's [`Report`] reaches the user: the paper-vs-measured table on
//! stdout, `NAME.json` (everything, for machines and for the Markdown summary), `NAME.csv`
//! (the plotted series), `NAME.time.json` (how long the run took, apart from the report so
//! that the report stays the same for the same seed) and the Markdown summary of many
//! reports. Existing files are never overwritten without `--force`.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use ant_sim::experiments::calibration::Calibration;
use ant_sim::experiments::report::{Check, Estimate, Report, Row, Verdict, fmt_num};
use anyhow::Context as _;

use crate::error::Usage;

/// `, --set a=1 --set b=2` for a header line, or nothing.
fn set_suffix(set: &[String]) -> String {
    set.iter().map(|s| format!(", --set {s}")).collect()
}

/// The three files of an experiment's results, in `out`.
pub fn files(out: &Path, name: &str) -> [PathBuf; 3] {
    ["json", "csv", "png"].map(|ext| out.join(format!("{name}.{ext}")))
}

/// The file of an experiment's [`Timing`], in `out`.
pub fn timing_file(out: &Path, name: &str) -> PathBuf {
    out.join(format!("{name}.time.json"))
}

/// How long an experiment's run took, as the command that ran it measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timing {
    /// The experiment.
    pub experiment: String,
    /// Wall-clock seconds from its start to its report.
    pub wall_seconds: f64,
    /// Worker threads it ran on.
    pub threads: usize,
    /// The antcov that ran it.
    pub antcov_version: String,
}

impl Timing {
    /// `12 min 05 s on 2 threads`.
    pub fn describe(&self) -> String {
        let s = self.wall_seconds.round() as u64;
        let threads = if self.threads == 1 {
            "thread"
        } else {
            "threads"
        };
        if s >= 60 {
            format!(
                "{} min {:02} s on {} {threads}",
                s / 60,
                s % 60,
                self.threads
            )
        } else {
            format!("{:.1} s on {} {threads}", self.wall_seconds, self.threads)
        }
    }
}

/// Writes `timing` as pretty JSON.
pub fn write_timing(path: &Path, timing: &Timing) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(timing)?;
    text.push('\n');
    crate::output_file::write(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Reads the JSON file at `path` as a `T` (`what` names it in errors), `None` if there
/// is no file there.
fn read_optional<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
) -> anyhow::Result<Option<T>> {
    if !path.exists() {
        return Ok(None);
    }
    let text = ant_sim::world::read_text(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text)
        .map(Some)
        .with_context(|| format!("{}: not {what}", path.display()))
}

/// Reads the timing at `path`, `None` if there is none.
pub fn read_timing(path: &Path) -> anyhow::Result<Option<Timing>> {
    read_optional(path, "an experiment's timing")
}

/// Creates `out` if needed and makes sure files can be written there; then, unless
/// `force`, refuses (as a usage error naming the file) if any of `paths` exists.
/// Done before any experiment runs, so a long run never ends in a refusal.
pub fn prepare(out: &Path, paths: &[PathBuf], force: bool) -> anyhow::Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("--out: cannot create output directory {}", out.display()))?;
    crate::output_file::check_writable(&out.join("probe"))
        .with_context(|| format!("--out: cannot write to output directory {}", out.display()))?;
    for p in paths {
        crate::output_file::refuse_special(p)
            .with_context(|| format!("--out {}", out.display()))?;
    }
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
    crate::output_file::write(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Reads a report written by [`write_json`].
pub fn read_json(path: &Path) -> anyhow::Result<Report> {
    Report::read(path).map_err(anyhow::Error::msg)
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
    crate::output_file::write(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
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

/// `pass`, `FAIL`, `not decided: REASON` or `not comparable: SCALE`.
fn mark(c: &Check) -> String {
    match &c.verdict {
        Verdict::Pass => "pass".to_string(),
        Verdict::Fail => "FAIL".to_string(),
        Verdict::NotDecided { reason } => format!("not decided: {}", reason.describe()),
        Verdict::NotComparable { scale } => format!("not comparable: {}", scale.describe()),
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
        "  {:<w$}  {:<pw$}  measured [95 % CI], n",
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
        writeln!(out, "  [{}] {}: {}", mark(c), c.claim, c.detail)?;
    }
    if !r.complete {
        writeln!(out, "  INTERRUPTED, not measured: {}", r.missing.join("; "))?;
    }
    Ok(())
}

/// The files of a fit in `out`: `calibrate.json` and the figure `fig9.png`.
pub fn calibration_files(out: &Path) -> [PathBuf; 2] {
    [out.join("calibrate.json"), out.join("fig9.png")]
}

/// Reads the fit at `path`, `None` if there is none.
pub fn read_calibration(path: &Path) -> anyhow::Result<Option<Calibration>> {
    read_optional(path, "the output of `antcov calibrate --json`")
}

/// The Markdown section of a fit, with its figure if there is one.
fn write_calibration(md: &mut String, c: &Calibration, png: Option<&Path>, base: &Path) {
    let fitted = c.fitted().unwrap_or_else(|| {
        let bound = c
            .k_lower_bound
            .map_or(String::new(), |lo| format!("; the run implies k > {lo:.0}"));
        format!("none: {}{bound}", c.reason.as_deref().unwrap_or("no fit"))
    });
    let _ = write!(
        md,
        "\n## calibrate\n\n**Fig. 9: modified node counting fitted to the simulated \
         Pebbles** (paper VII). `antcov calibrate --from {} --json` searched for the k of \
         modified node counting on the 15 x 15 grid ({} trials per k, seed {}) whose cover \
         times peak at the coverage index where the physics run peaked; the paper chose \
         k = 170 by hand.\n\n",
        c.from, c.trials, c.seed
    );
    md.push_str("| quantity | paper | measured |\n|---|---|---|\n");
    table_row(
        md,
        &[
            "physics peak (saturation index)",
            "-",
            &fmt_estimate(Some(&c.target)),
        ],
    );
    table_row(md, &["fitted k", "170 (chosen by hand)", &fitted]);
    if let Some(p) = c.k_physical {
        table_row(
            md,
            &[
                "physical estimate: terrain area per grid cell / drop area",
                "-",
                &format!("{p:.0}"),
            ],
        );
    }
    if let Some(m) = &c.trail_model {
        table_row(md, &["trail model of the saturation run", "-", m]);
    }
    if let Some(png) = png {
        let _ = write!(
            md,
            "\n![Fig. 9]({})\n\n*Cover time over the first cover time vs coverage index: \
             the simulated Pebbles of the saturation run and modified node counting at the \
             fitted k, mean with 95 % CI bands, log scale; the dashed line is the physics \
             saturation index the fit aligns the peaks at.*\n",
            relative(png, base)
        );
    }
}

/// One run of an experiment as the Markdown summary shows it.
pub struct Entry {
    /// Its report.
    pub report: Report,
    /// Its figure.
    pub png: PathBuf,
    /// How long it took, if recorded.
    pub timing: Option<Timing>,
}

/// An experiment of the summary: its run, and the run it is compared with (`--compare`).
pub struct Summary {
    /// The experiment's name.
    pub name: &'static str,
    /// The run in `--out`, if any.
    pub main: Option<Entry>,
    /// The run in the `--compare` directory, if any.
    pub other: Option<Entry>,
}

/// What tells a run apart in a comparison: its trail model (the experiments of sections
/// VII–VIII record it), else its `--set` settings, else "default settings".
fn run_label(r: &Report) -> String {
    if let Some(p) = r.parameters.iter().find(|p| p.name == "trail model") {
        return format!("trail.kind = {}", p.value);
    }
    if r.settings.set.is_empty() {
        "default settings".to_string()
    } else {
        format!("--set {}", r.settings.set.join(" --set "))
    }
}

/// The labels of the two runs of a comparison, distinct even when their settings agree.
fn labels(main: &Report, other: &Report) -> (String, String) {
    let (a, b) = (run_label(main), run_label(other));
    if a == b {
        (format!("{a} (--out)"), format!("{b} (--compare)"))
    } else {
        (a, b)
    }
}

/// `P pass[, F FAIL][, U not decided][, I interrupted][, C not comparable]`: each check
/// counted once.
fn check_counts(r: &Report) -> String {
    let t = r.tally();
    let mut s = format!("{} pass", t.pass);
    for (k, what) in [
        (t.fail, "FAIL"),
        (t.not_decided, "not decided"),
        (t.interrupted, "not decided (interrupted)"),
        (t.not_comparable, "not comparable"),
    ] {
        if k > 0 {
            let _ = write!(s, ", {k} {what}");
        }
    }
    if !r.complete && t.interrupted == 0 {
        s.push_str(", interrupted");
    }
    s
}

fn first_measured(r: &Report) -> String {
    r.rows
        .first()
        .map_or("-".to_string(), |row| fmt_estimate(row.measured.as_ref()))
}

fn wall_time(e: &Entry) -> String {
    e.timing
        .as_ref()
        .map_or("not recorded".to_string(), Timing::describe)
}

/// The checks of `r` as a Markdown list.
fn write_checks(md: &mut String, r: &Report) {
    for c in &r.checks {
        let _ = writeln!(md, "- **{}**: {} ({})", mark(c), c.claim, c.detail);
    }
    if !r.complete {
        let _ = writeln!(
            md,
            "- **interrupted**, not measured: {}",
            r.missing.join("; ")
        );
    }
}

/// One Markdown table row of `cells`, each escaped.
fn table_row(md: &mut String, cells: &[&str]) {
    for c in cells {
        md.push_str("| ");
        md.push_str(&escape(c));
        md.push(' ');
    }
    md.push_str("|\n");
}

/// The paper-vs-measured table of `main`, with a column for `other` when there is one:
/// rows are matched by their quantity, and rows only `other` has come last. Each measured
/// cell is marked with a letter for how it was estimated (a median, a mean, a share, ...),
/// and the letters are listed under the table.
fn write_rows(md: &mut String, main: &Report, other: Option<(&Report, &str, &str)>) {
    let mut methods = Methods::default();
    let mut measured = |r: &Row| match &r.measured {
        Some(e) => format!("{} ({})", fmt_estimate(Some(e)), methods.key(&e.method)),
        None => fmt_estimate(None),
    };
    match other {
        None => {
            md.push_str("| quantity | paper | measured [95 % CI], n |\n|---|---|---|\n");
            for row in &main.rows {
                let m = measured(row);
                table_row(md, &[&row.quantity, &row.paper, &m]);
            }
        }
        Some((other, a, b)) => {
            let (a, b) = (format!("{a}: [95 % CI], n"), format!("{b}: [95 % CI], n"));
            table_row(md, &["quantity", "paper", &a, &b]);
            md.push_str("|---|---|---|---|\n");
            for row in &main.rows {
                let m = measured(row);
                let t = other
                    .rows
                    .iter()
                    .find(|r| r.quantity == row.quantity)
                    .map_or("-".to_string(), &mut measured);
                table_row(md, &[&row.quantity, &row.paper, &m, &t]);
            }
            let ours = |q: &str| main.rows.iter().any(|m| m.quantity == q);
            for row in other.rows.iter().filter(|r| !ours(&r.quantity)) {
                let t = measured(row);
                table_row(md, &[&row.quantity, &row.paper, "-", &t]);
            }
        }
    }
    methods.write(md);
}

/// The estimation methods of one table, each under a letter in order of first use.
#[derive(Default)]
struct Methods(Vec<String>);

impl Methods {
    /// The letter of `method` (`a`, `b`, ..., `z`, then `a1`, `b1`, ...).
    fn key(&mut self, method: &str) -> String {
        let i = match self.0.iter().position(|m| m == method) {
            Some(i) => i,
            None => {
                self.0.push(method.to_string());
                self.0.len() - 1
            }
        };
        let letter = char::from(b'a' + (i % 26) as u8);
        match i / 26 {
            0 => letter.to_string(),
            k => format!("{letter}{k}"),
        }
    }

    /// The list under the table: `- (a) Kaplan-Meier median ...`.
    fn write(self, md: &mut String) {
        if self.0.is_empty() {
            return;
        }
        md.push_str("\nEstimated by:\n\n");
        let mut keys = Methods::default();
        for m in &self.0 {
            let _ = writeln!(md, "- ({}) {}", keys.key(m), escape(m));
        }
    }
}

fn write_figure(md: &mut String, e: &Entry, base: &Path) {
    let r = &e.report;
    let link = relative(&e.png, base);
    let _ = write!(
        md,
        "\n![{}]({link})\n\n*{}*\n\n",
        escape(&r.title),
        r.figure.caption
    );
}

/// The summary table's line of one run of experiment `name`, labelled when compared.
fn summary_row(md: &mut String, name: &str, label: Option<&str>, e: &Entry) {
    let r = &e.report;
    let label = label.map_or(String::new(), |l| format!(" ({})", escape(l)));
    let _ = writeln!(
        md,
        "| [{name}](#{name}){label} | {} | {} | {} | {} |",
        escape(r.rows.first().map_or("", |row| row.paper.as_str())),
        escape(&first_measured(r)),
        check_counts(r),
        wall_time(e)
    );
}

fn settings_line(r: &Report) -> String {
    format!(
        "seed {}, {} trials per part{}{}",
        r.settings.seed,
        r.settings.trials,
        if r.settings.quick { ", quick" } else { "" },
        set_suffix(&r.settings.set)
    )
}

/// Markdown for the experiments in `summaries` (in the order given), with figure links
/// relative to `base` (the directory of the Markdown file) and a line for each
/// experiment that has no report. An experiment with a compared run shows both side by
/// side: its table gets a column, and the compared run's checks and figure follow. A fit
/// of `antcov calibrate` (Fig. 9) comes last.
pub fn markdown(
    summaries: &[Summary],
    calibration: Option<(&Calibration, Option<&Path>)>,
    base: &Path,
    command: &str,
) -> String {
    let mut md = format!(
        "# Results: the paper's claims, checked\n\n\
         Generated by `{command}` from the `NAME.json` files of `antcov experiment`; every \
         number below was measured by those runs (seed, trials and parameters are listed \
         with each), and each wall time is the run's own (`NAME.time.json`). Rerun one \
         experiment with `antcov experiment NAME`, or all with `antcov experiment all`. A \
         FAIL is a claim of the paper that our model does not reproduce; it is reported, \
         not tuned away. A check is \"not decided\" when the run cannot settle it, with \
         the reason (too few trials for the test, or an interval that straddles the \
         claim's margin, trials that did not finish, not measured, not applicable). A \
         check \"not comparable: TeamBots' clock\" shows the paper's number in the simulated \
         seconds of TeamBots beside ours and decides nothing: the paper says that clock \
         \"does not correspond to actual time\".\n\n\
         | experiment | paper | measured | checks | wall time |\n|---|---|---|---|---|\n",
    );
    // Each compared pair's labels, worked out once for the summary and the sections.
    let pair_labels: Vec<Option<(String, String)>> = summaries
        .iter()
        .map(|s| match (&s.main, &s.other) {
            (Some(m), Some(o)) => Some(labels(&m.report, &o.report)),
            _ => None,
        })
        .collect();
    for (s, pair) in summaries.iter().zip(&pair_labels) {
        let name = s.name;
        let Some(main) = &s.main else {
            let _ = writeln!(md, "| {name} | | not run | | |");
            continue;
        };
        summary_row(&mut md, name, pair.as_ref().map(|p| p.0.as_str()), main);
        if let (Some(other), Some((_, b))) = (&s.other, pair) {
            summary_row(&mut md, name, Some(b), other);
        }
    }
    if let Some((c, _)) = calibration {
        let fitted =
            c.k.map_or("no k fitted".to_string(), |k| format!("fitted k = {k:.0}"));
        let _ = writeln!(
            md,
            "| [calibrate](#calibrate) (Fig. 9) | k = 170 | {fitted} | | |"
        );
    }
    for (s, pair) in summaries.iter().zip(&pair_labels) {
        let Some(e) = &s.main else { continue };
        let r = &e.report;
        let _ = write!(
            md,
            "\n## {}\n\n**{}** ({}). Paper: {}\n\n",
            r.experiment, r.title, r.source, r.claim
        );
        let other = s
            .other
            .as_ref()
            .zip(pair.as_ref())
            .map(|(o, (a, b))| (o, a, b));
        write_rows(
            &mut md,
            r,
            other
                .as_ref()
                .map(|(o, a, b)| (&o.report, a.as_str(), b.as_str())),
        );
        md.push('\n');
        if let Some((_, a, _)) = &other {
            let _ = writeln!(md, "Checks, {a}:\n");
        }
        write_checks(&mut md, r);
        write_figure(&mut md, e, base);
        if let Some((o, _, b)) = &other {
            let _ = writeln!(md, "Checks, {b}:\n");
            write_checks(&mut md, &o.report);
            write_figure(&mut md, o, base);
        }
        for n in &r.notes {
            let _ = writeln!(md, "- {n}");
        }
        let _ = writeln!(md, "\nParameters ({}):\n", settings_line(r));
        for p in &r.parameters {
            let _ = writeln!(md, "- `{}` = {}: {}", p.name, p.value, p.why);
        }
        if let Some((o, _, b)) = &other {
            let _ = writeln!(
                md,
                "\nThe compared run ({b}): {}, wall time {}.",
                settings_line(&o.report),
                wall_time(o)
            );
        }
    }
    if let Some((c, png)) = calibration {
        write_calibration(&mut md, c, png, base);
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
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("plain"), "plain");
    }
}
