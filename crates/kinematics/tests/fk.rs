//! Forward kinematics and Jacobian against independent references: the Panda's published
//! modified-DH formulas, a hand-built product of SCR3 transforms, and central finite differences.

mod common;

use common::*;
use m2acd_kinematics::Robot;
use nalgebra::{Matrix4, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Craig's modified-DH link transform `RotX(α) TransX(a) RotZ(θ) TransZ(d)`, written out.
fn mdh(a: f64, alpha: f64, d: f64, theta: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st,
        0.0,
        a, //
        st * ca,
        ct * ca,
        -sa,
        -sa * d, //
        st * sa,
        ct * sa,
        ca,
        ca * d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

fn panda_dh(q: &[f64]) -> Matrix4<f64> {
    use std::f64::consts::FRAC_PI_2 as H;
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let al = [0.0, -H, H, H, -H, H, H];
    let mut t = Matrix4::<f64>::identity();
    for i in 0..7 {
        t *= mdh(a[i], al[i], d[i], q[i]);
    }
    t * mdh(0.0, 0.0, 0.107, 0.0)
}

fn trans_z(d: f64) -> Matrix4<f64> {
    let mut t = Matrix4::<f64>::identity();
    t[(2, 3)] = d;
    t
}
fn rot_z(q: f64) -> Matrix4<f64> {
    let (s, c) = q.sin_cos();
    Matrix4::new(
        c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    )
}
fn rot_y(q: f64) -> Matrix4<f64> {
    let (s, c) = q.sin_cos();
    Matrix4::new(
        c, 0.0, s, 0.0, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, 0.0, 0.0, 0.0, 0.0, 1.0,
    )
}

/// SCR3 from the issue's geometry: J1 (z) at the base, shoulder (J2 y, J3 z) at D1 = 0.30 m,
/// elbow J4 (y) D2 = 0.36 m further, wrist centre (J5 z, J6 y, J7 z) D3 = 0.36 m beyond, flange
/// D4 = 0.12 m, TCP D5 = 0.06 m. Joint frames sit where the URDF puts them along each axis.
fn scr3_hand(q: &[f64]) -> Matrix4<f64> {
    trans_z(0.10)
        * rot_z(q[0])
        * trans_z(0.20)
        * rot_y(q[1])
        * trans_z(0.12)
        * rot_z(q[2])
        * trans_z(0.24)
        * rot_y(q[3])
        * trans_z(0.12)
        * rot_z(q[4])
        * trans_z(0.24)
        * rot_y(q[5])
        * trans_z(0.06)
        * rot_z(q[6])
        * trans_z(0.06 + 0.06)
}

fn max_abs_diff(a: &Matrix4<f64>, b: &Matrix4<f64>) -> f64 {
    (a - b).abs().max()
}

#[test]
fn panda_fk_matches_dh_formulas() {
    let robot = Robot::panda();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..1000 {
        let q = random_q(&robot, &mut rng);
        let fk = robot.fk(&q).unwrap().to_homogeneous();
        let err = max_abs_diff(&fk, &panda_dh(&q));
        assert!(err < 1e-12, "Panda FK differs from DH by {err:e} at {q:?}");
    }
}

#[test]
fn scr3_fk_matches_hand_built_product() {
    let robot = Robot::scr3();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..1000 {
        let q = random_q(&robot, &mut rng);
        let fk = robot.fk(&q).unwrap().to_homogeneous();
        let err = max_abs_diff(&fk, &scr3_hand(&q));
        assert!(err < 1e-12, "SCR3 FK differs by {err:e} at {q:?}");
    }
}

#[test]
fn scr3_geometry_at_zero() {
    let robot = Robot::scr3();
    assert_eq!(robot.name(), "scr3");
    assert_eq!(robot.dof(), 7);
    let names: Vec<&str> = robot.link_names().iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "base_link",
            "link1",
            "link2",
            "link3",
            "link4",
            "link5",
            "link6",
            "link7",
            "flange",
            "tcp"
        ]
    );
    let poses = robot.link_poses(&[0.0; 7]).unwrap();
    let z = |name: &str| {
        poses[names.iter().position(|n| *n == name).unwrap()]
            .translation
            .z
    };
    // Shoulder (J2) at 0.30 m, elbow (J4) at 0.66 m, wrist centre (J6) at 1.02 m, flange 1.14 m,
    // TCP 1.20 m: the arm points straight up.
    for (link, expect) in [
        ("link2", 0.30),
        ("link4", 0.66),
        ("link6", 1.02),
        ("flange", 1.14),
        ("tcp", 1.20),
    ] {
        assert!(
            (z(link) - expect).abs() < 1e-12,
            "{link} at z = {}",
            z(link)
        );
    }
    let deg = std::f64::consts::PI / 180.0;
    let expect_hi = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0];
    for (i, hi) in expect_hi.iter().enumerate() {
        assert!((robot.upper_limits_rad()[i] - hi * deg).abs() < 1e-6);
        assert!((robot.lower_limits_rad()[i] + hi * deg).abs() < 1e-6);
        assert!((robot.velocity_limits_rad_s()[i] - 90.0 * deg).abs() < 1e-6);
    }
    assert_eq!(robot.joint_names()[0], "joint1");
    assert!(robot.urdf_xml().contains("<robot name=\"scr3\">"));
}

