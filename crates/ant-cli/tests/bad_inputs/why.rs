//! Why a generated case may exit 0. Each generator that can make a valid case says what
//! it drew and why that could be valid; on exit 0 the test checks the reason against the
//! valid values written out here, from the help text (`antcov help`) and
//! `worlds/README.md`, not from antcov's own checks. An exit 0 whose reason does not hold
//! is a failure: antcov took a value outside its documented range, or the range here is
//! wrong.

use std::path::{Path, PathBuf};

/// The most threads `--threads` takes (its help: "0 (one per core) to 256").
const MAX_THREADS: u64 = 256;

/// The cases' memory cap (`ANTCOV_MAX_MEMORY=1G`), bytes.
const MEMORY_CAP_BYTES: f64 = (1u64 << 30) as f64;

/// Why a case may be accepted.
#[derive(Debug, Clone)]
pub enum Why {
    /// No reading of the case is valid.
    Never,
    /// A whole number in `lo..=hi` (the flag's help: "a whole number ≥ LO").
    Whole { value: String, lo: u64, hi: u64 },
    /// `--threads`: a whole number from 0 (one per core) to [`MAX_THREADS`].
    Threads { value: String },
    /// A finite number above 0.
    Positive { value: String },
    /// One of the flag's choices.
    OneOf {
        value: String,
        choices: &'static [&'static str],
    },
    /// `--size WIDTHxHEIGHT`: two whole numbers ≥ 1.
    Size { value: String },
    /// `--start X,Y`: a cell of the 5 × 5 open grid, or `corner` or `random`.
    Start { value: String },
    /// `--world`: lines of '.' and '#' holding at least one '.'.
    Map { text: String },
    /// `--log-rate KEY=N`: a key of the topic list and a rate above 0.
    Rate {
        value: String,
        keys: &'static [&'static str],
    },
    /// A world field set to `value` (`--set KEY=VALUE`, or a line of a world file):
    /// `key` is a field of the schema and `value`, as TOML, is inside its range.
    Field { key: String, value: String },
    /// One number inside an array or inline table of `key` set to `value`: a coordinate
    /// (finite and within the bases' 100 m) or a fault's trigger (finite, ≥ 0).
    Element { key: String, value: String },
    /// A world with `line` removed (or, `repeated`, doubled): valid if it was blank or
    /// a comment, or (removed) an optional field or a header with nothing under it.
    Line {
        line: String,
        key: String,
        next_is_header: bool,
        repeated: bool,
    },
    /// A world cut off inside the line `kept_line` (of field `kept_key`, what is left of
    /// it): valid if what is left of that line is blank, a comment or a field still in
    /// range, and every line cut off (text, field, whether it is a header whose optional
    /// table goes whole) is one that `Line` allows to remove.
    Cut {
        kept_line: String,
        kept_key: String,
        removed: Vec<(String, String, bool)>,
    },
    /// A robot listed at `(x, y)`, heading 0: its 0.41 × 0.30 m body must lie inside the
    /// base's boundary and clear of its solid walls.
    RobotAt { base: String, x: f64, y: f64 },
    /// A file or directory `path` to write: valid if, when the case was made, it did not
    /// exist yet and its directory did (`fresh`).
    NewFile { path: PathBuf, fresh: bool },
    /// A box of half-sides `hx` × `hy` about `(x, y)` (a wall appended to a world): it
    /// must lie inside the base's boundary or on it (walls may cross other walls).
    Region {
        base: String,
        x: f64,
        y: f64,
        hx: f64,
        hy: f64,
    },
    /// A base world, unchanged, under another name.
    Unchanged { base: String },
    /// A run whose memory, estimated in closed form by its generator (`what`), stays
    /// under the cap the cases run with.
    Fits { what: String, bytes: f64 },
}

