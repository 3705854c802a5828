//! `antcov info LOG`: what a user wants to know first about an MCAP log.

use std::io::Write;

use ant_sim::sim::EventKind;
use anyhow::Context as _;
use serde::Serialize;

use crate::cli::InfoArgs;
use crate::mcap_log::grid::GridLogContents;
use crate::mcap_log::reader::{LogContents, Records};

#[derive(Serialize)]
struct Info<'a> {
    file: String,
    antcov: &'a str,
    world: &'a str,
    origin: &'a str,
    robots: usize,
    seed: u64,
    trial: u64,
    scenario_hash: String,
    simulated_seconds: f64,
    steps: u64,
    ended: Option<&'a str>,
    truncated: Option<&'a str>,
    cover_times: Vec<f64>,
    faults: Vec<String>,
    commands: usize,
    events: usize,
    messages: std::collections::BTreeMap<&'a str, u64>,
}

/// Runs `antcov info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let bytes =
        std::fs::read(&args.log).with_context(|| format!("cannot read {}", args.log.display()))?;
    let records = Records::read(&bytes).with_context(|| format!("{}", args.log.display()))?;
    if GridLogContents::is_grid(&records) {
        let log = GridLogContents::from_records(records)
            .with_context(|| format!("{}", args.log.display()))?;
        return grid_info(&args, &log);
    }
    let log =
        LogContents::from_records(records).with_context(|| format!("{}", args.log.display()))?;
    let s = &log.scenario;
    let dt = s.world().spec().run.dt;
    let steps = log.last_step();
    let info = Info {
        file: args.log.display().to_string(),
        antcov: &log.version,
        world: &s.world().spec().name,
        origin: s.world().origin(),
        robots: s.world().robot_count(),
        seed: s.seed(),
        trial: s.trial(),
        scenario_hash: format!("{:016x}", s.hash()?),
        simulated_seconds: log.end.as_ref().map_or(steps as f64 * dt, |e| e.time),
        steps,
        ended: log.end.as_ref().map(|e| e.reason.as_str()),
        truncated: log.truncated.as_deref(),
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
        messages: log.counts(),
    };
    let mut out = crate::error::stdout();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &info)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "{}", info.file)?;
    writeln!(
        out,
        "  world      {} ({}), {} robot(s), seed {}, trial {}, scenario {}",
        info.world, info.origin, info.robots, info.seed, info.trial, info.scenario_hash
    )?;
    writeln!(out, "  written by antcov {}", info.antcov)?;
    let ended = ending(info.ended, info.truncated);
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

#[derive(Serialize)]
struct GridInfo<'a> {
    file: String,
    antcov: &'a str,
    kind: &'static str,
    rule: &'a str,
    k: Option<u32>,
    width: usize,
    height: usize,
    connectivity: u8,
    robots: usize,
    markings: &'static str,
    start: &'a str,
    seed: u64,
    trial_seed: u64,
    coverages_asked: usize,
    rounds: u64,
    robot_steps: Option<u64>,
    ended: Option<&'a str>,
    truncated: Option<&'a str>,
    cover_times: Vec<f64>,
    messages: std::collections::BTreeMap<&'a str, u64>,
}

/// `antcov info` of a grid log.
fn grid_info(args: &InfoArgs, log: &GridLogContents) -> anyhow::Result<()> {
    let r = &log.run;
    let lines: Vec<&str> = r.map.lines().collect();
    let info = GridInfo {
        file: args.log.display().to_string(),
        antcov: &log.version,
        kind: "grid",
        rule: &r.rule,
        k: r.k,
        width: lines.iter().map(|l| l.chars().count()).max().unwrap_or(0),
        height: lines.len(),
        connectivity: r.connectivity,
        robots: r.robots,
        markings: if r.shared { "shared" } else { "private" },
        start: &r.start,
        seed: r.seed,
        trial_seed: r.trial_seed,
        coverages_asked: r.coverages,
        rounds: log.last_round(),
        robot_steps: log.end.as_ref().map(|e| e.robot_steps),
        ended: log.end.as_ref().map(|e| e.reason.as_str()),
        truncated: log.truncated.as_deref(),
        cover_times: log.cover_times(),
        messages: log.counts(),
    };
    let mut out = crate::error::stdout();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &info)?;
        writeln!(out)?;
        return Ok(());
    }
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
    let ended = ending(info.ended, info.truncated);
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

/// How a log ended, in words: its end record's reason, or why it has none.
fn ending(ended: Option<&str>, truncated: Option<&str>) -> String {
    match (ended, truncated) {
        (Some(r), _) => format!("ended: {r}"),
        (None, Some(t)) => format!("cut short, no end record ({t})"),
        (None, None) => "no end record".to_owned(),
    }
}
