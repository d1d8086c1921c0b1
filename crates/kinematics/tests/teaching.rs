//! The paper's "teaching reproduction" task (Table 2): 100 random straight lines of 0.1–0.5 m in
//! the SCR3 workspace, tool pointing down, sampled every 1 mm and solved by `ik_path` with
//! `Scr3Decoupled`: all solved, every point within 1e-9 m / 1e-9 rad, no joint moving more than
//! 0.01 rad between adjacent points, and a second solve reproduces the joints bit for bit.

mod common;

use common::*;
use m2acd_kinematics::{
    ik_path, InverseKinematicsSolver, KinematicsError, NewtonMp, Robot, Scr3Decoupled,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Tool down (tcp z = −z of base), turned by `yaw_rad` about the base z axis: `Rz(yaw) Ry(π)`.
/// (`Ry(π)` rather than `Rx(π)`: reaching forward with J1 = 0 it needs θ7 ≈ 0, where `Rx(π)`
/// needs θ7 ≈ ±π, at the ±175° limit.)
fn tool_down(p: Vector3<f64>, yaw_rad: f64) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
    Isometry3::from_parts(Translation3::from(p), r)
}

/// Inside the table-top box and comfortably reachable with the tool down: the wrist centre
/// (0.18 m above the TCP) between 0.42 m and 0.65 m from the shoulder (reach 0.72 m; the ±120°
/// elbow limit keeps it beyond 2·0.36·cos 60° = 0.36 m). These are
/// convex conditions on the ends of a segment except the inner bound, so the line is checked
/// point by point.
fn in_workspace(p: &Vector3<f64>) -> bool {
    let w = p + Vector3::new(0.0, 0.0, 0.18);
    let r = (w - Vector3::new(0.0, 0.0, 0.30)).norm();
    (0.30..=0.65).contains(&p.x)
        && (-0.30..=0.30).contains(&p.y)
        && (0.05..=0.50).contains(&p.z)
        && (0.42..=0.65).contains(&r)
}

/// A random straight line inside the box, as poses every 1 mm (both ends included).
fn random_line(rng: &mut ChaCha8Rng) -> Vec<Isometry3<f64>> {
    loop {
        let a = Vector3::new(
            rng.random_range(0.30..0.65),
            rng.random_range(-0.30..0.30),
            rng.random_range(0.05..0.50),
        );
        let dir = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if dir.norm() < 0.1 {
            continue;
        }
        let len = rng.random_range(0.1..0.5);
        let b = a + dir.normalize() * len;
        if !(0..=20).all(|k| in_workspace(&(a + (b - a) * (k as f64 / 20.0)))) {
            continue;
        }
        let yaw = rng.random_range(-0.5..0.5);
        let steps = (len / 1e-3).ceil() as usize;
        return (0..=steps)
            .map(|k| tool_down(a + (b - a) * (k as f64 / steps as f64), yaw))
            .collect();
    }
}

fn check_path(robot: &Robot, poses: &[Isometry3<f64>], qs: &[Vec<f64>]) {
    assert_eq!(qs.len(), poses.len());
    for (k, (q, t)) in qs.iter().zip(poses).enumerate() {
        let (p, r) = pose_distance(&robot.fk(q).unwrap(), t);
        assert!(p <= 1e-9 && r <= 1e-9, "point {k}: {p:e} m {r:e} rad");
        if k > 0 {
            let jump = q
                .iter()
                .zip(&qs[k - 1])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(jump <= 0.01, "point {k}: joint jump {jump}");
        }
    }
}

#[test]
fn hundred_taught_lines_are_reproduced() {
    let robot = Robot::scr3();
    let solver = Scr3Decoupled::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let lines: Vec<_> = (0..100).map(|_| random_line(&mut rng)).collect();
    std::thread::scope(|s| {
        for half in lines.chunks(50) {
            let (robot, solver) = (&robot, &solver);
            s.spawn(move || {
                for poses in half {
                    let start = solver.solve(robot, &poses[0], &SCR3_READY).unwrap().q;
                    let qs = ik_path(solver, robot, poses, &start, 0.01).unwrap_or_else(|e| {
                        if let KinematicsError::PathJump { index, .. } = e {
                            let qs = ik_path(solver, robot, &poses[..index], &start, 0.01).unwrap();
                            let prev = qs.last().unwrap();
                            let r = solver.clone().with_max_restarts(0).solve(
                                robot,
                                &poses[index],
                                prev,
                            );
                            eprintln!("prev {prev:?}\n attempt0 {r:?}");
                        }
                        panic!(
                            "{e}: line {:?} → {:?}",
                            poses[0].translation,
                            poses.last().unwrap().translation
                        )
                    });
                    check_path(robot, poses, &qs);
                    let again = ik_path(solver, robot, poses, &start, 0.01).unwrap();
                    for (a, b) in qs.iter().zip(&again) {
                        for (x, y) in a.iter().zip(b) {
                            assert_eq!(
                                x.to_bits(),
                                y.to_bits(),
                                "re-solving a taught line changed the joints"
                            );
                        }
                    }
                }
            });
        }
    });
}

#[test]
fn fig10_line_with_newton_mp_and_decoupled() {
    let robot = Robot::scr3();
    let a: Vector3<f64> = Vector3::new(0.5448, 0.0229, 0.4706);
    let b = Vector3::new(0.6470, 0.0266, 0.0408);
    let steps = ((b - a).norm() / 1e-3).ceil() as usize;
    let poses: Vec<_> = (0..=steps)
        .map(|k| tool_down(a + (b - a) * (k as f64 / steps as f64), 0.0))
        .collect();
    for solver in [
        &Scr3Decoupled::default() as &dyn InverseKinematicsSolver,
        &NewtonMp::default(),
    ] {
        let start = solver.solve(&robot, &poses[0], &SCR3_READY).unwrap().q;
        let qs = ik_path(solver, &robot, &poses, &start, 0.01).unwrap();
        check_path(&robot, &poses, &qs);
    }
}

#[test]
fn a_jump_is_refused_with_its_index() {
    let robot = Robot::scr3();
    let a = Vector3::new(0.5, 0.0, 0.3);
    // Two points 5 cm apart: the joints must move far more than 0.001 rad.
    let poses = [
        tool_down(a, 0.0),
        tool_down(a + Vector3::new(0.05, 0.0, 0.0), 0.0),
    ];
    let solver = Scr3Decoupled::default();
    let start = solver.solve(&robot, &poses[0], &SCR3_READY).unwrap().q;
    match ik_path(&solver, &robot, &poses, &start, 0.001) {
        Err(KinematicsError::PathJump {
            index, jump_rad, ..
        }) => {
            assert_eq!(index, 1);
            assert!(jump_rad > 0.001);
        }
        other => panic!("expected PathJump, got {other:?}"),
    }
    assert!(matches!(
        ik_path(&solver, &robot, &poses, &start, f64::NAN),
        Err(KinematicsError::InvalidParameter(_))
    ));
    let far = [
        tool_down(a, 0.0),
        tool_down(Vector3::new(3.0, 0.0, 0.3), 0.0),
    ];
    assert!(matches!(
        ik_path(&solver, &robot, &far, &start, 0.01),
        Err(KinematicsError::PathPointUnreachable { index: 1, .. })
    ));
}
