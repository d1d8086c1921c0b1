//! Motion planning among obstacles: a collision-free joint path from a start configuration to
//! a joint goal or a tip pose, by a complete (probabilistically) sampling planner.
//!
//! The pipeline of [`motion_plan`], one module per step:
//!
//! 1. **Checks** — the start and goal are within the joint limits and free; a colliding one is
//!    [`MotionError::StartInCollision`] / [`MotionError::GoalInCollision`], naming the pair.
//! 2. **Goal** ([`goal`]) — a pose goal becomes up to `max_solutions` collision-free IK
//!    solutions (the roots of the goal tree).
//! 3. **Search** ([`rrt_connect`]) — if the straight joint motion from start to a goal is not
//!    free, RRT-Connect searches within `time_limit_s` and `max_iterations`.
//! 4. **Simplification** ([`simplify`]) — greedy vertex reduction, then random shortcuts.
//! 5. **Smoothing** ([`smooth`]) — corner rounding (degree-2 NURBS arcs), each arc re-checked.
//! 6. **Validation** — every segment of the returned path is checked once more with the
//!    segment check, and optionally the minimum clearance along it is measured. The shortcuts
//!    and the rounding keep pieces of checked segments, which the check (exact up to its
//!    resolution) does not cover on their own; where one grazes an obstacle, the path of the
//!    stage before is validated instead ([`MotionPlan::stages_dropped`]). A raw path that
//!    fails too is a bug: [`MotionError::Internal`].
//!
//! Every randomised step draws from its own ChaCha8 stream derived from `seed`: the same
//! model, request and options give a bit-identical path (when the search finishes within its
//! budget; a time limit that cuts the search short is the one source of variation).
//!
//! Paths are lists of waypoints (rad; m for prismatic joints) joined by straight joint-space
//! segments. A segment is free when the segment check accepts it: conservative advancement
//! on the model's clearance, certified free where the clearance exceeds the model's
//! `motion_resolution_m` and, closer to obstacles, no collision point moving more than that
//! resolution between two checked configurations (the guarantee of
//! [`CollisionModel::motion_valid`]); see `checker.rs`.

mod checker;
pub mod goal;
pub mod rrt_connect;
pub mod simplify;
pub mod smooth;

use std::time::Instant;

use m2acd_kinematics::Sig;
use m2acd_scene::{CollisionError, CollisionModel, CollisionWorkspace, Proximity};
use nalgebra::Isometry3;

pub use goal::GoalOptions;
pub use rrt_connect::RrtConnect;
pub use simplify::path_length_rad;
pub use smooth::SmoothOptions;

/// Where the motion must end.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal {
    /// A joint configuration, rad.
    Joints(Vec<f64>),
    /// A pose of the chain's tip in the `base` frame (see [`GoalOptions::position_only`]).
    Pose(Isometry3<f64>),
}

/// A motion planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRequest {
    /// Start configuration, rad.
    pub start_rad: Vec<f64>,
    /// The goal.
    pub goal: Goal,
}

/// The search budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Wall-clock limit of the search, s (default 1.0).
    pub time_limit_s: f64,
    /// Iteration limit of the search (default 1,000,000).
    pub max_iterations: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            time_limit_s: 1.0,
            max_iterations: 1_000_000,
        }
    }
}

/// Options of [`motion_plan`]; every default is documented on its field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionOptions {
    /// Seed of every random stream (default 0).
    pub seed: u64,
    /// The search budget.
    pub budget: Budget,
    /// The search planner.
    pub planner: RrtConnect,
    /// Pose goals.
    pub goal: GoalOptions,
    /// Random shortcut attempts after vertex reduction (default 100; 0: none).
    pub shortcut_attempts: usize,
    /// The least a shortcut must shorten the path by, rad of joint-space length (default
    /// 0.01; 0: any shortening). Shortcuts that gain less cut corners of a few milliradians
    /// next to a waypoint: where the path bends round an obstacle, so they cost as much to
    /// certify as any, and they leave near-duplicate waypoints. On MotionBenchMaker (three
    /// seeds) the default left the paths as short (−0.03 %) with 24 % fewer waypoints and 44 %
    /// fewer collision queries in the simplification and validation than 0 (BENCHMARKS).
    pub shortcut_min_gain_rad: f64,
    /// Corner rounding; `None`: the simplified polyline is returned as it is.
    pub smooth: Option<SmoothOptions>,
    /// Measure the minimum clearance along the returned path (default true).
    pub measure_clearance: bool,
}

