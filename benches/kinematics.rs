//! Criterion benchmarks of the kinematics crate: FK, Jacobian, Newton-MP full pose (Panda, SCR3)
//! and the SCR3 decoupled solver (cold from a fixed seed, and warm-started from a nearby
//! configuration as the simulator calls it every step).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use m2acd_kinematics::{InverseKinematicsSolver, NewtonMp, Robot, Scr3Decoupled};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SCR3_READY: [f64; 7] = [0.0, 0.6, 0.0, 1.2, 0.0, 0.9, 0.0];
const PANDA_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn random_q(robot: &Robot, rng: &mut ChaCha8Rng) -> Vec<f64> {
    robot
        .lower_limits_rad()
        .iter()
        .zip(robot.upper_limits_rad())
        .map(|(lo, hi)| rng.random_range(*lo..=*hi))
        .collect()
}

fn targets(robot: &Robot, n: usize, seed: u64) -> Vec<(Vec<f64>, Isometry3<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let q = random_q(robot, &mut rng);
            let t = robot.fk(&q).unwrap();
            (q, t)
        })
        .collect()
}

fn fk_and_jacobian(c: &mut Criterion) {
    for robot in [Robot::scr3(), Robot::panda()] {
        let q = random_q(&robot, &mut ChaCha8Rng::seed_from_u64(1));
        c.bench_function(&format!("fk/{}", robot.name()), |b| {
            b.iter(|| robot.fk(black_box(&q)).unwrap())
        });
        c.bench_function(&format!("jacobian/{}", robot.name()), |b| {
            b.iter(|| robot.jacobian(black_box(&q)).unwrap())
        });
    }
}

fn ik(c: &mut Criterion) {
    let mut g = c.benchmark_group("ik");
    let cases: [(Robot, &dyn InverseKinematicsSolver, &str, &[f64]); 3] = [
        (
            Robot::panda(),
            &NewtonMp::default(),
            "newton_mp_full_pose/panda",
            &PANDA_READY,
        ),
        (
            Robot::scr3(),
            &NewtonMp::default(),
            "newton_mp_full_pose/scr3",
            &SCR3_READY,
        ),
        (
            Robot::scr3(),
            &Scr3Decoupled::default(),
            "scr3_decoupled/scr3",
            &SCR3_READY,
        ),
    ];
    for (robot, solver, name, seed) in cases {
        let ts = targets(&robot, 256, 7);
        // Cold: from the fixed ready configuration, cycling over random reachable poses.
        g.bench_function(BenchmarkId::new(name, "cold"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % ts.len();
                let _ = black_box(solver.solve(&robot, &ts[i].1, seed));
            })
        });
        // Warm: seeded 0.01 rad (per joint) from the answer, as in the simulator's step loop.
        let warm: Vec<Vec<f64>> = ts
            .iter()
            .map(|(q, _)| q.iter().map(|v| v + 0.01).collect())
            .collect();
        g.bench_function(BenchmarkId::new(name, "warm"), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % ts.len();
                let _ = black_box(solver.solve(&robot, &ts[i].1, &warm[i]));
            })
        });
    }
    g.finish();
}

criterion_group!(benches, fk_and_jacobian, ik);
criterion_main!(benches);
