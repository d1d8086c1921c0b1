//! [`CollisionModel`]: the one collision model of a robot in a scene. Every question about
//! contact — the simulator's, the planners', Python's — is answered here.
//!
//! **Model and workspace.** The model is constant (robot chain, link shapes, obstacles, the
//! pairs to test) and shareable between threads; each caller owns a [`CollisionWorkspace`]
//! (link poses, shape centres) that the queries reuse, so no query allocates (except
//! `min_distance`'s names, and `motion_valid` growing its record of certified configurations
//! for a longer segment than before).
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
//! [`Shape::signed_distance`] in `f64`; every other pair goes through parry (GJK/EPA, `f32`),
//! triangle meshes as surfaces.
//!
//! **Culls** (none changes a closed-form answer; see `bounds` for the parry pairs). Per
//! configuration the chain is placed by rotation-matrix FK ([`Robot::link_frames_into`]).
//! Each link has a bounding ball; against the obstacles it is tested first by the L∞
//! distance of its centre to world AABBs (no rotation, no square root) — the union box of a
//! chunk of four neighbouring obstacles, then each member's — then by the exact signed
//! distance of its centre; only then are its shapes placed and tested, its spheres in one
//! branch-free loop per obstacle kind. Robot–robot pairs: a pair of sphere-only links one or
//! two revolute joints apart first looks up a precomputed lower bound of its distance over a
//! grid of those joints (`pair_table`: the Panda's wrist against its hand and fingers, close
//! in most configurations); then link balls, each shape's ball against the other link's, and
//! the shape pairs, squared distances first. A pair parry
//! would answer (cylinders, capsules, boxes, meshes) is first bounded in closed form (capsule,
//! separating-axis and alternating-projection lower bounds, `bounds`): it is skipped when the lower bound clears
//! the threshold by `PARRY_MARGIN_M` (0.1 mm), and in contact tests called touching when an
//! upper bound shows 2 mm of overlap. parry's distances are never short (its witnesses are
//! points of the shapes) but its GJK sometimes reports 0 for pairs millimetres apart (1 in
//! ~30,000 near-contact poses of a cylinder and a box, up to 6.9 mm); most of those pairs no
//! longer reach it, and where one does (its lower bound within 0.1 mm of the threshold), an
//! answer of parry's below the closed-form lower bound is replaced by that bound: these are
//! the ways the culls change an answer.
//!
//! **Motions.** [`CollisionModel::motion_valid`] checks the joint-space segment `q0 → q1` at
//! `n + 1` evenly spaced configurations, `n = ⌈Σᵢ rᵢ |Δqᵢ| / motion_resolution_m⌉`, where `rᵢ`
//! bounds the distance from joint `i`'s axis to any collision point below it (sum of the link
//! offsets after it plus the shape's offset and bounding radius). `Σᵢ rᵢ |Δqᵢ|` bounds how far
//! any point of the robot moves along the segment, so no collision point moves more than
//! `motion_resolution_m` (default 3 mm) between two checks. The configurations are visited in
//! bisection order (ends, middle, quarters, ...) so a colliding segment fails early; for a
//! spherized robot among primitives, a visited configuration's clearance proves its
//! neighbours free (see [`CollisionModel::motion_valid`]).

mod lever;
mod nearest;
mod pair_table;
pub use nearest::NearestObstacle;
use pair_table::{PairSource, PairTable};

use std::sync::Arc;

use m2acd_kinematics::Robot;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use parry3d::shape::SharedShape;

use crate::bounds::{
    box_swept_refined, box_swept_upper, swept_swept_refined, swept_swept_upper, Swept,
};
use crate::error::CollisionError;
use crate::geometry::{srdf_disabled_pairs, RobotGeometry};
use crate::scene::Scene;
use crate::shape::{fmax, fmin, sdf_box, sdf_capsule, sdf_cylinder, sdf_sphere, Shape};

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

/// How far a closed-form lower bound must clear the threshold before a pair that parry would
/// answer is skipped: parry works in `f32` and its distances are good to ~1e-6 m, so a pair
/// whose bound clears the threshold by this much is one parry would also call clear.
const PARRY_MARGIN_M: f64 = 1e-4;
/// How far a bounding-ball cull in front of a closed-form test must clear the threshold
/// (covers the round-off of the ball sums, so the cull never hides a pair the exact test
/// would find).
const CULL_EPS_M: f64 = 1e-9;
/// How far a closed-form upper bound must be below zero before a contact test calls a parry
/// pair touching without asking parry: with 2 mm of overlap parry's GJK cannot end anywhere
/// but at "intersecting" (its touching tolerance is ~1e-3 of the shapes' size).
const OVERLAP_MARGIN_M: f64 = 2e-3;

#[derive(Debug, Clone)]
struct RobotShape {
    link: usize,
    /// Pose in the chain link's frame.
    local: Isometry3<f64>,
    /// `local`'s rotation as a matrix.
    local_rot: Matrix3<f64>,
    /// `local`'s `z` axis (a cylinder's or capsule's axis) in the chain link's frame.
    local_axis: Vector3<f64>,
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
    /// The link's shapes, its spheres first: `shapes.start..spheres_end` are spheres.
    shapes: std::ops::Range<usize>,
    spheres_end: usize,
    /// Bounding sphere in the chain link's frame.
    center: Vector3<f64>,
    radius: f64,
    support_exempt: bool,
}

/// An obstacle's closed form, matched once per obstacle rather than once per test.
#[derive(Debug, Clone, Copy)]
enum Sdf {
    Box([f64; 3]),
    Sphere(f64),
    Cylinder(f64, f64),
    Capsule(f64, f64),
    Mesh,
}

impl Sdf {
    fn of(shape: &Shape) -> Self {
        match *shape {
            Shape::Box { half_extents_m } => Sdf::Box(half_extents_m),
            Shape::Sphere { radius_m } => Sdf::Sphere(radius_m),
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => Sdf::Cylinder(radius_m, half_height_m),
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => Sdf::Capsule(radius_m, half_height_m),
            Shape::Mesh(_) => Sdf::Mesh,
        }
    }
}

#[derive(Debug, Clone)]
struct StaticObstacle {
    name: String,
    shape: Shape,
    sdf: Sdf,
    /// `p_local = inv_rot · p + inv_trans`.
    inv_rot: Matrix3<f64>,
    inv_trans: Vector3<f64>,
    /// The pose's rotation as a matrix.
    rot: Matrix3<f64>,
    pose: Isometry3<f64>,
    parry: SharedShape,
    parry_pose: parry3d::math::Pose,
    support: bool,
}

/// Four obstacles' world AABBs by coordinate (centres `c`, half extents `e`; padding slots
/// are boxes far away) and the AABB of the four (`union_c`, `union_e`).
#[derive(Debug, Clone, Copy)]
struct AabbChunk {
    c: [[f64; 4]; 3],
    e: [[f64; 4]; 3],
    union_c: [f64; 3],
    union_e: [f64; 3],
}

/// The obstacles' world AABBs in chunks of four neighbours (grouped along the axis their
/// centres spread most), so a link far from a whole chunk costs one test.
#[derive(Debug, Clone, Default)]
struct ObstacleAabbs {
    chunks: Vec<AabbChunk>,
    /// The slot (`4 · chunk + lane`) of each obstacle.
    slot: Vec<usize>,
}

impl ObstacleAabbs {
    fn of(obstacles: &[StaticObstacle]) -> Self {
        let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = obstacles.iter().map(|o| o.aabb()).collect();
        let spread = |k: usize| {
            let lo = boxes.iter().map(|b| b.0[k]).fold(f64::INFINITY, f64::min);
            let hi = boxes
                .iter()
                .map(|b| b.0[k])
                .fold(f64::NEG_INFINITY, f64::max);
            hi - lo
        };
        let axis = (0..3)
            .max_by(|&a, &b| spread(a).total_cmp(&spread(b)))
            .unwrap_or(0);
        let mut order: Vec<usize> = (0..boxes.len()).collect();
        order.sort_by(|&a, &b| boxes[a].0[axis].total_cmp(&boxes[b].0[axis]));
        let mut slot = vec![0; boxes.len()];
        let chunks = order
            .chunks(4)
            .enumerate()
            .map(|(k, members)| {
                let mut ch = AabbChunk {
                    c: [[1e30; 4]; 3],
                    e: [[0.0; 4]; 3],
                    union_c: [0.0; 3],
                    union_e: [0.0; 3],
                };
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for (lane, &o) in members.iter().enumerate() {
                    slot[o] = 4 * k + lane;
                    let (c, e) = boxes[o];
                    for i in 0..3 {
                        ch.c[i][lane] = c[i];
                        ch.e[i][lane] = e[i];
                        lo[i] = lo[i].min(c[i] - e[i]);
                        hi[i] = hi[i].max(c[i] + e[i]);
                    }
                }
                for i in 0..3 {
                    ch.union_c[i] = (lo[i] + hi[i]) / 2.0;
                    // Rounded outwards: the union must contain its members.
                    ch.union_e[i] = (hi[i] - lo[i]) / 2.0 * (1.0 + 1e-12) + 1e-12;
                }
                ch
            })
            .collect();
        Self { chunks, slot }
    }

