//! The terrain resolved from a world file: the boundary and the solid obstacles as
//! counter-clockwise polygons, and every wall as a segment (boundary edges, obstacle edges
//! and thin walls alike), so that the physics, the IR rangers and the coverage patches
//! all see the same walls.

use crate::geometry::{Aabb, OrientedRect, Point, Pose, Segment, polygon_contains};

/// Where a wall segment came from, for error messages and for drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WallSource {
    /// An edge of the outer boundary.
    Boundary,
    /// Part of `walls[i]` of the world file.
    Wall(u32),
}

/// Resolved terrain geometry, in metres (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    boundary: Vec<Point>,
    obstacles: Vec<Vec<Point>>,
    walls: Vec<Segment>,
    sources: Vec<WallSource>,
    bounds: Aabb,
}

impl Terrain {
    /// Builds the terrain; `boundary` and each obstacle are closed polygons (any
    /// orientation; stored counter-clockwise), `thin` are `(segment, walls index)` pairs.
    /// The caller has validated the shapes.
    pub(crate) fn new(
        boundary: Vec<Point>,
        obstacles: Vec<(Vec<Point>, u32)>,
        thin: Vec<(Segment, u32)>,
    ) -> Self {
        let ccw = |mut p: Vec<Point>| {
            if crate::geometry::polygon_signed_area2(&p) < 0.0 {
                p.reverse();
            }
            p
        };
        let boundary = ccw(boundary);
        let mut walls = Vec::new();
        let mut sources = Vec::new();
        let edges = |poly: &[Point]| {
            (0..poly.len())
                .map(|i| Segment::new(poly[i], poly[(i + 1) % poly.len()]))
                .collect::<Vec<_>>()
        };
        for e in edges(&boundary) {
            walls.push(e);
            sources.push(WallSource::Boundary);
        }
        let mut polys = Vec::with_capacity(obstacles.len());
        for (poly, index) in obstacles {
            let poly = ccw(poly);
            for e in edges(&poly) {
                walls.push(e);
                sources.push(WallSource::Wall(index));
            }
            polys.push(poly);
        }
        for (s, index) in thin {
            walls.push(s);
            sources.push(WallSource::Wall(index));
        }
        let bounds = Aabb::of_segments(&walls).unwrap_or(Aabb {
            min: Point::default(),
            max: Point::default(),
        });
        Self {
            boundary,
            obstacles: polys,
            walls,
            sources,
            bounds,
        }
    }

    /// The outer boundary, counter-clockwise.
    pub fn boundary(&self) -> &[Point] {
        &self.boundary
    }

    /// Solid obstacles (rectangles and polygons of the file), counter-clockwise.
    pub fn obstacles(&self) -> &[Vec<Point>] {
        &self.obstacles
    }

    /// Every wall segment: boundary edges first, then obstacle edges, then thin walls.
    pub fn walls(&self) -> &[Segment] {
        &self.walls
    }

    /// Where `walls()[i]` came from.
    pub fn wall_source(&self, i: usize) -> WallSource {
        self.sources[i]
    }

    /// The bounding box of the boundary.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Whether `p` is in free space: inside the boundary and outside every solid obstacle
    /// (thin walls have no inside).
    pub fn is_free(&self, p: Point) -> bool {
        polygon_contains(&self.boundary, p)
            && !self.obstacles.iter().any(|o| polygon_contains(o, p))
    }

    /// Distance from `p` to the nearest wall (by brute force over all walls: for checks,
    /// not for inner loops; [`crate::patches`] buckets the walls).
    pub fn clearance(&self, p: Point) -> f64 {
        self.walls
            .iter()
            .map(|w| w.distance_to(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// The first wall a body of half-extents `half_length` × `half_width` at `pose`
    /// touches, or `None` when the body lies wholly in free space. A body whose centre is
    /// free and that crosses no wall is inside free space, since every edge of free space
    /// is a wall.
    pub fn body_hits(&self, pose: Pose, half_length: f64, half_width: f64) -> Option<usize> {
        let rect = OrientedRect::new(pose, half_length, half_width);
        self.walls.iter().position(|w| rect.intersects_segment(w))
    }

    /// Whether `p` lies inside the boundary or on it (within `tol` metres).
    pub(crate) fn within_boundary(&self, p: Point, tol: f64) -> bool {
        polygon_contains(&self.boundary, p)
            || (0..self.boundary.len()).any(|i| {
                Segment::new(
                    self.boundary[i],
                    self.boundary[(i + 1) % self.boundary.len()],
                )
                .distance_to(p)
                    <= tol
            })
    }
}
