//! The rapier3d simulation of the paper's reach task (issue 4).
//!
//! - [`world`]: the rapier world built from the robot's URDF (multibody revolute joints with
//!   position motors, fixed base, gravity, table, target marker, box obstacles).
//! - [`task`]: [`ReachTask`], one RL env (Cartesian action → IK → joint targets → physics).
//! - [`reward`]: the two-stage reward (TSR, paper Eq. 12, 20–22) and the ablations.
//! - [`detour`]: the detour field behind the reward's optional detour term (the geodesic
//!   excess of the TCP's path to the target around the obstacles).
//! - [`safety`]: the optional safety filter on the TCP displacement (a barrier-function
//!   projection near obstacles).
//! - [`families`]: seeded scene families (table_pick, wall, shelf, bin, cage, clutter) of reach
//!   problems among obstacles ([`ProblemGenerator`]).
//! - [`observation`]: the observation layout ([`OBSERVATION_NAMES`]).
//! - [`vec_env`]: [`VecEnv`], batched envs with gymnasium `NEXT_STEP` autoreset.
//! - [`record`]: MCAP recordings: ROS 2 ([`record::ros2`]: `ros2 bag`, `rosbags`, Foxglove)
//!   and the older JSON profile for Foxglove, and readers.
//! - collisions: the one collision model of `m2acd-scene` (episode sampling, the `Kinematic`
//!   mode; [`world::collision_model`]), never a rapier pipeline query.
//! - [`convert`]: the nalgebra (`f64`) ↔ rapier glam (`f32`) boundary.
//!
//! Units: metres, radians, seconds; every pose is in the robot's `base` frame.

#![warn(missing_docs)]

pub mod config;
pub mod convert;
pub mod detour;
pub mod error;
pub mod families;
pub mod observation;
pub mod record;
pub mod reward;
pub mod safety;
pub mod task;
pub mod vec_env;
pub mod world;

pub use config::{Aabb, BoxObstacle, ControlMode, MotorGains, SceneSplit, Sector, TaskConfig};
pub use error::SimError;
pub use families::{Family, Problem, ProblemGenerator};
pub use m2acd_scene::{CollisionModel, ContactSummary};
pub use observation::{ACTION_DIM, OBSERVATION_NAMES, OBS_DIM};
pub use record::ros2::{
    read_ros2_recording, JointSampleRef, MarkerScene, PathMarker, RobotModel, Ros2Message,
    Ros2Recorder,
};
pub use record::ros2_episode::Ros2EpisodeRecorder;
pub use record::{read_recording, McapRecorder, RecordedMessage, StepFrame};
pub use reward::{RewardBreakdown, RewardConfig, RewardKind, StepEvents};
pub use safety::SafetyFilter;
pub use task::{ReachTask, SharedIk, StepInfo, StepOutcome};
pub use vec_env::VecEnv;
pub use world::{box_obstacles, collision_model, task_scene, RobotWorld};
