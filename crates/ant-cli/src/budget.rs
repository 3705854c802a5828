//! Resource guards: what a run will allocate, estimated before it starts (results of
//! every trial, trail rasters and coverage patches of the trials in flight, robots), and
//! refused with the estimate and the cap when it would not fit the machine.
//!
//! The cap is `ANTCOV_MAX_MEMORY` (bytes, or with a `K`, `M`, `G` or `T` suffix, from
//! [`MIN_CAP`] to [`MAX_CAP`]) or, by default, half the physical memory. Every subcommand
//! that allocates in proportion to its input reads it first ([`guard`]), so a bad value is
//! refused whatever the run would need.

use std::fmt::Write as _;

use ant_sim::world::World;
use ant_sim::world::schema::TrailSharing;

use crate::error::Usage;

/// The environment variable that sets the cap.
pub const ENV: &str = "ANTCOV_MAX_MEMORY";

/// Smallest cap accepted, bytes: the program itself, before any run, takes a few MiB.
pub const MIN_CAP: u64 = 16 << 20;

/// Largest cap accepted, bytes (1 PiB): far beyond any machine, still exact in an `f64`.
pub const MAX_CAP: u64 = 1 << 50;

/// What the program holds before any run, bytes: its code, libraries, allocator arenas
/// and thread stacks (a 4 × 4 grid run peaks at 6.0 MiB resident, a 5 s arena run at
/// 7.5 MiB). Every estimate includes it.
pub const PROGRAM: f64 = 8.0 * 1024.0 * 1024.0;

/// Set (to anything) to have every estimate printed on stderr, part by part, before it
/// is checked: how the estimates are compared with measured peaks.
pub const SHOW_ENV: &str = "ANTCOV_SHOW_ESTIMATE";

/// Reads and checks the cap: a bad `ANTCOV_MAX_MEMORY` is refused (a usage error naming
/// it and the valid range), before anything runs.
pub fn guard() -> anyhow::Result<()> {
    cap().map(|_| ())
}

/// What one run of `world` holds at its largest: its trail rasters, coverage patches and
/// robots (as `antcov sim` estimates a trial's).
pub fn world_estimate(world: &World) -> Estimate {
    let spec = world.spec();
    let b = world.terrain().bounds();
    let cell = f64::from(spec.trail.cell_size_m);
    let raster = (b.width() / cell).ceil() * (b.height() / cell).ceil() * 2.0;
    let robots = world.robot_count() as f64;
    let rasters = match spec.run.trails {
        TrailSharing::Shared => 1.0,
        TrailSharing::Private => robots,
    };
    let patches = world.patches().counts().total as f64;
    let mut e = Estimate::default();
    e.add(
        format!(
            "trail rasters at trail.cell_size_m = {} ({rasters:.0})",
            spec.trail.cell_size_m
        ),
        raster * rasters,
    )
    .add(
        format!("coverage of {patches:.0} patches (coverage.patch)"),
        patches * 16.0 * 2.0,
    )
    .add(format!("{robots:.0} robots"), robots * 64.0 * 1024.0);
    e
}

/// What a run will allocate, part by part, in bytes (as `f64`, so that no product of
/// counts overflows).
#[derive(Debug, Default)]
pub struct Estimate {
    parts: Vec<(String, f64)>,
}

impl Estimate {
    /// Adds `bytes` for `what` (`"results of 200 trials"`).
    pub fn add(&mut self, what: impl Into<String>, bytes: f64) -> &mut Self {
        self.parts.push((what.into(), bytes));
        self
    }

    /// The sum of the parts, and what the program itself holds ([`PROGRAM`]).
    pub fn total(&self) -> f64 {
        PROGRAM + self.parts.iter().map(|p| p.1).sum::<f64>()
    }

    /// Refuses (a usage error) when the total exceeds the cap, naming the estimate, its
    /// largest parts and the cap.
    pub fn check(&self) -> anyhow::Result<()> {
        let (cap, source) = cap()?;
        let total = self.total();
        if std::env::var_os(SHOW_ENV).is_some() {
            let parts: Vec<String> = self
                .parts
                .iter()
                .map(|(what, b)| format!("{what}: {b:.0}"))
                .collect();
            crate::error::warn(format_args!(
                "antcov: estimate {total:.0} bytes ({})",
                parts.join("; ")
            ));
        }
        if total <= cap as f64 {
            return Ok(());
        }
        let mut parts: Vec<&(String, f64)> = self.parts.iter().filter(|p| p.1 > 0.0).collect();
        parts.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut msg = format!("this run would need about {} of memory (", bytes(total));
        for (i, (what, b)) in parts.iter().take(3).enumerate() {
            let _ = write!(
                msg,
                "{}{what}: {}",
                if i > 0 { ", " } else { "" },
                bytes(*b)
            );
        }
        let _ = write!(
            msg,
            "), more than the cap of {} ({source}): ask for fewer trials, robots or a \
             coarser raster, or raise {ENV}",
            bytes(cap as f64)
        );
        Err(Usage(msg).into())
    }
}

/// Bytes a grid run holds per cell whatever its trials: the grid (free flag and moves)
/// and the list of coverable cells.
const GRID_SHARED_PER_CELL: f64 = 10.0;

/// Bytes a grid trial in flight holds per cell beyond its markings: the rule's
/// thresholds (8) and the coverage bookkeeping (coverable flag, stamp, visits, last
/// visit: 17). Measured on open maps, one trial: 37.5 bytes per cell in all at 2048 × 2048
/// and 29.8 at 4096 × 4096; each further trial in flight 29.7 at 2048 × 2048.
const GRID_TRIAL_PER_CELL: f64 = 25.0;