    /// Number of slots (obstacles and padding).
    fn len(&self) -> usize {
        4 * self.chunks.len()
    }
}

/// L∞ distance from `(x, y, z)` to the box `(c, e)` (negative inside).
#[inline(always)]
fn linf(x: f64, y: f64, z: f64, c: &[f64; 3], e: &[f64; 3]) -> f64 {
    let dx = (x - c[0]).abs() - e[0];
    let dy = (y - c[1]).abs() - e[1];
    let dz = (z - c[2]).abs() - e[2];
    fmax(fmax(dx, dy), dz)
}

impl StaticObstacle {
    /// World AABB: centre and half extents.
    fn aabb(&self) -> (Vector3<f64>, Vector3<f64>) {
        let c = self.pose.translation.vector;
        let r = &self.rot;
        let swept = |hh: f64, rad: f64, cylinder: bool| {
            Vector3::from_fn(|i, _| {
                let a = r[(i, 2)];
                let across = if cylinder {
                    (1.0 - a * a).max(0.0).sqrt()
                } else {
                    1.0
                };
                hh * a.abs() + rad * across
            })
        };
        match (&self.sdf, &self.shape) {
            (Sdf::Box(h), _) => (c, r.abs() * Vector3::from(*h)),
            (Sdf::Sphere(rad), _) => (c, Vector3::repeat(*rad)),
            (Sdf::Cylinder(rad, hh), _) => (c, swept(*hh, *rad, true)),
            (Sdf::Capsule(rad, hh), _) => (c, swept(*hh, *rad, false)),
            (Sdf::Mesh, Shape::Mesh(m)) => {
                let mut lo = Vector3::repeat(f64::INFINITY);
                let mut hi = Vector3::repeat(f64::NEG_INFINITY);
                for v in &m.vertices_m {
                    let w = self.pose * Point3::new(v[0], v[1], v[2]);
                    lo = lo.inf(&w.coords);
                    hi = hi.sup(&w.coords);
                }
                ((lo + hi) / 2.0, (hi - lo) / 2.0)
            }
            (Sdf::Mesh, _) => unreachable!("Sdf::Mesh comes from Shape::Mesh"),
        }
    }

    #[inline(always)]
    fn local(&self, x: f64, y: f64, z: f64) -> (f64, f64, f64) {
        let m = &self.inv_rot;
        let t = &self.inv_trans;
        (
            m[(0, 0)] * x + m[(0, 1)] * y + m[(0, 2)] * z + t.x,
            m[(1, 0)] * x + m[(1, 1)] * y + m[(1, 2)] * z + t.y,
            m[(2, 0)] * x + m[(2, 1)] * y + m[(2, 2)] * z + t.z,
        )
    }

    /// Signed distance from a world point; `None` for meshes.
    #[inline]
    fn sdf_at(&self, x: f64, y: f64, z: f64) -> Option<f64> {
        let (x, y, z) = self.local(x, y, z);
        Some(match self.sdf {
            Sdf::Box(h) => sdf_box(&h, x, y, z),
            Sdf::Sphere(r) => sdf_sphere(r, x, y, z),
            Sdf::Cylinder(r, h) => sdf_cylinder(r, h, x, y, z),
            Sdf::Capsule(r, h) => sdf_capsule(r, h, x, y, z),
            Sdf::Mesh => return None,
        })
    }

    /// The obstacle as a capsule/cylinder, if it is one.
    fn swept(&self) -> Option<Swept> {
        let (radius, half_height, cylinder) = match self.sdf {
            Sdf::Cylinder(r, h) => (r, h, true),
            Sdf::Capsule(r, h) => (r, h, false),
            _ => return None,
        };
        Some(Swept {
            center: self.pose.translation.vector,
            axis: self.rot.column(2).into_owned(),
            half_height,
            radius,
            cylinder,
        })
    }
}

/// Scratch of the queries, and the hint `safe_step` leaves for the next call: create one with
/// [`CollisionModel::workspace`] per thread.
#[derive(Debug, Clone)]
pub struct CollisionWorkspace {
    /// Chain link frames of the placed configuration (`[R | t]`, rows first).
    frames: Vec<[f64; 12]>,
    /// The same as isometries, computed only when a parry query needs them (`iso_ok`).
    chain: Vec<Isometry3<f64>>,
    iso_ok: bool,
    /// The placed configuration.
    q_placed: Vec<f64>,
    /// Link bounding-sphere centres, by coordinate.
    link_x: Vec<f64>,
    link_y: Vec<f64>,
    link_z: Vec<f64>,
    /// Shape centres, by coordinate (valid for the links with `placed`).
    shape_x: Vec<f64>,
    shape_y: Vec<f64>,
    shape_z: Vec<f64>,
    /// Shapes of link `l` placed for the current configuration when `placed[l]`.
    placed: Vec<bool>,
    /// Lower bounds of link–obstacle distances (a row of `aabbs.len()` per link).
    bound: Vec<f64>,
    /// Whether a link's row has a candidate.
    near: Vec<bool>,
    q: Vec<f64>,
    /// Configurations of the segment [`CollisionModel::motion_valid`] has shown free.
    certified: Vec<bool>,
    /// `sweep[c]`: Σ rᵢ|Δqᵢ| over the joints above chain link `c` ([`CollisionModel::safe_step`]).
    sweep: Vec<f64>,
    /// Set by [`CollisionModel::safe_step`] (parry's positive distances can be long): pairs
    /// with closed-form bounds report their lower bound without asking parry, the others a
    /// shortened parry distance.
    lower_bounds_only: bool,
    /// The link–obstacle pair that limited the last [`CollisionModel::safe_step`] (or touched):
    /// tested first by the next one, whose culls it tightens (consecutive steps along a segment
    /// are usually limited by the same pair). A hint: where every pair's value is at least its
    /// cull bounds — exact sphere distances, every pair of a spherized robot — the step does not
    /// depend on it. A refined cylinder bound or a shortened parry distance can lie below a
    /// cull bound; then the order the pairs are visited in can change the step's last digits
    /// (it stays conservative, and a fixed sequence of queries gives the same steps).
    step_hint: Option<(usize, usize)>,
    /// `(A_l, B_l)` of link `l`'s displacement bound in [`CollisionModel::safe_step`], once
    /// the current call has computed it.
    lever: Vec<Option<(f64, f64)>>,
}

/// The positive root `t` of `B t² + A t = c` (the step a displacement bound `A t + B t²`
/// allows at clearance `c`; [`CollisionModel::link_lever`]), in the form without
/// cancellation.
#[inline]
fn lever_step((a, b): (f64, f64), c: f64) -> f64 {
    if c == f64::INFINITY {
        // Nothing within reach (a distance capped at +∞): no limit, and no `0 · ∞` below.
        return f64::INFINITY;
    }
    2.0 * c / (a + (a * a + 4.0 * b * c).sqrt())
}

/// The step of [`CollisionModel::safe_step`] that a pair of sweep `s` and lever `(A, B)` (if
/// known) allows at clearance `c`: both bounds hold, so the larger step does.
#[inline]
fn pair_step(c: f64, s: f64, lever: Option<(f64, f64)>) -> f64 {
    let linear = c / s;
    lever.map_or(linear, |ab| linear.max(lever_step(ab, c)))
}

/// The distance below which a pair of sweep `s` and lever `(A, B)` (if known) lowers the
/// running minimum step `best` of [`CollisionModel::safe_step`] or touches: the pair's
/// clearance `c` gives the step `max(c / s, t_q(c))` (`t_q` of [`lever_step`]), which is below
/// `best` only if `c < s · best` and `c < A best + B best²`.
#[inline]
fn lever_limit(pad: f64, best: f64, s: f64, lever: Option<(f64, f64)>) -> f64 {
    if s <= 0.0 {
        return pad;
    }
    let linear = s * best;
    match lever {
        Some((a, b)) if best.is_finite() => pad + linear.min(a * best + b * best * best),
        _ => pad + linear,
    }
}