#[test]
fn link_poses_end_at_fk_and_are_consistent() {
    for robot in [Robot::scr3(), Robot::panda()] {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for _ in 0..100 {
            let q = random_q(&robot, &mut rng);
            let poses = robot.link_poses(&q).unwrap();
            assert_eq!(poses.len(), robot.link_names().len());
            assert_eq!(poses[0], nalgebra::Isometry3::identity());
            let (p, r) = pose_distance(poses.last().unwrap(), &robot.fk(&q).unwrap());
            assert!(p < 1e-12 && r < 1e-12);
        }
    }
}

#[test]
fn link_frames_match_link_poses() {
    // The shipped robots (axes ±y, ±z; origins with and without rotation) and a chain with a
    // general axis, a negative coordinate axis, a prismatic joint and fixed joints between.
    let mixed = r#"<robot name="mixed">
      <link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="e"/><link name="f"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="0.3 -0.5 0.8"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="fx" type="fixed"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.4 0" rpy="1.0 0 0.5"/></joint>
      <joint name="j2" type="prismatic"><parent link="c"/><child link="d"/>
        <origin xyz="0.2 0 0" rpy="0 0.7 0"/><axis xyz="1 1 0"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
      <joint name="j3" type="revolute"><parent link="d"/><child link="e"/>
        <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="-1 0 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j4" type="continuous"><parent link="e"/><child link="f"/>
        <origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit effort="1" velocity="1"/></joint>
    </robot>"#;
    let robots = [
        Robot::scr3(),
        Robot::panda(),
        Robot::from_urdf_str(mixed, "a", "f").unwrap(),
    ];
    for robot in robots {
        let n = robot.link_names().len();
        let mut frames = vec![[0.0; 12]; n];
        let mut poses = vec![nalgebra::Isometry3::identity(); n];
        let mut rng = ChaCha8Rng::seed_from_u64(15);
        for _ in 0..200 {
            let q: Vec<f64> = (0..robot.dof())
                .map(|i| {
                    let (lo, hi) = (robot.lower_limits_rad()[i], robot.upper_limits_rad()[i]);
                    rand::Rng::random_range(&mut rng, lo.max(-3.0)..hi.min(3.0))
                })
                .collect();
            robot.link_frames_into(&q, &mut frames).unwrap();
            robot.link_poses_into(&q, &mut poses).unwrap();
            for k in 0..n {
                let r = poses[k].rotation.to_rotation_matrix().into_inner();
                let t = poses[k].translation.vector;
                for i in 0..3 {
                    for j in 0..3 {
                        let e = (frames[k][4 * i + j] - r[(i, j)]).abs();
                        assert!(e < 1e-14, "{} link {k}", robot.name());
                    }
                    assert!((frames[k][4 * i + 3] - t[i]).abs() < 1e-14);
                }
            }
        }
        let mut short = vec![[0.0; 12]; n - 1];
        assert!(robot
            .link_frames_into(&robot.neutral_q(), &mut short)
            .is_err());
        assert!(robot.link_frames_into(&[0.0], &mut frames).is_err());
    }
}

