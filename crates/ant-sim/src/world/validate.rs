//! Semantic checks of a parsed world file. Each check names the field path and the valid
//! range; the [`SourceMap`] adds the line. The checks run in file order, so the first
//! error reported is the first one a reader meets.

use super::Body;
use super::error::{SourceMap, WorldError};
use crate::fault::{self, FaultLimits};
use crate::field::{self, FieldError};
use crate::geometry::{OrientedRect, Point, Pose, Segment, polygon_signed_area2};
use crate::schema::{Boundary, Rect, SCHEMA_VERSION, Wall, WorldSpec};
use crate::terrain::{Terrain, WallSource};
use crate::trail::raster::MAX_CELLS;
use crate::trail::{Bounds, MAX_CELL_SIZE_M, TrailError, TrailRaster};

/// Distance within which a wall end counts as lying on the boundary, metres.
const ON_BOUNDARY: f64 = 1e-9;

/// Largest number of coverage patches a world may have (the 25 × 25 m factory at 5 cm has
/// 250 000); a limit keeps a typo (`patch = 0.00005`) from allocating gigabytes.
pub(crate) const MAX_PATCHES: u64 = 50_000_000;

/// Largest `patches × footprint patches` (see [`parameters`]): the 25 × 25 m factory may
/// go down to about 2 cm patches, the 2 × 2.5 m arena to about 6 mm.
pub(crate) const MAX_PATCH_WORK: f64 = 1e9;

/// Most coverages a run may stop after (`run.coverages`, like `antcov sim --coverages`).
pub(crate) const MAX_COVERAGES: u32 = 1_000_000;

/// Most corners of one polygon: the self-intersection check compares every pair.
pub(crate) const MAX_POLYGON_CORNERS: usize = 4096;

/// Most wall segments of a terrain (boundary, obstacle edges and thin walls).
pub(crate) const MAX_WALL_SEGMENTS: usize = 100_000;

type Result<T> = std::result::Result<T, WorldError>;

fn finite(map: &SourceMap<'_>, path: &str, v: f64) -> Result<f64> {
    field::finite(path, v).map_err(|e| at(map, e))
}

fn positive(map: &SourceMap<'_>, path: &str, v: f64, unit: &str) -> Result<f64> {
    field::positive(path, v, unit).map_err(|e| at(map, e))
}

fn non_negative(map: &SourceMap<'_>, path: &str, v: f64, unit: &str) -> Result<f64> {
    field::non_negative(path, v, unit).map_err(|e| at(map, e))
}

/// A span-free field error placed at its field's line.
fn at(map: &SourceMap<'_>, e: FieldError) -> WorldError {
    map.invalid(e.path, e.message)
}

fn point(map: &SourceMap<'_>, path: &str, p: [f64; 2]) -> Result<Point> {
    finite(map, &format!("{path}[0]"), p[0])?;
    finite(map, &format!("{path}[1]"), p[1])?;
    Ok(Point::new(p[0], p[1]))
}

/// The corners of a validated rectangle, counter-clockwise.
fn rect_corners(map: &SourceMap<'_>, path: &str, r: &Rect) -> Result<Vec<Point>> {
    let min = point(map, &format!("{path}.min"), r.min)?;
    let w = positive(map, &format!("{path}.width"), r.width, "metres")?;
    let h = positive(map, &format!("{path}.height"), r.height, "metres")?;
    let rot = finite(map, &format!("{path}.rotation"), r.rotation)?.to_radians();
    let centre = Pose::new(min.x + w / 2.0, min.y + h / 2.0, rot);
    Ok(OrientedRect::new(centre, w / 2.0, h / 2.0)
        .corners()
        .to_vec())
}

