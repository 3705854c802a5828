//! Outputs that cannot be written: every subcommand that writes a file exits 1 with a
//! message naming it when the file cannot grow (`RLIMIT_FSIZE` set with `prlimit`,
//! `SIGXFSZ` ignored so that the write fails with `EFBIG` instead of killing the
//! process) or the disk is full (a 64 KiB tmpfs mounted in a temporary directory, where
//! mounting is allowed), and one that prints results exits 1 naming stdout when stdout
//! cannot take them. A closed stdout (`EPIPE`, as `| head` leaves it) exits 1 too, naming
//! stdout, as `main` documents, and never loses a file it was asked to write. In every case no
//! temporary file is left. Everything is written in temporary directories; `serve`
//! binds loopback and stops by itself (`--until`).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The largest file the limited runs may write, bytes: every output below is larger.
const FSIZE: u64 = 16 * 1024;

/// The largest stdout may grow to when it is a file, bytes: less than any command's
/// results (`antcov 0.1.0` is 13).
const STDOUT_FSIZE: u64 = 8;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("antcov-wf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temp dir");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temp path")
}

/// `antcov ARGS` with files limited to `fsize` bytes and `stdout` as given.
fn limited(args: &[&str], fsize: u64, stdout: Stdio) -> Output {
    Command::new("sh")
        .arg("-c")
        // An ignored signal stays ignored across exec.
        .arg(r#"trap '' XFSZ; exec prlimit --fsize="$0" "$@""#)
        .arg(fsize.to_string())
        .arg(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .env("ANTCOV_MAX_MEMORY", "1G")
        .env_remove("ANTCOV_TOKEN")
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .expect("sh and prlimit run")
}

fn antcov(args: &[&str], stdout: Stdio) -> Output {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .env("ANTCOV_MAX_MEMORY", "1G")
        .env_remove("ANTCOV_TOKEN")
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .expect("antcov runs")
}

/// Every file under `d`, recursively.
fn files(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(d).expect("a readable dir").flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// No temporary file (`.NAME.PID.tmp`, or any hidden file) under `d`.
fn no_temporary(d: &Path, what: &str) {
    let left: Vec<PathBuf> = files(d)
        .into_iter()
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            name.starts_with('.') || name.ends_with(".tmp")
        })
        .collect();
    assert!(left.is_empty(), "{what}: left {left:?}");
}

/// A log of a short run, written without limits, for `replay` and `info`.
fn source_log(d: &Path) -> PathBuf {
    let log = d.join("source.mcap");
    let out = antcov(
        &["sim", "arena-2x2.5", "--duration", "300", "--log", s(&log)],
        Stdio::null(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(&log).expect("the log").len() > FSIZE);
    log
}

/// The file-writing cases: the arguments and the file the message must name, in `d`.
fn file_cases(d: &Path, log: &Path) -> Vec<(Vec<String>, PathBuf)> {
    let reports = d.join("reports");
    let out = antcov(
        &[
            "experiment",
            "regular",
            "--trials",
            "1",
            "--out",
            s(&reports),
        ],
        Stdio::null(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saturation = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/saturation-1-trial.json"
    );
    let at = |name: &str| d.join("out").join(name);
    let cases: Vec<(Vec<&str>, PathBuf)> = vec![
        (
            vec!["sim", "arena-2x2.5", "--duration", "600", "--log"],
            at("sim.mcap"),
        ),
        (
            vec!["sim", "arena-2x2.5", "--duration", "600", "--trace"],
            at("trace.csv"),
        ),
        (
            vec!["grid", "--size", "30x30", "--trials", "4", "--log"],
            at("grid.mcap"),
        ),
        (vec!["replay", s(log), "--log"], at("replay.mcap")),
        (
            vec!["experiment", "regular", "--trials", "1", "--out"],
            at("experiment"),
        ),
        (
            vec!["experiment", "--out", s(&reports), "--markdown"],
            at("summary.md"),
        ),
        (
            vec![
                "calibrate",
                "--from",
                saturation,
                "--trials",
                "2",
                "--figure",
            ],
            at("figure.png"),
        ),
        (
            vec![
                "serve",
                "arena-2x2.5",
                "--speed",
                "max",
                "--until",
                "600",
                "--port",
                "0",
                "--ws-port",
                "0",
                "--record",
            ],
            at("record"),
        ),
    ];
    cases
        .into_iter()
        .map(|(mut args, file)| {
            args.push(s(&file));
            let args = args.into_iter().map(str::to_owned).collect();
            (args, file)
        })
        .collect()
}

#[test]
fn a_file_that_cannot_grow_fails_the_command_naming_it() {
    let d = dir("fsize");
    let log = source_log(&d);
    std::fs::create_dir_all(d.join("out")).expect("a dir");
    // The markdown summary is small: give it less room.
    for (args, file) in file_cases(&d, &log) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let fsize = if args.contains(&"--markdown") {
            256
        } else {
            FSIZE
        };
        let out = limited(&args, fsize, Stdio::null());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        let name = file.file_name().and_then(|n| n.to_str()).expect("a name");
        assert!(
            err.contains(name),
            "{args:?}: the message names no {name}: {err}"
        );
        assert_eq!(
            err.matches("File too large").count(),
            1,
            "{args:?}: the message says the cause not once: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        no_temporary(&d, &format!("{args:?}"));
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_stdout_that_cannot_grow_fails_the_command_naming_stdout() {
    let d = dir("stdout");
    let log = source_log(&d);
    let cases: [&[&str]; 9] = [
        &["check", "arena-2x2.5", "l-room", "--json"],
        &["info", s(&log), "--json"],
        &["replay", s(&log), "--verify"],
        &["grid", "--size", "10x10", "--json"],
        &["sim", "arena-2x2.5", "--duration", "10", "--json"],
        &["experiment", "--list"],
        &["--help"],
        &["--version"],
        &["sim", "--help"],
    ];
    for args in cases {
        let sink = d.join("stdout.txt");
        let file = File::create(&sink).expect("a file");
        let out = limited(args, STDOUT_FSIZE, Stdio::from(file));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("stdout"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        no_temporary(&d, &format!("{args:?}"));
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A closed stdout ends the command with 1 and a message naming stdout, and every file
/// asked for is written in full.
#[test]
fn a_closed_stdout_loses_no_file() {
    let d = dir("epipe");
    let log = source_log(&d);
    let out = |name: &str| d.join(name);
    let cases: Vec<(Vec<&str>, Option<PathBuf>)> = vec![
        (vec!["check", "arena-2x2.5", "--json"], None),
        (vec!["info", s(&log), "--json"], None),
        (vec!["experiment", "--list"], None),
        (vec!["--help"], None),
        (
            vec!["replay", s(&log), "--verify", "--log"],
            Some(out("replay.mcap")),
        ),
        (
            vec!["sim", "arena-2x2.5", "--duration", "60", "--json", "--log"],
            Some(out("sim.mcap")),
        ),
        (
            vec!["grid", "--size", "10x10", "--json", "--log"],
            Some(out("grid.mcap")),
        ),
        (
            vec!["experiment", "regular", "--trials", "1", "--out"],
            Some(out("reports")),
        ),
    ];
    for (mut args, file) in cases {
        if let Some(f) = &file {
            args.push(s(f));
        }
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let result = antcov(&args, Stdio::from(writer));
        let err = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("stdout"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        if let Some(f) = &file {
            assert!(
                f.exists(),
                "{args:?}: {} was not written: {err}",
                f.display()
            );
            if f.extension().is_some_and(|x| x == "mcap") {
                let check = antcov(&["info", s(f)], Stdio::null());
                assert!(
                    check.status.success(),
                    "{args:?}: {} does not read back: {}",
                    f.display(),
                    String::from_utf8_lossy(&check.stderr)
                );
            }
        }
        no_temporary(&d, &format!("{args:?}"));
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A small tmpfs mounted in a temporary directory, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// A `kib` KiB tmpfs at `at`, if this process may mount one (root in most
    /// containers and CI runners; elsewhere `None`).
    fn mount(at: &Path, kib: u64) -> Option<Self> {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs", s(at)])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|st| st.success());
        ok.then(|| Self(at.to_owned()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// A full disk (a 64 KiB tmpfs): the same as a file that cannot grow, `ENOSPC` instead
/// of `EFBIG`. Where no tmpfs may be mounted it says so and checks nothing more; the
/// `RLIMIT_FSIZE` test above covers the same paths everywhere.
#[test]
fn a_full_disk_fails_the_command_naming_the_file() {
    let d = dir("enospc");
    let log = source_log(&d);
    let full = d.join("full");
    std::fs::create_dir_all(&full).expect("a dir");
    let Some(tmpfs) = Tmpfs::mount(&full, 64) else {
        eprintln!("cannot mount a tmpfs here: the ENOSPC cases are not run");
        let _ = std::fs::remove_dir_all(&d);
        return;
    };
    let at = |name: &str| full.join(name);
    let cases: Vec<(Vec<&str>, PathBuf)> = vec![
        (
            vec!["sim", "arena-2x2.5", "--duration", "3000", "--log"],
            at("sim.mcap"),
        ),
        (
            vec!["grid", "--size", "30x30", "--trials", "4", "--log"],
            at("grid.mcap"),
        ),
        (vec!["replay", s(&log), "--log"], at("replay.mcap")),
        (
            vec!["experiment", "regular", "--trials", "1", "--out"],
            at("experiment"),
        ),
        (
            vec![
                "serve",
                "arena-2x2.5",
                "--speed",
                "max",
                "--until",
                "3000",
                "--port",
                "0",
                "--ws-port",
                "0",
                "--record",
            ],
            at("record"),
        ),
    ];
    for (mut args, file) in cases {
        args.push(s(&file));
        let out = antcov(&args, Stdio::null());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        let name = file.file_name().and_then(|n| n.to_str()).expect("a name");
        assert!(
            err.contains(name),
            "{args:?}: the message names no {name}: {err}"
        );
        assert_eq!(
            err.matches("No space left on device").count(),
            1,
            "{args:?}: the message says the cause not once: {err}"
        );
        no_temporary(&full, &format!("{args:?}"));
        // Nothing of the failed run stays to fill the disk for the next.
        let _ = std::fs::remove_dir_all(&file);
        assert!(files(&full).is_empty(), "{args:?}: left {:?}", files(&full));
    }
    drop(tmpfs);
    let _ = std::fs::remove_dir_all(&d);
}
