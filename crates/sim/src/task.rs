//! One reach-task env: the rapier world, the action → IK → joint-target pipeline, episode
//! sampling, the reward and the observation.
//!
//! # A step
//! 1. The action `a ∈ [−1, 1]³` (clipped; NaN/∞ is an error and nothing moves) becomes the TCP
//!    goal `p* = p_tcp + max_step_m · a` (base frame), with the episode's tool orientation held
//!    (the suction cup pointing down for sampled episodes).
//! 2. IK (`Scr3Decoupled` by default, seeded by the current joint command) gives `q*`; the
//!    joint command moves toward it by at most `max_joint_speed_rad_s · control_period_s` per
//!    joint (the whole joint step scaled uniformly, keeping its direction) and stays within the
//!    joint limits. If IK fails the command is held
//!    (`info.ik_failed`).
//! 3. `Dynamic`: the position motors follow the command as a linear ramp for
//!    `control_period_s`, in `substeps()` rapier steps; each substep's motor target is the
//!    ramp at the substep's midpoint, with the ramp velocity as feed-forward.
//!    `Kinematic`: the joints are set to the command; collisions are parry queries on the
//!    collider shapes at the FK link poses ([`m2acd_scene::CollisionModel`]), the rapier world is not moved.
//! 4. The TCP is the kinematics' FK of the measured joints. Reward, termination (success,
//!    leaving the workspace, optional collision) and truncation (`max_steps`) follow. With the
//!    reward's optional clearance term on (`clearance_weight > 0`), the robot's clearance to
//!    the non-table obstacles at the measured joints is measured first (one collision-model
//!    query per step, culled at the margin; none when the term is off or in free space).

use std::sync::Arc;

use m2acd_kinematics::{InverseKinematicsSolver, Robot, Scr3Decoupled};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{ControlMode, SceneSplit, Sector, TaskConfig};
use crate::families::{Family, Problem, ProblemGenerator, TEST_SEED_OFFSET};
use crate::observation::{self, OBSTACLE_DIM, OBS_DIM, OBS_JOINTS, OBS_MAX_DIM};
use crate::reward::{RewardBreakdown, StepEvents};
use crate::safety::SafetyFilter;
use crate::world::RobotWorld;
use crate::SimError;
use m2acd_scene::{CollisionModel, CollisionWorkspace, ContactSummary, Scene};

/// A shareable IK solver.
pub type SharedIk = Arc<dyn InverseKinematicsSolver + Send + Sync>;

/// An IK result is accepted when it reaches the goal within this distance, metres.
pub(crate) const IK_ACCEPT_POSITION_M: f64 = 1e-3;
/// … and this orientation error, radians.
pub(crate) const IK_ACCEPT_ROTATION_RAD: f64 = 1e-2;

/// Tolerance of the per-step IK solve (position m, rotation rad) built by [`ReachTask::new`]:
/// far below [`IK_ACCEPT_POSITION_M`] and the success radius, yet Newton stops an iteration or
/// two earlier than at the solver's default `1e-9`.
const STEP_IK_TOLERANCE: f64 = 1e-7;

/// Random restarts of the sampling IK built by [`ReachTask::new`]: a candidate that needs more
/// is redrawn, which is far cheaper than the solver's default 200 restarts per rejected candidate.
const SAMPLE_IK_MAX_RESTARTS: usize = 4;

/// A step's IK solution farther than this from the current command (any joint, rad) is a
/// branch jump (a random restart) and is rejected like a failure.
pub(crate) const IK_MAX_JUMP_RAD: f64 = 0.5;

/// A provable bound on where a tool pose can be reached, used to skip sampling IK solves that
/// cannot succeed (a failing solve runs every restart: most of a reset's time).
///
/// `anchor` is a link origin that no joint moves (SCR3: the shoulder), `wrist_in_tcp` a link
/// origin that is fixed in the TCP frame (SCR3: the wrist centre, 0.18 m behind the TCP) and
/// `reach` the length of the chain between them (every link offset is rigid, so by the triangle
/// inequality `|wrist(q) − anchor| ≤ reach` for every `q`). A solution `q` of a goal `(p, R)` has
/// `|p − p(q)| ≥ |w_goal − anchor| − reach − |wrist_in_tcp| · angle(R, R(q))` with
/// `w_goal = p + R · wrist_in_tcp`, so a goal with
/// `|w_goal − anchor| > reach + IK_ACCEPT_POSITION_M + |wrist_in_tcp| · IK_ACCEPT_ROTATION_RAD`
/// can only get a solution that the acceptance test rejects: skipping its solve leaves the
/// sampled episodes (and the RNG stream) exactly as they were.
#[derive(Debug, Clone, Copy)]
struct ReachBound {
    anchor: Vector3<f64>,
    wrist_in_tcp: Vector3<f64>,
    reach: f64,
}

impl ReachBound {
    /// Finds the anchor, the wrist and the reach from the chain's FK at random configurations;
    /// `None` when the chain has no such structure (e.g. a prismatic joint between them).
    fn new(robot: &Robot) -> Option<Self> {
        const EPS: f64 = 1e-9;
        let mut rng = ChaCha8Rng::seed_from_u64(0x0072_6561_6368);
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        let mut samples = Vec::new();
        for _ in 0..16 {
            let q: Vec<f64> = (0..robot.dof())
                .map(|i| {
                    let (a, b) = (
                        lo[i].max(-std::f64::consts::PI),
                        hi[i].min(std::f64::consts::PI),
                    );
                    if a < b {
                        rng.random_range(a..=b)
                    } else {
                        a
                    }
                })
                .collect();
            let links = robot.link_poses(&q).ok()?;
            let tcp = robot.fk(&q).ok()?;
            samples.push((links, tcp));
        }
        let n = samples[0].0.len();
        let origin =
            |s: &(Vec<Isometry3<f64>>, Isometry3<f64>), i: usize| s.0[i].translation.vector;
        let in_tcp = |s: &(Vec<Isometry3<f64>>, Isometry3<f64>), i: usize| {
            s.1.inverse_transform_point(&s.0[i].translation.vector.into())
                .coords
        };
        let anchor_i = (0..n).rev().find(|&i| {
            samples
                .iter()
                .all(|s| (origin(s, i) - origin(&samples[0], i)).norm() < EPS)
        })?;
        let wrist_i = (anchor_i..n).find(|&i| {
            samples
                .iter()
                .all(|s| (in_tcp(s, i) - in_tcp(&samples[0], i)).norm() < EPS)
        })?;
        let mut reach = 0.0;
        for i in anchor_i..wrist_i {
            let len = |s: &(Vec<Isometry3<f64>>, Isometry3<f64>)| {
                (origin(s, i + 1) - origin(s, i)).norm()
            };
            let l0 = len(&samples[0]);
            if samples.iter().any(|s| (len(s) - l0).abs() > EPS) {
                return None;
            }
            reach += l0;
        }
        Some(Self {
            anchor: origin(&samples[0], anchor_i),
            wrist_in_tcp: in_tcp(&samples[0], wrist_i),
            reach,
        })
    }

