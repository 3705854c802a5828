//! The static walls bucketed in a uniform grid of square cells, built once per world, so
//! that a ray cast looks only at the walls in the few cells its path crosses.
//!
//! The grid only narrows the candidates: [`crate::physics`] tests each one with the same
//! exact ray–segment routine rapier's query pipeline runs on it, so a hit distance is the
//! one rapier's BVH gives. What the grid must guarantee is that it never leaves out a wall
//! the ray could hit: a wall is listed in every cell it passes through (cells grown by
//! [`PAD`]), and [`WallGrid::for_each_near`] visits every cell a query box overlaps. A hit
//! point lies on the wall and inside the ray's box, so the cell holding it is visited and
//! lists the wall. [`WallGrid::for_each_crossing`] further drops a wall when both ends of
//! the ray lie on the same side of its line, farther than [`SIDE_EPS`] from it; and each
//! cell keeps a lower bound of its distance to the nearest wall
//! ([`WallGrid::clearance`]), so a ray that starts in open floor tests nothing.
//!
//! Boxes are in `f32`, the precision of the physics, and grown by [`PAD`] so that rounding
//! of ray ends and wall ends (some micrometres at 25 m) cannot drop a wall.

use crate::geometry::{Point, Segment};

/// Side of a grid cell, metres: a little over twice the longest IR range, so a ranger's
/// ray crosses one to four cells, and a 25 × 25 m factory has 2 500 cells.
pub const CELL: f64 = 0.5;

/// How far cells and query boxes are grown, metres: far above `f32` rounding of the
/// coordinates of any world (1 µm at 10 m), far below a cell.
pub const PAD: f32 = 1e-3;

/// How far from a wall's line both ends of a ray may lie, on one side, before the wall is
/// dropped, metres: a hundred times the `f32` rounding of a hit point at 25 m.
pub const SIDE_EPS: f64 = 1e-4;

/// Up to what distance the cells' clearance is worked out, metres; beyond it a cell's
/// clearance reads as this (a ray longer than it tests the walls on its path).
pub const CLEARANCE_CAP: f64 = 1.0;

/// An axis-aligned box in `f32`: `[min x, min y, max x, max y]`.
pub type Box2 = [f32; 4];

/// Walls bucketed by the grid cells they pass through (compressed rows).
#[derive(Debug, Clone, PartialEq)]
pub struct WallGrid {
    walls: Vec<Segment>,
    /// Each wall's bounding box, grown by [`PAD`].
    boxes: Vec<Box2>,
    /// Each wall's line as unit normal and offset (`n · p = c`), from its `f32` ends; all
    /// zero for a wall of no length, which is then never dropped by side.
    lines: Vec<[f64; 3]>,
    /// Per cell, a lower bound of the distance from any of its points to any wall, capped
    /// at [`CLEARANCE_CAP`].
    clear: Vec<f32>,
    origin: [f64; 2],
    inv: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

/// Whether boxes `a` and `b` overlap (touching counts).
pub fn overlaps(a: &Box2, b: &Box2) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

/// Whether segment `s` passes through the box `[min, max]` (Liang–Barsky clipping).
fn crosses(s: &Segment, min: Point, max: Point) -> bool {
    let (dx, dy) = (s.b.x - s.a.x, s.b.y - s.a.y);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, s.a.x - min.x),
        (dx, max.x - s.a.x),
        (-dy, s.a.y - min.y),
        (dy, max.y - s.a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    t0 <= t1
}

impl WallGrid {
    /// The grid of `walls` with cells of [`CELL`] metres.
    pub fn new(walls: &[Segment]) -> Self {
        Self::with_cell(walls, CELL)
    }

