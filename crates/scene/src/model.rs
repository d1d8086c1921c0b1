//! [`CollisionModel`]: the one collision model of a robot in a scene. Every question about
//! contact — the simulator's, the planners', Python's — is answered here.
//!
//! **Model and workspace.** The model is constant (robot chain, link shapes, obstacles, the
//! pairs to test) and shareable between threads; each caller owns a [`CollisionWorkspace`]
//! (link poses, shape centres) that the queries reuse, so no query allocates.
//!
//! **Contact.** A pair is in contact when its signed distance `d` (negative: penetration) is
//! at most `padding_m` (robot shapes inflated by the padding). A configuration is *valid* when
//! no robot–obstacle pair and no tested robot–robot pair is in contact. Tested robot–robot
//! pairs: links on different rigid bodies that are not joined by a joint and not disabled by
//! the SRDF (see [`crate::geometry`]). Robot–obstacle pairs: all, except the
//! `support_exempt_links` against obstacles marked `support` (the table the robot stands on).
//!
//! **Distances.** A robot sphere against a box, sphere, cylinder or capsule (and those
//! against an obstacle sphere) use the closed-form signed distances of
//! [`Shape::signed_distance`] in `f64`; every other pair goes through parry (GJK/EPA, `f32`,
//! so ~1e-6 m round-off), triangle meshes as surfaces. Each link has a bounding sphere, tested
//! against each obstacle (exact signed distance of the sphere's centre) before its shapes are.
//!
//! **Motions.** [`CollisionModel::motion_valid`] checks the joint-space segment `q0 → q1` at
//! `n + 1` evenly spaced configurations, `n = ⌈Σᵢ rᵢ |Δqᵢ| / motion_resolution_m⌉`, where `rᵢ`
//! bounds the distance from joint `i`'s axis to any collision point below it (sum of the link
//! offsets after it plus the shape's offset and bounding radius). `Σᵢ rᵢ |Δqᵢ|` bounds how far
//! any point of the robot moves along the segment, so no collision point moves more than
//! `motion_resolution_m` (default 3 mm) between two checks. The configurations are visited in
//! bisection order (ends, middle, quarters, ...) so a colliding segment fails early.

use m2acd_kinematics::Robot;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use parry3d::shape::SharedShape;

use crate::error::CollisionError;
use crate::geometry::{srdf_disabled_pairs, RobotGeometry};
use crate::scene::Scene;
use crate::shape::Shape;

/// Which kinds of contact a configuration has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactSummary {
    /// A robot link touches a support obstacle (the table).
    pub table: bool,
    /// A robot link touches another obstacle.
    pub obstacle: bool,
    /// Two links of the robot that may not touch do.
    pub self_collision: bool,
}

impl ContactSummary {
    /// Any contact at all.
    pub fn any(&self) -> bool {
        self.table || self.obstacle || self.self_collision
    }
}

/// What the robot is closest to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Closest {
    /// An obstacle, by name.
    Obstacle(String),
    /// Another link of the robot, by name.
    Link(String),
    /// Nothing to measure against (an empty scene and no self pairs).
    Nothing,
}

/// The smallest signed distance of a configuration and its pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Proximity {
    /// Signed distance, m (negative: penetration depth); `+∞` when there is nothing.
    pub distance_m: f64,
    /// The robot link of the closest pair (empty for [`Closest::Nothing`]).
    pub link: String,
    /// What it is closest to.
    pub other: Closest,
}

impl std::fmt::Display for Proximity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.other {
            Closest::Obstacle(o) => write!(f, "link `{}` and obstacle `{o}`", self.link),
            Closest::Link(l) => write!(f, "links `{}` and `{l}`", self.link),
            Closest::Nothing => write!(f, "nothing"),
        }
    }
}

/// Options of a [`CollisionModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionOptions {
    /// Safety margin, m (≥ 0, default 0): pairs closer than this are in contact.
    pub padding_m: f64,
    /// Largest motion of any collision point between two checks of
    /// [`CollisionModel::motion_valid`], m (> 0, default 0.003).
    pub motion_resolution_m: f64,
    /// Links that may touch `support` obstacles; `None` (default): the links of the base's
    /// rigid body.
    pub support_exempt_links: Option<Vec<String>>,
    /// Link pairs never tested (e.g. an SRDF's `disable_collisions`).
    pub disabled_pairs: Vec<(String, String)>,
    /// Folder that relative mesh paths in the URDF are resolved against (`None`: URDF meshes
    /// are an error).
    pub mesh_dir: Option<std::path::PathBuf>,
}