#[test]
fn jacobian_matches_central_differences() {
    let h = 1e-6;
    for robot in [Robot::scr3(), Robot::panda()] {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        for _ in 0..200 {
            let q = random_q(&robot, &mut rng);
            let j = robot.jacobian(&q).unwrap();
            assert_eq!(j.ncols(), robot.dof());
            for i in 0..robot.dof() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += h;
                qm[i] -= h;
                let tp = robot.fk(&qp).unwrap();
                let tm = robot.fk(&qm).unwrap();
                let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let w: Vector3<f64> =
                    (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
                for r in 0..3 {
                    assert!(
                        (j[(r, i)] - v[r]).abs() < 1e-7,
                        "{} v col {i}: {} vs {}",
                        robot.name(),
                        j[(r, i)],
                        v[r]
                    );
                    assert!(
                        (j[(r + 3, i)] - w[r]).abs() < 1e-7,
                        "{} ω col {i}",
                        robot.name()
                    );
                }
            }
        }
    }
}

#[test]
fn prismatic_and_continuous_joints() {
    let xml = r#"<robot name="slider">
      <link name="a"/><link name="b"/><link name="c"/>
      <joint name="s" type="prismatic"><parent link="a"/><child link="b"/>
        <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 2"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="0.2"/></joint>
      <joint name="r" type="continuous"><parent link="b"/><child link="c"/>
        <origin xyz="0 1 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>
    </robot>"#;
    let robot = Robot::from_urdf_str(xml, "a", "c").unwrap();
    assert_eq!(robot.dof(), 2);
    assert_eq!(robot.upper_limits_rad()[1], f64::INFINITY);
    let t = robot.fk(&[0.25, 1.0]).unwrap();
    assert!((t.translation.vector - Vector3::new(1.0, 1.0, 0.25)).norm() < 1e-15);
    let j = robot.jacobian(&[0.25, 1.0]).unwrap();
    assert!((j[(2, 0)] - 1.0).abs() < 1e-15 && j[(5, 0)] == 0.0 && (j[(5, 1)] - 1.0).abs() < 1e-15);
}

#[test]
fn fk_is_deterministic() {
    let robot = Robot::scr3();
    let q = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7];
    let a = robot.fk(&q).unwrap();
    let b = Robot::scr3().fk(&q).unwrap();
    assert_eq!(
        a.to_homogeneous()
            .as_slice()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>(),
        b.to_homogeneous()
            .as_slice()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    );
}

/// `joint_axes_in_child`: turned into the base frame by each joint's child link pose, the
/// axes are the angular columns of the Jacobian (`ω = Σ zᵢ q̇ᵢ`), an independent code path.
#[test]
fn joint_axes_in_child_frames_are_the_jacobians_axes() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for robot in [Robot::scr3(), Robot::panda()] {
        let axes = robot.joint_axes_in_child();
        let child = robot.joint_child_links();
        assert_eq!(axes.len(), robot.dof());
        for _ in 0..20 {
            let q = random_q(&robot, &mut rng);
            let poses = robot.link_poses(&q).unwrap();
            let jac = robot.jacobian(&q).unwrap();
            for (i, a) in axes.iter().enumerate() {
                let a = Vector3::from(*a);
                assert!((a.norm() - 1.0).abs() < 1e-12);
                let world = poses[child[i]].rotation * a;
                let column = Vector3::new(jac[(3, i)], jac[(4, i)], jac[(5, i)]);
                assert!(
                    (world - column).norm() < 1e-12,
                    "{} joint {i}: {world:?} vs {column:?}",
                    robot.name()
                );
            }
        }
    }
}
