//! The rapier3d world of the reach task: the robot from its URDF as a fixed-base multibody with
//! position-motored revolute joints, a table plane, the target marker and box obstacles.
//!
//! Frames: the world frame *is* the robot's `base` frame (the URDF root sits at the origin, the
//! table top is the plane `z = 0`). Angles are radians in the URDF joint convention (rapier-urdf
//! maps each URDF axis to the joint's local `AngX`, so the multibody coordinate equals the URDF
//! joint angle).
//!
//! Contacts: adjacent links never collide (rapier-urdf builds joints with contacts disabled);
//! self-contacts between non-adjacent links stay enabled so they can be detected and penalised.
//! The first two robot bodies (the base and the first link, which stand on the table) are
//! excluded from table contacts.
//!
//! Collision *queries* (episode sampling, the `Kinematic` mode) never touch this world: they go
//! to the one collision model of `m2acd-scene` ([`collision_model`]). Why not rapier's
//! collision-only pipeline (`PhysicsWorld::detect_collisions`) on the world that is also
//! stepped: rapier 0.36 maintains its solver contact graph incrementally from the list of
//! contact pairs the *last narrow-phase update* changed, and only the physics step reconciles
//! that list. A collision-only update runs the narrow phase without the reconciliation, so the
//! next physics step solved with a stale graph (debug builds: "solver contact graph size 1 !=
//! selection size 0"; release builds: a contact chunk over a manifold without contacts).

use nalgebra::Isometry3;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, CollisionOptions, Obstacle, Scene, Shape};

use crate::config::{BoxObstacle, MotorGains};
use crate::convert::{iso_from_pose, vec_from_array};
use crate::SimError;
pub use m2acd_scene::ContactSummary;

/// Contacts closer than this (metres; negative is penetration) count as touching.
const CONTACT_TOLERANCE_M: f32 = 1e-4;

/// Rapier solver iterations (TGS substeps) per physics step.
const SOLVER_ITERATIONS: usize = 2;

/// Robot body `k` is collision-group bit `k` (at most [`MAX_ROBOT_BODIES`] bodies); the
/// environment uses the top bits.
const MAX_ROBOT_BODIES: usize = 24;
const GROUP_ROBOT_ALL: Group = Group::from_bits_truncate((1u32 << MAX_ROBOT_BODIES) - 1);
const GROUP_TABLE: Group = Group::GROUP_30;
const GROUP_OBSTACLE: Group = Group::GROUP_31;
const GROUP_TARGET: Group = Group::GROUP_32;

/// The physics world of one env.
pub struct RobotWorld {
    world: PhysicsWorld,
    /// A handle of one multibody joint, used to reach the robot's multibody.
    mb_handle: MultibodyJointHandle,
    /// Multibody link id of each actuated joint, in the URDF's actuated-joint order.
    joint_links: Vec<usize>,
    /// Names of the actuated joints (URDF order).
    joint_names: Vec<String>,
    /// `(URDF link name, body)` for every rapier body of the robot.
    link_bodies: Vec<(String, RigidBodyHandle)>,
    target_collider: ColliderHandle,
    /// Every robot collider with its parent body.
    robot_colliders: Vec<(RigidBodyHandle, ColliderHandle)>,
    gains: MotorGains,
}

/// Half extents of the table slab, m (its top face is `z = 0`).
const TABLE_HALF_EXTENTS_M: [f64; 3] = [2.0, 2.0, 0.05];

/// The scene of the reach task: the table (a support surface, top face `z = 0`) and the box
/// obstacles, as the rapier world has them.
pub fn task_scene(obstacles: &[BoxObstacle]) -> Scene {
    let table = Obstacle {
        name: "table".into(),
        shape: Shape::Box {
            half_extents_m: TABLE_HALF_EXTENTS_M,
        },
        pose: Isometry3::translation(0.0, 0.0, -TABLE_HALF_EXTENTS_M[2]),
        support: true,
    };
    let mut scene = Scene::new().with(table);
    scene.obstacles.extend(box_obstacles(obstacles));
    scene
}

/// The task's box obstacles as scene obstacles (`obstacle_0`, `obstacle_1`, …, axis-aligned
/// boxes at their centres), without the table.
pub fn box_obstacles(obstacles: &[BoxObstacle]) -> Vec<Obstacle> {
    obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| Obstacle {
            name: format!("obstacle_{i}"),
            shape: Shape::Box {
                half_extents_m: o.half_extents_m,
            },
            pose: Isometry3::translation(o.center_m[0], o.center_m[1], o.center_m[2]),
            support: false,
        })
        .collect()
}

