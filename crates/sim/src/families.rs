//! Scene families: seeded generators of reach problems among obstacles for the SCR3 (issue 13),
//! after MotionBenchMaker's families, sized to the arm's reach.
//!
//! A [`Problem`] is a [`Scene`] (obstacles only; the task adds its table) plus a start and a
//! target TCP position with the tool pointing down, both reachable by IK and collision-free
//! against the table and the obstacles. Every family except [`Family::Clutter`] keeps only
//! problems on which the **straight line is blocked**: the TCP moved along the segment from
//! start to target in [`LINE_STEP_M`] steps (tool down, IK warm-started from the previous step,
//! every joint motion checked at the collision model's resolution) touches something or leaves
//! IK. [`Family::Clutter`] keeps a problem with a free straight line only with probability
//! [`CLUTTER_FREE_LINE_SHARE`], so at most about that share of its problems is free.
//!
//! Positions are drawn in cylindrical coordinates around the base's `z` axis: radius
//! [`RADIUS_RANGE_M`], azimuth within ±[`AZIMUTH_MAX_RAD`] of `+x` (in front of the robot),
//! heights per family inside [`HEIGHT_RANGE_M`]. Dimensions in the family docs are in metres.
//!
//! **Determinism and splits.** A problem is a pure function of `(family, seed)`: a ChaCha8
//! stream seeded with `seed` on the stream number of the family. Seeds below
//! [`TEST_SEED_OFFSET`] are the training split; seeds from it on are the held-out test split,
//! which training never draws ([`Problem::is_test`]).

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, CollisionWorkspace, Obstacle, Scene, Shape};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::task::{self, SharedIk};
use crate::{SimError, TaskConfig};

/// Radius of sampled TCP positions around the base's `z` axis, m.
pub const RADIUS_RANGE_M: [f64; 2] = [0.3, 0.65];
/// Largest azimuth of sampled positions from `+x`, rad (±90°: in front of the robot).
pub const AZIMUTH_MAX_RAD: f64 = FRAC_PI_2;
/// Heights of sampled TCP positions above the table, m.
pub const HEIGHT_RANGE_M: [f64; 2] = [0.05, 0.55];
/// Step of the straight-line test, m.
pub const LINE_STEP_M: f64 = 0.01;
/// Probability that a [`Family::Clutter`] problem with a free straight line is kept.
pub const CLUTTER_FREE_LINE_SHARE: f64 = 0.2;
/// First seed of the held-out test split.
pub const TEST_SEED_OFFSET: u64 = 1_000_000_000;
/// Draws per problem before [`ProblemGenerator::generate`] gives up.
pub const MAX_ATTEMPTS: u32 = 2_000;

/// A family of scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// 1–3 boxes or cylinders (half sizes 0.02–0.05, heights 0.06–0.22) standing on the table
    /// near the line between a low start and target (heights 0.05–0.2, 0.2–0.5 apart).
    TablePick,
    /// A thin wall (0.02–0.04 thick, 0.3–0.7 wide, 0.15–0.35 high) across the middle of the
    /// path: the tool goes over or around it.
    Wall,
    /// A shelf cell open towards the robot (inner 0.26–0.36 wide, 0.3–0.4 high, 0.2–0.3 deep)
    /// on a pedestal, the target inside it; the start outside.
    Shelf,
    /// An open box on the table (inner 0.16–0.26 square, walls 0.06–0.12 high), the target
    /// inside it, the start outside.
    Bin,
    /// Start and target inside a cage (0.3–0.44 square, 0.45–0.55 high) of vertical bars
    /// (radius 0.01–0.015) with a top frame and one or two bars between start and target.
    Cage,
    /// 5–15 random boxes, spheres and cylinders (half sizes 0.02–0.06) in front of the robot.
    Clutter,
}

impl Family {
    /// Every family, in [`Family::index`] order.
    pub const ALL: [Family; 6] = [
        Family::TablePick,
        Family::Wall,
        Family::Shelf,
        Family::Bin,
        Family::Cage,
        Family::Clutter,
    ];