/// A simple polygon: ≥ 3 corners, no zero-length edge, no two edges crossing, non-zero area.
fn simple_polygon(map: &SourceMap<'_>, path: &str, pts: &[[f64; 2]]) -> Result<Vec<Point>> {
    let points_path = format!("{path}.points");
    if pts.len() > MAX_POLYGON_CORNERS {
        return Err(map.invalid(
            &points_path,
            format!(
                "{points_path} has {} corners: expected at most {MAX_POLYGON_CORNERS} (the \
                 check that no two edges cross compares every pair)",
                pts.len()
            ),
        ));
    }
    if pts.len() < 3 {
        return Err(map.invalid(
            &points_path,
            format!(
                "{points_path} has {} corners: expected at least 3 (a closed polygon)",
                pts.len()
            ),
        ));
    }
    let poly = pts
        .iter()
        .enumerate()
        .map(|(i, &p)| point(map, &format!("{points_path}[{i}]"), p))
        .collect::<Result<Vec<_>>>()?;
    let n = poly.len();
    let edge = |i: usize| Segment::new(poly[i], poly[(i + 1) % n]);
    for i in 0..n {
        if edge(i).length() == 0.0 {
            return Err(map.invalid(
                format!("{points_path}[{}]", (i + 1) % n),
                format!(
                    "{points_path}[{i}] and [{}] are the same point: expected distinct corners",
                    (i + 1) % n
                ),
            ));
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let crossing = if adjacent {
                // Neighbours share a corner; they only go wrong by folding back on each other.
                let (a, b) = if j == i + 1 { (i, j) } else { (j, i) };
                let (e, f) = (edge(a), edge(b));
                let (u, v) = (
                    Point::new(e.b.x - e.a.x, e.b.y - e.a.y),
                    Point::new(f.b.x - f.a.x, f.b.y - f.a.y),
                );
                u.x * v.y - u.y * v.x == 0.0 && u.x * v.x + u.y * v.y < 0.0
            } else {
                edge(i).intersects(&edge(j))
            };
            if crossing {
                return Err(map.invalid(
                    &points_path,
                    format!(
                        "{points_path}: edge {i} (corners {i}–{}) crosses edge {j} (corners {j}–{}): \
                         expected a simple polygon whose edges meet only at shared corners",
                        (i + 1) % n,
                        (j + 1) % n
                    ),
                ));
            }
        }
    }
    if polygon_signed_area2(&poly) == 0.0 {
        return Err(map.invalid(&points_path, format!("{points_path} encloses no area")));
    }
    Ok(poly)
}

fn describe_source(source: WallSource) -> String {
    match source {
        WallSource::Boundary => "the boundary".to_owned(),
        WallSource::Wall(i) => format!("walls[{i}]"),
    }
}

/// Checks the schema version on the raw tree, before serde sees unknown fields.
pub(crate) fn schema_version(map: &SourceMap<'_>) -> Result<()> {
    let Some(root) = map.root() else {
        return Ok(()); // a syntax error: serde reports it with its position
    };
    match root.get("schema").map(|v| v.get_ref()) {
        None => Err(map.invalid(
            "schema",
            format!("missing field `schema`: expected `schema = {SCHEMA_VERSION}` at the top"),
        )),
        Some(v) => match v.as_integer().map(|i| i.as_str()) {
            Some(s) if s == SCHEMA_VERSION.to_string() => Ok(()),
            other => Err(map.invalid(
                "schema",
                format!(
                    "unsupported schema version {}: expected {SCHEMA_VERSION}",
                    other.unwrap_or(v.type_str())
                ),
            )),
        },
    }
}