    /// No solution of `goal` can pass the sampling IK's acceptance test.
    fn certainly_unreachable(&self, goal: &Isometry3<f64>) -> bool {
        let w = goal * nalgebra::Point3::from(self.wrist_in_tcp);
        let slack = IK_ACCEPT_POSITION_M + self.wrist_in_tcp.norm() * IK_ACCEPT_ROTATION_RAD + 1e-6;
        (w.coords - self.anchor).norm() > self.reach + slack
    }
}

/// Diagnostics of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// The TCP reached the target (`distance_m <= success_radius_m`).
    pub success: bool,
    /// TCP–target distance after the step, metres.
    pub distance_m: f64,
    /// Robot contact with the table, an obstacle or itself during the step (at its end, or
    /// on the way with `check_motion`).
    pub collided: bool,
    /// With `TaskConfig::check_motion`: the step's end was free but its joint motion was not.
    pub swept_collision: bool,
    /// Which contacts.
    pub contacts: ContactSummary,
    /// With the reward's clearance term on: the clearance `c` it was computed from (m, robot to
    /// the non-table obstacles after the step, at least 0, capped at `clearance_margin_m`;
    /// `+∞` without such obstacles). `None` when the term is off.
    pub clearance_m: Option<f64>,
    /// The TCP left the workspace bounds.
    pub left_workspace: bool,
    /// IK found no solution for the goal; the joint command was held.
    pub ik_failed: bool,
    /// With `TaskConfig::safety_filter`: the filter changed the asked TCP displacement.
    pub safety_filtered: bool,
    /// The reward and its parts.
    pub reward: RewardBreakdown,
    /// Steps taken in this episode, this one included.
    pub episode_step: u32,
}

/// What [`ReachTask::step`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Reward (`info.reward.total` as f32).
    pub reward: f32,
    /// The episode ended inside the MDP (success, left the workspace, collision if configured).
    pub terminated: bool,
    /// The episode was cut at `max_steps`.
    pub truncated: bool,
    /// Diagnostics.
    pub info: StepInfo,
}

/// One reach-task env; owns its rapier world and its episode RNG.
pub struct ReachTask {
    config: TaskConfig,
    robot: Arc<Robot>,
    /// IK for episode sampling (start and target configurations, seeded from home).
    ik: SharedIk,
    /// IK for the per-step solve, warm-started from the joint command.
    step_ik: SharedIk,
    world: RobotWorld,
    /// Index in `robot.link_names()` of each rapier body (`world.link_names()` order).
    body_links: Vec<usize>,
    /// Skips sampling IK solves that cannot succeed.
    reach_bound: Option<ReachBound>,
    /// The robot among the table, the config's obstacles and the episode's scene.
    collision: Arc<CollisionModel>,
    /// Builds scene-family episodes and the collision model of a scene.
    generator: ProblemGenerator,
    /// `TaskConfig::scene_families`, parsed.
    families: Vec<Family>,
    /// The episode's obstacles beyond the config's (empty in free space).
    scene: Scene,
    /// The scene-family problem of the episode, if it is one.
    problem: Option<Problem>,
    /// Chain links whose origins are the obstacle encoding's elbow and wrist.
    encoding_links: [usize; 2],
    /// Scratch for link poses.
    link_buf: Vec<Isometry3<f64>>,
    /// Length of the observation (`TaskConfig::observation_dim`).
    obs_dim: usize,
    /// Scratch of the collision queries.
    collision_ws: CollisionWorkspace,
    /// Contacts after the last step or reset.
    contacts: ContactSummary,
    /// Scratch of the safety filter (per-link clearances before and after, gradients,
    /// barriers), kept so that a step allocates nothing.
    filter_scratch: FilterScratch,
    rng: ChaCha8Rng,
    home_q_rad: Vec<f64>,
    tool_down: UnitQuaternion<f64>,
    tool_rotation: UnitQuaternion<f64>,
    q_rad: Vec<f64>,
    qd_rad_s: Vec<f64>,
    q_cmd_rad: Vec<f64>,
    tcp: Isometry3<f64>,
    target_m: [f64; 3],
    prev_action: [f32; 3],
    distance_m: f64,
    /// The episode's detour field (reward's detour term on and obstacles present).
    detour: Option<crate::detour::DetourField>,
    /// The detour `δ` at the TCP (0 without a field).
    detour_m: f64,
    steps: u32,
    time_s: f64,
    obs: [f32; OBS_MAX_DIM],
    done: bool,
    last_info: StepInfo,
}

/// What the safety filter lets a step do: the TCP displacement (m), whether the filter changed
/// the asked one, and its step-IK goal when the filter has solved it already.
type FilteredStep = ([f64; 3], bool, Option<Vec<f64>>);

/// Scratch of [`ReachTask`]'s safety filter.
#[derive(Debug, Clone, Default)]
struct FilterScratch {
    q0: Vec<f64>,
    h0: Vec<f64>,
    h1: Vec<f64>,
    grads: Vec<[f64; 3]>,
    barriers: Vec<(f64, [f64; 3])>,
}

/// The task's home configuration: elbow up, forearm reaching forward, tool pointing down
/// (`q2 + q4 + q6 = π` on the SCR3), clamped to `robot`'s limits. Its TCP orientation is the
/// "tool down" of sampled episodes.
pub fn home_q_rad(robot: &Robot) -> Vec<f64> {
    let mut q = vec![0.0, 0.5, 0.0, 1.6, 0.0, std::f64::consts::PI - 2.1, 0.0];
    q.truncate(robot.dof());
    q.resize(robot.dof(), 0.0);
    for (i, v) in q.iter_mut().enumerate() {
        *v = v.clamp(robot.lower_limits_rad()[i], robot.upper_limits_rad()[i]);
    }
    q
}