    /// The name used by files and the CLI: `table_pick`, `wall`, `shelf`, `bin`, `cage`,
    /// `clutter`.
    pub fn name(self) -> &'static str {
        match self {
            Family::TablePick => "table_pick",
            Family::Wall => "wall",
            Family::Shelf => "shelf",
            Family::Bin => "bin",
            Family::Cage => "cage",
            Family::Clutter => "clutter",
        }
    }

    /// The family called `name` (see [`Family::name`]).
    pub fn from_name(name: &str) -> Result<Self, SimError> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == name)
            .ok_or_else(|| {
                SimError::InvalidConfig(format!(
                    "unknown scene family `{name}` (known: {})",
                    Self::ALL.map(|f| f.name()).join(", ")
                ))
            })
    }

    /// Position in [`Family::ALL`] (also the generator's RNG stream).
    pub fn index(self) -> usize {
        Self::ALL.iter().position(|f| *f == self).unwrap_or(0)
    }
}

/// One generated problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Its family.
    pub family: Family,
    /// Its seed.
    pub seed: u64,
    /// The obstacles (no table: the task adds it).
    pub scene: Scene,
    /// Start TCP position, m, `base` frame (tool down).
    pub start_m: [f64; 3],
    /// Target TCP position, m, `base` frame.
    pub target_m: [f64; 3],
    /// A collision-free IK solution of the start (tool down), rad.
    pub start_q_rad: Vec<f64>,
    /// A collision-free IK solution of the target, seeded from the start, rad.
    pub target_q_rad: Vec<f64>,
    /// The straight TCP line from start to target is free (only ever in [`Family::Clutter`]).
    pub straight_line_free: bool,
}

impl Problem {
    /// The problem belongs to the held-out split (`seed >= TEST_SEED_OFFSET`).
    pub fn is_test(&self) -> bool {
        self.seed >= TEST_SEED_OFFSET
    }

    /// The problem as our JSON scene (readable by `m2acd plan --scene`, whose reader ignores
    /// the extra `problem` object): `{"obstacles": [...], "problem": {"family", "seed",
    /// "start_m", "target_m", "start_q_rad", "target_q_rad", "straight_line_free"}}`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = self.scene.to_json();
        v["problem"] = serde_json::json!({
            "family": self.family.name(),
            "seed": self.seed,
            "start_m": self.start_m,
            "target_m": self.target_m,
            "start_q_rad": self.start_q_rad,
            "target_q_rad": self.target_q_rad,
            "straight_line_free": self.straight_line_free,
        });
        v
    }
}

/// Generates [`Problem`]s for one robot: a constant model (the robot with its table) and
/// reusable scratch.
pub struct ProblemGenerator {
    robot: Arc<Robot>,
    sample_ik: SharedIk,
    step_ik: SharedIk,
    /// The robot among the task's table (and the config's box obstacles).
    base: CollisionModel,
    base_scene: Scene,
    home_q_rad: Vec<f64>,
    tool_down: UnitQuaternion<f64>,
}

/// An obstacle with a name and a pose from a centre and a yaw about `z`.
fn placed(name: String, shape: Shape, c: [f64; 3], yaw: f64) -> Obstacle {
    Obstacle {
        name,
        shape,
        pose: Isometry3::from_parts(
            Translation3::new(c[0], c[1], c[2]),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        ),
        support: false,
    }
}

fn boxed(h: [f64; 3]) -> Shape {
    Shape::Box { half_extents_m: h }
}

/// `c + a·u + b·n + z·ẑ` for horizontal unit vectors `u`, `n`.
fn offset(c: [f64; 3], u: [f64; 2], n: [f64; 2], a: f64, b: f64, z: f64) -> [f64; 3] {
    [
        c[0] + a * u[0] + b * n[0],
        c[1] + a * u[1] + b * n[1],
        c[2] + z,
    ]
}

impl ProblemGenerator {
    /// The SCR3 with the task's solvers and table (`config.obstacles` become part of every
    /// scene's surroundings, as in the task).
    pub fn new(config: &TaskConfig) -> Result<Self, SimError> {
        let (sample_ik, step_ik) = task::ReachTask::decoupled_solvers();
        Self::with_robot(config, Arc::new(Robot::scr3()), sample_ik, step_ik)
    }

