//! The planning pipeline shared by `m2acd plan`, `m2acd replay` and the tests.
//!
//! 1. **Episode**: the simulator (the task config the policy was trained with) is reset at the
//!    start pose — a TCP position and orientation solved to joints by IK from the task's home
//!    configuration — with the target; or, for [`replay`], at a training-distribution episode
//!    drawn from a seed.
//! 2. **Rollout**: the policy acts (deterministically, see [`crate::policy`]) until success,
//!    termination or `max_steps`. The TCP positions after every step, start included, are the
//!    *raw path*: the jittery polyline of the paper's Fig. 10/12.
//! 3. **Smoothing**: NURBS through 11 key points (the paper's method, Fig. 11), a least-squares
//!    approximation within a tolerance, or none (the raw polyline, interpolated). When the
//!    rollout succeeded, the last key point is the target itself: the policy brought the tool
//!    within `success_radius_m`, the curve closes the rest exactly.
//! 4. **Timing**: the curve is re-timed from rest to rest every `period_s` (16 ms) under the
//!    TCP speed and acceleration limits ([`m2acd_nurbs::resample`]).
//! 5. **Joints**: the timed TCP poses (orientation held) go through `ik_path`, each solve seeded
//!    by the previous one. If any joint would exceed its velocity limit, the TCP limits are
//!    lowered by the excess and steps 4–5 repeat, so the joint trajectory always respects the
//!    robot's 90°/s.
//!
//! Everything is deterministic: the same policy and request give bit-identical results.
use std::time::Instant;

use m2acd_kinematics::{ik_path, InverseKinematicsSolver, KinematicsError, Robot, Scr3Decoupled};
use m2acd_nurbs::{
    approximate, compare_smoothness, interpolate, resample, smooth_keypoints_paper,
    ApproximationOptions, ApproximationTarget, InterpolationOptions, NurbsCurve, NurbsError,
    TimingLimits,
};
use m2acd_sim::{ReachTask, SimError, StepFrame, TaskConfig, OBSERVATION_NAMES};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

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
    /// A request value is out of range or not finite.
    #[error("invalid request: {0}")]
    InvalidRequest(String),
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
    #[error("start pose is unreachable: no joint solution within tolerance (best position error {position_error_m:.3e} m, rotation error {rotation_error_rad:.3e} rad)")]
    StartUnreachable {
        /// Best attempt's position error, m.
        position_error_m: f64,
        /// Best attempt's rotation error, rad.
        rotation_error_rad: f64,
    },
    /// IK found no joint configuration reaching the target with the held tool orientation.
    #[error("target is unreachable with the tool orientation of the start: best position error {position_error_m:.3e} m")]
    TargetUnreachable {
        /// Best attempt's position error, m.
        position_error_m: f64,
    },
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

/// The simulator task a policy was trained for: its recorded task config, or the defaults.
pub fn task_for(policy: &Policy) -> Result<ReachTask, PlanError> {
    let config = match policy.env().get("task_config") {
        Some(v) if !v.is_null() => serde_json::from_value::<TaskConfig>(v.clone())
            .map_err(|e| PlanError::TaskConfig(e.to_string()))?,
        _ => TaskConfig::default(),
    };
    let task = ReachTask::new(config).map_err(|e| PlanError::TaskConfig(e.to_string()))?;
    let robot = task.robot();
    policy.check_compatible(robot.name(), robot.urdf_xml(), OBSERVATION_NAMES)?;
    Ok(task)
}

fn finite3(name: &str, v: [f64; 3]) -> Result<(), PlanError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(PlanError::InvalidRequest(format!(
            "{name} {v:?} is not finite"
        )))
    }
}

fn validate(request: &PlanRequest) -> Result<(), PlanError> {
    finite3("start", request.start_m)?;
    finite3("target", request.target_m)?;
    if let Some(rpy) = request.start_rpy_rad {
        finite3("start orientation", rpy)?;
    }
    let l = &request.limits;
    for (name, v) in [
        ("period_s", l.period_s),
        ("tcp_max_speed_m_s", l.tcp_max_speed_m_s),
        ("tcp_max_accel_m_s2", l.tcp_max_accel_m_s2),
        ("max_joint_step_rad", l.max_joint_step_rad),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(PlanError::InvalidRequest(format!(
                "{name} = {v} must be > 0"
            )));
        }
    }
    match request.smoothing {
        Smoothing::Keypoints(k) if k < 2 => Err(PlanError::InvalidRequest(format!(
            "--keypoints {k}: at least 2 key points are needed"
        ))),
        Smoothing::Approximate { tolerance_m }
            if !(tolerance_m.is_finite() && tolerance_m > 0.0) =>
        {
            Err(PlanError::InvalidRequest(format!(
                "tolerance {tolerance_m} m must be > 0"
            )))
        }
        _ => Ok(()),
    }
}

