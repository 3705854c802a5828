//! Coverage patches: the floor divided into small squares (default 5 cm), which ones count
//! for coverage and why, and the fast sweep that marks the patches under a robot's body.
//!
//! The paper says a coverage completes "when each patch has been swept at least once by
//! the body of Pebbles (except for patches close to walls)" (section VI-A) and gives no
//! rule for "close". Corners decide the cover time (obstacle avoidance keeps the body out
//! of them), so the rule here is explicit and reported with every cover time. A patch is
//! **coverable** when its centre
//! 1. is in free space (inside the boundary, outside every solid obstacle) — else
//!    [`PatchClass::Blocked`];
//! 2. is at least `coverage.wall_margin` from every wall — else [`PatchClass::Margin`];
//! 3. can be swept by the body from the start poses — else [`PatchClass::Unreachable`]
//!    (only with `coverage.exclude_unreachable`, the default).
//!
//! **Reachability** is a flood fill over body configurations: patch centres × 8 headings
//! (22.5° apart over 180°; the body rectangle is symmetric under a half turn). A
//! configuration is free when the body rectangle there crosses no wall; a centre at least
//! the *circumscribed* radius `√(l² + w²)/2` from every wall is free at every heading
//! and the body can turn on the spot there, one closer than the *inscribed* radius `w/2`
//! is free at none, and in between the rectangle is tested exactly. Neighbouring centres
//! (4-connected, same heading) and neighbouring headings (same centre) are joined when both
//! are free. The fill starts from the listed start poses (or, without any, takes the
//! largest connected region). A patch is then sweepable when its centre lies under the body
//! at some reached configuration — where the body can turn on the spot, under any heading,
//! i.e. within the circumscribed radius. So the body may reach into a corner as far as a
//! rectangle of its size fits, which is what a robot pushed into the corner would sweep.

use ant_core::CoreError;
use ant_core::coverage::Coverage;
use serde::Serialize;

use crate::geometry::{OrientedRect, Point, Pose};
use crate::robot::Body;
use crate::schema::CoverageSpec;
use crate::terrain::Terrain;

/// Headings of the reachability fill over a half turn (the body is symmetric under a half
/// turn): 22.5° apart, which includes the axis-aligned headings that fit square corners.
/// Between two neighbouring headings a corner of the 0.41 × 0.30 m body strays at most
/// 5 mm from the straight chord, so testing only the end configurations is safe to that.
pub const REACH_HEADINGS: usize = 8;

/// The configuration mask with every heading free (one bit per heading, in a `u8`).
const ALL_HEADINGS: u8 = u8::MAX >> (8 - REACH_HEADINGS);

/// Why a patch does or does not count for coverage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum PatchClass {
    /// Counts for coverage.
    Coverable,
    /// Centre outside the terrain or inside a solid obstacle.
    Blocked,
    /// Centre closer than the wall margin to a wall.
    Margin,
    /// No reachable body configuration covers the centre.
    Unreachable,
}

/// How many patches fall in each class: the rule every cover time is reported with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PatchCounts {
    /// All patches of the grid (the bounding box of the terrain).
    pub total: usize,
    /// Patches that count for coverage.
    pub coverable: usize,
    /// Outside the terrain or inside obstacles.
    pub blocked: usize,
    /// Excluded by the wall margin.
    pub margin: usize,
    /// Excluded as not sweepable by the body.
    pub unreachable: usize,
}

/// The patch grid of a world and its coverage rule.
#[derive(Debug, Clone)]
pub struct PatchGrid {
    origin: Point,
    size: f64,
    inv: f64,
    nx: usize,
    ny: usize,
    class: Vec<PatchClass>,
    coverable: Vec<bool>,
    /// Bit `k` set: the body at this centre with heading `k·180°/8` was reached.
    reach: Vec<u8>,
    reachable_cells: Vec<u32>,
    counts: PatchCounts,
    wall_margin: f64,
    exclude_unreachable: bool,
    body: Body,
}