    /// Any 7-joint robot with its sampling and per-step IK solvers.
    pub fn with_robot(
        config: &TaskConfig,
        robot: Arc<Robot>,
        sample_ik: SharedIk,
        step_ik: SharedIk,
    ) -> Result<Self, SimError> {
        let base = crate::world::collision_model(&robot, &config.obstacles)?;
        let base_scene = crate::world::task_scene(&config.obstacles);
        let home_q_rad = task::home_q_rad(&robot);
        let tool_down = robot.fk(&home_q_rad)?.rotation;
        Ok(Self {
            robot,
            sample_ik,
            step_ik,
            base,
            base_scene,
            home_q_rad,
            tool_down,
        })
    }

    /// The collision model of the robot among the table and the config's boxes (no scene).
    pub fn base_model(&self) -> &CollisionModel {
        &self.base
    }

    /// The collision model of the robot among the table and `scene`.
    pub fn model_with(&self, scene: &Scene) -> Result<CollisionModel, SimError> {
        let mut all = self.base_scene.clone();
        all.obstacles.extend(scene.obstacles.iter().cloned());
        self.base
            .with_scene(&all)
            .map_err(|e| SimError::InvalidEpisode(format!("scene: {e}")))
    }

    /// The problem `(family, seed)`; see the module docs. Fails (`SamplingFailed`) when
    /// [`MAX_ATTEMPTS`] draws give no valid problem.
    pub fn generate(&self, family: Family, seed: u64) -> Result<Problem, SimError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(family.index() as u64);
        let mut reason = String::from("no attempt");
        for _ in 0..MAX_ATTEMPTS {
            let (scene, start_m, target_m) = match draw(family, &mut rng) {
                Some(d) => d,
                None => {
                    reason = "geometry rejected".into();
                    continue;
                }
            };
            let model = self.model_with(&scene)?;
            let mut ws = model.workspace();
            let Some(start_q) = self.reachable(&model, &mut ws, start_m, &self.home_q_rad) else {
                reason = "start unreachable or in collision".into();
                continue;
            };
            let Some(target_q) = self.reachable(&model, &mut ws, target_m, &start_q) else {
                reason = "target unreachable or in collision".into();
                continue;
            };
            let free = self.straight_line_free(&model, &mut ws, &start_q, start_m, target_m);
            let keep = match family {
                Family::Clutter => !free || rng.random_bool(CLUTTER_FREE_LINE_SHARE),
                _ => !free,
            };
            if !keep {
                reason = "the straight line is free".into();
                continue;
            }
            return Ok(Problem {
                family,
                seed,
                scene,
                start_m,
                target_m,
                start_q_rad: start_q,
                target_q_rad: target_q,
                straight_line_free: free,
            });
        }
        Err(SimError::SamplingFailed {
            attempts: MAX_ATTEMPTS,
            reason: format!("{} seed {seed}: {reason}", family.name()),
        })
    }

    /// A tool-down IK solution of `p` accepted like the task's, free of contact.
    fn reachable(
        &self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        p: [f64; 3],
        seed: &[f64],
    ) -> Option<Vec<f64>> {
        let goal = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), self.tool_down);
        let sol = self.sample_ik.solve(&self.robot, &goal, seed).ok()?;
        if sol.position_error_m > task::IK_ACCEPT_POSITION_M
            || sol.rotation_error_rad > task::IK_ACCEPT_ROTATION_RAD
        {
            return None;
        }
        model.is_valid(ws, &sol.q).ok()?.then_some(sol.q)
    }

    /// The TCP's straight line from `a` to `b` (tool down, warm-started IK every
    /// [`LINE_STEP_M`], joint jumps above the task's limit refused) is free of contact.
    pub fn straight_line_free(
        &self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        start_q: &[f64],
        a: [f64; 3],
        b: [f64; 3],
    ) -> bool {
        let d = Vector3::from(b) - Vector3::from(a);
        let n = ((d.norm() / LINE_STEP_M).ceil() as usize).max(1);
        let mut q = start_q.to_vec();
        for i in 1..=n {
            let p = Vector3::from(a) + d * (i as f64 / n as f64);
            let goal = Isometry3::from_parts(Translation3::from(p), self.tool_down);
            let Ok(sol) = self.step_ik.solve(&self.robot, &goal, &q) else {
                return false;
            };
            let jump = sol
                .q
                .iter()
                .zip(&q)
                .any(|(x, y)| (x - y).abs() > task::IK_MAX_JUMP_RAD);
            if sol.position_error_m > task::IK_ACCEPT_POSITION_M || jump {
                return false;
            }
            if !model.motion_valid(ws, &q, &sol.q).unwrap_or(false) {
                return false;
            }
            q = sol.q;
        }
        true
    }
}