/// Checks shapes and builds the terrain.
pub(crate) fn terrain(map: &SourceMap<'_>, spec: &WorldSpec) -> Result<Terrain> {
    if spec.schema != SCHEMA_VERSION {
        return Err(map.invalid(
            "schema",
            format!(
                "unsupported schema version {}: expected {SCHEMA_VERSION}",
                spec.schema
            ),
        ));
    }
    let boundary = match &spec.boundary {
        Boundary::Rectangle(r) => rect_corners(map, "boundary", r)?,
        Boundary::Polygon { points } => simple_polygon(map, "boundary", points)?,
    };
    let probe = Terrain::new(boundary.clone(), Vec::new(), Vec::new());
    let mut obstacles = Vec::new();
    let mut thin = Vec::new();
    for (i, wall) in spec.walls.iter().enumerate() {
        let path = format!("walls[{i}]");
        let index = u32::try_from(i).unwrap_or(u32::MAX);
        match wall {
            Wall::Rectangle(r) => {
                let corners = rect_corners(map, &path, r)?;
                for (k, &c) in corners.iter().enumerate() {
                    inside(map, &probe, format!("{path} corner {k}"), c)
                        .map_err(|_| outside_rect(map, &path, c, &probe))?;
                }
                obstacles.push((corners, index));
            }
            Wall::Polygon { points } => {
                let poly = simple_polygon(map, &path, points)?;
                for (k, &p) in poly.iter().enumerate() {
                    inside(map, &probe, format!("{path}.points[{k}]"), p)?;
                }
                obstacles.push((poly, index));
            }
            Wall::Segment { a, b } => {
                let segment = thin_segment(map, &probe, &path, *a, *b)?;
                thin.push((segment, index));
            }
            Wall::Polyline { points } => {
                let segments = polyline(map, &probe, &format!("{path}.points"), points)?;
                thin.extend(segments.into_iter().map(|s| (s, index)));
            }
        }
    }
    let segments =
        boundary.len() + obstacles.iter().map(|(p, _)| p.len()).sum::<usize>() + thin.len();
    if segments > MAX_WALL_SEGMENTS {
        return Err(map.invalid(
            "walls",
            format!(
                "walls: the terrain has {segments} wall segments: expected at most \
                 {MAX_WALL_SEGMENTS}"
            ),
        ));
    }
    Ok(Terrain::new(boundary, obstacles, thin))
}

/// Checks that the point `p` (at `path`) lies inside the boundary of `probe`.
fn inside(map: &SourceMap<'_>, probe: &Terrain, path: String, p: Point) -> Result<()> {
    if probe.within_boundary(p, ON_BOUNDARY) {
        Ok(())
    } else {
        let b = probe.bounds();
        Err(map.invalid(
            &path,
            format!(
                "{path} = [{}, {}] lies outside the boundary: expected a point inside it \
                 (the boundary spans x {}..{}, y {}..{})",
                p.x, p.y, b.min.x, b.max.x, b.min.y, b.max.y
            ),
        ))
    }
}

/// A thin wall from `a` to `b` (at `path`): two distinct points inside the boundary.
fn thin_segment(
    map: &SourceMap<'_>,
    probe: &Terrain,
    path: &str,
    a: [f64; 2],
    b: [f64; 2],
) -> Result<Segment> {
    let (pa, pb) = (
        point(map, &format!("{path}.a"), a)?,
        point(map, &format!("{path}.b"), b)?,
    );
    if pa == pb {
        return Err(map.invalid(
            format!("{path}.b"),
            format!("{path}: a and b are the same point: expected a segment of length > 0"),
        ));
    }
    inside(map, probe, format!("{path}.a"), pa)?;
    inside(map, probe, format!("{path}.b"), pb)?;
    Ok(Segment::new(pa, pb))
}

/// The segments of a thin polyline wall (its points at `pp`): at least two points, all
/// inside the boundary, no two consecutive ones the same.
fn polyline(
    map: &SourceMap<'_>,
    probe: &Terrain,
    pp: &str,
    points: &[[f64; 2]],
) -> Result<Vec<Segment>> {
    if points.len() < 2 {
        return Err(map.invalid(
            pp,
            format!("{pp} has {} points: expected at least 2", points.len()),
        ));
    }
    let pts = points
        .iter()
        .enumerate()
        .map(|(k, &p)| point(map, &format!("{pp}[{k}]"), p))
        .collect::<Result<Vec<_>>>()?;
    for (k, &p) in pts.iter().enumerate() {
        inside(map, probe, format!("{pp}[{k}]"), p)?;
    }
    let mut segments = Vec::with_capacity(pts.len() - 1);
    for k in 1..pts.len() {
        if pts[k] == pts[k - 1] {
            return Err(map.invalid(
                format!("{pp}[{k}]"),
                format!(
                    "{pp}[{}] and [{k}] are the same point: expected distinct points",
                    k - 1
                ),
            ));
        }
        segments.push(Segment::new(pts[k - 1], pts[k]));
    }
    Ok(segments)
}