impl Why {
    /// `Ok` if the reason holds, else why not.
    pub fn holds(&self) -> Result<(), String> {
        let fail = |s: String| Err(s);
        match self {
            Why::Never => fail("no reading of this case is valid".into()),
            Why::Whole { value, lo, hi } => match whole(value) {
                Some(v) if v >= i128::from(*lo) && v <= i128::from(*hi) => Ok(()),
                _ => fail(format!("{value:?} is not a whole number in {lo}..={hi}")),
            },
            Why::Threads { value } => match value.parse::<u64>() {
                Ok(v) if v <= MAX_THREADS => Ok(()),
                _ => fail(format!(
                    "{value:?} is not a thread count in 0..={MAX_THREADS}"
                )),
            },
            Why::Positive { value } => match real(value) {
                Some(v) if v.is_finite() && v > 0.0 => Ok(()),
                _ => fail(format!("{value:?} is not a finite number above 0")),
            },
            Why::OneOf { value, choices } => {
                if choices.contains(&value.as_str()) {
                    Ok(())
                } else {
                    fail(format!("{value:?} is not one of {choices:?}"))
                }
            }
            Why::Size { value } => {
                let ok = value
                    .split_once('x')
                    .is_some_and(|(a, b)| [a, b].iter().all(|n| whole(n).is_some_and(|v| v >= 1)));
                if ok {
                    Ok(())
                } else {
                    fail(format!(
                        "{value:?} is not WIDTHxHEIGHT of whole numbers ≥ 1"
                    ))
                }
            }
            Why::Start { value } => {
                let cell = value.split_once(',').is_some_and(|(a, b)| {
                    [a, b]
                        .iter()
                        .all(|n| whole(n).is_some_and(|v| (0..5).contains(&v)))
                });
                if cell || value == "corner" || value == "random" {
                    Ok(())
                } else {
                    fail(format!("{value:?} is not a cell of the 5 x 5 grid"))
                }
            }
            Why::Map { text } => {
                let chars = text.chars().all(|c| matches!(c, '.' | '#' | '\n'));
                if chars && text.contains('.') {
                    Ok(())
                } else {
                    fail(format!(
                        "{text:?} is not a map of '.' and '#' with a free cell"
                    ))
                }
            }
            Why::Rate { value, keys } => {
                let ok = value.split_once('=').is_some_and(|(k, n)| {
                    keys.contains(&k) && real(n).is_some_and(|v| v.is_finite() && v > 0.0)
                });
                if ok {
                    Ok(())
                } else {
                    fail(format!("{value:?} is not KEY=RATE with a key of {keys:?}"))
                }
            }
            Why::Field { key, value } => field(key, value),
            // A fault's trigger: a time ≥ 0, a covered fraction in (0, 1], a coverage ≥ 1.
            Why::Element { key, value } if key == "faults[].at" => match real(value) {
                Some(v) if v.is_finite() && v >= 0.0 => Ok(()),
                _ => fail(format!("{key}: {value:?} is not a trigger ≥ 0")),
            },
            Why::Element { key, value } => match real(value) {
                Some(v) if v.is_finite() && v.abs() <= 100.0 => Ok(()),
                _ => fail(format!("{key}: {value:?} is not a coordinate within 100 m")),
            },
            Why::Line {
                line,
                key,
                next_is_header,
                repeated,
            } => {
                let t = line.trim();
                if t.is_empty() || t.starts_with('#') {
                    return Ok(());
                }
                if *repeated {
                    return fail(format!("{line:?} repeated is a duplicate"));
                }
                removable(t, key, *next_is_header)
            }
            Why::Cut {
                kept_line,
                kept_key,
                removed,
            } => {
                let t = kept_line.trim_start();
                if !(t.is_empty() || t.starts_with('#')) {
                    match t.split_once(" = ") {
                        Some((_, value)) => field(kept_key, value)?,
                        None => return fail(format!("the cut leaves {kept_line:?} half written")),
                    }
                }
                for (line, key, next_is_header) in removed {
                    let t = line.trim();
                    if !(t.is_empty() || t.starts_with('#')) {
                        removable(t, key, *next_is_header)?;
                    }
                }
                Ok(())
            }
            Why::RobotAt { base, x, y } => box_fits(base, *x, *y, 0.205, 0.15),
            Why::Region { base, x, y, hx, hy } => box_in_boundary(base, *x, *y, *hx, *hy),
            Why::NewFile { path, fresh } => {
                if *fresh && !path.starts_with("/proc") {
                    Ok(())
                } else {
                    fail(format!(
                        "{} is not a new file in a directory",
                        path.display()
                    ))
                }
            }
            Why::Unchanged { base } => {
                if ["arena", "l-room", "u-room", "every-field"].contains(&base.as_str()) {
                    Ok(())
                } else {
                    fail(format!("{base} is not a base world"))
                }
            }
            Why::Fits { what, bytes } => {
                if *bytes <= MEMORY_CAP_BYTES {
                    Ok(())
                } else {
                    fail(format!("{what}: about {bytes:.3e} bytes, over the cap"))
                }
            }
        }
    }
}