/// A position at cylindrical `(r, azimuth, z)`.
fn cyl(r: f64, az: f64, z: f64) -> [f64; 3] {
    [r * az.cos(), r * az.sin(), z]
}

/// A uniform position in front of the robot at heights `z`.
fn front(rng: &mut ChaCha8Rng, z: [f64; 2]) -> [f64; 3] {
    // Uniform in area: r² uniform.
    let (r0, r1) = (RADIUS_RANGE_M[0], RADIUS_RANGE_M[1]);
    let r = rng.random_range(r0 * r0..=r1 * r1).sqrt();
    let az = rng.random_range(-AZIMUTH_MAX_RAD..=AZIMUTH_MAX_RAD);
    cyl(r, az, rng.random_range(z[0]..=z[1]))
}

fn in_front(p: [f64; 3]) -> bool {
    let r = p[0].hypot(p[1]);
    (RADIUS_RANGE_M[0]..=RADIUS_RANGE_M[1]).contains(&r)
        && p[1].atan2(p[0]).abs() <= AZIMUTH_MAX_RAD
        && (HEIGHT_RANGE_M[0]..=HEIGHT_RANGE_M[1]).contains(&p[2])
}

fn horizontal(a: [f64; 3], b: [f64; 3]) -> ([f64; 2], [f64; 2], f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy).max(1e-9);
    let u = [dx / len, dy / len];
    (u, [-u[1], u[0]], len)
}