fn outside_rect(map: &SourceMap<'_>, path: &str, c: Point, probe: &Terrain) -> WorldError {
    let b = probe.bounds();
    map.invalid(
        format!("{path}.min"),
        format!(
            "{path}: corner ({:.3}, {:.3}) lies outside the boundary: expected the whole \
             rectangle inside it (the boundary spans x {}..{}, y {}..{})",
            c.x, c.y, b.min.x, b.max.x, b.min.y, b.max.y
        ),
    )
}

/// Checks the listed robots' start poses: finite, in free space, clear of walls and of
/// each other.
pub(crate) fn robots(
    map: &SourceMap<'_>,
    spec: &WorldSpec,
    terrain: &Terrain,
    body: Body,
) -> Result<Vec<Pose>> {
    let mut poses: Vec<Pose> = Vec::with_capacity(spec.robots.len());
    let size = format!("{} × {} m", 2.0 * body.half_length, 2.0 * body.half_width);
    for (i, r) in spec.robots.iter().enumerate() {
        let path = format!("robots[{i}]");
        let x = finite(map, &format!("{path}.x"), r.x)?;
        let y = finite(map, &format!("{path}.y"), r.y)?;
        let heading = finite(map, &format!("{path}.heading"), r.heading)?;
        let pose = Pose::new(x, y, heading.to_radians());
        let centre = Point::new(x, y);
        if !terrain.is_free(centre) {
            return Err(not_free(map, &path, centre, terrain, &size));
        }
        if let Some(w) = terrain.body_hits(pose, body.half_length, body.half_width) {
            let need = body.half_length.hypot(body.half_width);
            return Err(map.invalid(
                &path,
                format!(
                    "{path}: the {size} body at ({x}, {y}) heading {heading}° overlaps {}: \
                     expected it clear of walls (its centre is {:.3} m from the nearest wall; \
                     between {} and {need:.3} m is needed depending on heading)",
                    describe_source(terrain.wall_source(w)),
                    terrain.clearance(centre),
                    body.half_width
                ),
            ));
        }
        let rect = OrientedRect::new(pose, body.half_length, body.half_width);
        if let Some(j) = poses.iter().position(|&q| {
            rect.intersects(&OrientedRect::new(q, body.half_length, body.half_width))
        }) {
            return Err(map.invalid(
                &path,
                format!(
                    "{path}: the body at ({x}, {y}) overlaps robots[{j}]: expected robots apart"
                ),
            ));
        }
        poses.push(pose);
    }
    if spec.robots.is_empty() && spec.random_robots.is_none() {
        return Err(map.invalid(
            "robots",
            "the world has no robots: expected at least one [[robots]] entry or a \
             [random_robots] table with count ≥ 1",
        ));
    }
    if let Some(rr) = &spec.random_robots {
        if rr.count == 0 {
            return Err(map.invalid(
                "random_robots.count",
                "random_robots.count = 0 is out of range: expected ≥ 1 (or leave the table out)",
            ));
        }
        non_negative(map, "random_robots.clearance", rr.clearance, "metres")?;
    }
    Ok(poses)
}

/// The error for a listed robot (at `path`) whose centre is outside the terrain or inside
/// an obstacle, naming the coordinate that lies outside the terrain's bounds if one does.
fn not_free(
    map: &SourceMap<'_>,
    path: &str,
    centre: Point,
    terrain: &Terrain,
    size: &str,
) -> WorldError {
    let (x, y) = (centre.x, centre.y);
    let b = terrain.bounds();
    let field = if x < b.min.x || x > b.max.x {
        "x"
    } else if y < b.min.y || y > b.max.y {
        "y"
    } else {
        ""
    };
    let fpath = if field.is_empty() {
        path.to_owned()
    } else {
        format!("{path}.{field}")
    };
    map.invalid(
        fpath,
        format!(
            "{path} at ({}, {}) is outside the terrain or inside an obstacle: expected \
             a centre in free space (the terrain spans x {}..{}, y {}..{}) with the \
             whole {size} body clear of walls",
            field::short(x),
            field::short(y),
            b.min.x,
            b.max.x,
            b.min.y,
            b.max.y
        ),
    )
}

