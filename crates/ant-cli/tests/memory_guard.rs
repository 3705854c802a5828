//! One memory guard for every subcommand that allocates in proportion to its input:
//! `ANTCOV_MAX_MEMORY` is read by each (a bad value refused with its name and range, exit
//! 2, whatever else is asked) and applied (a run over the cap refused before it starts);
//! `antcov check` refuses what `antcov sim` refuses. Files go to temporary directories;
//! `serve` binds loopback and is refused before it listens.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// Values of `ANTCOV_MAX_MEMORY` that must be refused: zero, below the 16 MiB floor,
/// not numbers, not finite, negative, above the 1 PiB ceiling.
const BAD_CAPS: [&str; 8] = ["0", "1", "garbage", "NaN", "inf", "-1G", "1M", "2048T"];

/// A cap that the small bundled worlds fit and the factory floor's 5000 × 5000 trail
/// raster (about 48 MiB) does not.
const SMALL_CAP: &str = "32M";

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("antcov-guard-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temp dir");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temp path")
}

/// `antcov ARGS` with `ANTCOV_MAX_MEMORY` set to `cap`, stdin closed.
fn antcov(args: &[&str], cap: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .env("ANTCOV_MAX_MEMORY", cap)
        .env_remove("ANTCOV_TOKEN")
        .stdin(Stdio::null())
        .output()
        .expect("antcov runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A small log of a real run, for `replay` and `info`.
fn small_log(d: &Path) -> PathBuf {
    let log = d.join("run.mcap");
    let out = antcov(
        &["sim", "arena-2x2.5", "--duration", "5", "--log", s(&log)],
        "1G",
    );
    assert!(out.status.success(), "{}", stderr(&out));
    log
}

/// Each subcommand with a run it would otherwise carry out or start.
fn subcommands(d: &Path, log: &Path) -> Vec<Vec<String>> {
    let out = d.join("out");
    [
        vec!["check", "arena-2x2.5"],
        vec!["replay", s(log), "--verify"],
        vec!["info", s(log)],
        vec![
            "serve",
            "arena-2x2.5",
            "--port",
            "0",
            "--ws-port",
            "0",
            "--until",
            "1",
        ],
        vec!["experiment", "regular", "--trials", "1", "--out", s(&out)],
        vec!["experiment", "--list"],
        vec!["sim", "arena-2x2.5", "--duration", "1"],
        vec!["grid", "--size", "8x8", "--trials", "1"],
    ]
    .into_iter()
    .map(|a| a.into_iter().map(str::to_owned).collect())
    .collect()
}

#[test]
fn a_bad_cap_is_refused_by_every_subcommand_with_its_name_and_range() {
    let d = dir("bad");
    let log = small_log(&d);
    for args in subcommands(&d, &log) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        for cap in BAD_CAPS {
            let out = antcov(&args, cap);
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{args:?} with {cap}: {err}");
            assert!(
                err.contains(&format!("ANTCOV_MAX_MEMORY={cap}"))
                    && err.contains("16M")
                    && err.contains("1024T"),
                "{args:?} with {cap}: {err}"
            );
            assert!(!err.contains("panicked"), "{args:?} with {cap}: {err}");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The cap is applied, not only read: each refuses a run over it, naming the cap.
#[test]
fn every_subcommand_refuses_a_run_over_the_cap() {
    let d = dir("over");
    // A log the size of a long run's: its bytes, decoded messages and rebuilt log would
    // not fit the cap (the file is refused before it is read).
    let big = d.join("big.mcap");
    std::fs::write(&big, vec![0u8; 12 << 20]).expect("a big file");
    let out = d.join("out");
    let cases: [&[&str]; 6] = [
        &["check", "factory-25x25"],
        &["sim", "factory-25x25", "--duration", "1"],
        &[
            "serve",
            "factory-25x25",
            "--port",
            "0",
            "--ws-port",
            "0",
            "--until",
            "1",
        ],
        &["replay", s(&big), "--verify"],
        &["info", s(&big)],
        &[
            "experiment",
            "regular",
            "--trials",
            "4000",
            "--out",
            s(&out),
        ],
    ];
    for args in cases {
        let out = antcov(args, SMALL_CAP);
        let err = stderr(&out);
        assert!(
            matches!(out.status.code(), Some(1 | 2)),
            "{args:?}: {:?} {err}",
            out.status
        );
        assert!(
            err.contains("more than the cap") && err.contains("ANTCOV_MAX_MEMORY=32M"),
            "{args:?}: {err}"
        );
    }
    // Under the default cap (half the machine's memory) the same world checks.
    let out = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(["check", "factory-25x25"])
        .env_remove("ANTCOV_MAX_MEMORY")
        .output()
        .expect("antcov runs");
    assert!(out.status.success(), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&d);
}

/// `check` and `sim` agree on every world: the bundled ones pass both, and each broken
/// one fails both, `check` naming the file.
#[test]
fn check_refuses_what_sim_refuses() {
    let d = dir("agree");
    let arena = include_str!("../../../worlds/arena-2x2.5.toml");
    let broken = [
        ("dt.toml", arena.replace("[run]", "[run]\ndt = 0.07")),
        ("tiny-dt.toml", arena.replace("[run]", "[run]\ndt = 1e-9")),
        (
            "crowded.toml",
            format!("{arena}\n[random_robots]\ncount = 300\n"),
        ),
        ("in-wall.toml", arena.replace("y = 0.35", "y = 0.05")),
    ];
    let mut worlds: Vec<(String, bool, &str)> = ["arena-2x2.5", "l-room", "u-room", "offices"]
        .into_iter()
        .map(|w| (w.to_owned(), true, "1G"))
        .collect();
    for (name, text) in &broken {
        let p = d.join(name);
        std::fs::write(&p, text).expect("a world file");
        worlds.push((s(&p).to_owned(), false, "1G"));
    }
    // Over the memory cap: refused by both.
    worlds.push(("factory-25x25".to_owned(), false, SMALL_CAP));
    for (world, good, cap) in &worlds {
        let check = antcov(&["check", world], cap);
        let sim = antcov(&["sim", world, "--duration", "0.5"], cap);
        assert_eq!(
            check.status.success(),
            *good,
            "check {world}: {}",
            stderr(&check)
        );
        assert_eq!(sim.status.success(), *good, "sim {world}: {}", stderr(&sim));
        if !good {
            assert!(
                stderr(&check).contains(world.as_str()),
                "{}",
                stderr(&check)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A grid run over the cap names the flags that make up its largest parts, so the user
/// knows which to lower.
#[test]
fn a_grid_refusal_names_the_flags_of_its_parts() {
    let out = antcov(
        &[
            "grid",
            "--size",
            "1000x1000",
            "--robots",
            "100000",
            "--threads",
            "2",
        ],
        "1G",
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains(
            "visits of --robots 100000 × 1000000 cells (--size) × 2 trial(s) at once (--threads)"
        ),
        "{err}"
    );
    assert!(err.contains("coverage of 1000000 cells (--size)"), "{err}");
}