/// A simulator reset at a request's start pose, ready for the rollout.
pub struct Episode {
    /// The task, reset at the start joints and the target.
    pub task: ReachTask,
    /// The tool orientation held along the path (`base` frame).
    pub rotation: UnitQuaternion<f64>,
}

/// Checks a request and resets the policy's simulator at its start pose: the start solved to
/// joints by IK from the task's home configuration, the target checked reachable with the
/// same tool orientation. Every refusal is a [`PlanError`] naming the problem.
pub fn start_episode(policy: &Policy, request: &PlanRequest) -> Result<Episode, PlanError> {
    validate(request)?;
    let mut task = task_for(policy)?;
    let ws = task.config().workspace;
    if !ws.contains(request.start_m) {
        return Err(PlanError::StartOutsideWorkspace {
            start_m: request.start_m,
            min_m: ws.min_m,
            max_m: ws.max_m,
        });
    }
    if !ws.contains(request.target_m) {
        return Err(PlanError::TargetOutsideWorkspace {
            target_m: request.target_m,
            min_m: ws.min_m,
            max_m: ws.max_m,
        });
    }
    // A task that has not been reset stands at its home configuration, with the tool
    // orientation of every sampled training episode (the suction cup pointing down).
    let home = task.joint_positions_rad().to_vec();
    let rotation = match request.start_rpy_rad {
        Some([r, p, y]) => UnitQuaternion::from_euler_angles(r, p, y),
        None => task.tcp_pose().rotation,
    };
    let solver = Scr3Decoupled::default();
    let start_pose = pose(request.start_m, rotation);
    let start_q = solve_pose(&solver, task.robot(), &start_pose, &home).map_err(|best| {
        PlanError::StartUnreachable {
            position_error_m: best.0,
            rotation_error_rad: best.1,
        }
    })?;
    // The target must be reachable with the held orientation, or no policy can get there.
    solve_pose(
        &solver,
        task.robot(),
        &pose(request.target_m, rotation),
        &start_q,
    )
    .map_err(|best| PlanError::TargetUnreachable {
        position_error_m: best.0,
    })?;
    task.reset_to(&start_q, request.target_m)?;
    Ok(Episode { task, rotation })
}

/// Plans from `request.start_m` to `request.target_m` with `policy`.
pub fn plan(policy: &Policy, request: &PlanRequest) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let Episode { mut task, rotation } = start_episode(policy, request)?;
    finish(
        policy,
        &mut task,
        &request.smoothing,
        &request.limits,
        rotation,
        clock,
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
    finish(policy, &mut task, smoothing, limits, rotation, clock)
}

fn pose(p: [f64; 3], rotation: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation)
}

/// IK accepted within 1e-6 m and 1e-6 rad; on failure returns the best errors.
fn solve_pose(
    solver: &Scr3Decoupled,
    robot: &Robot,
    target: &Isometry3<f64>,
    seed: &[f64],
) -> Result<Vec<f64>, (f64, f64)> {
    match solver.solve(robot, target, seed) {
        Ok(s) if s.position_error_m <= 1e-6 && s.rotation_error_rad <= 1e-6 => Ok(s.q),
        Ok(s) => Err((s.position_error_m, s.rotation_error_rad)),
        Err(KinematicsError::Unreachable { best }) => {
            Err((best.position_error_m, best.rotation_error_rad))
        }
        Err(_) => Err((f64::INFINITY, f64::INFINITY)),
    }
}

