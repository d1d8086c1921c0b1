//! `m2acd-scene`: what surrounds the robot, and the one collision model of the robot in it.
//!
//! - [`shape`]: [`Shape`] — box, sphere, cylinder, capsule (axis along local `z`, as URDF and
//!   MoveIt) and triangle meshes — with closed-form signed distances.
//! - [`scene`]: [`Scene`], static [`Obstacle`]s with poses in the robot's `base` frame; read
//!   from our JSON ([`json`]) or MoveIt `PlanningScene` YAML ([`moveit`], which also reads
//!   `MotionPlanRequest` start states and joint goals); meshes from STL/OBJ ([`mesh`]).
//! - [`geometry`]: the robot's collision elements from its URDF (links fixed below the chain
//!   included) and an SRDF's `disable_collisions`.
//! - [`model`]: [`CollisionModel`] — `is_valid`, `contacts`, `min_distance`, `motion_valid`
//!   and their batch forms — with a per-caller [`CollisionWorkspace`].
//!
//! Units: metres, radians; every pose is in the robot's `base` frame. Data flows one way:
//! kinematics → scene → simulator, planner → Python bindings, CLI.

#![warn(missing_docs)]

mod bounds;
pub mod error;
pub mod geometry;
pub mod json;
pub mod mesh;
pub mod model;
pub mod moveit;
pub mod scene;
pub mod shape;

pub use error::{CollisionError, SceneError};
pub use geometry::{srdf_disabled_pairs, RobotGeometry};
pub use model::{
    Closest, CollisionModel, CollisionOptions, CollisionWorkspace, ContactSummary, NearestObstacle,
    Proximity,
};
pub use moveit::MotionPlanRequest;
pub use scene::{Obstacle, Scene};
pub use shape::{Shape, TriangleMesh};
