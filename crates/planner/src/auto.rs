//! Planning among obstacles, the way `m2acd plan` does it: the policy first, its result
//! checked against the scene, RRT-Connect when it does not do.
//!
//! [`plan_in_scene`] with [`PlannerChoice`]:
//!
//! - `policy`: the policy pipeline of [`crate::plan`](mod@crate::plan) (rollout, NURBS smoothing, timing,
//!   joints), then the **check**: the rollout reached the target, and every segment between
//!   consecutive rollout configurations and between consecutive samples of the output joint
//!   trajectory is free in the scene (the segment check of [`crate::motion`]). A policy
//!   need not have seen the scene's obstacles, so this check is what makes its output safe.
//!   When only the smoothed trajectory collides (the rollout is free: a path that slides along
//!   an obstacle, as the safety filter's do, has its corners cut by the key-point curve), the
//!   plan is made once more with [`RESMOOTHING`], a least-squares curve within 1 mm of the
//!   rollout's TCP points, and checked again. When the plan does not pass (or the pipeline
//!   fails on the rollout's result: it did not move, or a path point has no joint solution),
//!   the policy is rolled out again with Gaussian noise on its actions ([`ActionNoise`],
//!   standard deviation [`SceneOptions::policy_noise_std`], seed = the rollout's index), up to
//!   [`SceneOptions::policy_attempts`] rollouts in all (default 4): a policy that stops against
//!   an obstacle stops there every time, while the same policy with noise mostly leaves the
//!   stall. [`ScenePlan::policy_attempts`] says which rollout's plan was returned.
//! - `rrt-connect`: [`crate::motion::motion_plan`] from the start joints (IK of the start pose,
//!   as for the policy) to the target pose (the start's tool orientation held) by
//!   collision-free IK, then [`crate::timing::time_optimal`] under the joint velocity and
//!   acceleration limits; the timed samples are checked again (the timing spline may leave
//!   the checked polyline by up to its `polyline_tolerance_rad`, tightened if needed).
//! - `auto` (default): `policy`; if it fails — the target not reached, a collision, a path
//!   point without joint solution, a start or target outside the policy's training
//!   workspace — `rrt-connect`. [`ScenePlan::policy_rejected`] says why.
//!
//! The policy's path is timed under the request's TCP limits (the paper's pipeline), or, with
//! [`SceneOptions::policy_timing`] = [`PolicyTiming::Joint`], again time-optimally under the
//! joint limits as RRT-Connect's is, and its samples checked again; with
//! [`PolicyTiming::Simplified`] its rollout is first simplified and corner-rounded as
//! RRT-Connect's path is. With a jerk limit ([`JointLimits::max_jerk_rad_s3`] in
//! [`SceneOptions::joint_limits`]) a policy plan is only returned timed in joint space: one
//! whose joint-space timing fails is refused (`auto` then plans with RRT-Connect), never
//! returned TCP-timed without the limit.
//!
//! The collision model is the simulator's (the table, with the base and first link allowed on
//! it, and the task's own box obstacles) plus every obstacle of the scene.
//!
//! The RRT-Connect trajectory is limited in joint space (URDF velocity limits, the timing
//! module's acceleration defaults), not by the TCP speed limit of
//! [`crate::plan::TrajectoryLimits`], which only the policy pipeline uses, unless
//! [`SceneOptions::joint_timed_tcp_limits`] is set: then every joint-timed trajectory
//! (RRT-Connect's, the direct motion's, the policy's under [`PolicyTiming::Joint`] and
//! [`PolicyTiming::Simplified`]) keeps those limits too: both inside the time-optimal
//! programme, checked at the samples (see [`TcpLimits`]). Its TCP velocity
//! is `J(q) q̇` (linear part) and its TCP acceleration the central difference of that.

use std::str::FromStr;
use std::time::Instant;

use m2acd_kinematics::Sig;
use m2acd_nurbs::metrics::g1_variation;
use m2acd_scene::{CollisionError, CollisionModel, Scene};
use m2acd_sim::task_scene;
use nalgebra::{Isometry3, Translation3, Vector3};

use crate::motion::{self, Goal, MotionError, MotionOptions, MotionRequest};
use crate::plan::{
    self, ActionNoise, JointSample, Plan, PlanDiagnostics, PlanError, PlanRequest, RolloutFrame,
    RolloutRule, Smoothing, TcpSample,
};
use crate::policy::Policy;
pub use crate::timing::TcpLimits;
use crate::timing::{
    time_optimal, time_optimal_with_tcp, JointLimits, JointTrajectory, TimingError, TimingOptions,
};

/// Which planner `m2acd plan` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlannerChoice {
    /// The policy, RRT-Connect when the policy's plan does not do (default).
    #[default]
    Auto,
    /// The policy only; its plan must pass the scene check.
    Policy,
    /// RRT-Connect only.
    RrtConnect,
}

impl PlannerChoice {
    /// The names accepted by [`FromStr`].
    pub const NAMES: &'static str = "\"auto\", \"policy\" or \"rrt-connect\"";
}

impl FromStr for PlannerChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(Self::Auto),
            "policy" => Ok(Self::Policy),
            "rrt-connect" | "rrt" => Ok(Self::RrtConnect),
            other => Err(format!(
                "planner: expected {}, got {other:?}",
                PlannerChoice::NAMES
            )),
        }
    }
}

