//! MCAP logs through the binary: `antcov sim --log`, `antcov info`, `antcov replay`, and
//! what a signal leaves behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn antcov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .output()
        .expect("the antcov binary runs")
}

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("antcov-logs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temp dir");
    d
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temp path")
}

/// A short arena run with a scheduled kidnap, logged.
fn log_run(d: &Path, name: &str) -> PathBuf {
    let path = d.join(name);
    ok(&antcov(&[
        "sim",
        "arena-2x2.5",
        "--duration",
        "60",
        "--set",
        "faults=[{kind = \"kidnap\", robot = 0, at = {time = 20}}]",
        "--log",
        s(&path),
    ]));
    path
}

#[test]
fn a_logged_run_is_summarised_and_replays_byte_for_byte() {
    let d = dir("replay");
    let path = log_run(&d, "run.mcap");
    let info = ok(&antcov(&["info", s(&path)]));
    assert!(info.contains("arena-2x2.5"), "{info}");
    assert!(
        info.contains("60.0 s (1800 steps), ended: time_cap"),
        "{info}"
    );
    assert!(info.contains("robot 0 moved"), "{info}");
    assert!(info.contains("/tf"), "{info}");
    let v: serde_json::Value =
        serde_json::from_str(&ok(&antcov(&["info", s(&path), "--json"]))).expect("JSON");
    assert_eq!(v["steps"], 1800);
    assert_eq!(v["messages"]["/tf"], 121);
    assert_eq!(v["faults"].as_array().map(Vec::len), Some(1));

    let verified = ok(&antcov(&["replay", s(&path), "--verify"]));
    assert!(verified.contains("replay identical"), "{verified}");
    let again = d.join("again.mcap");
    ok(&antcov(&["replay", s(&path), "--log", s(&again)]));
    assert_eq!(
        std::fs::read(&path).expect("the log"),
        std::fs::read(&again).expect("the replayed log")
    );
    // Same inputs, same bytes.
    let twice = log_run(&d, "twice.mcap");
    assert_eq!(std::fs::read(&path).ok(), std::fs::read(&twice).ok());
}

