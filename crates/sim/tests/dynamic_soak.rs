//! Regression for rapier 0.36's solver-contact-graph assertion in `Dynamic` mode ("solver
//! contact graph size 1 != selection size 0"): random actions, episodes reset from the env's
//! RNG stream, no step may fail. Before the fix (episode sampling ran collision-only narrow-phase
//! updates on the stepped world, see `m2acd_sim::collision`) seeds 0–3 of this loop failed after
//! 9114, 31639, 6518 and 4426 steps.
//!
//! rapier checks its graph with `debug_assert!`s: these tests detect the corruption in builds
//! with debug assertions (the workspace's dev/test profile has them), a release build would
//! corrupt silently. `cargo run -p m2acd-sim --example dynamic_soak -- SEED STEPS SEEDS` is the
//! same loop as a program.

#[path = "support/soak.rs"]
mod support;
use support::soak;

/// Seed 3 failed after 4426 steps before the fix.
#[test]
fn dynamic_seed_that_used_to_fail_runs_clean() {
    let resets = soak(3, 8_000).unwrap_or_else(|(k, m)| panic!("step {k}: {m}"));
    assert!(resets >= 70, "{resets} resets");
}

/// 4 × 80,000 steps (≈ 10× the mean failure interval before the fix, ~13k steps); about two
/// minutes with the test profile. `cargo test -p m2acd-sim --test dynamic_soak -- --ignored`.
#[test]
#[ignore]
fn dynamic_320k_steps_across_resets_run_clean() {
    for seed in 0..4 {
        soak(seed, 80_000).unwrap_or_else(|(k, m)| panic!("seed {seed} step {k}: {m}"));
    }
}
