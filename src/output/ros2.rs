//! A [`Plan`] as ROS 2 data: the MCAP recording of `--mcap` (the `ros2` profile, see
//! [`m2acd_sim::record::ros2`]) and the `control_msgs/action/FollowJointTrajectory` goal of
//! `--format ros2-yaml`.
//!
//! Recording (all poses in the robot's base link frame, times from the trajectory's own clock,
//! so the same command gives a byte-identical file):
//! * t = 0: `/robot_description` (the URDF), `/m2acd/markers` (obstacles, the raw TCP path in
//!   red, the smoothed one in blue, the target sphere of the success radius in green),
//!   `/m2acd/joint_trajectory` (the whole timed trajectory, one message), `/tf_static`;
//! * every 16 ms sample of the final trajectory: `/joint_states` and `/tf` (FK of the sample);
//! * every policy step of the raw rollout: `/m2acd/rollout/joint_states`.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use m2acd_kinematics::Robot;
use m2acd_scene::Obstacle;
use m2acd_sim::record::ros2::{
    JointSampleRef, MarkerScene, PathMarker, RobotModel, Ros2Recorder, TOPIC_JOINT_STATES,
    TOPIC_JOINT_TRAJECTORY, TOPIC_ROLLOUT_JOINT_STATES,
};
use m2acd_sim::SimError;

use crate::plan::Plan;

/// The scene around a plan, for the recording's markers.
#[derive(Debug, Clone, Copy)]
pub struct SceneInfo<'a> {
    /// Obstacles in the base frame (drawn as `Ros2Recorder::markers` describes).
    pub obstacles: &'a [Obstacle],
    /// Radius of the target sphere, m (the task's success radius).
    pub target_radius_m: f64,
}

fn samples(plan: &Plan) -> Vec<JointSampleRef<'_>> {
    plan.joints
        .iter()
        .map(|s| JointSampleRef {
            time_s: s.time_s,
            q_rad: &s.q_rad,
            qd_rad_s: &s.qd_rad_s,
        })
        .collect()
}

/// Writes the ROS 2 recording of `plan` to `path` (through `path.tmp`, renamed by the
/// recorder). `robot` must be the planner's robot (same joints): it gives the URDF and the FK
/// of the final trajectory's link poses.
pub fn record_plan(
    plan: &Plan,
    robot: &Robot,
    scene: &SceneInfo<'_>,
    path: &Path,
) -> Result<PathBuf, SimError> {
    if robot.joint_names() != plan.joint_names.as_slice() {
        return Err(SimError::Record(format!(
            "the robot's joints {:?} are not the plan's {:?}",
            robot.joint_names(),
            plan.joint_names
        )));
    }
    let fixed = robot.link_is_fixed();
    let mut rec = Ros2Recorder::create(path, &RobotModel::new(robot, &fixed))?;
    let smoothed: Vec<[f64; 3]> = plan.tcp_path.iter().map(|s| s.position_m).collect();
    let paths = [
        PathMarker {
            ns: "tcp_raw",
            points_m: &plan.raw_tcp_m,
            rgba: [0.85, 0.15, 0.1, 1.0],
            width_m: 0.003,
        },
        PathMarker {
            ns: "tcp_smoothed",
            points_m: &smoothed,
            rgba: [0.1, 0.35, 0.9, 1.0],
            width_m: 0.004,
        },
    ];
    rec.markers(
        0.0,
        &MarkerScene {
            obstacles: scene.obstacles,
            paths: &paths,
            target_m: Some(plan.target_m),
            target_radius_m: scene.target_radius_m,
        },
    )?;
    let trajectory = samples(plan);
    rec.joint_trajectory(TOPIC_JOINT_TRAJECTORY, 0.0, &trajectory)?;
    // The final trajectory and the rollout share the clock from 0: write them merged in time
    // order (the trajectory first at equal times), so readers that stream see ordered times.
    let (mut i, mut j) = (0, 0);
    while i < trajectory.len() || j < plan.rollout.len() {
        let take_final = match (trajectory.get(i), plan.rollout.get(j)) {
            (Some(s), Some(f)) => s.time_s <= f.time_s,
            (Some(_), None) => true,
            _ => false,
        };
        if take_final {
            record_sample(&mut rec, robot, &trajectory[i])?;
            i += 1;
        } else {
            let f = &plan.rollout[j];
            rec.joint_state(
                TOPIC_ROLLOUT_JOINT_STATES,
                &JointSampleRef {
                    time_s: f.time_s,
                    q_rad: &f.q_rad,
                    qd_rad_s: &f.qd_rad_s,
                },
            )?;
            j += 1;
        }
    }
    rec.finish()
}

/// The link poses of `s` (FK) on `/tf`, after its `/joint_states`.
fn record_sample(
    rec: &mut Ros2Recorder,
    robot: &Robot,
    s: &JointSampleRef<'_>,
) -> Result<(), SimError> {
    rec.joint_state(TOPIC_JOINT_STATES, s)?;
    let poses = robot
        .link_poses(s.q_rad)
        .map_err(|e| SimError::Record(e.to_string()))?;
    rec.link_poses(s.time_s, &poses)
}

