//! Bad world files: every error names the file, the line (and column) and the field, and
//! says what would be valid. Never a panic.

use ant_sim::world::{self, WorldError};

const ARENA: &str = r#"schema = 1
name = "t"
description = "test arena"

[boundary]
kind = "rectangle"
min = [0.0, 0.0]
width = 2.0
height = 2.5

[[robots]]
x = 0.5
y = 0.5
heading = 0.0
"#;

fn err(text: &str) -> WorldError {
    match world::parse(text, "bad.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts the message holds every piece, and starts with `bad.toml:<line>`.
fn expect(text: &str, line: usize, pieces: &[&str]) -> String {
    let e = err(text);
    let m = e.to_string();
    assert!(
        m.starts_with(&format!("bad.toml:{line}:")),
        "wrong line: {m}"
    );
    assert_eq!(e.line(), Some(line), "{m}");
    for p in pieces {
        assert!(m.contains(p), "{m:?} lacks {p:?}");
    }
    let message = m.rsplit(": ").next().unwrap_or_default();
    assert!(!message.starts_with(char::is_uppercase), "lowercase: {m}");
    m
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn the_base_arena_is_valid() {
    world::parse(ARENA, "bad.toml").unwrap();
}

#[test]
fn malformed_toml_names_line_and_column() {
    let text = ARENA.replace("width = 2.0", "width = = 2.0");
    let e = err(&text);
    let m = e.to_string();
    assert!(m.starts_with("bad.toml:8:9:"), "{m}");
    assert!(matches!(e, WorldError::Parse { .. }));
}

#[test]
fn unknown_top_level_field() {
    let text = format!("{ARENA}seeed = 3\n");
    expect(
        &text,
        15,
        &["seeed", "unknown field `seeed`", "expected one of"],
    );
}

#[test]
fn unknown_field_in_an_array_table() {
    let text = ARENA.replace("heading = 0.0", "hedding = 0.0");
    expect(
        &text,
        14,
        &["robots[0].hedding", "unknown field `hedding`", "`heading`"],
    );
}

#[test]
fn unknown_field_inside_a_tagged_table_is_found_by_name() {
    let text = ARENA.replace("height = 2.5", "height = 2.5\nhieght = 2.5");
    let m = expect(&text, 10, &["boundary.hieght", "unknown field `hieght`"]);
    assert!(m.contains("bad.toml:10:1:"), "{m}");
}

#[test]
fn unknown_kind() {
    let text = ARENA.replace("kind = \"rectangle\"", "kind = \"circle\"");
    expect(
        &text,
        6,
        &[
            "boundary",
            "unknown variant `circle`",
            "`rectangle`",
            "`polygon`",
        ],
    );
}

#[test]
fn wrong_type_and_missing_field() {
    let text = ARENA.replace("x = 0.5", "x = \"left\"");
    expect(&text, 12, &["robots[0].x", "invalid type", "expected f64"]);
    let text = ARENA.replace("y = 0.5\n", "");
    expect(&text, 11, &["robots[0]", "missing field `y`"]);
}

#[test]
fn unknown_field_in_an_embedded_parameter_table() {
    let text = format!("{ARENA}\n[robot]\nmax_sped = 0.3\n");
    expect(&text, 17, &["robot.max_sped", "unknown field `max_sped`"]);
}

#[test]
fn schema_version_is_checked_first() {
    let text = ARENA.replace("schema = 1", "schema = 2") + "newfield = 1\n";
    expect(
        &text,
        1,
        &["schema", "unsupported schema version 2: expected 1"],
    );
    let text = ARENA.replace("schema = 1\n", "");
    let m = err(&text).to_string();
    assert!(
        m.contains("missing field `schema`") && m.contains("schema = 1"),
        "{m}"
    );
}

#[test]
fn boundary_must_be_a_simple_closed_polygon() {
    let bowtie = ARENA.replace(
        "kind = \"rectangle\"\nmin = [0.0, 0.0]\nwidth = 2.0\nheight = 2.5",
        "kind = \"polygon\"\npoints = [[0, 0], [2, 2.5], [2, 0], [0, 2.5]]",
    );
    expect(
        &bowtie,
        7,
        &["boundary.points", "crosses", "expected a simple polygon"],
    );
    let two = ARENA.replace(
        "kind = \"rectangle\"\nmin = [0.0, 0.0]\nwidth = 2.0\nheight = 2.5",
        "kind = \"polygon\"\npoints = [[0, 0], [2, 2.5]]",
    );
    expect(
        &two,
        7,
        &["boundary.points has 2 corners", "expected at least 3"],
    );
    let open = ARENA.replace("kind = \"rectangle\"", "kind = \"polyline\"");
    expect(
        &open,
        6,
        &["unknown variant `polyline`", "`rectangle` or `polygon`"],
    );
}

#[test]
fn negative_and_zero_sizes() {
    let text = ARENA.replace("width = 2.0", "width = -2.0");
    expect(
        &text,
        8,
        &["boundary.width = -2 is out of range: expected > 0 metres"],
    );
    let text = format!(
        "{ARENA}[[walls]]\nkind = \"rectangle\"\nmin = [1.0, 1.0]\nwidth = 0.5\nheight = 0.0\n"
    );
    expect(
        &text,
        19,
        &["walls[0].height = 0 is out of range: expected > 0"],
    );
    let text = format!("{ARENA}[coverage]\npatch = 0.0\n");
    expect(
        &text,
        16,
        &["coverage.patch = 0 is out of range: expected > 0"],
    );
    let text = format!("{ARENA}[coverage]\nwall_margin = -0.1\n");
    expect(&text, 16, &["coverage.wall_margin = -0.1", "expected ≥ 0"]);
    let text = format!("{ARENA}[run]\ndt = 0.5\n");
    expect(&text, 16, &["run.dt = 0.5 is out of range", "0 < dt ≤ 0.1"]);
}

#[test]
fn non_finite_numbers() {
    let text = ARENA.replace("x = 0.5", "x = nan");
    expect(&text, 12, &["robots[0].x = nan is not a finite number"]);
}

#[test]
fn walls_outside_the_boundary() {
    let text = format!("{ARENA}[[walls]]\nkind = \"segment\"\na = [1.0, 1.0]\nb = [3.0, 1.0]\n");
    expect(
        &text,
        line_of(&text, "b = [3.0"),
        &["walls[0].b = [3, 1] lies outside the boundary", "x 0..2"],
    );
}

#[test]
fn robots_outside_in_walls_or_overlapping() {
    let text = ARENA.replace("x = 0.5", "x = 3.5");
    expect(
        &text,
        12,
        &[
            "robots[0].x",
            "outside the terrain",
            "x 0..2, y 0..2.5",
            "0.41 × 0.3 m body",
        ],
    );
    let text = ARENA.replace("x = 0.5", "x = 0.1");
    expect(
        &text,
        11,
        &[
            "robots[0]",
            "overlaps the boundary",
            "0.100 m from the nearest wall",
            "0.254 m",
        ],
    );
    let text = format!(
        "{ARENA}[[walls]]\nkind = \"rectangle\"\nmin = [0.6, 0.4]\nwidth = 0.5\nheight = 0.5\n"
    );
    expect(&text, 11, &["robots[0]", "overlaps walls[0]"]);
    let text = format!("{ARENA}[[robots]]\nx = 0.7\ny = 0.6\n");
    expect(&text, 15, &["robots[1]", "overlaps robots[0]"]);
    let inside = format!(
        "{ARENA}[[walls]]\nkind = \"rectangle\"\nmin = [0.1, 0.1]\nwidth = 1.0\nheight = 1.0\n"
    );
    expect(&inside, 11, &["robots[0]", "inside an obstacle"]);
}

#[test]
fn zero_speed_in_embedded_tables() {
    let text = format!("{ARENA}\n[robot]\nmax_track_speed = 0.0\n");
    expect(
        &text,
        17,
        &["robot.max_track_speed = 0 is out of range: expected 0.001..=5 m/s"],
    );
    for bad in ["-0.1", "0.8"] {
        let text = format!("{ARENA}\n[robot]\ntrack_slip = {bad}\n");
        expect(
            &text,
            17,
            &[
                &format!("robot.track_slip = {bad} is out of range"),
                "expected 0..=0.5",
            ],
        );
    }
    let text = format!("{ARENA}\n[robot]\ntrack_bias = 0.3\n");
    expect(
        &text,
        17,
        &[
            "robot.track_bias = 0.3 is out of range",
            "expected -0.2..=0.2",
        ],
    );
    let text = format!("{ARENA}\n[controller]\nmax_speed = 0.0\n");
    expect(
        &text,
        17,
        &["controller.max_speed = 0 is out of range: expected > 0"],
    );
}

#[test]
fn trail_parameters_and_a_cleaning_area_outside_the_body() {
    let text = format!(
        "{ARENA}\n[trail.cleaning]\nenabled = true\n[[trail.cleaning.areas]]\nx_m = [0.3, 0.35]\ny_m = [0.0, 0.1]\n"
    );
    let line = line_of(&text, "x_m = [0.3");
    expect(
        &text,
        line,
        &[
            "trail.cleaning.areas[0].x_m",
            "lies outside the robot body",
            "expected",
        ],
    );
    let text = format!("{ARENA}\n[trail.pen]\nwidth_m = -1.0\n");
    expect(&text, 17, &["trail.pen.width_m = -1 is out of range"]);
    let text = format!("{ARENA}\n[trail.proximeters]\nmiss = 1.0\n");
    expect(
        &text,
        17,
        &[
            "trail.proximeters.miss = 1 is out of range",
            "a probability below 1",
        ],
    );
    let text = format!("{ARENA}\n[trail]\ncell_size_m = 0.0\n");
    expect(
        &text,
        17,
        &["trail.cell_size_m = 0 is out of range", "[0.001, 0.05]"],
    );
    let text = format!("{ARENA}\n[trail.cleaning]\nenabeld = true\n");
    expect(
        &text,
        17,
        &["trail.cleaning.enabeld", "unknown field `enabeld`"],
    );
}

#[test]
fn drop_model_parameters_name_line_field_and_range() {
    let text = format!("{ARENA}\n[trail]\nkind = \"drops\"\n[trail.drops]\nfrequency_hz = 0.0\n");
    expect(
        &text,
        line_of(&text, "frequency_hz"),
        &[
            "trail.drops.frequency_hz = 0 is out of range",
            "[0.1, 200] (drops per second)",
        ],
    );
    let text = format!("{ARENA}\n[trail]\nkind = \"drops\"\n[trail.drops]\namount = 1.5\n");
    expect(
        &text,
        line_of(&text, "amount"),
        &["trail.drops.amount = 1.5 is out of range", "[0.001, 1]"],
    );
    let text =
        format!("{ARENA}\n[trail]\nkind = \"drops\"\n[trail.drops]\nposition_m = [0.3, 0.0]\n");
    expect(
        &text,
        line_of(&text, "position_m"),
        &[
            "trail.drops.position_m[0] = 0.3 lies outside the robot body",
            "[-0.205, 0.205]",
        ],
    );
    let text =
        format!("{ARENA}\n[trail]\nkind = \"drops\"\n[trail.sensor_field]\nsize_m = [0.3, 0.5]\n");
    expect(
        &text,
        line_of(&text, "size_m"),
        &[
            "trail.sensor_field.size_m[1]",
            "lies outside the robot body",
            "[-0.15, 0.15]",
        ],
    );
    let text = format!("{ARENA}\n[trail]\nkind = \"ink\"\n");
    expect(
        &text,
        line_of(&text, "\"ink\""),
        &["trail.kind", "pen", "drops"],
    );
    let text = format!("{ARENA}\n[controller.trail]\nequal_within = -1.0\n");
    expect(
        &text,
        line_of(&text, "equal_within"),
        &[
            "controller.trail.equal_within = -1 is out of range",
            "0..=1000",
        ],
    );
}

#[test]
fn a_trail_raster_too_large_for_the_terrain() {
    let text = ARENA
        .replace("width = 2.0", "width = 400.0")
        .replace("height = 2.5", "height = 400.0");
    // Reported at the field the user wrote (the boundary's width, at its line), with
    // advice that can be followed: a cell size inside its range.
    let m = err(&text).to_string();
    assert!(
        m.contains(":8:9: boundary.width") && m.contains("trail.cell_size_m ≥ 0.0245 m"),
        "{m}"
    );
    let text = ARENA
        .replace("width = 2.0", "width = 5000.0")
        .replace("height = 2.5", "height = 5000.0");
    let m = err(&text).to_string();
    assert!(
        m.contains("boundary.width") && m.contains("a terrain of at most 671089 m²"),
        "{m}"
    );
    let text = format!("{ARENA}\n[trail]\ncell_size_m = 0.001\n")
        .replace("width = 2.0", "width = 20.0")
        .replace("height = 2.5", "height = 20.0");
    let m = err(&text).to_string();
    assert!(m.contains("trail.cell_size_m = 0.001 gives"), "{m}");
    let text = ARENA.replace("width = 2.0", "width = \"2.0\"");
    let m = err(&text).to_string();
    assert!(m.contains(":8:9: boundary.width: invalid type"), "{m}");
}

#[test]
fn faults_naming_missing_robots_or_bad_triggers() {
    let text = format!("{ARENA}[[faults]]\nkind = \"kidnap\"\nrobot = 3\n");
    expect(
        &text,
        17,
        &[
            "faults[0].robot = 3 names a robot that does not exist",
            "expected 0..=0",
            "1 robot)",
        ],
    );
    let text = format!(
        "{ARENA}[[faults]]\nkind = \"fail\"\nrobot = 0\nat = {{ time = 5, covered = 0.5 }}\n"
    );
    expect(
        &text,
        18,
        &["faults[0].at gives both time and covered", "exactly one"],
    );
    // A trigger is a table: an array (read field by field, `[]` as time 0) is refused.
    for at in ["[]", "[5.0]"] {
        let text = format!("{ARENA}[[faults]]\nkind = \"fail\"\nrobot = 0\nat = {at}\n");
        expect(
            &text,
            18,
            &[
                "invalid type: sequence",
                "expected a table such as { time = 10.0 }",
            ],
        );
    }
    let text = format!("{ARENA}[[faults]]\nkind = \"fail\"\nrobot = 0\nat = {{ coverage = 2 }}\n");
    expect(
        &text,
        18,
        &["faults[0].at.coverage only applies with covered"],
    );
    let text = format!("{ARENA}[[faults]]\nkind = \"erase\"\nat = {{ covered = 1.5 }}\n");
    expect(
        &text,
        17,
        &[
            "faults[0].at.covered = 1.5 is out of range",
            "0 < covered ≤ 1",
        ],
    );
    let text = format!("{ARENA}[[faults]]\nkind = \"faint_pen\"\nink = 0\n");
    expect(
        &text,
        17,
        &["faults[0].ink = 0 is out of range", "0 < ink ≤ 1"],
    );
    let text = format!("{ARENA}[[faults]]\nkind = \"sensor_noise\"\n");
    expect(&text, 15, &["faults[0]", "does nothing"]);
    let text = format!("{ARENA}[[faults]]\nkind = \"kidnap\"\nrobot = 0\ndistanse = 2\n");
    expect(
        &text,
        18,
        &["faults[0].distanse", "unknown field `distanse`"],
    );
}

/// The same ranges as run-time commands: a kidnap farther than the terrain's diagonal,
/// sheets larger than the terrain or too many of them are refused at the field's line.
#[test]
fn faults_that_cannot_fit_the_terrain() {
    let text = format!("{ARENA}[[faults]]\nkind = \"kidnap\"\nrobot = 0\ndistance = 50\n");
    expect(
        &text,
        18,
        &[
            "faults[0].distance = 50 is out of range",
            "≤ 3.202 (the terrain's diagonal)",
        ],
    );
    let text = format!("{ARENA}[[faults]]\nkind = \"erase\"\nwidth = 1e12\n");
    expect(&text, 17, &["faults[0].width = 1e12 is out of range"]);
    let text = format!("{ARENA}[[faults]]\nkind = \"erase\"\ncount = 4000000000\n");
    expect(
        &text,
        17,
        &["faults[0].count = 4000000000 is out of range", "1..=1000"],
    );
}

#[test]
fn nothing_left_to_cover() {
    let text = format!("{ARENA}[coverage]\nwall_margin = 1.5\n");
    let m = err(&text).to_string();
    assert!(
        m.contains("coverage") && m.contains("no patch is left to cover"),
        "{m}"
    );
}

#[test]
fn random_robots_that_do_not_fit() {
    let text = format!("{ARENA}[random_robots]\ncount = 60\n");
    let m = err(&text).to_string();
    assert!(
        m.contains("random_robots.count") && m.contains("could not place"),
        "{m}"
    );
    let text = format!("{ARENA}[random_robots]\ncount = 0\n");
    expect(
        &text,
        16,
        &["random_robots.count = 0 is out of range", "expected ≥ 1"],
    );
}

#[test]
fn a_world_needs_a_robot() {
    let text = ARENA.replace("[[robots]]\nx = 0.5\ny = 0.5\nheading = 0.0\n", "");
    let m = err(&text).to_string();
    assert!(
        m.contains("robots") && m.contains("no robots") && m.contains("[random_robots]"),
        "{m}"
    );
    let w = world::parse(ARENA, "bad.toml").unwrap();
    let e = w.with_robot_count(0).unwrap_err().to_string();
    assert!(e.contains("no robots"), "{e}");
}

#[test]
fn robot_count_overrides_keep_listed_robots_first() {
    let factory = world::World::bundled("factory-25x25").unwrap();
    let three = factory.with_robot_count(3).unwrap();
    assert_eq!(three.robot_count(), 3);
    assert_eq!(three.listed_starts(), &factory.listed_starts()[..3]);
    let arena = world::parse(ARENA, "bad.toml").unwrap();
    let four = arena.with_robot_count(4).unwrap();
    let poses = four.start_poses(11).unwrap();
    assert_eq!(poses.len(), 4);
    assert_eq!(poses[0], arena.listed_starts()[0]);
    let b = four.body();
    for (i, p) in poses.iter().enumerate() {
        assert!(
            four.terrain()
                .body_hits(*p, b.half_length, b.half_width)
                .is_none()
        );
        for q in &poses[..i] {
            let (rp, rq) = (
                ant_sim::geometry::OrientedRect::new(*p, b.half_length, b.half_width),
                ant_sim::geometry::OrientedRect::new(*q, b.half_length, b.half_width),
            );
            assert!(!rp.intersects(&rq), "{p:?} overlaps {q:?}");
        }
    }
}

#[test]
fn missing_files_and_check_reports() {
    let e = world::load("/nonexistent/w.toml").unwrap_err();
    let m = e.to_string();
    assert!(
        m.starts_with("/nonexistent/w.toml: cannot read the world file"),
        "{m}"
    );
    let dir = std::env::temp_dir().join(format!("antcov-world-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.toml");
    let bad = dir.join("bad.toml");
    std::fs::write(&good, ARENA).unwrap();
    std::fs::write(&bad, ARENA.replace("x = 0.5", "x = 9")).unwrap();
    let reports = world::check(&[&good, &bad]);
    std::fs::remove_dir_all(&dir).unwrap();
    let ok = reports[0].as_ref().unwrap();
    assert_eq!((ok.name.as_str(), ok.robots), ("t", 1));
    assert!(ok.to_string().contains(": ok: t (2 × 2.5 m"), "{ok}");
    let e = reports[1].as_ref().unwrap_err();
    assert_eq!((e.line(), e.path()), (Some(12), Some("robots[0].x")));
    // A bundled world by name.
    let r = world::check(&["arena-2x2.5"]);
    assert!(r[0].is_ok());
    let unknown = world::resolve("no-such-world").unwrap_err().to_string();
    assert!(
        unknown.contains("arena-2x2.5"),
        "lists the bundled worlds: {unknown}"
    );
}

#[test]
fn a_world_round_trips_through_toml() {
    let w = world::parse(ARENA, "bad.toml").unwrap();
    let text = toml::to_string(w.spec()).unwrap();
    let again = world::parse(&text, "again.toml").unwrap();
    assert_eq!(again.spec(), w.spec());
}

#[test]
fn a_resized_robot_carries_the_default_rangers_on_its_own_body() {
    let text = format!("{ARENA}\n[robot]\nlength = 0.5\nwidth = 0.36\n");
    let w = world::parse(&text, "big.toml").unwrap();
    let layout = &w.spec().controller.layout;
    assert_eq!((layout.front.x, layout.front.y), (0.25, 0.0));
    assert_eq!((layout.left.x, layout.left.y), (0.0, 0.18));
    assert_eq!(layout.rear.x, -0.25);
    // A layout the file gives is kept as given.
    let given =
        format!("{text}\n[controller.layout.front]\nx = 0.2\ny = 0.0\ndirection_degrees = 0.0\n");
    let w = world::parse(&given, "big.toml").unwrap();
    assert_eq!(w.spec().controller.layout.front.x, 0.2);
    assert_eq!(w.spec().controller.layout.left.y, 0.15);
}

#[test]
fn the_drive_mapping_no_longer_takes_its_own_track_numbers() {
    // robot.track_gauge and robot.max_track_speed are the one source for both physics
    // and the controller's drive mapping.
    let text = format!("{ARENA}\n[controller.drive]\ntrack_width = 0.25\n");
    let e = err(&text).to_string();
    assert!(e.contains("track_width"), "{e}");
}

#[test]
fn settings_change_a_bundled_world_and_bad_ones_name_the_setting() {
    use ant_sim::world::{Setting, World};
    let set = |s: &str| s.parse::<Setting>().unwrap();
    let w = World::bundled_with(
        "arena-2x2.5",
        &[set("robot.track_slip=0.05"), set("run.trails=private")],
    )
    .unwrap();
    assert_eq!(w.spec().robot.track_slip, 0.05);
    assert_eq!(
        w.spec().run.trails,
        ant_sim::world::schema::TrailSharing::Private
    );
    // A resized body still gets the default ranger layout moved onto it, as in a file.
    let long = World::bundled_with("arena-2x2.5", &[set("robot.length=0.5")]).unwrap();
    let plain = World::bundled("arena-2x2.5").unwrap();
    assert_ne!(
        long.spec().controller.layout,
        plain.spec().controller.layout
    );
    for (bad, says) in [
        (
            "robot.track_slip=0.9",
            "robot.track_slip = 0.9 is out of range",
        ),
        ("robot.track_slp=0.1", "unknown field `track_slp`"),
        ("robot.track_slip=true", "robot.track_slip"),
        ("run.seed.x=1", "run.seed is not a table"),
        ("robot.mass.x=1", "robot.mass: invalid type: map"),
    ] {
        let e = World::bundled_with("arena-2x2.5", &[set(bad)])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&format!("<bundled arena-2x2.5> with --set {bad}: ")) && e.contains(says),
            "{bad}: {e}"
        );
    }
}

/// A table of the trail model a world does not run configures nothing: refused at its line,
/// naming the model that runs; the tables of the model that runs are accepted.
#[test]
fn a_table_of_the_other_trail_model_is_refused() {
    let drops_with_pen =
        format!("{ARENA}\n[trail]\nkind = \"drops\"\n\n[trail.pen]\ndeposit = 0.5\n");
    let line = line_of(&drops_with_pen, "[trail.pen]");
    expect(
        &drops_with_pen,
        line,
        &[
            "trail.pen",
            "trail.kind = \"drops\"",
            "expected no trail.pen",
        ],
    );
    let pen_with_field = format!("{ARENA}\n[trail.sensor_field]\nsize_m = [0.2, 0.2]\n");
    let line = line_of(&pen_with_field, "[trail.sensor_field]");
    expect(
        &pen_with_field,
        line,
        &["trail.sensor_field", "trail.kind = \"pen\""],
    );
    let drops = format!(
        "{ARENA}\n[trail]\nkind = \"drops\"\n\n[trail.drops]\namount = 0.5\n\n[trail.cleaning]\n"
    );
    assert!(world::parse(&drops, "good.toml").is_ok());
    let pen = format!("{ARENA}\n[trail.pen]\ndeposit = 0.5\n\n[trail.proximeters]\n");
    assert!(world::parse(&pen, "good.toml").is_ok());
}
