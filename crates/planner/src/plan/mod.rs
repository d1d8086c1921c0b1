//! The planning pipeline shared by `m2acd plan`, `m2acd replay`, `m2acd.plan` and the tests, one
//! module per step.
//!
//! 1. **Episode**: the simulator (the task config the policy was trained with) is reset at the
//!    start pose — a TCP position and orientation solved to joints by IK from the task's home
//!    configuration — with the target; or, for [`replay`], at a training-distribution episode
//!    drawn from a seed.
//! 2. **Rollout**: the policy acts (deterministically, see [`crate::policy`]; [`plan_in_with`]
//!    may add seeded [`ActionNoise`] or give up when the arm stands still, see
//!    [`RolloutRule`]) until success, termination or `max_steps`. The TCP positions after every step, start included, are the
//!    *raw path*: the jittery polyline of the paper's Fig. 10/12.
//! 3. **Smoothing**: NURBS through 11 key points (the paper's method, Fig. 11), a least-squares
//!    approximation within a tolerance, or none (the raw polyline, interpolated). When the
//!    rollout succeeded, the last key point is the target itself: the policy brought the tool
//!    within `success_radius_m`, the curve closes the rest exactly.
//! 4. **Timing**: the curve is re-timed from rest to rest every `period_s` (16 ms) under the
//!    TCP speed and acceleration limits ([`m2acd_nurbs::resample`]).
//! 5. **Joints**: the timed TCP poses (orientation held) go through `ik_path`, each solve seeded
//!    by the previous one. If any joint would exceed its velocity limit, the TCP limits are
//!    lowered by the excess and steps 4–5 repeat (at most 12 times; then
//!    [`PlanError::JointSpeedLimit`]), so a returned joint trajectory respects the robot's 90°/s.
//!
//! Everything is deterministic: the same policy and request give bit-identical results.

mod episode;
mod joints;
mod rollout;
mod smooth;

use std::time::Instant;

use m2acd_kinematics::{KinematicsError, Sig};
use m2acd_nurbs::NurbsError;
use m2acd_sim::{ReachTask, SimError, StepFrame};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

pub(crate) use episode::check_distinct;
pub use episode::{start_episode, start_episode_in, start_joints, task_for, Episode};
pub use rollout::{ActionNoise, RolloutRule};

use crate::policy::{Policy, PolicyError};

