//! `antcov experiment`: run the paper's experiments by name (or `all`), print paper vs
//! measured, write `NAME.json`, `NAME.csv` and `NAME.png`, and optionally a Markdown
//! summary of every report in the output directory.
//!
//! Ctrl-C stops a run cleanly: trials that have not started are skipped, the finished ones
//! are summarised and written as usual (marked incomplete, with what is missing), and the
//! command exits with 130. A second Ctrl-C exits at once. With `--check` a failed claim,
//! or one that a complete run could not decide (too few trials, not measured, not
//! applicable), makes it exit with 3 once everything is written; a check marked "not
//! comparable" (the paper's number in TeamBots' clock) does not.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use ant_sim::experiments::{self, Context, EXPERIMENTS, Spec};
use anyhow::Context as _;

use crate::cli::ExperimentArgs;
use crate::error::{ClaimsFailed, Interrupted, Usage, usage, warn};
use crate::experiments::progress::Bars;
use crate::experiments::{logs, output, plot};

/// Set by Ctrl-C (and by the hidden `--interrupt-after-trials`).
static STOP: AtomicBool = AtomicBool::new(false);

/// Runs `antcov experiment`.
pub fn run(args: ExperimentArgs) -> anyhow::Result<()> {
    // A bad cap is refused whatever is asked, as by every command that allocates.
    crate::budget::guard()?;
    if args.list {
        return print_list(&mut crate::error::stdout()).map_err(Into::into);
    }
    if args.replot {
        replot(&args.out)?;
    }
    let specs = selected(args.name.as_deref())?;
    if let [spec] = specs.as_slice() {
        spec.check_settings(&args.set)
            .or_else(|e| usage(format_args!("--set {e}")))?;
    }
    let log_dirs = prepare(&args, &specs)?;
    if !specs.is_empty() {
        crate::signals::install(
            &STOP,
            "after the running trials; finished parts will be written",
        );
    }
    let bars = Bars::new(&STOP, args.interrupt_after_trials);
    let threads = crate::budget::worker_threads(args.threads);
    let ctx = Context {
        trials: args.trials,
        seed: args.seed,
        threads: args.threads,
        quick: args.quick,
        stop: &STOP,
        observer: &bars,
        settings: &args.set,
        logs: &(),
        source: ant_sim::experiments::trial_source::TrialSource::Local,
    };
    let mut stdout = crate::error::stdout();
    let mut outcome = Outcome::default();
    for (i, spec) in specs.iter().enumerate() {
        if ctx.stopped() {
            outcome.not_run.extend(specs[i..].iter().map(|s| s.name));
            break;
        }
        let (report, timing) = run_one(&args, spec, &ctx, threads, log_dirs.get(i), &mut outcome)?;
        write_outputs(&args.out, spec.name, &report, &timing, &mut stdout)?;
        outcome.failed_claims.extend(unsettled(spec.name, &report));
        if !report.complete {
            outcome
                .incomplete
                .push(format!("{} ({})", spec.name, report.missing.join("; ")));
        }
    }
    if let Some(md) = &args.markdown {
        write_markdown(md, &args.out, args.compare.as_deref())?;
        warn(format_args!("wrote {}", md.display()));
    }
    outcome.end(ctx.stopped(), args.check)
}

/// The settings `spec` runs with: all of them, or none (with a warning) for an experiment
/// of `all` that loads no world and so would report settings that changed nothing.
fn settings_of<'a>(
    spec: &Spec,
    settings: &'a [ant_sim::world::Setting],
) -> &'a [ant_sim::world::Setting] {
    match spec.check_settings(settings) {
        Ok(()) => settings,
        Err(e) => {
            warn(format_args!(
                "antcov: --set not applied to {}: {e}",
                spec.name
            ));
            &[]
        }
    }
}