impl Default for MotionOptions {
    fn default() -> Self {
        Self {
            seed: 0,
            budget: Budget::default(),
            planner: RrtConnect::default(),
            goal: GoalOptions::default(),
            shortcut_attempts: 100,
            shortcut_min_gain_rad: 0.01,
            smooth: Some(SmoothOptions::default()),
            measure_clearance: true,
        }
    }
}

/// Counters of a search.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// Iterations (samples drawn).
    pub iterations: usize,
    /// Nodes of both trees at the end.
    pub nodes: usize,
    /// Motions checked.
    pub motion_checks: usize,
    /// Collision queries (distance and contact) of the search.
    pub collision_queries: usize,
    /// Edges of candidate paths that failed certification and were cut (lazy search).
    pub rejected_edges: usize,
    /// Restarts of the search ([`RrtConnect::restart_iterations`]).
    pub restarts: usize,
    /// Samples dropped by the dynamic domain before any collision test
    /// ([`RrtConnect::dynamic_domain`]).
    pub rejected_samples: usize,
}

/// A planned path and how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionPlan {
    /// The final path: waypoints joined by free straight joint-space segments, rad.
    pub path_rad: Vec<Vec<f64>>,
    /// The search's path before simplification.
    pub raw_path_rad: Vec<Vec<f64>>,
    /// The goal configuration reached (the last waypoint).
    pub goal_rad: Vec<f64>,
    /// Which planner produced the path: `"direct"` (the straight motion was free) or the
    /// search planner's name.
    pub planner: &'static str,
    /// Checks, goal IK and search, s.
    pub planning_time_s: f64,
    /// Simplification and smoothing, s.
    pub simplify_time_s: f64,
    /// Final validation (and clearance), s.
    pub validate_time_s: f64,
    /// Search counters (zero for `"direct"`).
    pub stats: SearchStats,
    /// Corners rounded by the smoothing.
    pub corners_rounded: usize,
    /// Simplification stages (corner rounding, shortcuts, vertex reduction, last first) whose
    /// path the final validation rejected, so that the path is the one before them: 0 nearly
    /// always (see step 6 of the module docs).
    pub stages_dropped: usize,
    /// Smallest signed distance over the configurations [`CollisionModel::motion_valid`] would
    /// check along the returned path ([`min_clearance`]: `motion_intervals + 1` evenly spaced
    /// per segment), m (`None` unless [`MotionOptions::measure_clearance`]).
    pub min_clearance_m: Option<f64>,
}

impl MotionPlan {
    /// Σ of the segment lengths of [`Self::path_rad`], rad.
    pub fn path_length_rad(&self) -> f64 {
        path_length_rad(&self.path_rad)
    }
}

/// `v` as written (`5`, `-3.2`), or in scientific notation beyond 10⁶ (a value of 1e300 is
/// not 301 digits in a message).
fn short_number(v: f64) -> String {
    if v.abs() < 1e6 {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// Why no path was returned. [`MotionError::is_bad_input`] separates the caller's mistakes
/// from a search that ran out of budget.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A value of the request or the options is invalid.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A joint value is outside its limits.
    #[error(
        "{what}: joint `{joint}` = {v} rad is outside its limits [{lower_rad}, {upper_rad}] rad",
        v = short_number(*.value_rad)
    )]
    OutOfLimits {
        /// `start` or `goal`.
        what: &'static str,
        /// The joint's name.
        joint: String,
        /// The value.
        value_rad: f64,
        /// Lower limit.
        lower_rad: f64,
        /// Upper limit.
        upper_rad: f64,
    },
    /// The start configuration is in collision.
    #[error("the start is in collision: {0} (signed distance {d:.4} m; a contact is any distance within the model's padding)", d = .0.distance_m)]
    StartInCollision(Proximity),
    /// The goal configuration (every IK solution of a pose goal) is in collision.
    #[error("the goal is in collision: {0} (signed distance {d:.4} m; a contact is any distance within the model's padding)", d = .0.distance_m)]
    GoalInCollision(Proximity),
    /// No IK solution reaches the goal pose.
    #[error("the goal pose is unreachable: best IK attempt has position error {} m, rotation error {} rad", Sig(*.position_error_m), Sig(*.rotation_error_rad))]
    GoalUnreachable {
        /// Best position error, m.
        position_error_m: f64,
        /// Best rotation error, rad.
        rotation_error_rad: f64,
    },
    /// The search found no path within its budget.
    #[error("no plan found within the budget ({iterations} iterations, {queries} collision queries, {elapsed_s:.3} s)")]
    NoPlan {
        /// Collision queries made.
        queries: usize,
        /// Time spent, s.
        elapsed_s: f64,
        /// Iterations done.
        iterations: usize,
    },
    /// A collision query refused its input.
    #[error("collision model: {0}")]
    Collision(#[from] CollisionError),
    /// A step produced something it must not (a bug; please report).
    #[error("internal error: {0}")]
    Internal(String),
}

