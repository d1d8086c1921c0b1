//! Bad input gives a clear typed error, never a panic or NaN.

mod common;

use common::*;
use m2acd_kinematics::{InverseKinematicsSolver, KinematicsError, NewtonMp, Robot, Scr3Decoupled};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

#[test]
fn unreachable_target_reports_the_best_attempt() {
    let robot = Robot::scr3();
    let far = Isometry3::from_parts(Translation3::new(2.0, 0.0, 0.5), UnitQuaternion::identity());
    for solver in [
        &Scr3Decoupled::default() as &dyn InverseKinematicsSolver,
        &NewtonMp::default().with_max_restarts(5),
    ] {
        match solver.solve(&robot, &far, &SCR3_READY) {
            Err(KinematicsError::Unreachable { best }) => {
                assert!(best.position_error_m.is_finite() && best.position_error_m > 1.0);
                assert!(best.rotation_error_rad.is_finite());
                assert!(best.q.iter().all(|v| v.is_finite()));
                assert!(robot.within_limits(&best.q));
                assert!(best.iterations > 0);
            }
            other => panic!("expected Unreachable, got {other:?}"),
        }
    }
    let msg = Scr3Decoupled::default()
        .solve(&robot, &far, &SCR3_READY)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("unreachable"), "{msg}");
}

#[test]
fn non_finite_inputs() {
    let robot = Robot::panda();
    let mut q = PANDA_READY.to_vec();
    q[2] = f64::NAN;
    assert!(matches!(
        robot.fk(&q),
        Err(KinematicsError::NonFinite { .. })
    ));
    assert!(matches!(
        robot.jacobian(&q),
        Err(KinematicsError::NonFinite { .. })
    ));
    assert!(matches!(
        robot.link_poses(&q),
        Err(KinematicsError::NonFinite { .. })
    ));
    let target = robot.fk(&PANDA_READY).unwrap();
    assert!(matches!(
        NewtonMp::default().solve(&robot, &target, &q),
        Err(KinematicsError::NonFinite { .. })
    ));
    let bad = Isometry3::from_parts(
        Translation3::new(f64::INFINITY, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        NewtonMp::default().solve(&robot, &bad, &PANDA_READY),
        Err(KinematicsError::NonFinite { .. })
    ));
    let scr3 = Robot::scr3();
    let bad = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        Scr3Decoupled::default().solve(&scr3, &bad, &SCR3_READY),
        Err(KinematicsError::NonFinite { .. })
    ));
}

#[test]
fn wrong_length_q() {
    let robot = Robot::scr3();
    let err = robot.fk(&[0.0; 6]).unwrap_err();
    assert!(matches!(
        err,
        KinematicsError::WrongDof {
            expected: 7,
            got: 6
        }
    ));
    assert!(err.to_string().contains("expected 7, got 6"));
    assert!(matches!(
        robot.jacobian(&[0.0; 8]),
        Err(KinematicsError::WrongDof { .. })
    ));
    let target = robot.fk(&SCR3_READY).unwrap();
    assert!(matches!(
        Scr3Decoupled::default().solve(&robot, &target, &[0.0; 3]),
        Err(KinematicsError::WrongDof { .. })
    ));
    assert!(matches!(
        NewtonMp::default().solve(&robot, &target, &[]),
        Err(KinematicsError::WrongDof { .. })
    ));
}