/// Walls bucketed in square cells (compressed rows), so that a distance or overlap query
/// looks only at the walls near a point.
struct WallBuckets {
    origin: Point,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl WallBuckets {
    fn new(terrain: &Terrain, cell: f64) -> Self {
        let b = terrain.bounds();
        let origin = Point::new(b.min.x - cell, b.min.y - cell);
        let nx = ((b.width() + 2.0 * cell) / cell).ceil().max(1.0) as usize;
        let ny = ((b.height() + 2.0 * cell) / cell).ceil().max(1.0) as usize;
        let range = |lo: f64, hi: f64, o: f64, n: usize| {
            let a = (((lo - o) / cell).floor().max(0.0) as usize).min(n - 1);
            let z = (((hi - o) / cell).floor().max(0.0) as usize).min(n - 1);
            a..=z
        };
        let mut lists = vec![Vec::new(); nx * ny];
        for (w, s) in terrain.walls().iter().enumerate() {
            for j in range(s.a.y.min(s.b.y), s.a.y.max(s.b.y), origin.y, ny) {
                for i in range(s.a.x.min(s.b.x), s.a.x.max(s.b.x), origin.x, nx) {
                    lists[j * nx + i].push(w as u32);
                }
            }
        }
        let mut start = Vec::with_capacity(lists.len() + 1);
        let mut items = Vec::new();
        for l in &lists {
            start.push(items.len() as u32);
            items.extend_from_slice(l);
        }
        start.push(items.len() as u32);
        Self {
            origin,
            cell,
            nx,
            ny,
            start,
            items,
        }
    }

    /// Calls `f` with the index of every wall in the buckets within one bucket of `p`
    /// (a wall may come more than once). Every wall within `cell` of `p` is among them.
    fn near(&self, p: Point, mut f: impl FnMut(usize)) {
        let ci = ((p.x - self.origin.x) / self.cell).floor() as i64;
        let cj = ((p.y - self.origin.y) / self.cell).floor() as i64;
        for j in (cj - 1).max(0)..=(cj + 1).min(self.ny as i64 - 1) {
            for i in (ci - 1).max(0)..=(ci + 1).min(self.nx as i64 - 1) {
                let b = j as usize * self.nx + i as usize;
                for &w in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
                    f(w as usize);
                }
            }
        }
    }
}

impl PatchGrid {
    /// The patch grid of `terrain` under `rule`, for a body of the given size starting at
    /// `starts`. The caller has validated `rule` (patch > 0, margin ≥ 0, a bounded number
    /// of patches).
    pub fn new(terrain: &Terrain, rule: &CoverageSpec, body: Body, starts: &[Pose]) -> Self {
        let b = terrain.bounds();
        let size = rule.patch;
        let nx = ((b.width() / size).ceil() as usize).max(1);
        let ny = ((b.height() / size).ceil() as usize).max(1);
        let n = nx * ny;
        let mut grid = Self {
            origin: b.min,
            size,
            inv: 1.0 / size,
            nx,
            ny,
            class: vec![PatchClass::Blocked; n],
            coverable: vec![false; n],
            reach: vec![0; n],
            reachable_cells: Vec::new(),
            counts: PatchCounts::default(),
            wall_margin: rule.wall_margin,
            exclude_unreachable: rule.exclude_unreachable,
            body,
        };
        let free = grid.free_cells(terrain);
        let r_out = body.half_length.hypot(body.half_width);
        let cap = rule.wall_margin.max(2.0 * r_out) + 2.0 * size;
        let buckets = WallBuckets::new(terrain, cap);
        let clearance = grid.clearances(terrain, &buckets, cap);
        let mask = grid.reach_mask(terrain, &buckets, &free, &clearance);
        grid.flood(&mask, starts);
        let swept = grid.sweepable(&clearance, r_out);
        grid.classify(&free, &clearance, &swept);
        grid.reachable_cells = (0..n)
            .filter(|&p| grid.reach[p] != 0)
            .map(|p| p as u32)
            .collect();
        grid
    }

    /// Each patch centre's distance to the nearest wall, capped at `cap`.
    fn clearances(&self, terrain: &Terrain, buckets: &WallBuckets, cap: f64) -> Vec<f64> {
        (0..self.nx * self.ny)
            .map(|p| {
                let c = self.centre(p);
                let mut d = cap;
                buckets.near(c, |w| d = d.min(terrain.walls()[w].distance_to(c)));
                d
            })
            .collect()
    }

    /// Per patch, the headings (bit `k` for [`heading`]`(k)`) at which the body centred
    /// there is clear of every wall; none outside free space.
    fn reach_mask(
        &self,
        terrain: &Terrain,
        buckets: &WallBuckets,
        free: &[bool],
        clearance: &[f64],
    ) -> Vec<u8> {
        let body = self.body;
        let r_out = body.half_length.hypot(body.half_width);
        let r_in = body.half_width.min(body.half_length);
        (0..self.nx * self.ny)
            .map(|p| {
                if !free[p] || clearance[p] < r_in {
                    0
                } else if clearance[p] >= r_out {
                    ALL_HEADINGS
                } else {
                    let c = self.centre(p);
                    (0..REACH_HEADINGS).fold(0u8, |m, k| {
                        let rect = OrientedRect::new(
                            Pose::new(c.x, c.y, heading(k)),
                            body.half_length,
                            body.half_width,
                        );
                        let mut hit = false;
                        buckets.near(c, |w| {
                            hit = hit || rect.intersects_segment(&terrain.walls()[w])
                        });
                        if hit { m } else { m | (1 << k) }
                    })
                }
            })
            .collect()
    }

