//! Speed of `m2acd_planner::timing::time_optimal` (issue 12: ≥ 10× faster than toppra).
//!
//! `cargo bench -p m2acd-planner --bench timing`. Panda limits, default options (1,000 grid
//! intervals, 16 ms samples); paths drawn with ChaCha8 within the Panda joint limits: 10 random
//! waypoints, and an RRT-like random walk of 30 steps of 0.25 rad. The durations against
//! toppra's are `benches/compare_timing.py`. The jerk-limited timing on the same two paths
//! (jerk limits 5× the acceleration limits) is the group `jerk-limited`.

use criterion::{criterion_group, criterion_main, Criterion};
use m2acd_kinematics::Robot;
use m2acd_planner::timing::{time_optimal, JointLimits, TimingOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn random_path(seed: u64, n: usize) -> Vec<Vec<f64>> {
    let robot = Robot::panda();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            robot
                .lower_limits_rad()
                .iter()
                .zip(robot.upper_limits_rad())
                .map(|(lo, hi)| rng.random_range(*lo..*hi))
                .collect()
        })
        .collect()
}

fn rrt_like_path(seed: u64, n: usize) -> Vec<Vec<f64>> {
    let robot = Robot::panda();
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut path = random_path(seed, 1);
    for _ in 1..n {
        let d: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
        let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
        let last = path.last().unwrap();
        path.push(
            (0..7)
                .map(|j| (last[j] + 0.25 * d[j] / norm).clamp(lo[j], hi[j]))
                .collect(),
        );
    }
    path
}

fn bench(c: &mut Criterion) {
    let limits = JointLimits::from_robot(&Robot::panda());
    let options = TimingOptions::default();
    let random = random_path(1, 10);
    let rrt = rrt_like_path(2, 30);
    c.bench_function("time_optimal random 10 waypoints", |b| {
        b.iter(|| time_optimal(black_box(&random), &limits, &options).unwrap())
    });
    c.bench_function("time_optimal rrt-like 30 waypoints", |b| {
        b.iter(|| time_optimal(black_box(&rrt), &limits, &options).unwrap())
    });
    let tolerant = TimingOptions {
        polyline_tolerance_rad: Some(0.02),
        ..TimingOptions::default()
    };
    c.bench_function("time_optimal random 10 waypoints, polyline 0.02 rad", |b| {
        b.iter(|| time_optimal(black_box(&random), &limits, &tolerant).unwrap())
    });
    // The jerk-limited timing (TOPP3, default 150 grid intervals and 3 convex programmes),
    // jerk limits 5× the acceleration limits.
    let jerk: Vec<f64> = limits
        .max_acceleration_rad_s2
        .iter()
        .map(|a| 5.0 * a)
        .collect();
    let jerk_limits = limits.clone().with_max_jerk(jerk);
    let mut group = c.benchmark_group("jerk-limited");
    group.sample_size(10);
    group.bench_function("time_optimal random 10 waypoints, jerk-limited", |b| {
        b.iter(|| time_optimal(black_box(&random), &jerk_limits, &options).unwrap())
    });
    group.bench_function("time_optimal rrt-like 30 waypoints, jerk-limited", |b| {
        b.iter(|| time_optimal(black_box(&rrt), &jerk_limits, &options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