/// Checks coverage and run parameters.
/// The trail tables of one model only, written for the other, configure nothing: refused,
/// so that a pen setting on a drops run (or the reverse) is not silently ignored. A
/// `trail.kind` that names no model is left for reading the spec to refuse.
pub(crate) fn trail_model(map: &SourceMap<'_>, table: &toml::Table) -> Result<()> {
    let trail = table.get("trail").and_then(toml::Value::as_table);
    let kind = trail.and_then(|t| t.get("kind")).map(toml::Value::as_str);
    let (theirs, model, other) = match kind {
        None | Some(Some("pen")) => (["drops", "sensor_field"], "pen", "drops"),
        Some(Some("drops")) => (["pen", "proximeters"], "drops", "pen"),
        Some(_) => return Ok(()),
    };
    let Some(key) = theirs
        .iter()
        .find(|k| trail.is_some_and(|t| t.contains_key(**k)))
    else {
        return Ok(());
    };
    Err(map.invalid(
        format!("trail.{key}"),
        format!(
            "trail.{key} configures the {other} trail model, but trail.kind = \"{model}\": \
             expected no trail.{} table (set trail.kind = \"{other}\" to run that model)",
            theirs.join(" or trail.")
        ),
    ))
}

pub(crate) fn parameters(map: &SourceMap<'_>, spec: &WorldSpec, terrain: &Terrain) -> Result<()> {
    let c = &spec.coverage;
    let patch = positive(map, "coverage.patch", c.patch, "metres")?;
    let b = terrain.bounds();
    let count = (b.width() / patch).ceil() * (b.height() / patch).ceil();
    if count > MAX_PATCHES as f64 {
        return Err(map.invalid(
            "coverage.patch",
            format!(
                "coverage.patch = {patch} gives {} patches over {} × {} m: expected at \
                 most {MAX_PATCHES} (a patch ≥ {:.4} m)",
                fmt_count(count),
                field::short(b.width()),
                field::short(b.height()),
                (b.width() * b.height() / MAX_PATCHES as f64).sqrt()
            ),
        ));
    }
    // Classifying a patch near a wall sweeps the body's footprint over the patches
    // around it, so the work grows with patches × footprint patches.
    let reach = spec.robot.length.hypot(spec.robot.width);
    let footprint = (reach / patch).powi(2).max(1.0);
    if count * footprint > MAX_PATCH_WORK {
        let finest = (b.width() * b.height() * reach * reach / MAX_PATCH_WORK).powf(0.25);
        return Err(map.invalid(
            "coverage.patch",
            format!(
                "coverage.patch = {patch} is too fine for a {} × {} m terrain and a {} × {} m \
                 body: expected a patch ≥ {:.4} m (classifying finer patches would take \
                 minutes)",
                b.width(),
                b.height(),
                spec.robot.length,
                spec.robot.width,
                finest * 1.01
            ),
        ));
    }
    non_negative(map, "coverage.wall_margin", c.wall_margin, "metres")?;
    let r = &spec.run;
    let dt = positive(map, "run.dt", r.dt, "seconds")?;
    if dt > 0.1 {
        return Err(map.invalid(
            "run.dt",
            format!("run.dt = {dt} is out of range: expected 0 < dt ≤ 0.1 s (the controller runs at 5 Hz and the robot must not jump through walls)"),
        ));
    }
    // The rule the simulation itself applies: a whole number of steps, 1 to 1000, per
    // control tick.
    let hz = ant_core::controller::CONTROL_HZ;
    let per_tick = 1.0 / hz / dt;
    let whole = per_tick.round();
    if !(1.0..=1000.0).contains(&whole) || (per_tick - whole).abs() > 1e-6 * whole {
        return Err(map.invalid(
            "run.dt",
            format!(
                "run.dt = {} does not divide the controller's {} s tick into 1 to 1000 \
                 whole steps: expected e.g. 0.1, 0.05, 0.02, 0.01 or 0.001",
                crate::field::short(dt),
                1.0 / hz
            ),
        ));
    }
    positive(map, "run.duration", r.duration, "seconds")?;
    if let Some(n) = r.coverages
        && !(1..=MAX_COVERAGES).contains(&n)
    {
        return Err(map.invalid(
            "run.coverages",
            format!(
                "run.coverages = {n} is out of range: expected 1..={MAX_COVERAGES} (or leave it \
                 out), as for antcov sim --coverages"
            ),
        ));
    }
    positive(map, "run.stuck_distance", r.stuck_distance, "metres")?;
    positive(map, "run.stuck_window", r.stuck_window, "seconds")?;
    Ok(())
}