impl Default for CollisionOptions {
    fn default() -> Self {
        Self {
            padding_m: 0.0,
            motion_resolution_m: 0.003,
            support_exempt_links: None,
            disabled_pairs: Vec::new(),
            mesh_dir: None,
        }
    }
}

impl CollisionOptions {
    /// Adds the `disable_collisions` pairs of an SRDF document.
    pub fn with_srdf(mut self, srdf_xml: &str) -> Result<Self, CollisionError> {
        self.disabled_pairs.extend(srdf_disabled_pairs(srdf_xml)?);
        Ok(self)
    }

    /// Sets the padding, m.
    pub fn with_padding(mut self, padding_m: f64) -> Self {
        self.padding_m = padding_m;
        self
    }
}

#[derive(Debug, Clone)]
struct RobotShape {
    link: usize,
    /// Pose in the chain link's frame.
    local: Isometry3<f64>,
    shape: Shape,
    parry: SharedShape,
    /// `local · R` (parry's frame).
    parry_local: Isometry3<f64>,
    radius: f64,
}

#[derive(Debug, Clone)]
struct RobotLink {
    name: String,
    chain_link: usize,
    body: usize,
    shapes: std::ops::Range<usize>,
    /// Bounding sphere in the chain link's frame.
    center: Vector3<f64>,
    radius: f64,
    support_exempt: bool,
}

#[derive(Debug, Clone)]
struct StaticObstacle {
    name: String,
    shape: Shape,
    /// `p_local = inv_rot · p + inv_trans`.
    inv_rot: Matrix3<f64>,
    inv_trans: Vector3<f64>,
    pose: Isometry3<f64>,
    parry: SharedShape,
    parry_pose: parry3d::math::Pose,
    support: bool,
}

impl StaticObstacle {
    #[inline]
    fn to_local(&self, p: &Vector3<f64>) -> Point3<f64> {
        Point3::from(self.inv_rot * p + self.inv_trans)
    }

    /// Signed distance from a world point; `None` for meshes.
    #[inline]
    fn sdf(&self, p: &Vector3<f64>) -> Option<f64> {
        self.shape.signed_distance(&self.to_local(p))
    }
}

/// Per-call scratch of the queries: create one with [`CollisionModel::workspace`] per thread.
#[derive(Debug, Clone)]
pub struct CollisionWorkspace {
    chain: Vec<Isometry3<f64>>,
    chain_rot: Vec<Matrix3<f64>>,
    link_center: Vec<Vector3<f64>>,
    shape_center: Vec<Vector3<f64>>,
    /// Shapes of link `l` placed for the current configuration when `placed[l]`.
    placed: Vec<bool>,
    q: Vec<f64>,
    /// `sweep[c]`: Σ rᵢ|Δqᵢ| over the joints above chain link `c` ([`CollisionModel::safe_step`]).
    sweep: Vec<f64>,
}

/// The collision model of a robot in a scene; see the module docs.
#[derive(Debug, Clone)]
pub struct CollisionModel {
    robot: Robot,
    links: Vec<RobotLink>,
    shapes: Vec<RobotShape>,
    obstacles: Vec<StaticObstacle>,
    self_pairs: Vec<(usize, usize)>,
    padding_m: f64,
    motion_resolution_m: f64,
    /// `rᵢ` of the module docs, m per rad (m per m for prismatic joints).
    joint_reach_m: Vec<f64>,
    /// The chain link each joint moves (its child).
    joint_child: Vec<usize>,
}