/// Checks the flags and prepares every output before anything runs: the trial budget, the
/// report files, the Markdown file, the `--compare` directory and the log directories
/// (one per experiment, returned in order).
fn prepare(args: &ExperimentArgs, specs: &[&'static Spec]) -> anyhow::Result<Vec<PathBuf>> {
    if let Some(trials) = args.trials {
        // An experiment keeps every trial's series (cover times, covered fractions).
        crate::budget::Estimate::default()
            .add(
                format!("results of {trials} trial(s) per part"),
                trials as f64 * 16.0 * 1024.0,
            )
            .check()
            .map_err(|e| e.context(format!("--trials {trials}")))?;
    }
    let paths: Vec<PathBuf> = specs
        .iter()
        .flat_map(|s| {
            let [json, csv, png] = output::files(&args.out, s.name);
            [json, csv, png, output::timing_file(&args.out, s.name)]
        })
        .collect();
    if !specs.is_empty() {
        output::prepare(&args.out, &paths, args.force)?;
    }
    if let Some(md) = &args.markdown {
        prepare_markdown(md, args.force)?;
    }
    if let Some(dir) = &args.compare {
        check_compare(dir)?;
    }
    if args.log_dir.is_some() {
        logs::check_flags(&args.log_topics, &args.log_rate)?;
    }
    match &args.log_dir {
        Some(dir) => specs
            .iter()
            .map(|s| logs::prepare(dir, s.name, args.force))
            .collect(),
        None => Ok(Vec::new()),
    }
}

/// What the experiments run so far left to report at the end.
#[derive(Default)]
struct Outcome {
    not_run: Vec<&'static str>,
    incomplete: Vec<String>,
    failed_logs: usize,
    failed_claims: Vec<String>,
}

impl Outcome {
    /// The exit: interrupted (saying what is incomplete or not run), trial logs that could
    /// not be written, or with `check` claims that failed or were not decided.
    fn end(self, stopped: bool, check: bool) -> anyhow::Result<()> {
        let failed_logs = self.failed_logs;
        if failed_logs > 0 && !stopped {
            anyhow::bail!(
                "{failed_logs} trial log(s) could not be written (see above); the reports were written"
            );
        }
        if stopped {
            let mut msg = String::from("interrupted");
            if !self.incomplete.is_empty() {
                msg += &format!("; written but incomplete: {}", self.incomplete.join(", "));
            }
            if !self.not_run.is_empty() {
                msg += &format!("; not run: {}", self.not_run.join(", "));
            }
            return Err(Interrupted(msg).into());
        }
        if check && !self.failed_claims.is_empty() {
            return Err(ClaimsFailed(format!(
                "--check: {} claim(s) failed or not decided: {}",
                self.failed_claims.len(),
                self.failed_claims.join("; ")
            ))
            .into());
        }
        Ok(())
    }
}

/// Runs one experiment, logging its trials into `log_dir` if given, and says how the logs
/// went (their failures counted in `outcome`); its report, or its error once the logs are
/// accounted for.
fn run_one(
    args: &ExperimentArgs,
    spec: &Spec,
    ctx: &Context<'_>,
    threads: usize,
    log_dir: Option<&PathBuf>,
    outcome: &mut Outcome,
) -> anyhow::Result<(experiments::Report, output::Timing)> {
    let trial_logs = log_dir.map(|d| {
        logs::ExperimentLogs::new(
            d.clone(),
            args.log_trials,
            &args.log_topics,
            &args.log_rate,
            args.force,
        )
    });
    let ctx = Context {
        logs: match &trial_logs {
            Some(l) => l,
            None => &(),
        },
        settings: settings_of(spec, ctx.settings),
        ..*ctx
    };
    let started = Instant::now();
    let report = (spec.run)(&ctx).with_context(|| format!("experiment {}", spec.name));
    let timing = output::Timing {
        experiment: spec.name.to_string(),
        wall_seconds: started.elapsed().as_secs_f64(),
        threads,
        antcov_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    if let (Some(l), Some(dir)) = (trial_logs, log_dir) {
        let (files, errors) = l.into_outcome();
        warn(format_args!(
            "logged {} trial(s) into {}",
            files.len(),
            dir.display()
        ));
        for e in &errors {
            warn(format_args!("antcov: a log was not written: {e}"));
        }
        if !errors.is_empty() {
            outcome.failed_logs += errors.len();
        }
    }
    Ok((report?, timing))
}

/// Writes the report of experiment `name` into `out` (JSON, CSV, PNG, its timing apart),
/// prints its table and says what was written.
fn write_outputs(
    out: &Path,
    name: &str,
    report: &experiments::Report,
    timing: &output::Timing,
    stdout: &mut impl Write,
) -> anyhow::Result<()> {
    let [json, csv, png] = output::files(out, name);
    output::write_json(&json, report)?;
    output::write_csv(&csv, report)?;
    plot::draw(report, &png)?;
    let time = output::timing_file(out, name);
    output::write_timing(&time, timing)?;
    output::print_table(stdout, report)?;
    writeln!(stdout)?;
    warn(format_args!(
        "{} took {}; wrote {}, {}, {}, {}",
        name,
        timing.describe(),
        json.display(),
        csv.display(),
        png.display(),
        time.display()
    ));
    Ok(())
}

/// The claims of `report` that make `--check` fail, as `NAME: claim (why)`: every failed
/// check, and every check not decided for any reason but an interruption (an interrupted
/// run exits 130 on its own). A check not comparable (the paper's number in TeamBots'
/// clock) decides nothing, so it neither fails `--check` nor counts as passed.
fn unsettled(name: &str, report: &experiments::Report) -> Vec<String> {
    use experiments::report::{Reason, Verdict};
    report
        .checks
        .iter()
        .filter_map(|c| match &c.verdict {
            Verdict::Pass
            | Verdict::NotComparable { .. }
            | Verdict::NotDecided {
                reason: Reason::Interrupted,
            } => None,
            Verdict::Fail => Some(format!("{name}: {} (failed)", c.claim)),
            Verdict::NotDecided { reason } => Some(format!(
                "{name}: {} (not decided: {})",
                c.claim,
                reason.describe()
            )),
        })
        .collect()
}

/// The experiments `name` asks for: one, or for `all` every one that `all` runs.
fn selected(name: Option<&str>) -> anyhow::Result<Vec<&'static Spec>> {
    match name {
        None => Ok(Vec::new()),
        Some("all") => Ok(EXPERIMENTS.iter().filter(|s| s.in_all).collect()),
        Some(name) => match experiments::find(name) {
            None => usage(format!(
                "unknown experiment {name:?}: expected one of {}, or all",
                experiments::names()
            )),
            Some(spec) => Ok(vec![spec]),
        },
    }
}

fn print_list(out: &mut impl Write) -> std::io::Result<()> {
    let w = EXPERIMENTS.iter().map(|s| s.name.len()).max().unwrap_or(4);
    writeln!(out, "{:<w$}  claim (source) / what is checked", "name")?;
    for s in EXPERIMENTS {
        writeln!(out, "{:<w$}  {} ({})", s.name, s.claim, s.source)?;
        writeln!(out, "{:<w$}  checks: {}", "", s.checks)?;
        if !s.in_all {
            writeln!(out, "{:<w$}  not run by `all`: run it by its name", "")?;
        }
    }
    Ok(())
}

fn prepare_markdown(md: &Path, force: bool) -> anyhow::Result<()> {
    crate::output_file::refuse_special(md).context("--markdown")?;
    if !force && md.exists() {
        return Err(Usage(format!(
            "{} exists: pass --force to overwrite it",
            md.display()
        ))
        .into());
    }
    if let Some(dir) = md.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| {
            format!(
                "--markdown {}: cannot create directory {}",
                md.display(),
                dir.display()
            )
        })?;
    }
    crate::output_file::check_writable(md)
        .with_context(|| format!("--markdown {}: cannot write there", md.display()))
}

