//! Shared helpers for the integration tests (included with `mod common;`).
#![allow(dead_code)]

use m2acd_kinematics::Robot;
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A uniform random configuration within the limits.
pub fn random_q(robot: &Robot, rng: &mut ChaCha8Rng) -> Vec<f64> {
    robot
        .lower_limits_rad()
        .iter()
        .zip(robot.upper_limits_rad())
        .map(|(lo, hi)| rng.random_range(*lo..=*hi))
        .collect()
}

/// `n` reachable targets `FK(q)` for random `q`, from a fixed RNG seed.
pub fn reachable_targets(robot: &Robot, n: usize, seed: u64) -> Vec<(Vec<f64>, Isometry3<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let q = random_q(robot, &mut rng);
            let t = robot.fk(&q).unwrap();
            (q, t)
        })
        .collect()
}

/// A fixed "ready" seed configuration for SCR3 (elbow bent, tool forward-down), rad.
pub const SCR3_READY: [f64; 7] = [0.0, 0.6, 0.0, 1.2, 0.0, 0.9, 0.0];
/// The Panda's usual ready configuration, rad.
pub const PANDA_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// Position and rotation distance between two poses (m, rad).
pub fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}