fn to_parry_pose(iso: &Isometry3<f64>) -> parry3d::math::Pose {
    let q = iso.rotation.quaternion();
    let t = iso.translation.vector;
    parry3d::math::Pose::from_parts(
        parry3d::math::Vector::new(t.x as f32, t.y as f32, t.z as f32),
        parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

impl CollisionModel {
    /// Builds the model of `robot` (its chain and its URDF's collision elements) among the
    /// obstacles of `scene`.
    pub fn new(
        robot: &Robot,
        scene: &Scene,
        options: &CollisionOptions,
    ) -> Result<Self, CollisionError> {
        if !(options.padding_m.is_finite() && options.padding_m >= 0.0) {
            return Err(CollisionError::InvalidOption(format!(
                "padding_m must be finite and >= 0, got {}",
                options.padding_m
            )));
        }
        if !(options.motion_resolution_m.is_finite() && options.motion_resolution_m > 0.0) {
            return Err(CollisionError::InvalidOption(format!(
                "motion_resolution_m must be finite and > 0, got {}",
                options.motion_resolution_m
            )));
        }
        let geometry = RobotGeometry::from_urdf(
            robot.urdf_xml(),
            robot.link_names(),
            options.mesh_dir.as_deref(),
        )?;
        let known = |n: &str| geometry.all_links.iter().any(|l| l == n);
        for (a, b) in &options.disabled_pairs {
            for n in [a, b] {
                if !known(n) {
                    return Err(CollisionError::MissingLink(n.clone()));
                }
            }
        }
        let exempt: Vec<String> = match &options.support_exempt_links {
            Some(list) => {
                for n in list {
                    if !known(n) {
                        return Err(CollisionError::MissingLink(n.clone()));
                    }
                }
                list.clone()
            }
            None => geometry
                .links
                .iter()
                .filter(|l| l.body == 0)
                .map(|l| l.name.clone())
                .collect(),
        };

        let mut links = Vec::new();
        let mut shapes = Vec::new();
        for (li, gl) in geometry.links.iter().enumerate() {
            let start = shapes.len();
            for s in &gl.shapes {
                let local = gl.offset * s.origin;
                let (parry, r) = s.shape.to_parry(true).map_err(|m| {
                    crate::SceneError::field(format!("link `{}` collision", gl.name), m)
                })?;
                shapes.push(RobotShape {
                    link: li,
                    local,
                    parry_local: local * r,
                    radius: s.shape.bounding_radius_m(),
                    shape: s.shape.clone(),
                    parry,
                });
            }
            // Bounding sphere: centred on the mean of the shape centres.
            let range = start..shapes.len();
            let n = range.len() as f64;
            let center = shapes[range.clone()]
                .iter()
                .map(|s| s.local.translation.vector)
                .sum::<Vector3<f64>>()
                / n;
            let radius = shapes[range.clone()]
                .iter()
                .map(|s| (s.local.translation.vector - center).norm() + s.radius)
                .fold(0.0, f64::max);
            links.push(RobotLink {
                name: gl.name.clone(),
                chain_link: gl.chain_link,
                body: gl.body,
                shapes: range,
                center,
                radius,
                support_exempt: exempt.iter().any(|e| *e == gl.name),
            });
        }

        let disabled = |a: &str, b: &str| {
            options
                .disabled_pairs
                .iter()
                .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
        };
        let mut self_pairs = Vec::new();
        for i in 0..links.len() {
            for j in i + 1..links.len() {
                let (a, b) = (&links[i], &links[j]);
                let (lo, hi) = (a.body.min(b.body), a.body.max(b.body));
                if a.body == b.body
                    || geometry.adjacent_bodies.contains(&(lo, hi))
                    || disabled(&a.name, &b.name)
                {
                    continue;
                }
                self_pairs.push((i, j));
            }
        }

        let obstacles = compile_obstacles(scene)?;

        // rᵢ: distance bound from joint i's axis point to any collision point below it.
        let neutral = robot.neutral_q();
        let poses = robot.link_poses(&neutral)?;
        let child = robot.joint_child_links();
        let step: Vec<f64> = (0..poses.len())
            .map(|k| {
                if k == 0 {
                    0.0
                } else {
                    (poses[k].translation.vector - poses[k - 1].translation.vector).norm()
                }
            })
            .collect();
        let lo = robot.lower_limits_rad();
        let hi = robot.upper_limits_rad();
        let kinds = robot.joint_kinds();
        let mut joint_reach_m = vec![0.0; robot.dof()];
        for (j, &cl) in child.iter().enumerate() {
            // Prismatic joints: the slide's travel can lengthen the lever of earlier joints.
            let mut r: f64 = 0.0;
            for s in &shapes {
                let l = &links[s.link];
                if l.chain_link < cl {
                    continue;
                }
                let along: f64 = step[cl + 1..=l.chain_link].iter().sum();
                r = r.max(along + s.local.translation.vector.norm() + s.radius);
            }
            joint_reach_m[j] = if kinds[j] == m2acd_kinematics::JointKind::Prismatic {
                r.max(1.0)
            } else {
                r
            };
        }
        // A prismatic joint's slide moves the points below it by up to its range, so it
        // lengthens the lever of every joint before it.
        let travel: f64 = kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == m2acd_kinematics::JointKind::Prismatic)
            .map(|(i, _)| {
                let r = hi[i] - lo[i];
                if r.is_finite() {
                    r
                } else {
                    0.0
                }
            })
            .sum();
        for r in &mut joint_reach_m {
            *r += travel;
        }

        Ok(Self {
            robot: robot.clone(),
            links,
            shapes,
            obstacles,
            self_pairs,
            padding_m: options.padding_m,
            motion_resolution_m: options.motion_resolution_m,
            joint_reach_m,
            joint_child: child,
        })
    }

    /// A workspace for this model's queries.
    pub fn workspace(&self) -> CollisionWorkspace {
        let n = self.robot.link_names().len();
        CollisionWorkspace {
            chain: vec![Isometry3::identity(); n],
            chain_rot: vec![Matrix3::identity(); n],
            link_center: vec![Vector3::zeros(); self.links.len()],
            shape_center: vec![Vector3::zeros(); self.shapes.len()],
            placed: vec![false; self.links.len()],
            q: vec![0.0; self.robot.dof()],
            sweep: vec![0.0; n],
        }
    }

    /// The robot (its kinematic chain).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Number of joints of a configuration.
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// Names of the links that have collision geometry.
    pub fn link_names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// Names of the obstacles.
    pub fn obstacle_names(&self) -> Vec<&str> {
        self.obstacles.iter().map(|o| o.name.as_str()).collect()
    }

    /// The robot–robot link pairs tested, by name.
    pub fn self_pairs(&self) -> Vec<(&str, &str)> {
        self.self_pairs
            .iter()
            .map(|&(a, b)| (self.links[a].name.as_str(), self.links[b].name.as_str()))
            .collect()
    }

    /// The padding, m.
    pub fn padding_m(&self) -> f64 {
        self.padding_m
    }

    /// The motion resolution, m.
    pub fn motion_resolution_m(&self) -> f64 {
        self.motion_resolution_m
    }

    fn check_q(&self, q: &[f64]) -> Result<(), CollisionError> {
        if q.len() != self.dof() {
            return Err(CollisionError::WrongDof {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some((index, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CollisionError::NonFinite { index, value });
        }
        Ok(())
    }

    /// FK into the workspace: chain poses and link bounding-sphere centres.
    fn place(&self, ws: &mut CollisionWorkspace, q: &[f64]) -> Result<(), CollisionError> {
        self.check_q(q)?;
        self.robot.link_poses_into(q, &mut ws.chain)?;
        for (r, t) in ws.chain_rot.iter_mut().zip(&ws.chain) {
            *r = t.rotation.to_rotation_matrix().into_inner();
        }
        for (k, l) in self.links.iter().enumerate() {
            let c = l.chain_link;
            ws.link_center[k] = ws.chain_rot[c] * l.center + ws.chain[c].translation.vector;
        }
        ws.placed.iter_mut().for_each(|p| *p = false);
        Ok(())
    }

    #[inline]
    fn place_link(&self, ws: &mut CollisionWorkspace, l: usize) {
        if ws.placed[l] {
            return;
        }
        let link = &self.links[l];
        let c = link.chain_link;
        for k in link.shapes.clone() {
            ws.shape_center[k] = ws.chain_rot[c] * self.shapes[k].local.translation.vector
                + ws.chain[c].translation.vector;
        }
        ws.placed[l] = true;
    }

    fn shape_world(&self, ws: &CollisionWorkspace, k: usize) -> Isometry3<f64> {
        ws.chain[self.links[self.shapes[k].link].chain_link] * self.shapes[k].local
    }

    /// Signed distance between robot shape `k` (placed) and obstacle `o`; with `signed`
    /// false, parry pairs report 0 for any overlap (enough for contact tests).
    fn shape_obstacle(&self, ws: &CollisionWorkspace, k: usize, o: usize, signed: bool) -> f64 {
        let s = &self.shapes[k];
        let ob = &self.obstacles[o];
        if let Shape::Sphere { radius_m } = s.shape {
            if let Some(d) = ob.sdf(&ws.shape_center[k]) {
                return d - radius_m;
            }
        }
        if let Shape::Sphere { radius_m } = ob.shape {
            let w = self.shape_world(ws, k);
            let p = w.inverse_transform_point(&Point3::from(ob.pose.translation.vector));
            if let Some(d) = s.shape.signed_distance(&p) {
                return d - radius_m;
            }
        }
        let pose = to_parry_pose(&(ws.chain[self.links[s.link].chain_link] * s.parry_local));
        parry_distance(&pose, &s.parry, &ob.parry_pose, &ob.parry, signed)
    }

    /// Signed distance between robot shapes `a` and `b` (both placed).
    fn shape_shape(&self, ws: &CollisionWorkspace, a: usize, b: usize, signed: bool) -> f64 {
        let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
        match (&sa.shape, &sb.shape) {
            (Shape::Sphere { radius_m: ra }, Shape::Sphere { radius_m: rb }) => {
                (ws.shape_center[a] - ws.shape_center[b]).norm() - ra - rb
            }
            (Shape::Sphere { radius_m }, other) | (other, Shape::Sphere { radius_m })
                if !matches!(other, Shape::Mesh(_)) =>
            {
                let (sphere, prim) = if matches!(sa.shape, Shape::Sphere { .. }) {
                    (a, b)
                } else {
                    (b, a)
                };
                let w = self.shape_world(ws, prim);
                let p = w.inverse_transform_point(&Point3::from(ws.shape_center[sphere]));
                other.signed_distance(&p).unwrap_or(f64::INFINITY) - radius_m
            }
            _ => {
                let pa =
                    to_parry_pose(&(ws.chain[self.links[sa.link].chain_link] * sa.parry_local));
                let pb =
                    to_parry_pose(&(ws.chain[self.links[sb.link].chain_link] * sb.parry_local));
                parry_distance(&pa, &sa.parry, &pb, &sb.parry, signed)
            }
        }
    }

    /// Lower bound of the distance between link `l`'s bounding sphere and obstacle `o`.
    #[inline]
    fn link_obstacle_bound(&self, ws: &CollisionWorkspace, l: usize, o: usize) -> f64 {
        let ob = &self.obstacles[o];
        let c = &ws.link_center[l];
        let d = match ob.sdf(c) {
            Some(d) => d,
            // Meshes: distance to the mesh's bounding ball.
            None => (c - ob.pose.translation.vector).norm() - ob.shape.bounding_radius_m(),
        };
        d - self.links[l].radius
    }

    /// The contacts of configuration `q` by kind (all three kinds are evaluated).
    pub fn contacts(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
    ) -> Result<ContactSummary, CollisionError> {
        self.place(ws, q)?;
        Ok(self.contacts_placed(ws, false))
    }

    fn contacts_placed(&self, ws: &mut CollisionWorkspace, stop_at_first: bool) -> ContactSummary {
        let pad = self.padding_m;
        let mut s = ContactSummary::default();
        'links: for l in 0..self.links.len() {
            let link = &self.links[l];
            for o in 0..self.obstacles.len() {
                let ob = &self.obstacles[o];
                if ob.support && link.support_exempt {
                    continue;
                }
                if (ob.support && s.table) || (!ob.support && s.obstacle) {
                    continue;
                }
                if self.link_obstacle_bound(ws, l, o) > pad {
                    continue;
                }
                self.place_link(ws, l);
                for k in link.shapes.clone() {
                    // The shape's bounding ball first (exact for spheres, a cull for the rest).
                    if !matches!(self.shapes[k].shape, Shape::Sphere { .. })
                        && ob
                            .sdf(&ws.shape_center[k])
                            .is_some_and(|d| d - self.shapes[k].radius > pad)
                    {
                        continue;
                    }
                    if self.shape_obstacle(ws, k, o, false) <= pad {
                        if ob.support {
                            s.table = true;
                        } else {
                            s.obstacle = true;
                        }
                        if stop_at_first {
                            break 'links;
                        }
                        break;
                    }
                }
            }
        }
        if stop_at_first && s.any() {
            return s;
        }
        for &(a, b) in &self.self_pairs {
            let (la, lb) = (&self.links[a], &self.links[b]);
            if (ws.link_center[a] - ws.link_center[b]).norm() - la.radius - lb.radius > pad {
                continue;
            }
            self.place_link(ws, a);
            self.place_link(ws, b);
            let hit = la.shapes.clone().any(|i| {
                let ri = self.shapes[i].radius;
                let ci = ws.shape_center[i];
                if (ci - ws.link_center[b]).norm() - ri - lb.radius > pad {
                    return false;
                }
                lb.shapes.clone().any(|j| {
                    (ci - ws.shape_center[j]).norm() - ri - self.shapes[j].radius <= pad
                        && self.shape_shape(ws, i, j, false) <= pad
                })
            });
            if hit {
                s.self_collision = true;
                break;
            }
        }
        s
    }

    /// Whether `q` is free: no robot–scene and no self contact.
    pub fn is_valid(&self, ws: &mut CollisionWorkspace, q: &[f64]) -> Result<bool, CollisionError> {
        self.place(ws, q)?;
        Ok(!self.contacts_placed(ws, true).any())
    }

    /// The smallest signed distance of `q` over every tested pair, and the pair (robot–robot
    /// pairs included). Exact for closed-form pairs; parry's otherwise.
    pub fn min_distance(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
    ) -> Result<Proximity, CollisionError> {
        self.place(ws, q)?;
        let mut best = Proximity {
            distance_m: f64::INFINITY,
            link: String::new(),
            other: Closest::Nothing,
        };
        let mut best_pair: Option<(usize, Result<usize, usize>)> = None;
        let mut best_d = f64::INFINITY;
        for l in 0..self.links.len() {
            for o in 0..self.obstacles.len() {
                if self.obstacles[o].support && self.links[l].support_exempt {
                    continue;
                }
                if self.link_obstacle_bound(ws, l, o) >= best_d {
                    continue;
                }
                self.place_link(ws, l);
                for k in self.links[l].shapes.clone() {
                    if !matches!(self.shapes[k].shape, Shape::Sphere { .. })
                        && self.obstacles[o]
                            .sdf(&ws.shape_center[k])
                            .is_some_and(|d| d - self.shapes[k].radius >= best_d)
                    {
                        continue;
                    }
                    let d = self.shape_obstacle(ws, k, o, true);
                    if d < best_d {
                        best_d = d;
                        best_pair = Some((l, Ok(o)));
                    }
                }
            }
        }
        for &(a, b) in &self.self_pairs {
            let (la, lb) = (&self.links[a], &self.links[b]);
            if (ws.link_center[a] - ws.link_center[b]).norm() - la.radius - lb.radius >= best_d {
                continue;
            }
            self.place_link(ws, a);
            self.place_link(ws, b);
            for i in la.shapes.clone() {
                let (ci, ri) = (ws.shape_center[i], self.shapes[i].radius);
                if (ci - ws.link_center[b]).norm() - ri - lb.radius >= best_d {
                    continue;
                }
                for j in lb.shapes.clone() {
                    if (ci - ws.shape_center[j]).norm() - ri - self.shapes[j].radius >= best_d {
                        continue;
                    }
                    let d = self.shape_shape(ws, i, j, true);
                    if d < best_d {
                        best_d = d;
                        best_pair = Some((a, Err(b)));
                    }
                }
            }
        }
        if let Some((l, other)) = best_pair {
            best.distance_m = best_d;
            best.link = self.links[l].name.clone();
            best.other = match other {
                Ok(o) => Closest::Obstacle(self.obstacles[o].name.clone()),
                Err(b) => Closest::Link(self.links[b].name.clone()),
            };
        }
        Ok(best)
    }

    /// Conservative advancement: the largest `t*` such that every configuration `q + t·dq`,
    /// `0 ≤ t ≤ t*`, is certified free, from the clearances at `q` alone; `0` when `q` itself
    /// is in contact, `+∞` when nothing can come closer (`dq = 0`, or no pair at all).
    ///
    /// A point of link `l` moves at most `S_l t` with `S_l = Σ_{i above l} rᵢ |dqᵢ|` (the `rᵢ`
    /// of the module docs), so its pair with an obstacle, at clearance `c = d − padding`,
    /// stays apart while `t < c / S_l`. A robot–robot pair `(a, b)` changes only through the
    /// joints between its links (the joints above both move them rigidly together):
    /// `S_ab = Σ_{i between a and b} rᵢ |dqᵢ|`. `t* = min over pairs of c / S`; the pairs are
    /// culled by their bounding spheres against the running minimum.
    pub fn safe_step(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        dq: &[f64],
    ) -> Result<f64, CollisionError> {
        self.check_q(dq)?;
        self.place(ws, q)?;
        // Cumulative sweep per chain link.
        ws.sweep.iter_mut().for_each(|v| *v = 0.0);
        for (j, &c) in self.joint_child.iter().enumerate() {
            ws.sweep[c] += self.joint_reach_m[j] * dq[j].abs();
        }
        for c in 1..ws.sweep.len() {
            ws.sweep[c] += ws.sweep[c - 1];
        }
        let pad = self.padding_m;
        let mut best = f64::INFINITY;
        for l in 0..self.links.len() {
            let link = &self.links[l];
            let sl = ws.sweep[link.chain_link];
            for o in 0..self.obstacles.len() {
                let ob = &self.obstacles[o];
                if ob.support && link.support_exempt {
                    continue;
                }
                let bound = self.link_obstacle_bound(ws, l, o) - pad;
                if bound > 0.0 && bound >= best * sl {
                    continue;
                }
                self.place_link(ws, l);
                for k in link.shapes.clone() {
                    if !matches!(self.shapes[k].shape, Shape::Sphere { .. })
                        && ob
                            .sdf(&ws.shape_center[k])
                            .is_some_and(|d| d - self.shapes[k].radius - pad >= best * sl)
                    {
                        continue;
                    }
                    let c = self.shape_obstacle(ws, k, o, true) - pad;
                    if c <= 0.0 {
                        return Ok(0.0);
                    }
                    best = best.min(c / sl);
                }
            }
        }
        for &(a, b) in &self.self_pairs {
            let (la, lb) = (&self.links[a], &self.links[b]);
            let (ca, cb) = (la.chain_link, lb.chain_link);
            let s = (ws.sweep[ca.max(cb)] - ws.sweep[ca.min(cb)]).max(0.0);
            let bound =
                (ws.link_center[a] - ws.link_center[b]).norm() - la.radius - lb.radius - pad;
            if bound > 0.0 && bound >= best * s {
                continue;
            }
            self.place_link(ws, a);
            self.place_link(ws, b);
            for i in la.shapes.clone() {
                let (ci, ri) = (ws.shape_center[i], self.shapes[i].radius);
                if (ci - ws.link_center[b]).norm() - ri - lb.radius - pad >= best * s {
                    continue;
                }
                for j in lb.shapes.clone() {
                    if (ci - ws.shape_center[j]).norm() - ri - self.shapes[j].radius - pad
                        >= best * s
                    {
                        continue;
                    }
                    let c = self.shape_shape(ws, i, j, true) - pad;
                    if c <= 0.0 {
                        return Ok(0.0);
                    }
                    best = best.min(c / s);
                }
            }
        }
        Ok(best)
    }

    /// The number of intervals [`Self::motion_valid`] splits `q0 → q1` into (≥ 1).
    pub fn motion_intervals(&self, q0: &[f64], q1: &[f64]) -> Result<usize, CollisionError> {
        self.check_q(q0)?;
        self.check_q(q1)?;
        let sweep: f64 = q0
            .iter()
            .zip(q1)
            .zip(&self.joint_reach_m)
            .map(|((a, b), r)| (b - a).abs() * r)
            .sum();
        Ok(((sweep / self.motion_resolution_m).ceil() as usize).max(1))
    }

    /// Whether every configuration of the joint-space segment `q0 → q1` is free, checked so
    /// that no collision point moves more than `motion_resolution_m` between checks (both
    /// ends included).
    pub fn motion_valid(
        &self,
        ws: &mut CollisionWorkspace,
        q0: &[f64],
        q1: &[f64],
    ) -> Result<bool, CollisionError> {
        let n = self.motion_intervals(q0, q1)?;
        let mut q = std::mem::take(&mut ws.q);
        let mut at = |ws: &mut CollisionWorkspace, k: usize| -> Result<bool, CollisionError> {
            let t = k as f64 / n as f64;
            for ((v, a), b) in q.iter_mut().zip(q0).zip(q1) {
                *v = a + (b - a) * t;
            }
            if k == n {
                q.copy_from_slice(q1);
            }
            self.is_valid(ws, &q)
        };
        let result = (|| {
            if !at(ws, 0)? || !at(ws, n)? {
                return Ok(false);
            }
            // Bisection order: step 2^m, odd multiples, m descending.
            let mut stride = n.next_power_of_two();
            while stride > 1 {
                let half = stride / 2;
                let mut k = half;
                while k < n {
                    if !at(ws, k)? {
                        return Ok(false);
                    }
                    k += stride;
                }
                stride = half;
            }
            Ok(true)
        })();
        ws.q = q;
        result
    }

    /// [`Self::is_valid`] of each configuration of a row-major `(N, dof)` batch into `out`.
    pub fn are_valid(
        &self,
        ws: &mut CollisionWorkspace,
        qs: &[f64],
        out: &mut [bool],
    ) -> Result<(), CollisionError> {
        let n = self.batch_len(qs, out.len())?;
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = self.is_valid(ws, &qs[i * self.dof()..(i + 1) * self.dof()])?;
        }
        Ok(())
    }

    /// [`Self::min_distance`] of each configuration of a row-major `(N, dof)` batch.
    pub fn min_distances(
        &self,
        ws: &mut CollisionWorkspace,
        qs: &[f64],
    ) -> Result<Vec<Proximity>, CollisionError> {
        let n = self.batch_len(qs, usize::MAX)?;
        (0..n)
            .map(|i| self.min_distance(ws, &qs[i * self.dof()..(i + 1) * self.dof()]))
            .collect()
    }

    /// [`Self::motion_valid`] of each segment `q0s[i] → q1s[i]` of two `(N, dof)` batches.
    pub fn motions_valid(
        &self,
        ws: &mut CollisionWorkspace,
        q0s: &[f64],
        q1s: &[f64],
        out: &mut [bool],
    ) -> Result<(), CollisionError> {
        let n = self.batch_len(q0s, out.len())?;
        if q1s.len() != q0s.len() {
            return Err(CollisionError::RaggedBatch {
                len: q1s.len(),
                dof: self.dof(),
            });
        }
        let d = self.dof();
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = self.motion_valid(ws, &q0s[i * d..(i + 1) * d], &q1s[i * d..(i + 1) * d])?;
        }
        Ok(())
    }

    fn batch_len(&self, qs: &[f64], out_len: usize) -> Result<usize, CollisionError> {
        let d = self.dof();
        if d == 0 || qs.len() % d != 0 {
            return Err(CollisionError::RaggedBatch {
                len: qs.len(),
                dof: d,
            });
        }
        let n = qs.len() / d;
        if out_len != usize::MAX && out_len != n {
            return Err(CollisionError::InvalidOption(format!(
                "output has {out_len} entries for {n} configurations"
            )));
        }
        Ok(n)
    }

    /// The model with another scene (same robot geometry and options).
    pub fn with_scene(&self, scene: &Scene) -> Result<Self, CollisionError> {
        let mut m = self.clone();
        m.obstacles = compile_obstacles(scene)?;
        Ok(m)
    }
}

/// The query form of a scene's obstacles (inverse poses, parry shapes).
fn compile_obstacles(scene: &Scene) -> Result<Vec<StaticObstacle>, CollisionError> {
    let mut obstacles = Vec::with_capacity(scene.obstacles.len());
    for o in &scene.obstacles {
        let (parry, r) = o
            .shape
            .to_parry(false)
            .map_err(|m| crate::SceneError::field(format!("obstacle `{}`", o.name), m))?;
        let inv = o.pose.inverse();
        obstacles.push(StaticObstacle {
            name: o.name.clone(),
            shape: o.shape.clone(),
            inv_rot: inv.rotation.to_rotation_matrix().into_inner(),
            inv_trans: inv.translation.vector,
            pose: o.pose,
            parry_pose: to_parry_pose(&(o.pose * r)),
            parry,
            support: o.support,
        });
    }
    Ok(obstacles)
}

/// parry's distance (0 on overlap), or, with `signed`, minus the penetration depth.
fn parry_distance(
    p1: &parry3d::math::Pose,
    s1: &SharedShape,
    p2: &parry3d::math::Pose,
    s2: &SharedShape,
    signed: bool,
) -> f64 {
    let d = parry3d::query::distance(p1, s1.as_ref(), p2, s2.as_ref())
        .map(|d| d.distance as f64)
        .unwrap_or_else(|_| {
            // Unsupported pair (not among URDF/MoveIt shapes): a boolean test.
            let hit = parry3d::query::intersection_test(p1, s1.as_ref(), p2, s2.as_ref())
                .is_ok_and(|i| i.intersecting);
            if hit {
                0.0
            } else {
                f64::INFINITY
            }
        });
    if signed && d <= 0.0 {
        if let Ok(Some(c)) = parry3d::query::contact(p1, s1.as_ref(), p2, s2.as_ref(), 0.0) {
            return (c.dist as f64).min(0.0);
        }
    }
    d
}