/// The collision model of a robot in a scene; see the module docs.
#[derive(Debug, Clone)]
pub struct CollisionModel {
    robot: Robot,
    links: Vec<RobotLink>,
    shapes: Vec<RobotShape>,
    /// Shape centres in their chain link's frame and bounding radii (exact for spheres), by
    /// coordinate.
    shape_lx: Vec<f64>,
    shape_ly: Vec<f64>,
    shape_lz: Vec<f64>,
    shape_r: Vec<f64>,
    /// Link bounding radii.
    link_r: Vec<f64>,
    obstacles: Vec<StaticObstacle>,
    aabbs: ObstacleAabbs,
    self_pairs: Vec<(usize, usize)>,
    /// `(R_a + R_b + padding + CULL_EPS_M)²` of each self pair's link balls.
    self_pair_reach2: Vec<f64>,
    /// Each self pair's clearance table, where it has one (`pair_table`).
    self_pair_tables: Arc<Vec<Option<PairTable>>>,
    padding_m: f64,
    motion_resolution_m: f64,
    /// `rᵢ` of the module docs, m per rad (m per m for prismatic joints).
    joint_reach_m: Vec<f64>,
    /// Every tested pair has a closed form (robot spheres only, no obstacle meshes), so
    /// clearances are exact and motions can be certified by them.
    closed_form: bool,
    /// The chain link each joint moves (its child).
    joint_child: Vec<usize>,
    /// Each joint's unit axis in its child link's frame.
    joint_axis: Vec<[f64; 3]>,
    /// Every joint is revolute: [`CollisionModel::safe_step`] can use the levers of the
    /// configuration (see there).
    all_revolute: bool,
}