/// A parameter error of an embedded table (`[robot]`, `[controller]`), at its path.
fn core_error(map: &SourceMap<'_>, table: &str, e: ant_core::CoreError) -> WorldError {
    match e {
        ant_core::CoreError::OutOfRange { name, value, range } => {
            let path = if name.starts_with(&format!("{table}.")) {
                name.to_owned()
            } else {
                format!("{table}.{name}")
            };
            let message = format!("{path} = {value} is out of range: expected {range}");
            map.invalid(path, message)
        }
        other => map.invalid(table, format!("{table}: {other}")),
    }
}

/// A trail-model error, at its path under `[trail]`.
fn trail_error(map: &SourceMap<'_>, e: TrailError) -> WorldError {
    let path = e
        .field()
        .map_or_else(|| "trail.cell_size_m".to_owned(), |f| format!("trail.{f}"));
    let message = match e {
        TrailError::OutOfRange { value, range, .. } => {
            format!("{path} = {value} is out of range: expected {range}")
        }
        TrailError::OutsideBody { value, range, .. } => {
            format!("{path} = {value} lies outside the robot body: expected {range}")
        }
        other @ TrailError::RasterTooLarge { .. } => format!("{path}: {other}"),
    };
    map.invalid(path, message)
}

/// Checks the embedded parameter tables with their own `validate`, the trail model's
/// placements against the robot's body, and that the trail raster over the terrain fits.
pub(crate) fn embedded(map: &SourceMap<'_>, spec: &WorldSpec, terrain: &Terrain) -> Result<()> {
    spec.robot
        .validate()
        .map_err(|e| core_error(map, "robot", e))?;
    spec.controller
        .validate()
        .map_err(|e| core_error(map, "controller", e))?;
    crate::command::check_controller(&spec.controller, "controller")
        .map_err(|e| map.invalid(e.path, e.message))?;
    spec.trail
        .validate_for_body(spec.robot.length as f32, spec.robot.width as f32)
        .map_err(|e| trail_error(map, e))?;
    let b = terrain.bounds();
    let far = [b.min.x, b.min.y, b.max.x, b.max.y]
        .iter()
        .any(|v| v.abs() > MAX_COORDINATE_M);
    if far || b.width().min(b.height()) < f64::from(spec.trail.cell_size_m) {
        let field = match &spec.boundary {
            Boundary::Rectangle(r)
                if far && r.min[0].abs().max(r.min[1].abs()) > MAX_COORDINATE_M =>
            {
                "boundary.min"
            }
            // Too far because too long, or too narrow: the side that is.
            Boundary::Rectangle(r) if (r.width >= r.height) == far => "boundary.width",
            Boundary::Rectangle(_) => "boundary.height",
            Boundary::Polygon { .. } => "boundary.points",
        };
        let path = field;
        let message = if far {
            format!(
                "{field}: the terrain spans x {}..{}, y {}..{}: expected coordinates within \
                 ±{MAX_COORDINATE_M} m (the trail raster works in single precision)",
                field::short(b.min.x),
                field::short(b.max.x),
                field::short(b.min.y),
                field::short(b.max.y)
            )
        } else {
            format!(
                "{field}: a terrain of {} × {} m is narrower than one trail cell: expected both \
                 sides ≥ trail.cell_size_m = {} m",
                field::short(b.width()),
                field::short(b.height()),
                spec.trail.cell_size_m
            )
        };
        return Err(map.invalid(path, message));
    }
    raster_fits(map, spec, b.width(), b.height())?;
    let bounds = Bounds::new(
        [b.min.x as f32, b.min.y as f32],
        [b.max.x as f32, b.max.y as f32],
    );
    TrailRaster::memory_bytes_for(bounds, spec.trail.cell_size_m)
        .map_err(|e| trail_error(map, e))?;
    Ok(())
}

