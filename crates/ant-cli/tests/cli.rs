//! The `antcov` binary as a user meets it: exit codes, stdout/stderr split, JSON shape,
//! determinism of everything outside `timing`.

use std::process::{Command, Output};

fn antcov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .output()
        .expect("the antcov binary runs")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = antcov(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn without_timing(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut()
        .expect("an object")
        .remove("timing")
        .expect("a timing key");
    v
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn grid_json_has_the_documented_shape() {
    let v = json(&[
        "grid",
        "--size",
        "6x5",
        "--trials",
        "30",
        "--coverages",
        "3",
        "--json",
    ]);
    assert_eq!(v["rule"], "modified-node-counting");
    assert_eq!(v["seed"], 1);
    assert_eq!(v["trials"], 30);
    let coverages = v["coverages"].as_array().expect("a list");
    assert_eq!(coverages.len(), 3);
    for (i, c) in coverages.iter().enumerate() {
        assert_eq!(c["index"], i + 1);
        assert_eq!(c["n"], 30);
        let mean = c["mean"].as_f64().expect("a mean");
        let ci = c["ci95"].as_array().expect("[low, high]");
        assert!(ci[0].as_f64().unwrap() <= mean && mean <= ci[1].as_f64().unwrap());
        assert!(c["std"].as_f64().unwrap() >= 0.0 && c["median"].as_f64().unwrap() > 0.0);
    }
    // The first coverage of 30 cells takes at least 29 moves.
    assert!(coverages[0]["mean"].as_f64().unwrap() >= 29.0);
    assert!(v["timing"]["robot_steps_per_second"].as_f64().unwrap() > 0.0);
}

#[test]
fn grid_results_do_not_depend_on_threads_or_repetition() {
    let base = [
        "grid",
        "--size",
        "8x8",
        "--trials",
        "40",
        "--coverages",
        "4",
        "--json",
        "--seed",
        "5",
    ];
    let one = without_timing(json(&[&base[..], &["--threads", "1"]].concat()));
    let two = without_timing(json(&[&base[..], &["--threads", "2"]].concat()));
    let again = without_timing(json(&[&base[..], &["--threads", "2"]].concat()));
    assert_eq!(one, two);
    assert_eq!(two, again);
    let other_seed = without_timing(json(&[
        "grid",
        "--size",
        "8x8",
        "--trials",
        "40",
        "--coverages",
        "4",
        "--json",
        "--seed",
        "6",
    ]));
    assert_ne!(one["coverages"], other_seed["coverages"]);
}

#[test]
fn every_rule_runs() {
    for rule in [
        "node-counting",
        "modified-node-counting",
        "random-walk",
        "lrta",
        "edge-counting",
        "vertex-ant-walk",
    ] {
        let v = json(&[
            "grid",
            "--rule",
            rule,
            "--size",
            "5x4",
            "--trials",
            "5",
            "--coverages",
            "2",
            "--json",
        ]);
        assert_eq!(v["rule"], rule);
        assert_eq!(v["coverages"][1]["n"], 5, "{rule}");
    }
}

#[test]
fn usage_errors_exit_2_with_one_line() {
    for (args, needle) in [
        (&["grid", "--rule", "teleport"][..], "--rule"),
        (&["grid", "--size", "0x3"][..], "--size"),
        (&["grid", "--size", "ten"][..], "--size"),
        (&["grid", "--k", "0"][..], "k"),
        (&["grid", "--size", "2x2", "--robots", "5"][..], "robots"),
        (&["grid", "--start", "here"][..], "--start"),
        (&["grid", "--size", "3x3", "--start", "7,7"][..], "start"),
        (&["grid", "--trials", "0"][..], "trials"),
        (&["grid", "--coverages", "0"][..], "--coverages"),
        (&["grid", "--connectivity", "6"][..], "connectivity"),
    ] {
        let out = antcov(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn map_files_are_read_and_their_errors_named() {
    let dir = std::env::temp_dir().join(format!("antcov-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("room.map");
    std::fs::write(&good, "....\n.##.\n....\n").unwrap();
    let v = json(&[
        "grid",
        "--world",
        good.to_str().unwrap(),
        "--trials",
        "5",
        "--coverages",
        "2",
        "--json",
    ]);
    assert_eq!(v["grid"]["coverable_cells"], 10);

    let bad = dir.join("bad.map");
    std::fs::write(&bad, "....\n.#x.\n").unwrap();
    let out = antcov(&["grid", "--world", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("bad.map") && err.contains("line 2"), "{err}");

    let missing = antcov(&["grid", "--world", dir.join("nope.map").to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("nope.map"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn default_run_prints_a_table() {
    let out = antcov(&["grid", "--trials", "10", "--coverages", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("modified-node-counting on 15x15"), "{text}");
    assert!(
        text.lines()
            .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
            .count()
            >= 3,
        "{text}"
    );
}

#[test]
fn check_summarises_good_worlds_and_names_bad_fields() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/arena-2x2.5.toml");
    let ok = antcov(&["check", root, "arena-2x2.5"]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let text = String::from_utf8_lossy(&ok.stdout);
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(text.contains("ok") && text.contains("coverable"), "{text}");

    let dir = std::env::temp_dir().join(format!("antcov-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "schema = 1\nname = \"x\"\nbogus = 3\n").unwrap();
    let out = antcov(&["check", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("bad.toml:3") && err.contains("bogus"), "{err}");
    let v = json(&["check", "--json", root]);
    assert_eq!(v[0]["ok"], true);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sim_json_has_the_documented_shape_and_is_deterministic() {
    let args = [
        "sim",
        "arena-2x2.5",
        "--duration",
        "60",
        "--trials",
        "2",
        "--sample-every",
        "10",
        "--json",
    ];
    let one = json(&[&args[..], &["--threads", "1"]].concat());
    for key in [
        "coverages",
        "covered_fraction",
        "stuck_events",
        "sim_seconds",
        "timing",
    ] {
        assert!(one.get(key).is_some(), "missing {key}: {one}");
    }
    assert_eq!(one["controller"], "pebbles");
    assert_eq!(one["trails"], "shared");
    assert_eq!(one["sim_seconds"], 120.0);
    let f = &one["covered_fraction"];
    assert_eq!(f["times"].as_array().unwrap().len(), 7, "{f}");
    let mean: Vec<f64> = f["mean"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        mean.windows(2).all(|w| w[1] >= w[0]),
        "one minute is too short to complete a coverage: {mean:?}"
    );
    assert!(mean[6] > 0.1, "{mean:?}");
    let two = json(&[&args[..], &["--threads", "2"]].concat());
    assert_eq!(without_timing(one), without_timing(two));
}

#[test]
fn sim_runs_a_team_with_private_trails() {
    let v = json(&[
        "sim",
        "arena-3x4.5",
        "--robots",
        "2",
        "--trails",
        "private",
        "--duration",
        "30",
        "--json",
    ]);
    assert_eq!(v["trails"], "private");
    assert_eq!(v["robots"], 2);
    let out = antcov(&["sim", "arena-2x2.5", "--trails", "mine"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--trails"), "{}", stderr(&out));
}

/// The table says only what applies: no trail sharing for the controller that senses no
/// trails, no coverage in progress once every trial completed its coverages, and "not
/// measured" for a coverage no trial completed.
#[test]
fn sim_table_says_only_what_applies() {
    let out = antcov(&[
        "sim",
        "arena-2x2.5",
        "--controller",
        "no-trails",
        "--duration",
        "30",
        "--trials",
        "2",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let head = text.lines().next().unwrap();
    assert!(head.contains("no-trails controller, 2 trial(s)"), "{head}");
    assert!(!text.contains("trails,"), "{text}");
    assert!(
        text.contains("      1      0 not measured  (2 not completed)"),
        "{text}"
    );
    assert!(!text.contains("NaN"), "{text}");
    assert!(
        text.contains("(mean over the 2 trial(s) the 30 s cap stopped)"),
        "{text}"
    );

    let out = antcov(&["sim", "arena-2x2.5", "--coverages", "1", "--trials", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.lines()
            .next()
            .unwrap()
            .contains("pebbles controller, shared trails")
    );
    assert!(!text.contains("coverage in progress"), "{text}");
}

#[test]
fn sim_refuses_bad_flags_and_worlds() {
    for (args, code, needle) in [
        (
            &["sim", "arena-2x2.5", "--duration=-1"][..],
            2,
            "--duration",
        ),
        (&["sim", "arena-2x2.5", "--robots", "0"][..], 2, "--robots"),
        (
            &["sim", "arena-2x2.5", "--sample-every", "0"][..],
            2,
            "--sample-every",
        ),
        (&["sim", "no-such-world"][..], 1, "no-such-world"),
    ] {
        let out = antcov(args);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn sim_set_changes_the_world_file_and_malformed_settings_are_usage_errors() {
    let v = json(&[
        "sim",
        "arena-2x2.5",
        "--set",
        "run.duration=20",
        "--set",
        "run.controller=no-trails",
        "--json",
    ]);
    assert_eq!(v["duration"], 20.0);
    assert_eq!(v["controller"], "no-trails");
    let out = antcov(&["sim", "arena-2x2.5", "--set", "robot.track_slip"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("expected key=value"),
        "{}",
        stderr(&out)
    );
    let out = antcov(&["sim", "arena-2x2.5", "--set", "robot.track_slip=slippery"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("with --set robot.track_slip=\"slippery\": robot.track_slip"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn sim_trace_writes_the_first_trials_poses_and_never_overwrites() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("trace");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let run = |file: &str, threads: &str| {
        let path = dir.join(file);
        let out = antcov(&[
            "sim",
            "arena-3x4.5",
            "--robots",
            "2",
            "--duration",
            "10",
            "--trials",
            "3",
            "--threads",
            threads,
            "--trace",
            path.to_str().unwrap(),
            "--trace-every",
            "0.5",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        std::fs::read_to_string(path).unwrap()
    };
    let one = run("one.csv", "1");
    let lines: Vec<&str> = one.lines().collect();
    assert_eq!(lines[0], "time,robot,x,y,heading_deg,covered,coverages");
    // 20 samples of 2 robots, the first at 0.5 s, the last at 10 s.
    assert_eq!(lines.len(), 1 + 20 * 2, "{one}");
    assert!(lines[1].starts_with("0.500,0,") && lines[2].starts_with("0.500,1,"));
    assert!(lines[40].starts_with("10.000,1,"), "{}", lines[40]);
    // The trace is the first trial's whatever the thread count.
    assert_eq!(one, run("two.csv", "2"));
    // An existing file is left alone.
    let path = dir.join("one.csv");
    let out = antcov(&["sim", "arena-3x4.5", "--trace", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("does not overwrite"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), one);
    let out = antcov(&["sim", "arena-3x4.5", "--trace-every", "0.5"]);
    assert_eq!(out.status.code(), Some(2), "--trace-every needs --trace");
}

#[test]
fn grid_ends_with_a_summary_of_what_the_run_measured() {
    // A small k saturates the counts early, so the curve rises, peaks and settles within
    // a few dozen coverages of a 5 x 5 grid.
    let args = [
        "grid",
        "--size",
        "5x5",
        "--k",
        "20",
        "--coverages",
        "40",
        "--trials",
        "40",
    ];
    let v = json(&[&args[..], &["--json"]].concat());
    let coverages = v["coverages"].as_array().expect("a list");
    let means: Vec<f64> = coverages
        .iter()
        .map(|c| c["mean"].as_f64().expect("a mean"))
        .collect();
    let s = &v["summary"];
    assert_eq!(s["first"].as_f64(), Some(means[0]));
    let (peak_at, peak) = means
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .expect("coverages");
    assert!(peak_at > 0 && peak_at < 39, "no interior peak: {means:?}");
    assert_eq!(s["peak"]["index"], peak_at + 1);
    assert_eq!(s["peak"]["mean"].as_f64(), Some(*peak));
    // The settled window is the last fifth; every trial completed it, so the mean of the
    // per-trial levels is the mean of the per-coverage means there.
    assert_eq!(s["settled"]["from"], 33);
    assert_eq!(s["settled"]["to"], 40);
    assert_eq!(s["settled"]["n"], 40);
    let level = s["settled"]["mean"].as_f64().expect("a level");
    let window = means[32..].iter().sum::<f64>() / 8.0;
    assert!(
        (level - window).abs() < 1e-9 * window,
        "{level} vs {window}"
    );
    assert!(level < *peak);

    let out = antcov(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let summary: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("summary of the 40 trials:"))
        .collect();
    assert!(summary.len() >= 5, "no summary after the table:\n{text}");
    assert!(
        summary[1].starts_with(&format!("  first cover time: {:.0} rounds [", means[0])),
        "{text}"
    );
    assert!(
        summary[2].starts_with(&format!(
            "  peak (highest mean): coverage {} of 40, {peak:.0} rounds [",
            peak_at + 1
        )),
        "{text}"
    );
    assert!(
        summary[3].starts_with(&format!(
            "  level of the last fifth (mean of coverages 33-40): {level:.0} rounds ["
        )),
        "{text}"
    );
    assert!(summary[4].contains("--rule random-walk"), "{text}");
}

#[test]
fn grid_summary_says_so_when_the_highest_mean_is_at_an_end() {
    // With seed 1, node counting's mean cover time on this grid is highest at the last of
    // its 10 coverages: no peak inside the run.
    let args = [
        "grid",
        "--rule",
        "node-counting",
        "--size",
        "6x6",
        "--coverages",
        "10",
        "--trials",
        "20",
    ];
    let v = json(&[&args[..], &["--json"]].concat());
    let means: Vec<f64> = v["coverages"]
        .as_array()
        .expect("a list")
        .iter()
        .map(|c| c["mean"].as_f64().expect("a mean"))
        .collect();
    assert!(means[..9].iter().all(|&m| m < means[9]), "{means:?}");
    assert!(v["summary"]["peak"].is_null(), "{}", v["summary"]);
    assert_eq!(v["summary"]["settled"]["from"], 9);
    let text = String::from_utf8_lossy(&antcov(&args).stdout).into_owned();
    assert!(
        text.contains(
            "\n  peak (highest mean): none inside the run (the mean is highest at coverage 10, the \
             last)\n  \
             level of the last fifth (mean of coverages 9-10): "
        ),
        "{text}"
    );
}

#[test]
fn reports_carry_the_version_and_every_input() {
    let version = env!("CARGO_PKG_VERSION");
    let grid = json(&[
        "grid",
        "--size",
        "4x4",
        "--trials",
        "3",
        "--coverages",
        "2",
        "--start",
        "2,3",
        "--json",
    ]);
    assert_eq!(grid["antcov_version"], version);
    assert_eq!(grid["start"]["rule"], "2,3");
    assert_eq!(grid["start"]["cells"], serde_json::json!([[2, 3]]));
    assert!(grid["world"].is_null());
    let random = json(&[
        "grid",
        "--size",
        "4x4",
        "--trials",
        "3",
        "--coverages",
        "2",
        "--start",
        "random",
        "--robots",
        "2",
        "--json",
    ]);
    assert_eq!(random["start"]["rule"], "random");
    assert!(random["start"]["cells"].is_null());
    let corner = json(&[
        "grid",
        "--size",
        "4x4",
        "--trials",
        "2",
        "--coverages",
        "1",
        "--json",
    ]);
    assert_eq!(corner["start"]["cells"], serde_json::json!([[0, 0]]));

    let sim = json(&[
        "sim",
        "arena-2x2.5",
        "--duration",
        "5",
        "--robots",
        "2",
        "--set",
        "robot.track_slip=0.1",
        "--set",
        "run.seed=7",
        "--json",
    ]);
    assert_eq!(sim["antcov_version"], version);
    assert_eq!(
        sim["set"],
        serde_json::json!(["robot.track_slip=0.1", "run.seed=7"])
    );
    assert_eq!(sim["seed"], 7);
    let scenario = &sim["scenario"];
    assert_eq!(scenario["world"]["robot"]["track_slip"], 0.1);
    assert_eq!(scenario["world"]["run"]["seed"], 7);
    assert_eq!(
        (&scenario["seed"], &scenario["trial"]),
        (&sim["seed"], &0.into())
    );
    assert_eq!(scenario["world"]["run"]["controller"], sim["controller"]);
    assert_eq!(sim["scenario_hash"].as_str().map(str::len), Some(16));
    assert!(sim["stop_after_coverages"].is_null());
    assert_eq!(sim["sample_every"], 5.0);
    // The arena lists one start pose; the second robot is placed from the trial's seed.
    assert_eq!(sim["start"]["listed"].as_array().map(Vec::len), Some(1));
    assert_eq!(sim["start"]["random"], 1);
    // The prose coverage rule, as fields.
    let c = &sim["coverage"];
    assert_eq!(c["patch_size"], 0.05);
    let rule = sim["coverage_rule"].as_str().expect("the rule as text");
    let p = &c["patches"];
    assert!(
        rule.contains(&format!("{} coverable of", p["coverable"]))
            && rule.contains(&format!("excluded: {} with the centre", p["margin"]))
            && rule.contains(&format!(
                "within {:.2} m of a wall",
                c["wall_margin"].as_f64().unwrap()
            )),
        "{rule} vs {c}"
    );
}

#[test]
fn help_shows_the_controller_default_and_the_version() {
    let out = antcov(&["sim", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    let controller = help
        .split("--controller")
        .nth(1)
        .expect("--controller is documented");
    let controller = &controller[..controller.find("\n  -").unwrap_or(controller.len())];
    assert!(
        controller.contains("Default: the world file's run.controller")
            && controller.contains("pebbles"),
        "{controller}"
    );
    let out = antcov(&["--version"]);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!("antcov {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn a_missing_file_is_named_once_with_the_os_reason_once() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("missing");
    let missing = dir.join("nope.toml");
    let trace = dir.join("no-dir").join("t.csv");
    for args in [
        vec!["sim", missing.to_str().unwrap()],
        vec!["sim", "no-such-world"],
        vec!["check", missing.to_str().unwrap()],
        vec![
            "sim",
            "arena-2x2.5",
            "--duration",
            "1",
            "--trace",
            trace.to_str().unwrap(),
        ],
        vec!["calibrate", "--from", missing.to_str().unwrap()],
        vec!["grid", "--world", missing.to_str().unwrap()],
    ] {
        let out = antcov(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = stderr(&out);
        let reason = if args[1] == "no-such-world" {
            "no bundled world of that name"
        } else {
            "(os error 2)"
        };
        assert_eq!(err.matches(reason).count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn a_fault_skipped_at_run_time_is_reported_in_the_table_and_the_json() {
    // A kidnap across a 0.7 m corridor by 9.9 m finds no free pose.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("skipped-fault");
    std::fs::create_dir_all(&dir).unwrap();
    let world = dir.join("corridor.toml");
    std::fs::write(
        &world,
        "schema = 1\nname = \"corridor\"\n[boundary]\nkind = \"rectangle\"\nmin = [0.0, 0.0]\n\
         width = 10.0\nheight = 0.7\n[[robots]]\nx = 0.5\ny = 0.35\n[coverage]\n\
         wall_margin = 0.1\n[[faults]]\nkind = \"kidnap\"\nrobot = 0\ndistance = 9.9\n\
         direction = 90.0\nat = { time = 0.2 }\n",
    )
    .unwrap();
    let w = world.to_str().unwrap();
    let v = json(&["sim", w, "--duration", "1", "--json"]);
    let skipped = v["faults_skipped"].as_array().expect("faults_skipped");
    assert_eq!(skipped.len(), 1, "{v}");
    assert!(
        skipped[0]["what"]
            .as_str()
            .unwrap()
            .contains("kidnap skipped")
    );
    let out = antcov(&["sim", w, "--duration", "1"]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("faults skipped: 1"), "{table}");
    // Without a skip the JSON has no such key (its shape for valid runs is unchanged).
    let v = json(&["sim", "arena-2x2.5", "--duration", "1", "--json"]);
    assert!(v.get("faults_skipped").is_none() && v.get("incomplete").is_none());
}

#[test]
fn closed_pipes_and_streams_say_so_without_a_panic() {
    use std::process::Stdio;
    // `antcov … --json | head -c 0`: a reader that has gone before the results come;
    // exit 1, saying stdout was cut (the read end is closed before the command starts,
    // so the write fails however small the output).
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(["sim", "arena-2x2.5", "--duration", "30", "--json"])
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("stdout") && !err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    // A closed stderr does not turn an error into a panic: the exit code stays its own.
    for (args, code) in [("sim no-such-world", 1), ("grid --trials -1", 2)] {
        let out = Command::new("sh")
            .args([
                "-c",
                &format!("{} {args} 2>&-", env!("CARGO_BIN_EXE_antcov")),
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(code), "{args}");
        // A stderr whose reader has gone: writes fail with EPIPE.
        let mut child = Command::new(env!("CARGO_BIN_EXE_antcov"))
            .args(args.split(' '))
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stderr.take());
        assert_eq!(child.wait().unwrap().code(), Some(code), "{args}");
    }
}
