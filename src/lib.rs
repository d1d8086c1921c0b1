//! `m2acd`, the planner: loads a trained policy, rolls it out in the simulator from a start
//! pose to a target, smooths the jittery tool path with NURBS and turns it into a timed joint
//! trajectory. The CLI (`src/main.rs`) and the integration tests share this library.
pub mod policy;
