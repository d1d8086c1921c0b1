//! The paper's "teaching reproduction" task (Table 2), solved by `ik_path` with `Scr3Decoupled`:
//! taught joint motions reproduced from their poses (compared with the taught joints), and
//! random straight lines of 0.1–0.5 m anywhere in the box around the robot, tool pointing down,
//! sampled every 1 mm: the feasible share is reported; every solved line is within 1e-9 m /
//! 1e-9 rad at each point with no joint moving more than 0.01 rad between adjacent points.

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

/// The comfortable region: inside the table-top box and reachable with the tool down: the wrist centre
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

/// A random straight line of 0.1–0.5 m with both ends anywhere in the table-top box around the
/// robot (|x|, |y| <= 0.75 m, 0 <= z <= 0.9 m; the SCR3 reaches ≈ 0.9 m from the shoulder), tool
/// down with a random yaw, as poses every 1 mm. No reachability filter: the test reports which
/// share is feasible. Returns the poses and whether the line lies in the comfortable region.
fn random_line(rng: &mut ChaCha8Rng, comfortable_only: bool) -> (Vec<Isometry3<f64>>, bool) {
    loop {
        let a = Vector3::new(
            rng.random_range(-0.75..0.75),
            rng.random_range(-0.75..0.75),
            rng.random_range(0.0..0.9),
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
        if !(-0.75..=0.75).contains(&b.x)
            || !(-0.75..=0.75).contains(&b.y)
            || !(0.0..=0.9).contains(&b.z)
        {
            continue;
        }
        let comfortable = (0..=20).all(|k| in_workspace(&(a + (b - a) * (k as f64 / 20.0))));
        if comfortable_only && !comfortable {
            continue;
        }
        let yaw = rng.random_range(-0.5..0.5);
        let steps = (len / 1e-3).ceil() as usize;
        let poses = (0..=steps)
            .map(|k| tool_down(a + (b - a) * (k as f64 / steps as f64), yaw))
            .collect();
        return (poses, comfortable);
    }
}

fn check_path(robot: &Robot, poses: &[Isometry3<f64>], qs: &[Vec<f64>]) {
    assert_eq!(qs.len(), poses.len());
    for (k, (q, t)) in qs.iter().zip(poses).enumerate() {
        let (p, r) = pose_distance(&robot.fk(q).unwrap(), t);
        assert!(p <= 1e-9 && r <= 1e-9, "point {k}: {p:e} m {r:e} rad");
        assert!(
            robot.within_limits(q),
            "point {k} outside the limits: {q:?}"
        );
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

/// Lines over the whole workspace: every solved line is exact and continuous, every failure is
/// a typed path error, every line in the comfortable region is feasible, and the feasible share
/// of the whole box is reported (and must be neither 0 nor 1: the sampler covers both).
#[test]
fn lines_over_the_whole_workspace() {
    let robot = Robot::scr3();
    let solver = Scr3Decoupled::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    // 100 lines anywhere in the box, then 20 drawn inside the comfortable region (uniform lines
    // rarely lie in it entirely: 0 of 120 did)
    let lines: Vec<_> = (0..120).map(|i| random_line(&mut rng, i >= 100)).collect();
    let outcomes: Vec<(bool, bool)> = std::thread::scope(|s| {
        let handles: Vec<_> = lines
            .chunks(60)
            .map(|half| {
                let (robot, solver) = (&robot, &solver);
                s.spawn(move || {
                    half.iter()
                        .map(|(poses, comfortable)| {
                            let Ok(start) = solver.solve(robot, &poses[0], &SCR3_READY) else {
                                return (false, *comfortable);
                            };
                            match ik_path(solver, robot, poses, &start.q, 0.01) {
                                Ok(qs) => {
                                    check_path(robot, poses, &qs);
                                    (true, *comfortable)
                                }
                                Err(
                                    KinematicsError::PathJump { .. }
                                    | KinematicsError::PathPointUnreachable { .. },
                                ) => (false, *comfortable),
                                Err(e) => panic!("untyped path failure: {e}"),
                            }
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let feasible = outcomes.iter().filter(|o| o.0).count();
    let comfortable: Vec<_> = outcomes.iter().filter(|o| o.1).collect();
    eprintln!(
        "teaching lines: {feasible}/{} feasible over the whole box, {}/{} in the comfortable region",
        outcomes.len(),
        comfortable.iter().filter(|o| o.0).count(),
        comfortable.len()
    );
    assert!(
        comfortable.len() >= 5,
        "too few comfortable lines to test the region"
    );
    assert!(comfortable.iter().all(|o| o.0), "a comfortable line failed");
    assert!(
        feasible > 0 && feasible < outcomes.len(),
        "{feasible}/{}",
        outcomes.len()
    );
}

/// Teaching reproduction as the paper's Table 2 means it: joints are *taught* (recorded while the
/// arm moves through the workspace, here linear joint-space motions from random configurations
/// with any tool orientation), their poses `FK(q_taught)` are the path, and `ik_path` seeded with
/// the first taught joints must reproduce the poses exactly, stay on the taught branch (same
/// sign of the elbow θ4 and wrist θ6 at every point) and stay near the taught joints. The SCR3 is
/// redundant (7 joints for 6 DoF) and the solver resolves the redundancy towards its previous
/// solution, so the taught joints are not reproduced exactly; the largest deviation is reported.
#[test]
fn taught_joints_are_reproduced() {
    let robot = Robot::scr3();
    let solver = Scr3Decoupled::default();
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst = 0.0_f64;
    let mut tested = 0;
    while tested < 40 {
        // away from the limits and from θ4 = 0 / θ6 = 0 (where the branch is undefined)
        let qa: Vec<f64> = (0..7)
            .map(|j| {
                let m = 0.15 * (hi[j] - lo[j]);
                rng.random_range(lo[j] + m..hi[j] - m)
            })
            .collect();
        let qb: Vec<f64> = (0..7)
            .map(|j| {
                let m = 0.15 * (hi[j] - lo[j]);
                (qa[j] + rng.random_range(-0.3..0.3)).clamp(lo[j] + m, hi[j] - m)
            })
            .collect();
        if [3, 5]
            .iter()
            .any(|&j| qa[j].abs().min(qb[j].abs()) < 0.3 || qa[j] * qb[j] < 0.0)
        {
            continue;
        }
        tested += 1;
        let span = qa
            .iter()
            .zip(&qb)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let n = (span / 0.002).ceil() as usize;
        let taught: Vec<Vec<f64>> = (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                qa.iter().zip(&qb).map(|(a, b)| a + t * (b - a)).collect()
            })
            .collect();
        let poses: Vec<_> = taught.iter().map(|q| robot.fk(q).unwrap()).collect();
        let qs = ik_path(&solver, &robot, &poses, &taught[0], 0.01)
            .unwrap_or_else(|e| panic!("taught motion {tested} not reproduced: {e}"));
        check_path(&robot, &poses, &qs);
        for (k, (q, t)) in qs.iter().zip(&taught).enumerate() {
            for j in [3, 5] {
                assert!(
                    q[j] * t[j] > 0.0,
                    "motion {tested} point {k}: joint {} changed branch",
                    j + 1
                );
            }
            let dev = q
                .iter()
                .zip(t)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            worst = worst.max(dev);
        }
        let first = qs[0]
            .iter()
            .zip(&taught[0])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            first < 1e-9,
            "the taught start is itself a solution, got {first}"
        );
    }
    eprintln!("taught joints: largest deviation of the reproduction {worst:.4} rad");
    assert!(
        worst < 0.5,
        "reproduction drifted {worst} rad from the taught joints"
    );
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