    /// The grid of `walls` with cells of `cell` metres (`cell > 0`).
    pub fn with_cell(walls: &[Segment], cell: f64) -> Self {
        let boxes = padded_boxes(walls);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for b in &boxes {
            lo = [lo[0].min(f64::from(b[0])), lo[1].min(f64::from(b[1]))];
            hi = [hi[0].max(f64::from(b[2])), hi[1].max(f64::from(b[3]))];
        }
        if boxes.is_empty() {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let origin = [lo[0] - cell, lo[1] - cell];
        let nx = (((hi[0] - origin[0]) / cell).ceil() as usize + 1).max(1);
        let ny = (((hi[1] - origin[1]) / cell).ceil() as usize + 1).max(1);
        let cells = Cells {
            origin,
            cell,
            nx,
            ny,
        };
        let lists = cells.bucket(walls, &boxes);
        let clear = cells.clearances(walls, &lists);
        let mut start = Vec::with_capacity(lists.len() + 1);
        let mut items = Vec::new();
        for l in &lists {
            start.push(items.len() as u32);
            items.extend_from_slice(l);
        }
        start.push(items.len() as u32);
        Self {
            walls: walls.to_vec(),
            boxes,
            lines: walls.iter().map(line_of).collect(),
            clear,
            origin,
            inv: 1.0 / cell,
            nx,
            ny,
            start,
            items,
        }
    }

    /// The cell holding `p`, if on the grid.
    fn cell_of(&self, p: [f32; 2]) -> Option<usize> {
        let i = (f64::from(p[0]) - self.origin[0]) * self.inv;
        let j = (f64::from(p[1]) - self.origin[1]) * self.inv;
        // Truncation is the floor for the non-negative values let through (no libm call);
        // NaN fails the comparisons.
        (i >= 0.0 && j >= 0.0 && i < self.nx as f64 && j < self.ny as f64)
            .then(|| j as usize * self.nx + i as usize)
    }

    /// A lower bound of the distance from `p` to the nearest wall, at most
    /// [`CLEARANCE_CAP`]; 0 off the grid (and for NaN).
    pub fn clearance(&self, p: [f32; 2]) -> f32 {
        self.cell_of(p).map_or(0.0, |c| self.clear[c])
    }

    /// Calls `f` with the index of every wall the segment `from`–`to` may touch: those
    /// [`Self::for_each_near`] gives for its box grown by [`PAD`], less those whose line
    /// has both ends on one side, farther than [`SIDE_EPS`]. A wall may come more than
    /// once.
    pub fn for_each_crossing(&self, from: [f32; 2], to: [f32; 2], mut f: impl FnMut(usize)) {
        let path: Box2 = [
            from[0].min(to[0]) - PAD,
            from[1].min(to[1]) - PAD,
            from[0].max(to[0]) + PAD,
            from[1].max(to[1]) + PAD,
        ];
        let (fx, fy) = (f64::from(from[0]), f64::from(from[1]));
        let (tx, ty) = (f64::from(to[0]), f64::from(to[1]));
        self.for_each_near(&path, |w| {
            let [nx, ny, c] = self.lines[w];
            let (d0, d1) = (nx * fx + ny * fy - c, nx * tx + ny * ty - c);
            if !((d0 > SIDE_EPS && d1 > SIDE_EPS) || (d0 < -SIDE_EPS && d1 < -SIDE_EPS)) {
                f(w);
            }
        });
    }

    /// The walls, in the order given.
    pub fn walls(&self) -> &[Segment] {
        &self.walls
    }

    /// Wall `i`'s bounding box, grown by [`PAD`].
    pub fn wall_box(&self, i: usize) -> &Box2 {
        &self.boxes[i]
    }

    /// Calls `f` with the index of every wall whose grown box overlaps `query` and that
    /// passes through a cell `query` overlaps; every wall with a point inside `query` is
    /// among them. A wall may come more than once (once per such cell).
    pub fn for_each_near(&self, query: &Box2, mut f: impl FnMut(usize)) {
        let cell = |v: f32, o: f64, n: usize| -> Option<usize> {
            let c = (f64::from(v) - o) * self.inv;
            // Cells off the grid clamp to its edge (its walls then fail the box test);
            // truncation is the floor from 1 up.
            if c.is_nan() {
                None
            } else if c < 1.0 {
                Some(0)
            } else {
                Some((c as usize).min(n - 1))
            }
        };
        let (Some(i0), Some(i1), Some(j0), Some(j1)) = (
            cell(query[0], self.origin[0], self.nx),
            cell(query[2], self.origin[0], self.nx),
            cell(query[1], self.origin[1], self.ny),
            cell(query[3], self.origin[1], self.ny),
        ) else {
            return;
        };
        for j in j0..=j1 {
            for i in i0..=i1 {
                let b = j * self.nx + i;
                for &w in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
                    if overlaps(&self.boxes[w as usize], query) {
                        f(w as usize);
                    }
                }
            }
        }
    }
}

/// Each wall's bounding box as the physics holds its ends (f32), grown by [`PAD`].
fn padded_boxes(walls: &[Segment]) -> Vec<Box2> {
    walls
        .iter()
        .map(|s| {
            // The physics holds the ends in f32; box those, grown.
            let (ax, ay, bx, by) = (s.a.x as f32, s.a.y as f32, s.b.x as f32, s.b.y as f32);
            [
                ax.min(bx) - PAD,
                ay.min(by) - PAD,
                ax.max(bx) + PAD,
                ay.max(by) + PAD,
            ]
        })
        .collect()
}

/// The wall's line through its f32 ends as `[nx, ny, c]`, unit normal and offset
/// (`nx x + ny y = c`); zeros for a wall of no length.
fn line_of(s: &Segment) -> [f64; 3] {
    let (ax, ay) = (f64::from(s.a.x as f32), f64::from(s.a.y as f32));
    let (bx, by) = (f64::from(s.b.x as f32), f64::from(s.b.y as f32));
    let len = (bx - ax).hypot(by - ay);
    if len > 0.0 {
        let (nx, ny) = ((ay - by) / len, (bx - ax) / len);
        [nx, ny, nx * ax + ny * ay]
    } else {
        [0.0; 3]
    }
}

/// The grid's cells while it is built: lower corner, cell size, columns and rows.
struct Cells {
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
}

impl Cells {
    /// Per cell, the walls (by index) that cross it grown by [`PAD`].
    fn bucket(&self, walls: &[Segment], boxes: &[Box2]) -> Vec<Vec<u32>> {
        let Self {
            origin,
            cell,
            nx,
            ny,
        } = *self;
        let pad = f64::from(PAD);
        let mut lists = vec![Vec::new(); nx * ny];
        for (w, (s, b)) in walls.iter().zip(boxes).enumerate() {
            let i0 = ((f64::from(b[0]) - origin[0]) / cell).floor() as usize;
            let i1 = (((f64::from(b[2]) - origin[0]) / cell).floor() as usize).min(nx - 1);
            let j0 = ((f64::from(b[1]) - origin[1]) / cell).floor() as usize;
            let j1 = (((f64::from(b[3]) - origin[1]) / cell).floor() as usize).min(ny - 1);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let min = Point::new(
                        origin[0] + i as f64 * cell - pad,
                        origin[1] + j as f64 * cell - pad,
                    );
                    let max = Point::new(min.x + cell + 2.0 * pad, min.y + cell + 2.0 * pad);
                    if crosses(s, min, max) {
                        lists[j * nx + i].push(w as u32);
                    }
                }
            }
        }
        lists
    }

    /// Per cell, a lower bound of the distance from any of its points to any wall, capped
    /// at [`CLEARANCE_CAP`], from the walls `lists` buckets.
    fn clearances(&self, walls: &[Segment], lists: &[Vec<u32>]) -> Vec<f32> {
        let Self {
            origin,
            cell,
            nx,
            ny,
        } = *self;
        // A wall within CLEARANCE_CAP of a cell's centre, plus the half diagonal, passes
        // through a cell within `rings` of it.
        let half_diagonal = cell * std::f64::consts::FRAC_1_SQRT_2;
        let rings = ((CLEARANCE_CAP + half_diagonal) / cell).ceil() as usize + 1;
        let mut clear = vec![CLEARANCE_CAP as f32; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let c = Point::new(
                    origin[0] + (i as f64 + 0.5) * cell,
                    origin[1] + (j as f64 + 0.5) * cell,
                );
                let mut d = CLEARANCE_CAP + half_diagonal;
                for jj in j.saturating_sub(rings)..(j + rings + 1).min(ny) {
                    for ii in i.saturating_sub(rings)..(i + rings + 1).min(nx) {
                        for &w in &lists[jj * nx + ii] {
                            d = d.min(walls[w as usize].distance_to(c));
                        }
                    }
                }
                // Less a margin for the f32 ends and f32 queries.
                let bound = (d - half_diagonal - f64::from(PAD)).clamp(0.0, CLEARANCE_CAP);
                clear[j * nx + i] = bound as f32;
            }
        }
        clear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Segment {
        Segment::new(Point::new(ax, ay), Point::new(bx, by))
    }

    fn near(g: &WallGrid, q: Box2) -> Vec<usize> {
        let mut v = Vec::new();
        g.for_each_near(&q, |w| v.push(w));
        v.sort_unstable();
        v.dedup();
        v
    }

    #[test]
    fn a_diagonal_wall_is_listed_only_in_the_cells_it_crosses() {
        let g = WallGrid::with_cell(&[seg(0.0, 0.0, 10.0, 10.0), seg(0.0, 9.0, 1.0, 9.0)], 1.0);
        // Inside the diagonal's box but 3 m from it: no cell there lists it.
        let off: usize = (0..g.nx * g.ny)
            .filter(|&b| g.items[g.start[b] as usize..g.start[b + 1] as usize].contains(&0))
            .count();
        assert!(off < 40, "{off} cells list the diagonal");
        assert_eq!(near(&g, [6.8, 3.2, 7.2, 3.6]), Vec::<usize>::new());
        assert_eq!(near(&g, [4.9, 4.9, 5.1, 5.1]), vec![0]);
        assert_eq!(near(&g, [0.4, 8.9, 0.6, 9.1]), vec![1]);
        // Touching the end of the short wall, within the pad.
        assert_eq!(near(&g, [1.0005, 8.0, 2.0, 9.0]), vec![1]);
    }

    #[test]
    fn every_wall_with_a_point_in_a_query_box_is_visited() {
        // A fan of walls at many angles and lengths, queried at points along each.
        let walls: Vec<Segment> = (0..40)
            .map(|k| {
                let a = f64::from(k) * 0.37;
                let (x, y) = (3.0 + 0.3 * f64::from(k % 7), 2.0 + 0.2 * f64::from(k % 5));
                let l = 0.1 + 0.4 * f64::from(k % 9);
                seg(x, y, x + l * a.cos(), y + l * a.sin())
            })
            .collect();
        let g = WallGrid::with_cell(&walls, 0.5);
        for (w, s) in walls.iter().enumerate() {
            for t in [0.0, 0.13, 0.5, 0.77, 1.0] {
                let p = Point::new(s.a.x + t * (s.b.x - s.a.x), s.a.y + t * (s.b.y - s.a.y));
                let (x, y) = (p.x as f32, p.y as f32);
                let q = [x, y, x + 1e-6, y + 1e-6];
                assert!(near(&g, q).contains(&w), "wall {w} at t = {t}");
            }
        }
    }

    #[test]
    fn clearance_is_a_lower_bound_and_crossing_keeps_every_wall_a_segment_touches() {
        let walls: Vec<Segment> = (0..30)
            .map(|k| {
                let a = f64::from(k) * 0.61;
                let (x, y) = (1.0 + 0.7 * f64::from(k % 6), 1.0 + 0.9 * f64::from(k % 5));
                let l = 0.05 + 0.3 * f64::from(k % 4);
                seg(x, y, x + l * a.cos(), y + l * a.sin())
            })
            .collect();
        let g = WallGrid::with_cell(&walls, 0.5);
        let mut open = 0;
        for k in 0..4000 {
            let t = f64::from(k);
            let p = Point::new(
                -1.0 + (t * 0.618_034).fract() * 8.0,
                -1.0 + (t * 0.414_214).fract() * 8.0,
            );
            let near = walls
                .iter()
                .map(|w| w.distance_to(p))
                .fold(f64::INFINITY, f64::min);
            let c = f64::from(g.clearance([p.x as f32, p.y as f32]));
            assert!(c <= near, "clearance {c} at {p:?}, wall at {near}");
            assert!(c <= CLEARANCE_CAP);
            open += usize::from(c > 0.2);
            // A short segment from p: every wall it touches is kept.
            let q = Point::new(p.x + 0.3 * (t * 0.7).cos(), p.y + 0.3 * (t * 0.7).sin());
            let path = Segment::new(p, q);
            let mut kept = Vec::new();
            g.for_each_crossing([p.x as f32, p.y as f32], [q.x as f32, q.y as f32], |w| {
                kept.push(w)
            });
            for (w, s) in walls.iter().enumerate() {
                if path.intersects(s) {
                    assert!(kept.contains(&w), "wall {w} dropped for {path:?}");
                }
            }
        }
        assert!(open > 400, "only {open} points in open floor");
    }

    #[test]
    fn boxes_off_the_grid_and_empty_grids_find_nothing() {
        let g = WallGrid::new(&[seg(0.0, 0.0, 1.0, 0.0)]);
        assert!(near(&g, [-50.0, -50.0, -40.0, -40.0]).is_empty());
        assert!(near(&g, [40.0, 40.0, 50.0, 50.0]).is_empty());
        assert!(near(&g, [f32::NAN, 0.0, 1.0, 1.0]).is_empty());
        let e = WallGrid::new(&[]);
        assert!(near(&e, [0.0, 0.0, 1.0, 1.0]).is_empty());
        assert_eq!(g.clearance([100.0, 0.0]), 0.0);
        assert_eq!(g.clearance([f32::NAN, 0.0]), 0.0);
    }
}
