//! Bad inputs, generated: flags with values out of range, of the wrong type, extreme or not
//! finite; world files truncated, with fields of the wrong type, missing or unknown, with
//! extreme numbers, huge counts and robots in walls; binary garbage, directories, missing
//! and oddly named files, a named pipe. Each case runs the real binary under an address-
//! space limit (`prlimit --as`) and a timeout and is classified:
//!
//! - **rejected**: exit 1 or 2, no panic, a short message (one line; `antcov check` adds
//!   its count line, clap its usage lines) that names the flag or the file, and for a
//!   world file that parses as text, the line;
//! - **accepted**: exit 0;
//! - **vague**: exit 1 or 2 with a message that does not name what the user wrote;
//! - **failure**: a panic, a signal (abort, segfault, the memory limit), a timeout or any
//!   other exit code.
//!
//! The cases come from a seeded xoshiro256++ (the generator the engine uses), so a run is
//! repeatable and a case is named by its index. CI runs 300 cases (under a minute on two
//! cores with the debug build) and fails on any failure or vague rejection; for more, and
//! a count of each class on stderr:
//!
//! ```sh
//! ANTCOV_BAD_INPUTS=1000 cargo test -p ant-cli --test integration bad_inputs:: -- --nocapture
//! ```
//!
//! (`ANTCOV_BAD_INPUTS_SEED` picks another seed; `ANTCOV_BAD_INPUTS_SHOW=1` also lists the
//! accepted cases.)

use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use rand_core::{Rng as _, SeedableRng as _};
use rand_xoshiro::Xoshiro256PlusPlus;

#[path = "bad_inputs/why.rs"]
mod why;
use why::Why;

/// Address space each case may use: well above what any accepted case needs, well below
/// the machine, so an allocation the guards miss fails here instead of swapping.
const ADDRESS_SPACE: u64 = 3 << 30;
/// The guards' cap for the cases (`ANTCOV_MAX_MEMORY`), under [`ADDRESS_SPACE`].
const MEMORY_CAP: &str = "1G";
/// Longest a case may run.
const TIMEOUT: Duration = Duration::from_secs(30);

/// World files the mutations start from: small bundled ones and one with every kind of
/// field.
const BASES: [(&str, &str); 4] = [
    ("arena", include_str!("../../../worlds/arena-2x2.5.toml")),
    ("l-room", include_str!("../../../worlds/l-room.toml")),
    ("u-room", include_str!("../../../worlds/u-room.toml")),
    ("every-field", include_str!("data/every-field.toml")),
];

/// Numbers no flag or field should be given, as text.
const NUMBERS: &[&str] = &[
    "-1",
    "0",
    "-0",
    "-0.0",
    "0.0",
    "1e400",
    "-1e400",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "1e9",
    "-1e9",
    "1e-9",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "1.5",
    "0x10",
    "",
    " ",
    "abc",
    "1,2",
    "１",
];

/// TOML values of the wrong type for most fields.
const WRONG_TYPES: &[&str] = &[
    "\"2.0\"",
    "\"\"",
    "true",
    "[]",
    "[1.0, 2.0]",
    "[[1.0]]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "'x'",
];

/// TOML numbers for fields, including the non-finite ones TOML spells.
const TOML_NUMBERS: &[&str] = &[
    "0",
    "-1",
    "-0.0",
    "1e9",
    "-1e9",
    "1e300",
    "-1e300",
    "1e-300",
    "1e-9",
    "nan",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "0.000001",
    "100000",
];

/// `--set` keys: fields of every table, and some that do not exist.
const SET_KEYS: &[&str] = &[
    "schema",
    "name",
    "boundary.width",
    "boundary.height",
    "boundary.min",
    "boundary.rotation",
    "boundary.kind",
    "robots",
    "random_robots.count",
    "random_robots.clearance",
    "coverage.patch",
    "coverage.wall_margin",
    "coverage.exclude_unreachable",
    "robot.length",
    "robot.width",
    "robot.mass",
    "robot.track_slip",
    "robot.track_bias",
    "robot.max_track_speed",
    "robot.ir.max_range",
    "robot.ir.min_range",
    "robot.ir.dropout",
    "controller.tick_hz",
    "controller.max_speed",
    "trail.cell_size_m",
    "trail.pen.width_m",
    "trail.pen.deposit",
    "trail.evaporation_half_life_s",
    "trail.proximeters.threshold",
    "trail.cleaning.enabled",
    "run.dt",
    "run.duration",
    "run.seed",
    "run.coverages",
    "run.stuck_window",
    "run.stuck_distance",
    "run.trails",
    "faults",
    "bogus",
    "robot.bogus",
    "run.dt.x",
    "",
    ".",
    "a..b",
];

