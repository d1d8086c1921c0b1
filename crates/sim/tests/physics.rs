//! Physics-level checks of the rapier world: motor tracking and stability.

use m2acd_kinematics::Robot;
use m2acd_sim::{MotorGains, RobotWorld, TaskConfig};

fn home() -> Vec<f64> {
    vec![0.0, 0.5, 0.0, 1.6, 0.0, std::f64::consts::PI - 2.1, 0.0]
}

/// Every joint in turn follows a 90°/s ramp (the SCR3's maximal speed) for 0.5 s from the home
/// pose; after 0.15 s of settling the TCP (FK of the simulated joints) stays within 1 mm of the
/// TCP of the commanded joints.
#[test]
fn ramp_tracking_within_1mm_at_tcp() {
    let robot = Robot::scr3();
    let cfg = TaskConfig::default();
    let omega = std::f64::consts::FRAC_PI_2;
    let dt = cfg.control_period_s / cfg.substeps() as f64;
    for joint in 0..7 {
        let mut w = RobotWorld::from_urdf(robot.urdf_xml(), 9.81, cfg.motor, 0.01, &[]).unwrap();
        w.set_dt(dt);
        let q0 = home();
        w.set_joint_positions(&q0);
        let mut q_meas = vec![0.0; 7];
        let mut worst_m: f64 = 0.0;
        let steps = (0.5 / dt).round() as usize;
        // Ramp direction chosen to stay inside the limits.
        let sign = if q0[joint] > 0.0 { -1.0 } else { 1.0 };
        for k in 1..=steps {
            let t = k as f64 * dt;
            // Motor target at the substep's midpoint, as `ReachTask` does.
            let mut q_mid = q0.clone();
            q_mid[joint] += sign * omega * (t - 0.5 * dt);
            let mut q = q0.clone();
            q[joint] += sign * omega * t;
            let mut v = vec![0.0; 7];
            v[joint] = sign * omega;
            w.set_motor_targets(&q_mid, &v);
            w.step_dynamics().unwrap();
            w.joint_positions_rad(&mut q_meas);
            assert!(q_meas.iter().all(|x| x.is_finite()));
            if t >= 0.15 {
                let err = (robot.fk(&q_meas).unwrap().translation.vector
                    - robot.fk(&q).unwrap().translation.vector)
                    .norm();
                worst_m = worst_m.max(err);
            }
        }
        assert!(
            worst_m < 1e-3,
            "joint {joint}: steady-state TCP error {worst_m} m"
        );
    }
}

/// Holding the home pose under gravity does not drift or blow up over 2 s.
#[test]
fn holding_pose_is_stable() {
    let robot = Robot::scr3();
    let mut w =
        RobotWorld::from_urdf(robot.urdf_xml(), 9.81, MotorGains::default(), 0.01, &[]).unwrap();
    w.set_dt(0.004);
    let q0 = home();
    w.set_joint_positions(&q0);
    let mut q = vec![0.0; 7];
    for _ in 0..500 {
        w.set_motor_targets(&q0, &[0.0; 7]);
        w.step_dynamics().unwrap();
    }
    w.joint_positions_rad(&mut q);
    let err = (robot.fk(&q).unwrap().translation.vector
        - robot.fk(&q0).unwrap().translation.vector)
        .norm();
    assert!(err < 1e-3, "drift {err} m");
    assert!(w.is_finite());
    assert!(!w.contacts().any(), "{:?}", w.contacts());
}
