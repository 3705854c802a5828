//! Signals on real processes: SIGINT and SIGTERM stop `antcov sim` and `antcov
//! experiment` cleanly, a second signal during the writes quits at once, SIGKILL kills;
//! after each, every file under its final name parses completely, and a killed trace's
//! temporary file holds only complete rows.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("signals")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success(), "kill {name}");
}

/// The temporary file of `name` being written in `d` (`.STEM.XXXXXX.tmp.EXT`).
fn temporary(d: &Path, stem: &str) -> Option<PathBuf> {
    std::fs::read_dir(d)
        .ok()?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&format!(".{stem}.")) && n.contains(".tmp"))
        })
}

/// Waits until the trace's temporary file in `d` holds at least `bytes`.
fn wait_for_rows(d: &Path, bytes: u64) -> PathBuf {
    let start = Instant::now();
    loop {
        if let Some(p) = temporary(d, "trace")
            && std::fs::metadata(&p).is_ok_and(|m| m.len() >= bytes)
        {
            return p;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows written"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Every line of a trace is a whole row: the header, then seven fields each.
fn assert_whole_rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "{} ends mid-row", path.display());
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time,robot,x,y,heading_deg,covered,coverages")
    );
    let mut rows = 0;
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 7, "{line:?} in {}", path.display());
        assert!(fields.iter().all(|f| f.parse::<f64>().is_ok()), "{line:?}");
        rows += 1;
    }
    rows
}

fn long_sim(d: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args([
            "sim",
            "arena-2x2.5",
            "--duration",
            "1000000",
            "--trials",
            "3",
            "--threads",
            "2",
            "--json",
            "--trace",
            s(&d.join("trace.csv")),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("antcov starts")
}

#[test]
fn sim_stops_on_sigint_and_sigterm_and_reports_the_finished_trials() {
    for sig in ["-INT", "-TERM"] {
        let d = dir(&format!("sim{sig}"));
        let child = long_sim(&d);
        wait_for_rows(&d, 128 << 10);
        signal(&child, sig);
        let out = child.wait_with_output().expect("antcov ends");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{sig}: {err}");
        assert!(err.contains("interrupted"), "{err}");
        let report: serde_json::Value =
            serde_json::from_slice(&out.stdout).expect("stdout is one complete JSON object");
        let incomplete = &report["incomplete"];
        assert_eq!(incomplete["finished"], 0, "{incomplete}");
        assert_eq!(
            incomplete["cut_short"].as_array().map(Vec::len),
            Some(2),
            "two trials ran on the two threads: {incomplete}"
        );
        assert_eq!(incomplete["not_started"], 1);
        // The trace is closed on a row boundary and renamed into place.
        assert!(assert_whole_rows(&d.join("trace.csv")) > 1000);
        assert!(temporary(&d, "trace").is_none(), "no temporary file left");
    }
}

#[test]
fn a_killed_sim_leaves_no_trace_under_its_name_and_only_whole_rows() {
    let d = dir("sim-kill");
    let mut child = long_sim(&d);
    let tmp = wait_for_rows(&d, 200 << 10);
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    assert!(!d.join("trace.csv").exists());
    assert!(assert_whole_rows(&tmp) > 1000);
    // The debris does not stop a rerun.
    let out = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args([
            "sim",
            "arena-2x2.5",
            "--duration",
            "2",
            "--trace",
            s(&d.join("trace.csv")),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(assert_whole_rows(&d.join("trace.csv")) > 0);
}

/// The number of fields of a CSV line whose quoted fields may hold commas (a series
/// named "simulated Pebbles, no cleaning").
fn csv_fields(line: &str) -> usize {
    let mut quoted = false;
    1 + line
        .chars()
        .filter(|&c| {
            if c == '"' {
                quoted = !quoted;
            }
            c == ',' && !quoted
        })
        .count()
}

/// Every file under a final name in `d` parses completely: JSON, CSV with the header's
/// field count on every line, PNG from its signature to its `IEND` chunk.
fn assert_complete_files(d: &Path) -> usize {
    let mut n = 0;
    for entry in std::fs::read_dir(d).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue; // a temporary file of a write that was cut short
        }
        let bytes = std::fs::read(&path).unwrap();
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => {
                serde_json::from_slice::<serde_json::Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            Some("csv") => {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.ends_with('\n'), "{name}");
                let mut lines = text.lines();
                let width = lines.next().unwrap().split(',').count();
                for l in lines {
                    assert_eq!(csv_fields(l), width, "{name}: {l}");
                }
            }
            Some("png") => {
                assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{name}");
                assert!(bytes.ends_with(b"IEND\xaeB`\x82"), "{name} is cut short");
            }
            Some("md") => assert!(!bytes.is_empty(), "{name}"),
            _ => panic!("unexpected file {name}"),
        }
        n += 1;
    }
    n
}

#[test]
fn csv_fields_skip_commas_inside_quotes() {
    assert_eq!(csv_fields("a,b,c"), 3);
    assert_eq!(csv_fields("\"x, y\",1,2"), 3);
    assert_eq!(csv_fields("\"say \"\"a, b\"\"\",1"), 2);
}

#[test]
fn an_experiment_stopped_by_signals_leaves_only_complete_files() {
    // The first signal stops the trials and the finished parts are written; a second one a
    // moment later quits at once, possibly in the middle of a write. Whatever it cut,
    // every file under its final name is whole.
    let mut written = 0;
    for (i, (first, second, delay_ms)) in [
        ("-INT", "-INT", 0),
        ("-INT", "-INT", 20),
        ("-TERM", "-TERM", 60),
        ("-INT", "-TERM", 150),
        ("-TERM", "-INT", 400),
    ]
    .into_iter()
    .enumerate()
    {
        let d = dir(&format!("experiment-{i}"));
        let md = d.join("summary.md");
        let child = Command::new(env!("CARGO_BIN_EXE_antcov"))
            .args([
                "experiment",
                "all",
                "--quick",
                "--out",
                s(&d),
                "--markdown",
                s(&md),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut child = child;
        wait_for_reports(&d, 1 + i % 2, &mut child);
        signal(&child, first);
        // The pause between the two signals is the point: it moves where the second one
        // lands among the writes (at once, mid-write, after them).
        std::thread::sleep(Duration::from_millis(delay_ms));
        // The process may have finished its writes and exited already.
        let _ = Command::new("kill")
            .args([second, &child.id().to_string()])
            .status();
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(130), "{first} then {second}");
        let files = assert_complete_files(&d);
        // The reports waited for, each with its CSV, PNG and timing, are among them.
        assert!(
            files >= 4 * (1 + i % 2),
            "{first} then {second}: {files} files"
        );
        written += files;
    }
    assert!(written > 0);
}

/// Waits (up to two minutes) until `d` holds the files of `k` finished experiments (each
/// one's `NAME.time.json`, written after its report, CSV and PNG), so that a signal comes
/// after some experiments finished; fails if `child` ends first.
fn wait_for_reports(d: &Path, k: usize, child: &mut Child) {
    let start = Instant::now();
    loop {
        let reports = std::fs::read_dir(d)
            .map(|r| {
                r.filter_map(Result::ok)
                    .filter(|e| {
                        let n = e.file_name().to_string_lossy().into_owned();
                        !n.starts_with('.') && n.ends_with(".time.json")
                    })
                    .count()
            })
            .unwrap_or(0);
        if reports >= k {
            return;
        }
        assert!(
            child.try_wait().expect("antcov is waitable").is_none(),
            "antcov ended before writing {k} report(s)"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no {k} report(s) in {}",
            d.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}
