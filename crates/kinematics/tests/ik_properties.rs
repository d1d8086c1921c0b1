//! Property tests (proptest, fixed RNG seed): FK(IK(FK(q))) = FK(q) for both solvers, J·J⁺·J = J;
//! plus the paper's Fig. 10 poses and determinism.

mod common;

use common::*;
use m2acd_kinematics::ik::pseudo_inverse;
use m2acd_kinematics::{InverseKinematicsSolver, NewtonMp, Robot, Scr3Decoupled};
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config() -> Config {
    Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(0x5c3),
        failure_persistence: None,
        ..Config::default()
    }
}

fn q_strategy(robot: &Robot) -> impl Strategy<Value = Vec<f64>> {
    let ranges: Vec<_> = robot
        .lower_limits_rad()
        .iter()
        .zip(robot.upper_limits_rad())
        .map(|(lo, hi)| *lo..=*hi)
        .collect();
    ranges
}

fn assert_round_trip(robot: &Robot, solver: &dyn InverseKinematicsSolver, q: &[f64], seed: &[f64]) {
    let target = robot.fk(q).unwrap();
    let sol = solver
        .solve(robot, &target, seed)
        .expect("solvable: the target is FK(q)");
    let (p, r) = pose_distance(&robot.fk(&sol.q).unwrap(), &target);
    assert!(
        p <= 1e-9 && r <= 1e-9,
        "FK(IK(FK(q))) off by {p:e} m, {r:e} rad"
    );
    assert!((p - sol.position_error_m).abs() < 1e-15);
    assert!(robot.within_limits(&sol.q));
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn scr3_decoupled_round_trip(q in q_strategy(&Robot::scr3())) {
        assert_round_trip(&Robot::scr3(), &Scr3Decoupled::default(), &q, &SCR3_READY);
    }

    #[test]
    fn scr3_newton_mp_round_trip(q in q_strategy(&Robot::scr3())) {
        assert_round_trip(&Robot::scr3(), &NewtonMp::default(), &q, &SCR3_READY);
    }

    /// Warm start (seed within ±0.2 rad of the answer), as in the simulator and along paths.
    #[test]
    fn panda_newton_mp_round_trip(q in q_strategy(&Robot::panda()), dq in prop::collection::vec(-0.2f64..0.2, 7)) {
        let robot = Robot::panda();
        let seed: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        assert_round_trip(&robot, &NewtonMp::default(), &q, &seed);
    }

    #[test]
    fn position_only_reaches_the_point(q in q_strategy(&Robot::panda())) {
        let robot = Robot::panda();
        let target = robot.fk(&q).unwrap();
        let sol = NewtonMp::default().with_position_only(true).solve(&robot, &target, &PANDA_READY).unwrap();
        let p = (robot.fk(&sol.q).unwrap().translation.vector - target.translation.vector).norm();
        prop_assert!(p <= 1e-9);
    }

    #[test]
    fn pseudo_inverse_identity(q in q_strategy(&Robot::scr3()), rows in prop::sample::select(vec![3usize, 6])) {
        for robot in [Robot::scr3(), Robot::panda()] {
            let j6 = robot.jacobian(&q).unwrap();
            let j = DMatrix::from_fn(rows, 7, |r, c| j6[(r, c)]);
            let jp = pseudo_inverse(&j, 1e-12).unwrap();
            let err = (&j * &jp * &j - &j).abs().max();
            prop_assert!(err < 1e-10, "J J+ J - J = {err:e}");
        }
    }
}

#[test]
fn pseudo_inverse_of_rank_deficient_jacobian() {
    // SCR3 straight up (q = 0) is singular: J2, J4, J6 are parallel and J1, J3, J5, J7 coincide.
    let robot = Robot::scr3();
    let j6 = robot.jacobian(&[0.0; 7]).unwrap();
    let j = DMatrix::from_fn(6, 7, |r, c| j6[(r, c)]);
    assert!(j.rank(1e-9) < 6);
    let jp = pseudo_inverse(&j, 1e-10).unwrap();
    assert!((&j * &jp * &j - &j).abs().max() < 1e-10);
    assert!((&jp * &j * &jp - &jp).abs().max() < 1e-8);
}

/// Tool pointing down (tcp z = −z of base) at a position, as a half turn about `axis`
/// (`x` or `y`: both common forms).
fn tool_down(x: f64, y: f64, z: f64, axis: nalgebra::Unit<Vector3<f64>>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&axis, std::f64::consts::PI),
    )
}

#[test]
fn fig10_poses_are_reachable_tool_down() {
    let robot = Robot::scr3();
    for (x, y, z) in [(0.5448, 0.0229, 0.4706), (0.6470, 0.0266, 0.0408)] {
        for axis in [Vector3::x_axis(), Vector3::y_axis()] {
            let target = tool_down(x, y, z, axis);
            for solver in [
                &Scr3Decoupled::default() as &dyn InverseKinematicsSolver,
                &NewtonMp::default(),
            ] {
                let sol = solver.solve(&robot, &target, &SCR3_READY).unwrap();
                let t = robot.fk(&sol.q).unwrap();
                assert!(pose_distance(&t, &target).0 < 1e-9);
                assert!(
                    (t.rotation * Vector3::z() + Vector3::z()).norm() < 1e-9,
                    "tool points down"
                );
            }
        }
    }
}

#[test]
fn decoupled_warm_start_stays_near_the_seed() {
    let robot = Robot::scr3();
    let q = [0.2, 0.7, -0.3, 1.1, 0.4, 0.8, -0.5];
    let target = robot.fk(&q).unwrap();
    let sol = Scr3Decoupled::default().solve(&robot, &target, &q).unwrap();
    assert_eq!(sol.restarts, 0);
    let d: f64 = sol
        .q
        .iter()
        .zip(&q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-6, "solution drifted {d} rad from an exact seed");
}

#[test]
fn solvers_are_deterministic() {
    let robot = Robot::panda();
    let targets = reachable_targets(&robot, 50, 99);
    for (_, t) in &targets {
        let a = NewtonMp::default().solve(&robot, t, &PANDA_READY);
        let b = NewtonMp::default().solve(&robot, t, &PANDA_READY);
        match (a, b) {
            (Ok(a), Ok(b)) => {
                assert_eq!(
                    a.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    b.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                );
                assert_eq!((a.iterations, a.restarts), (b.iterations, b.restarts));
            }
            (a, b) => assert_eq!(a.is_ok(), b.is_ok()),
        }
    }
    let robot = Robot::scr3();
    for (_, t) in reachable_targets(&robot, 50, 98) {
        let a = Scr3Decoupled::default()
            .solve(&robot, &t, &SCR3_READY)
            .unwrap();
        let b = Scr3Decoupled::default()
            .solve(&robot, &t, &SCR3_READY)
            .unwrap();
        assert_eq!(
            a.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}
