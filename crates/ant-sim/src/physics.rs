//! The rigid-body world: fixed walls and the robots' bodies, stepped by rapier2d.
//!
//! This is the only file that imports rapier2d; everything outside it speaks
//! [`geometry`](crate::geometry) in `f64` and converts here. Why these choices:
//!
//! - **Dynamic bodies driven by velocity.** Each step the body's velocity is set from its
//!   tracks: forward speed along its heading plus a turn rate, so the tracks never slide
//!   sideways. A kinematic body would pass through walls; a dynamic one is stopped by the
//!   contact solver, and two robots shove each other.
//! - **Rounded footprint.** A sharp rectangle pushed flat into a wall gets its commanded
//!   turn cancelled by the two face contacts; a `round_cuboid` with the body's corner
//!   radius lets the solver push the body off the wall as it turns.
//! - **Walls are standalone segment colliders**, so the broad phase only pairs a robot with
//!   the walls near it.
//! - **Rays only on request.** The infrared rangers are ray casts that exclude the robot's
//!   own body; the runner casts them at control ticks only.
//! - **Rays against a wall grid, not the BVH.** A ray is tested only against the walls of
//!   the [`WallGrid`] cells it crosses (the grid is built once per world and shared by its
//!   trials) and the robots near it, with the very ray–shape routine rapier's query
//!   pipeline runs on each collider, so the distances are rapier's to the bit
//!   ([`Physics::cast_rays_bvh`] is the pipeline's own cast, kept as the reference). The
//!   pipeline's walk of a BVH over every collider cost more than the tests themselves.
//! - **Determinism.** rapier's `enhanced-determinism` feature is on (workspace dependency)
//!   and `parallel` off; bodies never sleep; robots live in slots indexed in insertion
//!   order, so iteration order never depends on a hash.

use std::sync::Arc;

use crate::geometry::{Point, Pose, Segment};
use crate::robot::RobotParams;
use crate::wall_grid::{self, Box2, WallGrid};
use rapier2d::prelude::*;

/// Contact distance (metres) at or below which a contact counts as a bump: the solver
/// holds resting contacts within a few millimetres, while pairs up to the prediction
/// distance (2 cm) apart are reported as contacts but have not touched yet.
pub const BUMP_DISTANCE: f64 = 0.003;

/// Index of a robot body in a [`Physics`] world; stays valid until the robot is removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BodyId(pub u32);

/// What the physics keeps per robot.
#[derive(Debug, Clone, Copy)]
struct Slot {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// Commanded forward speed (m/s) and turn rate (rad/s, counter-clockwise).
    forward: f32,
    turn: f32,
    /// Half extents of the body and the corner radius, for overlap tests.
    half: (f64, f64, f64),
    /// Radius of the circle around the body's centre that holds the body, for culling rays.
    radius: f32,
    /// The deepest touching contact after the last step: body-frame point and outward
    /// normal of the robot's surface there.
    contact: Option<(Vector, Vector)>,
}

/// A 2-D rigid-body world of fixed walls and velocity-driven robot bodies.
pub struct Physics {
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    slots: Vec<Option<Slot>>,
    /// The walls for ray casts, and the collider of each (same order).
    grid: Arc<WallGrid>,
    wall_colliders: Vec<ColliderHandle>,
}

impl std::fmt::Debug for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Physics")
            .field("dt", &self.params.dt)
            .field("robots", &self.robot_count())
            .field("colliders", &self.colliders.len())
            .finish()
    }
}

fn vector(p: Point) -> Vector {
    Vector::new(p.x as f32, p.y as f32)
}

/// The rapier shape of a robot footprint: the rounded rectangle whose outer extents are
/// `length` × `width`.
fn footprint(hx: f64, hy: f64, r: f64) -> SharedShape {
    SharedShape::round_cuboid((hx - r) as f32, (hy - r) as f32, r as f32)
}

/// Jointed body pairs [`primed_pipeline`] steps: enough in one colour for rapier's SIMD
/// joint path (it batches a colour of at least 16 × 8 / 2 joints), plus one more joint
/// sharing a body for its scalar path.
const PRIMING_PAIRS: usize = 64;

