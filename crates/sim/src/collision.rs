//! Stateless collision checks of the robot at given link poses: parry shape-vs-shape queries on
//! copies of the world's collider shapes, without touching any rapier pipeline.
//!
//! Why not rapier's collision-only pipeline (`PhysicsWorld::detect_collisions`) on the world that
//! is also stepped: rapier 0.36 maintains its solver contact graph incrementally from the list of
//! contact pairs the *last narrow-phase update* changed, and only the physics step reconciles
//! that list. A collision-only update runs the narrow phase (clearing and refilling the list)
//! without the reconciliation, so the pair changes it saw are lost and the next physics step
//! solves with a stale graph (debug builds: "solver contact graph size 1 != selection size 0";
//! release builds: a contact chunk over a manifold without contacts). Episode sampling did that
//! once per candidate. This model answers the same question ("is any robot collider touching
//! the table, an obstacle or a non-adjacent link?") from the shapes alone, so sampling and the
//! `Kinematic` mode never run a narrow phase at all.
//!
//! The pairs tested are exactly the pairs rapier would test: the collision groups' `And` rule,
//! never two colliders of one body, never two colliders on fixed bodies (rapier's default
//! active collision types). "Touching" is rapier's criterion of [`crate::world`]: a closest
//! distance of at most `CONTACT_TOLERANCE_M` (negative is penetration). Candidates are
//! filtered by world-space AABBs (closed form for cylinders, the URDF's collision shape) padded
//! by the tolerance; only overlapping pairs get the exact (GJK/EPA) query.

use nalgebra::Isometry3;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::parry::query::{
    self, ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher,
};
use rapier3d::prelude::{InteractionGroups, Pose, SharedShape};

use crate::convert::pose_from_iso;
use crate::world::ContactSummary;

/// What a static collider is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StaticKind {
    Table,
    Obstacle,
}

/// A collider attached to a robot body.
#[derive(Clone)]
pub(crate) struct RobotPart {
    /// Index of the body in the robot's body order ([`crate::RobotWorld::link_names`]).
    pub body: usize,
    /// Pose of the collider in its body's frame.
    pub local: Isometry3<f64>,
    pub shape: SharedShape,
    pub groups: InteractionGroups,
    /// The body is fixed (the robot's root).
    pub fixed: bool,
}

/// A collider that never moves (table, obstacles).
#[derive(Clone)]
pub(crate) struct StaticPart {
    pub pose: Pose,
    pub shape: SharedShape,
    pub groups: InteractionGroups,
    pub kind: StaticKind,
}

/// The robot's and the environment's collision shapes and the pairs rapier would test.
#[derive(Clone)]
pub struct CollisionModel {
    robot: Vec<RobotPart>,
    statics: Vec<StaticPart>,
    static_aabbs: Vec<Aabb>,
    /// Robot–robot pairs (indices into `robot`).
    self_pairs: Vec<(usize, usize)>,
    /// Robot–static pairs (`robot` index, `statics` index).
    static_pairs: Vec<(usize, usize)>,
    tolerance: f32,
    /// rapier's contact prediction distance (manifold points farther apart are dropped).
    prediction: f32,
    /// Scratch: the manifolds of the pair being tested.
    manifolds: Vec<ContactManifold<(), ()>>,
    /// Scratch: world pose and padded AABB of every robot part.
    poses: Vec<Pose>,
    aabbs: Vec<Aabb>,
}

fn groups_interact(a: InteractionGroups, b: InteractionGroups) -> bool {
    a.test(b)
}

/// World AABB of `shape` at `pose`, padded by `pad`: closed form for cylinders (parry's
/// generic path takes six support-map queries), parry's own otherwise.
fn padded_aabb(shape: &SharedShape, pose: &Pose, pad: f32) -> Aabb {
    let aabb = if let Some(c) = shape.as_cylinder() {
        // Parry cylinders lie along local Y: half extent along world axis i is
        // h·|a_i| + r·sqrt(1 − a_i²) for the world direction a of the cylinder's axis.
        let a = pose.rotation * rapier3d::math::Vector::Y;
        let ext = |ai: f32| c.half_height * ai.abs() + c.radius * (1.0 - ai * ai).max(0.0).sqrt();
        let half = rapier3d::math::Vector::new(ext(a.x), ext(a.y), ext(a.z));
        Aabb::new(pose.translation - half, pose.translation + half)
    } else {
        shape.compute_aabb(pose)
    };
    aabb.loosened(pad)
}