/// Why a plan could not be made. Every variant is a one-line message for the CLI.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The policy could not be loaded or does not fit this robot / simulator.
    #[error("policy: {0}")]
    Policy(#[from] PolicyError),
    /// The policy's recorded task config is not one this simulator accepts.
    #[error("the policy's task config is invalid: {0}")]
    TaskConfig(String),
    /// A request value is out of range or not finite, or the request asks for nothing (start
    /// and target the same point).
    #[error("invalid request: {0}")]
    InvalidRequest(String),
    /// The smoothed curve's joint speeds stay above the robot's limits after the TCP limits
    /// were lowered `slowdowns` times (a curve through a near-singular pose): the policy's
    /// plan fails, and `auto` tries another rollout, then RRT-Connect.
    #[error(
        "cannot keep the joint speed limit: still {ratio:.2}x over after {slowdowns} slowdowns"
    )]
    JointSpeedLimit {
        /// Largest joint speed over its limit, at the last try.
        ratio: f64,
        /// TCP-limit reductions made.
        slowdowns: usize,
    },
    /// The start position is outside the workspace.
    #[error("start {start_m:?} m is outside the workspace (box {min_m:?}..{max_m:?} m)")]
    StartOutsideWorkspace {
        /// The start, m.
        start_m: [f64; 3],
        /// Workspace lower corner, m.
        min_m: [f64; 3],
        /// Workspace upper corner, m.
        max_m: [f64; 3],
    },
    /// The target is outside the workspace.
    #[error("target {target_m:?} m is outside the workspace (box {min_m:?}..{max_m:?} m)")]
    TargetOutsideWorkspace {
        /// The target, m.
        target_m: [f64; 3],
        /// Workspace lower corner, m.
        min_m: [f64; 3],
        /// Workspace upper corner, m.
        max_m: [f64; 3],
    },
    /// IK found no joint configuration for the start pose.
    #[error("start pose is unreachable: no joint solution within tolerance (best position error {} m, rotation error {} rad)", Sig(*.position_error_m), Sig(*.rotation_error_rad))]
    StartUnreachable {
        /// Best attempt's position error, m.
        position_error_m: f64,
        /// Best attempt's rotation error, rad.
        rotation_error_rad: f64,
    },
    /// IK found no joint configuration reaching the target with the held tool orientation.
    #[error("target is unreachable with the tool orientation of the start: best position error {} m", Sig(*.position_error_m))]
    TargetUnreachable {
        /// Best attempt's position error, m.
        position_error_m: f64,
    },
    /// The policy's rollout ended where it started (the policy did not move the tool).
    #[error("start and end of the rollout coincide: the policy did not move the tool")]
    RolloutDidNotMove,
    /// The simulator refused the episode or a step.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// NURBS smoothing or timing failed.
    #[error("smoothing: {0}")]
    Nurbs(#[from] NurbsError),
    /// The smoothed path could not be turned into joints.
    #[error("joint trajectory: {0}")]
    Kinematics(#[from] KinematicsError),
}

/// How the raw TCP path is smoothed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Smoothing {
    /// Key points (default 11) interpolated in the paper's Eq. 23–26 form (Bessel end tangents).
    Keypoints(usize),
    /// Least-squares approximation within this tolerance, metres.
    Approximate {
        /// Largest distance of a raw point from the curve, m.
        tolerance_m: f64,
    },
    /// No smoothing: the raw points are interpolated as they are (the jitter stays).
    None,
}

impl Default for Smoothing {
    fn default() -> Self {
        Self::Keypoints(11)
    }
}

/// Limits of the output trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryLimits {
    /// Output sampling period, s (default 0.016, the controller cycle of the paper).
    pub period_s: f64,
    /// TCP path speed limit, m/s (default 0.25).
    pub tcp_max_speed_m_s: f64,
    /// TCP acceleration limit, m/s² (default 1.0).
    pub tcp_max_accel_m_s2: f64,
    /// Largest joint change between adjacent samples that `ik_path` accepts, rad (default
    /// 0.2; a larger jump means an IK branch switch, which is refused).
    pub max_joint_step_rad: f64,
}

impl Default for TrajectoryLimits {
    fn default() -> Self {
        Self {
            period_s: 0.016,
            tcp_max_speed_m_s: 0.25,
            tcp_max_accel_m_s2: 1.0,
            max_joint_step_rad: 0.2,
        }
    }
}

/// A planning request: start and target in the `base` frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRequest {
    /// Start TCP position, m.
    pub start_m: [f64; 3],
    /// Start tool orientation as roll, pitch, yaw (rad, `base` frame, applied as
    /// `Rz(yaw)·Ry(pitch)·Rx(roll)`); `None`: the suction cup pointing down, as in training.
    pub start_rpy_rad: Option<[f64; 3]>,
    /// Target TCP position, m.
    pub target_m: [f64; 3],
    /// Smoothing method.
    pub smoothing: Smoothing,
    /// Output limits.
    pub limits: TrajectoryLimits,
}

/// One sample of the joint trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSample {
    /// Time since the start, s.
    pub time_s: f64,
    /// Joint angles, rad.
    pub q_rad: Vec<f64>,
    /// Joint velocities, rad/s (central differences; zero at both ends, rest to rest).
    pub qd_rad_s: Vec<f64>,
}

/// One sample of the smoothed, timed TCP path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpSample {
    /// Time since the start, s.
    pub time_s: f64,
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Acceleration, m/s².
    pub acceleration_m_s2: [f64; 3],
}