pub(crate) fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl ReachTask {
    /// The SCR3 (`Robot::scr3()`) with the `Scr3Decoupled` IK: for episode sampling the
    /// solver's defaults but at most 4 random restarts (so that rejected candidates stay
    /// cheap), and for the per-step solve a tolerance of `1e-7` (m, rad) with no
    /// random restarts. A restart starts from a random configuration, so its solution is a
    /// branch jump that the step rejects anyway (`IK_MAX_JUMP_RAD`); without restarts a goal
    /// the warm-started Newton cannot reach costs one attempt instead of 201.
    pub fn new(config: TaskConfig) -> Result<Self, SimError> {
        let (sample_ik, step_ik) = Self::decoupled_solvers();
        Self::with_solvers(config, Arc::new(Robot::scr3()), sample_ik, step_ik)
    }

    /// The `Scr3Decoupled` pair [`Self::new`] uses, `(sample_ik, step_ik)`: episode sampling
    /// with at most `SAMPLE_IK_MAX_RESTARTS` restarts (a candidate needing more is redrawn),
    /// and the per-step solve at `STEP_IK_TOLERANCE` without restarts (a restart's solution
    /// would be a joint jump the step refuses anyway). Bindings use it so that every front
    /// end simulates the same task.
    pub fn decoupled_solvers() -> (SharedIk, SharedIk) {
        let step_ik = Scr3Decoupled::default()
            .with_tolerances(STEP_IK_TOLERANCE, STEP_IK_TOLERANCE)
            .with_max_restarts(0);
        (
            Arc::new(Scr3Decoupled::default().with_max_restarts(SAMPLE_IK_MAX_RESTARTS)),
            Arc::new(step_ik),
        )
    }

    /// Any 7-joint robot and IK solver. The episode RNG starts from seed 0 until the first
    /// [`Self::reset`].
    pub fn with_robot(
        config: TaskConfig,
        robot: Arc<Robot>,
        ik: SharedIk,
    ) -> Result<Self, SimError> {
        let step_ik = Arc::clone(&ik);
        Self::with_solvers(config, robot, ik, step_ik)
    }

    /// Any 7-joint robot, with one IK solver for episode sampling (`sample_ik`, seeded from the
    /// home configuration) and one for the per-step solve (`step_ik`, warm-started from the
    /// joint command; its result is accepted within 1 mm / 0.01 rad and a 0.5 rad joint jump).
    /// The episode RNG starts from seed 0 until the first [`Self::reset`].
    pub fn with_solvers(
        config: TaskConfig,
        robot: Arc<Robot>,
        sample_ik: SharedIk,
        step_ik: SharedIk,
    ) -> Result<Self, SimError> {
        let ik = sample_ik;
        config.validate()?;
        if robot.dof() != OBS_JOINTS {
            return Err(SimError::InvalidRobot(format!(
                "the observation layout needs {OBS_JOINTS} joints, the robot has {}",
                robot.dof()
            )));
        }
        let mut world = Self::build_world(&robot, &config)?;
        if world.joint_names() != robot.joint_names() {
            return Err(SimError::InvalidRobot(format!(
                "rapier joints {:?} differ from the kinematic chain {:?}",
                world.joint_names(),
                robot.joint_names()
            )));
        }
        let body_links = world
            .link_names()
            .iter()
            .map(|name| {
                robot
                    .link_names()
                    .iter()
                    .position(|l| l == name)
                    .ok_or_else(|| {
                        SimError::InvalidRobot(format!("rapier body `{name}` is no chain link"))
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let families = config.families()?;
        let generator = ProblemGenerator::with_robot(
            &config,
            Arc::clone(&robot),
            Arc::clone(&ik),
            Arc::clone(&step_ik),
        )?;
        // The task's model in free space is the generator's (built once).
        let collision = Arc::new(generator.base_model().clone());
        let children = robot.joint_child_links();
        let encoding_links = [
            children.get(3).copied().unwrap_or(0),
            children.get(5).copied().unwrap_or(0),
        ];
        let obs_dim = config.observation_dim();
        let link_buf = vec![Isometry3::identity(); robot.link_names().len()];
        let collision_ws = collision.workspace();
        let reach_bound = ReachBound::new(&robot);
        let home_q_rad = home_q_rad(&robot);
        let home_tcp = robot.fk(&home_q_rad)?;
        let tool_down = home_tcp.rotation;
        world.set_joint_positions(&home_q_rad);
        let mut task = Self {
            config,
            robot,
            ik,
            step_ik,
            world,
            body_links,
            reach_bound,
            collision,
            generator,
            families,
            scene: Scene::new(),
            problem: None,
            encoding_links,
            link_buf,
            obs_dim,
            collision_ws,
            contacts: ContactSummary::default(),
            filter_scratch: FilterScratch::default(),
            rng: ChaCha8Rng::seed_from_u64(0),
            q_rad: home_q_rad.clone(),
            qd_rad_s: vec![0.0; OBS_JOINTS],
            q_cmd_rad: home_q_rad.clone(),
            home_q_rad,
            tool_down,
            tool_rotation: tool_down,
            tcp: home_tcp,
            target_m: vec3(&home_tcp.translation.vector),
            prev_action: [0.0; 3],
            distance_m: 0.0,
            detour: None,
            detour_m: 0.0,
            steps: 0,
            time_s: 0.0,
            obs: [0.0; OBS_MAX_DIM],
            done: false,
            last_info: StepInfo::default(),
        };
        task.refresh_observation();
        Ok(task)
    }

    /// The config this env runs.
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }

    /// The robot model.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Seeds the episode RNG and starts a new episode drawn from it.
    pub fn reset(&mut self, seed: u64) -> Result<&[f32], SimError> {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.reset_next()
    }

    /// Starts a new episode drawn from the env's RNG stream (used by autoreset, so a run is
    /// reproducible from its reset seeds).
    pub fn reset_next(&mut self) -> Result<&[f32], SimError> {
        if !self.families.is_empty() {
            return self.reset_from_families();
        }
        let (q, target) = self.sample_episode()?;
        self.tool_rotation = self.tool_down;
        self.begin_episode(&q, target)?;
        Ok(self.observation())
    }

    /// A scene-family episode: a uniform family of the config and a problem seed of the
    /// configured split (`scene_split`), both from the episode RNG (a problem the generator cannot build is
    /// redrawn, up to `max_sampling_attempts` times).
    fn reset_from_families(&mut self) -> Result<&[f32], SimError> {
        let mut last = None;
        for _ in 0..self.config.max_sampling_attempts {
            let family = self.families[self.rng.random_range(0..self.families.len())];
            let seed = self.rng.random_range(0..TEST_SEED_OFFSET)
                + match self.config.scene_split {
                    SceneSplit::Train => 0,
                    SceneSplit::Test => TEST_SEED_OFFSET,
                };
            match self.generator.generate(family, seed) {
                Ok(problem) => {
                    self.reset_to_problem(&problem)?;
                    return Ok(self.observation());
                }
                Err(e) => last = Some(e),
            }
        }
        Err(last.unwrap_or(SimError::SamplingFailed {
            attempts: 0,
            reason: "no attempt".into(),
        }))
    }

    /// Starts the episode of a scene-family problem: its obstacles, start joints and target
    /// (the tool held down).
    pub fn reset_to_problem(&mut self, problem: &Problem) -> Result<&[f32], SimError> {
        self.set_scene(&problem.scene)?;
        self.reset_to(&problem.start_q_rad, problem.target_m)?;
        self.problem = Some(problem.clone());
        Ok(self.observation())
    }

    /// Sets the obstacles of the following episodes started by [`Self::reset_to`] (beyond the
    /// table and the config's boxes; any scene, not only a generator's). A reset that draws
    /// a scene-family problem replaces it. In the `Dynamic` mode the rapier world does not
    /// hold these obstacles: their contacts come from the collision model at the measured
    /// joints after every step (the arm is not pushed back by them).
    pub fn set_scene(&mut self, scene: &Scene) -> Result<(), SimError> {
        self.collision = Arc::new(self.generator.model_with(scene)?);
        self.collision_ws = self.collision.workspace();
        self.scene = scene.clone();
        self.problem = None;
        Ok(())
    }

    /// Sets `scene` and starts an episode drawn from the RNG seeded with `seed` as in free
    /// space (start and target in `sampling_region`, at the configured distances), both
    /// collision-free among the scene's obstacles; the scene-family draw is skipped.
    pub fn reset_in_scene(&mut self, scene: &Scene, seed: u64) -> Result<&[f32], SimError> {
        self.set_scene(scene)?;
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        let (q, target) = self.sample_episode()?;
        self.tool_rotation = self.tool_down;
        self.begin_episode(&q, target)?;
        self.problem = None;
        Ok(self.observation())
    }

    /// The episode's obstacles beyond the table and the config's boxes.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene-family problem of the episode, if it is one.
    pub fn problem(&self) -> Option<&Problem> {
        self.problem.as_ref()
    }

    /// The problem generator of this task's robot and table.
    pub fn generator(&self) -> &ProblemGenerator {
        &self.generator
    }

    /// Starts an episode from the given joint angles (rad) and target (m, base frame); the tool
    /// orientation of `start_q_rad` is held during the episode.
    pub fn reset_to(
        &mut self,
        start_q_rad: &[f64],
        target_m: [f64; 3],
    ) -> Result<&[f32], SimError> {
        if start_q_rad.len() != self.robot.dof() {
            return Err(SimError::InvalidEpisode(format!(
                "start has {} joints, the robot {}",
                start_q_rad.len(),
                self.robot.dof()
            )));
        }
        if start_q_rad.iter().any(|v| !v.is_finite()) || target_m.iter().any(|v| !v.is_finite()) {
            return Err(SimError::InvalidEpisode(
                "non-finite start or target".into(),
            ));
        }
        if !self.robot.within_limits(start_q_rad) {
            return Err(SimError::InvalidEpisode(
                "start outside the joint limits".into(),
            ));
        }
        if !self.config.workspace.contains(target_m) {
            return Err(SimError::InvalidEpisode(format!(
                "target {target_m:?} m outside the workspace ({})",
                self.config.workspace
            )));
        }
        let tcp = self.robot.fk(start_q_rad)?;
        let tcp_m = vec3(&tcp.translation.vector);
        if !self.config.workspace.contains(tcp_m) {
            return Err(SimError::InvalidEpisode(format!(
                "start TCP {tcp_m:?} m outside the workspace ({})",
                self.config.workspace
            )));
        }
        // A target inside an obstacle of the scene cannot be reached without contact.
        let target_point = nalgebra::Point3::from(target_m);
        for ob in &self.scene.obstacles {
            let local = ob.pose.inverse_transform_point(&target_point);
            if ob.shape.signed_distance(&local).is_some_and(|d| d < 0.0) {
                return Err(SimError::InvalidEpisode(format!(
                    "the target {target_m:?} m is inside obstacle `{}`",
                    ob.name
                )));
            }
        }
        // A start in contact with an obstacle of the scene is refused, naming the pair (the
        // table and the robot's own links are left as before: the free-space planner starts
        // from IK solutions that the self pairs may find within a few millimetres).
        if self.contacts_at(start_q_rad)?.obstacle {
            let p = self
                .collision
                .min_distance(&mut self.collision_ws, start_q_rad)
                .map_err(|e| SimError::InvalidEpisode(format!("collision check: {e}")))?;
            // The deepest pair names the obstacle unless a self pair is deeper still.
            return Err(SimError::InvalidEpisode(
                if matches!(p.other, m2acd_scene::Closest::Obstacle(_)) {
                    format!(
                        "the start is in collision: {p} (signed distance {:.4} m)",
                        p.distance_m
                    )
                } else {
                    "the start is in collision with an obstacle of the scene".into()
                },
            ));
        }
        self.tool_rotation = tcp.rotation;
        self.begin_episode(start_q_rad, target_m)?;
        self.problem = None;
        Ok(self.observation())
    }

    /// Contacts of the robot at joints `q` from the collision model alone (no rapier pipeline
    /// runs, see [`crate::world::collision_model`]).
    fn contacts_at(&mut self, q: &[f64]) -> Result<ContactSummary, SimError> {
        self.collision
            .contacts(&mut self.collision_ws, q)
            .map_err(|e| SimError::InvalidEpisode(format!("collision check: {e}")))
    }

    /// The TCP's detour `δ` in the episode's detour field (m; 0 with the reward's detour term
    /// off or without obstacles; [`crate::detour`]).
    pub fn detour_m(&self) -> f64 {
        self.detour_m
    }

    /// The joint command one step moves to towards the IK goal `q_goal`, and its change:
    /// the move scaled uniformly to the joint speed limit (which keeps the joint-space
    /// direction, so the TCP still heads for the goal and the tool orientation is kept), then
    /// clamped to the joint limits.
    fn joint_command(&self, q_goal: &[f64]) -> ([f64; OBS_JOINTS], [f64; OBS_JOINTS]) {
        let max_dq = self.config.max_joint_speed_rad_s * self.config.control_period_s;
        let lo = self.robot.lower_limits_rad();
        let hi = self.robot.upper_limits_rad();
        let worst = q_goal
            .iter()
            .zip(&self.q_cmd_rad)
            .take(OBS_JOINTS)
            .fold(0.0f64, |w, (g, c)| w.max((g - c).abs()));
        let scale = if worst > max_dq { max_dq / worst } else { 1.0 };
        let mut dq = [0.0f64; OBS_JOINTS];
        let mut q_new = [0.0f64; OBS_JOINTS];
        for i in 0..OBS_JOINTS {
            let target =
                (self.q_cmd_rad[i] + (q_goal[i] - self.q_cmd_rad[i]) * scale).clamp(lo[i], hi[i]);
            dq[i] = target - self.q_cmd_rad[i];
            q_new[i] = target;
        }
        (dq, q_new)
    }

    /// The step IK's joint goal for the TCP at `goal_p` (tool orientation held), warm-started
    /// from the joint command; `None` when no solution passes the acceptance test (position,
    /// rotation, and no joint jumping more than `IK_MAX_JUMP_RAD`).
    fn step_goal_q(&self, goal_p: &Vector3<f64>) -> Option<Vec<f64>> {
        let goal = Isometry3::from_parts(Translation3::from(*goal_p), self.tool_rotation);
        match self.step_ik.solve(&self.robot, &goal, &self.q_cmd_rad) {
            Ok(sol)
                if sol.position_error_m <= IK_ACCEPT_POSITION_M
                    && sol.rotation_error_rad <= IK_ACCEPT_ROTATION_RAD
                    && sol
                        .q
                        .iter()
                        .zip(&self.q_cmd_rad)
                        .all(|(a, b)| (a - b).abs() <= IK_MAX_JUMP_RAD) =>
            {
                Some(sol.q)
            }
            _ => None,
        }
    }

    /// The safety filter's per-link clearances `h_l` at `q` into `out`: each link to the
    /// obstacles and the table (less the model's padding), capped at `cap_m`.
    fn filter_clearances(
        &mut self,
        q: &[f64],
        cap_m: f64,
        out: &mut Vec<f64>,
    ) -> Result<(), SimError> {
        let pad = self.collision.padding_m();
        self.collision
            .link_obstacle_distances(&mut self.collision_ws, q, true, pad + cap_m, out)
            .map_err(|e| SimError::InvalidEpisode(format!("safety filter query: {e}")))?;
        out.iter_mut().for_each(|d| *d -= pad);
        Ok(())
    }

    /// The step-IK goal of the TCP at `goal_p` if it has one whose joint command meets the
    /// filter's condition (1) from the clearances `before` (scratch: `after`), else `None`.
    fn filter_allows(
        &mut self,
        f: &SafetyFilter,
        goal_p: &Vector3<f64>,
        before: &[f64],
        after: &mut Vec<f64>,
    ) -> Result<Option<Vec<f64>>, SimError> {
        let Some(q_goal) = self.step_goal_q(goal_p) else {
            return Ok(None);
        };
        let (_, q) = self.joint_command(&q_goal);
        self.filter_clearances(&q, 2.0 * f.active_m, after)?;
        Ok(f.allows(before, after).then_some(q_goal))
    }

    /// The displacement the safety filter lets through for the asked one, `asked` (m), from
    /// the TCP at `p` ([`crate::safety`], Eq. 1 and 2), whether it changed it, and the step-IK
    /// goal of that displacement when the filter already solved it.
    fn safety_filtered(
        &mut self,
        f: &SafetyFilter,
        p: &Vector3<f64>,
        asked: [f64; 3],
    ) -> Result<FilteredStep, SimError> {
        let mut scratch = std::mem::take(&mut self.filter_scratch);
        let out = self.safety_filtered_with(f, p, asked, &mut scratch);
        self.filter_scratch = scratch;
        out
    }

    fn safety_filtered_with(
        &mut self,
        f: &SafetyFilter,
        p: &Vector3<f64>,
        asked: [f64; 3],
        s: &mut FilterScratch,
    ) -> Result<FilteredStep, SimError> {
        let cap = 2.0 * f.active_m;
        s.q0.clone_from(&self.q_cmd_rad);
        self.filter_clearances(&s.q0, cap, &mut s.h0)?;
        if !s.h0.iter().any(|&h| f.active_at(h)) {
            return Ok((asked, false, None));
        }
        if let Some(q) = self.filter_allows(f, &(p + Vector3::from(asked)), &s.h0, &mut s.h1)? {
            return Ok((asked, false, Some(q)));
        }
        // g_l = ∇ₚ h_l by forward differences; an axis whose probe has no IK solution
        // contributes 0.
        s.grads.clear();
        s.grads.resize(s.h0.len(), [0.0; 3]);
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = f.probe_m;
            if let Some(q) = self.step_goal_q(&(p + e)) {
                self.filter_clearances(&q, cap, &mut s.h1)?;
                for (l, g) in s.grads.iter_mut().enumerate() {
                    g[i] = (s.h1[l] - s.h0[l]) / f.probe_m;
                }
            }
        }
        s.barriers.clear();
        s.barriers.extend(
            s.h0.iter()
                .zip(&s.grads)
                .filter(|(&h, _)| f.active_at(h))
                .map(|(&h, &g)| (h, g)),
        );
        let projected = f.project(asked, &s.barriers, self.config.max_step_m);
        for scale in [1.0, 0.5, 0.25] {
            let d = projected.map(|v| v * scale);
            if let Some(q) = self.filter_allows(f, &(p + Vector3::from(d)), &s.h0, &mut s.h1)? {
                return Ok((d, true, Some(q)));
            }
        }
        Ok(([0.0; 3], true, None))
    }

    /// The clearance of the reward's clearance term at the measured joints: the smallest
    /// signed distance between the robot and the obstacles that are not a support (the table
    /// is left out), minus the model's contact padding, clamped at 0 and capped at
    /// `clearance_margin_m` (the query is culled there, as the term is 0 beyond); `+∞` when
    /// the scene has no such obstacle (no query).
    fn obstacle_clearance(&mut self) -> Result<f64, SimError> {
        if self.scene.obstacles.iter().all(|o| o.support) && self.config.obstacles.is_empty() {
            return Ok(f64::INFINITY);
        }
        let pad = self.collision.padding_m();
        let margin = self.config.reward.clearance_margin_m;
        let d = self
            .collision
            .min_obstacle_distance(&mut self.collision_ws, &self.q_rad, false, pad + margin)
            .map_err(|e| SimError::InvalidEpisode(format!("clearance query: {e}")))?;
        Ok((d - pad).clamp(0.0, margin))
    }

    /// The collision model of the robot among the table and the obstacles.
    pub fn collision_model(&self) -> &Arc<CollisionModel> {
        &self.collision
    }

    /// The rapier world of `robot` and `config`, as every episode of the `Dynamic` mode starts.
    fn build_world(robot: &Robot, config: &TaskConfig) -> Result<RobotWorld, SimError> {
        let mut world = RobotWorld::from_urdf(
            robot.urdf_xml(),
            config.gravity_m_s2,
            config.motor,
            config.target_marker_radius_m,
            &config.obstacles,
        )?;
        world.set_dt(config.control_period_s / config.substeps() as f64);
        Ok(world)
    }

    fn begin_episode(&mut self, q: &[f64], target_m: [f64; 3]) -> Result<(), SimError> {
        // Only the `Dynamic` mode simulates the rapier world. Each episode gets a freshly built
        // one: a teleported world keeps the previous episode's solver state (contact manifolds
        // and their warm-start impulses, island state), which made the first steps after
        // `reset(seed)` depend on the episodes before it. It is then teleported and never gets
        // a collision-only update (the contacts of the start come from the shapes).
        if self.config.mode == ControlMode::Dynamic {
            self.world = Self::build_world(&self.robot, &self.config)?;
            self.world.set_joint_positions(q);
            self.world.set_target(target_m);
        }
        self.contacts = self.contacts_at(q)?;
        self.q_rad.copy_from_slice(q);
        self.q_cmd_rad.copy_from_slice(q);
        self.qd_rad_s.iter_mut().for_each(|v| *v = 0.0);
        self.tcp = self.robot.fk(q)?;
        self.target_m = target_m;
        self.prev_action = [0.0; 3];
        let tcp_m = vec3(&self.tcp.translation.vector);
        self.distance_m = dist(tcp_m, target_m);
        self.detour = if self.config.reward.detour_active() {
            crate::detour::DetourField::build(
                &self.collision,
                tcp_m,
                target_m,
                &self.config.workspace,
                &self.config.reward.detour_params(),
            )?
        } else {
            None
        };
        self.detour_m = self.detour.as_ref().map_or(0.0, |f| f.detour_m(tcp_m));
        self.steps = 0;
        self.time_s = 0.0;
        self.done = false;
        self.last_info = StepInfo {
            distance_m: self.distance_m,
            ..StepInfo::default()
        };
        self.refresh_observation();
        Ok(())
    }

    fn uniform_in(&mut self, lo: [f64; 3], hi: [f64; 3]) -> [f64; 3] {
        let mut p = [0.0; 3];
        for i in 0..3 {
            p[i] = self.rng.random_range(lo[i]..=hi[i]);
        }
        p
    }

    /// Tool-down IK for a position, accepted only within tolerance and collision-free (checked
    /// on the collision shapes at the FK link poses; the rapier world is not touched).
    fn reachable(&mut self, p: [f64; 3], seed: &[f64]) -> Result<Vec<f64>, String> {
        let goal = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), self.tool_down);
        if self
            .reach_bound
            .is_some_and(|b| b.certainly_unreachable(&goal))
        {
            return Err(format!("{p:?} is beyond the arm's reach"));
        }
        let sol = self
            .ik
            .solve(&self.robot, &goal, seed)
            .map_err(|e| e.to_string())?;
        if sol.position_error_m > IK_ACCEPT_POSITION_M
            || sol.rotation_error_rad > IK_ACCEPT_ROTATION_RAD
        {
            return Err(format!("IK residual {} m", sol.position_error_m));
        }
        if self.contacts_at(&sol.q).map_err(|e| e.to_string())?.any() {
            return Err(format!("configuration for {p:?} is in collision"));
        }
        Ok(sol.q)
    }

    /// Draws a start configuration (tool down, TCP uniform in the sampling region) and a target
    /// at a uniform distance in `[min, max]_target_distance_m` along a uniform direction, inside
    /// the sampling region, reachable tool-down and collision-free. With a `sampling_sector`,
    /// see [`Self::sample_sector_episode`].
    fn sample_episode(&mut self) -> Result<(Vec<f64>, [f64; 3]), SimError> {
        if let Some(sector) = self.config.sampling_sector {
            return self.sample_sector_episode(sector);
        }
        let region = self.config.sampling_region;
        let home = self.home_q_rad.clone();
        let mut reason = String::from("no attempt");
        for _ in 0..self.config.max_sampling_attempts {
            let start_p = self.uniform_in(region.min_m, region.max_m);
            let q_start = match self.reachable(start_p, &home) {
                Ok(q) => q,
                Err(e) => {
                    reason = format!("start: {e}");
                    continue;
                }
            };
            // Uniform direction by rejection from the unit ball.
            let dir = loop {
                let v = self.uniform_in([-1.0; 3], [1.0; 3]);
                let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if n > 1e-3 && n <= 1.0 {
                    break [v[0] / n, v[1] / n, v[2] / n];
                }
            };
            let r = self.rng.random_range(
                self.config.min_target_distance_m..=self.config.max_target_distance_m,
            );
            let target = [
                start_p[0] + r * dir[0],
                start_p[1] + r * dir[1],
                start_p[2] + r * dir[2],
            ];
            if !region.contains(target) {
                reason = "target outside the sampling region".into();
                continue;
            }
            match self.reachable(target, &q_start) {
                Ok(_) => return Ok((q_start, target)),
                Err(e) => reason = format!("target: {e}"),
            }
        }
        Err(SimError::SamplingFailed {
            attempts: self.config.max_sampling_attempts,
            reason,
        })
    }

    /// A point uniform in radius, azimuth and height of `sector`.
    fn uniform_in_sector(&mut self, sector: &Sector) -> [f64; 3] {
        let r = self
            .rng
            .random_range(sector.min_radius_m..=sector.max_radius_m);
        let a = self
            .rng
            .random_range(sector.min_azimuth_rad..=sector.max_azimuth_rad);
        let z = self.rng.random_range(sector.min_z_m..=sector.max_z_m);
        Sector::point(r, a, z)
    }

    /// Start and target each uniform in radius, azimuth and height of `sector` (the target
    /// redrawn until its distance from the start lies in `[min, max]_target_distance_m`), both
    /// reachable tool-down and collision-free; one attempt is one start and one target draw.
    fn sample_sector_episode(&mut self, sector: Sector) -> Result<(Vec<f64>, [f64; 3]), SimError> {
        let home = self.home_q_rad.clone();
        let (lo, hi) = (
            self.config.min_target_distance_m,
            self.config.max_target_distance_m,
        );
        let mut reason = String::from("no attempt");
        for _ in 0..self.config.max_sampling_attempts {
            let start_p = self.uniform_in_sector(&sector);
            let target = self.uniform_in_sector(&sector);
            let d = dist(start_p, target);
            if !(lo..=hi).contains(&d) {
                reason = format!("target {d:.3} m from the start, outside [{lo}, {hi}] m");
                continue;
            }
            let q_start = match self.reachable(start_p, &home) {
                Ok(q) => q,
                Err(e) => {
                    reason = format!("start: {e}");
                    continue;
                }
            };
            match self.reachable(target, &q_start) {
                Ok(_) => return Ok((q_start, target)),
                Err(e) => reason = format!("target: {e}"),
            }
        }
        Err(SimError::SamplingFailed {
            attempts: self.config.max_sampling_attempts,
            reason,
        })
    }

    // Parallel per-joint arrays read clearer with one index than with zipped iterators.
    #[allow(clippy::needless_range_loop)]
    /// Advances one control period. Errors (nothing stepped) on a non-finite action; on a
    /// diverged physics state the env must be reset.
    pub fn step(&mut self, action: [f32; 3]) -> Result<StepOutcome, SimError> {
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::NonFiniteAction { index, value });
        }
        let a = action.map(|v| v.clamp(-1.0, 1.0));
        let p = self.tcp.translation.vector;
        let asked = a.map(|v| self.config.max_step_m * v as f64);
        let (delta, safety_filtered, solved) = match self.config.safety_filter {
            Some(f) => self.safety_filtered(&f, &p, asked)?,
            None => (asked, false, None),
        };
        let cfg = &self.config;
        let period = cfg.control_period_s;
        let goal_p = p + Vector3::from(delta);
        let (q_goal, ik_failed) = match solved.or_else(|| self.step_goal_q(&goal_p)) {
            Some(q) => (q, false),
            None => (self.q_cmd_rad.clone(), true),
        };
        let (dq, q_new) = self.joint_command(&q_goal);
        let mut contacts = ContactSummary::default();
        let q_before: [f64; OBS_JOINTS] = std::array::from_fn(|i| self.q_rad[i]);
        match cfg.mode {
            ControlMode::Kinematic => {
                // No rapier pipeline: collisions from the shapes at the FK link poses.
                contacts = self.contacts_at(&q_new)?;
                self.contacts = contacts;
                self.q_rad.copy_from_slice(&q_new);
                for i in 0..OBS_JOINTS {
                    self.qd_rad_s[i] = dq[i] / period;
                }
            }
            ControlMode::Dynamic => {
                let n = cfg.substeps();
                let mut qt = [0.0f64; OBS_JOINTS];
                let mut vt = [0.0f64; OBS_JOINTS];
                for i in 0..OBS_JOINTS {
                    vt[i] = dq[i] / period;
                }
                for s in 1..=n {
                    // Position target at the substep's midpoint: rapier's motor is a
                    // velocity-level constraint, and the midpoint target (with the ramp's
                    // velocity as feed-forward) tracks a ramp without lead or lag.
                    let f = (s as f64 - 0.5) / n as f64;
                    for i in 0..OBS_JOINTS {
                        qt[i] = self.q_cmd_rad[i] + dq[i] * f;
                    }
                    self.world.set_motor_targets(&qt, &vt);
                    if let Err(e) = self.world.step_dynamics() {
                        self.done = true;
                        return Err(e);
                    }
                    let c = self.world.contacts();
                    self.contacts = c;
                    contacts.table |= c.table;
                    contacts.obstacle |= c.obstacle;
                    contacts.self_collision |= c.self_collision;
                }
                if !self.world.is_finite() {
                    self.done = true;
                    return Err(SimError::PhysicsDiverged(
                        "a link pose became non-finite".into(),
                    ));
                }
                self.world.joint_positions_rad(&mut self.q_rad);
                self.world.joint_velocities_rad_s(&mut self.qd_rad_s);
                if !self.scene.obstacles.is_empty() {
                    let q_now = self.q_rad.clone();
                    let c = self.contacts_at(&q_now)?;
                    contacts.obstacle |= c.obstacle;
                    self.contacts.obstacle |= c.obstacle;
                }
            }
        }
        // Between the step's ends, at the model's motion resolution (the end is checked above).
        let swept_collision = self.config.check_motion
            && !contacts.any()
            && !self
                .collision
                .motion_valid(&mut self.collision_ws, &q_before, &self.q_rad)
                .map_err(|e| SimError::InvalidEpisode(format!("collision check: {e}")))?;
        self.q_cmd_rad.copy_from_slice(&q_new);
        let clearance_m = if self.config.reward.clearance_active() {
            Some(self.obstacle_clearance()?)
        } else {
            None
        };
        self.tcp = self.robot.fk(&self.q_rad)?;
        self.steps += 1;
        self.time_s = self.steps as f64 * period;
        let tcp_m = vec3(&self.tcp.translation.vector);
        let prev = self.distance_m;
        self.distance_m = dist(tcp_m, self.target_m);
        let prev_detour_m = self.detour_m;
        if let Some(f) = &self.detour {
            self.detour_m = f.detour_m(tcp_m);
        }
        let cfg = &self.config;
        let success = self.distance_m <= cfg.success_radius_m;
        let left_workspace = !cfg.workspace.contains(tcp_m);
        let collided = contacts.any() || swept_collision;
        let timed_out = self.steps >= cfg.max_steps;
        let reward = cfg.reward.evaluate(&StepEvents {
            prev_distance_m: prev,
            distance_m: self.distance_m,
            success,
            left_workspace,
            timed_out,
            collided,
            clearance_m: clearance_m.unwrap_or(f64::INFINITY),
            prev_detour_m,
            detour_m: self.detour_m,
        });
        let terminated = success || left_workspace || (collided && cfg.terminate_on_collision);
        let truncated = timed_out && !terminated;
        self.prev_action = if safety_filtered {
            delta.map(|d| (d / cfg.max_step_m) as f32)
        } else {
            a
        };
        self.done = terminated || truncated;
        self.refresh_observation();
        let info = StepInfo {
            success,
            distance_m: self.distance_m,
            collided,
            swept_collision,
            contacts,
            clearance_m,
            left_workspace,
            ik_failed,
            safety_filtered,
            reward,
            episode_step: self.steps,
        };
        self.last_info = info;
        Ok(StepOutcome {
            reward: reward.total as f32,
            terminated,
            truncated,
            info,
        })
    }

    fn refresh_observation(&mut self) {
        observation::fill(
            &mut self.obs[..OBS_DIM],
            &self.q_rad,
            &self.qd_rad_s,
            vec3(&self.tcp.translation.vector),
            self.target_m,
            self.prev_action,
        );
        if self.config.obstacle_observation {
            if self
                .robot
                .link_poses_into(&self.q_rad, &mut self.link_buf)
                .is_err()
            {
                self.link_buf.clear();
            }
            let at = |k: usize| {
                self.link_buf
                    .get(k)
                    .map(|t| vec3(&t.translation.vector))
                    .unwrap_or([0.0; 3])
            };
            let (elbow, wrist) = (at(self.encoding_links[0]), at(self.encoding_links[1]));
            let forearm = std::array::from_fn(|i| 0.5 * (elbow[i] + wrist[i]));
            let points = [vec3(&self.tcp.translation.vector), wrist, forearm, elbow];
            observation::fill_obstacles(
                &mut self.obs[OBS_DIM..OBS_DIM + OBSTACLE_DIM],
                &self.collision,
                &points,
                self.config.obstacle_range_m,
            );
        }
    }

    /// The current observation ([`Self::observation_dim`] values, layout
    /// [`crate::observation::observation_names`]).
    pub fn observation(&self) -> &[f32] {
        &self.obs[..self.obs_dim]
    }

    /// Length of the observation.
    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// TCP position, metres, base frame.
    pub fn tcp_position_m(&self) -> [f64; 3] {
        vec3(&self.tcp.translation.vector)
    }

    /// TCP pose, base frame.
    pub fn tcp_pose(&self) -> Isometry3<f64> {
        self.tcp
    }

    /// Target position, metres, base frame.
    pub fn target_m(&self) -> [f64; 3] {
        self.target_m
    }

    /// Measured joint angles, rad.
    pub fn joint_positions_rad(&self) -> &[f64] {
        &self.q_rad
    }

    /// Measured joint velocities, rad/s.
    pub fn joint_velocities_rad_s(&self) -> &[f64] {
        &self.qd_rad_s
    }

    /// The joint command (IK target after speed and limit clamping), rad.
    pub fn joint_command_rad(&self) -> &[f64] {
        &self.q_cmd_rad
    }

    /// Pose of every link of `robot().link_names()` (base frame) at the measured joints.
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.robot
            .link_poses(&self.q_rad)
            .unwrap_or_else(|_| vec![Isometry3::identity(); self.robot.link_names().len()])
    }

    /// Poses of rapier's bodies (as simulated), names in [`Self::body_names`] order. In the
    /// `Kinematic` mode the rapier world is not moved, and these are the FK poses of the same
    /// bodies at the measured joints.
    pub fn body_poses(&self) -> Vec<Isometry3<f64>> {
        match self.config.mode {
            ControlMode::Dynamic => self.world.body_poses(),
            ControlMode::Kinematic => {
                let poses = self.link_poses();
                self.body_links.iter().map(|&l| poses[l]).collect()
            }
        }
    }

    /// Names of rapier's bodies.
    pub fn body_names(&self) -> Vec<&str> {
        self.world.link_names()
    }

    /// Steps taken in the current episode.
    pub fn episode_step(&self) -> u32 {
        self.steps
    }

    /// Simulated time of the current episode, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// TCP–target distance, metres.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// The last step ended the episode (terminated or truncated).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Diagnostics of the last step (or of the reset).
    pub fn last_info(&self) -> &StepInfo {
        &self.last_info
    }

    /// Current contacts: after a reset or a `Kinematic` step those of the collision shapes at
    /// the joints, after a `Dynamic` step those of its last physics substep.
    pub fn contacts(&self) -> ContactSummary {
        self.contacts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SCR3's bound is its shoulder, its wrist centre and the 0.72 m between them, and it
    /// never rejects a pose the arm actually reaches.
    #[test]
    fn reach_bound_is_the_scr3_shoulder_to_wrist_and_sound() {
        let robot = Robot::scr3();
        let b = ReachBound::new(&robot).expect("SCR3 has a reach bound");
        assert!(
            (b.anchor - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-9,
            "{b:?}"
        );
        assert!(
            (b.wrist_in_tcp - Vector3::new(0.0, 0.0, -0.18)).norm() < 1e-9,
            "{b:?}"
        );
        assert!((b.reach - 0.72).abs() < 1e-9, "{b:?}");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        for _ in 0..20_000 {
            let q: Vec<f64> = (0..7)
                .map(|i| rng.random_range(lo[i].max(-3.2)..=hi[i].min(3.2)))
                .collect();
            assert!(!b.certainly_unreachable(&robot.fk(&q).unwrap()), "{q:?}");
        }
        // A goal 0.9 m from the shoulder is out of reach.
        let far =
            Isometry3::from_parts(Translation3::new(0.9, 0.0, 0.3), UnitQuaternion::identity());
        assert!(b.certainly_unreachable(&far));
    }

    /// Skipping the solves the bound rules out changes no sampled episode.
    #[test]
    fn reach_bound_leaves_sampled_episodes_unchanged() {
        let mut with = ReachTask::new(TaskConfig::kinematic()).unwrap();
        let mut without = ReachTask::new(TaskConfig::kinematic()).unwrap();
        assert!(with.reach_bound.is_some());
        without.reach_bound = None;
        for seed in 0..300 {
            with.rng = ChaCha8Rng::seed_from_u64(seed);
            without.rng = ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..3 {
                assert_eq!(
                    with.sample_episode().unwrap(),
                    without.sample_episode().unwrap(),
                    "seed {seed}"
                );
            }
        }
    }
}
