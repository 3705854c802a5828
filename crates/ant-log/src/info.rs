//! What a user wants to know first about a log (`antcov info`): its run, how it ended,
//! its coverages, faults and messages, as a serde value and as text.

use std::collections::BTreeMap;
use std::fmt;

use ant_sim::sim::EventKind;
use serde::Serialize;

use crate::error::Result;
use crate::grid::GridLogContents;
use crate::reader::{LogContents, Records};

/// The summary of a log of either kind.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum LogInfo {
    /// A physics run's log.
    Physics(Info),
    /// A grid run's log.
    Grid(GridInfo),
}

/// The summary of a physics run's log.
#[derive(Debug, Clone, Serialize)]
pub struct Info {
    /// The file, as the caller named it.
    pub file: String,
    /// The antcov version that wrote it.
    pub antcov: String,
    /// The world's name.
    pub world: String,
    /// Where the world came from (bundled, a file).
    pub origin: String,
    /// Robots at the start.
    pub robots: usize,
    /// The master seed.
    pub seed: u64,
    /// The trial index.
    pub trial: u64,
    /// The scenario's hash, hexadecimal.
    pub scenario_hash: String,
    /// Simulated seconds the log covers.
    pub simulated_seconds: f64,
    /// Physics steps the log covers.
    pub steps: u64,
    /// Why the run stopped, from the end record.
    pub ended: Option<String>,
    /// Why reading stopped before the end of the file, for a log cut short.
    pub truncated: Option<String>,
    /// Cover time of each completed coverage, seconds.
    pub cover_times: Vec<f64>,
    /// The faults applied or skipped, in words.
    pub faults: Vec<String>,
    /// Commands recorded.
    pub commands: usize,
    /// Events recorded.
    pub events: usize,
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
}

/// The summary of the log in `bytes`, which the caller calls `file`.
pub fn summarize(file: &str, bytes: &[u8]) -> Result<LogInfo> {
    let records = Records::read(bytes)?;
    if GridLogContents::is_grid(&records) {
        return Ok(LogInfo::Grid(grid_info(
            file,
            &GridLogContents::from_records(records)?,
        )));
    }
    let log = LogContents::from_records(records)?;
    let s = &log.scenario;
    let dt = s.world().spec().run.dt;
    let steps = log.last_step();
    Ok(LogInfo::Physics(Info {
        file: file.to_owned(),
        antcov: log.version.clone(),
        world: s.world().spec().name.clone(),
        origin: s.world().origin().to_owned(),
        robots: s.world().robot_count(),
        seed: s.seed(),
        trial: s.trial(),
        scenario_hash: format!("{:016x}", s.hash()?),
        simulated_seconds: log.end.as_ref().map_or(steps as f64 * dt, |e| e.time),
        steps,
        ended: log.end.as_ref().map(|e| e.reason.clone()),
        truncated: log.truncated.clone(),
        cover_times: log
            .events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::CoverageCompleted { cover_time, .. } => Some(cover_time),
                _ => None,
            })
            .collect(),
        faults: log
            .events
            .iter()
            .filter(|e| {
                matches!(
                    e.kind,
                    EventKind::Fault { .. } | EventKind::FaultSkipped { .. }
                )
            })
            .map(ToString::to_string)
            .collect(),
        commands: log.commands().len(),
        events: log.events.len(),
        messages: owned(log.counts()),
    }))
}

fn owned(counts: BTreeMap<&str, u64>) -> BTreeMap<String, u64> {
    counts.into_iter().map(|(k, v)| (k.to_owned(), v)).collect()
}

impl fmt::Display for LogInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Physics(i) => i.fmt(f),
            Self::Grid(i) => i.fmt(f),
        }
    }
}

impl fmt::Display for Info {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let info = self;
        writeln!(out, "{}", info.file)?;
        writeln!(
            out,
            "  world      {} ({}), {} robot(s), seed {}, trial {}, scenario {}",
            info.world, info.origin, info.robots, info.seed, info.trial, info.scenario_hash
        )?;
        writeln!(out, "  written by antcov {}", info.antcov)?;
        let ended = ending(info.ended.as_deref(), info.truncated.as_deref());
        writeln!(
            out,
            "  simulated  {:.1} s ({} steps), {ended}",
            info.simulated_seconds, info.steps
        )?;
        let times: Vec<String> = info.cover_times.iter().map(|t| format!("{t:.1}")).collect();
        writeln!(
            out,
            "  coverages  {}{}",
            info.cover_times.len(),
            if times.is_empty() {
                String::new()
            } else {
                format!(", cover times {} s", times.join(", "))
            }
        )?;
        writeln!(out, "  faults     {}", info.faults.len())?;
        for f in &info.faults {
            writeln!(out, "    {f}")?;
        }
        writeln!(
            out,
            "  commands   {}, events {}",
            info.commands, info.events
        )?;
        writeln!(out, "  messages")?;
        for (topic, n) in &info.messages {
            writeln!(out, "    {topic:<20} {n}")?;
        }
        Ok(())
    }
}