impl MotionError {
    /// Whether the request itself is at fault (exit code 2 of the CLI); `false` for
    /// [`MotionError::NoPlan`] and [`MotionError::Internal`].
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, MotionError::NoPlan { .. } | MotionError::Internal(_))
    }
}

/// A search planner: a free path from `start` to any of `goals` (all checked free), every
/// segment accepted by [`CollisionModel::motion_valid`] or stricter. A new planner is one new file
/// implementing this trait.
pub trait MotionPlanner {
    /// The name reported in [`MotionPlan::planner`].
    fn name(&self) -> &'static str;

    /// Searches within `budget`, drawing from a stream seeded by `seed`.
    fn solve(
        &self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        start: &[f64],
        goals: &[Vec<f64>],
        budget: &Budget,
        seed: u64,
    ) -> Result<(Vec<Vec<f64>>, SearchStats), MotionError>;
}

fn check_joints(model: &CollisionModel, q: &[f64], what: &'static str) -> Result<(), MotionError> {
    let robot = model.robot();
    if q.len() != robot.dof() {
        return Err(MotionError::InvalidInput(format!(
            "{what} has {} joint values, the robot has {} joints",
            q.len(),
            robot.dof()
        )));
    }
    for (i, &v) in q.iter().enumerate() {
        let (lo, hi) = (robot.lower_limits_rad()[i], robot.upper_limits_rad()[i]);
        if !v.is_finite() {
            return Err(MotionError::InvalidInput(format!(
                "{what}: joint `{}` is not finite ({v})",
                robot.joint_names()[i]
            )));
        }
        if v < lo || v > hi {
            return Err(MotionError::OutOfLimits {
                what,
                joint: robot.joint_names()[i].clone(),
                value_rad: v,
                lower_rad: lo,
                upper_rad: hi,
            });
        }
    }
    Ok(())
}

fn check_budget(options: &MotionOptions) -> Result<(), MotionError> {
    let t = options.budget.time_limit_s;
    if !(t.is_finite() && t > 0.0) {
        return Err(MotionError::InvalidInput(format!(
            "time_limit_s must be finite and > 0, got {t}"
        )));
    }
    if options.budget.max_iterations == 0 {
        return Err(MotionError::InvalidInput(
            "max_iterations must be >= 1".into(),
        ));
    }
    let g = options.shortcut_min_gain_rad;
    if !(g.is_finite() && g >= 0.0) {
        return Err(MotionError::InvalidInput(format!(
            "shortcut_min_gain_rad must be finite and >= 0, got {g}"
        )));
    }
    if let Some(s) = &options.smooth {
        s.validate()?;
    }
    options.planner.validate()
}

/// Seeds of the pipeline's random streams, one per step.
fn stream_seed(seed: u64, step: u64) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(step.wrapping_mul(0xbf58_476d_1ce4_e5b9))
}

/// Plans a free joint path for `request` (see the module docs for the steps).
pub fn motion_plan(
    model: &CollisionModel,
    request: &MotionRequest,
    options: &MotionOptions,
) -> Result<MotionPlan, MotionError> {
    let mut ws = model.workspace();
    motion_plan_with(model, &mut ws, request, options)
}