/// How the policy's path is timed in [`plan_in_scene`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PolicyTiming {
    /// Under the TCP speed and acceleration limits of the request (the paper's pipeline,
    /// [`crate::plan::TrajectoryLimits`]; default).
    #[default]
    Tcp,
    /// Its joint path (the TCP-timed samples) timed again time-optimally under the joint
    /// limits, as RRT-Connect's path is ([`SceneOptions::timing`], [`SceneOptions::joint_limits`])
    /// and checked again; the TCP speed limit no longer holds. Held-out, this makes the policy's
    /// trajectories 30–40 % shorter in time (BENCHMARKS, "Duration, timed alike"). Where the
    /// re-timed trajectory still touches the scene after the timing's tolerance is tightened,
    /// or the timing refuses the path, the TCP-timed one (which passed its check) is returned
    /// (with a jerk limit: the policy's plan is refused instead).
    Joint,
    /// The policy's rollout (its joint configurations, then the smoothed plan's last, at the
    /// target; every segment checked) simplified and smoothed exactly as RRT-Connect's path is
    /// ([`motion::simplify_path`] with [`SceneOptions::motion`]: vertex reduction, shortcuts,
    /// corner rounding), then timed as under [`PolicyTiming::Joint`] and checked again. The
    /// paper's NURBS curve is not used; both planners' paths get the same smoothing. Where the
    /// last step to the target is not free, the validation rejects its own path, the timing's
    /// solver fails or the timed samples still touch, the checked TCP-timed plan is returned
    /// (with a jerk limit: that plan's joint path timed as under [`PolicyTiming::Joint`], or
    /// the policy's plan refused); bad motion or timing options are errors. Held-out, this
    /// makes the policy's paths turn 1.45–2.6× less in all than RRT-Connect's, at a few ms
    /// more planning (BENCHMARKS, "The policy's path smoothed as RRT-Connect's").
    Simplified,
}

impl PolicyTiming {
    /// The names accepted by [`FromStr`].
    pub const NAMES: &'static str = "\"tcp\", \"joint\" or \"simplified\"";
}

impl FromStr for PolicyTiming {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "tcp" => Ok(Self::Tcp),
            "joint" => Ok(Self::Joint),
            "simplified" => Ok(Self::Simplified),
            other => Err(format!(
                "policy timing: expected {}, got {other:?}",
                PolicyTiming::NAMES
            )),
        }
    }
}

/// Options of [`plan_in_scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOptions {
    /// Which planner (default `auto`).
    pub planner: PlannerChoice,
    /// RRT-Connect's options (default: [`MotionOptions::default`], a 1 s search).
    pub motion: MotionOptions,
    /// Timing of the RRT-Connect path (default: the 16 ms period, and the spline kept within
    /// 0.01 rad of the checked polyline).
    pub timing: TimingOptions,
    /// Joint limits of the RRT-Connect trajectory, and of the policy's under
    /// [`PolicyTiming::Joint`] and [`PolicyTiming::Simplified`] (`None`:
    /// [`JointLimits::from_robot`]).
    pub joint_limits: Option<JointLimits>,
    /// Rollouts of the policy before its plan is given up (default 4; 0 counts as 1; at most
    /// [`MAX_POLICY_ATTEMPTS`]): the first
    /// as the policy acts (given up once the arm has stood still for [`GIVE_UP_STILL_STEPS`]
    /// steps, where a deterministic policy stays); rollout `k = 1, 2, …` with [`ActionNoise`]
    /// of standard deviation [`Self::policy_noise_std`] and seed `k`. Each rollout's plan is
    /// checked as the first one's; the first that passes is returned. When none does, the
    /// reason given is the first rollout's, with how many more were tried.
    pub policy_attempts: u32,
    /// Standard deviation of the action noise of the rollouts after the first, action units
    /// (1 = the task's largest step; default 0.4; training explored with 0.1; finite, ≥ 0).
    pub policy_noise_std: f32,
    /// How the policy's path is timed (default [`PolicyTiming::Tcp`]).
    pub policy_timing: PolicyTiming,
    /// TCP limits that the joint-timed trajectories keep as well (RRT-Connect's, the direct
    /// motion's, the policy's under [`PolicyTiming::Joint`] and [`PolicyTiming::Simplified`]);
    /// `None` (default): the joint limits only. The policy's TCP-timed plan keeps the
    /// request's [`crate::plan::TrajectoryLimits`] either way.
    ///
    /// They are held at every output sample:
    ///
    /// ```text
    /// ‖v‖ = ‖J_v(q) q̇‖               ≤ max_speed_m_s
    /// ‖a‖ = ‖J_v(q) q̈ + J̇_v(q) q̇‖     ≤ max_accel_m_s2
    /// ```
    ///
    /// (`J_v` the linear rows of the base-frame Jacobian; `J̇_v q̇` by a central difference of
    /// `J_v` along `q̇`, ±10⁻⁴ s).
    ///
    /// - **In the programme** ([`crate::timing::time_optimal_with_tcp`]): at every grid
    ///   station, with the joint limits, `ṡ ≤ v_max / ‖J_v q'(s)‖` and the acceleration's disc
    ///   as an inscribed 16-gon of linear rows in `(ṡ², s̈)`: `‖p̈‖ ≤ a_max` with its corners
    ///   on the limit, at most 1.9 % inside it between them. The law is time-optimal under the
    ///   joint and TCP limits together: a TCP limit binds only where the TCP is fast or
    ///   accelerates hard.
    /// - **What the stations miss**: the trajectory is measured at its samples, and when `r =
    ///   max(max ‖v‖ / v_max, √(max ‖a‖ / a_max)) > 1` it is timed again `k = r · 1.002` times
    ///   slower (the joint limits by [`JointLimits::slowed_by`] `k`, the TCP bounds by `k` and
    ///   `k²`: the same law run `k` times slower). This repeats while a sample exceeds a limit
    ///   (up to 8 times; see `TCP_LIMIT_ROUNDS` for how many it takes).
    pub joint_timed_tcp_limits: Option<TcpLimits>,
}

/// `tcp`'s [`TcpLimits::validate`] as bad input of [`plan_in_scene`] or
/// [`motion_plan_timed_within`].
fn check_tcp_limits(tcp: &TcpLimits) -> Result<(), PlanError> {
    tcp.validate()
        .map_err(|e| PlanError::InvalidRequest(format!("joint-timed trajectories: {e}")))
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            planner: PlannerChoice::Auto,
            motion: MotionOptions::default(),
            timing: TimingOptions {
                polyline_tolerance_rad: Some(0.01),
                ..TimingOptions::default()
            },
            joint_limits: None,
            policy_attempts: 4,
            policy_noise_std: 0.4,
            policy_timing: PolicyTiming::Tcp,
            joint_timed_tcp_limits: None,
        }
    }
}