/// One generated case: the arguments, and what a clean rejection must name.
struct Case {
    label: String,
    args: Vec<OsString>,
    /// A clean rejection's message contains one of these.
    names: Vec<String>,
    /// A rejection of this world file must also give a line (`:LINE:`).
    needs_line: bool,
    /// Why the case may exit 0 ([`Why::Never`]: it may not).
    why: Why,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    Rejected,
    Accepted,
    Vague,
    Failure,
}

struct Gen {
    rng: Xoshiro256PlusPlus,
    dir: PathBuf,
}

impl Gen {
    fn below(&mut self, n: usize) -> usize {
        (self.rng.next_u64() % n as u64) as usize
    }

    fn pick<'a, T: ?Sized>(&mut self, items: &[&'a T]) -> &'a T {
        items[self.below(items.len())]
    }

    fn chance(&mut self, percent: usize) -> bool {
        self.below(100) < percent
    }

    fn case(&mut self, i: usize) -> Case {
        let dir = self.dir.join(format!("case-{i}"));
        std::fs::create_dir_all(&dir).unwrap();
        match self.below(100) {
            0..=17 => self.grid_flag(&dir),
            18..=37 => self.sim_flag(&dir),
            38..=43 => self.experiment_flag(&dir),
            44..=45 => self.calibrate(&dir),
            46..=53 => self.resources(),
            _ => self.world(&dir),
        }
    }

    fn number(&mut self) -> String {
        self.pick(NUMBERS).to_string()
    }

    fn grid_flag(&mut self, dir: &Path) -> Case {
        let mut args: Vec<String> = ["grid", "--size", "5x5", "--trials", "2", "--coverages", "2"]
            .map(String::from)
            .to_vec();
        let flags = [
            "--trials",
            "--coverages",
            "--max-steps",
            "--robots",
            "--k",
            "--seed",
            "--threads",
            "--size",
            "--start",
            "--rule",
            "--connectivity",
            "--markings",
            "--world",
        ];
        let flag = self.pick(&flags);
        let mut map = String::new();
        let value = match flag {
            "--size" => {
                let (a, b) = (self.number(), self.number());
                self.pick(&[&*format!("{a}x{b}"), &*format!("{a}x5"), "0x0", "x", "5x"])
                    .to_string()
            }
            "--start" => {
                let (a, b) = (self.number(), self.number());
                self.pick(&[&*format!("{a},{b}"), &*format!("{a},0"), "5,5", "-1,0", "x"])
                    .to_string()
            }
            "--world" => {
                let path = dir.join("map.txt");
                let text = self.pick(&[
                    "",
                    "#####\n",
                    ".\n",
                    "..#\n.\n",
                    "\u{0}\u{1}",
                    "...\n...\n",
                    "..x..\n",
                ]);
                std::fs::write(&path, text).unwrap();
                args.drain(1..3);
                map = text.to_string();
                path.to_string_lossy().into_owned()
            }
            _ => self.number(),
        };
        let v = value.clone();
        let why = match flag {
            "--trials" | "--max-steps" => whole(v, 1, u64::MAX),
            "--coverages" => whole(v, 1, 100_000),
            "--robots" | "--k" => whole(v, 1, u32::MAX.into()),
            "--seed" => whole(v, 0, u64::MAX),
            "--threads" => Why::Threads { value: v },
            "--size" => Why::Size { value: v },
            "--start" => Why::Start { value: v },
            "--rule" => Why::OneOf {
                value: v,
                choices: &[
                    "node-counting",
                    "modified-node-counting",
                    "random-walk",
                    "lrta",
                    "edge-counting",
                    "vertex-ant-walk",
                ],
            },
            "--connectivity" => Why::OneOf {
                value: v,
                choices: &["4", "8"],
            },
            "--markings" => Why::OneOf {
                value: v,
                choices: &["shared", "private"],
            },
            _ => Why::Map { text: map },
        };
        let names = vec![flag.to_string(), value.clone()];
        args.push(flag.to_string());
        args.push(value);
        case(format!("grid {flag}"), args, names, false, why)
    }

    fn sim_flag(&mut self, dir: &Path) -> Case {
        let world = self.pick(&["arena-2x2.5", "l-room", "u-room"]);
        let mut args: Vec<String> = ["sim", world, "--duration", "1"].map(String::from).to_vec();
        let flags = [
            "--robots",
            "--coverages",
            "--duration",
            "--sample-every",
            "--trials",
            "--seed",
            "--threads",
            "--trace-every",
            "--controller",
            "--trails",
            "--set",
            "--set",
            "--set",
            "--trace",
            "--log-rate",
        ];
        let flag = self.pick(&flags);
        let mut names = vec![flag.to_string()];
        let mut why = Why::Never;
        let value = match flag {
            "--set" => {
                let key = self.pick(SET_KEYS);
                let value = if self.chance(60) {
                    self.pick(TOML_NUMBERS)
                } else {
                    self.pick(WRONG_TYPES)
                };
                names.push(key.to_string());
                why = Why::Field {
                    key: key.into(),
                    value: value.into(),
                };
                format!("{key}={value}")
            }
            "--trace-every" => {
                args.extend(["--trace".into(), dir.join("t.csv").to_string_lossy().into()]);
                self.number()
            }
            "--trace" => {
                let target = self.pick(&[
                    "missing-dir/t.csv",
                    "",
                    ".",
                    "/",
                    "/proc/version",
                    "exists.csv",
                    "dir-target",
                ]);
                std::fs::write(dir.join("exists.csv"), "keep me").unwrap();
                std::fs::create_dir_all(dir.join("dir-target")).unwrap();
                let target = if target.is_empty() || target.starts_with('/') {
                    target.to_string()
                } else {
                    dir.join(target).to_string_lossy().into_owned()
                };
                why = why::new_file(Path::new(&target));
                target
            }
            "--log-rate" => {
                args.extend(["--log".into(), dir.join("l.mcap").to_string_lossy().into()]);
                let key = self.pick(&["poses", "grids", "scene", "x", ""]);
                let rate = format!("{key}={}", self.number());
                why = Why::Rate {
                    value: rate.clone(),
                    keys: &["poses", "grids", "scene"],
                };
                rate
            }
            _ => self.number(),
        };
        if matches!(why, Why::Never) {
            let v = value.clone();
            why = match flag {
                "--robots" => whole(v, 1, u32::MAX.into()),
                "--coverages" => whole(v, 1, 1_000_000),
                "--trials" => whole(v, 1, u64::MAX),
                "--seed" => whole(v, 0, u64::MAX),
                "--threads" => Why::Threads { value: v },
                "--controller" => Why::OneOf {
                    value: v,
                    choices: &["pebbles", "no-trails"],
                },
                "--trails" => Why::OneOf {
                    value: v,
                    choices: &["shared", "private"],
                },
                // --duration, --sample-every, --trace-every: seconds.
                _ => Why::Positive { value: v },
            };
        }
        names.push(value.clone());
        args.push(flag.to_string());
        args.push(value);
        case(format!("sim {flag}"), args, names, false, why)
    }

    /// Runs that ask for much: many trials, robots, private rasters, fine cells and
    /// patches, big grids. Each is refused up front or small enough to finish.
    fn resources(&mut self) -> Case {
        if self.chance(30) {
            let mut args: Vec<String> = ["grid", "--trials", "2", "--coverages", "2"]
                .map(String::from)
                .to_vec();
            let size = self.pick(&[
                "65535x65535",
                "20000x20000",
                "5000x5000",
                "100x100",
                "1x100000",
            ]);
            let robots = self.pick(&["1", "1000", "100000", "4294967296"]);
            args.extend([
                "--size".into(),
                size.into(),
                "--robots".into(),
                robots.into(),
            ]);
            let private = self.chance(50);
            if private {
                args.extend(["--markings".into(), "private".into()]);
            }
            let trials = self.pick(&["2", "1000000000", "18446744073709551615"]);
            args[2] = trials.into();
            // Memory in closed form: a u32 count per cell for the visits and for each set
            // of markings (one shared, or one per robot), 32 bytes of state per robot, on
            // each of the machine's threads.
            let (w, h) = size.split_once('x').unwrap();
            let cells = w.parse::<f64>().unwrap() * h.parse::<f64>().unwrap();
            let r: f64 = robots.parse().unwrap();
            let sets = if private { r } else { 1.0 };
            let why = Why::Fits {
                what: format!("{size} cells, {robots} robots, private {private}"),
                bytes: threads() * (cells * 4.0 * (1.0 + sets) + 32.0 * r),
            };
            return case("grid resources".into(), args, vec!["--".into()], false, why);
        }
        let world = self.pick(&["arena-2x2.5", "terrain-10x10", "offices", "u-room"]);
        let mut args: Vec<String> = ["sim", world, "--duration", "0.5"]
            .map(String::from)
            .to_vec();
        let mut names = vec![world.to_string()];
        // What the run asks for, for its memory estimate: the world's area (m²) and
        // robots, then the defaults (shared trails, 5 mm cells, 5 cm patches, one trial,
        // a sample every 5 s) unless changed below.
        let (area, mut robots) = match world {
            "arena-2x2.5" => (5.0, 1.0),
            "terrain-10x10" => (100.0, 1.0),
            "offices" => (96.0, 2.0),
            _ => (7.0, 1.0),
        };
        let (mut private, mut cell, mut patch, mut trials) = (false, 0.005, 0.05, 1.0);
        let (mut duration, mut every) = (0.5, 5.0);
        for _ in 0..1 + self.below(3) {
            let extra: Vec<String> = match self.below(6) {
                0 => {
                    private = true;
                    vec!["--trails".into(), "private".into()]
                }
                1 => {
                    let n = self.pick(&["20", "200", "100000", "4294967295"]);
                    robots = n.parse().unwrap();
                    vec!["--robots".into(), n.into()]
                }
                2 => {
                    let n = self.pick(&["1000000000", "4294967295", "18446744073709551615"]);
                    trials = n.parse().unwrap();
                    vec!["--trials".into(), n.into()]
                }
                3 => {
                    let c = self.pick(&["0.001", "0.0011", "0.002"]);
                    cell = c.parse().unwrap();
                    vec!["--set".into(), format!("trail.cell_size_m={c}")]
                }
                4 => {
                    let p = self.pick(&["0.001", "0.004", "0.006", "0.01"]);
                    patch = p.parse().unwrap();
                    vec!["--set".into(), format!("coverage.patch={p}")]
                }
                _ => {
                    let d = self.pick(&["1e9", "1e12", "4294967296"]);
                    args[3] = d.to_string();
                    duration = d.parse().unwrap();
                    every = 0.034;
                    names.push("--duration".into());
                    vec!["--sample-every".into(), "0.034".into()]
                }
            };
            names.extend(extra.iter().filter(|a| a.starts_with("--")).cloned());
            args.extend(extra);
        }
        names.push("memory".into());
        // Memory in closed form: a u16 darkness per trail cell (one raster, or one per
        // robot), 8 bytes per coverage patch and 4 KiB per robot on each thread, and an
        // 8-byte sample of each trial's covered fraction every `every` seconds.
        let rasters = if private { robots } else { 1.0 };
        let why = Why::Fits {
            what: format!(
                "{world}: {robots} robots, private {private}, cell {cell} m, patch {patch} m, \
                 {trials} trials of {duration} s sampled every {every} s"
            ),
            bytes: threads()
                * (area / (cell * cell) * 2.0 * rasters
                    + area / (patch * patch) * 8.0
                    + 4096.0 * robots)
                + trials * (duration / every + 1.0) * 8.0,
        };
        case("sim resources".into(), args, names, false, why)
    }

    fn experiment_flag(&mut self, dir: &Path) -> Case {
        let name = self.pick(&["regular", "node-counting"]);
        let out = dir.join("out").to_string_lossy().into_owned();
        let mut args: Vec<String> = ["experiment", name, "--quick", "--trials", "1", "--out"]
            .map(String::from)
            .to_vec();
        args.push(out);
        let flags = [
            "--trials",
            "--seed",
            "--threads",
            "--set",
            "--markdown",
            "--out",
        ];
        let flag = self.pick(&flags);
        let mut names = vec![flag.to_string()];
        let mut why = Why::Never;
        let value = match flag {
            "--set" => {
                let key = self.pick(SET_KEYS);
                names.push(key.to_string());
                let value = self.pick(TOML_NUMBERS);
                why = Why::Field {
                    key: key.into(),
                    value: value.into(),
                };
                format!("{key}={value}")
            }
            "--markdown" | "--out" => {
                std::fs::write(dir.join("a-file"), "x").unwrap();
                let target = self.pick(&["a-file/x", "", "/proc/x", "a-file"]);
                let target = if target.is_empty() || target.starts_with('/') {
                    target.to_string()
                } else {
                    dir.join(target).to_string_lossy().into_owned()
                };
                why = why::new_file(Path::new(&target));
                target
            }
            _ => self.number(),
        };
        if matches!(why, Why::Never) {
            let v = value.clone();
            why = match flag {
                "--trials" => whole(v, 1, u64::MAX),
                "--seed" => whole(v, 0, u64::MAX),
                _ => Why::Threads { value: v },
            };
        }
        names.push(value.clone());
        args.push(flag.to_string());
        args.push(value);
        case(format!("experiment {flag}"), args, names, false, why)
    }

    fn calibrate(&mut self, dir: &Path) -> Case {
        let path = dir.join("saturation.json");
        let text = self.pick(&[
            "",
            "{",
            "[]",
            "null",
            "{\"schema\": 1}",
            "{\"experiment\": \"saturation\"}",
            "\u{0}\u{ff}garbage",
        ]);
        std::fs::write(&path, text).unwrap();
        let mut args: Vec<String> = vec!["calibrate".into(), "--trials".into()];
        args.push(if self.chance(30) {
            self.number()
        } else {
            "2".into()
        });
        args.push("--from".into());
        let from = if self.chance(20) {
            dir.to_string_lossy().into_owned()
        } else {
            path.to_string_lossy().into_owned()
        };
        args.push(from.clone());
        // None of the texts is a saturation report, nor is a directory.
        case(
            "calibrate".into(),
            args,
            vec![from, "--trials".into()],
            false,
            Why::Never,
        )
    }

    /// A mutated world file, checked or run.
    fn world(&mut self, dir: &Path) -> Case {
        let (base, text) = BASES[self.below(BASES.len())];
        let path = dir.join(format!("{base}.toml"));
        let mut needs_line = true;
        let mut why = Why::Never;
        let (label, bytes): (&str, Vec<u8>) = match self.below(14) {
            0 => {
                let cut = self.below(text.len());
                needs_line = false;
                why = cut_reason(text, cut);
                ("truncated", text.as_bytes()[..cut].to_vec())
            }
            1 => (
                "line removed",
                self.edit_lines(text, |g, lines| {
                    let i = g.below(lines.len());
                    why = Why::Line {
                        line: lines[i].clone(),
                        key: key_path(lines, i),
                        next_is_header: next_is_header(lines, i),
                        repeated: false,
                    };
                    lines.remove(i);
                }),
            ),
            2 => (
                "line repeated",
                self.edit_lines(text, |g, lines| {
                    let i = g.below(lines.len());
                    let l = lines[i].clone();
                    why = Why::Line {
                        line: l.clone(),
                        key: key_path(lines, i),
                        next_is_header: false,
                        repeated: true,
                    };
                    lines.insert(i, l);
                }),
            ),
            3 => (
                "unknown field",
                self.edit_lines(text, |g, lines| {
                    let headers: Vec<usize> = (0..lines.len())
                        .filter(|&i| lines[i].starts_with('['))
                        .collect();
                    let at = if headers.is_empty() || g.chance(20) {
                        0
                    } else {
                        headers[g.below(headers.len())] + 1
                    };
                    lines.insert(at, "bogus_field = 1".into());
                }),
            ),
            4..=6 => {
                let (bytes, w) = self.replace_value(text, TOML_NUMBERS);
                why = w;
                ("extreme number", bytes)
            }
            7..=8 => {
                let (bytes, w) = self.replace_value(text, WRONG_TYPES);
                why = w;
                ("wrong type", bytes)
            }
            9 => ("robot in a wall", {
                let (x, y) = *self.pick(&[
                    &(0.0, 0.0),
                    &(-1.0, -1.0),
                    &(2.0, 1.3),
                    &(1e9, 1e9),
                    &(0.05, 0.05),
                    &(3.2, 2.2),
                ]);
                why = Why::RobotAt {
                    base: base.into(),
                    x,
                    y,
                };
                format!("{text}\n[[robots]]\nx = {x:?}\ny = {y:?}\n").into_bytes()
            }),
            10 => ("huge count", {
                let n = self.pick(&["4294967295", "1000000", "100000", "0", "-1"]);
                let extras = [
                    format!("[random_robots]\ncount = {n}\n"),
                    format!("[[faults]]\nkind = \"erase\"\ncount = {n}\nat = {{ time = 0.5 }}\n"),
                    format!("[[faults]]\nkind = \"kidnap\"\nrobot = {n}\nat = {{ time = 0.5 }}\n"),
                    format!(
                        "[[faults]]\nkind = \"fail\"\nrobot = 0\nat = {{ coverage = {n}, covered = 0.5 }}\n"
                    ),
                    format!(
                        "[[walls]]\nkind = \"polygon\"\npoints = [{}]\n",
                        (0..5000)
                            .map(|i| {
                                let a = f64::from(i) * std::f64::consts::TAU / 5000.0;
                                format!("[{:.6}, {:.6}]", 1.0 + 0.2 * a.cos(), 1.2 + 0.2 * a.sin())
                            })
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    format!("[coverage]\npatch = {}\n", n.trim_start_matches('-')),
                    format!(
                        "[[walls]]\nkind = \"polyline\"\npoints = [{}]\n",
                        (0..2000)
                            .map(|i| format!("[{:.4}, 1.0]", 0.1 + f64::from(i) * 0.0009))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ];
                let which = self.below(extras.len());
                // Robots of each base: one listed, and in every-field one random one too.
                let robots = if base == "every-field" { 2 } else { 1 };
                let value = n.to_string();
                why = match which {
                    // A second [random_robots] or [coverage] table is a duplicate.
                    0 if !text.contains("[random_robots]") => Why::Field {
                        key: "random_robots.count".into(),
                        value,
                    },
                    1 => Why::Field {
                        key: "faults[].count".into(),
                        value,
                    },
                    2 => whole(value, 0, robots - 1),
                    3 => whole(value, 1, u64::MAX),
                    // A circle of radius 0.2 m about (1.0, 1.2).
                    4 => Why::Region {
                        base: base.into(),
                        x: 1.0,
                        y: 1.2,
                        hx: 0.2,
                        hy: 0.2,
                    },
                    // A line along y = 1 from x = 0.1 to 1.9.
                    6 => Why::Region {
                        base: base.into(),
                        x: 1.0,
                        y: 1.0,
                        hx: 0.9,
                        hy: 0.0,
                    },
                    _ => Why::Never,
                };
                let extra = &extras[which];
                format!("{text}\n{extra}").into_bytes()
            }),
            11 => {
                needs_line = false;
                let n = 1 + self.below(4096);
                let bytes: Vec<u8> = (0..n).map(|_| self.rng.next_u64() as u8).collect();
                let keep = if self.chance(50) {
                    self.below(text.len())
                } else {
                    0
                };
                let mut v = text.as_bytes()[..keep].to_vec();
                v.extend(bytes);
                ("binary garbage", v)
            }
            12 => {
                // Not a regular file: a directory, a named pipe, a dangling link, a path
                // through a file, a missing file, an odd name.
                let kind = self.below(6);
                let odd: PathBuf = match kind {
                    0 => {
                        std::fs::create_dir_all(dir.join("a-dir.toml")).unwrap();
                        dir.join("a-dir.toml")
                    }
                    1 => {
                        let p = dir.join("pipe.toml");
                        let made = Command::new("mkfifo").arg(&p).status();
                        assert!(made.is_ok_and(|s| s.success()), "mkfifo");
                        p
                    }
                    2 => {
                        let p = dir.join("dangling.toml");
                        std::os::unix::fs::symlink(dir.join("nowhere"), &p).unwrap();
                        p
                    }
                    3 => {
                        std::fs::write(dir.join("plain"), text).unwrap();
                        dir.join("plain").join("x.toml")
                    }
                    4 => dir.join("missing.toml"),
                    _ => {
                        // A name that is not UTF-8, holding a valid world.
                        let mut name = b"caf\xe9-".to_vec();
                        name.extend(b"world.toml");
                        let p = dir.join(OsString::from_vec(name));
                        std::fs::write(&p, text).unwrap();
                        p
                    }
                };
                let shown = odd.to_string_lossy().into_owned();
                let name = odd
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or(shown);
                let mut args = vec![OsString::from("check"), odd.clone().into()];
                if self.chance(40) {
                    args = ["sim".into(), odd.into(), "--duration".into(), "0.5".into()].to_vec();
                }
                // Only the name that is not UTF-8 holds a world, unchanged.
                let why = if kind == 5 {
                    Why::Unchanged { base: base.into() }
                } else {
                    Why::Never
                };
                return Case {
                    label: "not a regular file".into(),
                    args,
                    names: vec![name],
                    needs_line: false,
                    why,
                };
            }
            _ => ("empty or blank", {
                needs_line = false;
                self.pick(&["", "\n", "   ", "# only a comment\n", "\u{feff}"])
                    .as_bytes()
                    .to_vec()
            }),
        };
        std::fs::write(&path, bytes).unwrap();
        let p = path.to_string_lossy().into_owned();
        let args: Vec<String> = if self.chance(70) {
            vec!["check".into(), p.clone()]
        } else {
            ["sim", &p, "--duration", "1", "--trials", "1"]
                .map(String::from)
                .to_vec()
        };
        let mut c = case(
            format!("world: {label}"),
            args,
            vec![format!("{base}.toml")],
            needs_line,
            why,
        );
        c.needs_line = needs_line;
        c
    }

    /// `text` with its lines edited by `f` (which sees at least one line).
    fn edit_lines(&mut self, text: &str, f: impl FnOnce(&mut Self, &mut Vec<String>)) -> Vec<u8> {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        f(self, &mut lines);
        (lines.join("\n") + "\n").into_bytes()
    }

    /// `text` with the value of one `key = value` line replaced by one of `values`, and
    /// why that may be valid.
    fn replace_value(&mut self, text: &str, values: &[&str]) -> (Vec<u8>, Why) {
        let value = self.pick(values);
        let mut why = Why::Never;
        let bytes = self.edit_lines(text, |g, lines| {
            let fields: Vec<usize> = (0..lines.len())
                .filter(|&i| !lines[i].starts_with('#') && lines[i].contains(" = "))
                .collect();
            let i = fields[g.below(fields.len())];
            let path = key_path(lines, i);
            let (key, old) = lines[i].split_once(" = ").unwrap();
            let field = Why::Field {
                key: path.clone(),
                value: value.to_string(),
            };
            // Inside an array or inline table, replace one number; else the whole value.
            let new = if old.starts_with(['[', '{']) && g.chance(70) {
                let nums: Vec<(usize, usize)> = number_spans(old);
                if nums.is_empty() {
                    why = field;
                    value.to_string()
                } else {
                    let (a, b) = nums[g.below(nums.len())];
                    why = Why::Element {
                        key: path,
                        value: value.to_string(),
                    };
                    format!("{}{value}{}", &old[..a], &old[b..])
                }
            } else {
                why = field;
                value.to_string()
            };
            lines[i] = format!("{key} = {new}");
        });
        (bytes, why)
    }
}

/// The field line `i` of a world sets, as `table.key` (a `[[table]]` entry's as
/// `table[].key`; a header as its table).
fn key_path(lines: &[String], i: usize) -> String {
    let header = |l: &str| -> Option<String> {
        let t = l.trim();
        if let Some(inner) = t.strip_prefix("[[") {
            Some(format!("{}[]", inner.trim_end_matches("]]").trim()))
        } else {
            t.strip_prefix('[')
                .map(|inner| inner.trim_end_matches(']').trim().to_string())
        }
    };
    if let Some(h) = header(&lines[i]) {
        return h;
    }
    let key = lines[i].split_once('=').map_or("", |(k, _)| k).trim();
    match (0..i).rev().find_map(|j| header(&lines[j])) {
        Some(table) => format!("{table}.{key}"),
        None => key.to_string(),
    }
}

/// Whether the first line after `i` that is not blank or a comment is a header (or
/// there is none).
fn next_is_header(lines: &[String], i: usize) -> bool {
    lines[i + 1..]
        .iter()
        .map(|l| l.trim())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_none_or(|l| l.starts_with('['))
}

/// Why `text` cut at byte `cut` may still be a valid world: the cut falls at a line's
/// start or in a comment, and each line it drops could be left out.
fn cut_reason(text: &str, cut: usize) -> Why {
    let Some(kept) = text.get(..cut) else {
        // A cut inside a character: never a valid file.
        return Why::Never;
    };
    let start = kept.rfind('\n').map_or(0, |n| n + 1);
    let lines: Vec<String> = text.lines().map(String::from).collect();
    let first = kept[..start].lines().count();
    let kept_line = kept[start..].to_string();
    // The line the cut falls in is dropped whole when nothing of it is kept but spaces;
    // a header dropped takes its fields with it, so those are not required.
    let from = if kept_line.trim().is_empty() {
        first
    } else {
        first + 1
    };
    let header_dropped = |i: usize| {
        (from..=i)
            .rev()
            .any(|j| lines[j].trim_start().starts_with('['))
    };
    let removed = (from..lines.len())
        .filter(|&i| !header_dropped(i) || lines[i].trim_start().starts_with('['))
        .map(|i| {
            let is_header = lines[i].trim_start().starts_with('[');
            // A header whose whole table goes too may go if the table is optional.
            let next = is_header && optional_table(&key_path(&lines, i));
            (lines[i].clone(), key_path(&lines, i), next)
        })
        .collect();
    let kept_key = if first < lines.len() {
        key_path(&lines, first)
    } else {
        String::new()
    };
    Why::Cut {
        kept_line,
        kept_key,
        removed,
    }
}

/// Tables a world may leave out (all but `[boundary]`, and `[[robots]]`, which the
/// bases without random robots need).
fn optional_table(table: &str) -> bool {
    !matches!(table, "boundary" | "robots[]")
}

/// Byte ranges of the numbers in `s`.
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let start = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b".eE-+".contains(&b[i])) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