/// A pipeline that has once solved a throwaway world of jointed bodies, so that its joint
/// solver buffers own heap memory.
///
/// Why: every step, rapier's solver resets its four joint buffers to the number of joints
/// (here always 0) with a zero-length `memset`. While a buffer has never held anything its
/// pointer is `Vec`'s dangling one, on an unmapped page; glibc's AVX-512 `memset` does a
/// masked store even for zero bytes, and a masked store to an unmapped page takes a
/// microcode assist of some hundred cycles. The four cost about 5 % of a 10-robot factory
/// step (perf: `__memset_avx512_unaligned_erms`, all of it on the `ret` after that store).
/// Once the buffers have held joints they keep their capacity (`clear` does not free), and
/// the zero-length resets are free.
///
/// The throwaway world has its own sets and is dropped; the pipeline keeps only those
/// allocations: its joint-layout cache is keyed by the joint list and rebuilt for the
/// real world's (empty) one, and nothing else it keeps between steps outlives a step.
/// Results are bit-identical with and without priming (checked on the arena, factory,
/// fault and private-trail runs).
fn primed_pipeline(params: &IntegrationParameters) -> PhysicsPipeline {
    let mut pipeline = PhysicsPipeline::new();
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let mut joints = ImpulseJointSet::new();
    let mut body = |x: f32| {
        bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x, 0.0))
                .can_sleep(false),
        )
    };
    let pairs: Vec<_> = (0..PRIMING_PAIRS)
        .map(|i| (body(i as f32), body(i as f32 + 0.5)))
        .collect();
    let extra = body(-1.0);
    for &(a, b) in &pairs {
        joints.insert(a, b, FixedJointBuilder::new(), true);
    }
    joints.insert(pairs[0].0, extra, FixedJointBuilder::new(), true);
    pipeline.step(
        Vector::ZERO,
        params,
        &mut IslandManager::new(),
        &mut DefaultBroadPhase::default(),
        &mut NarrowPhase::new(),
        &mut bodies,
        &mut colliders,
        &mut joints,
        &mut MultibodyJointSet::new(),
        &mut SoftBodySet::new(),
        &mut CCDSolver::new(),
        &(),
        &(),
    );
    pipeline
}

/// A ray in the body frame as rapier takes it: origin, and unit direction of `angle`
/// radians off the heading.
fn body_ray(origin: Point, angle: f64) -> (Vector, Vector) {
    (
        vector(origin),
        Vector::new(angle.cos() as f32, angle.sin() as f32),
    )
}

/// How far the farthest origin of `rays` lies from the body's centre.
fn origin_reach(rays: &[(Point, f64)]) -> f32 {
    rays.iter()
        .map(|(o, _)| o.x.hypot(o.y) as f32)
        .fold(0.0f32, f32::max)
}

/// Rays fixed in a robot's body frame (its rangers), in the form [`Physics::cast_fan`]
/// casts them: the body-frame origins and unit directions, and how far the farthest
/// origin lies from the centre. A control tick casts the same six rays from every robot,
/// so their cosines, sines and reach are worked out once, not per cast; they are the very
/// values [`Physics::cast_rays`] works out, so the distances are the same to the bit.
#[derive(Debug, Clone, PartialEq)]
pub struct RayFan {
    rays: Vec<(Vector, Vector)>,
    reach: f32,
}

impl RayFan {
    /// The fan of `(body-frame origin, body-frame direction in radians)` rays.
    pub fn new(rays: &[(Point, f64)]) -> Self {
        Self {
            rays: rays.iter().map(|&(o, a)| body_ray(o, a)).collect(),
            reach: origin_reach(rays),
        }
    }

    /// Number of rays.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether the fan has no rays.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }
}

impl Physics {
    /// A world of fixed `walls` stepped `dt` seconds at a time.
    pub fn new(walls: &[Segment], dt: f64) -> Self {
        Self::with_walls(Arc::new(WallGrid::new(walls)), dt)
    }