/// A plan among obstacles and who made it.
#[derive(Debug, Clone)]
pub struct ScenePlan {
    /// The plan (for RRT-Connect: the raw path is the planner's joint path through FK, one
    /// rollout frame per waypoint).
    pub plan: Plan,
    /// `"policy"`, `"rrt-connect"` or `"direct"` (the straight joint motion was free).
    pub planner: &'static str,
    /// Smallest signed distance to the scene over the output joint trajectory's samples and the
    /// joint segments between them (at the model's motion resolution, [`motion::min_clearance`]),
    /// m.
    pub min_clearance_m: f64,
    /// Why the policy's plan was not used (`auto` only).
    pub policy_rejected: Option<String>,
    /// RRT-Connect attempts made: 0 when the policy's plan was used, 1 normally, more when a
    /// path failed the final check and was planned again with the next seed.
    pub rrt_attempts: u64,
    /// Policy rollouts made (see [`SceneOptions::policy_attempts`]): 0 for `rrt-connect`.
    pub policy_attempts: u32,
}

/// Why [`plan_in_scene`] gave no plan.
#[derive(Debug, thiserror::Error)]
pub enum ScenePlanError {
    /// The request or the policy (the policy pipeline's errors).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The motion planner.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The timing of the RRT-Connect path.
    #[error(transparent)]
    Timing(#[from] TimingError),
    /// The scene cannot be combined with the task.
    #[error(transparent)]
    Collision(#[from] CollisionError),
    /// `--planner policy`: the policy's plan failed the check.
    #[error("the policy's plan is rejected: {0}")]
    PolicyRejected(String),
    /// A result that must not happen (a bug; please report).
    #[error("internal error: {0}")]
    Internal(String),
}

impl ScenePlanError {
    /// A planner rejected its own result in its final check (a bug of the certification, not
    /// of the request): [`MotionError::Internal`] or the timed trajectory's check.
    pub fn is_internal(&self) -> bool {
        matches!(
            self,
            ScenePlanError::Internal(_) | ScenePlanError::Motion(MotionError::Internal(_))
        )
    }

    /// The request itself is at fault (CLI exit code 2); `false` when the planners ran out of
    /// budget or rejected their own result (exit code 3) or on an internal error.
    pub fn is_bad_input(&self) -> bool {
        match self {
            ScenePlanError::Motion(e) => e.is_bad_input(),
            ScenePlanError::PolicyRejected(_) | ScenePlanError::Internal(_) => false,
            ScenePlanError::Timing(TimingError::Solver(_)) => false,
            _ => true,
        }
    }
}

/// The collision model of `policy`'s task among the obstacles of `scene` too.
pub fn scene_model(policy: &Policy, scene: &Scene) -> Result<CollisionModel, ScenePlanError> {
    let task = plan::task_for(policy)?;
    let mut combined = task_scene(&task.config().obstacles);
    combined.obstacles.extend(scene.obstacles.iter().cloned());
    Ok(task.collision_model().with_scene(&combined)?)
}

/// Errors of the policy pipeline after which `auto` tries RRT-Connect (the others are the
/// request's fault and are returned).
fn policy_may_fall_back(e: &PlanError) -> bool {
    matches!(
        e,
        PlanError::StartOutsideWorkspace { .. }
            | PlanError::TargetOutsideWorkspace { .. }
            | PlanError::TargetUnreachable { .. }
            | PlanError::RolloutDidNotMove
            | PlanError::JointSpeedLimit { .. }
            | PlanError::Nurbs(_)
            | PlanError::Kinematics(_)
            | PlanError::Sim(_)
    )
}

/// Errors of the policy pipeline that come from the rollout's result (where it went), after
/// which a further rollout ([`SceneOptions::policy_attempts`]) may succeed; the others come
/// from the request and would repeat.
fn rollout_may_retry(e: &PlanError) -> bool {
    matches!(
        e,
        PlanError::RolloutDidNotMove
            | PlanError::JointSpeedLimit { .. }
            | PlanError::Nurbs(_)
            | PlanError::Kinematics(_)
    )
}

/// The first colliding segment of a joint path, if any.
fn first_collision(
    model: &CollisionModel,
    path: &[Vec<f64>],
) -> Result<Option<usize>, MotionError> {
    let mut ws = model.workspace();
    for (k, w) in path.windows(2).enumerate() {
        if !motion::segment_free(model, &mut ws, &w[0], &w[1])? {
            return Ok(Some(k));
        }
    }
    if let [only] = path {
        if !model.is_valid(&mut ws, only)? {
            return Ok(Some(0));
        }
    }
    Ok(None)
}

/// Still steps after which the first (deterministic) rollout of [`plan_in_scene`] is given up
/// ([`RolloutRule::give_up_still_steps`]); the noisy ones run to the end of the episode (some
/// that reach their target stand still for a while first).
pub const GIVE_UP_STILL_STEPS: u32 = 10;

/// The smoothing of the second try of a policy plan whose smoothed trajectory collides while
/// its rollout is free: least squares within 1 mm of the rollout's TCP points.
pub const RESMOOTHING: Smoothing = Smoothing::Approximate { tolerance_m: 0.001 };

/// Why the policy's plan cannot be used in the scene, if it cannot, and whether only its
/// smoothed trajectory is at fault (the rollout is free).
fn check_policy_plan(
    model: &CollisionModel,
    p: &Plan,
) -> Result<Option<(String, bool)>, MotionError> {
    if let Some(reason) = check_rollout(model, p)? {
        return Ok(Some((reason, false)));
    }
    let joints: Vec<Vec<f64>> = p.joints.iter().map(|s| s.q_rad.clone()).collect();
    if let Some(k) = first_collision(model, &joints)? {
        return Ok(Some((
            format!(
                "the smoothed trajectory collides at sample {k} (t = {:.3} s)",
                p.joints[k].time_s
            ),
            true,
        )));
    }
    Ok(None)
}

/// The first part of [`check_policy_plan`]: why the policy's rollout cannot be used (it did
/// not reach the target, or it collides), if it cannot.
fn check_rollout(model: &CollisionModel, p: &Plan) -> Result<Option<String>, MotionError> {
    if !p.diagnostics.success {
        // A task that ends episodes on contact stops the rollout there: say so.
        if let Some(k) = p.rollout.iter().position(|f| f.collided) {
            return Ok(Some(format!(
                "the policy's rollout collides at step {k} (the episode ended there, {:.4} m from the target)",
                p.diagnostics.final_error_m
            )));
        }
        return Ok(Some(format!(
            "the policy did not reach the target (final distance {:.4} m after {} steps)",
            p.diagnostics.final_error_m, p.diagnostics.steps
        )));
    }
    let rollout: Vec<Vec<f64>> = p.rollout.iter().map(|f| f.q_rad.clone()).collect();
    if let Some(k) = first_collision(model, &rollout)? {
        return Ok(Some(format!("the policy's rollout collides at step {k}")));
    }
    Ok(None)
}

/// The policy's plan `p` if it can be used in the scene — or, when only its smoothed
/// trajectory collides, the same request planned again with [`RESMOOTHING`] if that one can —
/// else why not (the reason of `p`'s check). Each plan is checked once.
fn usable_policy_plan(
    model: &CollisionModel,
    policy: &Policy,
    request: &PlanRequest,
    scene: &Scene,
    p: Plan,
    rule: &RolloutRule,
) -> Result<Result<Plan, String>, MotionError> {
    match check_policy_plan(model, &p)? {
        None => Ok(Ok(p)),
        Some((reason, true)) if request.smoothing != RESMOOTHING => {
            let again = PlanRequest {
                smoothing: RESMOOTHING,
                ..*request
            };
            match plan::plan_in_with(policy, &again, scene, rule) {
                Ok(p2) if check_policy_plan(model, &p2)?.is_none() => Ok(Ok(p2)),
                _ => Ok(Err(reason)),
            }
        }
        Some((reason, _)) => Ok(Err(reason)),
    }
}

/// The most policy rollouts [`SceneOptions::policy_attempts`] may ask for: each takes
/// milliseconds and the time limit bounds RRT-Connect's search only, so 10⁵ rollouts ran for
/// minutes (a plan that 64 noisy rollouts do not find is RRT-Connect's to make).
pub const MAX_POLICY_ATTEMPTS: u32 = 64;

/// Plans `request` among the obstacles of `scene` (see the module docs).
pub fn plan_in_scene(
    policy: &Policy,
    request: &PlanRequest,
    scene: &Scene,
    options: &SceneOptions,
) -> Result<ScenePlan, ScenePlanError> {
    let clock = Instant::now();
    crate::plan::check_distinct(request)?;
    if !(options.policy_noise_std.is_finite() && options.policy_noise_std >= 0.0) {
        return Err(PlanError::InvalidRequest(format!(
            "policy_noise_std must be finite and >= 0, got {}",
            options.policy_noise_std
        ))
        .into());
    }
    if options.policy_attempts > MAX_POLICY_ATTEMPTS {
        return Err(PlanError::InvalidRequest(format!(
            "policy_attempts: at most {MAX_POLICY_ATTEMPTS} rollouts, got {}",
            options.policy_attempts
        ))
        .into());
    }
    if let Some(tcp) = &options.joint_timed_tcp_limits {
        check_tcp_limits(tcp)?;
    }
    let model = scene_model(policy, scene)?;
    // The joint limits of RRT-Connect's trajectory and of the policy's under `PolicyTiming::Joint`.
    let limits = options
        .joint_limits
        .clone()
        .unwrap_or_else(|| JointLimits::from_robot(model.robot()));
    let mut policy_rejected = None;
    let mut policy_attempts = 0;
    if options.planner != PlannerChoice::RrtConnect {
        // Why the first rollout's plan was not used (the later ones only add noise to it).
        let mut first_reason: Option<String> = None;
        for attempt in 0..options.policy_attempts.max(1) {
            policy_attempts = attempt + 1;
            let rule = if attempt == 0 {
                // The policy as it acts; a deterministic policy that stands still stays.
                RolloutRule {
                    noise: None,
                    give_up_still_steps: Some(GIVE_UP_STILL_STEPS),
                }
            } else {
                RolloutRule {
                    noise: Some(ActionNoise {
                        seed: u64::from(attempt),
                        std: options.policy_noise_std,
                    }),
                    give_up_still_steps: None,
                }
            };
            let reason = match plan::plan_in_with(policy, request, scene, &rule) {
                Ok(p) => match finish_policy_plan(
                    &model, policy, request, scene, p, &rule, &limits, options,
                )? {
                    Ok(p) => {
                        let joints: Vec<Vec<f64>> =
                            p.joints.iter().map(|s| s.q_rad.clone()).collect();
                        let mut ws = model.workspace();
                        let min_clearance_m = motion::min_clearance(&model, &mut ws, &joints)?;
                        let mut p = p;
                        // The whole of it: every rollout and check made, not only this plan's.
                        p.diagnostics.planning_time_s = clock.elapsed().as_secs_f64();
                        return Ok(ScenePlan {
                            plan: p,
                            planner: "policy",
                            min_clearance_m,
                            policy_rejected: None,
                            rrt_attempts: 0,
                            policy_attempts: attempt + 1,
                        });
                    }
                    Err(reason) => reason,
                },
                // Errors of the rollout's result (where it went): the policy's failure, which
                // another rollout may not repeat. After the first rollout every error is one:
                // the request passed the first.
                Err(e) if attempt > 0 || rollout_may_retry(&e) => e.to_string(),
                // Errors of the request: every rollout would repeat them.
                Err(e) if options.planner == PlannerChoice::Auto && policy_may_fall_back(&e) => {
                    first_reason.get_or_insert(e.to_string());
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            first_reason.get_or_insert(reason);
        }
        let mut reason = first_reason.unwrap_or_default();
        if policy_attempts > 1 {
            let more = policy_attempts - 1;
            let rollouts = if more == 1 { "rollout" } else { "rollouts" };
            reason =
                format!("{reason}; {more} more {rollouts} with action noise did not pass either");
        }
        if options.planner == PlannerChoice::Policy {
            return Err(ScenePlanError::PolicyRejected(reason));
        }
        policy_rejected = Some(reason);
    }

    // RRT-Connect from the start joints to the target pose.
    let task = plan::task_for(policy)?;
    let (start_q, rotation) = plan::start_joints(&task, request)?;
    let robot = task.robot().clone();
    let target = Isometry3::from_parts(
        Translation3::new(
            request.target_m[0],
            request.target_m[1],
            request.target_m[2],
        ),
        rotation,
    );
    let goal = MotionRequest {
        start_rad: start_q,
        goal: Goal::Pose(target),
    };
    let TimedMotion {
        plan: mplan,
        trajectory: traj,
        attempts,
        ..
    } = motion_plan_timed_within(
        &model,
        &goal,
        &options.motion,
        &limits,
        &options.timing,
        options.joint_timed_tcp_limits.as_ref(),
    )?;
    let mut ws = model.workspace();
    let min_clearance_m = motion::min_clearance(&model, &mut ws, &traj.q_rad)?;
    let plan = plan_from_joints(
        &robot,
        request.target_m,
        &mplan.path_rad,
        &traj,
        clock.elapsed().as_secs_f64(),
    )?;
    Ok(ScenePlan {
        plan,
        planner: mplan.planner,
        min_clearance_m,
        policy_rejected,
        rrt_attempts: attempts,
        policy_attempts,
    })
}

/// A collision-free joint path and its timing: what [`motion_plan_timed`] returns.
#[derive(Debug, Clone)]
pub struct TimedMotion {
    /// The motion plan of the attempt that passed (path, search and simplification times,
    /// clearance).
    pub plan: motion::MotionPlan,
    /// Its time-optimal trajectory; the joint motion between every two consecutive samples
    /// is checked free.
    pub trajectory: JointTrajectory,
    /// Attempts made: 1, or more when a final check rejected a path and the next seed
    /// planned again.
    pub attempts: u64,
    /// Wall-clock time of the passing attempt's timing and its checks, s.
    pub timing_time_s: f64,
}

/// [`motion::motion_plan`], then [`time_optimal`] timing of its path under `limits`.
///
/// The timed samples lie on a spline near the checked polyline, so they are checked again
/// (every consecutive pair's joint motion); where they touch, the spline is pulled closer to
/// the polyline (`polyline_tolerance_rad` from `timing`, 0.04 rad if unset, divided by 4 each
/// time, 3 times). A path that a final check still rejects — that one, or the planner's own
/// validation when even the search's raw path fails it ([`MotionError::Internal`]; a rejected
/// simplified path falls back to the stage before, `MotionPlan::stages_dropped`) — is planned
/// again with the next seeds (`options.seed + 1`, `+ 2`), each with the full search budget:
/// both happen on paths that pass within a millimetre of an obstacle (BENCHMARKS, "Sound
/// bounds for the cylinder pairs"). The first attempt is the seed's plan as without retries; nothing that
/// collides is returned.
pub fn motion_plan_timed(
    model: &CollisionModel,
    request: &MotionRequest,
    options: &MotionOptions,
    limits: &JointLimits,
    timing: &TimingOptions,
) -> Result<TimedMotion, ScenePlanError> {
    motion_plan_timed_within(model, request, options, limits, timing, None)
}

/// [`motion_plan_timed`] whose trajectory keeps the TCP limits `tcp` too ([`TcpLimits`]; the
/// TCP is the model's tip link), when given.
pub fn motion_plan_timed_within(
    model: &CollisionModel,
    request: &MotionRequest,
    options: &MotionOptions,
    limits: &JointLimits,
    timing: &TimingOptions,
    tcp: Option<&TcpLimits>,
) -> Result<TimedMotion, ScenePlanError> {
    if let Some(t) = tcp {
        check_tcp_limits(t)?;
    }
    // Any path to a joint goal moves each joint at least from its start to its goal value,
    // so one too long to sample is bad input before the search (a continuous joint started at
    // 10⁵ rad checked its straight line for tens of seconds first).
    // Values that are not finite or outside a joint's limits are left to the planner's own
    // check, which names the joint.
    let robot = model.robot();
    let within = |q: &[f64]| robot.within_limits(q) && q.iter().all(|v| v.is_finite());
    if let Goal::Joints(goal) = &request.goal {
        if robot.dof() == limits.dof() && within(goal) && within(&request.start_rad) {
            crate::timing::check_sample_count(
                &[request.start_rad.clone(), goal.clone()],
                limits,
                timing.period_s,
            )?;
        }
    }
    let mut attempt = 0;
    loop {
        let mut seeded = *options;
        seeded.seed = options.seed.wrapping_add(attempt);
        match timed_attempt(model, request, &seeded, limits, timing, tcp) {
            Err(e) if e.is_internal() && attempt < RETRIES => attempt += 1,
            other => {
                let (plan, trajectory, timing_time_s) = other?;
                return Ok(TimedMotion {
                    plan,
                    trajectory,
                    attempts: attempt + 1,
                    timing_time_s,
                });
            }
        }
    }
}

/// More attempts (with the next seeds) of [`motion_plan_timed`] after a path that fails a
/// final check.
const RETRIES: u64 = 2;

/// One attempt of [`motion_plan_timed`].
fn timed_attempt(
    model: &CollisionModel,
    request: &MotionRequest,
    options: &MotionOptions,
    limits: &JointLimits,
    timing: &TimingOptions,
    tcp: Option<&TcpLimits>,
) -> Result<(motion::MotionPlan, JointTrajectory, f64), ScenePlanError> {
    let mplan = motion::motion_plan(model, request, options)?;
    let clock = Instant::now();
    match time_checked(model, &mplan.path_rad, limits, timing, tcp)? {
        Some(t) => Ok((mplan, t, clock.elapsed().as_secs_f64())),
        None => Err(ScenePlanError::Internal(
            "the timed trajectory collides even close to its checked path".into(),
        )),
    }
}

/// [`time_optimal`] timing of a checked joint `path` whose samples are checked again: where
/// they touch the scene, the spline is pulled closer to the polyline (`polyline_tolerance_rad`
/// from `timing`, 0.04 rad if unset, divided by 4 each time, 3 times); `None` if it still
/// touches. With `tcp`, the trajectory keeps those TCP limits too ([`TcpLimits`]).
fn time_checked(
    model: &CollisionModel,
    path: &[Vec<f64>],
    limits: &JointLimits,
    timing: &TimingOptions,
    tcp: Option<&TcpLimits>,
) -> Result<Option<JointTrajectory>, ScenePlanError> {
    let mut timing = timing.clone();
    for _ in 0..4 {
        let t = time_within_tcp(model.robot(), path, limits, &timing, tcp)?;
        if first_collision(model, &t.q_rad)?.is_none() {
            return Ok(Some(t));
        }
        let tol = timing.polyline_tolerance_rad.unwrap_or(0.04);
        timing.polyline_tolerance_rad = Some(tol / 4.0);
    }
    Ok(None)
}

/// Stretches of [`time_within_tcp`] at most. On the held-out plans of RRT-Connect and of the
/// policy under `simplified` (`bench_scenes --per-family 100 --policy-timing simplified
/// --tcp-max-speed 0.25 [--tcp-max-accel 1.0]`): at 0.25 m/s none of 1,155 needed one; with
/// 1 m/s² too, 3 of 1,152 needed one (when the acceleration was met by the stretch alone,
/// before it was in the programme, up to six were needed).
const TCP_LIMIT_ROUNDS: usize = 8;

/// The stretch of [`time_within_tcp`] beyond the sampled ratio (the stretched trajectory's
/// samples fall more densely on the path and find its peaks up to 2.5 % higher), and the
/// margin of the speed bound at the grid stations (the samples between them can be a little
/// faster).
const TCP_STRETCH_MARGIN: f64 = 2e-3;

/// [`time_optimal`] under `limits`, then, with `tcp`, timed again slower (see [`TcpLimits`])
/// until every sample keeps the TCP limits.
fn time_within_tcp(
    robot: &m2acd_kinematics::Robot,
    path: &[Vec<f64>],
    limits: &JointLimits,
    timing: &TimingOptions,
    tcp: Option<&TcpLimits>,
) -> Result<JointTrajectory, ScenePlanError> {
    let Some(tcp) = tcp else {
        return Ok(time_optimal(path, limits, timing)?);
    };
    // The law `k` times slower: the joint limits slowed by `k`, the TCP speed bound by `k`
    // and the acceleration bound by `k²`, each a hair inside the limit, which holds at the
    // grid stations only (the samples between them then mostly need no stretch).
    let timed = |k: f64| -> Result<JointTrajectory, ScenePlanError> {
        let margin = 1.0 + TCP_STRETCH_MARGIN;
        let bound = TcpLimits {
            max_speed_m_s: tcp.max_speed_m_s / (k * margin),
            max_accel_m_s2: tcp.max_accel_m_s2 / (k * k * margin),
        };
        Ok(time_optimal_with_tcp(
            path,
            &limits.slowed_by(k),
            timing,
            robot,
            &bound,
        )?)
    };
    let mut k = 1.0;
    let mut traj = timed(k)?;
    for _ in 0..TCP_LIMIT_ROUNDS {
        let ratio = tcp_limit_ratio(robot, &traj, tcp)?;
        if ratio <= 1.0 {
            return Ok(traj);
        }
        k *= ratio * (1.0 + TCP_STRETCH_MARGIN);
        traj = timed(k)?;
    }
    if tcp_limit_ratio(robot, &traj, tcp)? <= 1.0 {
        return Ok(traj);
    }
    Err(ScenePlanError::Timing(TimingError::Solver(format!(
        "the trajectory still exceeds the TCP limits after {TCP_LIMIT_ROUNDS} stretches"
    ))))
}

/// `max(‖v‖ / v_max, √(‖a‖ / a_max))` over the samples of `traj` ([`TcpLimits`]): above 1,
/// the stretch that brings every sample within both limits.
fn tcp_limit_ratio(
    robot: &m2acd_kinematics::Robot,
    traj: &JointTrajectory,
    tcp: &TcpLimits,
) -> Result<f64, ScenePlanError> {
    let kin = |e: m2acd_kinematics::KinematicsError| ScenePlanError::Plan(PlanError::from(e));
    // Half-width of the central difference of `J_v` along `q̇`, s.
    const H_S: f64 = 1e-4;
    let dof = robot.dof();
    let mut ratio: f64 = 0.0;
    let (mut plus, mut minus) = (vec![0.0; dof], vec![0.0; dof]);
    for ((q, qd), qdd) in traj.q_rad.iter().zip(&traj.qd_rad_s).zip(&traj.qdd_rad_s2) {
        let qd_v = nalgebra::DVector::from_column_slice(qd);
        let (j, dj) = crate::timing::jacobian_and_rate(robot, q, qd, H_S, &mut plus, &mut minus)
            .map_err(kin)?;
        let v = j.fixed_rows::<3>(0) * &qd_v;
        let a = j.fixed_rows::<3>(0) * nalgebra::DVector::from_column_slice(qdd)
            + dj.fixed_rows::<3>(0) * &qd_v;
        let r = (v.norm() / tcp.max_speed_m_s).max((a.norm() / tcp.max_accel_m_s2).sqrt());
        // `f64::max` would drop a NaN.
        if !r.is_finite() {
            return Err(ScenePlanError::Timing(TimingError::Solver(format!(
                "the TCP speed or acceleration of the timed trajectory is not finite ({r})"
            ))));
        }
        ratio = ratio.max(r);
    }
    Ok(ratio)
}

/// [`PolicyTiming::Joint`]: the policy plan `p`'s joint samples timed again time-optimally
/// (see there); the rollout, raw and smoothed TCP paths stay, the samples, their TCP path and
/// the durations are the new timing's.
fn retime_in_joint_space(
    model: &CollisionModel,
    p: Plan,
    limits: &JointLimits,
    timing: &TimingOptions,
    tcp: Option<&TcpLimits>,
) -> Result<Result<Plan, Plan>, ScenePlanError> {
    let path: Vec<Vec<f64>> = p.joints.iter().map(|s| s.q_rad.clone()).collect();
    // A path the timing refuses (or whose re-timed samples still touch) keeps its TCP timing,
    // which passed every check: `Err(p)`.
    let Ok(Some(traj)) = time_checked(model, &path, limits, timing, tcp) else {
        return Ok(Err(p));
    };
    Ok(Ok(retimed(model.robot(), p, &traj)?))
}

/// `p` with the samples of the joint trajectory `traj`: its joint and TCP samples, their path
/// length, its duration and largest joint speed (the rollout and the raw TCP path stay).
fn retimed(
    robot: &m2acd_kinematics::Robot,
    mut p: Plan,
    traj: &JointTrajectory,
) -> Result<Plan, ScenePlanError> {
    let (tcp_path, joints, max_joint_speed_rad_s) = samples_of(robot, traj)?;
    p.diagnostics.path_length_m = tcp_path
        .windows(2)
        .map(|w| (Vector3::from(w[1].position_m) - Vector3::from(w[0].position_m)).norm())
        .sum();
    p.diagnostics.duration_s = traj.duration_s;
    p.diagnostics.max_joint_speed_rad_s = max_joint_speed_rad_s;
    // Time-optimal under the joint limits (and `TcpLimits`, if any): the TCP-timed
    // pipeline's slow-downs for the joint speed limit do not apply.
    p.diagnostics.slowdowns = 0;
    p.tcp_path = tcp_path;
    p.joints = joints;
    Ok(p)
}

/// The policy's plan `p` checked and finished by [`SceneOptions::policy_timing`], or why it
/// cannot be used. Under [`PolicyTiming::Simplified`] a free rollout is simplified first and
/// the NURBS trajectory is checked (and used, TCP-timed) only when that fails.
#[allow(clippy::too_many_arguments)]
fn finish_policy_plan(
    model: &CollisionModel,
    policy: &Policy,
    request: &PlanRequest,
    scene: &Scene,
    p: Plan,
    rule: &RolloutRule,
    limits: &JointLimits,
    options: &SceneOptions,
) -> Result<Result<Plan, String>, ScenePlanError> {
    let p = match options.policy_timing {
        PolicyTiming::Simplified if check_rollout(model, &p)?.is_none() => {
            match simplify_policy_path(model, p, limits, options)? {
                Ok(simplified) => return Ok(Ok(simplified)),
                Err(p) => p,
            }
        }
        _ => p,
    };
    // The TCP-timed plan has no jerk limit: with one, a policy plan that is not timed in joint
    // space is refused (`auto` falls back to RRT-Connect) rather than returned without it.
    let jerk_limited = limits.max_jerk_rad_s3.is_some();
    Ok(
        // Under `Simplified` with a jerk limit, a usable NURBS plan (its rollout could not be
        // simplified) is timed in joint space as under `Joint`.
        match usable_policy_plan(model, policy, request, scene, p, rule)? {
            Ok(p)
                if options.policy_timing == PolicyTiming::Joint
                    || (options.policy_timing == PolicyTiming::Simplified && jerk_limited) =>
            {
                match retime_in_joint_space(
                    model,
                    p,
                    limits,
                    &options.timing,
                    options.joint_timed_tcp_limits.as_ref(),
                )? {
                    Ok(p) => Ok(p),
                    Err(p) if !jerk_limited => Ok(p),
                    Err(_) => Err(no_jerk_limited_timing(limits)),
                }
            }
            other => other,
        },
    )
}

/// Why a policy plan is refused under a jerk limit when its path could not be timed in joint
/// space (the TCP-timed fallback has no jerk limit), with the measured range of the
/// jerk-limited timing when a limit lies below it.
fn no_jerk_limited_timing(limits: &JointLimits) -> String {
    let mut why = "the policy's path could not be timed under the jerk limit in joint space (the \
                   timing failed, or its samples touch the scene), and the TCP-timed plan has \
                   no jerk limit"
        .to_owned();
    if let Some(note) = limits
        .max_jerk_rad_s3
        .as_deref()
        .and_then(crate::timing::jerk_range_note)
    {
        why += &format!("; {note}");
    }
    why
}

/// [`PolicyTiming::Simplified`]: the policy plan `p`'s rollout (free) simplified and smoothed
/// as RRT-Connect's path is, then timed (see there); the rollout and the raw TCP path stay, the
/// samples, their TCP path, its G1 and the durations are the new path's. `Err(p)` when a step
/// refuses the path or the timed samples still touch the scene.
fn simplify_policy_path(
    model: &CollisionModel,
    p: Plan,
    limits: &JointLimits,
    options: &SceneOptions,
) -> Result<Result<Plan, Plan>, ScenePlanError> {
    let mut path: Vec<Vec<f64>> = p.rollout.iter().map(|f| f.q_rad.clone()).collect();
    let mut ws = model.workspace();
    if let (Some(end), Some(last)) = (p.joints.last(), path.last()) {
        // The rollout is checked; its last step to the plan's end (at the target) is not.
        if !motion::segment_free(model, &mut ws, last, &end.q_rad)? {
            return Ok(Err(p));
        }
        path.push(end.q_rad.clone());
    }
    // The clearance is measured on the timed trajectory by the caller.
    let motion_options = MotionOptions {
        measure_clearance: false,
        ..options.motion
    };
    // The rollout's steps are checked (`check_rollout`) and its last step just above.
    let simplified =
        match motion::simplify_checked_path(model, &mut ws, &path, "policy", &motion_options) {
            Ok(s) => s,
            // The validation rejected every stage of the simplification, the rollout's own
            // path too (a bug of the certification; the RRT-Connect branch plans again
            // instead): the checked TCP-timed plan.
            Err(MotionError::Internal(_)) => return Ok(Err(p)),
            Err(e) => return Err(e.into()),
        };
    let traj = match time_checked(
        model,
        &simplified.path_rad,
        limits,
        &options.timing,
        options.joint_timed_tcp_limits.as_ref(),
    ) {
        Ok(Some(t)) => t,
        // Still touching when pulled close to the path, or the solver failed: the checked
        // TCP-timed plan.
        Ok(None) | Err(ScenePlanError::Timing(TimingError::Solver(_))) => return Ok(Err(p)),
        // Bad limits or timing options: the caller's.
        Err(e) => return Err(e),
    };
    let mut p = retimed(model.robot(), p, &traj)?;
    let smoothed: Vec<Vector3<f64>> = p
        .tcp_path
        .iter()
        .map(|s| Vector3::from(s.position_m))
        .collect();
    p.diagnostics.g1_smoothed = g1_variation(&smoothed);
    Ok(Ok(p))
}

/// The TCP samples (velocity `J(q) q̇`, acceleration its central difference), the joint
/// samples and the largest joint speed, rad/s, of a timed joint trajectory.
fn samples_of(
    robot: &m2acd_kinematics::Robot,
    traj: &JointTrajectory,
) -> Result<(Vec<TcpSample>, Vec<JointSample>, f64), ScenePlanError> {
    let kin = |e: m2acd_kinematics::KinematicsError| ScenePlanError::Plan(PlanError::from(e));
    let mut tcp_path: Vec<TcpSample> = Vec::with_capacity(traj.time_s.len());
    let mut joints = Vec::with_capacity(traj.time_s.len());
    let mut max_joint_speed_rad_s: f64 = 0.0;
    for ((t, q), qd) in traj.time_s.iter().zip(&traj.q_rad).zip(&traj.qd_rad_s) {
        let p = robot.fk(q).map_err(kin)?.translation.vector;
        let j = robot.jacobian(q).map_err(kin)?;
        let v = j.fixed_rows::<3>(0) * nalgebra::DVector::from_column_slice(qd);
        tcp_path.push(TcpSample {
            time_s: *t,
            position_m: p.into(),
            velocity_m_s: [v[0], v[1], v[2]],
            acceleration_m_s2: [0.0; 3],
        });
        max_joint_speed_rad_s = qd.iter().fold(max_joint_speed_rad_s, |m, v| m.max(v.abs()));
        joints.push(JointSample {
            time_s: *t,
            q_rad: q.clone(),
            qd_rad_s: qd.clone(),
        });
    }
    // TCP acceleration: central differences of the velocity (one-sided at the ends).
    let n = tcp_path.len();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let dt = tcp_path[b].time_s - tcp_path[a].time_s;
        if dt > 0.0 {
            for c in 0..3 {
                tcp_path[i].acceleration_m_s2[c] =
                    (tcp_path[b].velocity_m_s[c] - tcp_path[a].velocity_m_s[c]) / dt;
            }
        }
    }
    Ok((tcp_path, joints, max_joint_speed_rad_s))
}

/// A [`Plan`] from a joint path and its timed trajectory (the RRT-Connect branch).
fn plan_from_joints(
    robot: &m2acd_kinematics::Robot,
    target_m: [f64; 3],
    path: &[Vec<f64>],
    traj: &JointTrajectory,
    planning_time_s: f64,
) -> Result<Plan, ScenePlanError> {
    let kin = |e: m2acd_kinematics::KinematicsError| ScenePlanError::Plan(PlanError::from(e));
    let target = Vector3::from(target_m);
    let raw_tcp: Vec<[f64; 3]> = path
        .iter()
        .map(|q| robot.fk(q).map(|t| t.translation.vector.into()))
        .collect::<Result<_, _>>()
        .map_err(kin)?;
    // Waypoint times: by their share of the joint path's length (the trajectory passes them
    // in that order; the exact instant is the timing's).
    let total = motion::path_length_rad(path).max(f64::MIN_POSITIVE);
    let mut along = 0.0;
    let mut rollout = Vec::with_capacity(path.len());
    for (k, q) in path.iter().enumerate() {
        if k > 0 {
            along += path[k - 1]
                .iter()
                .zip(q)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        }
        let tcp = robot.fk(q).map_err(kin)?;
        let distance_m = (tcp.translation.vector - target).norm();
        rollout.push(RolloutFrame {
            time_s: traj.duration_s * along / total,
            q_rad: q.clone(),
            qd_rad_s: vec![0.0; q.len()],
            link_poses: robot.link_poses(q).map_err(kin)?,
            tcp,
            reward: 0.0,
            action: [0.0; 3],
            distance_m,
            success: k + 1 == path.len(),
            collided: false,
        });
    }
    let (tcp_path, joints, max_joint_speed_rad_s) = samples_of(robot, traj)?;
    let to_v =
        |p: &[[f64; 3]]| -> Vec<Vector3<f64>> { p.iter().map(|x| Vector3::from(*x)).collect() };
    let smoothed: Vec<[f64; 3]> = tcp_path.iter().map(|s| s.position_m).collect();
    let length = |p: &[[f64; 3]]| -> f64 {
        p.windows(2)
            .map(|w| (Vector3::from(w[1]) - Vector3::from(w[0])).norm())
            .sum()
    };
    let final_error_m = rollout.last().map_or(f64::INFINITY, |f| f.distance_m);
    if final_error_m > 1e-4 {
        return Err(ScenePlanError::Internal(format!(
            "the RRT-Connect path ends {} m from the target",
            Sig(final_error_m)
        )));
    }
    let diagnostics = PlanDiagnostics {
        success: true,
        steps: 0,
        final_error_m,
        raw_path_length_m: length(&raw_tcp),
        path_length_m: length(&smoothed),
        g1_raw: g1_variation(&to_v(&raw_tcp)),
        g1_smoothed: g1_variation(&to_v(&smoothed)),
        max_joint_speed_rad_s,
        duration_s: traj.duration_s,
        slowdowns: 0,
        planning_time_s,
    };
    Ok(Plan {
        target_m,
        raw_tcp_m: raw_tcp,
        rollout,
        tcp_path,
        joints,
        joint_names: robot.joint_names().to_vec(),
        link_names: robot.link_names().to_vec(),
        diagnostics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve whose joint speeds cannot be kept is the rollout's failure (another rollout,
    /// then RRT-Connect), not bad input: it was `InvalidRequest`, which `auto` returned as the
    /// caller's fault instead of falling back.
    #[test]
    fn a_joint_speed_failure_is_retried_and_falls_back() {
        let e = PlanError::JointSpeedLimit {
            ratio: 1.3,
            slowdowns: 12,
        };
        assert!(rollout_may_retry(&e) && policy_may_fall_back(&e));
        assert_eq!(
            e.to_string(),
            "cannot keep the joint speed limit: still 1.30x over after 12 slowdowns"
        );
        let bad = PlanError::InvalidRequest("start and target are the same point".into());
        assert!(!rollout_may_retry(&bad) && !policy_may_fall_back(&bad));
    }
}