/// The collision model of the task (the one of `m2acd-scene`): `robot` among [`task_scene`],
/// contacts within `CONTACT_TOLERANCE_M`, the base and the first moving link allowed on the
/// table (they stand on it), as in the rapier world.
pub fn collision_model(
    robot: &Robot,
    obstacles: &[BoxObstacle],
) -> Result<CollisionModel, SimError> {
    let first_moving = robot.joint_child_links().first().copied().unwrap_or(0);
    let exempt = robot.link_names()[..=first_moving].to_vec();
    let options = CollisionOptions {
        padding_m: CONTACT_TOLERANCE_M as f64,
        support_exempt_links: Some(exempt),
        ..CollisionOptions::default()
    };
    CollisionModel::new(robot, &task_scene(obstacles), &options)
        .map_err(|e| SimError::InvalidRobot(format!("collision model: {e}")))
}

impl RobotWorld {
    /// Builds the world from URDF text.
    ///
    /// `limits_rad[i]` is the `[lower, upper]` of actuated joint `i`; the joints start at zero.
    pub fn from_urdf(
        urdf_xml: &str,
        gravity_m_s2: f64,
        gains: MotorGains,
        target_radius_m: f64,
        obstacles: &[BoxObstacle],
    ) -> Result<Self, SimError> {
        let options = UrdfLoaderOptions {
            make_roots_fixed: true,
            enable_joint_collisions: false,
            // A sleeping multibody ignores motor targets; the arm must never sleep.
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        // The process's kept parse of the text (the chain and the collision geometry parsed
        // it too); rapier's own loader for a text urdf-rs refuses as it is (it patches empty
        // `<geometry>` blocks first).
        let (robot, urdf) = match m2acd_kinematics::urdf::parse(urdf_xml) {
            Ok(urdf) => (
                UrdfRobot::from_robot(&urdf, options, std::path::Path::new(".")),
                urdf,
            ),
            Err(_) => {
                let (robot, urdf) =
                    UrdfRobot::from_str(urdf_xml, options, std::path::Path::new("."))
                        .map_err(|e| SimError::InvalidRobot(format!("urdf: {e}")))?;
                (robot, std::sync::Arc::new(urdf))
            }
        };
        let link_names: Vec<String> = robot
            .links
            .iter()
            .map(|l| urdf.links[l.urdf_link_index].name.clone())
            .collect();
        let robot_joints: Vec<(usize, usize)> =
            robot.joints.iter().map(|j| (j.link1, j.link2)).collect();
        let joint_meta: Vec<(String, bool)> = robot
            .joints
            .iter()
            .map(|j| {
                let src = &urdf.joints[j.source_urdf_joint_index()];
                let actuated = matches!(
                    src.joint_type,
                    rapier3d_urdf::urdf_rs::JointType::Revolute
                        | rapier3d_urdf::urdf_rs::JointType::Continuous
                );
                (src.name.clone(), actuated)
            })
            .collect();

        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -(gravity_m_s2 as f32));
        // Two solver iterations (rapier's TGS substeps) per physics step instead of the default 4:
        // every iteration rebuilds the multibody mass matrix (most of a `Dynamic` step's time),
        // and the task already takes `TaskConfig::substeps()` physics steps per control period.
        world.integration_parameters.num_solver_iterations = SOLVER_ITERATIONS;
        let handles = robot.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::empty(),
        );