    /// A world of the fixed walls of `grid` (shared, e.g. by the trials of one world),
    /// stepped `dt` seconds at a time.
    pub fn with_walls(grid: Arc<WallGrid>, dt: f64) -> Self {
        let params = IntegrationParameters {
            dt: dt as f32,
            // rapier's solver iterations are substeps, each integrating every body. The
            // robots are slow and their velocity is set afresh every step, so one is
            // enough, and it halves the cost of a step with ten robots.
            num_solver_iterations: 1,
            ..IntegrationParameters::default()
        };
        let mut colliders = ColliderSet::new();
        let wall_colliders = grid
            .walls()
            .iter()
            .map(|w| {
                colliders.insert(ColliderBuilder::segment(vector(w.a), vector(w.b)).friction(0.3))
            })
            .collect();
        Self {
            pipeline: primed_pipeline(&params),
            params,
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::default(),
            narrow_phase: NarrowPhase::new(),
            bodies: RigidBodySet::new(),
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            slots: Vec::new(),
            grid,
            wall_colliders,
        }
    }

    /// The time step, seconds.
    pub fn dt(&self) -> f64 {
        f64::from(self.params.dt)
    }

    /// Adds a robot body with the footprint of `robot` at `pose`, at rest.
    pub fn add_robot(&mut self, robot: &RobotParams, pose: Pose) -> BodyId {
        let body = RigidBodyBuilder::dynamic()
            .pose(rapier2d::math::Pose::new(
                vector(Point::new(pose.x, pose.y)),
                pose.heading as f32,
            ))
            .can_sleep(false)
            .build();
        let body = self.bodies.insert(body);
        let (hx, hy, r) = (0.5 * robot.length, 0.5 * robot.width, robot.corner_radius);
        let collider = ColliderBuilder::new(footprint(hx, hy, r))
            .mass(robot.mass as f32)
            .friction(0.3)
            .restitution(0.0);
        let collider = self
            .colliders
            .insert_with_parent(collider, body, &mut self.bodies);
        let slot = Slot {
            body,
            collider,
            forward: 0.0,
            turn: 0.0,
            half: (hx, hy, r),
            radius: hx.hypot(hy) as f32,
            contact: None,
        };
        self.slots.push(Some(slot));
        BodyId((self.slots.len() - 1) as u32)
    }

    /// Removes a robot; its id is not reused. Returns whether it existed.
    pub fn remove_robot(&mut self, id: BodyId) -> bool {
        let Some(slot) = self.slots.get_mut(id.0 as usize).and_then(Option::take) else {
            return false;
        };
        self.bodies.remove(
            slot.body,
            &mut self.islands,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            true,
        );
        true
    }

    /// Number of robots present.
    pub fn robot_count(&self) -> usize {
        self.slots.iter().flatten().count()
    }

    fn slot(&self, id: BodyId) -> Option<&Slot> {
        self.slots.get(id.0 as usize).and_then(Option::as_ref)
    }

    /// Sets the tracks' motion of robot `id` until the next call: `forward` m/s along its
    /// heading and `turn` rad/s counter-clockwise. Unknown ids are ignored.
    pub fn set_drive(&mut self, id: BodyId, forward: f64, turn: f64) {
        if let Some(Some(s)) = self.slots.get_mut(id.0 as usize) {
            s.forward = forward as f32;
            s.turn = turn as f32;
        }
    }

    /// The pose of robot `id` (`None` when there is no such robot).
    pub fn pose(&self, id: BodyId) -> Option<Pose> {
        let rb = &self.bodies[self.slot(id)?.body];
        let t = rb.translation();
        Some(Pose::new(
            f64::from(t.x),
            f64::from(t.y),
            f64::from(rb.rotation().angle()),
        ))
    }