/// Refuses a terrain of `width` × `height` metres whose trail raster would exceed
/// [`MAX_CELLS`] cells, at the field the user wrote: `trail.cell_size_m` if it was set
/// below the default and the default would fit, else the boundary's size. The advice is
/// one that can be followed (a cell size within its range, or a smaller terrain).
fn raster_fits(map: &SourceMap<'_>, spec: &WorldSpec, width: f64, height: f64) -> Result<()> {
    let shown = spec.trail.cell_size_m;
    let cell = f64::from(shown);
    if !(cell.is_finite() && cell > 0.0) {
        return Ok(()); // the trail model's own range check reports it
    }
    let cells = |c: f64| (width / c).ceil() * (height / c).ceil();
    let max = MAX_CELLS as f64;
    if cells(cell) <= max {
        return Ok(());
    }
    let default = f64::from(spec.trail.kind().default_cell_size_m());
    let needed = (width * height / max).sqrt();
    if cell < default && cells(default) <= max {
        return Err(map.invalid(
            "trail.cell_size_m",
            format!(
                "trail.cell_size_m = {shown} gives a trail raster of {} cells over {} × {} m: \
                 expected at most {MAX_CELLS} (a cell ≥ {:.4} m)",
                fmt_count(cells(cell)),
                field::short(width),
                field::short(height),
                (needed * 1.0001 * 1e4).ceil() / 1e4,
            ),
        ));
    }
    let path = match &spec.boundary {
        Boundary::Rectangle(_) if width >= height => "boundary.width",
        Boundary::Rectangle(_) => "boundary.height",
        Boundary::Polygon { .. } => "boundary.points",
    };
    let advice = if needed <= MAX_CELL_SIZE_M {
        format!(
            "a smaller terrain, or trail.cell_size_m ≥ {:.4} m",
            (needed * 1.0001 * 1e4).ceil() / 1e4
        )
    } else {
        format!(
            "a terrain of at most {} m² (with the largest cell, {MAX_CELL_SIZE_M} m)",
            fmt_count(max * MAX_CELL_SIZE_M * MAX_CELL_SIZE_M)
        )
    };
    Err(map.invalid(
        path,
        format!(
            "{path}: a terrain of {} × {} m needs a trail raster of {} cells at {shown} m: \
             expected at most {MAX_CELLS}: {advice}",
            field::short(width),
            field::short(height),
            fmt_count(cells(cell)),
        ),
    ))
}

/// The farthest a terrain may lie from the origin, metres: the trail raster's `f32`
/// coordinates still resolve a millimetre there.
const MAX_COORDINATE_M: f64 = 1e4;

/// A count for a message: whole up to a trillion, then in short form (`2e11`).
fn fmt_count(v: f64) -> String {
    if v < 1e12 {
        format!("{v:.0}")
    } else {
        field::short(v)
    }
}

/// Checks the fault schedule against the number of robots.
pub(crate) fn faults(
    map: &SourceMap<'_>,
    spec: &WorldSpec,
    terrain: &Terrain,
    robots: u32,
) -> Result<()> {
    let robot_ok = |path: &str, r: u32| {
        if r < robots {
            Ok(())
        } else {
            Err(FieldError::new(
                path,
                format!(
                    "{path} = {r} names a robot that does not exist: expected 0..={} (the world has {robots} robot{})",
                    robots.saturating_sub(1),
                    if robots == 1 { "" } else { "s" }
                ),
            ))
        }
    };
    let limits = FaultLimits::of(terrain, spec.trail.kind());
    for (i, f) in spec.faults.iter().enumerate() {
        fault::check(f, &format!("faults[{i}]"), limits, &robot_ok).map_err(|e| at(map, e))?;
    }
    Ok(())
}