/// [`motion_plan`] with a caller's workspace (no allocation for the collision queries).
pub fn motion_plan_with(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    request: &MotionRequest,
    options: &MotionOptions,
) -> Result<MotionPlan, MotionError> {
    let t0 = Instant::now();
    check_budget(options)?;
    let start = &request.start_rad;
    check_joints(model, start, "start")?;
    if matches!(&request.goal, Goal::Joints(q) if q == start) {
        return Err(MotionError::InvalidInput(
            "start and goal are the same configuration: there is nothing to plan".into(),
        ));
    }
    if !model.is_valid(ws, start)? {
        return Err(MotionError::StartInCollision(
            model.min_distance(ws, start)?,
        ));
    }
    let goals = match &request.goal {
        Goal::Joints(q) => {
            check_joints(model, q, "goal")?;
            if !model.is_valid(ws, q)? {
                return Err(MotionError::GoalInCollision(model.min_distance(ws, q)?));
            }
            vec![q.clone()]
        }
        Goal::Pose(target) => goal::ik_goals(
            model,
            ws,
            target,
            start,
            &options.goal,
            stream_seed(options.seed, 1),
        )?,
    };

    // 3. The straight motion, else the search.
    let mut sp = checker::Space::new(model, ws);
    let direct = goals.iter().find_map(|g| match sp.free(start, g) {
        Ok(true) => Some(Ok(g.clone())),
        Ok(false) => None,
        Err(e) => Some(Err(e)),
    });
    let (raw, stats, planner) = match direct.transpose()? {
        Some(g) => (vec![start.clone(), g], SearchStats::default(), "direct"),
        None => {
            let p = &options.planner;
            let (path, stats) = p.solve(
                model,
                sp.ws,
                start,
                &goals,
                &options.budget,
                stream_seed(options.seed, 2),
            )?;
            (path, stats, p.name())
        }
    };
    let planning_time_s = t0.elapsed().as_secs_f64();
    finish(
        &mut sp,
        start,
        raw,
        &goals,
        Found {
            planner,
            planning_time_s,
            stats,
        },
        options,
    )
}

/// What found a raw path: [`finish`]'s bookkeeping.
struct Found {
    planner: &'static str,
    planning_time_s: f64,
    stats: SearchStats,
}

/// Steps 4–6 of [`motion_plan`] on a free `raw` path from `start` to one of `goals`.
fn finish(
    sp: &mut checker::Space<'_>,
    start: &[f64],
    raw: Vec<Vec<f64>>,
    goals: &[Vec<f64>],
    found: Found,
    options: &MotionOptions,
) -> Result<MotionPlan, MotionError> {
    let model = sp.model;
    // 4–5. Simplification and smoothing; each stage's path is kept for the validation.
    let t1 = Instant::now();
    let mut path = raw.clone();
    simplify::dedup(&mut path);
    // `(path, corners rounded)` of each stage, the last one's first.
    let mut stages = vec![(path.clone(), 0)];
    if path.len() > 2 {
        path = simplify::reduce_vertices(sp, &path)?;
        stages.push((path.clone(), 0));
        path = simplify::shortcut(
            sp,
            path,
            options.shortcut_attempts,
            options.shortcut_min_gain_rad,
            stream_seed(options.seed, 3),
        )?;
        stages.push((path.clone(), 0));
    }
    if let Some(s) = &options.smooth {
        let (p, n) = smooth::round_corners(sp, &path, s)?;
        stages.push((p, n));
    }
    let simplify_time_s = t1.elapsed().as_secs_f64();

    // 6. Validation. The segment check is exact up to its motion resolution only, and the
    // shortcuts and the corner rounding keep pieces of checked segments without checking them
    // as segments of their own (doing so doubled the simplification's cost): in rare cases
    // (about 1 problem in 400 of MotionBenchMaker) such a piece grazes an obstacle between
    // the configurations its parent's check visited. Then the previous stage's path is
    // validated instead (`MotionPlan::stages_dropped`); the raw path's segments are the
    // search's certified edges.
    let t2 = Instant::now();
    let mut stages_dropped = 0;
    let mut rejected: Option<Vec<Vec<f64>>> = None;
    let (path, corners_rounded) = loop {
        let Some((path, corners)) = stages.pop() else {
            return Err(MotionError::Internal(
                "every stage of the path collides, the search's own too".into(),
            ));
        };
        if path.first().map(Vec::as_slice) != Some(start) {
            return Err(MotionError::Internal(
                "the path does not begin at the start".into(),
            ));
        }
        if !path.last().is_some_and(|g| goals.contains(g)) {
            return Err(MotionError::Internal(
                "the path does not end at a goal".into(),
            ));
        }
        // A stage that changed nothing fails as the one after it did.
        if rejected.as_ref() != Some(&path) && sp.first_blocked(&path)?.is_none() {
            break (path, corners);
        }
        stages_dropped += 1;
        rejected = Some(path);
    };
    let goal_rad = path.last().cloned().unwrap_or_default();
    let min_clearance_m = if options.measure_clearance {
        Some(min_clearance(model, sp.ws, &path)?)
    } else {
        None
    };
    let validate_time_s = t2.elapsed().as_secs_f64();

    Ok(MotionPlan {
        path_rad: path,
        raw_path_rad: raw,
        goal_rad,
        planner: found.planner,
        planning_time_s: found.planning_time_s,
        simplify_time_s,
        validate_time_s,
        stats: found.stats,
        corners_rounded,
        stages_dropped,
        min_clearance_m,
    })
}