/// Diagnostics of a plan (Ruckig-style: the result says how it went).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanDiagnostics {
    /// The rollout reached the target within `success_radius_m`.
    pub success: bool,
    /// Policy steps taken.
    pub steps: u32,
    /// TCP–target distance at the end of the rollout, m.
    pub final_error_m: f64,
    /// Length of the raw TCP path, m.
    pub raw_path_length_m: f64,
    /// Length of the smoothed path, m.
    pub path_length_m: f64,
    /// G1 variation of the raw path (paper Eq. 30; see `m2acd_nurbs::SmoothnessReport`).
    pub g1_raw: f64,
    /// G1 variation of the smoothed path.
    pub g1_smoothed: f64,
    /// Largest joint speed of the output trajectory, rad/s.
    pub max_joint_speed_rad_s: f64,
    /// Duration of the output trajectory, s.
    pub duration_s: f64,
    /// How many times the timing was slowed down for the joint speed limit.
    pub slowdowns: u32,
    /// Wall-clock time of the whole pipeline, s (not deterministic; never written to files).
    pub planning_time_s: f64,
}

/// One recorded rollout step (for MCAP recording).
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutFrame {
    /// Simulation time, s.
    pub time_s: f64,
    /// Joint angles, rad.
    pub q_rad: Vec<f64>,
    /// Joint velocities, rad/s.
    pub qd_rad_s: Vec<f64>,
    /// Link poses `base → link` (the robot's `link_names()` order).
    pub link_poses: Vec<Isometry3<f64>>,
    /// TCP pose.
    pub tcp: Isometry3<f64>,
    /// Reward of the step leading here (0 at the start).
    pub reward: f64,
    /// Action of that step.
    pub action: [f32; 3],
    /// TCP–target distance, m.
    pub distance_m: f64,
    /// Success flag.
    pub success: bool,
    /// Collision flag.
    pub collided: bool,
}

/// A finished plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Target, m.
    pub target_m: [f64; 3],
    /// Raw TCP positions, start first, one per policy step, m.
    pub raw_tcp_m: Vec<[f64; 3]>,
    /// The rollout, frame by frame.
    pub rollout: Vec<RolloutFrame>,
    /// The smoothed, timed TCP path.
    pub tcp_path: Vec<TcpSample>,
    /// The joint trajectory, one sample per `tcp_path` sample.
    pub joints: Vec<JointSample>,
    /// Joint names of the robot.
    pub joint_names: Vec<String>,
    /// Link names of the robot (for the rollout's link poses).
    pub link_names: Vec<String>,
    /// Diagnostics.
    pub diagnostics: PlanDiagnostics,
}

/// Plans from `request.start_m` to `request.target_m` with `policy`.
pub fn plan(policy: &Policy, request: &PlanRequest) -> Result<Plan, PlanError> {
    plan_among(policy, request, None, &RolloutRule::default())
}

/// [`plan`] with the rollout among the obstacles of `scene` (beyond the table): a policy
/// trained with the obstacle encoding sees them; the plan is not checked against them here
/// (see [`crate::auto::plan_in_scene`]).
pub fn plan_in(
    policy: &Policy,
    request: &PlanRequest,
    scene: &m2acd_scene::Scene,
) -> Result<Plan, PlanError> {
    plan_among(policy, request, Some(scene), &RolloutRule::default())
}

/// [`plan_in`] with the rollout under `rule` (action noise, giving up when the arm stands
/// still; see [`RolloutRule`]).
pub fn plan_in_with(
    policy: &Policy,
    request: &PlanRequest,
    scene: &m2acd_scene::Scene,
    rule: &RolloutRule,
) -> Result<Plan, PlanError> {
    plan_among(policy, request, Some(scene), rule)
}