    /// Classifies every patch (blocked, in the wall margin, unreachable by the body's
    /// sweep when the rule excludes those, else coverable) and counts each class.
    fn classify(&mut self, free: &[bool], clearance: &[f64], swept: &[bool]) {
        let n = self.nx * self.ny;
        let mut counts = PatchCounts {
            total: n,
            ..PatchCounts::default()
        };
        for p in 0..n {
            let class = if !free[p] {
                PatchClass::Blocked
            } else if clearance[p] < self.wall_margin {
                PatchClass::Margin
            } else if self.exclude_unreachable && !swept[p] {
                PatchClass::Unreachable
            } else {
                PatchClass::Coverable
            };
            match class {
                PatchClass::Coverable => counts.coverable += 1,
                PatchClass::Blocked => counts.blocked += 1,
                PatchClass::Margin => counts.margin += 1,
                PatchClass::Unreachable => counts.unreachable += 1,
            }
            self.class[p] = class;
            self.coverable[p] = class == PatchClass::Coverable;
        }
        self.counts = counts;
    }

    /// Which centres are in free space, by a scanline fill of each polygon (the same
    /// half-open crossing rule as [`crate::geometry::polygon_contains`]).
    fn free_cells(&self, terrain: &Terrain) -> Vec<bool> {
        let mut inside = vec![false; self.nx * self.ny];
        self.fill(terrain.boundary(), &mut inside, true);
        for o in terrain.obstacles() {
            self.fill(o, &mut inside, false);
        }
        inside
    }

