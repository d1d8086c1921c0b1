//! Goals given as a tip pose: collision-free IK solutions from several seeds.
//!
//! The seeds, in order: the start configuration, the robot's neutral configuration, then
//! configurations drawn uniformly within the joint limits from a seeded stream. Each seed gets
//! one Newton attempt of the solver [`SolverKind::Auto`] picks for the robot (no random restarts
//! of its own, so the stream above is the only randomness). A continuous joint's value (no
//! limits) is unwound to within `π` of its start value, the same pose by a shorter turn
//! (`unwind_continuous`). A solution is kept when it is within the joint limits,
//! collision-free, and more than `1e-3` rad from every kept one.

use m2acd_kinematics::{build_solver, IkOptions, KinematicsError, SolverKind};
use m2acd_scene::{CollisionModel, CollisionWorkspace, Proximity};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::simplify::dist;
use super::MotionError;

/// How a pose goal is turned into goal configurations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalOptions {
    /// IK seeds tried at most (default 32).
    pub ik_seeds: usize,
    /// Distinct collision-free solutions kept as roots of the goal tree (default 4).
    pub max_solutions: usize,
    /// Match the position only (orientation free).
    pub position_only: bool,
}

impl Default for GoalOptions {
    fn default() -> Self {
        Self {
            ik_seeds: 32,
            max_solutions: 4,
            position_only: false,
        }
    }
}

/// The collision-free IK solutions of `target` (`base → tip`), nearest to `start` first.
pub(crate) fn ik_goals(
    model: &CollisionModel,
    ws: &mut CollisionWorkspace,
    target: &Isometry3<f64>,
    start: &[f64],
    options: &GoalOptions,
    seed: u64,
) -> Result<Vec<Vec<f64>>, MotionError> {
    if options.ik_seeds == 0 || options.max_solutions == 0 {
        return Err(MotionError::InvalidInput(
            "ik_seeds and max_solutions must be >= 1".into(),
        ));
    }
    let robot = model.robot();
    let ik = IkOptions {
        max_restarts: Some(0),
        position_only: options.position_only,
        ..IkOptions::default()
    };
    let (_, solver) = build_solver(SolverKind::Auto, robot, &ik)
        .map_err(|e| MotionError::InvalidInput(format!("IK: {e}")))?;
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut kept: Vec<Vec<f64>> = Vec::new();
    // The least-colliding IK solution, for the error when every solution collides.
    let mut colliding: Option<Proximity> = None;
    let mut best_error: Option<(f64, f64)> = None;
    let mut seed_q = vec![0.0; robot.dof()];
    for s in 0..options.ik_seeds {
        match s {
            0 => seed_q.copy_from_slice(start),
            1 => seed_q.copy_from_slice(&robot.neutral_q()),
            _ => {
                for (i, v) in seed_q.iter_mut().enumerate() {
                    let (l, h) = if lo[i].is_finite() && hi[i].is_finite() {
                        (lo[i], hi[i])
                    } else {
                        (-std::f64::consts::PI, std::f64::consts::PI)
                    };
                    *v = rng.random_range(l..=h);
                }
            }
        }
        let mut sol = match solver.solve(robot, target, &seed_q) {
            Ok(sol) => sol,
            Err(KinematicsError::Unreachable { best }) => {
                let e = (best.position_error_m, best.rotation_error_rad);
                if best_error.is_none_or(|b| e.0 < b.0) {
                    best_error = Some(e);
                }
                continue;
            }
            Err(e) => return Err(MotionError::InvalidInput(format!("goal pose: {e}"))),
        };
        unwind_continuous(robot, start, &mut sol.q);
        if !robot.within_limits(&sol.q) || kept.iter().any(|k| dist(k, &sol.q) <= 1e-3) {
            continue;
        }
        if model.is_valid(ws, &sol.q)? {
            kept.push(sol.q);
            if kept.len() >= options.max_solutions {
                break;
            }
        } else {
            let p = model.min_distance(ws, &sol.q)?;
            if colliding
                .as_ref()
                .is_none_or(|c| p.distance_m > c.distance_m)
            {
                colliding = Some(p);
            }
        }
    }
    if kept.is_empty() {
        return Err(match colliding {
            Some(p) => MotionError::GoalInCollision(p),
            None => {
                let (position_error_m, rotation_error_rad) =
                    best_error.unwrap_or((f64::INFINITY, f64::INFINITY));
                MotionError::GoalUnreachable {
                    position_error_m,
                    rotation_error_rad,
                }
            }
        });
    }
    kept.sort_by(|a, b| dist(a, start).total_cmp(&dist(b, start)));
    Ok(kept)
}

/// Moves each continuous joint's value of `q` (a joint without limits, whose pose repeats
/// every `2π`) by a multiple of `2π` to within `π` of its value in `start`: `q_j → start_j +
/// wrap(q_j − start_j)`, `wrap` into `[−π, π)`. The tip pose is the same up to rounding, and
/// the joint turns at most half a turn to get there instead of however many turns the IK
/// solution happened to land on.
pub(crate) fn unwind_continuous(robot: &m2acd_kinematics::Robot, start: &[f64], q: &mut [f64]) {
    use std::f64::consts::{PI, TAU};
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    for j in 0..q.len().min(start.len()) {
        if lo[j] == f64::NEG_INFINITY && hi[j] == f64::INFINITY {
            q[j] = start[j] + (q[j] - start[j] + PI).rem_euclid(TAU) - PI;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use m2acd_kinematics::Robot;
    use m2acd_scene::{CollisionOptions, Scene};

    /// The Panda with its last joint continuous.
    fn panda_continuous_wrist() -> Robot {
        let urdf = m2acd_kinematics::PANDA_URDF.replace(
            r#"<joint name="panda_joint7" type="revolute">"#,
            r#"<joint name="panda_joint7" type="continuous">"#,
        );
        assert_ne!(urdf, m2acd_kinematics::PANDA_URDF);
        Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap()
    }

    /// Every goal of a pose with a continuous wrist, started 10 rad round (a few turns), lies
    /// within half a turn of the start on that joint, and reaches the pose (FK against the
    /// target); the revolute joints are untouched by the unwinding.
    #[test]
    fn continuous_joints_of_ik_goals_are_unwound_towards_the_start() {
        let robot = panda_continuous_wrist();
        assert!(robot.lower_limits_rad()[6].is_infinite());
        let model =
            CollisionModel::new(&robot, &Scene::new(), &CollisionOptions::default()).unwrap();
        let mut ws = model.workspace();
        let mut start = robot.neutral_q();
        start[6] = 10.0;
        let mut target_q = robot.neutral_q();
        target_q[0] = 0.4;
        target_q[6] = -2.5;
        let target = robot.fk(&target_q).unwrap();
        let goals = ik_goals(&model, &mut ws, &target, &start, &GoalOptions::default(), 0).unwrap();
        assert!(goals.len() >= 2, "{} goals", goals.len());
        for g in &goals {
            assert!(
                (g[6] - start[6]).abs() <= std::f64::consts::PI + 1e-12,
                "joint 7 at {} from a start at 10",
                g[6]
            );
            let reached = robot.fk(g).unwrap();
            assert!((reached.translation.vector - target.translation.vector).norm() < 1e-6);
            assert!(reached.rotation.angle_to(&target.rotation) < 1e-6);
        }
        let mut q = vec![0.1, 0.2, 0.3, -1.0, 0.5, 1.0, 7.0];
        unwind_continuous(&robot, &[0.0; 7], &mut q);
        assert_eq!(&q[..6], &[0.1, 0.2, 0.3, -1.0, 0.5, 1.0]);
        assert!((q[6] - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
