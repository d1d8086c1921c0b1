//! `m2acd`, the planner: loads a trained policy, rolls it out in the simulator from a start
//! pose to a target, smooths the jittery tool path with NURBS and turns it into a timed joint
//! trajectory. The CLI (`src/main.rs`) and the integration tests share this library.
pub mod output;
pub mod plan;
pub mod policy;

/// The embedded default policy (`policies/default/`, trained by `m2acd-train`; its command,
/// seed and commit are recorded in its `policy.json` and in the README).
pub fn default_policy() -> Result<policy::Policy, policy::PolicyError> {
    policy::Policy::from_bytes(
        include_bytes!("../policies/default/policy.json"),
        include_bytes!("../policies/default/policy.safetensors"),
    )
}