/// A whole number as the help spells it: decimal digits, an optional sign.
fn whole(s: &str) -> Option<i128> {
    let digits = s.strip_prefix(['-', '+']).unwrap_or(s);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

/// A real number as Rust and TOML spell it (`nan`, `inf` included); `None` for other text.
fn real(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.is_empty() || t.contains([',', 'x']) {
        return None;
    }
    t.parse().ok()
}

/// A TOML value's kind, for the values the generator draws.
#[derive(Debug, PartialEq)]
enum Toml {
    Int(i128),
    Float(f64),
    Bool,
    Str,
    Array,
    Table,
    Other,
}

fn toml(value: &str) -> Toml {
    let v = value.trim();
    if let Some(i) = whole(v) {
        return Toml::Int(i);
    }
    if v == "true" || v == "false" {
        return Toml::Bool;
    }
    if v.starts_with(['"', '\'']) {
        return Toml::Str;
    }
    if v.starts_with('[') {
        return Toml::Array;
    }
    if v.starts_with('{') {
        return Toml::Table;
    }
    // TOML spells the non-finite floats nan, inf, +inf, -inf; digits with a point or an
    // exponent are floats.
    match v.parse::<f64>() {
        Ok(f)
            if v.bytes().any(|b| b.is_ascii_digit())
                || ["nan", "inf", "-inf", "+inf"].contains(&v) =>
        {
            Toml::Float(f)
        }
        _ => Toml::Other,
    }
}

/// What a field holds (worlds/README.md's tables).
#[derive(Debug, Clone, Copy)]
enum Range {
    /// A whole number in `lo..=hi`.
    Whole(i128, i128),
    /// A number in `lo..=hi` (`open_lo`: above `lo`).
    Real {
        lo: f64,
        open_lo: bool,
        hi: f64,
    },
    /// A finite number.
    Finite,
    Bool,
    Str,
    /// An array (of points, robots, faults).
    Array,
    /// A fault's trigger: an inline table of `time`, `covered` and `coverage`.
    Trigger,
}

const INF: f64 = f64::INFINITY;

fn positive() -> Range {
    Range::Real {
        lo: 0.0,
        open_lo: true,
        hi: INF,
    }
}

fn at_least_zero() -> Range {
    Range::Real {
        lo: 0.0,
        open_lo: false,
        hi: INF,
    }
}

fn unit(open_lo: bool) -> Range {
    Range::Real {
        lo: 0.0,
        open_lo,
        hi: 1.0,
    }
}

/// The documented range of `key` (`table.field`; `[[table]]` entries as `table[].field`),
/// and whether the field may be left out.
fn range(key: &str) -> Option<(Range, bool)> {
    let (r, optional) = match key {
        "schema" => (Range::Whole(1, 1), false),
        "name" => (Range::Str, false),
        "description" => (Range::Str, true),
        "boundary.kind" | "walls[].kind" | "faults[].kind" => (Range::Str, false),
        "boundary.points" | "walls[].points" | "boundary.min" | "walls[].min" | "walls[].a"
        | "walls[].b" => (Range::Array, false),
        "boundary.width" | "boundary.height" | "walls[].width" | "walls[].height" => {
            (positive(), false)
        }
        "boundary.rotation" | "walls[].rotation" => (Range::Finite, true),
        "robots" | "faults" => (Range::Array, true),
        "robots[].x" | "robots[].y" => (Range::Finite, false),
        "robots[].heading" => (Range::Finite, true),
        "random_robots.count" => (Range::Whole(1, u32::MAX.into()), false),
        "random_robots.clearance" => (at_least_zero(), true),
        "coverage.patch" => (positive(), true),
        "coverage.wall_margin" => (at_least_zero(), true),
        "coverage.exclude_unreachable" => (Range::Bool, true),
        "faults[].at" => (Range::Trigger, true),
        "faults[].robot" => (Range::Whole(0, u32::MAX.into()), false),
        "faults[].count" => (Range::Whole(1, u32::MAX.into()), true),
        "faults[].width" | "faults[].height" => (positive(), true),
        "faults[].distance" => (at_least_zero(), true),
        "faults[].direction" => (Range::Finite, true),
        "faults[].ink" => (unit(true), true),
        "faults[].sigma" => (at_least_zero(), true),
        "faults[].dropout" | "robot.ir.dropout" => (unit(false), true),
        "robot.length"
        | "robot.width"
        | "robot.mass"
        | "robot.max_track_speed"
        | "robot.ir.max_range"
        | "robot.ir.min_range" => (positive(), true),
        "robot.track_slip" => (
            Range::Real {
                lo: 0.0,
                open_lo: false,
                hi: 0.5,
            },
            true,
        ),
        "robot.track_bias" => (
            Range::Real {
                lo: -0.2,
                open_lo: false,
                hi: 0.2,
            },
            true,
        ),
        "robot.ir.noise_std" => (at_least_zero(), true),
        // "no other value is accepted" than the paper's 5 Hz.
        "controller.tick_hz" => (
            Range::Real {
                lo: 5.0,
                open_lo: false,
                hi: 5.0,
            },
            true,
        ),
        "controller.obstacle_weight" | "controller.trail_weight" => (at_least_zero(), true),
        "controller.max_speed" => (positive(), true),
        "trail.cell_size_m" | "trail.pen.width_m" | "trail.evaporation_half_life_s" => {
            (positive(), true)
        }
        "trail.pen.deposit" | "trail.proximeters.threshold" => (unit(true), true),
        "trail.enabled" | "trail.cleaning.enabled" => (Range::Bool, true),
        // 0 < dt ≤ 0.1, dividing the 0.2 s control period: checked in `field`.
        "run.dt" => (
            Range::Real {
                lo: 0.0,
                open_lo: true,
                hi: 0.1,
            },
            true,
        ),
        "run.duration" | "run.stuck_window" | "run.stuck_distance" => (positive(), true),
        "run.seed" => (Range::Whole(0, u64::MAX.into()), true),
        "run.coverages" => (Range::Whole(1, 1_000_000), true),
        "run.trails" | "run.controller" => (Range::Str, true),
        _ => return None,
    };
    Some((r, optional))
}

/// Whether `value` (TOML) lies in the documented range of field `key`.
fn field(key: &str, value: &str) -> Result<(), String> {
    let Some((r, _)) = range(key) else {
        return Err(format!(
            "{key:?} is not a field of the schema with a documented range"
        ));
    };
    let v = toml(value);
    let ok = match (r, &v) {
        (Range::Whole(lo, hi), Toml::Int(i)) => (lo..=hi).contains(i),
        (Range::Real { lo, open_lo, hi }, Toml::Int(i)) => {
            let f = *i as f64;
            (if open_lo { f > lo } else { f >= lo }) && f <= hi
        }
        (Range::Real { lo, open_lo, hi }, Toml::Float(f)) => {
            f.is_finite() && (if open_lo { *f > lo } else { *f >= lo }) && *f <= hi
        }
        (Range::Finite, Toml::Int(_)) => true,
        (Range::Finite, Toml::Float(f)) => f.is_finite(),
        (Range::Bool, Toml::Bool) | (Range::Str, Toml::Str) | (Range::Array, Toml::Array) => true,
        (Range::Trigger, Toml::Table) => value
            .trim()
            .trim_start_matches('{')
            .trim_end_matches('}')
            .split(',')
            .filter(|kv| !kv.trim().is_empty())
            .all(|kv| {
                let k = kv.split_once('=').map_or("", |(k, _)| k).trim();
                ["time", "covered", "coverage"].contains(&k)
            }),
        _ => false,
    };
    let step = key != "run.dt"
        || match v {
            Toml::Float(f) => ((0.2 / f) - (0.2 / f).round()).abs() < 1e-6,
            Toml::Int(_) => false,
            _ => true,
        };
    if ok && step {
        Ok(())
    } else {
        Err(format!(
            "{key} = {value} is outside its documented range {r:?}"
        ))
    }
}

/// Whether the `key = value` line or header `t` may be removed from a world.
fn removable(t: &str, key: &str, next_is_header: bool) -> Result<(), String> {
    if t.starts_with('[') {
        return if next_is_header {
            Ok(())
        } else {
            Err(format!(
                "removing {t:?} moves its fields into the table above"
            ))
        };
    }
    match range(key) {
        Some((_, true)) => Ok(()),
        Some((_, false)) => Err(format!("{key} is required")),
        None => Err(format!("{key:?} is not a field of the schema")),
    }
}

/// Corners of each base's boundary, and its solid walls' corners (every-field's rotated
/// rectangle by its unrotated corners grown by 0.2 m, which holds the rotated one).
fn outline(base: &str) -> (Vec<[f64; 2]>, Vec<Vec<[f64; 2]>>) {
    match base {
        "arena" => (vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.5], [0.0, 2.5]], vec![]),
        "l-room" => (
            vec![
                [0.0, 0.0],
                [3.0, 0.0],
                [3.0, 1.5],
                [1.5, 1.5],
                [1.5, 3.0],
                [0.0, 3.0],
            ],
            vec![],
        ),
        "u-room" => (
            vec![
                [0.0, 0.0],
                [3.0, 0.0],
                [3.0, 3.0],
                [2.0, 3.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [1.0, 3.0],
                [0.0, 3.0],
            ],
            vec![],
        ),
        _ => (
            vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [2.0, 3.5], [0.0, 3.0]],
            vec![
                vec![[1.3, 0.8], [2.7, 0.8], [2.7, 2.0], [1.3, 2.0]],
                vec![[3.0, 2.0], [3.5, 2.0], [3.2, 2.6]],
            ],
        ),
    }
}