/// rapier's narrow-phase criterion on a fresh pair: the contact manifolds parry computes for
/// the pair within the prediction distance (rapier's narrow phase calls the same dispatcher),
/// touching when any of their points is within the tolerance.
fn touching(
    manifolds: &mut Vec<ContactManifold<(), ()>>,
    prediction: f32,
    tolerance: f32,
    (pose1, s1): (&Pose, &SharedShape),
    (pose2, s2): (&Pose, &SharedShape),
) -> bool {
    manifolds.clear();
    let mut workspace = None;
    let pos12 = pose1.inv_mul(pose2);
    let ok = DefaultQueryDispatcher.contact_manifolds(
        &pos12,
        s1.as_ref(),
        s2.as_ref(),
        prediction,
        manifolds,
        &mut workspace,
    );
    if ok.is_err() {
        // Every URDF primitive is supported; an exotic pair falls back to a boolean test.
        return query::intersection_test(pose1, s1.as_ref(), pose2, s2.as_ref())
            .is_ok_and(|i| i.intersecting);
    }
    manifolds
        .iter()
        .flat_map(|m| m.points.iter())
        .any(|p| p.dist <= tolerance)
}

impl CollisionModel {
    pub(crate) fn new(
        robot: Vec<RobotPart>,
        statics: Vec<StaticPart>,
        tolerance: f32,
        prediction: f32,
    ) -> Self {
        let mut self_pairs = Vec::new();
        for i in 0..robot.len() {
            for j in i + 1..robot.len() {
                let (a, b) = (&robot[i], &robot[j]);
                if a.body != b.body && !(a.fixed && b.fixed) && groups_interact(a.groups, b.groups)
                {
                    self_pairs.push((i, j));
                }
            }
        }
        let mut static_pairs = Vec::new();
        for (i, a) in robot.iter().enumerate() {
            for (j, s) in statics.iter().enumerate() {
                if !a.fixed && groups_interact(a.groups, s.groups) {
                    static_pairs.push((i, j));
                }
            }
        }
        let static_aabbs = statics
            .iter()
            .map(|s| padded_aabb(&s.shape, &s.pose, 0.0))
            .collect();
        let n = robot.len();
        Self {
            robot,
            statics,
            static_aabbs,
            self_pairs,
            static_pairs,
            tolerance,
            prediction,
            manifolds: Vec::new(),
            poses: vec![Pose::IDENTITY; n],
            aabbs: vec![Aabb::new_invalid(); n],
        }
    }

    /// World poses of the robot's colliders for the given body poses (body order), as the
    /// last [`Self::contacts`] computed them.
    pub fn collider_poses(&self) -> &[Pose] {
        &self.poses
    }

    /// Which contacts the robot would have with its bodies at `body_poses` (base frame, body
    /// order).
    pub fn contacts(&mut self, body_poses: &[Isometry3<f64>]) -> ContactSummary {
        for (k, part) in self.robot.iter().enumerate() {
            let pose = pose_from_iso(&(body_poses[part.body] * part.local));
            self.aabbs[k] = padded_aabb(&part.shape, &pose, self.tolerance);
            self.poses[k] = pose;
        }
        let mut s = ContactSummary::default();
        for &(i, j) in &self.static_pairs {
            let kind = self.statics[j].kind;
            let done = match kind {
                StaticKind::Table => s.table,
                StaticKind::Obstacle => s.obstacle,
            };
            if done || !self.aabbs[i].intersects(&self.static_aabbs[j]) {
                continue;
            }
            let st = &self.statics[j];
            if touching(
                &mut self.manifolds,
                self.prediction,
                self.tolerance,
                (&self.poses[i], &self.robot[i].shape),
                (&st.pose, &st.shape),
            ) {
                match kind {
                    StaticKind::Table => s.table = true,
                    StaticKind::Obstacle => s.obstacle = true,
                }
            }
        }
        for &(i, j) in &self.self_pairs {
            if !self.aabbs[i].intersects(&self.aabbs[j]) {
                continue;
            }
            if touching(
                &mut self.manifolds,
                self.prediction,
                self.tolerance,
                (&self.poses[i], &self.robot[i].shape),
                (&self.poses[j], &self.robot[j].shape),
            ) {
                s.self_collision = true;
                break;
            }
        }
        s
    }
}