        let link_bodies: Vec<(String, RigidBodyHandle)> = link_names
            .into_iter()
            .zip(handles.links.iter().map(|l| l.body))
            .collect();
        // Collision groups: body k is bit k and filters out itself and the bodies it shares a
        // joint with (so adjacent links never collide, in the physics step and in the
        // query-only `CollisionModel` alike, which knows nothing of multibodies); the first two
        // bodies (base, link 1, standing on the table) do not test against the table.
        let n_bodies = handles.links.len();
        if n_bodies > MAX_ROBOT_BODIES {
            return Err(SimError::InvalidRobot(format!(
                "{n_bodies} bodies, at most {MAX_ROBOT_BODIES} supported"
            )));
        }
        let bit = |k: usize| Group::from_bits_truncate(1u32 << k);
        let mut neighbours = vec![Group::NONE; n_bodies];
        for j in &robot_joints {
            neighbours[j.0] |= bit(j.1);
            neighbours[j.1] |= bit(j.0);
        }
        for (k, l) in handles.links.iter().enumerate() {
            let member = bit(k);
            let mut filter = (GROUP_ROBOT_ALL & !(bit(k) | neighbours[k])) | GROUP_OBSTACLE;
            if k >= 2 {
                filter |= GROUP_TABLE;
            }
            for c in &l.colliders {
                if let Some(co) = world.colliders.get_mut(c.handle) {
                    co.set_collision_groups(InteractionGroups::new(
                        member,
                        filter,
                        InteractionTestMode::And,
                    ));
                }
            }
        }

        let mut mb_handle = None;
        let mut joint_links = Vec::new();
        let mut joint_names = Vec::new();
        for (jh, (name, actuated)) in handles.joints.iter().zip(joint_meta) {
            let h = jh.joint.ok_or_else(|| {
                SimError::InvalidRobot(format!("joint `{name}` closes a kinematic loop"))
            })?;
            mb_handle.get_or_insert(h);
            if actuated {
                let (mb, link_id) = world
                    .multibody_joints
                    .get_mut(h)
                    .ok_or_else(|| SimError::InvalidRobot("multibody joint vanished".into()))?;
                let link = mb
                    .link_mut(link_id)
                    .ok_or_else(|| SimError::InvalidRobot("multibody link vanished".into()))?;
                link.joint
                    .data
                    .set_motor_position(
                        JointAxis::AngX,
                        0.0,
                        gains.stiffness as f32,
                        gains.damping as f32,
                    )
                    .set_motor_max_force(JointAxis::AngX, gains.max_force as f32);
                joint_links.push(link_id);
                joint_names.push(name);
            }
        }
        let mb_handle =
            mb_handle.ok_or_else(|| SimError::InvalidRobot("the URDF has no joints".into()))?;
        if let Some((mb, _)) = world.multibody_joints.get_mut(mb_handle) {
            mb.set_self_contacts_enabled(true);
        }