    fn fill(&self, poly: &[Point], cells: &mut [bool], value: bool) {
        let mut xs = Vec::new();
        for j in 0..self.ny {
            let y = self.origin.y + (j as f64 + 0.5) * self.size;
            xs.clear();
            let mut k = poly.len() - 1;
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[k]);
                if (a.y > y) != (b.y > y) {
                    xs.push((b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x);
                }
                k = i;
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                // Centres with pair[0] <= x < pair[1].
                let lo = ((pair[0] - self.origin.x) * self.inv - 0.5).ceil().max(0.0) as usize;
                let hi = ((pair[1] - self.origin.x) * self.inv - 0.5).ceil().max(0.0) as usize;
                let row = &mut cells[j * self.nx..(j + 1) * self.nx];
                for c in row.iter_mut().take(hi.min(self.nx)).skip(lo) {
                    *c = value;
                }
            }
        }
    }

    /// Flood fill over (centre, heading) configurations; fills `self.reach`.
    fn flood(&mut self, mask: &[u8], starts: &[Pose]) {
        let mut queue: Vec<u32> = Vec::new();
        if starts.is_empty() {
            // The largest connected region, by configurations; ties go to the first found.
            let mut best: Option<(usize, u32)> = None;
            let mut seen = vec![0u8; mask.len()];
            for p in 0..mask.len() {
                for k in 0..REACH_HEADINGS {
                    if mask[p] & !seen[p] & (1 << k) != 0 {
                        let seed = (p * REACH_HEADINGS + k) as u32;
                        let size = self.fill_from(mask, &mut seen, &mut queue, &[seed]);
                        if best.is_none_or(|(s, _)| size > s) {
                            best = Some((size, seed));
                        }
                    }
                }
            }
            if let Some((_, seed)) = best {
                let mut reach = vec![0u8; mask.len()];
                self.fill_from(mask, &mut reach, &mut queue, &[seed]);
                self.reach = reach;
            }
            return;
        }
        let mut seeds = Vec::new();
        for s in starts {
            let Some(p) = self.index(Point::new(s.x, s.y)) else {
                continue;
            };
            let (pi, pj) = ((p % self.nx) as i64, (p / self.nx) as i64);
            // The start centre's own configurations, else its neighbours': the start pose
            // itself is clear of walls, but it lies between grid centres and headings.
            for ring in 0..=2i64 {
                for dj in -ring..=ring {
                    for di in -ring..=ring {
                        if di.abs().max(dj.abs()) != ring {
                            continue;
                        }
                        let (i, j) = (pi + di, pj + dj);
                        if i < 0 || j < 0 || i >= self.nx as i64 || j >= self.ny as i64 {
                            continue;
                        }
                        let q = j as usize * self.nx + i as usize;
                        for k in 0..REACH_HEADINGS {
                            if mask[q] & (1 << k) != 0 {
                                seeds.push((q * REACH_HEADINGS + k) as u32);
                            }
                        }
                    }
                }
                if !seeds.is_empty() {
                    break;
                }
            }
        }
        let mut reach = vec![0u8; mask.len()];
        self.fill_from(mask, &mut reach, &mut queue, &seeds);
        self.reach = reach;
    }

    /// Breadth-first fill from `seeds` over free configurations not yet in `seen`; returns
    /// how many it added.
    fn fill_from(
        &self,
        mask: &[u8],
        seen: &mut [u8],
        queue: &mut Vec<u32>,
        seeds: &[u32],
    ) -> usize {
        queue.clear();
        for &s in seeds {
            let (p, k) = (s as usize / REACH_HEADINGS, s as usize % REACH_HEADINGS);
            if mask[p] & !seen[p] & (1 << k) != 0 {
                seen[p] |= 1 << k;
                queue.push(s);
            }
        }
        let mut head = 0;
        while head < queue.len() {
            let s = queue[head] as usize;
            head += 1;
            let (p, k) = (s / REACH_HEADINGS, s % REACH_HEADINGS);
            let (i, j) = (p % self.nx, p / self.nx);
            let mut visit = |q: usize, kk: usize, queue: &mut Vec<u32>| {
                let bit = 1u8 << kk;
                if mask[q] & !seen[q] & bit != 0 {
                    seen[q] |= bit;
                    queue.push((q * REACH_HEADINGS + kk) as u32);
                }
            };
            if i > 0 {
                visit(p - 1, k, queue);
            }
            if i + 1 < self.nx {
                visit(p + 1, k, queue);
            }
            if j > 0 {
                visit(p - self.nx, k, queue);
            }
            if j + 1 < self.ny {
                visit(p + self.nx, k, queue);
            }
            visit(p, (k + 1) % REACH_HEADINGS, queue);
            visit(p, (k + REACH_HEADINGS - 1) % REACH_HEADINGS, queue);
        }
        queue.len()
    }

    /// Which centres lie under the body at some reached configuration.
    fn sweepable(&self, clearance: &[f64], r_out: f64) -> Vec<bool> {
        let n = self.nx * self.ny;
        let mut swept = vec![false; n];
        // Offsets of the centres within the circumscribed radius.
        let m = (r_out * self.inv).ceil() as i64;
        let disc: Vec<(i64, i64)> = (-m..=m)
            .flat_map(|dj| (-m..=m).map(move |di| (di, dj)))
            .filter(|&(di, dj)| ((di * di + dj * dj) as f64).sqrt() * self.size <= r_out)
            .collect();
        let deep = 2.0 * r_out + self.size;
        for p in 0..n {
            let bits = self.reach[p];
            if bits == 0 {
                continue;
            }
            swept[p] = true;
            if clearance[p] >= deep {
                // Every centre within r_out of here is itself reached (see module docs).
                continue;
            }
            let c = self.centre(p);
            if clearance[p] >= r_out {
                let (i, j) = ((p % self.nx) as i64, (p / self.nx) as i64);
                for &(di, dj) in &disc {
                    let (a, b) = (i + di, j + dj);
                    if a >= 0 && b >= 0 && (a as usize) < self.nx && (b as usize) < self.ny {
                        swept[b as usize * self.nx + a as usize] = true;
                    }
                }
            } else {
                for k in 0..REACH_HEADINGS {
                    if bits & (1 << k) != 0 {
                        let pose = Pose::new(c.x, c.y, heading(k));
                        self.for_each_under(
                            &pose,
                            self.body.half_length,
                            self.body.half_width,
                            |q| {
                                swept[q] = true;
                            },
                        );
                    }
                }
            }
        }
        swept
    }

    /// Number of patch columns.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of patch rows.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Number of patches (`nx · ny`); patch `p` is column `p % nx`, row `p / nx`.
    pub fn len(&self) -> usize {
        self.class.len()
    }

    /// Whether the grid has no patches (never, for a validated world).
    pub fn is_empty(&self) -> bool {
        self.class.is_empty()
    }

    /// Side of a patch, metres.
    pub fn patch_size(&self) -> f64 {
        self.size
    }

    /// The lower-left corner of patch 0.
    pub fn origin(&self) -> Point {
        self.origin
    }

    /// The wall margin of the rule, metres.
    pub fn wall_margin(&self) -> f64 {
        self.wall_margin
    }

    /// Whether unreachable patches are excluded.
    pub fn excludes_unreachable(&self) -> bool {
        self.exclude_unreachable
    }

    /// The centre of patch `p`.
    pub fn centre(&self, p: usize) -> Point {
        Point::new(
            self.origin.x + ((p % self.nx) as f64 + 0.5) * self.size,
            self.origin.y + ((p / self.nx) as f64 + 0.5) * self.size,
        )
    }

    /// The patch holding `p`, if inside the grid.
    pub fn index(&self, p: Point) -> Option<usize> {
        let i = ((p.x - self.origin.x) * self.inv).floor();
        let j = ((p.y - self.origin.y) * self.inv).floor();
        if i >= 0.0 && j >= 0.0 && i < self.nx as f64 && j < self.ny as f64 {
            Some(j as usize * self.nx + i as usize)
        } else {
            None
        }
    }

    /// Why patch `p` does or does not count.
    pub fn class(&self, p: usize) -> PatchClass {
        self.class[p]
    }

    /// Per patch: whether it counts for coverage.
    pub fn coverable(&self) -> &[bool] {
        &self.coverable
    }

    /// How many patches fall in each class.
    pub fn counts(&self) -> PatchCounts {
        self.counts
    }

    /// Fresh coverage bookkeeping over these patches.
    pub fn coverage(&self) -> Result<Coverage, CoreError> {
        Coverage::new(self.coverable.clone())
    }

    /// The rule in words, to print next to a cover time.
    pub fn rule(&self) -> String {
        let c = self.counts;
        let mut s = format!(
            "{:.0} cm patches: {} coverable of {} in the terrain; excluded: {} with the centre \
             within {:.2} m of a wall",
            self.size * 100.0,
            c.coverable,
            c.total - c.blocked,
            c.margin,
            self.wall_margin
        );
        if self.exclude_unreachable {
            s.push_str(&format!(
                ", {} the {} × {} m body cannot sweep from the start poses",
                c.unreachable,
                2.0 * self.body.half_length,
                2.0 * self.body.half_width
            ));
        }
        s
    }

    /// Reached configurations: bit `k` of `reach[p]` means the body fits at the centre of
    /// patch `p` with heading `k · 180° / REACH_HEADINGS` and can get there from a start.
    pub fn reach(&self) -> &[u8] {
        &self.reach
    }

    /// Patches with at least one reached configuration (where random robots may start).
    pub fn reachable_cells(&self) -> &[u32] {
        &self.reachable_cells
    }

    /// Calls `f` with every patch whose centre lies inside (or on) the rectangle of
    /// half-extents `half_length` × `half_width` centred at `body`, row by row. Works in
    /// patch units, where each row's column interval is a linear function of the row, so a
    /// row costs a few multiply-adds and two integer roundings; never allocates. A body
    /// partly or wholly off the grid visits only the patches on it; a NaN pose visits none.
    #[inline]
    pub fn for_each_under(
        &self,
        body: &Pose,
        half_length: f64,
        half_width: f64,
        mut f: impl FnMut(usize),
    ) {
        let Some(frame) = BodyFrame::new(self, body, half_length, half_width) else {
            return;
        };
        let (j0, j1) = frame.rows(self.ny);
        for j in j0..j1 {
            let (i0, i1) = frame.columns(j, self.nx);
            let row = j as usize * self.nx;
            for i in i0..i1 {
                f(row + i as usize);
            }
        }
    }

    /// Calls `f` with every patch under the body at `current` that was not under it at
    /// `previous` (see [`Self::for_each_under`]): the patches the body has just moved
    /// onto. A robot moves about 1 cm per physics step over 5 cm patches, so this is a few
    /// patches a step instead of the 50 under the body, and each row costs two interval
    /// computations. Patches within 1 nm of the old rectangle's edge count as new, so
    /// rounding can repeat a visit but never skip one; a NaN `previous` makes every patch
    /// under `current` new.
    #[inline]
    pub fn for_each_entered(
        &self,
        previous: &Pose,
        current: &Pose,
        half_length: f64,
        half_width: f64,
        mut f: impl FnMut(usize),
    ) {
        let Some(now) = BodyFrame::new(self, current, half_length, half_width) else {
            return;
        };
        let before = BodyFrame::new(
            self,
            previous,
            half_length - ENTERED_SLACK,
            half_width - ENTERED_SLACK,
        );
        let (j0, j1) = now.rows(self.ny);
        for j in j0..j1 {
            let (i0, i1) = now.columns(j, self.nx);
            let row = j as usize * self.nx;
            let (q0, q1) = match &before {
                Some(b) if b.covers_row(j) => b.columns(j, self.nx),
                _ => (i1, i1),
            };
            // The row's new columns: left of the old interval, then right of it.
            let (left, right) = if q0 >= q1 {
                (i1, i1)
            } else {
                (q0.min(i1), q1.max(i0))
            };
            for i in (i0..left).chain(right..i1) {
                f(row + i as usize);
            }
        }
    }

    /// Replaces `out` with the patches under the body (see [`Self::for_each_under`]);
    /// reuses `out`'s allocation.
    pub fn patches_under(
        &self,
        body: &Pose,
        half_length: f64,
        half_width: f64,
        out: &mut Vec<u32>,
    ) {
        out.clear();
        self.for_each_under(body, half_length, half_width, |p| out.push(p as u32));
    }

    /// Records a visit at `time` of every patch under the body; returns how many coverages
    /// completed during this sweep (0 almost always; more than 1 only for a tiny terrain).
    #[inline]
    pub fn sweep(
        &self,
        body: &Pose,
        half_length: f64,
        half_width: f64,
        time: f64,
        coverage: &mut Coverage,
    ) -> u32 {
        let mut completed = 0;
        self.for_each_under(body, half_length, half_width, |p| {
            completed += u32::from(coverage.visit(p, time));
        });
        completed
    }

    /// Records a visit at `time` of every patch the body has moved onto since `previous`
    /// (see [`Self::for_each_entered`]); returns how many coverages completed. A patch then
    /// counts as visited when the body arrives on it, not on every step it stays under the
    /// body: the cover times are the same, idleness is measured from arrival, and visit
    /// counts count passes. One subtlety: the patches under a body when a coverage
    /// completes count for the next coverage only when entered again; call
    /// [`Self::sweep`] for every robot on the step after a completion to count them, as
    /// the paper's "swept ... after the previous coverage was completed" asks.
    #[inline]
    pub fn sweep_entered(
        &self,
        previous: &Pose,
        current: &Pose,
        half_length: f64,
        half_width: f64,
        time: f64,
        coverage: &mut Coverage,
    ) -> u32 {
        let mut completed = 0;
        self.for_each_entered(previous, current, half_length, half_width, |p| {
            completed += u32::from(coverage.visit(p, time));
        });
        completed
    }
}

