//! Shared test data (not a test target by itself: included with `mod common`).
#![allow(dead_code)]

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Helix of radius 0.1 m, pitch 0.05 m per turn, `turns` turns, `n` points (`base` frame, m).
pub fn helix(n: usize, turns: f64) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64 * turns * std::f64::consts::TAU;
            Vector3::new(
                0.1 * t.cos(),
                0.1 * t.sin(),
                0.05 * t / std::f64::consts::TAU,
            )
        })
        .collect()
}

/// Gaussian jitter with standard deviation `sigma_m` per coordinate (Box–Muller, fixed seed).
pub fn jitter(points: &[Vector3<f64>], sigma_m: f64, seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = move || {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    points
        .iter()
        .map(|p| p + Vector3::new(gauss(), gauss(), gauss()) * sigma_m)
        .collect()
}
