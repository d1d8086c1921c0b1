//! Step 1 of the pipeline, the **episode**: the policy's simulator task, the request checked,
//! the start solved to joints by IK from the task's home configuration and the target checked
//! reachable with the held tool orientation.

use m2acd_kinematics::{InverseKinematicsSolver, KinematicsError, Robot, Scr3Decoupled};
use m2acd_scene::Scene;
use m2acd_sim::observation::observation_names;
use m2acd_sim::{ReachTask, TaskConfig};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::{PlanError, PlanRequest, Smoothing};
use crate::policy::Policy;

/// The simulator task a policy was trained for: its recorded task config, or the defaults.
pub fn task_for(policy: &Policy) -> Result<ReachTask, PlanError> {
    let config = match policy.env().get("task_config") {
        Some(v) if !v.is_null() => serde_json::from_value::<TaskConfig>(v.clone())
            .map_err(|e| PlanError::TaskConfig(e.to_string()))?,
        _ => TaskConfig::default(),
    };
    // The detour term is a training signal only: its field (a lattice search per episode)
    // would cost every plan milliseconds for a reward nobody reads. The rollout is the same
    // without it (the reward does not enter the observation).
    let mut config = config;
    config.reward.detour_weight = 0.0;
    let names = observation_names(config.obstacle_observation);
    let task = ReachTask::new(config).map_err(|e| PlanError::TaskConfig(e.to_string()))?;
    let robot = task.robot();
    policy.check_compatible(robot.name(), robot.urdf_xml(), &names)?;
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

/// A motion from a point to itself is refused (the planners' entry points call this; the
/// request checks of [`start_joints`] do not, as a pose's IK is asked for with any target).
pub(crate) fn check_distinct(request: &PlanRequest) -> Result<(), PlanError> {
    if request.start_m == request.target_m {
        return Err(PlanError::InvalidRequest(format!(
            "start and target are the same point {:?} m: there is nothing to plan",
            request.start_m
        )));
    }
    Ok(())
}

pub(super) fn validate(request: &PlanRequest) -> Result<(), PlanError> {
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
    start_episode_in(policy, request, None)
}

/// [`start_episode`] among the obstacles of `scene` (beyond the table): the task's collision
/// model, and the obstacle encoding of a policy that observes obstacles, see them.
pub fn start_episode_in(
    policy: &Policy,
    request: &PlanRequest,
    scene: Option<&Scene>,
) -> Result<Episode, PlanError> {
    validate(request)?;
    check_distinct(request)?;
    let mut task = task_for(policy)?;
    if let Some(scene) = scene {
        task.set_scene(scene)?;
    }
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
    let (start_q, rotation) = start_joints(&task, request)?;
    let solver = Scr3Decoupled::default();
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

/// The start joints of a request in `task` (which has not been reset: it stands at its home
/// configuration, with the tool orientation of every sampled training episode, the suction
/// cup pointing down): IK of the start pose from home, and the tool orientation held along
/// the path. No workspace check: the motion planners accept any reachable start.
pub fn start_joints(
    task: &ReachTask,
    request: &PlanRequest,
) -> Result<(Vec<f64>, UnitQuaternion<f64>), PlanError> {
    validate(request)?;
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
    Ok((start_q, rotation))
}

pub(super) fn pose(p: [f64; 3], rotation: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation)
}

/// IK accepted within 1e-6 m and 1e-6 rad; on failure returns the best errors.
pub(super) fn solve_pose(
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