    /// Moves robot `id` to `pose` at once and stops it (a kidnap, or a placement).
    pub fn set_pose(&mut self, id: BodyId, pose: Pose) {
        let Some(s) = self.slot(id).copied() else {
            return;
        };
        let rb = &mut self.bodies[s.body];
        rb.set_position(
            rapier2d::math::Pose::new(vector(Point::new(pose.x, pose.y)), pose.heading as f32),
            true,
        );
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(0.0, true);
    }

    /// Advances the world by one time step, every robot moving by its tracks.
    ///
    /// A robot touching something does not drive into it: the part of its forward motion
    /// that points into the contact is dropped, so it pivots or slides along a wall as a
    /// tracked robot does instead of pinning itself (the contact solver alone would cancel
    /// the turn of a body pushed flat into a wall).
    pub fn step(&mut self) {
        for s in self.slots.iter().flatten() {
            let rb = &mut self.bodies[s.body];
            let mut local = Vector::new(s.forward, 0.0);
            if let Some((_, n)) = s.contact {
                let into = local.dot(n);
                if into > 0.0 {
                    local -= n * into;
                }
            }
            let v = rb.rotation().transform_vector(local);
            rb.set_linvel(v, false);
            rb.set_angvel(s.turn, false);
        }
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
        for i in 0..self.slots.len() {
            if let Some(s) = self.slots[i] {
                let c = self.deepest_contact(&s);
                if let Some(Some(s)) = self.slots.get_mut(i) {
                    s.contact = c;
                }
            }
        }
    }

    /// The deepest contact of a robot within [`BUMP_DISTANCE`], measured afresh: the
    /// narrow phase's own manifolds are recycled while a pair barely moves, so their
    /// distances go stale; they only tell which pairs are close.
    fn deepest_contact(&self, s: &Slot) -> Option<(Vector, Vector)> {
        let dispatcher = self.narrow_phase.query_dispatcher();
        let own = &self.colliders[s.collider];
        let pos = own.position();
        let mut best: Option<(f32, Vector, Vector)> = None;
        for pair in self.narrow_phase.contact_pairs_with(s.collider) {
            if pair.manifolds().iter().all(|m| m.points.is_empty()) {
                continue;
            }
            let other = if pair.collider1 == s.collider {
                pair.collider2
            } else {
                pair.collider1
            };
            let Some(other) = self.colliders.get(other) else {
                continue;
            };
            let pos12 = pos.inv_mul(other.position());
            if let Ok(Some(c)) =
                dispatcher.contact(&pos12, own.shape(), other.shape(), BUMP_DISTANCE as f32)
                && best.is_none_or(|(d, _, _)| c.dist < d)
            {
                best = Some((c.dist, c.point1, c.normal1));
            }
        }
        best.map(|(_, p, n)| (p, n))
    }

    /// Casts one ray per `(body-frame origin, body-frame direction in radians)` of `rays`
    /// from robot `id`, ignoring its own body, and writes the distance to the first wall
    /// or robot within `max_range` (or `None`) into `out`. Returns `false` (and leaves
    /// `out` alone) when there is no such robot.
    ///
    /// Each ray is tested against the walls of the grid cells its path crosses and the
    /// robots whose bounding circle reaches the path's box, with rapier's own test of
    /// each shape; the nearest hit short of `max_range` is what rapier's query pipeline
    /// returns ([`Self::cast_rays_bvh`]), bit for bit. A caller that casts the same rays
    /// often builds a [`RayFan`] once and calls [`Self::cast_fan`].
    pub fn cast_rays(
        &self,
        id: BodyId,
        rays: &[(Point, f64)],
        max_range: f64,
        out: &mut [Option<f64>],
    ) -> bool {
        let rays_iter = rays.iter().map(|&(origin, angle)| body_ray(origin, angle));
        self.cast_body_rays(id, rays_iter, origin_reach(rays), max_range, out)
    }

    /// [`Self::cast_rays`] for the rays of `fan`.
    pub fn cast_fan(
        &self,
        id: BodyId,
        fan: &RayFan,
        max_range: f64,
        out: &mut [Option<f64>],
    ) -> bool {
        self.cast_body_rays(id, fan.rays.iter().copied(), fan.reach, max_range, out)
    }