#[test]
fn malformed_urdf_and_missing_links() {
    assert!(matches!(
        Robot::from_urdf_str("<robot name='x'><link", "a", "b"),
        Err(KinematicsError::InvalidUrdf(_))
    ));
    assert!(matches!(
        Robot::from_urdf_str("not xml at all", "a", "b"),
        Err(KinematicsError::InvalidUrdf(_))
    ));
    let xml = m2acd_kinematics::SCR3_URDF;
    match Robot::from_urdf_str(xml, "base_link", "gripper") {
        Err(KinematicsError::MissingLink(name)) => assert_eq!(name, "gripper"),
        other => panic!("expected MissingLink, got {other:?}"),
    }
    assert!(matches!(
        Robot::from_urdf_str(xml, "nope", "tcp"),
        Err(KinematicsError::MissingLink(_))
    ));
    // Tip above base.
    assert!(matches!(
        Robot::from_urdf_str(xml, "tcp", "base_link"),
        Err(KinematicsError::InvalidUrdf(_))
    ));
    // A floating joint is not a serial-chain joint.
    let floating = r#"<robot name="f"><link name="a"/><link name="b"/>
      <joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#;
    assert!(matches!(
        Robot::from_urdf_str(floating, "a", "b"),
        Err(KinematicsError::InvalidUrdf(_))
    ));
    let zero_axis = r#"<robot name="z"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    assert!(matches!(
        Robot::from_urdf_str(zero_axis, "a", "b"),
        Err(KinematicsError::InvalidUrdf(_))
    ));
    // No `<limit>`: urdf-rs reads [0, 0], a joint that cannot move; the error says so.
    let no_limit = r#"<robot name="z"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      </joint></robot>"#;
    match Robot::from_urdf_str(no_limit, "a", "b") {
        Err(KinematicsError::InvalidUrdf(m)) => assert!(m.contains("cannot move"), "{m}"),
        other => panic!("{other:?}"),
    }
    let bad_limits = r#"<robot name="z"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="1" upper="-1" effort="1" velocity="1"/></joint></robot>"#;
    assert!(matches!(
        Robot::from_urdf_str(bad_limits, "a", "b"),
        Err(KinematicsError::InvalidUrdf(_))
    ));
    assert!(matches!(
        Robot::from_urdf_file("/nonexistent/robot.urdf", "a", "b"),
        Err(KinematicsError::Io { .. })
    ));
}

#[test]
fn embedded_models_load_from_file_too() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    let a = Robot::from_urdf_file(dir.join("scr3.urdf"), "base_link", "tcp").unwrap();
    assert_eq!(
        a.fk(&SCR3_READY).unwrap(),
        Robot::scr3().fk(&SCR3_READY).unwrap()
    );
    let p = Robot::from_urdf_file(dir.join("panda.urdf"), "panda_link0", "panda_link8").unwrap();
    assert_eq!(p.name(), "panda");
    assert_eq!(p.dof(), 7);
}

#[test]
fn decoupled_solver_refuses_a_non_srs_chain() {
    let robot = Robot::panda();
    let target = robot.fk(&PANDA_READY).unwrap();
    assert!(matches!(
        Scr3Decoupled::default().solve(&robot, &target, &PANDA_READY),
        Err(KinematicsError::NotScr3(_))
    ));
    // A 6-joint sub-chain of SCR3.
    let six = Robot::from_urdf_str(m2acd_kinematics::SCR3_URDF, "base_link", "link6").unwrap();
    let t = six.fk(&[0.0; 6]).unwrap();
    assert!(matches!(
        Scr3Decoupled::default().solve(&six, &t, &[0.0; 6]),
        Err(KinematicsError::NotScr3(_))
    ));
}

#[test]
fn invalid_solver_parameters() {
    let robot = Robot::scr3();
    let target = robot.fk(&SCR3_READY).unwrap();
    let bad = NewtonMp::default().with_tolerances(0.0, 1e-9);
    assert!(matches!(
        bad.solve(&robot, &target, &SCR3_READY),
        Err(KinematicsError::InvalidParameter(_))
    ));
    let bad = Scr3Decoupled {
        null_space_gain: f64::NAN,
        ..Scr3Decoupled::default()
    };
    assert!(matches!(
        bad.solve(&robot, &target, &SCR3_READY),
        Err(KinematicsError::InvalidParameter(_))
    ));
}

#[test]
fn singular_seed_does_not_produce_nan() {
    // q = 0 is singular for SCR3 (arm straight up); Newton-MP must damp, not divide by zero.
    let robot = Robot::scr3();
    let target = robot.fk(&SCR3_READY).unwrap();
    for solver in [
        &Scr3Decoupled::default() as &dyn InverseKinematicsSolver,
        &NewtonMp::default(),
    ] {
        let sol = solver.solve(&robot, &target, &[0.0; 7]).unwrap();
        assert!(sol.q.iter().all(|v| v.is_finite()));
        assert!(sol.position_error_m <= 1e-9);
    }
}