/// What a grid run of `trials` (`flight` of them at once) holds at its largest, on a grid
/// of `cells` cells with `marking_entries` markings per trial (cells × directions for
/// the edge rules, × robots for private markings) and `robots` robots, timing
/// `coverages` coverages each. `markings` says which flags gave the markings.
pub fn grid_run(
    cells: f64,
    marking_entries: f64,
    markings: &str,
    robots: f64,
    flight: f64,
    trials: u64,
    coverages: usize,
) -> Estimate {
    let mut e = Estimate::default();
    e.add(
        format!("the grid of {cells:.0} cells (--size)"),
        cells * GRID_SHARED_PER_CELL,
    )
    .add(
        format!("markings: {marking_entries:.0} entries{markings} × {flight:.0} trial(s) at once (--threads)"),
        marking_entries * 4.0 * flight,
    )
    .add(
        format!("coverage of {cells:.0} cells (--size) × {flight:.0} trial(s) at once (--threads)"),
        cells * GRID_TRIAL_PER_CELL * flight,
    )
    .add(
        format!("cover times of --trials {trials} × --coverages {coverages}"),
        trials as f64 * (coverages as f64 * 8.0 + 256.0),
    );
    if robots > 1.0 {
        // Each robot's visits per cell, kept with more than one robot.
        e.add(
            format!(
                "visits of --robots {robots:.0} × {cells:.0} cells (--size) × {flight:.0} trial(s) \
                 at once (--threads)"
            ),
            cells * robots * 4.0 * flight,
        );
    }
    e
}

/// The cap in bytes and where it came from.
fn cap() -> anyhow::Result<(u64, String)> {
    if let Some(v) = std::env::var_os(ENV) {
        let text = v.to_string_lossy();
        return match parse_bytes(&text) {
            Some(b) if (MIN_CAP..=MAX_CAP).contains(&b) => Ok((b, format!("{ENV}={text}"))),
            _ => Err(Usage(format!(
                "{ENV}={text} is out of range: expected a number of bytes from 16M ({MIN_CAP}) \
                 to 1024T ({MAX_CAP}), optionally with K, M, G or T (e.g. 8G)"
            ))
            .into()),
        };
    }
    Ok(match physical_memory() {
        Some(total) => (total / 2, "half the physical memory".into()),
        None => (4 << 30, "the physical memory is unknown".into()),
    })
}

/// `12345`, `512M`, `8G`, `1.5T`.
fn parse_bytes(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, unit) = match s.char_indices().find(|(_, c)| c.is_ascii_alphabetic()) {
        Some((i, _)) => s.split_at(i),
        None => (s, ""),
    };
    let scale: f64 = match unit
        .trim()
        .to_ascii_uppercase()
        .trim_end_matches(['B', 'I'])
    {
        "" => 1.0,
        "K" => 1024.0,
        "M" => 1024.0 * 1024.0,
        "G" => 1024.0 * 1024.0 * 1024.0,
        "T" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return None,
    };
    let v: f64 = num.trim().parse().ok()?;
    let b = v * scale;
    (b.is_finite() && b >= 1.0 && b < u64::MAX as f64).then_some(b as u64)
}

/// `MemTotal` of `/proc/meminfo`, in bytes.
fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `1.5 GiB`, `12 MiB`, `3.0e6 TiB`: short, whatever the size.
pub fn bytes(b: f64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b;
    let mut unit = 0;
    while v >= 1024.0 && unit < UNITS.len() - 1 {
        v /= 1024.0;
        unit += 1;
    }
    if v >= 1e4 {
        format!("{v:.1e} {}", UNITS[unit])
    } else if v >= 100.0 || unit == 0 {
        format!("{v:.0} {}", UNITS[unit])
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// The worker threads a run with `threads` (0: one per core, as the Monte Carlo pools
/// size themselves) starts.
pub fn worker_threads(threads: usize) -> usize {
    match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
}

/// The trials in flight at once in a run of `trials` with `threads` (0: one per core).
pub fn in_flight(threads: usize, trials: u64) -> f64 {
    (worker_threads(threads) as f64).min(trials as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_print_short() {
        assert_eq!(parse_bytes("512M"), Some(512 << 20));
        assert_eq!(parse_bytes("8G"), Some(8 << 30));
        assert_eq!(parse_bytes("8GiB"), Some(8 << 30));
        assert_eq!(parse_bytes("1000"), Some(1000));
        assert_eq!(parse_bytes("-1G"), None);
        assert_eq!(parse_bytes("x"), None);
        assert_eq!(bytes(1536.0 * 1024.0 * 1024.0), "1.5 GiB");
        assert_eq!(bytes(2e30), "1.8e18 TiB");
        assert_eq!(bytes(12.0), "12 B");
    }

    #[test]
    fn a_grid_estimate_is_within_twice_the_measured_peaks() {
        // Peaks measured with `/usr/bin/time -f %M antcov grid --world MAP --coverages 1`
        // on open maps (KiB): (side, trials in flight, peak).
        for (side, flight, peak_kib) in [
            (2048.0, 1.0, 157_432.0),
            (2048.0, 2.0, 279_052.0),
            (4096.0, 1.0, 505_700.0),
        ] {
            let cells: f64 = side * side;
            let e = grid_run(cells, cells, "", 1.0, flight, flight as u64, 1).total();
            let peak = peak_kib * 1024.0;
            assert!(e >= peak / 2.0 && e <= 2.0 * peak, "{side}: {e} vs {peak}");
        }
    }
}