    /// Casts `rays` (body-frame origin and unit direction, as rapier takes them), whose
    /// origins lie within `reach` of the body's centre; see [`Self::cast_rays`].
    fn cast_body_rays(
        &self,
        id: BodyId,
        rays: impl Iterator<Item = (Vector, Vector)>,
        reach: f32,
        max_range: f64,
        out: &mut [Option<f64>],
    ) -> bool {
        let Some(s) = self.slot(id) else {
            return false;
        };
        let pos = *self.bodies[s.body].position();
        let limit = max_range as f32;
        // Every ray stays within `reach` of the centre; robots farther off are not tested.
        let centre = pos.translation;
        let reach = reach + limit + wall_grid::PAD;
        let robots_near = self.slots.iter().flatten().any(|o| {
            o.body != s.body
                && (self.colliders[o.collider].position().translation - centre).length()
                    <= reach + o.radius
        });
        for ((origin, dir), o) in rays.zip(out.iter_mut()) {
            let ray = Ray::new(
                pos.transform_point(origin),
                pos.rotation.transform_vector(dir),
            );
            let end = ray.origin + ray.dir * limit;
            // `best` only ever shrinks; a shape's distance does not depend on the bound it
            // is given, only whether it is reported, so the minimum is the pipeline's.
            let mut best = limit;
            let mut test = |co: &Collider| {
                if let Some(t) = co.shape().cast_ray(co.position(), &ray, best, true) {
                    best = best.min(t);
                }
            };
            let from = [ray.origin.x, ray.origin.y];
            if self.grid.clearance(from) <= limit + wall_grid::PAD {
                self.grid.for_each_crossing(from, [end.x, end.y], |w| {
                    test(&self.colliders[self.wall_colliders[w]]);
                });
            }
            if robots_near {
                let path: Box2 = [
                    ray.origin.x.min(end.x),
                    ray.origin.y.min(end.y),
                    ray.origin.x.max(end.x),
                    ray.origin.y.max(end.y),
                ];
                for other in self.slots.iter().flatten() {
                    if other.body == s.body {
                        continue;
                    }
                    let co = &self.colliders[other.collider];
                    let c = co.position().translation;
                    let r = other.radius + wall_grid::PAD;
                    if c.x + r >= path[0]
                        && c.x - r <= path[2]
                        && c.y + r >= path[1]
                        && c.y - r <= path[3]
                    {
                        test(co);
                    }
                }
            }
            // The pipeline reports only hits strictly short of the range.
            *o = (best < limit).then_some(f64::from(best));
        }
        true
    }

    /// The ray of a ranger at body-frame `origin` pointing `angle` radians off the heading
    /// of a body at `pos`, in the world frame.
    fn ray(&self, pos: &rapier2d::math::Pose, origin: Point, angle: f64) -> Ray {
        let (origin, dir) = body_ray(origin, angle);
        Ray::new(
            pos.transform_point(origin),
            pos.rotation.transform_vector(dir),
        )
    }