fn case(label: String, args: Vec<String>, names: Vec<String>, needs_line: bool, why: Why) -> Case {
    Case {
        label,
        args: args.into_iter().map(OsString::from).collect(),
        names: names.into_iter().filter(|n| !n.trim().is_empty()).collect(),
        needs_line,
        why,
    }
}

/// Threads a run uses by default (`--threads 0`: one per core).
fn threads() -> f64 {
    std::thread::available_parallelism().map_or(1.0, |n| n.get() as f64)
}

/// [`Why::Whole`].
fn whole(value: String, lo: u64, hi: u64) -> Why {
    Why::Whole { value, lo, hi }
}

/// Kinds of case that must never exit 0: a world with a field the schema does not have
/// (`deny_unknown_fields`), bytes that are not a world, nothing at all. Their generators
/// give no reason to accept them ([`Why::Never`]); every other kind carries the reason
/// it may be accepted, checked on exit 0.
const NEVER_VALID: &[&str] = &[
    "world: unknown field",
    "world: binary garbage",
    "world: empty or blank",
];

/// What one run did.
struct Run {
    class: Class,
    detail: String,
}

fn run(case: &Case, dir: &Path) -> Run {
    let out = dir.join("stdout");
    let err = dir.join("stderr");
    let mut child = Command::new("prlimit")
        .arg(format!("--as={ADDRESS_SPACE}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_antcov"))
        .args(&case.args)
        .env("ANTCOV_MAX_MEMORY", MEMORY_CAP)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("prlimit runs antcov");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&err).unwrap_or_default()).into_owned();
    let first = stderr
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .to_string();
    let Some(status) = status else {
        return Run {
            class: Class::Failure,
            detail: format!("timeout after {TIMEOUT:?}"),
        };
    };
    let code = status.code();
    if stderr.contains("panicked") || stderr.contains("memory allocation") {
        return Run {
            class: Class::Failure,
            detail: format!("exit {code:?}: {}", stderr.trim()),
        };
    }
    match code {
        Some(0) => match case.why.holds() {
            Ok(()) => Run {
                class: Class::Accepted,
                detail: format!("{:?}", case.why),
            },
            Err(why_not) => Run {
                class: Class::Failure,
                detail: format!(
                    "exit 0, but {why_not} ({:?}); stdout {}",
                    case.why,
                    String::from_utf8_lossy(&std::fs::read(&out).unwrap_or_default()).trim()
                ),
            },
        },
        Some(1 | 2) => {
            let lines = stderr.lines().filter(|l| !l.trim().is_empty()).count();
            let clap = first.starts_with("error:");
            let check = case.args[0] == "check";
            let short = clap || lines <= 1 || (check && lines <= 2);
            let named = case.names.iter().any(|n| stderr.contains(n.as_str()));
            // A missing field has no line; its message names it.
            let line = !case.needs_line || has_line(&stderr) || stderr.contains("missing field");
            if short && named && line {
                Run {
                    class: Class::Rejected,
                    detail: first,
                }
            } else {
                Run {
                    class: Class::Vague,
                    detail: format!(
                        "exit {code:?}, {} (short {short}, named {named}, line {line})",
                        stderr.trim()
                    ),
                }
            }
        }
        _ => Run {
            class: Class::Failure,
            detail: format!("exit {code:?} ({status}): {}", stderr.trim()),
        },
    }
}