/// Simplifies and smooths a given free joint `path` — another planner's, a policy's rollout —
/// exactly as [`motion_plan`] does its search's path (steps 4–6: vertex reduction, shortcuts,
/// corner rounding, validation; `options.seed` seeds the shortcuts), from `path[0]` to its last
/// waypoint. Every segment of `path` is checked first: one that the segment check does not
/// accept is [`MotionError::InvalidInput`]. [`MotionPlan::planner`] is `planner`; its search
/// times and counters are zero.
pub fn simplify_path(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    path: &[Vec<f64>],
    planner: &'static str,
    options: &MotionOptions,
) -> Result<MotionPlan, MotionError> {
    simplify_with(model, ws, path, planner, options, true)
}

/// [`simplify_path`] of a path whose segments the caller has checked with the segment check
/// already (the policy's rollout): they are not checked again before the simplification.
pub(crate) fn simplify_checked_path(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    path: &[Vec<f64>],
    planner: &'static str,
    options: &MotionOptions,
) -> Result<MotionPlan, MotionError> {
    simplify_with(model, ws, path, planner, options, false)
}

fn simplify_with(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    path: &[Vec<f64>],
    planner: &'static str,
    options: &MotionOptions,
    check_segments: bool,
) -> Result<MotionPlan, MotionError> {
    check_budget(options)?;
    let (Some(first), Some(last)) = (path.first(), path.last()) else {
        return Err(MotionError::InvalidInput("the path is empty".into()));
    };
    for q in path {
        check_joints(model, q, "path waypoint")?;
    }
    let mut sp = checker::Space::new(model, ws);
    if check_segments {
        if !model.is_valid(sp.ws, first)? {
            return Err(MotionError::InvalidInput(
                "the path's first waypoint is in collision".into(),
            ));
        }
        if let Some(k) = sp.first_blocked(path)? {
            return Err(MotionError::InvalidInput(format!(
                "segment {k} of the given path is not free"
            )));
        }
    }
    let goals = [last.clone()];
    finish(
        &mut sp,
        first,
        path.to_vec(),
        &goals,
        Found {
            planner,
            planning_time_s: 0.0,
            stats: SearchStats::default(),
        },
        options,
    )
}

/// Whether the segment `q0 → q1` is free by the planners' segment check (conservative
/// advancement, see the module docs).
pub fn segment_free(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    q0: &[f64],
    q1: &[f64],
) -> Result<bool, MotionError> {
    checker::Checker::new(model.dof()).segment_free(model, ws, q0, q1)
}

/// The smallest signed distance over the configurations [`CollisionModel::motion_valid`]
/// checks along every segment of `path`, m.
pub fn min_clearance(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    path: &[Vec<f64>],
) -> Result<f64, MotionError> {
    let mut best = f64::INFINITY;
    let mut q = vec![0.0; model.dof()];
    if let [only] = path {
        return Ok(model.min_distance(ws, only)?.distance_m);
    }
    for w in path.windows(2) {
        let n = model.motion_intervals(&w[0], &w[1])?;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            for ((v, a), b) in q.iter_mut().zip(&w[0]).zip(&w[1]) {
                *v = a + (b - a) * t;
            }
            // Only a configuration nearer than the path so far changes the answer, so
            // pairs at least that far are not computed.
            best = model.min_distance_below(ws, &q, best)?;
        }
    }
    Ok(best)
}
