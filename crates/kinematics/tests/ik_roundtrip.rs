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