/// Refuses a `--compare` directory that holds no experiment's report, before anything runs.
fn check_compare(dir: &Path) -> anyhow::Result<()> {
    if !dir.is_dir() {
        return Err(Usage(format!("--compare {}: not a directory", dir.display())).into());
    }
    if !EXPERIMENTS
        .iter()
        .any(|s| output::files(dir, s.name)[0].exists())
    {
        return Err(Usage(format!(
            "--compare {}: no NAME.json of an experiment there (expected one of {})",
            dir.display(),
            experiments::names()
        ))
        .into());
    }
    Ok(())
}

/// Redraws the figure of every report in `out`; an error if there is none.
fn replot(out: &Path) -> anyhow::Result<()> {
    let mut redrawn = 0;
    for s in EXPERIMENTS {
        let [json, _, png] = output::files(out, s.name);
        if json.exists() {
            plot::draw(&output::read_json(&json)?, &png)?;
            warn(format_args!("redrew {}", png.display()));
            redrawn += 1;
        }
    }
    if redrawn == 0 {
        anyhow::bail!(
            "--out {}: nothing to replot: no NAME.json of an experiment there (expected one \
             of {})",
            out.display(),
            experiments::names()
        );
    }
    Ok(())
}

/// The run of experiment `name` in `dir`, if there is one.
fn entry(dir: &Path, name: &str) -> anyhow::Result<Option<output::Entry>> {
    let [json, _, png] = output::files(dir, name);
    if !json.exists() {
        return Ok(None);
    }
    Ok(Some(output::Entry {
        report: output::read_json(&json)?,
        png,
        timing: output::read_timing(&output::timing_file(dir, name))?,
    }))
}

/// Writes the Markdown summary of every `NAME.json` in `out` to `md`, beside the run of
/// the same experiment in `compare` where there is one, and the fit in `calibrate.json`
/// (with `fig9.png`) if `out` holds one.
fn write_markdown(md: &Path, out: &Path, compare: Option<&Path>) -> anyhow::Result<()> {
    let mut summaries = Vec::new();
    for s in EXPERIMENTS {
        let main = entry(out, s.name)?;
        let other = match (compare, &main) {
            (Some(dir), Some(_)) => entry(dir, s.name)?,
            _ => None,
        };
        summaries.push(output::Summary {
            name: s.name,
            main,
            other,
        });
    }
    let base = md
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let [fit, fig9] = output::calibration_files(out);
    let calibration = output::read_calibration(&fit)?;
    let fig9 = fig9.exists().then_some(fig9);
    let compared = compare.map_or(String::new(), |c| format!(" --compare {}", c.display()));
    let command = format!(
        "antcov experiment --out {}{compared} --markdown {}",
        out.display(),
        md.display()
    );
    crate::output_file::write(
        md,
        output::markdown(
            &summaries,
            calibration.as_ref().map(|c| (c, fig9.as_deref())),
            base,
            &command,
        )
        .as_bytes(),
    )
    .with_context(|| format!("cannot write {}", md.display()))
}
