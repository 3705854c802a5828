//! Plane geometry shared by the world description, the physics, the trail raster and the
//! coverage patches: points, poses and wall segments in metres, world frame x right,
//! y up, angles in radians counter-clockwise from +x.
//!
//! `f64` throughout: the physics engine works in `f32` internally, and converts at its
//! boundary, so that everything recorded and compared is in one precision.

use serde::{Deserialize, Serialize};

/// A point (or a vector) in the world frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// Metres to the right.
    pub x: f64,
    /// Metres up.
    pub y: f64,
}

impl Point {
    /// The point `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other`.
    pub fn distance(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// A robot's pose: position of its centre and heading (radians, CCW from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Centre, metres.
    pub x: f64,
    /// Centre, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

impl Pose {
    /// The pose at `(x, y)` facing `heading`.
    pub const fn new(x: f64, y: f64, heading: f64) -> Self {
        Self { x, y, heading }
    }

    /// The world position of a point given in this pose's body frame (x forward, y left).
    pub fn to_world(&self, body: Point) -> Point {
        let (s, c) = self.heading.sin_cos();
        Point::new(
            self.x + c * body.x - s * body.y,
            self.y + s * body.x + c * body.y,
        )
    }

    /// The body-frame coordinates (x forward, y left) of a world point.
    pub fn to_body(&self, world: Point) -> Point {
        let (s, c) = self.heading.sin_cos();
        let (dx, dy) = (world.x - self.x, world.y - self.y);
        Point::new(c * dx + s * dy, -s * dx + c * dy)
    }
}

/// A wall segment from `a` to `b` (walls have no thickness; rectangles and polygons are
/// made of segments).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// One end.
    pub a: Point,
    /// The other end.
    pub b: Point,
}

impl Segment {
    /// The segment from `a` to `b`.
    pub const fn new(a: Point, b: Point) -> Self {
        Self { a, b }
    }

    /// Length in metres.
    pub fn length(&self) -> f64 {
        self.a.distance(self.b)
    }

    /// Distance from `p` to the closest point of the segment.
    pub fn distance_to(&self, p: Point) -> f64 {
        let (dx, dy) = (self.b.x - self.a.x, self.b.y - self.a.y);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((p.x - self.a.x) * dx + (p.y - self.a.y) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        p.distance(Point::new(self.a.x + t * dx, self.a.y + t * dy))
    }
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: Point,
    /// Upper-right corner.
    pub max: Point,
}

impl Aabb {
    /// The smallest box holding every end of `segments` (`None` when there are none).
    pub fn of_segments(segments: &[Segment]) -> Option<Self> {
        let mut it = segments.iter().flat_map(|s| [s.a, s.b]);
        let first = it.next()?;
        let (mut min, mut max) = (first, first);
        for p in it {
            min = Point::new(min.x.min(p.x), min.y.min(p.y));
            max = Point::new(max.x.max(p.x), max.y.max(p.y));
        }
        Some(Self { min, max })
    }

    /// Width (x extent) in metres.
    pub fn width(&self) -> f64 {
        self.max.x - self.min.x
    }

    /// Height (y extent) in metres.
    pub fn height(&self) -> f64 {
        self.max.y - self.min.y
    }
}

/// Twice the signed area of the polygon `points` (closed implicitly, last to first):
/// positive when the vertices run counter-clockwise.
pub fn polygon_signed_area2(points: &[Point]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (p, q) = (points[i], points[(i + 1) % n]);
            p.x * q.y - q.x * p.y
        })
        .sum()
}

