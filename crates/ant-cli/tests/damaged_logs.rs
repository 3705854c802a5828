//! Damaged MCAP logs against `antcov info` and `antcov replay --verify`, as processes
//! under a 4 GiB address-space limit and a deadline each: seeded mutations of a real log
//! (bytes set, runs of 0x00 or 0xff, blocks zeroed, cuts, garbage appended). No case may
//! panic, abort, hang or exit with anything but 0 or 1, and no damaged log may be
//! verified as identical. `ANTCOV_FUZZ_CASES` runs more cases (400 by default),
//! `ANTCOV_FUZZ_SEED` another seed.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand_core::{Rng as _, SeedableRng as _};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Longest one command may take on a damaged log (a whole replay of the log takes a
/// fraction of a second).
const DEADLINE: Duration = Duration::from_secs(30);

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("antcov-damaged-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temp dir");
    d
}

/// Exit code, stdout and stderr of `antcov ARGS` under the address-space limit; `None`
/// if it outlived the deadline (it is killed).
fn antcov(args: &[&str]) -> Option<(Option<i32>, String, String)> {
    let mut child = Command::new("bash")
        .arg("-c")
        .arg("ulimit -v 4194304 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .env_remove("ANTCOV_MAX_MEMORY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("bash runs");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            let out = child.wait_with_output().expect("output");
            return Some((
                out.status.code(),
                String::from_utf8_lossy(&out.stdout).into_owned(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            ));
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temp path")
}

/// One seeded mutation of `log`, and what it was.
fn mutate(log: &[u8], rng: &mut Xoshiro256PlusPlus) -> (Vec<u8>, String) {
    let mut b = log.to_vec();
    let at = |rng: &mut Xoshiro256PlusPlus, n: usize| (rng.next_u64() % n as u64) as usize;
    let what = match rng.next_u64() % 6 {
        0 => {
            let n = 1 + at(rng, 8);
            for _ in 0..n {
                let i = at(rng, b.len());
                b[i] = rng.next_u64() as u8;
            }
            format!("{n} bytes set")
        }
        1 | 2 => {
            let i = at(rng, b.len().saturating_sub(8).max(1));
            let v = if rng.next_u64().is_multiple_of(2) {
                0xff
            } else {
                0
            };
            let end = (i + 8).min(b.len());
            b[i..end].fill(v);
            format!("bytes {i}..{end} set to {v:#x}")
        }
        3 => {
            let i = at(rng, b.len().saturating_sub(64).max(1));
            let end = (i + 64).min(b.len());
            b[i..end].fill(0);
            format!("bytes {i}..{end} zeroed")
        }
        4 => {
            let n = at(rng, b.len());
            b.truncate(n);
            format!("cut at {n}")
        }
        _ => {
            let n = 1 + at(rng, 64);
            b.extend((0..n).map(|_| rng.next_u64() as u8));
            format!("{n} bytes appended")
        }
    };
    (b, what)
}

#[test]
fn damaged_logs_never_crash_hang_or_verify_as_identical() {
    let d = dir();
    let log = d.join("run.mcap");
    let made = antcov(&["sim", "arena-2x2.5", "--duration", "10", "--log", s(&log)])
        .expect("sim finishes");
    assert_eq!(made.0, Some(0), "{}", made.2);
    let original = std::fs::read(&log).expect("the log");
    let cases: usize = std::env::var("ANTCOV_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400);
    let seed: u64 = std::env::var("ANTCOV_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(26);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let damaged = d.join("damaged.mcap");
    let (mut identical, mut refused) = (0, 0);
    for case in 0..cases {
        let (bytes, what) = mutate(&original, &mut rng);
        std::fs::write(&damaged, &bytes).expect("write the case");
        for args in [
            &["info", s(&damaged)][..],
            &["replay", s(&damaged), "--verify"][..],
        ] {
            let Some((code, out, err)) = antcov(args) else {
                panic!("case {case} ({what}): {args:?} hung past {DEADLINE:?}");
            };
            assert!(
                matches!(code, Some(0 | 1)),
                "case {case} ({what}): {args:?} exited {code:?}: {err}"
            );
            assert!(
                !err.contains("panicked") && !err.contains("memory allocation"),
                "case {case} ({what}): {args:?}: {err}"
            );
            if code == Some(1) {
                // A clean refusal: one line naming the file.
                assert!(err.contains("damaged.mcap"), "case {case} ({what}): {err}");
            }
            if args[0] == "replay" {
                if out.contains("replay identical") {
                    assert_eq!(
                        bytes, original,
                        "case {case} ({what}): a damaged log verified as identical: {out}"
                    );
                    identical += 1;
                } else if code == Some(1) {
                    refused += 1;
                }
            }
        }
    }
    // The mutations do damage: most cases are refused.
    assert!(refused * 2 > cases, "{refused} of {cases} refused");
    eprintln!(
        "{cases} damaged logs (seed {seed}): {refused} refused by replay --verify, \
         {identical} unchanged and identical"
    );
    let _ = std::fs::remove_dir_all(&d);
}