        // Table: a thick slab whose top face is z = 0.
        let table_groups =
            InteractionGroups::new(GROUP_TABLE, GROUP_ROBOT_ALL, InteractionTestMode::And);
        let table_body =
            world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)));
        world.insert_collider(
            ColliderBuilder::cuboid(2.0, 2.0, 0.05).collision_groups(table_groups),
            Some(table_body),
        );
        let obstacle_groups =
            InteractionGroups::new(GROUP_OBSTACLE, GROUP_ROBOT_ALL, InteractionTestMode::And);
        for o in obstacles {
            let b = world
                .insert_body(RigidBodyBuilder::fixed().translation(vec_from_array(o.center_m)));
            world.insert_collider(
                ColliderBuilder::cuboid(
                    o.half_extents_m[0] as f32,
                    o.half_extents_m[1] as f32,
                    o.half_extents_m[2] as f32,
                )
                .collision_groups(obstacle_groups),
                Some(b),
            );
        }
        // Target marker: a parentless sensor ball that interacts with nothing (moving it never
        // touches the island manager).
        let target_collider = world.colliders.insert(
            ColliderBuilder::ball(target_radius_m as f32)
                .sensor(true)
                .collision_groups(InteractionGroups::new(
                    GROUP_TARGET,
                    Group::NONE,
                    InteractionTestMode::And,
                )),
        );

        let robot_colliders: Vec<(RigidBodyHandle, ColliderHandle)> = handles
            .links
            .iter()
            .flat_map(|l| l.colliders.iter().map(move |c| (l.body, c.handle)))
            .collect();

        // One physics step registers the new bodies with the island manager (and places the
        // fixed colliders). The world is only ever advanced by physics steps: no collision-only
        // update may run on it (see the module docs for why).
        world.step();

        Ok(Self {
            world,
            mb_handle,
            joint_links,
            joint_names,
            link_bodies,
            target_collider,
            robot_colliders,
            gains,
        })
    }

    /// Names of the actuated joints in URDF order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.joint_links.len()
    }

    /// `(link name, body)` for every robot body (fixed links squeezed into their parent by
    /// rapier-urdf have no body of their own).
    pub fn link_names(&self) -> Vec<&str> {
        self.link_bodies.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Sets the physics time step, seconds.
    pub fn set_dt(&mut self, dt_s: f64) {
        self.world.integration_parameters.dt = dt_s as f32;
    }

    fn multibody(&self) -> &Multibody {
        // The handle was checked at construction and is never removed.
        self.world
            .multibody_joints
            .get(self.mb_handle)
            .expect("robot multibody")
            .0
    }

    fn multibody_mut(&mut self) -> &mut Multibody {
        self.world
            .multibody_joints
            .get_mut(self.mb_handle)
            .expect("robot multibody")
            .0
    }

    /// Teleports the joints to `q_rad` with zero velocity and aims the motors there.
    pub fn set_joint_positions(&mut self, q_rad: &[f64]) {
        let gains = self.gains;
        let ids = self.joint_links.clone();
        let mb = self.multibody_mut();
        for (&id, &q) in ids.iter().zip(q_rad) {
            if let Some(link) = mb.link_mut(id) {
                let cur = link.joint.coords()[3];
                link.joint.apply_displacement(&[q as f32 - cur]);
                link.joint.data.set_motor(
                    JointAxis::AngX,
                    q as f32,
                    0.0,
                    gains.stiffness as f32,
                    gains.damping as f32,
                );
            }
        }
        mb.generalized_velocity_mut().fill(0.0);
        let world = &mut self.world;
        let (mb, _) = world
            .multibody_joints
            .get_mut(self.mb_handle)
            .expect("robot multibody");
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, true);
        // Move the colliders explicitly: after physics steps the pipelines may already have
        // consumed the bodies' change flags, and a teleport must never leave stale colliders.
        for &(b, c) in &self.robot_colliders {
            let body_pose = *world.bodies[b].position();
            if let Some(co) = world.colliders.get_mut(c) {
                if let Some(rel) = co.position_wrt_parent().copied() {
                    co.set_position(body_pose * rel);
                }
            }
        }
    }

    /// Aims joint `i`'s position motor at `q_rad[i]` with velocity feed-forward `qd_rad_s[i]`.
    pub fn set_motor_targets(&mut self, q_rad: &[f64], qd_rad_s: &[f64]) {
        let gains = self.gains;
        let ids = self.joint_links.clone();
        let mb = self.multibody_mut();
        for ((&id, &q), &qd) in ids.iter().zip(q_rad).zip(qd_rad_s) {
            if let Some(link) = mb.link_mut(id) {
                link.joint.data.set_motor(
                    JointAxis::AngX,
                    q as f32,
                    qd as f32,
                    gains.stiffness as f32,
                    gains.damping as f32,
                );
            }
        }
    }

    /// Advances the dynamics by one physics step of the current `dt`.
    ///
    /// rapier 0.36 failed an internal assertion ("solver contact graph size != selection
    /// size", debug builds) on a physics step that followed collision-only narrow-phase updates
    /// of the same world (episode sampling used to run them): see [`m2acd_scene::CollisionModel`]. This
    /// world no longer runs any, which fixed it; a panic inside rapier's step is still caught
    /// here as a safety net and returned as [`SimError::PhysicsDiverged`] (the world must then
    /// be reset).
    pub fn step_dynamics(&mut self) -> Result<(), SimError> {
        let world = &mut self.world;
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| world.step())).map_err(|e| {
            let what = e
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| e.downcast_ref::<&str>().copied())
                .unwrap_or("unknown panic");
            SimError::PhysicsDiverged(format!(
                "rapier's solver panicked: {}",
                what.replace('\n', " ")
            ))
        })
    }

    /// Joint angles, radians, URDF order.
    pub fn joint_positions_rad(&self, out: &mut [f64]) {
        let mb = self.multibody();
        for (o, &id) in out.iter_mut().zip(&self.joint_links) {
            *o = mb.link(id).map_or(0.0, |l| l.joint.coords()[3] as f64);
        }
    }

    /// Joint velocities, rad/s, URDF order.
    pub fn joint_velocities_rad_s(&self, out: &mut [f64]) {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        for (o, &id) in out.iter_mut().zip(&self.joint_links) {
            *o = mb
                .link(id)
                .and_then(|l| v.get(l.assembly_id()).copied())
                .map_or(0.0, |x| x as f64);
        }
    }

    /// Poses (base frame) of the robot's bodies, in [`Self::link_names`] order.
    pub fn body_poses(&self) -> Vec<Isometry3<f64>> {
        self.link_bodies
            .iter()
            .map(|(_, h)| iso_from_pose(self.world.bodies[*h].position()))
            .collect()
    }

    /// Moves the target marker.
    pub fn set_target(&mut self, target_m: [f64; 3]) {
        if let Some(c) = self.world.colliders.get_mut(self.target_collider) {
            c.set_position(Pose::from_translation(vec_from_array(target_m)));
        }
    }

    /// True when every body pose is finite.
    pub fn is_finite(&self) -> bool {
        self.link_bodies
            .iter()
            .all(|(_, h)| self.world.bodies[*h].position().is_finite())
    }

    /// Classifies the robot's active contacts after the last step / collision detection.
    pub fn contacts(&self) -> ContactSummary {
        let mut s = ContactSummary::default();
        for pair in self.world.narrow_phase.contact_pairs() {
            // Touching or penetrating (not merely within the prediction distance).
            let touching = pair.has_any_active_contact()
                && pair
                    .find_deepest_contact()
                    .is_some_and(|(_, c)| c.dist <= CONTACT_TOLERANCE_M);
            if !touching {
                continue;
            }
            let (Some(c1), Some(c2)) = (
                self.world.colliders.get(pair.collider1),
                self.world.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let m1 = c1.collision_groups().memberships;
            let m2 = c2.collision_groups().memberships;
            let r1 = m1.intersects(GROUP_ROBOT_ALL);
            let r2 = m2.intersects(GROUP_ROBOT_ALL);
            if r1 && r2 {
                s.self_collision = true;
            } else if r1 || r2 {
                let other = if r1 { m2 } else { m1 };
                if other.intersects(GROUP_TABLE) {
                    s.table = true;
                } else if other.intersects(GROUP_OBSTACLE) {
                    s.obstacle = true;
                }
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use m2acd_kinematics::Robot;
    use rand::{Rng, SeedableRng};

    /// The one collision model (`m2acd-scene`) agrees with rapier's own narrow phase (the
    /// collision-only pipeline on a world that is never stepped again, the one setting where
    /// that is sound), pair class for pair class, over random joint configurations. The two
    /// compute distances differently (closed forms and GJK in `m2acd-scene`, contact manifolds
    /// in rapier), so a verdict may differ only where the closest pair is within 0.1 mm of the
    /// contact threshold.
    #[test]
    fn collision_model_matches_rapier_narrow_phase() {
        let robot = Robot::scr3();
        let obstacles = [BoxObstacle {
            center_m: [0.45, 0.0, 0.15],
            half_extents_m: [0.05, 0.2, 0.15],
        }];
        let mut w = RobotWorld::from_urdf(
            robot.urdf_xml(),
            9.81,
            MotorGains::default(),
            0.01,
            &obstacles,
        )
        .unwrap();
        let model = collision_model(&robot, &obstacles).unwrap();
        let mut ws = model.workspace();
        // The same model without padding, to tell a borderline pair from a real disagreement.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        let mut counts = [0usize; 3];
        let mut borderline = 0usize;
        let n = 3000;
        for k in 0..n {
            let q: Vec<f64> = (0..7)
                .map(|i| rng.random_range(lo[i].max(-3.0)..=hi[i].min(3.0)))
                .collect();
            w.set_joint_positions(&q);
            w.world.detect_collisions(&(), &());
            let rapier = w.contacts();
            let ours = model.contacts(&mut ws, &q).unwrap();
            if ours != rapier {
                let d = model.min_distance(&mut ws, &q).unwrap().distance_m;
                assert!(
                    (d - CONTACT_TOLERANCE_M as f64).abs() < 1e-4,
                    "config {k}: q {q:?}: ours {ours:?}, rapier {rapier:?}, closest {d} m"
                );
                borderline += 1;
            }
            counts[0] += rapier.table as usize;
            counts[1] += rapier.obstacle as usize;
            counts[2] += rapier.self_collision as usize;
        }
        // The sweep must exercise every contact class, and not only contacts.
        assert!(counts.iter().all(|&c| c > 50 && c < n - 50), "{counts:?}");
        assert!(borderline <= 3, "{borderline} borderline disagreements");
    }
}