/// Whether `p` lies inside the polygon `points` (closed implicitly), by the even-odd rule.
/// Points exactly on an edge may go either way; callers that care test edge distance.
pub fn polygon_contains(points: &[Point], p: Point) -> bool {
    let n = points.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (points[i], points[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// The cross product `(b − a) × (c − a)`: positive when `a, b, c` turn left.
fn orient(a: Point, b: Point, c: Point) -> f64 {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

impl Segment {
    /// Whether the two closed segments share at least one point (touching counts).
    pub fn intersects(&self, other: &Segment) -> bool {
        let (p, q, r, s) = (self.a, self.b, other.a, other.b);
        let (d1, d2) = (orient(r, s, p), orient(r, s, q));
        let (d3, d4) = (orient(p, q, r), orient(p, q, s));
        if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
            && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
        {
            return true;
        }
        let on = |a: Point, b: Point, c: Point| {
            c.x >= a.x.min(b.x) && c.x <= a.x.max(b.x) && c.y >= a.y.min(b.y) && c.y <= a.y.max(b.y)
        };
        (d1 == 0.0 && on(r, s, p))
            || (d2 == 0.0 && on(r, s, q))
            || (d3 == 0.0 && on(p, q, r))
            || (d4 == 0.0 && on(p, q, s))
    }
}

/// A rectangle centred on a pose and aligned with its heading: a robot body's footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedRect {
    /// Centre and heading (the long axis, `half_length`, points along the heading).
    pub pose: Pose,
    /// Half the extent along the heading, metres.
    pub half_length: f64,
    /// Half the extent across the heading, metres.
    pub half_width: f64,
}

impl OrientedRect {
    /// The rectangle of half-extents `half_length` × `half_width` at `pose`.
    pub const fn new(pose: Pose, half_length: f64, half_width: f64) -> Self {
        Self {
            pose,
            half_length,
            half_width,
        }
    }

    /// The corners, counter-clockwise from front-left.
    pub fn corners(&self) -> [Point; 4] {
        let (l, w) = (self.half_length, self.half_width);
        [
            self.pose.to_world(Point::new(l, w)),
            self.pose.to_world(Point::new(-l, w)),
            self.pose.to_world(Point::new(-l, -w)),
            self.pose.to_world(Point::new(l, -w)),
        ]
    }

    /// Whether `p` lies inside or on the rectangle.
    pub fn contains(&self, p: Point) -> bool {
        let b = self.pose.to_body(p);
        b.x.abs() <= self.half_length && b.y.abs() <= self.half_width
    }

    /// Whether the (solid) rectangle and the segment share a point.
    pub fn intersects_segment(&self, s: &Segment) -> bool {
        if self.contains(s.a) || self.contains(s.b) {
            return true;
        }
        let c = self.corners();
        (0..4).any(|i| Segment::new(c[i], c[(i + 1) % 4]).intersects(s))
    }

    /// Distance from the (solid) rectangle to the segment, metres; 0 when they touch. A
    /// rounded footprint of corner radius `r` is this rectangle shrunk by `r` and grown by
    /// a disk of radius `r`, so it reaches a wall exactly when this distance is `< r`.
    pub fn distance_to_segment(&self, s: &Segment) -> f64 {
        if self.intersects_segment(s) {
            return 0.0;
        }
        // Disjoint convex shapes: the closest pair involves a vertex of one of them.
        let c = self.corners();
        let edges = (0..4).map(|i| Segment::new(c[i], c[(i + 1) % 4]));
        let from_edges = edges
            .map(|e| e.distance_to(s.a).min(e.distance_to(s.b)))
            .fold(f64::INFINITY, f64::min);
        c.iter()
            .map(|&p| s.distance_to(p))
            .fold(from_edges, f64::min)
    }

    /// Whether two (solid) rectangles overlap, by the separating-axis test on their four
    /// edge normals; touching counts as overlap.
    pub fn intersects(&self, other: &OrientedRect) -> bool {
        let (a, b) = (self.corners(), other.corners());
        let axes = [
            self.pose.heading,
            self.pose.heading + std::f64::consts::FRAC_PI_2,
            other.pose.heading,
            other.pose.heading + std::f64::consts::FRAC_PI_2,
        ];
        axes.iter().all(|&t| {
            let (s, c) = t.sin_cos();
            let proj = |p: &Point| c * p.x + s * p.y;
            let (amin, amax) = a
                .iter()
                .map(proj)
                .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let (bmin, bmax) = b
                .iter()
                .map(proj)
                .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            amax >= bmin && bmax >= amin
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_and_world_frames_round_trip() {
        let pose = Pose::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let w = pose.to_world(Point::new(0.5, 0.0)); // half a metre ahead, facing +y
        assert!((w.x - 1.0).abs() < 1e-12 && (w.y - 2.5).abs() < 1e-12);
        let b = pose.to_body(w);
        assert!((b.x - 0.5).abs() < 1e-12 && b.y.abs() < 1e-12);
    }

    #[test]
    fn segment_distance() {
        let s = Segment::new(Point::new(0.0, 0.0), Point::new(2.0, 0.0));
        assert_eq!(s.distance_to(Point::new(1.0, 3.0)), 3.0);
        assert_eq!(s.distance_to(Point::new(5.0, 4.0)), 5.0);
        let bb = Aabb::of_segments(&[s, Segment::new(Point::new(-1.0, 1.0), Point::new(0.0, 4.0))])
            .unwrap();
        assert_eq!((bb.width(), bb.height()), (3.0, 4.0));
    }
    #[test]
    fn rectangle_to_segment_distance() {
        let r = OrientedRect::new(Pose::new(0.0, 0.0, 0.0), 0.2, 0.1);
        let seg =
            |a: (f64, f64), b: (f64, f64)| Segment::new(Point::new(a.0, a.1), Point::new(b.0, b.1));
        // Beside a long side, beyond a corner (the corner is nearest), crossing, inside.
        assert!((r.distance_to_segment(&seg((-1.0, 0.4), (1.0, 0.4))) - 0.3).abs() < 1e-12);
        let d = r.distance_to_segment(&seg((0.5, 0.5), (0.5, 2.0)));
        assert!((d - 0.3f64.hypot(0.4)).abs() < 1e-12);
        assert_eq!(r.distance_to_segment(&seg((0.0, -1.0), (0.0, 1.0))), 0.0);
        assert_eq!(r.distance_to_segment(&seg((0.0, 0.0), (0.05, 0.0))), 0.0);
        // A segment tip pointing at an edge: the tip is nearest.
        let d = r.distance_to_segment(&seg((0.25, 0.0), (1.0, 0.0)));
        assert!((d - 0.05).abs() < 1e-12);
    }

    #[test]
    fn polygons_and_intersections() {
        let square = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(0.0, 1.0),
        ];
        assert_eq!(polygon_signed_area2(&square), 2.0);
        assert!(polygon_contains(&square, Point::new(0.5, 0.5)));
        assert!(!polygon_contains(&square, Point::new(1.5, 0.5)));
        let s = |ax, ay, bx, by| Segment::new(Point::new(ax, ay), Point::new(bx, by));
        assert!(s(0.0, 0.0, 1.0, 1.0).intersects(&s(0.0, 1.0, 1.0, 0.0)));
        assert!(s(0.0, 0.0, 1.0, 0.0).intersects(&s(1.0, 0.0, 2.0, 5.0))); // touching ends
        assert!(!s(0.0, 0.0, 1.0, 0.0).intersects(&s(0.0, 0.1, 1.0, 0.1)));
        assert!(!s(0.0, 0.0, 1.0, 0.0).intersects(&s(1.5, 0.0, 2.0, 0.0))); // collinear, apart
        let body = OrientedRect::new(Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_4), 0.2, 0.1);
        assert!(body.contains(Point::new(0.1, 0.1)));
        assert!(!body.contains(Point::new(0.1, -0.1)));
        assert!(body.intersects_segment(&s(-1.0, 0.0, 1.0, 0.0)));
        assert!(!body.intersects_segment(&s(0.2, -0.2, 1.0, -0.2)));
        let other = OrientedRect::new(Pose::new(0.3, -0.3, 0.0), 0.1, 0.1);
        assert!(!body.intersects(&other));
        let near = OrientedRect::new(Pose::new(0.2, 0.2, 0.0), 0.1, 0.1);
        assert!(body.intersects(&near));
    }
}