/// A body rectangle in patch units (the centre of patch `(i, j)` is at `(i, j)`): row `j`
/// holds the centres with `du = i − px` in `k1·dv ± e1` and in `k2·dv ± e2`, where
/// `dv = j − py` — the two slabs `|c·du + s·dv| ≤ l` and `|−s·du + c·dv| ≤ w` solved for
/// `du`.
struct BodyFrame {
    px: f64,
    py: f64,
    k1: f64,
    e1: f64,
    k2: f64,
    e2: f64,
    /// Half the rectangle's extent across rows.
    ext: f64,
}

impl BodyFrame {
    /// The frame of a body at `pose`, or `None` for a non-finite pose.
    #[inline(always)]
    fn new(grid: &PatchGrid, pose: &Pose, half_length: f64, half_width: f64) -> Option<Self> {
        let (s, c) = pose.heading.sin_cos();
        let px = (pose.x - grid.origin.x) * grid.inv - 0.5;
        let py = (pose.y - grid.origin.y) * grid.inv - 0.5;
        let (l, w) = (half_length * grid.inv, half_width * grid.inv);
        // A heading exactly along an axis leaves one slab without a column bound.
        let (k1, e1) = if c != 0.0 {
            (-s / c, l / c.abs())
        } else {
            (0.0, f64::INFINITY)
        };
        let (k2, e2) = if s != 0.0 {
            (c / s, w / s.abs())
        } else {
            (0.0, f64::INFINITY)
        };
        let ext = s.abs() * l + c.abs() * w;
        (px.is_finite() && py.is_finite() && ext.is_finite()).then_some(Self {
            px,
            py,
            k1,
            e1,
            k2,
            e2,
            ext,
        })
    }