fn to_parry_pose(iso: &Isometry3<f64>) -> parry3d::math::Pose {
    let q = iso.rotation.quaternion();
    let t = iso.translation.vector;
    parry3d::math::Pose::from_parts(
        parry3d::math::Vector::new(t.x as f32, t.y as f32, t.z as f32),
        parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

/// `p = R · l + t` for the points `l` into `p` (frame `[R | t]` rows first).
#[inline]
fn place_points(
    f: &[f64; 12],
    (lx, ly, lz): (&[f64], &[f64], &[f64]),
    (px, py, pz): (&mut [f64], &mut [f64], &mut [f64]),
) {
    let n = lx.len();
    let (ly, lz, px, py, pz) = (&ly[..n], &lz[..n], &mut px[..n], &mut py[..n], &mut pz[..n]);
    for i in 0..n {
        let (x, y, z) = (lx[i], ly[i], lz[i]);
        px[i] = f[0] * x + f[1] * y + f[2] * z + f[3];
        py[i] = f[4] * x + f[5] * y + f[6] * z + f[7];
        pz[i] = f[8] * x + f[9] * y + f[10] * z + f[11];
    }
}

/// The rotation of a frame `[R | t]` (rows first).
fn frame_rot(f: &[f64; 12]) -> Matrix3<f64> {
    Matrix3::new(f[0], f[1], f[2], f[4], f[5], f[6], f[8], f[9], f[10])
}

/// `sdf(obstacle frame point) − r` of spheres `range` (placed) against obstacle `ob`, into
/// `f`'s reduction: the loop is branch-free over the shape arrays so it vectorises.
#[inline(always)]
fn spheres_fold<F: Fn(f64, f64, f64) -> f64>(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    rs: &[f64],
    ob: &StaticObstacle,
    sdf: F,
) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..xs.len().min(ys.len()).min(zs.len()).min(rs.len()) {
        let (x, y, z) = ob.local(xs[i], ys[i], zs[i]);
        best = fmin(best, sdf(x, y, z) - rs[i]);
    }
    best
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
            // Spheres first: the loops test them together.
            let mut own: Vec<_> = gl.shapes.iter().collect();
            own.sort_by_key(|s| !matches!(s.shape, Shape::Sphere { .. }));
            for s in own {
                let local = gl.offset * s.origin;
                let (parry, r) = s.shape.to_parry(true).map_err(|m| {
                    crate::SceneError::field(format!("link `{}` collision", gl.name), m)
                })?;
                shapes.push(RobotShape {
                    link: li,
                    local,
                    local_rot: local.rotation.to_rotation_matrix().into_inner(),
                    local_axis: local.rotation * Vector3::z(),
                    parry_local: local * r,
                    radius: s.shape.bounding_radius_m(),
                    shape: s.shape.clone(),
                    parry,
                });
            }
            // Bounding sphere: centred on the mean of the shape centres.
            let range = start..shapes.len();
            let spheres_end = start
                + shapes[range.clone()]
                    .iter()
                    .take_while(|s| matches!(s.shape, Shape::Sphere { .. }))
                    .count();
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
                spheres_end,
                center,
                radius,
                support_exempt: exempt.contains(&gl.name),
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

        let self_pair_reach2 = self_pairs
            .iter()
            .map(|&(a, b)| {
                (links[a].radius + links[b].radius + options.padding_m + CULL_EPS_M).powi(2)
            })
            .collect();
        let source = PairSource {
            robot,
            links: &links,
            shapes: &shapes,
            joint_child: &child,
            step_m: &step,
        };
        let self_pair_tables = Arc::new(
            self_pairs
                .iter()
                .map(|&(a, b)| source.table(a, b))
                .collect(),
        );
        Ok(Self {
            robot: robot.clone(),
            shape_lx: shapes.iter().map(|s| s.local.translation.x).collect(),
            shape_ly: shapes.iter().map(|s| s.local.translation.y).collect(),
            shape_lz: shapes.iter().map(|s| s.local.translation.z).collect(),
            shape_r: shapes.iter().map(|s| s.radius).collect(),
            link_r: links.iter().map(|l| l.radius).collect(),
            links,
            shapes,
            aabbs: ObstacleAabbs::of(&obstacles),
            obstacles,
            self_pair_reach2,
            self_pairs,
            self_pair_tables,
            padding_m: options.padding_m,
            motion_resolution_m: options.motion_resolution_m,
            joint_reach_m,
            closed_form: false,
            joint_child: child,
            joint_axis: robot.joint_axes_in_child(),
            all_revolute: kinds
                .iter()
                .all(|k| *k == m2acd_kinematics::JointKind::Revolute),
        }
        .with_closed_form())
    }

    /// A workspace for this model's queries.
    pub fn workspace(&self) -> CollisionWorkspace {
        let n = self.robot.link_names().len();
        let (nl, ns) = (self.links.len(), self.shapes.len());
        CollisionWorkspace {
            frames: vec![[0.0; 12]; n],
            chain: vec![Isometry3::identity(); n],
            iso_ok: false,
            q_placed: vec![0.0; self.robot.dof()],
            link_x: vec![0.0; nl],
            link_y: vec![0.0; nl],
            link_z: vec![0.0; nl],
            shape_x: vec![0.0; ns],
            shape_y: vec![0.0; ns],
            shape_z: vec![0.0; ns],
            placed: vec![false; nl],
            bound: vec![0.0; self.aabbs.len() * nl],
            near: vec![false; nl],
            q: vec![0.0; self.robot.dof()],
            certified: Vec::new(),
            sweep: vec![0.0; n],
            lower_bounds_only: false,
            step_hint: None,
            lever: vec![None; nl],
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

    /// FK into the workspace (rotation-matrix form) and the link bounding-sphere centres.
    fn place(&self, ws: &mut CollisionWorkspace, q: &[f64]) -> Result<(), CollisionError> {
        self.check_q(q)?;
        self.robot.link_frames_into(q, &mut ws.frames)?;
        ws.q_placed.copy_from_slice(q);
        ws.iso_ok = false;
        for (k, l) in self.links.iter().enumerate() {
            let (f, c) = (&ws.frames[l.chain_link], &l.center);
            ws.link_x[k] = f[0] * c.x + f[1] * c.y + f[2] * c.z + f[3];
            ws.link_y[k] = f[4] * c.x + f[5] * c.y + f[6] * c.z + f[7];
            ws.link_z[k] = f[8] * c.x + f[9] * c.y + f[10] * c.z + f[11];
        }
        ws.placed.iter_mut().for_each(|p| *p = false);
        Ok(())
    }

    /// The chain as isometries, for parry (the quaternion FK of `Robot::link_poses_into`).
    fn ensure_isometries(&self, ws: &mut CollisionWorkspace) {
        if !ws.iso_ok {
            self.robot
                .link_poses_into(&ws.q_placed, &mut ws.chain)
                .expect("the placed configuration was checked");
            ws.iso_ok = true;
        }
    }

    #[inline]
    fn place_link(&self, ws: &mut CollisionWorkspace, l: usize) {
        if ws.placed[l] {
            return;
        }
        let link = &self.links[l];
        let c = link.chain_link;
        let f = ws.frames[c];
        let range = link.shapes.clone();
        place_points(
            &f,
            (
                &self.shape_lx[range.clone()],
                &self.shape_ly[range.clone()],
                &self.shape_lz[range.clone()],
            ),
            (
                &mut ws.shape_x[range.clone()],
                &mut ws.shape_y[range.clone()],
                &mut ws.shape_z[range],
            ),
        );
        ws.placed[l] = true;
    }

    #[inline]
    fn shape_center(&self, ws: &CollisionWorkspace, k: usize) -> Vector3<f64> {
        Vector3::new(ws.shape_x[k], ws.shape_y[k], ws.shape_z[k])
    }

    #[inline]
    fn link_center(&self, ws: &CollisionWorkspace, l: usize) -> Vector3<f64> {
        Vector3::new(ws.link_x[l], ws.link_y[l], ws.link_z[l])
    }

    /// Self pair `k`'s clearance-table bound at the placed configuration (`−∞` without a
    /// table): the pair's signed distance is at least this.
    #[inline]
    fn self_pair_bound(&self, ws: &CollisionWorkspace, k: usize) -> f64 {
        match &self.self_pair_tables[k] {
            Some(t) => t.lower_bound(&ws.q_placed),
            None => f64::NEG_INFINITY,
        }
    }

    /// World rotation of robot shape `k`.
    fn shape_rot(&self, ws: &CollisionWorkspace, k: usize) -> Matrix3<f64> {
        let s = &self.shapes[k];
        frame_rot(&ws.frames[self.links[s.link].chain_link]) * s.local_rot
    }

    /// World point `p` in the frame of robot shape `k` (placed).
    fn to_shape_frame(&self, ws: &CollisionWorkspace, k: usize, p: &Vector3<f64>) -> Point3<f64> {
        Point3::from(self.shape_rot(ws, k).transpose() * (p - self.shape_center(ws, k)))
    }

    /// Robot shape `k` (placed) as a capsule/cylinder in the world, if it is one.
    fn shape_swept(&self, ws: &CollisionWorkspace, k: usize) -> Option<Swept> {
        let (radius, half_height, cylinder) = match self.shapes[k].shape {
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => (radius_m, half_height_m, true),
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => (radius_m, half_height_m, false),
            _ => return None,
        };
        let s = &self.shapes[k];
        Some(Swept {
            center: self.shape_center(ws, k),
            axis: frame_rot(&ws.frames[self.links[s.link].chain_link]) * s.local_axis,
            half_height,
            radius,
            cylinder,
        })
    }

    /// Closed-form lower and upper bounds of the signed distance of robot shape `k`
    /// (placed) and obstacle `o`, for the pairs parry answers (`(−∞, +∞)` where there are
    /// none); the lower bound is refined until it exceeds `target` where that is possible.
    fn shape_obstacle_bounds(
        &self,
        ws: &CollisionWorkspace,
        k: usize,
        o: usize,
        target: f64,
    ) -> Option<(f64, f64)> {
        let ob = &self.obstacles[o];
        if let Some(s) = self.shape_swept(ws, k) {
            if let Sdf::Box(h) = ob.sdf {
                let local = Swept {
                    center: ob.inv_rot * s.center + ob.inv_trans,
                    axis: ob.inv_rot * s.axis,
                    ..s
                };
                return Some((
                    box_swept_refined(&h, &local, target),
                    box_swept_upper(&h, &local),
                ));
            }
            if let Some(t) = ob.swept() {
                return Some((
                    swept_swept_refined(&s, &t, target),
                    swept_swept_upper(&s, &t),
                ));
            }
        } else if let (Shape::Box { half_extents_m }, Some(t)) = (&self.shapes[k].shape, ob.swept())
        {
            let rt = self.shape_rot(ws, k).transpose();
            let local = Swept {
                center: rt * (t.center - self.shape_center(ws, k)),
                axis: rt * t.axis,
                ..t
            };
            return Some((
                box_swept_refined(half_extents_m, &local, target),
                box_swept_upper(half_extents_m, &local),
            ));
        }
        None
    }

    /// The same for robot shapes `a` and `b` (both placed).
    fn shape_shape_bounds(
        &self,
        ws: &CollisionWorkspace,
        a: usize,
        b: usize,
        target: f64,
    ) -> Option<(f64, f64)> {
        let (sa, sb) = (self.shape_swept(ws, a), self.shape_swept(ws, b));
        let (s, other) = match (sa, sb) {
            (Some(sa), Some(sb)) => {
                return Some((
                    swept_swept_refined(&sa, &sb, target),
                    swept_swept_upper(&sa, &sb),
                ));
            }
            (Some(s), None) => (s, b),
            (None, Some(s)) => (s, a),
            (None, None) => return None,
        };
        if let Shape::Box { half_extents_m } = &self.shapes[other].shape {
            let rt = self.shape_rot(ws, other).transpose();
            let local = Swept {
                center: rt * (s.center - self.shape_center(ws, other)),
                axis: rt * s.axis,
                ..s
            };
            Some((
                box_swept_refined(half_extents_m, &local, target),
                box_swept_upper(half_extents_m, &local),
            ))
        } else {
            None
        }
    }

    /// Signed distance between robot shape `k` (placed) and obstacle `o`; with `signed`
    /// false, parry pairs report 0 for any overlap (enough for contact tests). A parry pair
    /// whose closed-form lower bound exceeds `cutoff` by more than parry's round-off is not
    /// asked: the bound (> `cutoff`) is returned; nor, without `signed`, one whose upper bound
    /// is below `−OVERLAP_MARGIN_M`: 0 is returned, parry's answer for an overlap.
    fn shape_obstacle(
        &self,
        ws: &mut CollisionWorkspace,
        k: usize,
        o: usize,
        signed: bool,
        cutoff: f64,
    ) -> f64 {
        let s = &self.shapes[k];
        let ob = &self.obstacles[o];
        if let Shape::Sphere { radius_m } = s.shape {
            if let Some(d) = ob.sdf_at(ws.shape_x[k], ws.shape_y[k], ws.shape_z[k]) {
                return d - radius_m;
            }
        }
        if let Shape::Sphere { radius_m } = ob.shape {
            let p = self.to_shape_frame(ws, k, &ob.pose.translation.vector);
            if let Some(d) = s.shape.signed_distance(&p) {
                return d - radius_m;
            }
        }
        let bounds = self.shape_obstacle_bounds(ws, k, o, cutoff + PARRY_MARGIN_M);
        let (lower, upper) = bounds.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        if lower > cutoff + PARRY_MARGIN_M || (bounds.is_some() && rests_on_bounds(ws)) {
            return lower;
        }
        if !signed && upper < -OVERLAP_MARGIN_M {
            return 0.0;
        }
        self.ensure_isometries(ws);
        let pose = to_parry_pose(&(ws.chain[self.links[s.link].chain_link] * s.parry_local));
        parry_answer(
            ws,
            lower,
            parry_distance(&pose, &s.parry, &ob.parry_pose, &ob.parry, signed),
        )
    }

    /// Signed distance between robot shapes `a` and `b` (both placed); `cutoff` as for
    /// [`Self::shape_obstacle`].
    fn shape_shape(
        &self,
        ws: &mut CollisionWorkspace,
        a: usize,
        b: usize,
        signed: bool,
        cutoff: f64,
    ) -> f64 {
        let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
        match (&sa.shape, &sb.shape) {
            (Shape::Sphere { radius_m: ra }, Shape::Sphere { radius_m: rb }) => {
                (self.shape_center(ws, a) - self.shape_center(ws, b)).norm() - ra - rb
            }
            (Shape::Sphere { radius_m }, other) | (other, Shape::Sphere { radius_m })
                if !matches!(other, Shape::Mesh(_)) =>
            {
                let (sphere, prim) = if matches!(sa.shape, Shape::Sphere { .. }) {
                    (a, b)
                } else {
                    (b, a)
                };
                let p = self.to_shape_frame(ws, prim, &self.shape_center(ws, sphere));
                other.signed_distance(&p).unwrap_or(f64::INFINITY) - radius_m
            }
            _ => {
                let bounds = self.shape_shape_bounds(ws, a, b, cutoff + PARRY_MARGIN_M);
                let (lower, upper) = bounds.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                if lower > cutoff + PARRY_MARGIN_M || (bounds.is_some() && rests_on_bounds(ws)) {
                    return lower;
                }
                if !signed && upper < -OVERLAP_MARGIN_M {
                    return 0.0;
                }
                self.ensure_isometries(ws);
                let pa =
                    to_parry_pose(&(ws.chain[self.links[sa.link].chain_link] * sa.parry_local));
                let pb =
                    to_parry_pose(&(ws.chain[self.links[sb.link].chain_link] * sb.parry_local));
                parry_answer(
                    ws,
                    lower,
                    parry_distance(&pa, &sa.parry, &pb, &sb.parry, signed),
                )
            }
        }
    }

    /// Lower bounds of the distances of every link ball to every obstacle's AABB (the L∞
    /// distance of the ball's centre minus its radius) into `ws.bound` (a row of
    /// `aabbs.len()` slots per link), and into `ws.near` whether a link has any `≤ limit`: no
    /// rotation, no square root. A chunk of four obstacles whose union is beyond `limit`
    /// gives its union's bound to all four (a lower bound for each).
    fn link_aabb_bounds(&self, ws: &mut CollisionWorkspace, limit: f64) {
        for l in 0..self.links.len() {
            ws.near[l] = self.link_aabb_row(ws, l, limit);
        }
    }

    /// Link `l`'s row of [`Self::link_aabb_bounds`]: whether any of its bounds is `≤ limit`.
    #[inline]
    fn link_aabb_row(&self, ws: &mut CollisionWorkspace, l: usize, limit: f64) -> bool {
        let np = self.aabbs.len();
        if np == 0 {
            return false;
        }
        let (x, y, z, r) = (ws.link_x[l], ws.link_y[l], ws.link_z[l], self.link_r[l]);
        let row = &mut ws.bound[l * np..(l + 1) * np];
        let mut any = false;
        for (out, ch) in row.chunks_exact_mut(4).zip(&self.aabbs.chunks) {
            let u = linf(x, y, z, &ch.union_c, &ch.union_e) - r;
            if u > limit {
                out.iter_mut().for_each(|b| *b = u);
                continue;
            }
            for (lane, b) in out.iter_mut().enumerate() {
                let c = [ch.c[0][lane], ch.c[1][lane], ch.c[2][lane]];
                let e = [ch.e[0][lane], ch.e[1][lane], ch.e[2][lane]];
                *b = linf(x, y, z, &c, &e) - r;
                any |= *b <= limit;
            }
        }
        any
    }

    /// Obstacle `o`'s entry of link `l`'s row of [`Self::link_aabb_bounds`].
    #[inline]
    fn aabb_bound(&self, ws: &CollisionWorkspace, l: usize, o: usize) -> f64 {
        ws.bound[l * self.aabbs.len() + self.aabbs.slot[o]]
    }

    /// Lower bound of the distance between link `l`'s ball and obstacle `o`: the exact
    /// signed distance of its centre minus its radius.
    #[inline]
    fn link_ball_bound(&self, ws: &CollisionWorkspace, l: usize, o: usize) -> f64 {
        let ob = &self.obstacles[o];
        let d = match ob.sdf_at(ws.link_x[l], ws.link_y[l], ws.link_z[l]) {
            Some(d) => d,
            // Meshes: distance to the mesh's bounding ball.
            None => {
                (self.link_center(ws, l) - ob.pose.translation.vector).norm()
                    - ob.shape.bounding_radius_m()
            }
        };
        d - self.link_r[l]
    }

    /// The smallest `sdf − r` of link `l`'s spheres (placed) against obstacle `o` (not a
    /// mesh: `None`).
    #[inline]
    fn spheres_obstacle(&self, ws: &CollisionWorkspace, l: usize, o: usize) -> Option<f64> {
        let link = &self.links[l];
        let range = link.shapes.start..link.spheres_end;
        let ob = &self.obstacles[o];
        let (xs, ys, zs, rs) = (
            &ws.shape_x[range.clone()],
            &ws.shape_y[range.clone()],
            &ws.shape_z[range.clone()],
            &self.shape_r[range],
        );
        Some(match ob.sdf {
            Sdf::Box(h) => spheres_fold(xs, ys, zs, rs, ob, |x, y, z| sdf_box(&h, x, y, z)),
            Sdf::Sphere(s) => spheres_fold(xs, ys, zs, rs, ob, |x, y, z| sdf_sphere(s, x, y, z)),
            Sdf::Cylinder(s, h) => {
                spheres_fold(xs, ys, zs, rs, ob, |x, y, z| sdf_cylinder(s, h, x, y, z))
            }
            Sdf::Capsule(s, h) => {
                spheres_fold(xs, ys, zs, rs, ob, |x, y, z| sdf_capsule(s, h, x, y, z))
            }
            Sdf::Mesh => return None,
        })
    }

    /// Whether link `l` (placed) touches obstacle `o`.
    fn link_touches_obstacle(&self, ws: &mut CollisionWorkspace, l: usize, o: usize) -> bool {
        let pad = self.padding_m;
        let link = &self.links[l];
        match self.spheres_obstacle(ws, l, o) {
            Some(d) => {
                if d <= pad {
                    return true;
                }
            }
            None => {
                for k in link.shapes.start..link.spheres_end {
                    if self.shape_obstacle(ws, k, o, false, pad) <= pad {
                        return true;
                    }
                }
            }
        }
        let ob = &self.obstacles[o];
        for k in link.spheres_end..link.shapes.end {
            // The shape's bounding ball first (a cull in front of the exact test).
            if ob
                .sdf_at(ws.shape_x[k], ws.shape_y[k], ws.shape_z[k])
                .is_some_and(|d| d - self.shapes[k].radius > pad)
            {
                continue;
            }
            if self.shape_obstacle(ws, k, o, false, pad) <= pad {
                return true;
            }
        }
        false
    }

    /// The first shape of `range` (placed) whose bounding ball is within the padding of the
    /// ball `(x, y, z, r)` (`‖c − cⱼ‖ − r − rⱼ ≤ padding`, squared distances first).
    #[inline]
    fn next_ball_contact(
        &self,
        ws: &CollisionWorkspace,
        (x, y, z, r): (f64, f64, f64, f64),
        range: std::ops::Range<usize>,
    ) -> Option<usize> {
        let pad = self.padding_m;
        let (xs, ys, zs, rs) = (
            &ws.shape_x[range.clone()],
            &ws.shape_y[range.clone()],
            &ws.shape_z[range.clone()],
            &self.shape_r[range.clone()],
        );
        for (j, (((xj, yj), zj), rj)) in xs.iter().zip(ys).zip(zs).zip(rs).enumerate() {
            let (dx, dy, dz) = (x - xj, y - yj, z - zj);
            let d2 = dx * dx + dy * dy + dz * dz;
            let reach = r + rj + pad + CULL_EPS_M;
            if d2 <= reach * reach && d2.sqrt() - r - rj <= pad {
                return Some(range.start + j);
            }
        }
        None
    }

    /// Whether the tested pair of links `a`, `b` (their balls within reach) touches.
    fn links_touch(&self, ws: &mut CollisionWorkspace, a: usize, b: usize) -> bool {
        let pad = self.padding_m;
        let (la, lb) = (&self.links[a], &self.links[b]);
        self.place_link(ws, a);
        self.place_link(ws, b);
        let (cbx, cby, cbz) = (ws.link_x[b], ws.link_y[b], ws.link_z[b]);
        let reach_b = lb.radius + pad + CULL_EPS_M;
        let rb = lb.shapes.clone();
        for i in la.shapes.clone() {
            let ri = self.shape_r[i];
            let (xi, yi, zi) = (ws.shape_x[i], ws.shape_y[i], ws.shape_z[i]);
            let (dx, dy, dz) = (xi - cbx, yi - cby, zi - cbz);
            let reach = ri + reach_b;
            if dx * dx + dy * dy + dz * dz > reach * reach {
                continue;
            }
            let i_sphere = matches!(self.shapes[i].shape, Shape::Sphere { .. });
            let mut from = rb.start;
            while let Some(j) = self.next_ball_contact(ws, (xi, yi, zi, ri), from..rb.end) {
                // The balls touch: the answer for two spheres, a cull for the rest.
                if (i_sphere && matches!(self.shapes[j].shape, Shape::Sphere { .. }))
                    || self.shape_shape(ws, i, j, false, pad) <= pad
                {
                    return true;
                }
                from = j + 1;
            }
        }
        false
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
        // The distal links first, each link's AABB row only when it is reached: they sweep
        // the most and touch first, so a colliding configuration (most of a search's tests)
        // is found before the rows of the links nearer the base are computed (−7 % of the
        // MotionBenchMaker searches' instructions against base first with every row up front).
        'links: for (l, link) in self.links.iter().enumerate().rev() {
            if !self.link_aabb_row(ws, l, pad + CULL_EPS_M) {
                continue;
            }
            for (o, ob) in self.obstacles.iter().enumerate() {
                if self.aabb_bound(ws, l, o) > pad + CULL_EPS_M
                    || (ob.support && link.support_exempt)
                    || (ob.support && s.table)
                    || (!ob.support && s.obstacle)
                    || self.link_ball_bound(ws, l, o) > pad + CULL_EPS_M
                {
                    continue;
                }
                self.place_link(ws, l);
                if self.link_touches_obstacle(ws, l, o) {
                    if ob.support {
                        s.table = true;
                    } else {
                        s.obstacle = true;
                    }
                    if stop_at_first {
                        break 'links;
                    }
                }
            }
        }
        if stop_at_first && s.any() {
            return s;
        }
        for (k, (&(a, b), &reach2)) in self
            .self_pairs
            .iter()
            .zip(&self.self_pair_reach2)
            .enumerate()
        {
            if self.self_pair_bound(ws, k) > pad + CULL_EPS_M {
                continue;
            }
            let (dx, dy, dz) = (
                ws.link_x[a] - ws.link_x[b],
                ws.link_y[a] - ws.link_y[b],
                ws.link_z[a] - ws.link_z[b],
            );
            if dx * dx + dy * dy + dz * dz <= reach2 && self.links_touch(ws, a, b) {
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

    /// The smallest signed distance between link `l`'s shapes (placing them) and obstacle
    /// `o`; shapes whose bounding ball is at least `cutoff` away are skipped (+∞ when all are).
    fn link_obstacle_distance(
        &self,
        ws: &mut CollisionWorkspace,
        l: usize,
        o: usize,
        cutoff: f64,
    ) -> f64 {
        self.place_link(ws, l);
        let link = &self.links[l];
        let mut best = match self.spheres_obstacle(ws, l, o) {
            Some(d) => d,
            None => {
                let mut d = f64::INFINITY;
                for k in link.shapes.start..link.spheres_end {
                    d = d.min(self.shape_obstacle(ws, k, o, true, cutoff.min(d)));
                }
                d
            }
        };
        let ob = &self.obstacles[o];
        for k in link.spheres_end..link.shapes.end {
            let cut = cutoff.min(best);
            if ob
                .sdf_at(ws.shape_x[k], ws.shape_y[k], ws.shape_z[k])
                .is_some_and(|d| d - self.shapes[k].radius >= cut)
            {
                continue;
            }
            best = best.min(self.shape_obstacle(ws, k, o, true, cut));
        }
        best
    }

    /// The smallest signed distance of `q` over every tested pair, and the pair (robot–robot
    /// pairs included). Exact for closed-form pairs; parry's otherwise.
    pub fn min_distance(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
    ) -> Result<Proximity, CollisionError> {
        self.place(ws, q)?;
        let (best_d, best_pair) = self.min_distance_placed(ws, f64::INFINITY);
        let mut best = Proximity {
            distance_m: f64::INFINITY,
            link: String::new(),
            other: Closest::Nothing,
        };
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

    /// [`Self::min_distance`]'s distance where it is below `cap`, else `cap`: pairs whose
    /// bounds are at least `cap` are not computed, so a running minimum over many
    /// configurations (the clearance of a path) costs a fraction of full queries. No
    /// allocation.
    pub fn min_distance_below(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        cap: f64,
    ) -> Result<f64, CollisionError> {
        self.place(ws, q)?;
        let (d, pair) = self.min_distance_placed(ws, cap);
        Ok(if pair.is_some() { d.min(cap) } else { cap })
    }

    /// The smallest signed distance of the placed configuration below `cap`, and its pair
    /// (link, obstacle `Ok` or link `Err`); `(cap, None)` when no pair is below it.
    #[allow(clippy::type_complexity)]
    fn min_distance_placed(
        &self,
        ws: &mut CollisionWorkspace,
        cap: f64,
    ) -> (f64, Option<(usize, Result<usize, usize>)>) {
        self.link_aabb_bounds(ws, cap);
        let mut best_pair: Option<(usize, Result<usize, usize>)> = None;
        let mut best_d = cap;
        // The robot–obstacle pairs in the order (link, obstacle); the first smallest wins.
        // The pair with the smallest AABB bound goes first, so the culls start tight; a
        // later pair takes over on a tie only if it comes earlier in that order.
        let no = self.obstacles.len();
        let exempt = |l: usize, o: usize| self.obstacles[o].support && self.links[l].support_exempt;
        let mut seed = None;
        let mut seed_bound = f64::INFINITY;
        for l in 0..self.links.len() {
            for o in 0..no {
                let b = self.aabb_bound(ws, l, o);
                if b < seed_bound && !exempt(l, o) {
                    seed_bound = b;
                    seed = Some((l, o));
                }
            }
        }
        let mut best_order = usize::MAX;
        if let Some((l, o)) = seed.filter(|_| seed_bound - CULL_EPS_M < cap) {
            let d = self.link_obstacle_distance(ws, l, o, cap);
            if d < cap {
                best_d = d;
                best_pair = Some((l, Ok(o)));
                best_order = l * no + o;
            }
        }
        for l in 0..self.links.len() {
            for o in 0..no {
                if exempt(l, o)
                    || Some((l, o)) == seed
                    || self.aabb_bound(ws, l, o) - CULL_EPS_M >= best_d
                    || self.link_ball_bound(ws, l, o) - CULL_EPS_M >= best_d
                {
                    continue;
                }
                let d = self.link_obstacle_distance(ws, l, o, best_d);
                if d < best_d || (d == best_d && l * no + o < best_order) {
                    best_d = d;
                    best_pair = Some((l, Ok(o)));
                    best_order = l * no + o;
                }
            }
        }
        // Robot–robot pairs, in order after the obstacles. A ball `‖c − c'‖ − r ≥ best` is
        // ruled out by squared distances first (`r + best + ε ≤ 0` rules out everything).
        let beyond = |d2: f64, r: f64, best: f64| {
            let reach = r + best + CULL_EPS_M;
            reach <= 0.0 || d2 >= reach * reach
        };
        for (k, &(a, b)) in self.self_pairs.iter().enumerate() {
            let (la, lb) = (&self.links[a], &self.links[b]);
            let d2 = (self.link_center(ws, a) - self.link_center(ws, b)).norm_squared();
            if beyond(d2, la.radius + lb.radius, best_d) || self.self_pair_bound(ws, k) >= best_d {
                continue;
            }
            self.place_link(ws, a);
            self.place_link(ws, b);
            let cb = self.link_center(ws, b);
            for i in la.shapes.clone() {
                let (ci, ri) = (self.shape_center(ws, i), self.shape_r[i]);
                if beyond((ci - cb).norm_squared(), ri + lb.radius, best_d) {
                    continue;
                }
                let i_sphere = matches!(self.shapes[i].shape, Shape::Sphere { .. });
                for j in lb.shapes.clone() {
                    let rj = self.shape_r[j];
                    let d2 = (ci - self.shape_center(ws, j)).norm_squared();
                    if beyond(d2, ri + rj, best_d) {
                        continue;
                    }
                    let ball = d2.sqrt() - ri - rj;
                    if ball >= best_d {
                        continue;
                    }
                    // Two spheres: the balls are the shapes.
                    let d = if i_sphere && matches!(self.shapes[j].shape, Shape::Sphere { .. }) {
                        ball
                    } else {
                        self.shape_shape(ws, i, j, true, best_d)
                    };
                    if d < best_d {
                        best_d = d;
                        best_pair = Some((a, Err(b)));
                    }
                }
            }
        }
        (best_d, best_pair)
    }

    /// The smallest signed distance between the robot and the obstacles at `q` (robot–robot
    /// pairs are not measured), support obstacles (the table) included only with
    /// `include_support` (and then not for the `support_exempt_links`). A pair whose lower
    /// bound is at least `cutoff_m` is skipped, so the answer is the pairs' distance
    /// (exactly as [`Self::min_distance`] measures it) when that is below `cutoff_m`, and
    /// `cutoff_m` otherwise (`+∞` cutoff: no cull; `+∞` when there is no obstacle). A small
    /// cutoff makes the query cheap far from everything: most links are culled by their
    /// AABB bound. The reach task's clearance reward term uses it.
    pub fn min_obstacle_distance(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        include_support: bool,
        cutoff_m: f64,
    ) -> Result<f64, CollisionError> {
        self.obstacle_minima(ws, q, include_support, cutoff_m, None)
    }

    /// Per link of [`Self::link_names`]: its smallest signed distance to the obstacles at `q`,
    /// measured and capped at `cutoff_m` as [`Self::min_obstacle_distance`] measures the
    /// whole robot's (so the minimum over `out` is that value). `out` is resized to the number
    /// of links. The reach task's safety filter keeps one barrier per link with it.
    pub fn link_obstacle_distances(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        include_support: bool,
        cutoff_m: f64,
        out: &mut Vec<f64>,
    ) -> Result<(), CollisionError> {
        out.clear();
        out.resize(self.links.len(), cutoff_m);
        self.obstacle_minima(ws, q, include_support, cutoff_m, Some(out))
            .map(|_| ())
    }

    /// The robot's obstacle distance (the minimum over links), and with `per_link` each
    /// link's own: a link's pairs are then culled against its own running minimum instead of
    /// the robot's.
    fn obstacle_minima(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        include_support: bool,
        cutoff_m: f64,
        mut per_link: Option<&mut Vec<f64>>,
    ) -> Result<f64, CollisionError> {
        if cutoff_m.is_nan() {
            return Err(CollisionError::InvalidOption(
                "min_obstacle_distance: cutoff_m is NaN".into(),
            ));
        }
        self.place(ws, q)?;
        self.link_aabb_bounds(ws, cutoff_m);
        let mut best = cutoff_m;
        for l in 0..self.links.len() {
            if !ws.near[l] {
                continue;
            }
            let mut best_l = if per_link.is_some() { cutoff_m } else { best };
            for (o, ob) in self.obstacles.iter().enumerate() {
                if (ob.support && (!include_support || self.links[l].support_exempt))
                    || self.aabb_bound(ws, l, o) - CULL_EPS_M >= best_l
                    || self.link_ball_bound(ws, l, o) - CULL_EPS_M >= best_l
                {
                    continue;
                }
                best_l = best_l.min(self.link_obstacle_distance(ws, l, o, best_l));
            }
            best = best.min(best_l);
            if let Some(out) = per_link.as_deref_mut() {
                out[l] = best_l;
            }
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
    /// `S_ab = Σ_{i between a and b} rᵢ |dqᵢ|`. The levers of the configuration bound the same
    /// motion by `A t + B t²` too (`model/lever.rs`), so a pair allows `max(c / S, t_q)`, `t_q`
    /// the root of `A t + B t² = c`. `t* = min over pairs of that step`; the pairs are
    /// culled by their bounds against the running minimum. The pairs that parry answers in
    /// other queries rest here on their closed-form lower bounds alone (cylinders and capsules
    /// against each other and against boxes: the refined bounds of `bounds`, within a
    /// millimetre of the true distance in nearly every pose), so the step is rigorous for
    /// every pair of spheres, boxes, cylinders and capsules; only pairs with no closed-form
    /// bound (meshes, box against box) use 80 % of parry's distance, which can be long.
    pub fn safe_step(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        dq: &[f64],
    ) -> Result<f64, CollisionError> {
        // A step must not rest on distances that are long: parry's GJK distances run up to
        // ~13 % long (see `bounds`), so pairs with closed-form bounds use those alone
        // (`rests_on_bounds`) and the others are shortened (`shortened`).
        ws.lower_bounds_only = true;
        let step = self.safe_step_bounded(ws, q, dq);
        ws.lower_bounds_only = false;
        step
    }

    fn safe_step_bounded(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        dq: &[f64],
    ) -> Result<f64, CollisionError> {
        self.check_q(dq)?;
        self.place(ws, q)?;
        ws.sweep.iter_mut().for_each(|v| *v = 0.0);
        for (j, &c) in self.joint_child.iter().enumerate() {
            ws.sweep[c] += self.joint_reach_m[j] * dq[j].abs();
        }
        for c in 1..ws.sweep.len() {
            ws.sweep[c] += ws.sweep[c - 1];
        }
        ws.lever.iter_mut().for_each(|v| *v = None);
        let pad = self.padding_m;
        // The distance below which a pair of sweep `s` lowers `best` or touches.
        let limit = |best: f64, s: f64| -> f64 {
            if s > 0.0 {
                pad + best * s
            } else {
                pad
            }
        };
        let mut best = f64::INFINITY;
        // The pair that limited the last step first (`step_hint`): `best` is then near its
        // final value from the start and culls the other pairs sooner. Any order gives a
        // conservative step (a culled pair's bound exceeds the limit); where every pair's value
        // is at least its cull bounds (exact sphere distances: a spherized robot), the same
        // step (see `CollisionWorkspace::step_hint`).
        // Only a pair that moves (`sl > 0`) is taken first; the loop skips it then, and tests
        // every other pair (a hinted pair that does not move included, against the padding).
        let hint = ws.step_hint.filter(|&(l, o)| {
            l < self.links.len()
                && o < self.obstacles.len()
                && !(self.obstacles[o].support && self.links[l].support_exempt)
                && ws.sweep[self.links[l].chain_link] > 0.0
        });
        let mut limiting = None;
        if let Some((l, o)) = hint {
            let sl = ws.sweep[self.links[l].chain_link];
            let d = self.link_obstacle_distance(ws, l, o, f64::INFINITY);
            if d <= pad {
                return Ok(0.0);
            }
            best = pair_step(d - pad, sl, self.cached_lever(ws, l, dq));
            limiting = hint;
        }
        for l in 0..self.links.len() {
            let sl = ws.sweep[self.links[l].chain_link];
            // The link's AABB row at the limit of the moment (`best` only falls, so the limit
            // too: a row beyond it now stays beyond it).
            if !self.link_aabb_row(ws, l, limit(best, sl) + CULL_EPS_M) {
                continue;
            }
            for o in 0..self.obstacles.len() {
                if (self.obstacles[o].support && self.links[l].support_exempt)
                    || hint == Some((l, o))
                {
                    continue;
                }
                let lim = limit(best, sl);
                let aabb = self.aabb_bound(ws, l, o) - CULL_EPS_M;
                if aabb > lim {
                    continue;
                }
                let ball = self.link_ball_bound(ws, l, o) - CULL_EPS_M;
                if ball > lim {
                    continue;
                }
                // A candidate: the link's lever (computed once per call) gives the tighter
                // limit (`lever_limit`) before the distance is measured.
                let lever = self.cached_lever(ws, l, dq);
                let lim = lever_limit(pad, best, sl, lever);
                if aabb.max(ball) > lim {
                    continue;
                }
                let d = self.link_obstacle_distance(ws, l, o, lim + CULL_EPS_M);
                if d <= pad {
                    ws.step_hint = Some((l, o));
                    return Ok(0.0);
                }
                let t = pair_step(d - pad, sl, lever);
                if t < best {
                    best = t;
                    limiting = Some((l, o));
                }
            }
        }
        if limiting.is_some() {
            ws.step_hint = limiting;
        }
        for (k, &(a, b)) in self.self_pairs.iter().enumerate() {
            let (la, lb) = (&self.links[a], &self.links[b]);
            let (ca, cb) = (la.chain_link, lb.chain_link);
            let s = (ws.sweep[ca.max(cb)] - ws.sweep[ca.min(cb)]).max(0.0);
            let lim = limit(best, s);
            let table = self.self_pair_bound(ws, k);
            if table > lim {
                continue;
            }
            let balls = (self.link_center(ws, a) - self.link_center(ws, b)).norm()
                - la.radius
                - lb.radius
                - CULL_EPS_M;
            if balls > lim {
                continue;
            }
            self.place_link(ws, a);
            self.place_link(ws, b);
            let cbv = self.link_center(ws, b);
            // A candidate: the pair's lever gives the tighter limit from here (`lever_limit`).
            let lever = self.pair_lever(ws, (a, b), dq);
            if table.max(balls) > lever_limit(pad, best, s, lever) {
                continue;
            }
            for i in la.shapes.clone() {
                let (ci, ri) = (self.shape_center(ws, i), self.shape_r[i]);
                if (ci - cbv).norm() - ri - lb.radius - CULL_EPS_M
                    > lever_limit(pad, best, s, lever)
                {
                    continue;
                }
                let i_sphere = matches!(self.shapes[i].shape, Shape::Sphere { .. });
                for j in lb.shapes.clone() {
                    let lim = lever_limit(pad, best, s, lever);
                    let ball = (ci - self.shape_center(ws, j)).norm() - ri - self.shape_r[j];
                    if ball - CULL_EPS_M > lim {
                        continue;
                    }
                    let d = if i_sphere && matches!(self.shapes[j].shape, Shape::Sphere { .. }) {
                        ball
                    } else {
                        self.shape_shape(ws, i, j, true, lim + CULL_EPS_M)
                    };
                    if d <= pad {
                        return Ok(0.0);
                    }
                    // A linear step of at least `best` cannot lower it (no square root then).
                    if (d - pad) / s < best {
                        best = best.min(pair_step(d - pad, s, lever));
                    }
                }
            }
        }
        Ok(best)
    }

    /// Link `l`'s lever along `dq` for the current [`Self::safe_step`] call
    /// ([`Self::link_lever`] over every joint, cached in the workspace); `None` for chains with
    /// a prismatic joint (the linear bound alone).
    #[inline]
    fn cached_lever(
        &self,
        ws: &mut CollisionWorkspace,
        l: usize,
        dq: &[f64],
    ) -> Option<(f64, f64)> {
        if !self.all_revolute {
            return None;
        }
        if ws.lever[l].is_none() {
            ws.lever[l] = Some(self.link_lever(ws, l, 0, dq));
        }
        ws.lever[l]
    }

    /// The lever of the robot–robot pair `(a, b)` along `dq`: the far link's over the joints
    /// between the two ([`Self::link_lever`]; the joints above both move them rigidly
    /// together, and the far link's motion relative to the near one is what counts); `None`
    /// for chains with a prismatic joint.
    fn pair_lever(
        &self,
        ws: &CollisionWorkspace,
        (a, b): (usize, usize),
        dq: &[f64],
    ) -> Option<(f64, f64)> {
        if !self.all_revolute {
            return None;
        }
        let (ca, cb) = (self.links[a].chain_link, self.links[b].chain_link);
        let (far, near) = if ca >= cb { (a, cb) } else { (b, ca) };
        Some(self.link_lever(ws, far, near, dq))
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
    ///
    /// The `n + 1` configurations are visited in bisection order. Where every tested pair has
    /// a closed form (a spherized robot among primitives), each visited configuration yields
    /// its clearance `c` (the smallest signed distance over the tested pairs, capped at
    /// `padding + 16 s`) instead of a yes/no, where `s = Σᵢ rᵢ |Δqᵢ| / n` bounds how far a
    /// collision point moves between neighbouring configurations; a robot–robot distance
    /// changes by at most `2 s` per neighbour, so the configurations within
    /// `⌊(c − padding) / 2s⌋` of it are free too and are not visited. The answer is the same
    /// as checking all `n + 1` (the workspace remembers the certified ones); a free segment
    /// needs a fraction of the checks.
    pub fn motion_valid(
        &self,
        ws: &mut CollisionWorkspace,
        q0: &[f64],
        q1: &[f64],
    ) -> Result<bool, CollisionError> {
        let n = self.motion_intervals(q0, q1)?;
        let sweep: f64 = q0
            .iter()
            .zip(q1)
            .zip(&self.joint_reach_m)
            .map(|((a, b), r)| (b - a).abs() * r)
            .sum();
        // Twice the largest motion of a point between neighbouring configurations.
        let step2 = 2.0 * sweep / n as f64 * (1.0 + 1e-12) + CULL_EPS_M;
        let certify = self.closed_form && step2.is_finite() && step2 > 0.0;
        let mut q = std::mem::take(&mut ws.q);
        let mut certified = std::mem::take(&mut ws.certified);
        certified.clear();
        certified.resize(n + 1, false);
        let mut at = |ws: &mut CollisionWorkspace, k: usize| -> Result<bool, CollisionError> {
            if certified[k] {
                return Ok(true);
            }
            let t = k as f64 / n as f64;
            for ((v, a), b) in q.iter_mut().zip(q0).zip(q1) {
                *v = a + (b - a) * t;
            }
            if k == n {
                q.copy_from_slice(q1);
            }
            if !certify {
                return self.is_valid(ws, &q);
            }
            self.place(ws, &q)?;
            let pad = self.padding_m;
            let c = self.clearance_placed(ws, pad + 8.0 * step2);
            if c <= pad {
                return Ok(false);
            }
            let m = ((c - pad) / step2).floor() as usize;
            for flag in &mut certified[k.saturating_sub(m)..=(k + m).min(n)] {
                *flag = true;
            }
            Ok(true)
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
        ws.certified = certified;
        result
    }

    /// The model with `closed_form` set from its shapes.
    fn with_closed_form(mut self) -> Self {
        self.closed_form = self
            .shapes
            .iter()
            .all(|s| matches!(s.shape, Shape::Sphere { .. }))
            && self.obstacles.iter().all(|o| !matches!(o.sdf, Sdf::Mesh));
        self
    }

    /// For a placed configuration of a `closed_form` model: the smallest signed distance over
    /// the tested pairs, or `cap` if every pair is at least that far; stops as soon as one is
    /// within the padding (a contact). The distances are those of [`Self::is_valid`]'s tests
    /// (the same expressions), so `clearance_placed(ws, cap) > padding` exactly when the
    /// configuration is valid.
    fn clearance_placed(&self, ws: &mut CollisionWorkspace, cap: f64) -> f64 {
        let pad = self.padding_m;
        let mut c = cap;
        self.link_aabb_bounds(ws, cap + CULL_EPS_M);
        for (l, link) in self.links.iter().enumerate() {
            if !ws.near[l] {
                continue;
            }
            for (o, ob) in self.obstacles.iter().enumerate() {
                if (ob.support && link.support_exempt)
                    || self.aabb_bound(ws, l, o) - CULL_EPS_M >= c
                    || self.link_ball_bound(ws, l, o) - CULL_EPS_M >= c
                {
                    continue;
                }
                self.place_link(ws, l);
                if let Some(d) = self.spheres_obstacle(ws, l, o) {
                    c = c.min(d);
                    if c <= pad {
                        return c;
                    }
                }
            }
        }
        for (k, &(a, b)) in self.self_pairs.iter().enumerate() {
            if self.self_pair_bound(ws, k) >= c {
                continue;
            }
            let (la, lb) = (&self.links[a], &self.links[b]);
            let reach = la.radius + lb.radius + c + CULL_EPS_M;
            if (self.link_center(ws, a) - self.link_center(ws, b)).norm_squared() >= reach * reach {
                continue;
            }
            self.place_link(ws, a);
            self.place_link(ws, b);
            let cb = self.link_center(ws, b);
            for i in la.shapes.clone() {
                let (xi, yi, zi, ri) =
                    (ws.shape_x[i], ws.shape_y[i], ws.shape_z[i], self.shape_r[i]);
                let reach = ri + lb.radius + c + CULL_EPS_M;
                if (Vector3::new(xi, yi, zi) - cb).norm_squared() >= reach * reach {
                    continue;
                }
                let rb = lb.shapes.clone();
                let (xs, ys, zs, rs) = (
                    &ws.shape_x[rb.clone()],
                    &ws.shape_y[rb.clone()],
                    &ws.shape_z[rb.clone()],
                    &self.shape_r[rb],
                );
                for (((xj, yj), zj), rj) in xs.iter().zip(ys).zip(zs).zip(rs) {
                    let (dx, dy, dz) = (xi - xj, yi - yj, zi - zj);
                    let d2 = dx * dx + dy * dy + dz * dz;
                    let reach = ri + rj + c + CULL_EPS_M;
                    if d2 < reach * reach {
                        c = c.min(d2.sqrt() - ri - rj);
                    }
                }
                if c <= pad {
                    return c;
                }
            }
        }
        c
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
            return Err(CollisionError::InvalidOption(format!(
                "{} start and {} end values: one end per start",
                q0s.len(),
                q1s.len()
            )));
        }
        let d = self.dof();
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = self.motion_valid(ws, &q0s[i * d..(i + 1) * d], &q1s[i * d..(i + 1) * d])?;
        }
        Ok(())
    }

    fn batch_len(&self, qs: &[f64], out_len: usize) -> Result<usize, CollisionError> {
        let d = self.dof();
        if d == 0 || !qs.len().is_multiple_of(d) {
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
        m.aabbs = ObstacleAabbs::of(&m.obstacles);
        Ok(m.with_closed_form())
    }
}

/// The query form of a scene's obstacles (inverse poses, parry shapes).
fn compile_obstacles(scene: &Scene) -> Result<Vec<StaticObstacle>, CollisionError> {
    let mut obstacles = Vec::with_capacity(scene.obstacles.len());
    for o in &scene.obstacles {
        crate::scene::check_position(&format!("obstacle `{}`", o.name), &o.pose)?;
        o.shape
            .validate()
            .map_err(|m| crate::SceneError::field(format!("obstacle `{}`", o.name), m))?;
        let (parry, r) = o
            .shape
            .to_parry(false)
            .map_err(|m| crate::SceneError::field(format!("obstacle `{}`", o.name), m))?;
        let inv = o.pose.inverse();
        obstacles.push(StaticObstacle {
            name: o.name.clone(),
            shape: o.shape.clone(),
            sdf: Sdf::of(&o.shape),
            inv_rot: inv.rotation.to_rotation_matrix().into_inner(),
            rot: o.pose.rotation.to_rotation_matrix().into_inner(),
            inv_trans: inv.translation.vector,
            pose: o.pose,
            parry_pose: to_parry_pose(&(o.pose * r)),
            parry,
            support: o.support,
        });
    }
    Ok(obstacles)
}

/// How much of a positive parry distance conservative advancement trusts for a pair with no
/// closed-form bound (meshes, box against box): parry 0.31's GJK distances run up to ~13 %
/// long on the shapes we use (see `bounds`), so 80 %.
const PARRY_TRUSTED_SHARE: f64 = 0.8;

/// What a query takes from parry's distance `d` of a pair with the closed-form lower bound
/// `lower`. parry's distances are never short except its false contacts (0 for shapes apart),
/// and `lower` is rigorous, so a parry value below it is replaced by it; `safe_step` further
/// shortens the answer ([`shortened`]).
fn parry_answer(ws: &CollisionWorkspace, lower: f64, d: f64) -> f64 {
    let d = d.max(lower);
    if ws.lower_bounds_only {
        shortened(d)
    } else {
        d
    }
}

/// The distance conservative advancement may rest on for a pair without closed-form bounds
/// that parry answers with `d` (the pairs with bounds never reach parry there,
/// `rests_on_bounds`): the trusted share of a positive `d`. Empirical: every path the motion
/// planner returns is re-validated at the model's resolution, so a step that trusted parry too
/// far costs a failed plan, never a colliding one.
fn shortened(d: f64) -> f64 {
    if d > 0.0 {
        PARRY_TRUSTED_SHARE * d
    } else {
        d
    }
}

/// Whether a query answers a pair that has closed-form bounds with its lower bound alone, not
/// asking parry: in conservative advancement ([`CollisionModel::safe_step`]), which must never
/// rest on a distance that is long.
#[inline]
fn rests_on_bounds(ws: &CollisionWorkspace) -> bool {
    ws.lower_bounds_only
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
