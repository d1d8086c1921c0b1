//! ROS 2 recording of a [`ReachTask`] episode (the gymnasium env's `record_mcap`): the robot,
//! then per recorded step `/joint_states` and `/tf` at simulation time, and `/m2acd/markers`
//! with the task's box obstacles and the target (at the first step) and with the TCP path
//! walked so far added (at [`Ros2EpisodeRecorder::finish`]).
use std::path::{Path, PathBuf};

use m2acd_scene::Obstacle;

use super::ros2::{
    JointSampleRef, MarkerScene, PathMarker, RobotModel, Ros2Recorder, TOPIC_JOINT_STATES,
};
use crate::world::box_obstacles;
use crate::{ReachTask, SimError};

/// Records one episode of a [`ReachTask`] as a ROS 2 bag (see the module docs).
pub struct Ros2EpisodeRecorder {
    rec: Ros2Recorder,
    obstacles: Vec<Obstacle>,
    target_m: Option<[f64; 3]>,
    target_radius_m: f64,
    tcp_m: Vec<[f64; 3]>,
    last_time_s: f64,
}

impl Ros2EpisodeRecorder {
    /// Opens `<path>.tmp` and records the robot of `task`.
    pub fn create(path: impl AsRef<Path>, task: &ReachTask) -> Result<Self, SimError> {
        let robot = task.robot();
        let fixed = robot.link_is_fixed();
        let rec = Ros2Recorder::create(path, &RobotModel::new(robot, &fixed))?;
        Ok(Self {
            rec,
            obstacles: box_obstacles(&task.config().obstacles),
            target_m: None,
            target_radius_m: task.config().success_radius_m,
            tcp_m: Vec::new(),
            last_time_s: 0.0,
        })
    }

    /// Records the current state of `task` at its simulation time.
    pub fn record(&mut self, task: &ReachTask) -> Result<(), SimError> {
        let t = task.time_s();
        if self.target_m.is_none() {
            self.target_m = Some(task.target_m());
            self.markers(t, false)?;
        }
        self.rec.joint_state(
            TOPIC_JOINT_STATES,
            &JointSampleRef {
                time_s: t,
                q_rad: task.joint_positions_rad(),
                qd_rad_s: task.joint_velocities_rad_s(),
            },
        )?;
        self.rec.link_poses(t, &task.link_poses())?;
        self.tcp_m.push(task.tcp_position_m());
        self.last_time_s = t;
        Ok(())
    }

    fn markers(&mut self, time_s: f64, with_path: bool) -> Result<(), SimError> {
        let path = [PathMarker {
            ns: "tcp",
            points_m: &self.tcp_m,
            rgba: [0.85, 0.15, 0.1, 1.0],
            width_m: 0.003,
        }];
        let paths: &[PathMarker<'_>] = if with_path && self.tcp_m.len() > 1 {
            &path
        } else {
            &[]
        };
        self.rec.markers(
            time_s,
            &MarkerScene {
                obstacles: &self.obstacles,
                paths,
                target_m: self.target_m,
                target_radius_m: self.target_radius_m,
            },
        )
    }

    /// Records the markers with the TCP path, finishes the file and renames it onto its path.
    pub fn finish(mut self) -> Result<PathBuf, SimError> {
        if self.target_m.is_some() {
            self.markers(self.last_time_s, true)?;
        }
        self.rec.finish()
    }
}