/// Whether `s` gives a line: `file:LINE:COL:` or `line N`.
fn has_line(s: &str) -> bool {
    s.split(':').collect::<Vec<_>>().windows(2).any(|w| {
        !w[0].is_empty()
            && w[0].bytes().all(|b| b.is_ascii_digit())
            && w[1].chars().all(|c| c.is_ascii_digit())
            && !w[1].is_empty()
    }) || s.contains("line ")
}

#[test]
fn generated_bad_inputs_are_rejected_cleanly_or_run() {
    let count: usize = std::env::var("ANTCOV_BAD_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let seed: u64 = std::env::var("ANTCOV_BAD_INPUTS_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(17);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-inputs");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut g = Gen {
        rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        dir: dir.clone(),
    };
    let cases: Vec<Case> = (0..count).map(|i| g.case(i)).collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Class, String)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = cases.get(i) else { break };
                    let r = run(case, &dir.join(format!("case-{i}")));
                    results.lock().unwrap().push((i, r.class, r.detail));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    let tally = |c: Class| results.iter().filter(|r| r.1 == c).count();
    let (rejected, accepted, vague, failed) = (
        tally(Class::Rejected),
        tally(Class::Accepted),
        tally(Class::Vague),
        tally(Class::Failure),
    );
    // `ANTCOV_BAD_INPUTS_SHOW=1` lists the accepted cases too.
    let show_accepted = std::env::var_os("ANTCOV_BAD_INPUTS_SHOW").is_some();
    let mut report = String::new();
    for (i, class, detail) in &results {
        if matches!(class, Class::Vague | Class::Failure)
            || (show_accepted && *class == Class::Accepted)
        {
            let c = &cases[*i];
            report += &format!(
                "\ncase {i} ({}) {class:?}: antcov {}\n  {detail}",
                c.label,
                c.args
                    .iter()
                    .map(|a| format!("{:?}", a))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
    }
    // How many of each kind were accepted, so a reader sees what exit 0 was for.
    let mut by_label: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    for (i, class, _) in &results {
        if *class == Class::Accepted {
            *by_label.entry(cases[*i].label.as_str()).or_default() += 1;
        }
    }
    eprintln!(
        "bad inputs (seed {seed}): {count} cases: {rejected} rejected cleanly, {accepted} \
         accepted and finished ({by_label:?}), {vague} vague rejections, {failed} \
         failures{report}"
    );
    assert_eq!(vague + failed, 0, "{report}");
    // The generator makes bad inputs: most of them must be rejected, and each kind that
    // can never be valid was generated and rejected at least once at the default count.
    assert!(
        rejected > accepted,
        "{rejected} rejected, {accepted} accepted"
    );
    for c in cases
        .iter()
        .filter(|c| NEVER_VALID.contains(&c.label.as_str()))
    {
        assert!(matches!(c.why, Why::Never), "{}: {:?}", c.label, c.why);
    }
    if count >= 300 {
        for label in NEVER_VALID {
            assert!(
                cases.iter().any(|c| c.label == *label),
                "no {label:?} case among {count}"
            );
        }
    }
}
