//! The memory estimates the guard checks (`ANTCOV_MAX_MEMORY`) against the peaks runs
//! reach: each within a factor [`FACTOR`] of the peak resident set (`VmHWM` of
//! `/proc/PID/status`, read while the child runs) of `antcov sim` on every bundled world
//! and of `antcov grid` on open maps up to 4096 × 4096, generated in a temporary
//! directory. The estimate is the one the guard computes, printed under
//! `ANTCOV_SHOW_ESTIMATE`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Most an estimate may be off from the measured peak, either way.
const FACTOR: f64 = 2.0;

/// Longest one measured run may take.
const TIMEOUT: Duration = Duration::from_secs(120);

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("antcov-est-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temp dir");
    d
}

/// `VmHWM` of a process, bytes, if it still has one.
fn vm_hwm(pid: u32) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    Some(kib * 1024.0)
}

/// The estimate the guard printed on `stderr`, bytes.
fn printed_estimate(stderr: &str) -> f64 {
    stderr
        .lines()
        .find_map(|l| l.strip_prefix("antcov: estimate "))
        .and_then(|rest| rest.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| panic!("no estimate printed: {stderr}"))
}

/// Runs `antcov ARGS` to its end, polling its peak resident set; the estimate and the
/// peak, bytes.
fn measure(args: &[&str]) -> (f64, f64) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .env("ANTCOV_SHOW_ESTIMATE", "1")
        .env_remove("ANTCOV_MAX_MEMORY")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("antcov starts");
    let pid = child.id();
    let started = Instant::now();
    let mut peak: f64 = 0.0;
    loop {
        // Read before asking whether it exited, so the last reading is from its end.
        if let Some(hwm) = vm_hwm(pid) {
            peak = peak.max(hwm);
        }
        if child.try_wait().expect("the child's status").is_some() {
            break;
        }
        assert!(started.elapsed() < TIMEOUT, "{args:?} took too long");
        std::thread::sleep(Duration::from_millis(2));
    }
    let out = child.wait_with_output().expect("the child's output");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {stderr}");
    assert!(peak > 0.0, "{args:?}: no VmHWM read");
    (printed_estimate(&stderr), peak)
}

fn within(args: &[&str]) -> String {
    let (estimate, peak) = measure(args);
    let ratio = estimate / peak;
    let line = format!(
        "{}: estimate {:.1} MiB, peak {:.1} MiB, ratio {ratio:.2}",
        args.join(" "),
        estimate / 1048576.0,
        peak / 1048576.0
    );
    eprintln!("{line}");
    assert!(
        (1.0 / FACTOR..=FACTOR).contains(&ratio),
        "{line}: not within {FACTOR}x"
    );
    line
}

/// Every bundled world, for long enough (600 simulated s) that the trails have reached
/// most of the raster the estimate counts.
#[test]
fn sim_estimates_are_within_twice_the_peak_on_the_bundled_worlds() {
    for world in [
        "arena-2x2.5",
        "arena-3x4.5",
        "l-room",
        "u-room",
        "offices",
        "terrain-10x10",
        "factory-25x25",
    ] {
        within(&["sim", world, "--duration", "600"]);
    }
}

/// An open map `side` × `side` in `d`.
fn open_map(d: &Path, side: usize) -> PathBuf {
    let p = d.join(format!("open-{side}.txt"));
    let mut row = ".".repeat(side);
    row.push('\n');
    std::fs::write(&p, row.repeat(side)).expect("a map");
    p
}

/// Open maps up to 4096 × 4096, one trial and two at once.
#[test]
fn grid_estimates_are_within_twice_the_peak_up_to_4096() {
    let d = dir("grid");
    for side in [256, 1024, 2048, 4096] {
        let map = open_map(&d, side);
        let map = map.to_str().expect("a UTF-8 temp path");
        let base = [
            "grid",
            "--world",
            map,
            "--coverages",
            "1",
            "--max-steps",
            "100000",
        ];
        within(&[&base[..], &["--trials", "1", "--threads", "1"]].concat());
        if side <= 2048 {
            within(&[&base[..], &["--trials", "2", "--threads", "2"]].concat());
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}