#[test]
fn an_existing_log_is_kept_unless_forced() {
    let d = dir("force");
    let path = log_run(&d, "run.mcap");
    let before = std::fs::read(&path).expect("the log");
    let out = antcov(&["sim", "arena-2x2.5", "--duration", "5", "--log", s(&path)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(std::fs::read(&path).ok(), Some(before));
    let out = antcov(&["replay", s(&path), "--log", s(&path)]);
    assert_eq!(out.status.code(), Some(2));
    ok(&antcov(&[
        "sim",
        "arena-2x2.5",
        "--duration",
        "5",
        "--log",
        s(&path),
        "--force",
    ]));
    let info = ok(&antcov(&["info", s(&path)]));
    assert!(info.contains("5.0 s (150 steps)"), "{info}");
    // Bad flags are usage errors naming the flag.
    for args in [
        vec!["--log-topics", "tf,sound"],
        vec!["--log-rate", "poses=0"],
        vec!["--log-rate", "colour=1"],
    ] {
        let mut all = vec!["sim", "arena-2x2.5", "--log", "x.mcap"];
        all.extend(args);
        let out = antcov(&all);
        assert_eq!(out.status.code(), Some(2), "{all:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--log-"),
            "{all:?}"
        );
    }
    let out = antcov(&["info", s(&d.join("missing.mcap"))]);
    assert_eq!(out.status.code(), Some(1));
    let not_a_log = d.join("not.mcap");
    std::fs::write(&not_a_log, b"hello").expect("a file");
    assert_eq!(antcov(&["info", s(&not_a_log)]).status.code(), Some(1));
}

/// Waits (at most `limit`) until `path` exists.
fn wait_for(path: &Path, limit: Duration) {
    let start = Instant::now();
    while !path.exists() && start.elapsed() < limit {
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The temporary file of a log being written in `d`.
fn partial(d: &Path) -> Option<PathBuf> {
    std::fs::read_dir(d)
        .ok()?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "tmp"))
}

fn signal(child: &std::process::Child, name: &str) {
    let status = Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
}

/// Waits (at most two minutes) until the temporary file of a log being written in `d`
/// holds more than `bytes`, and returns it; fails if `child` ends first.
fn wait_for_bytes(d: &Path, bytes: u64, child: &mut std::process::Child) -> PathBuf {
    let start = Instant::now();
    loop {
        if let Some(p) = partial(d)
            && std::fs::metadata(&p).is_ok_and(|m| m.len() > bytes)
        {
            return p;
        }
        assert!(
            child.try_wait().expect("antcov is waitable").is_none(),
            "antcov ended before writing {bytes} bytes of its log"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no {bytes} bytes of log written in {}",
            d.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A long arena run logged into `path`, started in the background.
fn long_logged_run(path: &Path, stderr: Stdio) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args([
            "sim",
            "arena-2x2.5",
            "--duration",
            "360000",
            "--log",
            s(path),
        ])
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("antcov starts")
}

#[test]
fn a_signal_finishes_the_log_and_a_kill_leaves_a_readable_prefix() {
    let d = dir("signals");
    for (sig, name) in [("-INT", "int.mcap"), ("-TERM", "term.mcap")] {
        let path = d.join(name);
        let mut child = long_logged_run(&path, Stdio::piped());
        // Signalled once the run is logging (its first chunk is on disk), however long
        // the machine takes to get there.
        wait_for_bytes(&d, 32 << 10, &mut child);
        signal(&child, sig);
        let out = child.wait_with_output().expect("antcov ends");
        assert_eq!(out.status.code(), Some(130), "{sig}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("is complete up to there"), "{err}");
        let info = ok(&antcov(&["info", s(&path)]));
        assert!(info.contains("ended: interrupted"), "{info}");
        let verified = ok(&antcov(&["replay", s(&path), "--verify"]));
        assert!(verified.contains("replay identical"), "{verified}");
    }
    // SIGKILL: nothing under the final name; the chunks written so far read back.
    let path = d.join("killed.mcap");
    let mut child = long_logged_run(&path, Stdio::null());
    let tmp = wait_for_bytes(&d, 32 << 10, &mut child);
    child.kill().expect("kill -9");
    child.wait().expect("reaped");
    wait_for(&path, Duration::from_millis(200));
    assert!(
        !path.exists(),
        "a killed log must not appear under its final name"
    );
    let info = ok(&antcov(&["info", s(&tmp)]));
    assert!(info.contains("cut short"), "{info}");
    // Checked as the prefix it is, and said to be one, not identical.
    let verified = ok(&antcov(&["replay", s(&tmp), "--verify"]));
    assert!(
        verified.contains("replay agrees") && verified.contains("cut short"),
        "{verified}"
    );
    assert!(!verified.contains("identical"), "{verified}");
}

/// `antcov grid --log`: the logged trial is trial 0 of the run, the log reads back, replays
/// byte for byte and is the same whatever the thread count.
#[test]
fn a_grid_log_is_trial_zero_and_replays_byte_for_byte() {
    let d = dir("grid");
    let grid = |name: &str, threads: &str, trials: &str| {
        let path = d.join(name);
        let out = ok(&antcov(&[
            "grid",
            "--size",
            "8x6",
            "--robots",
            "2",
            "--coverages",
            "4",
            "--trials",
            trials,
            "--threads",
            threads,
            "--json",
            "--log",
            s(&path),
            "--log-rate",
            "cells=5",
        ]));
        let report: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        (path, report)
    };
    let (one, report) = grid("one.mcap", "1", "1");
    let (two, _) = grid("two.mcap", "2", "5");
    assert_eq!(
        std::fs::read(&one).expect("a log"),
        std::fs::read(&two).expect("a log"),
        "the log depends on the thread count or the number of trials"
    );
    let info: serde_json::Value =
        serde_json::from_str(&ok(&antcov(&["info", s(&one), "--json"]))).expect("JSON");
    assert_eq!(info["kind"], "grid");
    assert_eq!(info["robots"], 2);
    assert_eq!(
        (info["width"].as_u64(), info["height"].as_u64()),
        (Some(8), Some(6))
    );
    assert_eq!(info["ended"], "coverages");
    // With one trial the report's means are that trial's cover times.
    let means: Vec<f64> = report["coverages"]
        .as_array()
        .expect("coverages")
        .iter()
        .map(|c| c["mean"].as_f64().expect("a mean"))
        .collect();
    let logged: Vec<f64> = info["cover_times"]
        .as_array()
        .expect("cover times")
        .iter()
        .map(|t| t.as_f64().expect("a time"))
        .collect();
    assert_eq!(logged, means);
    let rounds = info["rounds"].as_u64().expect("rounds");
    let robots = info["messages"]["/grid/robots"].as_u64().expect("robots");
    assert_eq!(robots, rounds + 1, "one scene per round, from round 0");
    let cells = info["messages"]["/grid/cells"].as_u64().expect("cells");
    let every_fifth = rounds / 5 + 1 + u64::from(!rounds.is_multiple_of(5));
    assert_eq!(cells, every_fifth);
    let verified = ok(&antcov(&["replay", s(&one), "--verify"]));
    assert!(verified.contains("replay identical"), "{verified}");
    let again = d.join("again.mcap");
    ok(&antcov(&["replay", s(&one), "--log", s(&again)]));
    assert_eq!(std::fs::read(&again).ok(), std::fs::read(&one).ok());
    // The text summary names the rule and the rounds.
    let text = ok(&antcov(&["info", s(&one)]));
    assert!(
        text.contains("grid run") && text.contains(&format!("rounds     {rounds}")),
        "{text}"
    );
    // Bad grid log flags are usage errors naming the flag; the file is not created.
    for args in [
        vec!["--log-rate", "cells=0"],
        vec!["--log-rate", "poses=2"],
        vec!["--log-topics", "tf"],
    ] {
        let bad = d.join("bad.mcap");
        let mut all = vec!["grid", "--trials", "1", "--log", s(&bad)];
        all.extend(args);
        let out = antcov(&all);
        assert_eq!(out.status.code(), Some(2), "{all:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--log-"),
            "{all:?}"
        );
        assert!(!bad.exists());
    }
}

/// `antcov experiment --log-dir`: one log per physics trial, the same bytes on 1 and 2
/// threads, each replaying; `--log-trials first` logs trial 0 of each part only.
#[test]
fn an_experiments_trial_logs_do_not_depend_on_threads_and_replay() {
    let d = dir("experiment");
    let run = |name: &str, threads: &str, extra: &[&str]| {
        let logs = d.join(name);
        let mut args = vec![
            "experiment",
            "kidnap",
            "--quick",
            "--trials",
            "2",
            "--threads",
            threads,
            "--out",
        ];
        let out = d.join(format!("{name}-out"));
        args.push(s(&out));
        args.extend(["--log-dir", s(&logs)]);
        args.extend(extra);
        ok(&antcov(&args));
        let mut files: Vec<PathBuf> = std::fs::read_dir(logs.join("kidnap"))
            .expect("the experiment's log directory")
            .map(|e| e.expect("an entry").path())
            .collect();
        files.sort();
        files
    };
    let one = run("one", "1", &[]);
    let two = run("two", "2", &[]);
    let names = |files: &[PathBuf]| -> Vec<String> {
        files
            .iter()
            .map(|f| {
                f.file_name()
                    .expect("a name")
                    .to_string_lossy()
                    .into_owned()
            })
            .collect()
    };
    assert_eq!(names(&one), names(&two));
    assert_eq!(one.len(), 4, "two parts of two trials: {:?}", names(&one));
    assert!(
        one.iter()
            .all(|f| f.extension().is_some_and(|x| x == "mcap"))
    );
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(
            std::fs::read(a).ok(),
            std::fs::read(b).ok(),
            "{}",
            a.display()
        );
        let verified = ok(&antcov(&["replay", s(a), "--verify"]));
        assert!(verified.contains("replay identical"), "{verified}");
    }
    let first = run("first", "2", &["--log-trials", "first"]);
    assert_eq!(first.len(), 2, "{:?}", names(&first));
    assert!(names(&first).iter().all(|n| n.ends_with("-t0000.mcap")));
    // A directory that holds logs is kept unless --force.
    let out = antcov(&[
        "experiment",
        "kidnap",
        "--quick",
        "--trials",
        "1",
        "--out",
        s(&d.join("again-out")),
        "--log-dir",
        s(&d.join("one")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(std::fs::read(&one[0]).ok(), std::fs::read(&two[0]).ok());
}

/// SIGINT while `antcov grid --log` writes its log finishes the file where the run got
/// to (it replays) and exits 130 without running the trials.
#[test]
fn a_signal_finishes_a_grid_log_and_stops_the_command() {
    let d = dir("grid-signal");
    let path = d.join("grid.mcap");
    // 10 000 coverages of the 15 x 15 grid: minutes of logging, far more than the test waits.
    let mut child = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args([
            "grid",
            "--coverages",
            "10000",
            "--trials",
            "2",
            "--log",
            s(&path),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("antcov starts");
    // Signalled once rounds are being logged (a first chunk is on disk).
    wait_for_bytes(&d, 32 << 10, &mut child);
    signal(&child, "-INT");
    let out = child.wait_with_output().expect("antcov ends");
    assert_eq!(out.status.code(), Some(130));
    assert!(out.stdout.is_empty(), "no trials are reported");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no trials were run"), "{err}");
    let info: serde_json::Value =
        serde_json::from_str(&ok(&antcov(&["info", s(&path), "--json"]))).expect("JSON");
    assert_eq!(info["ended"], "interrupted");
    assert!(info["rounds"].as_u64().expect("rounds") > 0);
    let verified = ok(&antcov(&["replay", s(&path), "--verify"]));
    assert!(verified.contains("replay identical"), "{verified}");
    assert!(partial(&d).is_none(), "a temporary file is left");
}

/// `/coverage/fraction` messages of `log` rewritten with the mcap crate: the one logged at
/// `at_ns` gets `fraction` set to `value`, every other record is copied as it was (the
/// run and end metadata, each message's channel, sequence and times). Returns how many
/// messages were edited.
fn edit_fraction(log: &[u8], at_ns: u64, value: f64, out: &Path) -> usize {
    let mut writer = mcap::Writer::new(std::io::Cursor::new(Vec::new())).expect("a writer");
    let metadata: Vec<mcap::records::Metadata> = mcap::read::ChunkFlattener::new(log)
        .expect("the log's records")
        .filter_map(|r| match r.expect("a record") {
            mcap::records::Record::Metadata(m) => Some(m),
            _ => None,
        })
        .collect();
    assert!(
        metadata.iter().any(|m| m.name.contains("run")),
        "no run metadata: {:?}",
        metadata.iter().map(|m| &m.name).collect::<Vec<_>>()
    );
    let mut edited = 0;
    for message in mcap::MessageStream::new(log).expect("the log's messages") {
        let mut message = message.expect("a message");
        if message.channel.topic == "/coverage/fraction" && message.log_time == at_ns {
            let mut v: serde_json::Value =
                serde_json::from_slice(&message.data).expect("a JSON fraction message");
            assert!(v["fraction"].is_number(), "{v}");
            v["fraction"] = serde_json::json!(value);
            message.data = serde_json::to_vec(&v).expect("JSON").into();
            edited += 1;
        }
        writer.write(&message).expect("a message written");
    }
    for m in &metadata {
        writer.write_metadata(m).expect("metadata written");
    }
    writer.finish().expect("the log finished");
    std::fs::write(out, writer.into_inner().into_inner()).expect("the edited log");
    edited
}

/// A logged run whose state at one step was edited, and the file rewritten as a valid
/// MCAP, is refused by `replay --verify`, naming that step; the unedited rewrite of the
/// same records is refused only for its bytes (so the step named is the edit's, not the
/// rewrite's).
#[test]
fn a_log_with_an_edited_step_fails_verify_naming_the_step() {
    let d = dir("edited");
    let path = log_run(&d, "run.mcap");
    let original = std::fs::read(&path).expect("the log");
    let info: serde_json::Value =
        serde_json::from_str(&ok(&antcov(&["info", s(&path), "--json"]))).expect("JSON");
    // 1800 steps in 60 s: the world's 1/30 s step, so 10 s is step 300.
    assert_eq!(info["steps"], 1800);
    let at_ns = 10_000_000_000;

    // The rewrite alone keeps every message: verify finds them all the same and only
    // the file's bytes (chunking, compression) other than antcov's own.
    let copy = d.join("copy.mcap");
    assert_eq!(edit_fraction(&original, u64::MAX, 0.0, &copy), 0);
    let out = antcov(&["replay", s(&copy), "--verify"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("replay gives the same messages but other file bytes"),
        "{err}"
    );

    let edited = d.join("edited.mcap");
    assert_eq!(edit_fraction(&original, at_ns, 0.999, &edited), 1);
    let out = antcov(&["replay", s(&edited), "--verify"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("edited.mcap") && err.contains("replay differs at step 300 (10.000 s)"),
        "{err}"
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains("identical"));
}
