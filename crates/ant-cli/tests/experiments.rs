//! `antcov experiment` as a user meets it: each runnable experiment in `--quick` mode
//! shows the direction of the paper's claim, writes its files, refuses to overwrite,
//! rejects unknown names, survives an interruption, and is deterministic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

#[path = "../../ant-sim/tests/pinned/mod.rs"]
mod pinned;

/// Pins the measured value of `quantity`'s row in the quick run `v` (seed 1 unless the
/// test says) to the committed reference `tests/data/quick_reference.json`, made by
/// `ANTCOV_PIN_UPDATE=1 cargo test --release -p ant-cli --test integration experiments::`.
/// The physics trials are seeded and bit-reproducible and the reports keep full
/// precision, so the tolerance, 1e-6 of the unit, only allows for a float's last digits.
fn pin_row(v: &Value, quantity: &str) {
    let name = format!("{} --quick: {quantity}", v["experiment"].as_str().unwrap());
    pin_value(&name, f(&row(v, quantity)["value"]));
}

/// Pins `value` under `name` in the quick runs' reference (see [`pin_row`]).
fn pin_value(name: &str, value: f64) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/quick_reference.json");
    pinned::pin(&file, name, value, 1e-6);
}

fn antcov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .output()
        .expect("the antcov binary runs")
}

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("experiments")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `antcov experiment NAME --quick --out DIR EXTRA…`, expects success, returns the JSON.
fn quick(name: &str, dir: &Path, extra: &[&str]) -> Value {
    let d = dir.to_str().unwrap();
    let out = antcov(&[&["experiment", name, "--quick", "--out", d], extra].concat());
    assert!(out.status.success(), "{name}: {}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("measured [95 % CI], n"), "{stdout}");
    let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
    let v: Value = serde_json::from_str(&text).expect("NAME.json parses");
    let csv = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
    assert!(csv.starts_with("series,x,mean,ci_low,ci_high,n,not_completed\n"));
    let png = std::fs::read(dir.join(format!("{name}.png"))).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(v["experiment"], name);
    assert_eq!(v["complete"], true);
    assert_eq!(v["antcov_version"], env!("CARGO_PKG_VERSION"));
    v
}

/// The `measured` estimate of the table row whose quantity starts with `starts`.
fn row<'a>(v: &'a Value, starts: &str) -> &'a Value {
    let r = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["quantity"].as_str().unwrap().starts_with(starts))
        .unwrap_or_else(|| panic!("no row {starts:?}"));
    &r["measured"]
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// `(mean, ci_low, ci_high)` per point of the series called `name`.
fn series(v: &Value, name: &str) -> Vec<(f64, f64, f64)> {
    v["series"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"].as_str().unwrap().starts_with(name))
        .unwrap_or_else(|| panic!("no series {name:?}"))["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (f(&p["mean"]), f(&p["ci95"][0]), f(&p["ci95"][1])))
        .collect()
}

/// The check whose claim starts with `starts`.
fn check_of<'a>(v: &'a Value, starts: &str) -> &'a Value {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["claim"].as_str().unwrap().starts_with(starts))
        .unwrap_or_else(|| panic!("no check {starts:?} in {}", v["checks"]))
}

/// `pass`, `fail` or `not-decided: KIND` of the check whose claim starts with `starts`.
fn verdict(v: &Value, starts: &str) -> String {
    outcome(check_of(v, starts))
}

fn outcome(c: &Value) -> String {
    let v = &c["verdict"];
    match v["outcome"].as_str().unwrap() {
        "not-decided" => format!("not-decided: {}", v["reason"]["kind"].as_str().unwrap()),
        o => o.to_string(),
    }
}

#[test]
fn node_counting_rises_peaks_and_settles_at_the_random_walk_level() {
    let dir = scratch("node-counting");
    let v = quick("node-counting", &dir, &[]);
    let mnc = series(&v, "modified node counting");
    let rw = series(&v, "random walk");
    let nc = series(&v, "node counting");
    let (peak_at, peak) = mnc
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.0.total_cmp(&b.1.0))
        .unwrap();
    let first = mnc[0];
    // Rise: the peak's CI lies above the first coverage's.
    assert!(peak.1 > first.2, "peak {peak:?} vs first {first:?}");
    // Peak above the random walk: above the upper CI of every random-walk coverage.
    let rw_max_hi = rw.iter().map(|p| p.2).fold(f64::MIN, f64::max);
    assert!(
        peak.1 > rw_max_hi,
        "peak {peak:?} vs random walk up to {rw_max_hi}"
    );
    assert!(peak_at + 10 < mnc.len(), "peak at coverage {}", peak_at + 1);
    // Settle: the difference's CI lies inside ±10 % of the random-walk level, read off
    // the rows (the margin is the experiment's stated one).
    let d = row(&v, "settled level - random-walk level");
    let level = row(&v, "random-walk level");
    let margin = 0.1 * f(&level["value"]);
    assert!(
        -margin <= f(&d["ci95"][0]) && f(&d["ci95"][1]) <= margin,
        "difference {d} vs margin {margin}"
    );
    // Node counting stays far below the random walk at the end.
    let nc_late = nc[nc.len() - 1].0;
    assert!(nc_late < 0.5 * rw[rw.len() - 1].0, "{nc_late}");
    // The quick run of seed 1, a committed reference (grid trials are bit-reproducible):
    // the random-walk level 3774 rounds, the peak at coverage 68.
    assert!((f(&level["value"]) - 3774.0).abs() < 1.0, "{level}");
    assert_eq!(
        f(&row(&v, "modified NC peak coverage index")["value"]),
        68.0
    );
    for claim in [
        "the cover time rises",
        "the peak is above the random-walk level",
        "the peak comes before the settled window",
        "it settles at the random-walk level",
        "node counting stays small",
    ] {
        assert_eq!(verdict(&v, claim), "pass", "{claim}: {}", v["checks"]);
    }
}