fn inside(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
        {
            c = !c;
        }
    }
    c
}

/// Whether `p` lies on an edge of `poly` (within a micrometre).
fn on_edge(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    (0..poly.len()).any(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        (a[0] + t * dx - p[0]).hypot(a[1] + t * dy - p[1]) < 1e-6
    })
}

/// [`box_fits`] without the walls: where a new wall may go.
fn box_in_boundary(base: &str, x: f64, y: f64, hl: f64, hw: f64) -> Result<(), String> {
    box_within(base, x, y, hl, hw, false)
}

/// A box of half-sides `hl` × `hw` about `(x, y)`, sampled along its edges: every sample
/// inside the boundary or on it ("every point must lie inside the boundary or on it") and
/// not inside a solid wall: a necessary condition of a valid start.
fn box_fits(base: &str, x: f64, y: f64, hl: f64, hw: f64) -> Result<(), String> {
    box_within(base, x, y, hl, hw, true)
}

fn box_within(
    base: &str,
    x: f64,
    y: f64,
    hl: f64,
    hw: f64,
    clear_of_walls: bool,
) -> Result<(), String> {
    let (boundary, mut walls) = outline(base);
    if !clear_of_walls {
        walls.clear();
    }
    for i in 0..=40 {
        let s = f64::from(i) / 40.0;
        for p in [
            [x - hl + 2.0 * hl * s, y - hw],
            [x - hl + 2.0 * hl * s, y + hw],
            [x - hl, y - hw + 2.0 * hw * s],
            [x + hl, y - hw + 2.0 * hw * s],
        ] {
            let in_boundary = inside(p, &boundary) || on_edge(p, &boundary);
            if !in_boundary || walls.iter().any(|w| inside(p, w) && !on_edge(p, w)) {
                return Err(format!(
                    "a {:.2} x {:.2} m box at ({x}, {y}) is not in {base}'s free space",
                    2.0 * hl,
                    2.0 * hw
                ));
            }
        }
    }
    Ok(())
}

/// [`Why::NewFile`] for `p` as it is now.
pub fn new_file(p: &Path) -> Why {
    let parent_is_dir = p.parent().is_some_and(|d| d.is_dir());
    Why::NewFile {
        path: p.to_path_buf(),
        fresh: !p.as_os_str().is_empty() && parent_is_dir && std::fs::symlink_metadata(p).is_err(),
    }
}
