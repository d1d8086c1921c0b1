//! `m2acd-planner`: from a request to a joint trajectory.
//!
//! - [`policy`]: trained policies — the file format ([`policy::urdf_sha256`], `policy.json` +
//!   `policy.safetensors`), the networks ([`policy::Mlp`]) and the acting rules
//!   ([`policy::ActingRule`]).
//! - [`plan`](mod@plan): the plan pipeline by its documented steps — episode, rollout, smoothing,
//!   timing, joints — shared by the CLI, the Python bindings and the tests.
//! - [`motion`]: motion planning among obstacles — RRT-Connect, simplification, corner
//!   rounding, every returned segment checked against the scene's collision model.
//! - [`timing`]: time-optimal parametrisation of a joint path under per-joint velocity and
//!   acceleration limits (TOPP-RA, [`timing::time_optimal`]).
//!
//! Every front end (the `m2acd` binary, `m2acd.plan` in Python) calls this crate; none holds
//! planning logic of its own.

#![warn(missing_docs)]

pub mod auto;
pub mod motion;
pub mod plan;
pub mod policy;
pub mod timing;

pub use motion::{motion_plan, Goal, MotionError, MotionOptions, MotionPlan, MotionRequest};
pub use plan::{plan, replay, Plan, PlanError, PlanRequest, Smoothing, TrajectoryLimits};
pub use policy::{Policy, PolicyError};

/// The embedded default policy (`policies/default/`, trained by `m2acd-train`; its command,
/// seed and commit are recorded in its `policy.json` and in the README).
pub fn default_policy() -> Result<Policy, PolicyError> {
    Policy::from_bytes(
        include_bytes!("../../../policies/default/policy.json"),
        include_bytes!("../../../policies/default/policy.safetensors"),
    )
}

/// The embedded obstacle policy (`policies/obstacles/`, trained by `m2acd-train` on the scene
/// families of `m2acd/SCR3ReachObstaclesKinematic-v0`; it observes the obstacle encoding, 42
/// values). `m2acd plan --scene` starts with it when the scene has obstacles; its command, seed
/// and commit are recorded in its `policy.json` and in the README.
pub fn obstacle_policy() -> Result<Policy, PolicyError> {
    Policy::from_bytes(
        include_bytes!("../../../policies/obstacles/policy.json"),
        include_bytes!("../../../policies/obstacles/policy.safetensors"),
    )
}