#[test]
fn team_shared_markings_beat_private_ones() {
    let dir = scratch("team");
    let v = quick("team", &dir, &[]);
    let shared = series(&v, "shared");
    let private = series(&v, "private");
    assert!(
        shared[0].2 < private[0].1,
        "first coverage: shared {:?} private {:?}",
        shared[0],
        private[0]
    );
    let ratio = row(&v, "speed-up: first cover time");
    assert!(f(&ratio["ci95"][0]) > 1.0, "{ratio}");
    assert_eq!(ratio["unit"], "x");
    // The journal does not say which moves its grid allowed: both are reported and
    // checked against its 2.95x.
    let ratio8 = row(
        &v,
        "speed-up: first cover time private / shared, 8-connectivity",
    );
    // The quick run of seed 1 (grid trials are bit-reproducible): 2.32x, whose CI reaches
    // across the journal's ±20 % band's lower edge (2.36), so not decided, and 2.78x,
    // whose CI lies inside the band.
    assert!((f(&ratio["value"]) - 2.32).abs() < 0.005, "{ratio}");
    assert!((f(&ratio8["value"]) - 2.78).abs() < 0.005, "{ratio8}");
    assert!(
        f(&ratio["ci95"][0]) < 2.36 && f(&ratio["ci95"][1]) > 2.36,
        "{ratio}"
    );
    assert_eq!(
        verdict(&v, "the journal's 2.95x, 4-connectivity"),
        "not-decided: too-few-trials"
    );
    assert_eq!(verdict(&v, "the journal's 2.95x, 8-connectivity"), "pass");
    // The physics part: three robots in the quick arena, three trials per trail mode,
    // all complete (three trials cannot decide the direction; the full run does).
    let floor = row(&v, "floor: speed-up private / shared");
    assert_eq!(floor["n"], 3, "{floor}");
    pin_row(&v, "floor: speed-up private / shared");
    pin_row(&v, "floor: time to 95 % covered, shared");
    let stalled = row(&v, "floor: trials not completing coverage 1");
    assert_eq!(f(&stalled["value"]), 0.0, "{stalled}");
    // The same pair again with cleaning off.
    let bare = row(&v, "floor without cleaning: speed-up private / shared");
    assert_eq!(bare["n"], 3, "{bare}");
    pin_row(&v, "floor without cleaning: speed-up private / shared");
    let stalled = row(
        &v,
        "floor without cleaning: trials not completing coverage 1",
    );
    assert_eq!(f(&stalled["value"]), 0.0, "{stalled}");
}

#[test]
fn results_do_not_depend_on_threads() {
    let (a, b) = (scratch("threads-1"), scratch("threads-2"));
    // A grid experiment and a physics one.
    for experiment in ["team", "erase"] {
        quick(experiment, &a, &["--threads", "1", "--seed", "7"]);
        quick(experiment, &b, &["--threads", "2", "--seed", "7"]);
        for ext in ["json", "csv"] {
            let name = format!("{experiment}.{ext}");
            assert_eq!(
                std::fs::read(a.join(&name)).unwrap(),
                std::fs::read(b.join(&name)).unwrap(),
                "{name}"
            );
        }
    }
}

