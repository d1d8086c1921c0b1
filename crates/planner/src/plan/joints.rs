//! Steps 4–5, **timing** and **joints**: the curve is re-timed from rest to rest every
//! `period_s` under the TCP speed and acceleration limits ([`m2acd_nurbs::resample`]); the
//! timed TCP poses (orientation held) go through `ik_path`, each solve seeded by the previous
//! one. If any joint would exceed its velocity limit, the TCP limits are lowered by the excess
//! and both steps repeat (at most 12 times), so a returned joint trajectory respects the
//! robot's limits; a curve that still exceeds them is [`PlanError::JointSpeedLimit`].

use m2acd_kinematics::{ik_path, Robot, Scr3Decoupled};
use m2acd_nurbs::{resample, NurbsCurve, Sample, TimingLimits};
use nalgebra::{Isometry3, UnitQuaternion};

use super::episode::pose;
use super::{JointSample, PlanError, TrajectoryLimits};

/// The timed TCP samples, the joint samples, the number of slowdowns and the largest joint
/// speed, rad/s.
pub(super) struct Timed {
    pub samples: Vec<Sample<3>>,
    pub joints: Vec<JointSample>,
    pub slowdowns: usize,
    pub max_joint_speed_rad_s: f64,
}

/// Times `curve` and solves it to joints from `start_q` (see the module docs).
pub(super) fn time_and_solve(
    robot: &Robot,
    curve: &NurbsCurve<3>,
    limits: &TrajectoryLimits,
    rotation: UnitQuaternion<f64>,
    start_q: &[f64],
) -> Result<Timed, PlanError> {
    let vel_limits = robot.velocity_limits_rad_s().to_vec();
    let solver = Scr3Decoupled::default();
    let mut timing = TimingLimits {
        period_s: limits.period_s,
        max_speed: limits.tcp_max_speed_m_s,
        max_accel: limits.tcp_max_accel_m_s2,
    };
    let mut slowdowns = 0;
    let (samples, q_path, max_ratio) = loop {
        let samples = resample(curve, &timing)?;
        let poses: Vec<Isometry3<f64>> = samples
            .iter()
            .map(|s| pose([s.position.x, s.position.y, s.position.z], rotation))
            .collect();
        let q_path = ik_path(&solver, robot, &poses, start_q, limits.max_joint_step_rad)?;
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
        return Err(PlanError::JointSpeedLimit {
            ratio: max_ratio,
            slowdowns,
        });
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
    Ok(Timed {
        samples,
        joints,
        slowdowns,
        max_joint_speed_rad_s: max_joint_speed,
    })
}