    /// The rows `j0..j1` the rectangle spans, clipped to `0..ny`.
    #[inline(always)]
    fn rows(&self, ny: usize) -> (i64, i64) {
        let j0 = ceil_i(self.py - self.ext).max(0);
        let j1 = (floor_i(self.py + self.ext) + 1).min(ny as i64);
        (j0, j1.max(j0))
    }

    /// Whether row `j` is within the rectangle's extent across rows.
    #[inline(always)]
    fn covers_row(&self, j: i64) -> bool {
        (j as f64 - self.py).abs() <= self.ext
    }

    /// The columns `i0..i1` of row `j` inside the rectangle, clipped to `0..nx`
    /// (`i0 >= i1` when none).
    #[inline(always)]
    fn columns(&self, j: i64, nx: usize) -> (i64, i64) {
        let dv = j as f64 - self.py;
        let (m1, m2) = (self.k1 * dv, self.k2 * dv);
        let lo = max(m1 - self.e1, m2 - self.e2);
        let hi = min(m1 + self.e1, m2 + self.e2);
        let i0 = ceil_i(self.px + lo).max(0);
        let i1 = (floor_i(self.px + hi) + 1).min(nx as i64);
        (i0, i1.max(i0))
    }
}

/// `max` without NaN handling (the frames are finite; infinities compare fine).
#[inline(always)]
fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// `min` without NaN handling.
#[inline(always)]
fn min(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// How far inside the previous body rectangle a patch centre must lie to count as already
/// under it, metres (see [`PatchGrid::for_each_entered`]).
const ENTERED_SLACK: f64 = 1e-9;

/// `⌈v⌉` as an integer without a libm call (x86-64's baseline has no rounding
/// instruction); NaN gives 0 and huge values saturate far outside any grid.
#[inline(always)]
fn ceil_i(v: f64) -> i64 {
    let v = min(max(v, -1e15), 1e15);
    let t = v as i64;
    t + i64::from((t as f64) < v)
}

/// `⌊v⌋` as an integer; see [`ceil_i`].
#[inline(always)]
fn floor_i(v: f64) -> i64 {
    let v = min(max(v, -1e15), 1e15);
    let t = v as i64;
    t - i64::from((t as f64) > v)
}

/// Heading `k` of the reachability fill, radians.
fn heading(k: usize) -> f64 {
    k as f64 * std::f64::consts::PI / REACH_HEADINGS as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{self, World};
    use ant_core::rng::{self, Purpose};

    fn arena(margin: f64) -> World {
        let text = format!(
            "schema = 1\nname = \"a\"\n[boundary]\nkind = \"rectangle\"\nmin = [0, 0]\n\
             width = 2.0\nheight = 2.5\n[[robots]]\nx = 0.35\ny = 0.35\nheading = 45\n\
             [coverage]\nwall_margin = {margin}\n"
        );
        world::parse(&text, "arena.toml").unwrap()
    }

    #[test]
    fn arena_counts_by_hand() {
        // 40 × 50 patches of 5 cm, centres at 0.025 + 0.05 k.
        // Margin 0.30: centres 0.325..=1.675 in x (28) and 0.325..=2.175 in y (38).
        let c = arena(0.30).patches().counts();
        assert_eq!(c.total, 2000);
        assert_eq!(
            (c.coverable, c.margin, c.unreachable, c.blocked),
            (28 * 38, 2000 - 28 * 38, 0, 0)
        );
        // Margin 0.10: 0.125..=1.875 (36) × 0.125..=2.375 (46); the body pushed into a
        // corner still reaches every one of them.
        let c = arena(0.10).patches().counts();
        assert_eq!(
            (c.coverable, c.margin, c.unreachable),
            (36 * 46, 2000 - 36 * 46, 0)
        );
        // The default margin is the documented one.
        assert_eq!(crate::schema::DEFAULT_WALL_MARGIN, 0.30);
    }

    #[test]
    fn unreachable_pocket_is_excluded() {
        // A 1 m closet on the right behind a wall with a door of `door` metres.
        let room = |door: f64| {
            let text = format!(
                "schema = 1\nname = \"closet\"\n[boundary]\nkind = \"rectangle\"\nmin = [0, 0]\n\
                 width = 3.0\nheight = 2.0\n[[walls]]\nkind = \"polyline\"\n\
                 points = [[2.0, 0.0], [2.0, {}]]\n[[walls]]\nkind = \"segment\"\n\
                 a = [2.0, {}]\nb = [2.0, 2.0]\n[[robots]]\nx = 0.5\ny = 1.0\n\
                 [coverage]\nwall_margin = 0.1\n",
                1.0 - door / 2.0,
                1.0 + door / 2.0
            );
            world::parse(&text, "closet.toml").unwrap()
        };
        let narrow = room(0.2);
        let g = narrow.patches();
        let inside_closet = |p: usize| g.centre(p).x > 2.1 && g.class(p) != PatchClass::Margin;
        let closet: Vec<usize> = (0..g.len()).filter(|&p| inside_closet(p)).collect();
        assert!(closet.len() > 200);
        assert!(
            closet
                .iter()
                .all(|&p| g.class(p) == PatchClass::Unreachable)
        );
        assert!(g.counts().unreachable >= closet.len());
        // Through a 0.8 m door the body gets in and the closet counts.
        let wide = room(0.8);
        let g = wide.patches();
        assert!(closet.iter().all(|&p| g.class(p) == PatchClass::Coverable));
        assert_eq!(g.counts().unreachable, 0);
    }

    #[test]
    fn without_listed_robots_the_largest_region_counts() {
        let text = "schema = 1\nname = \"two\"\n[boundary]\nkind = \"rectangle\"\nmin = [0, 0]\n\
                    width = 3.0\nheight = 2.0\n[[walls]]\nkind = \"segment\"\na = [2.0, 0.0]\n\
                    b = [2.0, 2.0]\n[random_robots]\ncount = 3\n[coverage]\nwall_margin = 0.1\n";
        let w = world::parse(text, "two.toml").unwrap();
        let g = w.patches();
        for p in 0..g.len() {
            if g.class(p) == PatchClass::Coverable {
                assert!(g.centre(p).x < 2.0);
            }
        }
        assert!(g.counts().unreachable > 0);
        for pose in w.start_poses(7).unwrap() {
            assert!(pose.x < 2.0 - 0.15, "{pose:?}");
        }
        // Same seed, same poses; another seed, other poses.
        assert_eq!(w.start_poses(7).unwrap(), w.start_poses(7).unwrap());
        assert_ne!(w.start_poses(7).unwrap(), w.start_poses(8).unwrap());
    }

    #[test]
    fn sweep_visits_exactly_the_patches_under_the_body() {
        let w = arena(0.0);
        let g = w.patches();
        let mut rng = rng::stream(42, Purpose::User);
        let mut under = Vec::new();
        for _ in 0..500 {
            let pose = Pose::new(
                -0.3 + 2.6 * rng::unit(&mut rng),
                -0.3 + 3.1 * rng::unit(&mut rng),
                std::f64::consts::TAU * rng::unit(&mut rng),
            );
            let (l, wd) = (
                0.1 + 0.3 * rng::unit(&mut rng),
                0.05 + 0.2 * rng::unit(&mut rng),
            );
            g.patches_under(&pose, l, wd, &mut under);
            let mut sorted = under.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), under.len(), "no patch twice");
            let inner = OrientedRect::new(pose, l - 1e-9, wd - 1e-9);
            let outer = OrientedRect::new(pose, l + 1e-9, wd + 1e-9);
            for p in 0..g.len() {
                let c = g.centre(p);
                let listed = sorted.binary_search(&(p as u32)).is_ok();
                if inner.contains(c) {
                    assert!(listed, "{pose:?} misses patch {p} at {c:?}");
                }
                if listed {
                    assert!(outer.contains(c), "{pose:?} lists patch {p} at {c:?}");
                }
            }
        }
    }

    #[test]
    fn sweep_records_one_visit_per_patch_under_the_body() {
        let w = arena(0.30);
        let g = w.patches();
        let mut cov = g.coverage().unwrap();
        let body = w.body();
        let pose = Pose::new(1.0, 1.25, 0.0);
        assert_eq!(
            g.sweep(&pose, body.half_length, body.half_width, 1.0, &mut cov),
            0
        );
        // 0.41 × 0.30 m centred on a patch corner: 8 columns (centres within ±0.205) ×
        // 6 rows (within ±0.15).
        assert_eq!(
            cov.visits().iter().map(|&v| v as usize).sum::<usize>(),
            8 * 6
        );
        assert!((cov.covered_fraction() - 48.0 / 1064.0).abs() < 1e-12);
        // Off the grid or NaN: nothing, and no panic.
        let mut out = vec![7];
        g.patches_under(&Pose::new(-5.0, -5.0, 0.3), 0.2, 0.15, &mut out);
        assert!(out.is_empty());
        g.patches_under(&Pose::new(f64::NAN, 1.0, 0.3), 0.2, 0.15, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn entered_patches_are_those_under_the_new_pose_only() {
        let w = arena(0.0);
        let g = w.patches();
        let b = w.body();
        let mut rng = rng::stream(9, Purpose::User);
        let mut pose = Pose::new(1.0, 1.2, 0.3);
        let (mut under, mut before, mut entered) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..2000 {
            let next = Pose::new(
                (pose.x + 0.01 * pose.heading.cos()).clamp(0.3, 1.7),
                (pose.y + 0.01 * pose.heading.sin()).clamp(0.3, 2.2),
                pose.heading + 0.2 * (rng::unit(&mut rng) - 0.5),
            );
            g.patches_under(&pose, b.half_length, b.half_width, &mut before);
            g.patches_under(&next, b.half_length, b.half_width, &mut under);
            entered.clear();
            g.for_each_entered(&pose, &next, b.half_length, b.half_width, |p| {
                entered.push(p as u32)
            });
            let expected: Vec<u32> = under
                .iter()
                .copied()
                .filter(|p| !before.contains(p))
                .collect();
            // Same set, up to patches on the old rectangle's very edge (counted as new).
            assert!(
                expected.iter().all(|p| entered.contains(p)),
                "{pose:?} -> {next:?}"
            );
            assert!(entered.iter().all(|p| under.contains(p)));
            assert!(entered.len() <= expected.len() + 2);
            pose = next;
        }
    }

    #[test]
    fn sweeping_entered_patches_gives_the_same_cover_time() {
        let w = arena(0.30);
        let g = w.patches();
        let b = w.body();
        let (mut full, mut entered) = (g.coverage().unwrap(), g.coverage().unwrap());
        let mut t = 0.0;
        let mut prev: Option<Pose> = None;
        let mut y = 0.3;
        while y < 2.3 {
            let mut x = 0.3;
            while x < 1.75 {
                t += 0.05;
                let pose = Pose::new(x, y, 0.0);
                g.sweep(&pose, b.half_length, b.half_width, t, &mut full);
                match prev {
                    None => g.sweep(&pose, b.half_length, b.half_width, t, &mut entered),
                    Some(p) => {
                        g.sweep_entered(&p, &pose, b.half_length, b.half_width, t, &mut entered)
                    }
                };
                prev = Some(pose);
                x += 0.01;
            }
            y += 0.25;
        }
        assert_eq!(full.completion_times(), entered.completion_times());
        assert_eq!(full.completed(), 1);
        // Far fewer visits: one per pass instead of one per step.
        let visits = |c: &Coverage| c.visits().iter().map(|&v| u64::from(v)).sum::<u64>();
        assert!(visits(&entered) * 5 < visits(&full));
    }

    #[test]
    fn a_full_sweep_completes_a_coverage() {
        let w = arena(0.30);
        let g = w.patches();
        let mut cov = g.coverage().unwrap();
        let b = w.body();
        let mut t = 0.0;
        let mut done = 0;
        // Lawnmower rows 0.25 m apart, 1 cm steps.
        let mut y = 0.3;
        while y < 2.3 {
            let mut x = 0.3;
            while x < 1.75 {
                t += 0.05;
                done += g.sweep(
                    &Pose::new(x, y, 0.0),
                    b.half_length,
                    b.half_width,
                    t,
                    &mut cov,
                );
                x += 0.01;
            }
            y += 0.25;
        }
        assert_eq!(done, 1);
        assert_eq!(cov.completed(), 1);
    }
}
