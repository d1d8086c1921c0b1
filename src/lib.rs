//! `m2acd`, the command-line front end: the binary's file output ([`output`]). Planning lives
//! in `m2acd-planner` (re-exported here as [`plan`](mod@plan), [`policy`], [`default_policy`] and [`obstacle_policy`] for the
//! binary and the integration tests); scenes and collisions in `m2acd-scene`.
pub mod output;

pub use m2acd_planner::{default_policy, obstacle_policy, plan, policy};
