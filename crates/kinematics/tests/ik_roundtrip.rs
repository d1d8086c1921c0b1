//! IK round trips on 10,000 random reachable poses per robot and solver: success ≥ 99.9 % from a
//! fixed seed configuration (with restarts) to 1e-9 m and 1e-9 rad, checked with an independent
//! FK evaluation of the returned joints.

mod common;

use common::*;
use m2acd_kinematics::{InverseKinematicsSolver, NewtonMp, Robot, Scr3Decoupled};

const N: usize = 10_000;
const TOL: f64 = 1e-9;

fn sweep(
    robot: &Robot,
    solver: &(dyn InverseKinematicsSolver + Sync),
    seed_q: &[f64],
    rng_seed: u64,
) -> (usize, f64, f64) {
    let targets = reachable_targets(robot, N, rng_seed);
    let chunks: Vec<_> = targets.chunks(N / 2).collect();
    let results: Vec<(usize, f64, f64)> = std::thread::scope(|s| {
        let hs: Vec<_> = chunks
            .iter()
            .map(|chunk| {
                s.spawn(move || {
                    let mut ok = 0;
                    let (mut maxp, mut maxr) = (0.0_f64, 0.0_f64);
                    for (_, t) in chunk.iter() {
                        if let Ok(sol) = solver.solve(robot, t, seed_q) {
                            assert!(
                                robot.within_limits(&sol.q),
                                "solution outside the joint limits"
                            );
                            let (p, r) = pose_distance(&robot.fk(&sol.q).unwrap(), t);
                            assert!(
                                p <= TOL && r <= TOL,
                                "reported success but FK error {p:e} m {r:e} rad"
                            );
                            maxp = maxp.max(p);
                            maxr = maxr.max(r);
                            ok += 1;
                        }
                    }
                    (ok, maxp, maxr)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    results.into_iter().fold((0, 0.0, 0.0), |a, b| {
        (a.0 + b.0, a.1.max(b.1), a.2.max(b.2))
    })
}

fn check(name: &str, (ok, maxp, maxr): (usize, f64, f64)) {
    let rate = ok as f64 / N as f64;
    eprintln!(
        "{name}: success {:.2} %, max errors {maxp:.2e} m {maxr:.2e} rad",
        100.0 * rate
    );
    assert!(rate >= 0.999, "{name}: success rate {rate}");
}

#[test]
fn scr3_decoupled_round_trip_10k() {
    let robot = Robot::scr3();
    check(
        "scr3 decoupled",
        sweep(&robot, &Scr3Decoupled::default(), &SCR3_READY, 1),
    );
}

#[test]
fn scr3_newton_mp_round_trip_10k() {
    let robot = Robot::scr3();
    check(
        "scr3 newton-mp",
        sweep(&robot, &NewtonMp::default(), &SCR3_READY, 2),
    );
}

#[test]
fn panda_newton_mp_round_trip_10k() {
    let robot = Robot::panda();
    check(
        "panda newton-mp",
        sweep(&robot, &NewtonMp::default(), &PANDA_READY, 3),
    );
}

/// The paper's `ω₀ = ½` (Step 2) solves the same targets, with more iterations than the full
/// Newton step (halving from ½ gives linear convergence near the solution, 1 quadratic);
/// `ω₀` outside (0, 1] is a typed error.
#[test]
fn newton_mp_paper_initial_step() {
    use m2acd_kinematics::{InverseKinematicsSolver, KinematicsError, NewtonMp, Robot};
    let robot = Robot::scr3();
    let full = NewtonMp::default();
    let paper = NewtonMp::paper();
    assert_eq!(paper.initial_step, 0.5);
    assert_eq!(full.initial_step, 1.0);
    let (mut it_full, mut it_paper) = (0, 0);
    for (q, t) in common::reachable_targets(&robot, 30, 11) {
        let seed: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
        let seed: Vec<f64> = seed
            .iter()
            .zip(
                robot
                    .lower_limits_rad()
                    .iter()
                    .zip(robot.upper_limits_rad()),
            )
            .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
            .collect();
        let a = full.solve(&robot, &t, &seed).unwrap();
        let b = paper.solve(&robot, &t, &seed).unwrap();
        for s in [&a, &b] {
            let (p, r) = common::pose_distance(&robot.fk(&s.q).unwrap(), &t);
            assert!(p <= 1e-9 && r <= 1e-9, "{p:e} {r:e}");
        }
        it_full += a.iterations;
        it_paper += b.iterations;
    }
    assert!(
        it_paper > it_full,
        "ω₀ = ½: {it_paper} iterations, ω₀ = 1: {it_full}"
    );
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        let s = NewtonMp::default().with_initial_step(bad);
        assert!(
            matches!(
                s.solve(&robot, &robot.fk(&[0.0; 7]).unwrap(), &[0.0; 7]),
                Err(KinematicsError::InvalidParameter(_))
            ),
            "ω₀ = {bad}"
        );
    }
}