    /// [`Self::cast_rays`] through rapier's query pipeline, which walks a BVH of every
    /// collider: the reference the wall grid is tested against, and the benches' baseline.
    pub fn cast_rays_bvh(
        &self,
        id: BodyId,
        rays: &[(Point, f64)],
        max_range: f64,
        out: &mut [Option<f64>],
    ) -> bool {
        let Some(s) = self.slot(id) else {
            return false;
        };
        let pos = *self.bodies[s.body].position();
        let qp = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            QueryFilter::default().exclude_rigid_body(s.body),
        );
        for ((origin, angle), o) in rays.iter().zip(out.iter_mut()) {
            *o = qp
                .cast_ray(&self.ray(&pos, *origin, *angle), max_range as f32, true)
                .map(|(_, toi)| f64::from(toi));
        }
        true
    }

    /// Where robot `id` touches a wall or another robot, if it does: the body-frame point
    /// of its deepest contact (within [`BUMP_DISTANCE`]) after the last step.
    pub fn contact(&self, id: BodyId) -> Option<Point> {
        let (p, _) = self.slot(id)?.contact?;
        // The collider sits at its body's origin, so collider-local is body frame.
        Some(Point::new(f64::from(p.x), f64::from(p.y)))
    }

    /// Whether a body of robot `id`'s footprint, grown by `clearance` metres on every side,
    /// would overlap a wall or another robot at `pose` (robot `id` itself does not count).
    pub fn overlaps(&self, id: BodyId, pose: Pose, clearance: f64) -> bool {
        let Some(s) = self.slot(id) else {
            return false;
        };
        let (hx, hy, r) = s.half;
        let shape = footprint(hx + clearance, hy + clearance, r + clearance);
        self.shape_hits(&shape, pose, Some(s.body))
    }

    /// Whether a `robot`-shaped body, grown by `clearance` metres, would overlap a wall or
    /// any robot at `pose`: the test for placing a new robot.
    pub fn shape_overlaps(&self, robot: &RobotParams, pose: Pose, clearance: f64) -> bool {
        let shape = footprint(
            0.5 * robot.length + clearance,
            0.5 * robot.width + clearance,
            robot.corner_radius + clearance,
        );
        self.shape_hits(&shape, pose, None)
    }

    /// Tests `shape` at `pose` against every collider but those of `skip`. A plain scan
    /// rather than the broad phase: placements and kidnaps are rare, and the broad phase
    /// only learns of new or moved bodies at the next step.
    fn shape_hits(&self, shape: &SharedShape, pose: Pose, skip: Option<RigidBodyHandle>) -> bool {
        let dispatcher = self.narrow_phase.query_dispatcher();
        let at = rapier2d::math::Pose::new(vector(Point::new(pose.x, pose.y)), pose.heading as f32);
        self.colliders.iter().any(|(_, co)| {
            let other = match co.parent() {
                Some(b) if Some(b) == skip => return false,
                // A body's collider sits at its origin; the body's pose is current even
                // before the next step propagates it to the collider.
                Some(b) => *self.bodies[b].position(),
                None => *co.position(),
            };
            dispatcher
                .intersection_test(&at.inv_mul(&other), shape.as_ref(), co.shape())
                .is_ok_and(|hit| hit.intersecting)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn boxed(w: f64, h: f64) -> Vec<Segment> {
        let c = [
            Point::new(0.0, 0.0),
            Point::new(w, 0.0),
            Point::new(w, h),
            Point::new(0.0, h),
        ];
        (0..4).map(|i| Segment::new(c[i], c[(i + 1) % 4])).collect()
    }

    #[test]
    fn drives_straight_and_turns() {
        let mut w = Physics::new(&boxed(10.0, 10.0), 1.0 / 60.0);
        let id = w.add_robot(&RobotParams::default(), Pose::new(5.0, 5.0, 0.0));
        w.set_drive(id, 0.2, 0.0);
        for _ in 0..60 {
            w.step();
        }
        let p = w.pose(id).unwrap();
        assert!(
            (p.x - 5.2).abs() < 1e-3 && (p.y - 5.0).abs() < 1e-4,
            "{p:?}"
        );
        w.set_drive(id, 0.0, FRAC_PI_2);
        for _ in 0..60 {
            w.step();
        }
        let p = w.pose(id).unwrap();
        assert!((p.heading - FRAC_PI_2).abs() < 1e-3, "{p:?}");
    }

    #[test]
    fn walls_stop_the_robot_and_it_bumps_in_front() {
        let mut w = Physics::new(&boxed(2.0, 2.0), 1.0 / 60.0);
        let id = w.add_robot(&RobotParams::default(), Pose::new(1.0, 1.0, 0.0));
        assert_eq!(w.contact(id), None);
        w.set_drive(id, 0.2, 0.0);
        for _ in 0..(60 * 8) {
            w.step();
        }
        let p = w.pose(id).unwrap();
        // Front edge (0.205 m ahead of the centre) against the wall at x = 2.
        assert!((p.x - (2.0 - 0.205)).abs() < 0.01, "{p:?}");
        let c = w.contact(id).expect("bump");
        assert!(c.x > 0.19, "{c:?}");
    }

    #[test]
    fn a_robot_pushed_flat_into_a_wall_can_still_turn() {
        let mut w = Physics::new(&boxed(2.0, 2.0), 1.0 / 60.0);
        let id = w.add_robot(&RobotParams::default(), Pose::new(1.0, 1.0, 0.0));
        w.set_drive(id, 0.2, 0.0);
        for _ in 0..(60 * 6) {
            w.step();
        }
        w.set_drive(id, 0.1, 1.0);
        for _ in 0..60 {
            w.step();
        }
        let p = w.pose(id).unwrap();
        assert!(p.heading > 0.5, "{p:?}");
        assert!(p.x < 2.0 - 0.15 && p.x > 0.0, "{p:?}");
    }

    #[test]
    fn rays_measure_distance_to_walls_not_to_the_own_body() {
        let mut w = Physics::new(&boxed(4.0, 3.0), 1.0 / 60.0);
        let id = w.add_robot(&RobotParams::default(), Pose::new(1.0, 1.0, 0.0));
        w.step();
        let rays = [
            (Point::new(0.0, 0.0), 0.0),
            (Point::new(0.0, 0.0), PI),
            (Point::new(0.2, 0.0), FRAC_PI_2),
            (Point::new(0.0, 0.0), -FRAC_PI_2),
        ];
        let mut out = [None; 4];
        assert!(w.cast_rays(id, &rays, 10.0, &mut out));
        let p = w.pose(id).unwrap();
        let want = [4.0 - p.x, p.x, 3.0 - p.y, p.y];
        for (o, want) in out.iter().zip(want) {
            assert!((o.unwrap() - want).abs() < 1e-4, "{out:?} vs {want}");
        }
        w.cast_rays(id, &rays, 0.5, &mut out);
        assert_eq!(out, [None; 4]);
    }

    #[test]
    fn robots_see_and_block_each_other() {
        let mut w = Physics::new(&boxed(6.0, 3.0), 1.0 / 60.0);
        let p = RobotParams::default();
        let a = w.add_robot(&p, Pose::new(1.0, 1.5, 0.0));
        let b = w.add_robot(&p, Pose::new(3.0, 1.5, PI));
        assert!(w.overlaps(a, Pose::new(2.8, 1.5, 0.0), 0.0));
        assert!(!w.overlaps(a, Pose::new(1.0, 1.5, 0.0), 0.0));
        assert!(w.shape_overlaps(&p, Pose::new(1.1, 1.5, 0.0), 0.0));
        assert!(w.shape_overlaps(&p, Pose::new(0.1, 1.5, 0.0), 0.0));
        assert!(!w.shape_overlaps(&p, Pose::new(5.0, 1.5, 0.0), 0.05));
        w.step();
        let mut out = [None];
        w.cast_rays(a, &[(Point::new(0.205, 0.0), 0.0)], 5.0, &mut out);
        // b's front edge faces a: 3.0 - 0.205 - (1.0 + 0.205).
        assert!((out[0].unwrap() - 1.59).abs() < 1e-3, "{out:?}");
        w.set_drive(a, 0.2, 0.0);
        w.set_drive(b, 0.2, 0.0);
        for _ in 0..(60 * 10) {
            w.step();
        }
        let (pa, pb) = (w.pose(a).unwrap(), w.pose(b).unwrap());
        assert!(pb.x - pa.x > 0.40, "{pa:?} {pb:?}");
        assert!(w.contact(a).is_some() && w.contact(b).is_some());
        assert!(w.remove_robot(b));
        assert!(!w.remove_robot(b));
        assert_eq!(w.robot_count(), 1);
        assert_eq!(w.pose(b), None);
    }
    /// The wall grid's casts against rapier's query pipeline on 10 000 random rays in every
    /// bundled world, with its robots and ten more placed at random: rays from anywhere on
    /// a probe body (inside obstacles and other bodies too), in any direction, up to 2 m.
    #[test]
    fn grid_rays_equal_rapier_rays_in_every_bundled_world() {
        use ant_core::rng::{self, Purpose};
        const RAYS: usize = 10_000;
        for (name, _) in crate::world::BUNDLED {
            let world = crate::world::World::bundled(name).unwrap();
            let mut w = Physics::with_walls(Arc::clone(world.wall_grid()), 1.0 / 30.0);
            let robot = RobotParams::default();
            let mut rng = rng::stream(17, Purpose::User);
            let b = world.terrain().bounds();
            let at = |rng: &mut ant_core::rng::Rng| {
                Pose::new(
                    b.min.x + rng::unit(rng) * b.width(),
                    b.min.y + rng::unit(rng) * b.height(),
                    rng::unit(rng) * 2.0 * PI,
                )
            };
            let mut robots = world.start_poses(world.spec().run.seed).unwrap();
            for &p in &robots {
                w.add_robot(&robot, p);
            }
            while robots.len() < world.robot_count() + 10 {
                let p = at(&mut rng);
                if world.terrain().is_free(Point::new(p.x, p.y))
                    && !w.shape_overlaps(&robot, p, 0.0)
                {
                    robots.push(p);
                    w.add_robot(&robot, p);
                }
            }
            let probe = w.add_robot(&robot, Pose::new(b.min.x, b.min.y, 0.0));
            w.step();
            let (mut hits, mut robot_hits, mut sensed) = (0, 0, [None; 1]);
            for k in 0..RAYS {
                // Half the probes near another robot, so that bodies are hit too.
                let pose = if k % 2 == 0 {
                    at(&mut rng)
                } else {
                    let q = robots[rng::below(&mut rng, robots.len() as u32) as usize];
                    let (r, a) = (
                        0.3 + 0.5 * rng::unit(&mut rng),
                        rng::unit(&mut rng) * 2.0 * PI,
                    );
                    Pose::new(
                        q.x + r * a.cos(),
                        q.y + r * a.sin(),
                        rng::unit(&mut rng) * 2.0 * PI,
                    )
                };
                w.set_pose(probe, pose);
                let origin = Point::new(
                    (rng::unit(&mut rng) - 0.5) * robot.length,
                    (rng::unit(&mut rng) - 0.5) * robot.width,
                );
                let ray = [(origin, rng::unit(&mut rng) * 2.0 * PI)];
                let range = 0.05 + 1.95 * rng::unit(&mut rng);
                let mut want = [None];
                assert!(w.cast_rays(probe, &ray, range, &mut sensed));
                assert!(w.cast_rays_bvh(probe, &ray, range, &mut want));
                // The fan a run builds once casts the very same rays.
                let mut fanned = [None];
                assert!(w.cast_fan(probe, &RayFan::new(&ray), range, &mut fanned));
                assert_eq!(
                    fanned.map(|d| d.map(f64::to_bits)),
                    sensed.map(|d| d.map(f64::to_bits))
                );
                // Bit for bit, which is more than within 1 mm.
                assert_eq!(
                    sensed.map(|d| d.map(f64::to_bits)),
                    want.map(|d| d.map(f64::to_bits)),
                    "{name}: ray {k} from {pose:?} {ray:?} range {range}: {sensed:?} vs {want:?}"
                );
                if let Some(d) = want[0] {
                    hits += 1;
                    // A hit short of every wall is a body.
                    let from = pose.to_world(origin);
                    let far = Point::new(
                        from.x + d * (pose.heading + ray[0].1).cos(),
                        from.y + d * (pose.heading + ray[0].1).sin(),
                    );
                    if world
                        .terrain()
                        .walls()
                        .iter()
                        .all(|s| s.distance_to(far) > 1e-3)
                    {
                        robot_hits += 1;
                    }
                }
            }
            assert!(hits > RAYS / 10, "{name}: {hits} hits");
            assert!(
                robot_hits > RAYS / 100,
                "{name}: {robot_hits} hits on bodies"
            );
        }
    }
}