/// The summary of a grid run's log.
#[derive(Debug, Clone, Serialize)]
pub struct GridInfo {
    /// The file, as the caller named it.
    pub file: String,
    /// The antcov version that wrote it.
    pub antcov: String,
    /// Always `"grid"`.
    pub kind: &'static str,
    /// The grid rule.
    pub rule: String,
    /// Modified node counting's k, if that is the rule.
    pub k: Option<u32>,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// 4 or 8.
    pub connectivity: u8,
    /// Robots.
    pub robots: usize,
    /// `"shared"` or `"private"`.
    pub markings: &'static str,
    /// How the robots start.
    pub start: String,
    /// The master seed.
    pub seed: u64,
    /// Trial 0's seed, the one logged.
    pub trial_seed: u64,
    /// Coverages the run asked for.
    pub coverages_asked: usize,
    /// Rounds the log covers.
    pub rounds: u64,
    /// Robot steps, from the end record.
    pub robot_steps: Option<u64>,
    /// Why the run stopped, from the end record.
    pub ended: Option<String>,
    /// Why reading stopped before the end of the file, for a log cut short.
    pub truncated: Option<String>,
    /// Cover time of each completed coverage, rounds.
    pub cover_times: Vec<f64>,
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
}

fn grid_info(file: &str, log: &GridLogContents) -> GridInfo {
    let r = &log.run;
    let lines: Vec<&str> = r.map.lines().collect();
    GridInfo {
        file: file.to_owned(),
        antcov: log.version.clone(),
        kind: "grid",
        rule: r.rule.clone(),
        k: r.k,
        width: lines.iter().map(|l| l.chars().count()).max().unwrap_or(0),
        height: lines.len(),
        connectivity: r.connectivity,
        robots: r.robots,
        markings: if r.shared { "shared" } else { "private" },
        start: r.start.clone(),
        seed: r.seed,
        trial_seed: r.trial_seed,
        coverages_asked: r.coverages,
        rounds: log.last_round(),
        robot_steps: log.end.as_ref().map(|e| e.robot_steps),
        ended: log.end.as_ref().map(|e| e.reason.clone()),
        truncated: log.truncated.clone(),
        cover_times: log.cover_times(),
        messages: owned(log.counts()),
    }
}

impl fmt::Display for GridInfo {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let info = self;
        let k = info.k.map(|k| format!(", k = {k}")).unwrap_or_default();
        writeln!(out, "{} (grid run)", info.file)?;
        writeln!(
            out,
            "  grid       {} on {}x{}{k}, {}-connected, {} robot(s), {} markings, start {}",
            info.rule,
            info.width,
            info.height,
            info.connectivity,
            info.robots,
            info.markings,
            info.start
        )?;
        writeln!(
            out,
            "  seed       {} (trial 0's seed {})",
            info.seed, info.trial_seed
        )?;
        writeln!(out, "  written by antcov {}", info.antcov)?;
        let ended = ending(info.ended.as_deref(), info.truncated.as_deref());
        writeln!(out, "  rounds     {}, {ended}", info.rounds)?;
        let shown: Vec<String> = info
            .cover_times
            .iter()
            .take(20)
            .map(|t| format!("{t:.0}"))
            .collect();
        let more = if info.cover_times.len() > 20 {
            format!(", ... ({} more)", info.cover_times.len() - 20)
        } else {
            String::new()
        };
        writeln!(
            out,
            "  coverages  {} of {}{}",
            info.cover_times.len(),
            info.coverages_asked,
            if shown.is_empty() {
                String::new()
            } else {
                format!(", cover times {}{more} rounds", shown.join(", "))
            }
        )?;
        writeln!(out, "  messages")?;
        for (topic, n) in &info.messages {
            writeln!(out, "    {topic:<20} {n}")?;
        }
        Ok(())
    }
}

/// How a log ended, in words: its end record's reason, or why it has none.
fn ending(ended: Option<&str>, truncated: Option<&str>) -> String {
    match (ended, truncated) {
        (Some(r), _) => format!("ended: {r}"),
        (None, Some(t)) => format!("cut short, no end record ({t})"),
        (None, None) => "no end record".to_owned(),
    }
}
