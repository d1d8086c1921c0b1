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

/// Checks a re-timed sample sequence against its limits from the sampled *positions* alone
/// (the sampler clamps its own `ṡ`, so reading back `velocity.norm()` proves nothing):
///
/// * speed: `|p₁ − p₀| / Δt ≤ max_speed` (a chord is never longer than the arc, so a sampler
///   that moves faster than allowed between samples fails this);
/// * acceleration: the three-point second difference
///   `2[(p₂ − p₁)/Δt₂ − (p₁ − p₀)/Δt₁] / (Δt₁ + Δt₂) ≤ max_accel · (1 + accel_rel_tol)`;
/// * the reported velocity agrees with the central difference of the positions to within
///   `max_accel · Δt` (what a bounded acceleration allows over one period) plus `1e-9`.
///
/// Returns the largest finite-difference speed and acceleration, as fractions of the limits.
pub fn check_limits_by_finite_differences<const D: usize>(
    s: &[m2acd_nurbs::Sample<D>],
    lim: &m2acd_nurbs::TimingLimits,
    accel_rel_tol: f64,
) -> (f64, f64) {
    assert!(s.len() >= 3, "too few samples to difference: {}", s.len());
    let (mut v_ratio, mut a_ratio) = (0.0_f64, 0.0_f64);
    for w in s.windows(2) {
        let dt = w[1].time_s - w[0].time_s;
        assert!(dt > 0.0 && dt <= lim.period_s + 1e-12, "dt {dt}");
        let v = (w[1].position - w[0].position).norm() / dt;
        v_ratio = v_ratio.max(v / lim.max_speed);
        // 1e-6 relative: the sampler's arc length is a numerical table, so a chord can come
        // out ~1e-9 above the limit (seen in a proptest case); a real overspeed is far larger.
        assert!(
            v <= lim.max_speed * (1.0 + 1e-6),
            "finite-difference speed {v} > {}",
            lim.max_speed
        );
    }
    for w in s.windows(3) {
        let (d1, d2) = (w[1].time_s - w[0].time_s, w[2].time_s - w[1].time_s);
        let a = 2.0 * ((w[2].position - w[1].position) / d2 - (w[1].position - w[0].position) / d1)
            / (d1 + d2);
        a_ratio = a_ratio.max(a.norm() / lim.max_accel);
        assert!(
            a.norm() <= lim.max_accel * (1.0 + accel_rel_tol),
            "finite-difference acceleration {} > {} at t = {}",
            a.norm(),
            lim.max_accel,
            w[1].time_s
        );
        let vc = (w[2].position - w[0].position) / (d1 + d2);
        let dev = (vc - w[1].velocity).norm();
        assert!(
            dev <= lim.max_accel * d1.max(d2) + 1e-9,
            "reported velocity {:?} vs central difference {:?} at t = {}",
            w[1].velocity,
            vc,
            w[1].time_s
        );
    }
    (v_ratio, a_ratio)
}