/// One draw of a family's geometry; `None` when the draw is rejected outright.
fn draw(family: Family, rng: &mut ChaCha8Rng) -> Option<(Scene, [f64; 3], [f64; 3])> {
    let mut obstacles = Vec::new();
    let mut name = {
        let mut k = 0;
        move |kind: &str| {
            k += 1;
            format!("{kind}_{k}")
        }
    };
    let (start, target) = match family {
        Family::TablePick => {
            let s = front(rng, [0.05, 0.2]);
            let t = front(rng, [0.05, 0.2]);
            let (u, n, len) = horizontal(s, t);
            if !(0.2..=0.5).contains(&len) {
                return None;
            }
            let mid = [(s[0] + t[0]) / 2.0, (s[1] + t[1]) / 2.0, 0.0];
            for _ in 0..rng.random_range(1..=3) {
                let h = rng.random_range(0.03..0.11);
                let along = rng.random_range(-0.25..0.25) * len;
                let side = rng.random_range(-0.04..0.04);
                let c = offset(mid, u, n, along, side, h);
                let yaw = rng.random_range(-FRAC_PI_2..FRAC_PI_2);
                let shape = if rng.random_bool(0.5) {
                    boxed([
                        rng.random_range(0.02..0.05),
                        rng.random_range(0.02..0.05),
                        h,
                    ])
                } else {
                    Shape::Cylinder {
                        radius_m: rng.random_range(0.02..0.05),
                        half_height_m: h,
                    }
                };
                obstacles.push(placed(name("object"), shape, c, yaw));
            }
            (s, t)
        }
        Family::Wall => {
            let s = front(rng, [0.05, 0.3]);
            let t = front(rng, [0.05, 0.3]);
            let (u, _, len) = horizontal(s, t);
            if len < 0.25 {
                return None;
            }
            let h = rng.random_range(0.075..0.175);
            let c = [(s[0] + t[0]) / 2.0, (s[1] + t[1]) / 2.0, h];
            let half = [
                rng.random_range(0.01..0.02),
                rng.random_range(0.15..0.35),
                h,
            ];
            obstacles.push(placed(name("wall"), boxed(half), c, u[1].atan2(u[0])));
            (s, t)
        }
        Family::Shelf => {
            let az = rng.random_range(-1.2..1.2);
            let (w, hgt, d) = (
                rng.random_range(0.13..0.18),
                rng.random_range(0.3..0.4),
                rng.random_range(0.2..0.3),
            );
            let th = 0.01;
            let floor_z = rng.random_range(0.05..0.25);
            let front_r = rng.random_range(0.35..0.45);
            let depth_in = rng.random_range(0.05..(d - 0.06));
            let t = cyl(
                front_r + depth_in,
                az,
                floor_z + rng.random_range(0.04..0.08),
            );
            let (u, n) = ([az.cos(), az.sin()], [-az.sin(), az.cos()]);
            let centre = cyl(front_r + d / 2.0, az, 0.0);
            let at = |a: f64, b: f64, z: f64| offset(centre, u, n, a, b, z);
            // Pedestal under the floor, floor, top, two sides, back (box frames yawed by az).
            obstacles.push(placed(
                name("shelf"),
                boxed([d / 2.0, w + th, floor_z / 2.0]),
                at(0.0, 0.0, floor_z / 2.0 - th),
                az,
            ));
            obstacles.push(placed(
                name("shelf"),
                boxed([d / 2.0, w + th, th]),
                at(0.0, 0.0, floor_z),
                az,
            ));
            obstacles.push(placed(
                name("shelf"),
                boxed([d / 2.0, w + th, th]),
                at(0.0, 0.0, floor_z + hgt),
                az,
            ));
            for side in [-1.0, 1.0] {
                obstacles.push(placed(
                    name("shelf"),
                    boxed([d / 2.0, th, hgt / 2.0]),
                    at(0.0, side * (w + th), floor_z + hgt / 2.0),
                    az,
                ));
            }
            obstacles.push(placed(
                name("shelf"),
                boxed([th, w + th, hgt / 2.0]),
                at(d / 2.0 + th, 0.0, floor_z + hgt / 2.0),
                az,
            ));
            let s = front(rng, [0.05, 0.5]);
            // The start outside the cell (radially in front of it, or beside or above it).
            let sr = s[0].hypot(s[1]);
            let saz = s[1].atan2(s[0]);
            if sr > front_r - 0.05 && (saz - az).abs() < (w + 0.1) / front_r {
                return None;
            }
            (s, t)
        }
        Family::Bin => {
            let (wx, wy) = (rng.random_range(0.08..0.13), rng.random_range(0.08..0.13));
            let hb = rng.random_range(0.03..0.06);
            let th = 0.006;
            let c = {
                let r = rng.random_range(0.38..0.55);
                cyl(r, rng.random_range(-1.3..1.3), 0.0)
            };
            let yaw = rng.random_range(-FRAC_PI_2..FRAC_PI_2);
            let (u, n) = ([yaw.cos(), yaw.sin()], [-yaw.sin(), yaw.cos()]);
            let at = |a: f64, b: f64, z: f64| offset(c, u, n, a, b, z);
            obstacles.push(placed(
                name("bin"),
                boxed([wx + th, wy + th, th / 2.0]),
                at(0.0, 0.0, th / 2.0),
                yaw,
            ));
            for s in [-1.0, 1.0] {
                obstacles.push(placed(
                    name("bin"),
                    boxed([th, wy + th, hb]),
                    at(s * (wx + th), 0.0, hb),
                    yaw,
                ));
                obstacles.push(placed(
                    name("bin"),
                    boxed([wx + th, th, hb]),
                    at(0.0, s * (wy + th), hb),
                    yaw,
                ));
            }
            let t = at(
                rng.random_range(-(wx - 0.04)..(wx - 0.04)),
                rng.random_range(-(wy - 0.04)..(wy - 0.04)),
                rng.random_range(0.04..(2.0 * hb - 0.01).max(0.05)),
            );
            let s = front(rng, [0.05, 0.4]);
            let (_, _, len) = horizontal(s, c);
            if len < wx.max(wy) + 0.08 {
                return None;
            }
            (s, t)
        }
        Family::Cage => {
            let half = rng.random_range(0.15..0.22);
            let height = rng.random_range(0.45..0.55);
            let r_bar = rng.random_range(0.01..0.015);
            let c = cyl(rng.random_range(0.4..0.5), rng.random_range(-0.8..0.8), 0.0);
            let yaw = rng.random_range(-FRAC_PI_2..FRAC_PI_2);
            let (u, n) = ([yaw.cos(), yaw.sin()], [-yaw.sin(), yaw.cos()]);
            let at = |a: f64, b: f64, z: f64| offset(c, u, n, a, b, z);
            let vertical = |r: f64, h: f64| Shape::Cylinder {
                radius_m: r,
                half_height_m: h,
            };
            for (a, b) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                obstacles.push(placed(
                    name("bar"),
                    vertical(r_bar, height / 2.0),
                    at(a * half, b * half, height / 2.0),
                    yaw,
                ));
            }
            // Top frame: four horizontal bars (cylinders turned onto the x or y axis).
            for (a, b, along_x) in [
                (0.0, -1.0, true),
                (0.0, 1.0, true),
                (-1.0, 0.0, false),
                (1.0, 0.0, false),
            ] {
                let axis = if along_x {
                    Vector3::y_axis()
                } else {
                    Vector3::x_axis()
                };
                let c = at(a * half, b * half, height);
                let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
                    * UnitQuaternion::from_axis_angle(&axis, FRAC_PI_2);
                obstacles.push(Obstacle {
                    name: name("bar"),
                    shape: vertical(r_bar, half),
                    pose: Isometry3::from_parts(Translation3::new(c[0], c[1], c[2]), rot),
                    support: false,
                });
            }
            let inside = |rng: &mut ChaCha8Rng, side: f64| {
                at(
                    side * rng.random_range(0.4..0.75) * half,
                    rng.random_range(-0.6..0.6) * half,
                    rng.random_range(0.08..(height - 0.15)),
                )
            };
            let s = inside(rng, -1.0);
            let t = inside(rng, 1.0);
            // One or two bars between them.
            let mid = [(s[0] + t[0]) / 2.0, (s[1] + t[1]) / 2.0, 0.0];
            let (pu, pn, _) = horizontal(s, t);
            for k in 0..rng.random_range(1..=2) {
                let side = if k == 0 {
                    0.0
                } else {
                    rng.random_range(-0.05..0.05)
                };
                let cb = offset(
                    mid,
                    pu,
                    pn,
                    rng.random_range(-0.03..0.03),
                    side,
                    height / 2.0,
                );
                obstacles.push(placed(name("bar"), vertical(r_bar, height / 2.0), cb, 0.0));
            }
            (s, t)
        }
        Family::Clutter => {
            let s = front(rng, [0.05, 0.5]);
            let t = front(rng, [0.05, 0.5]);
            if (Vector3::from(s) - Vector3::from(t)).norm() < 0.2 {
                return None;
            }
            for _ in 0..rng.random_range(5..=15) {
                let c = front(rng, [0.02, 0.5]);
                let yaw = rng.random_range(-FRAC_PI_2..FRAC_PI_2);
                let kind = rng.random_range(0..3);
                let mut len = || rng.random_range(0.02..0.06);
                let shape = match kind {
                    0 => boxed([len(), len(), len()]),
                    1 => Shape::Sphere { radius_m: len() },
                    _ => Shape::Cylinder {
                        radius_m: len(),
                        half_height_m: len(),
                    },
                };
                obstacles.push(placed(name("clutter"), shape, c, yaw));
            }
            (s, t)
        }
    };
    if !in_front(start) || !in_front(target) {
        return None;
    }
    Some((Scene::from_obstacles(obstacles), start, target))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn family_names_round_trip_and_unknown_is_an_error() {
        for f in Family::ALL {
            assert_eq!(Family::from_name(f.name()).unwrap(), f);
        }
        assert!(Family::from_name("kitchen").is_err());
    }
}