#[test]
fn existing_files_are_not_overwritten_without_force() {
    let dir = scratch("force");
    quick("team", &dir, &["--trials", "5"]);
    let d = dir.to_str().unwrap();
    let again = antcov(&["experiment", "team", "--quick", "--out", d, "--trials", "5"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        stderr(&again).contains("team.json exists"),
        "{}",
        stderr(&again)
    );
    assert!(stderr(&again).contains("--force"));
    quick("team", &dir, &["--trials", "5", "--force"]);
}

#[test]
fn unknown_names_are_usage_errors_listing_the_valid_ones() {
    let out = antcov(&["experiment", "no-such-thing"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    for name in ["node-counting", "team", "regular", "factory", "all"] {
        assert!(err.contains(name), "{err}");
    }
}

#[test]
fn list_shows_every_experiment_and_what_it_checks() {
    let out = antcov(&["experiment", "--list"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for name in ["regular", "node-counting", "team", "factory"] {
        assert!(text.contains(&format!("\n{name} ")), "{text}");
    }
    assert!(text.contains("checks: "), "{text}");
    // The one sweep beyond the paper is listed, and marked as left out of `all`.
    let sweep = text
        .split("\nsaturation-sensitivity ")
        .nth(1)
        .unwrap_or_else(|| panic!("no saturation-sensitivity in {text}"));
    let entry = sweep.split("\n").take(3).collect::<Vec<_>>().join("\n");
    assert!(entry.contains("not run by `all`"), "{entry}");
    assert_eq!(text.matches("not run by `all`").count(), 1, "{text}");
}

#[test]
fn unwritable_output_directory_is_a_clear_error() {
    let dir = scratch("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let target = file.join("results");
    let out = antcov(&[
        "experiment",
        "team",
        "--quick",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("cannot create output directory"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn an_interrupted_run_writes_what_finished_and_says_what_is_missing() {
    let dir = scratch("interrupted");
    let d = dir.to_str().unwrap();
    // One thread: the stop lands after exactly 30 of the 40 shared-markings trials.
    let out = antcov(&[
        "experiment",
        "team",
        "--quick",
        "--threads",
        "1",
        "--out",
        d,
        "--interrupt-after-trials",
        "30",
    ]);
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(stderr(&out).contains("interrupted"), "{}", stderr(&out));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("team.json")).unwrap()).unwrap();
    assert_eq!(v["complete"], false);
    let missing = v["missing"].to_string();
    assert!(
        missing.contains("shared markings, 4-connectivity: 10 of 40 trials"),
        "{missing}"
    );
    assert!(
        missing.contains("private markings, 4-connectivity: 40 of 40 trials"),
        "{missing}"
    );
    assert_eq!(series(&v, "shared").len(), 5);
    assert!(dir.join("team.png").exists());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("INTERRUPTED"), "{stdout}");
}

#[test]
fn markdown_summary_links_the_figures() {
    let dir = scratch("markdown");
    quick("team", &dir.join("results"), &["--trials", "5"]);
    let md = dir.join("RESULTS.md");
    let out = antcov(&[
        "experiment",
        "--out",
        dir.join("results").to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("![14 robots"), "{text}");
    assert!(text.contains("(results/team.png)"), "{text}");
    assert!(text.contains("| node-counting | | not run | | |"), "{text}");
    // --replot redraws the figures from the JSON alone.
    let png = dir.join("results").join("team.png");
    std::fs::remove_file(&png).unwrap();
    let out = antcov(&[
        "experiment",
        "--out",
        dir.join("results").to_str().unwrap(),
        "--replot",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
}

#[test]
fn runs_record_their_time_and_markdown_compares_two_runs_side_by_side() {
    let dir = scratch("compare");
    let (drops, pen) = (dir.join("drops"), dir.join("pen"));
    quick("team", &drops, &["--trials", "2", "--threads", "1"]);
    quick(
        "team",
        &pen,
        &[
            "--trials",
            "2",
            "--threads",
            "1",
            "--set",
            "trail.kind=\"pen\"",
        ],
    );
    let time: Value =
        serde_json::from_str(&std::fs::read_to_string(drops.join("team.time.json")).unwrap())
            .unwrap();
    assert_eq!(time["experiment"], "team");
    assert_eq!(time["threads"], 1);
    assert!(f(&time["wall_seconds"]) > 0.0, "{time}");

    let md = dir.join("RESULTS.md");
    let (d, p, m) = (
        drops.to_str().unwrap(),
        pen.to_str().unwrap(),
        md.to_str().unwrap(),
    );
    let out = antcov(&["experiment", "--out", d, "--compare", p, "--markdown", m]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&md).unwrap();
    // The summary has a line per run, each with its wall time.
    assert!(
        text.contains("| [team](#team) (trail.kind = drops) |"),
        "{text}"
    );
    assert!(
        text.contains("| [team](#team) (trail.kind = pen) |"),
        "{text}"
    );
    assert_eq!(text.matches(" on 1 thread |").count(), 2, "{text}");
    // The table has a column per run; both runs' checks and figures follow.
    assert!(
        text.contains("| quantity | paper | trail.kind = drops: [95 % CI], n | trail.kind = pen: [95 % CI], n |"),
        "{text}"
    );
    // Each measured cell names how it was estimated by a letter listed under the table,
    // one letter per method.
    let list = text
        .split("\nEstimated by:\n\n")
        .nth(1)
        .unwrap_or_else(|| panic!("no list of methods in {text}"));
    let methods: Vec<&str> = list.lines().take_while(|l| l.starts_with("- (")).collect();
    assert!(methods.len() >= 2, "{list}");
    assert!(
        methods[0].starts_with("- (a) ") && methods[1].starts_with("- (b) "),
        "{list}"
    );
    let mut unique = methods.iter().map(|m| &m[6..]).collect::<Vec<_>>();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), methods.len(), "{list}");
    assert!(text.contains("Checks, trail.kind = pen:"), "{text}");
    assert!(
        text.contains("(drops/team.png)") && text.contains("(pen/team.png)"),
        "{text}"
    );
    // The grid rows (no trail model) agree between the runs; the floor rows do not.
    let cells = |starts: &str| -> Vec<String> {
        let line = text
            .lines()
            .find(|l| l.starts_with(starts))
            .unwrap_or_else(|| panic!("no row {starts:?} in {text}"));
        line.trim_end_matches(" |")
            .split(" | ")
            .map(String::from)
            .collect()
    };
    let grid = cells("| speed-up: first cover time private / shared, 4-connectivity");
    assert_eq!(grid[2], grid[3], "{grid:?}");
    let floor = cells("| floor: speed-up private / shared");
    assert_ne!(floor[2], floor[3], "{floor:?}");

    // A --compare directory without reports is refused before anything runs.
    let empty = scratch("compare-empty");
    let out = antcov(&[
        "experiment",
        "--out",
        d,
        "--compare",
        empty.to_str().unwrap(),
        "--markdown",
        m,
        "--force",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--compare"), "{}", stderr(&out));

    // A damaged timing file is an error naming it, not a summary without it.
    std::fs::write(drops.join("team.time.json"), "{").unwrap();
    let out = antcov(&["experiment", "--out", d, "--markdown", m, "--force"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("team.time.json: not an experiment's timing"),
        "{}",
        stderr(&out)
    );
}

/// Whether the check whose claim starts with `starts` passed.
fn check(v: &Value, starts: &str) -> bool {
    verdict(v, starts) == "pass"
}

#[test]
fn regular_coverage_completes_and_its_curve_only_rises() {
    let dir = scratch("regular");
    let v = quick("regular", &dir, &[]);
    assert!(check(&v, "every trial completes the first coverage"));
    let first = row(&v, "cover time, coverage 1");
    assert_eq!(first["unit"], "s");
    // Each trial's covered fraction of the first coverage never falls, so neither does
    // the mean; it starts low and ends at 100 % once every trial is done.
    let curve = series(&v, "simulated Pebbles");
    assert!(curve.windows(2).all(|w| w[1].0 >= w[0].0 - 1e-9));
    assert!(curve[0].0 < 20.0 && (curve[curve.len() - 1].0 - 100.0).abs() < 1e-9);
    // The median first cover time comes before the mean curve reads 100 % (sample i is
    // at i + 1 s): by then every trial, so more than half, had finished.
    let done = curve.iter().position(|p| p.0 > 100.0 - 1e-9).unwrap() as f64 + 1.0;
    assert!(
        f(&first["value"]) > 20.0 && f(&first["value"]) <= done,
        "{first} vs all done at {done} s"
    );
    assert_eq!(f(&row(&v, "trials completing coverage 1")["value"]), 100.0);
    pin_row(&v, "cover time, coverage 1");
}

#[test]
fn without_trails_less_is_covered() {
    let dir = scratch("no-trails");
    let v = quick("no-trails", &dir, &[]);
    assert!(check(&v, "trails help"), "{}", v["checks"]);
    let with = series(&v, "regular");
    let without = series(&v, "no trails");
    assert!(
        without[450].0 < with[450].0,
        "at 451 s: {:?} vs {:?}",
        without[450],
        with[450]
    );
}

#[test]
fn faint_pen_and_kidnapped_runs_still_cover() {
    let dir = scratch("faults");
    let faint = quick("faint-pen", &dir, &[]);
    assert!(check(&faint, "still covers"), "{}", faint["checks"]);
    let kidnap = quick("kidnap", &dir, &[]);
    assert!(check(&kidnap, "copes"), "{}", kidnap["checks"]);
    pin_row(&kidnap, "first cover time, kidnapped");
    pin_row(&faint, "first cover time, faint pen");
}

#[test]
fn erased_areas_are_re_covered() {
    let dir = scratch("erase");
    let v = quick("erase", &dir, &[]);
    assert!(
        check(&v, "the erased areas are re-covered"),
        "{}",
        v["checks"]
    );
    let t = row(&v, "time from erase");
    // The share of re-covered trials only grows with time since the erase.
    let curve = series(&v, "erased areas");
    assert!(curve.windows(2).all(|w| w[1].0 >= w[0].0));
    assert_eq!(curve[curve.len() - 1].0, 100.0);
    // Every trial re-covered, so the median is the ceil(n / 2)-th recovery time: the
    // curve (share re-covered by whole second s) first reaches 50 % within a second of it.
    let half = curve.iter().position(|p| p.0 >= 50.0).unwrap() as f64;
    assert!(
        (f(&t["value"]) - half).abs() <= 1.0,
        "{t} vs the curve at 50 % at {half} s"
    );
}

#[test]
fn saturation_grows_and_cleaning_stays_flat() {
    let dir = scratch("saturation");
    let sat = quick("saturation", &dir, &[]);
    // Without cleaning the later coverages take longer than the first (the headline row).
    let growth = row(&sat, "settled level / first cover time");
    assert!(f(&growth["value"]) > 1.0, "{growth}");
    pin_row(&sat, "settled level / first cover time");
    assert_eq!(
        sat["rows"][0]["quantity"].as_str().unwrap(),
        growth_quantity(&sat)
    );
    // On a terrain saturated from the start the robot is slower than on a fresh one: it
    // does not complete a coverage in the time every fresh trial completes several, or
    // takes longer than the first fresh coverage.
    let done = row(&sat, "saturated from the start: trials completing");
    let slower = row(&sat, "saturated from the start: cover time / first");
    assert!(
        f(&done["value"]) < 100.0 || slower["value"].as_f64().is_some_and(|r| r > 1.0),
        "{done} {slower}"
    );
    // Which of the two it is, and by how much, is the committed reference's.
    pin_row(&sat, "saturated from the start: trials completing");
    pin_value(
        "saturation --quick: saturated from the start: cover time / first, measured",
        f64::from(u8::from(slower["value"].is_number())),
    );
    if slower["value"].is_number() {
        pin_row(&sat, "saturated from the start: cover time / first");
    }
    assert!(
        f(&row(&sat, "terrain that reads as trail at the end")["value"]) > 50.0,
        "{}",
        sat["rows"]
    );
    pin_row(&sat, "terrain that reads as trail at the end");
    calibrate_fits_k_to_the_physics_peak(&dir);
    let clean = quick("cleaning", &dir, &[]);
    // Less of the terrain reading as trail with cleaning is a row, not a check: cleaning
    // removes ink, so it holds by construction.
    assert!(
        clean["checks"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| !c["claim"].as_str().unwrap().contains("reads as trail")),
        "{}",
        clean["checks"]
    );
    // With cleaning, eight quick trials leave the slope's CI wider than the ±5 % margin:
    // -2.75 [-10.80, 5.30] % per coverage at seed 1, not decided.
    let constant = check_of(&clean, "the cover time stays constant");
    assert_eq!(
        outcome(constant),
        "not-decided: too-few-trials",
        "{constant}"
    );
    assert!(
        constant["detail"]
            .as_str()
            .is_some_and(|d| d.ends_with("-2.75 [-10.80, 5.30] % per coverage")),
        "{constant}"
    );
    // Without cleaning the quick arena's cover time grows by 7.70 % per coverage over six
    // coverages, but at eight trials its CI reaches below 0, and so does the gap's upper
    // end (-11.08 [-26.71, 4.55] %): not decided.
    let gap = check_of(&clean, "cleaning's constant is below the growth without it");
    assert_eq!(outcome(gap), "not-decided: too-few-trials", "{gap}");
    let plain = row(
        &clean,
        "change per coverage / mean, coverages 1-6, without cleaning",
    );
    let [lo, hi] = [0, 1].map(|i| f(&plain["ci95"][i]));
    assert!(f(&plain["value"]) > 0.0 && lo < 0.0 && hi < 30.0, "{plain}");
    // The stuck check covers both parts, with cleaning and without.
    assert!(
        check_of(&clean, "no trial with a robot stuck")["detail"]
            .as_str()
            .is_some_and(|d| d.contains("with cleaning: 0 of 8") && d.contains("without cleaning")),
        "{}",
        clean["checks"]
    );
}

/// The quick factory's stuck checks pass; its rows in TeamBots' clock are checks of their
/// own outcome, which `--check` (exit 0 here) neither fails nor counts as passed.
#[test]
fn factory_team_runs_without_getting_stuck() {
    let dir = scratch("factory");
    let v = quick("factory", &dir, &["--check"]);
    assert!(check(&v, "no trial with a robot stuck"), "{}", v["checks"]);
    assert!(check(&v, "no robot stays stuck"), "{}", v["checks"]);
    assert_eq!(f(&row(&v, "robots that got stuck")["value"]), 0.0);
    for claim in [
        "coverages in 1 h: the journal's 35 in 85 h",
        "mean cover time: the journal's 146.9 min",
        "mean cover time over the team's ideal sweep time",
    ] {
        assert_eq!(verdict(&v, claim), "not-comparable", "{}", v["checks"]);
        assert_eq!(
            check_of(&v, claim)["verdict"]["scale"]["kind"],
            "teambots-clock"
        );
    }
    let md = dir.join("RESULTS.md");
    let out = antcov(&[
        "experiment",
        "--out",
        dir.to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| 2 pass, 3 not comparable |"), "{text}");
    assert!(
        text.contains("- **not comparable: TeamBots' clock**: coverages in 1 h"),
        "{text}"
    );
}

/// The quick `saturation-sensitivity`: a level row per swept slip, the levels rising as the
/// slip falls, and the slip of 40x, when the sweep brackets it, between the two slips whose
/// levels lie on either side of 40x.
#[test]
fn saturation_sensitivity_sweeps_the_track_slip() {
    let dir = scratch("saturation-sensitivity");
    let v = quick("saturation-sensitivity", &dir, &[]);
    let slips = [0.01, 0.05, 0.3];
    let level_rows: Vec<&Value> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| {
            let q = r["quantity"].as_str().unwrap();
            q.starts_with("track slip ") && q.contains(": random-walk level / first")
        })
        .collect();
    assert_eq!(level_rows.len(), slips.len(), "{}", v["rows"]);
    let levels: Vec<f64> = slips
        .iter()
        .map(|s| f(&row(&v, &format!("track slip {s}: random-walk level"))["value"]))
        .collect();
    // The quick run's saturated starts at the two small slips may all be censored, so
    // their levels are lower bounds, ordered against the largest slip's but not between
    // themselves.
    assert!(levels[0] > levels[2] && levels[1] > levels[2], "{levels:?}");
    // At seed 1 one of the largest slip's three saturated starts is not covered in the
    // quick run either, so that level's interval has no upper end and the three trials
    // cannot order the two: not decided.
    let censored = f(&row(
        &v,
        "track slip 0.3: trials from the saturated start censored",
    )["value"]);
    assert!((censored - 100.0 / 3.0).abs() < 1e-9, "{censored}");
    assert_eq!(
        verdict(&v, "finding: the level rises as the slip falls"),
        "not-decided: too-few-trials",
        "{}",
        v["checks"]
    );
    // The CSV's level series is the table: a point per slip, with n and the censored.
    let points = v["series"][0]["points"].as_array().unwrap();
    assert_eq!(points.len(), slips.len(), "{}", v["series"]);
    for (p, s) in points.iter().zip(slips) {
        assert_eq!(f(&p["x"]), s);
        assert_eq!(p["n"], 3);
        assert!(p["not_completed"].as_u64().unwrap() <= 3, "{p}");
    }
    let at = row(&v, "track slip at which the level is 40x");
    if let Some(s) = at["value"].as_f64() {
        let i = levels
            .windows(2)
            .position(|w| w[0] >= 40.0 && 40.0 >= w[1])
            .expect("a bracketing pair");
        assert!(slips[i] <= s && s <= slips[i + 1], "{s} {levels:?}");
    } else {
        assert!(
            levels.windows(2).all(|w| !(w[0] >= 40.0 && 40.0 >= w[1])),
            "{levels:?}"
        );
    }
    // Findings of the model, not the paper's claims: the report says so.
    assert!(
        v["notes"][0]
            .as_str()
            .unwrap()
            .starts_with("These checks are findings about the model, not the paper's claims"),
        "{}",
        v["notes"]
    );
}

/// The quantity of the row whose label starts with "settled level".
fn growth_quantity(v: &Value) -> &str {
    v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["quantity"].as_str().unwrap())
        .find(|q| q.starts_with("settled level"))
        .unwrap()
}

/// `antcov calibrate` on the saturation report in `dir`: the measured peak index rises
/// with k, and the fitted k (if the physics peak is in range) lies inside its interval.
fn calibrate_fits_k_to_the_physics_peak(dir: &Path) {
    let from = dir.join("saturation.json");
    let fig9 = dir.join("fig9.png");
    let out = antcov(&[
        "calibrate",
        "--from",
        from.to_str().unwrap(),
        "--trials",
        "24",
        "--json",
        "--figure",
        fig9.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Fig. 9: both curves on one plot.
    assert_eq!(&std::fs::read(&fig9).unwrap()[..4], b"\x89PNG");
    let fit: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Saved beside the report, the fit and its figure get a section of the summary.
    std::fs::write(dir.join("calibrate.json"), &out.stdout).unwrap();
    let md = dir.join("RESULTS.md");
    let summary = antcov(&[
        "experiment",
        "--out",
        dir.to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert!(summary.status.success(), "{}", stderr(&summary));
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(
        text.contains("| [calibrate](#calibrate) (Fig. 9) | k = 170 |"),
        "{text}"
    );
    assert!(text.contains("\n## calibrate\n"), "{text}");
    assert!(text.contains("![Fig. 9](fig9.png)"), "{text}");
    let fitted = match fit["k"].as_f64() {
        Some(k) if fit["reason"].is_null() => {
            format!("| fitted k | 170 (chosen by hand) | {k:.0} [")
        }
        _ => "| fitted k | 170 (chosen by hand) | none: ".to_string(),
    };
    assert!(text.contains(&fitted), "{fitted} in {text}");
    assert_eq!(fit["antcov_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(fit["from"], from.to_str().unwrap());
    let curve: Vec<(f64, f64)> = fit["curve"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (f(&p[0]), f(&p[1])))
        .collect();
    // The k curve runs up the grid until a peak index passes the physics' target (the
    // upper end of its interval): every point before the last is at or below it, and
    // the last is past it unless the grid ran out (15 values of k).
    let goal = f(&fit["target"]["ci95"][1]).max(f(&fit["target"]["value"]));
    let (last, before) = curve.split_last().expect("a k curve of at least one point");
    assert!(before.iter().all(|p| p.1 <= goal), "{goal}: {fit}");
    assert!(last.1 > goal || curve.len() == 15, "{goal}: {fit}");
    // The quick saturation run is the drop model's on the 2 x 2.5 m arena: 5 m² / 225
    // cells over a 3 cm drop's 7.07 cm² is about 31 drops per cell.
    assert_eq!(fit["trail_model"], "drops", "{fit}");
    let k_physical = f(&fit["k_physical"]);
    assert!((k_physical - 31.4).abs() < 0.5, "{fit}");
    assert!(
        curve
            .windows(2)
            .all(|w| w[1].0 > w[0].0 && w[1].1 >= w[0].1),
        "{fit}"
    );
    // Whether the quick run gives a fit, and its k, are the committed reference's.
    pin_value(
        "calibrate --trials 24 on saturation --quick: fitted",
        f64::from(u8::from(fit["k"].is_number())),
    );
    for (i, p) in curve.iter().enumerate() {
        pin_value(&format!("calibrate --trials 24: curve point {i}, k"), p.0);
        pin_value(
            &format!("calibrate --trials 24: curve point {i}, peak"),
            p.1,
        );
    }
    if let Some(k) = fit["k"].as_f64() {
        pin_value("calibrate --trials 24 on saturation --quick: k", k);
        assert!(fit["reason"].is_null(), "{fit}");
        if let (Some(lo), Some(hi)) = (fit["k_ci95"][0].as_f64(), fit["k_ci95"][1].as_f64()) {
            assert!(lo <= k && k <= hi, "{fit}");
        }
    } else {
        // No fit: the report says why, and a physics run that did not peak gives no k.
        assert!(!fit["reason"].as_str().unwrap_or("").is_empty(), "{fit}");
        if fit["physics_peaked"] == Value::Bool(false) {
            assert!(fit["k_ci95"].as_array().unwrap().iter().all(Value::is_null));
        }
    }
    // A missing report is a runtime error that says how to make one.
    let team = antcov(&[
        "calibrate",
        "--from",
        dir.join("nothing.json").to_str().unwrap(),
    ]);
    assert_eq!(team.status.code(), Some(1));
    assert!(
        stderr(&team).contains("antcov experiment saturation"),
        "{}",
        stderr(&team)
    );
}

#[test]
fn set_changes_the_worlds_of_an_experiment_and_is_recorded() {
    let (plain, set) = (scratch("set-plain"), scratch("set-changed"));
    let a = quick("faint-pen", &plain, &[]);
    let b = quick(
        "faint-pen",
        &set,
        &[
            "--set",
            "robot.track_slip=0",
            "--set",
            "robot.ir.max_range=0.25",
        ],
    );
    assert!(a["settings"].get("set").is_none(), "{}", a["settings"]);
    assert_eq!(
        b["settings"]["set"],
        serde_json::json!(["robot.track_slip=0", "robot.ir.max_range=0.25"])
    );
    // Both parts of the comparison run in the changed arena, so both cover times move.
    for quantity in ["first cover time, faint pen", "first cover time, regular"] {
        let (x, y) = (row(&a, quantity), row(&b, quantity));
        assert_ne!(x["value"], y["value"], "{quantity}: {x} vs {y}");
    }
    let bad = antcov(&[
        "experiment",
        "regular",
        "--quick",
        "--out",
        set.to_str().unwrap(),
        "--force",
        "--set",
        "robot.track_slip=0.9",
    ]);
    assert!(!bad.status.success());
    let e = stderr(&bad);
    assert!(
        e.contains("with --set robot.track_slip=0.9: robot.track_slip = 0.9 is out of range")
            && e.contains("0..=0.5"),
        "{e}"
    );
    // An experiment that loads no world refuses a setting (it would change nothing), and
    // writes nothing.
    let grid = scratch("set-grid");
    let refused = antcov(&[
        "experiment",
        "node-counting",
        "--quick",
        "--out",
        grid.to_str().unwrap(),
        "--set",
        "faults=nan",
    ]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let e = stderr(&refused);
    assert!(
        e.contains(
            "--set faults=NaN: experiment node-counting runs the grid model and loads no world"
        ),
        "{e}"
    );
    assert!(!grid.join("node-counting.json").exists());
}

/// `--check` exits 3 when a claim's check failed or a complete run could not decide it,
/// after writing the report, naming each such claim and why; it exits 0 when every check
/// passed; without `--check` the same runs exit 0.
#[test]
fn check_exits_3_exactly_when_a_claim_fails_or_is_not_decided() {
    // Every check of the quick node-counting run passes (pinned above).
    let dir = scratch("check-pass");
    let d = dir.to_str().unwrap();
    let out = antcov(&[
        "experiment",
        "node-counting",
        "--quick",
        "--out",
        d,
        "--check",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));

    // A robot four times too slow: with six trials the first cover time's interval lies
    // wholly above the ±25 % band (fail); with four no 95 % interval of a median exists
    // (not decided, naming n), and coverage 3 is reached by few trials.
    let slow = ["--set", "robot.max_track_speed=0.08"];
    for (trials, first) in [("6", "fail"), ("4", "not-decided: too-few-trials")] {
        let dir = scratch(&format!("check-slow-{trials}"));
        let d = dir.to_str().unwrap();
        let args = [
            &[
                "experiment",
                "regular",
                "--quick",
                "--trials",
                trials,
                "--out",
                d,
            ][..],
            &slow,
        ]
        .concat();
        let out = antcov(&[&args[..], &["--check"]].concat());
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(3), "{trials}: {err}");
        let v: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("regular.json")).unwrap())
                .unwrap();
        assert_eq!(v["complete"], true);
        assert_eq!(
            verdict(&v, "first cover time within"),
            first,
            "{}",
            v["checks"]
        );
        assert_eq!(verdict(&v, "every trial completes"), "pass");
        let unsettled: Vec<&Value> = v["checks"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| outcome(c) != "pass")
            .collect();
        assert!(unsettled.len() >= 3, "{}", v["checks"]);
        assert!(
            err.contains(&format!(
                "{} claim(s) failed or not decided",
                unsettled.len()
            )),
            "{err}"
        );
        for c in unsettled {
            assert_ne!(outcome(c), "not-decided: interrupted", "{c}");
            let claim = c["claim"].as_str().unwrap();
            assert!(
                err.contains(&format!("regular: {claim} (")),
                "{claim}: {err}"
            );
        }
        if trials == "4" {
            assert!(
                err.contains("(not decided: too few trials (n = 4, the test needs 6))"),
                "{err}"
            );
        }
        let again = antcov(&[&args[..], &["--force"]].concat());
        assert!(
            again.status.success(),
            "without --check: {}",
            stderr(&again)
        );
        // The summary counts each outcome once.
        let md = dir.join("RESULTS.md");
        let out = antcov(&["experiment", "--out", d, "--markdown", md.to_str().unwrap()]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = std::fs::read_to_string(&md).unwrap();
        let t = |o: &str| {
            v["checks"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|c| outcome(c).starts_with(o))
                .count()
        };
        let mut counts = format!("| {} pass", t("pass"));
        if t("fail") > 0 {
            counts += &format!(", {} FAIL", t("fail"));
        }
        counts += &format!(", {} not decided |", t("not-decided"));
        assert!(text.contains(&counts), "{counts} in {text}");
        assert!(text.contains("- **not decided: too few trials"), "{text}");
    }
}

#[test]
fn rooms_of_other_shapes_are_covered() {
    let dir = scratch("shapes");
    let v = quick("shapes", &dir, &[]);
    for world in ["l-room", "u-room", "offices"] {
        let done = row(&v, &format!("{world}: trials completing"));
        assert_eq!(done["n"], 2, "{done}");
        // Every quick trial covers its room within the cap, and no robot gets stuck.
        let t = row(&v, &format!("{world}: cover time, coverage 1"));
        assert!(f(&t["ci95"][1]) < 60_000.0, "{t}");
        pin_row(&v, &format!("{world}: cover time, coverage 1"));
        for claim in ["every trial completes", "no robot gets stuck"] {
            assert_eq!(
                verdict(&v, &format!("{world}: {claim}")),
                "pass",
                "{world}: {claim}: {}",
                v["checks"]
            );
        }
    }
}

#[test]
fn cleaning_copes_with_kidnaps_and_erased_trails() {
    let dir = scratch("cleaning-faults");
    let v = quick("cleaning-faults", &dir, &[]);
    assert!(
        check(&v, "kidnapped with cleaning: every trial completes"),
        "{}",
        v["checks"]
    );
    let done = row(&v, "trials whose erased areas were re-covered");
    assert_eq!(done["n"], 4, "{done}");
    // An erased trial runs until its areas are swept again, which its first coverage may
    // complete without (two of the four quick trials do).
    assert!(
        check(
            &v,
            "erased with cleaning: the areas are re-covered in every trial"
        ),
        "{}",
        v["checks"]
    );
    pin_row(&v, "first cover time, with cleaning");
    pin_row(&v, "trials whose erased areas were re-covered");
}

#[test]
fn no_trail_share_is_reported_over_a_band_of_wall_margins() {
    let dir = scratch("no-trails-margins");
    let v = quick("no-trails", &dir, &[]);
    // A wider margin leaves out more of the wall-side patches the baseline sweeps most,
    // so its covered share is lower; the band spans the three margins.
    let share = |m: &str| {
        f(&row(
            &v,
            &format!("covered at 451 s, no trails, wall margin {m} m"),
        )["value"])
    };
    let (a, b, c) = (share("0.2"), share("0.3"), share("0.4"));
    assert!(a > b && b > c, "{a} {b} {c}");
    let band = row(&v, "covered at 451 s, no trails, band");
    assert!(
        f(&band["ci95"][0]) <= c && a <= f(&band["ci95"][1]),
        "{band}"
    );
}