fn frame(
    task: &ReachTask,
    reward: f64,
    action: [f32; 3],
    success: bool,
    collided: bool,
) -> RolloutFrame {
    let tcp = task.tcp_pose();
    let t = task.target_m();
    let p = tcp.translation.vector;
    RolloutFrame {
        time_s: task.time_s(),
        q_rad: task.joint_positions_rad().to_vec(),
        qd_rad_s: task.joint_velocities_rad_s().to_vec(),
        link_poses: task.link_poses(),
        tcp,
        reward,
        action,
        distance_m: (p - Vector3::from(t)).norm(),
        success,
        collided,
    }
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
) -> Result<Plan, PlanError> {
    // 2. Rollout.
    let mut rollout = vec![frame(task, 0.0, [0.0; 3], false, false)];
    let mut raw = vec![task.tcp_position_m()];
    let mut action = [0.0f32; 3];
    let mut steps = 0;
    let success = loop {
        policy.act(task.observation(), &mut action)?;
        let out = task.step(action)?;
        steps += 1;
        raw.push(task.tcp_position_m());
        let success = out.info.success;
        rollout.push(frame(
            task,
            out.info.reward.total,
            action,
            success,
            out.info.collided,
        ));
        if out.terminated || out.truncated {
            break success;
        }
    };
    let target_m = task.target_m();
    let final_error_m = rollout.last().map_or(f64::INFINITY, |f| f.distance_m);

    // 3. Smoothing. Consecutive duplicates (a policy standing still) carry no shape.
    let mut points: Vec<Vector3<f64>> = Vec::with_capacity(raw.len() + 1);
    for p in &raw {
        let v = Vector3::from(*p);
        if points.last().is_none_or(|l| (l - v).norm() > 1e-9) {
            points.push(v);
        }
    }
    if success {
        let t = Vector3::from(target_m);
        if points.len() > 1 && (points[points.len() - 1] - t).norm() > 1e-9 {
            // Replace the last (within success radius) point by the target itself.
            let last = points.len() - 1;
            points[last] = t;
        }
    }
    if points.len() < 2 {
        return Err(PlanError::InvalidRequest(
            "start and end of the rollout coincide: nothing to plan".to_string(),
        ));
    }
    let curve: NurbsCurve<3> = match smoothing {
        Smoothing::Keypoints(k) => smooth_keypoints_paper(&points, *k)?, // Eq. 23-26 form
        Smoothing::Approximate { tolerance_m } => approximate(
            &points,
            &ApproximationOptions {
                target: ApproximationTarget::Tolerance(*tolerance_m),
                ..ApproximationOptions::default()
            },
        )?,
        Smoothing::None => interpolate(&points, &InterpolationOptions::default())?,
    };
    let report = compare_smoothness(&points, &curve);

    // 4.–5. Timing and joints, slowed down until every joint respects its velocity limit.
    let robot = task.robot();
    let vel_limits = robot.velocity_limits_rad_s().to_vec();
    let solver = Scr3Decoupled::default();
    let start_q = rollout[0].q_rad.clone();
    let mut timing = TimingLimits {
        period_s: limits.period_s,
        max_speed: limits.tcp_max_speed_m_s,
        max_accel: limits.tcp_max_accel_m_s2,
    };
    let mut slowdowns = 0;
    let (samples, q_path, max_ratio) = loop {
        let samples = resample(&curve, &timing)?;
        let poses: Vec<Isometry3<f64>> = samples
            .iter()
            .map(|s| pose([s.position.x, s.position.y, s.position.z], rotation))
            .collect();
        let q_path = ik_path(&solver, robot, &poses, &start_q, limits.max_joint_step_rad)?;
        let mut ratio = 0.0f64;
        for i in 1..q_path.len() {
            let dt = samples[i].time_s - samples[i - 1].time_s;
            for j in 0..q_path[i].len() {
                ratio = ratio.max((q_path[i][j] - q_path[i - 1][j]).abs() / dt / vel_limits[j]);
            }
        }
        if ratio <= 1.0 || slowdowns >= 12 {
            break (samples, q_path, ratio);
        }
        // Joint speed scales with path speed, joint acceleration with its square.
        let f = 1.02 * ratio;
        timing.max_speed /= f;
        timing.max_accel /= f * f;
        slowdowns += 1;
    };
    if max_ratio > 1.0 {
        return Err(PlanError::InvalidRequest(format!(
            "cannot keep the joint speed limit: still {max_ratio:.2}x over after {slowdowns} slowdowns"
        )));
    }
    let n = q_path.len();
    let dof = robot.dof();
    let mut joints = Vec::with_capacity(n);
    let mut max_joint_speed = 0.0f64;
    for i in 0..n {
        let mut qd = vec![0.0; dof];
        if i > 0 && i + 1 < n {
            let dt = samples[i + 1].time_s - samples[i - 1].time_s;
            for (j, v) in qd.iter_mut().enumerate() {
                *v = (q_path[i + 1][j] - q_path[i - 1][j]) / dt;
            }
        }
        if i > 0 {
            let dt = samples[i].time_s - samples[i - 1].time_s;
            for (a, b) in q_path[i].iter().zip(&q_path[i - 1]) {
                max_joint_speed = max_joint_speed.max((a - b).abs() / dt);
            }
        }
        joints.push(JointSample {
            time_s: samples[i].time_s,
            q_rad: q_path[i].clone(),
            qd_rad_s: qd,
        });
    }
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
        steps,
        final_error_m,
        raw_path_length_m: polyline_length(&raw),
        path_length_m: polyline_length(&smoothed),
        g1_raw: report.g1_raw,
        g1_smoothed: report.g1_smoothed,
        max_joint_speed_rad_s: max_joint_speed,
        duration_s: tcp_path.last().map_or(0.0, |s| s.time_s),
        slowdowns,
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