fn plan_among(
    policy: &Policy,
    request: &PlanRequest,
    scene: Option<&m2acd_scene::Scene>,
    rule: &RolloutRule,
) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let Episode { mut task, rotation } = start_episode_in(policy, request, scene)?;
    finish(
        policy,
        &mut task,
        &request.smoothing,
        &request.limits,
        rotation,
        clock,
        rule,
    )
}

/// Replays the training-distribution episode of `seed` with `policy`.
pub fn replay(
    policy: &Policy,
    seed: u64,
    smoothing: &Smoothing,
    limits: &TrajectoryLimits,
) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let mut task = task_for(policy)?;
    task.reset(seed)?;
    let rotation = task.tcp_pose().rotation;
    finish(
        policy,
        &mut task,
        smoothing,
        limits,
        rotation,
        clock,
        &RolloutRule::default(),
    )
}

fn polyline_length(points: &[[f64; 3]]) -> f64 {
    points
        .windows(2)
        .map(|w| (Vector3::from(w[1]) - Vector3::from(w[0])).norm())
        .sum()
}

fn finish(
    policy: &Policy,
    task: &mut ReachTask,
    smoothing: &Smoothing,
    limits: &TrajectoryLimits,
    rotation: UnitQuaternion<f64>,
    clock: Instant,
    rule: &RolloutRule,
) -> Result<Plan, PlanError> {
    // 2. Rollout.
    let rollout::Rollout {
        frames: rollout,
        raw,
        success,
        steps,
    } = rollout::run(policy, task, rule)?;
    let target_m = task.target_m();
    let final_error_m = rollout.last().map_or(f64::INFINITY, |f| f.distance_m);
    // 3. Smoothing.
    let (curve, g1) = smooth::smooth(&raw, success, target_m, smoothing)?;
    // 4.–5. Timing and joints.
    let robot = task.robot();
    let joints::Timed {
        samples,
        joints,
        slowdowns,
        max_joint_speed_rad_s: max_joint_speed,
    } = joints::time_and_solve(robot, &curve, limits, rotation, &rollout[0].q_rad)?;
    let tcp_path: Vec<TcpSample> = samples
        .iter()
        .map(|s| TcpSample {
            time_s: s.time_s,
            position_m: s.position.into(),
            velocity_m_s: s.velocity.into(),
            acceleration_m_s2: s.acceleration.into(),
        })
        .collect();
    let smoothed: Vec<[f64; 3]> = tcp_path.iter().map(|s| s.position_m).collect();
    let diagnostics = PlanDiagnostics {
        success,
        steps: steps as u32,
        final_error_m,
        raw_path_length_m: polyline_length(&raw),
        path_length_m: polyline_length(&smoothed),
        g1_raw: g1.raw,
        g1_smoothed: g1.smoothed,
        max_joint_speed_rad_s: max_joint_speed,
        duration_s: tcp_path.last().map_or(0.0, |s| s.time_s),
        slowdowns: slowdowns as u32,
        planning_time_s: clock.elapsed().as_secs_f64(),
    };
    Ok(Plan {
        target_m,
        raw_tcp_m: raw,
        rollout,
        tcp_path,
        joints,
        joint_names: robot.joint_names().to_vec(),
        link_names: robot.link_names().to_vec(),
        diagnostics,
    })
}

impl Plan {
    /// The rollout as MCAP frames (for `m2acd_sim::McapRecorder`).
    pub fn frames(&self) -> impl Iterator<Item = StepFrame<'_>> {
        self.rollout
            .iter()
            .enumerate()
            .map(move |(i, f)| StepFrame {
                time_s: f.time_s,
                step: i as u32,
                link_names: &self.link_names,
                link_poses: &f.link_poses,
                tcp: f.tcp,
                target_m: self.target_m,
                joint_names: &self.joint_names,
                q_rad: &f.q_rad,
                qd_rad_s: &f.qd_rad_s,
                reward: f.reward,
                action: f.action,
                distance_m: f.distance_m,
                success: f.success,
                collided: f.collided,
            })
    }
}