/// Radius of the goal sphere of a motion-plan recording, m (only drawn, not a tolerance).
pub const GOAL_MARKER_RADIUS_M: f64 = 0.01;

/// Writes the ROS 2 recording of a timed joint trajectory without a policy rollout (`m2acd
/// motion-plan --mcap`) to `path` (through `path.tmp`, renamed by the recorder):
/// * t = 0: `/robot_description`, `/m2acd/markers` (the scene's obstacles as given, the tip's
///   path — FK of every sample — in blue as `tcp_trajectory`, and, when `goal_m` is given, a
///   green sphere of [`GOAL_MARKER_RADIUS_M`] there as `target`), `/m2acd/joint_trajectory`,
///   `/tf_static`;
/// * every sample: `/joint_states` and `/tf`.
///
/// `samples` are in the robot's joint order (rad, rad/s, times from 0 s).
pub fn record_joint_trajectory(
    robot: &Robot,
    obstacles: &[Obstacle],
    samples: &[JointSampleRef<'_>],
    goal_m: Option<[f64; 3]>,
    path: &Path,
) -> Result<PathBuf, SimError> {
    let fixed = robot.link_is_fixed();
    let mut rec = Ros2Recorder::create(path, &RobotModel::new(robot, &fixed))?;
    let tip_m = samples
        .iter()
        .map(|s| {
            let t = robot
                .fk(s.q_rad)
                .map_err(|e| SimError::Record(e.to_string()))?
                .translation
                .vector;
            Ok([t.x, t.y, t.z])
        })
        .collect::<Result<Vec<[f64; 3]>, SimError>>()?;
    let path_marker = [PathMarker {
        ns: "tcp_trajectory",
        points_m: &tip_m,
        rgba: [0.1, 0.35, 0.9, 1.0],
        width_m: 0.004,
    }];
    rec.markers(
        0.0,
        &MarkerScene {
            obstacles,
            paths: if tip_m.len() > 1 { &path_marker } else { &[] },
            target_m: goal_m,
            target_radius_m: GOAL_MARKER_RADIUS_M,
        },
    )?;
    rec.joint_trajectory(TOPIC_JOINT_TRAJECTORY, 0.0, samples)?;
    for s in samples {
        record_sample(&mut rec, robot, s)?;
    }
    rec.finish()
}

/// A float as YAML 1.1 reads it back as the same `f64`: the shortest round-trip digits, always
/// with a `.` in the mantissa and a signed exponent (`1.0e-7`, not `1e-7`, which PyYAML reads
/// as a string), and `.nan` / `.inf` never (the plan's values are finite).
pub fn yaml_f64(v: f64) -> String {
    let s = format!("{v:?}");
    match s.split_once('e') {
        Some((m, e)) => {
            let m = if m.contains('.') {
                m.to_string()
            } else {
                format!("{m}.0")
            };
            let e = if e.starts_with('-') {
                e.to_string()
            } else {
                format!("+{e}")
            };
            format!("{m}e{e}")
        }
        None => s,
    }
}

fn yaml_list(out: &mut String, values: &[f64]) {
    out.push('[');
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.push_str(", ");
        }
        out.push_str(&yaml_f64(*v));
    }
    out.push(']');
}

/// The joint trajectory as the YAML of a `control_msgs/action/FollowJointTrajectory` goal, the
/// argument `ros2 action send_goal <action> control_msgs/action/FollowJointTrajectory` takes:
/// `trajectory` (header stamp 0 = start on receipt, the URDF's joint names, one point per
/// 16 ms sample with positions rad, velocities rad/s and `time_from_start`), and default
/// tolerances.
pub fn follow_joint_trajectory_yaml(plan: &Plan) -> String {
    let mut s = String::new();
    s.push_str("# control_msgs/action/FollowJointTrajectory goal written by m2acd; send with\n");
    s.push_str("#   ros2 action send_goal /<controller>/follow_joint_trajectory \\\n");
    s.push_str(
        "#     control_msgs/action/FollowJointTrajectory \"$(cat joint_trajectory.yaml)\"\n",
    );
    s.push_str("trajectory:\n");
    s.push_str("  header:\n    stamp: {sec: 0, nanosec: 0}\n    frame_id: ''\n");
    s.push_str("  joint_names: [");
    for (k, n) in plan.joint_names.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        // Joint names from the URDF are plain identifiers; quote them anyway.
        let _ = write!(s, "'{}'", n.replace('\'', "''"));
    }
    s.push_str("]\n  points:\n");
    for p in &plan.joints {
        let ns = (p.time_s * 1e9).round() as u64;
        s.push_str("  - positions: ");
        yaml_list(&mut s, &p.q_rad);
        s.push_str("\n    velocities: ");
        yaml_list(&mut s, &p.qd_rad_s);
        let _ = writeln!(
            s,
            "\n    accelerations: []\n    effort: []\n    time_from_start: {{sec: {}, nanosec: {}}}",
            ns / 1_000_000_000,
            ns % 1_000_000_000
        );
    }
    s.push_str("goal_time_tolerance: {sec: 0, nanosec: 0}\n");
    s
}
