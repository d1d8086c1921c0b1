//! Inverse kinematics: the [`InverseKinematicsSolver`] trait, its result [`IkSolution`], the
//! solvers ([`NewtonMp`], [`Scr3Decoupled`], one file each), the one place a solver is chosen
//! ([`SolverKind`], [`IkOptions`], [`build_solver`]) and [`ik_path`].

mod newton_mp;
mod scr3_decoupled;
mod solver_kind;

pub use newton_mp::NewtonMp;
pub use scr3_decoupled::Scr3Decoupled;
pub use solver_kind::{build_solver, BoxedSolver, IkOptions, SolverKind};

use nalgebra::{DMatrix, Isometry3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::KinematicsError;
use crate::robot::Robot;

/// An IK solution with its own diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint values, rad (m for prismatic joints), within the joint limits.
    pub q: Vec<f64>,
    /// `‖p_target − p(q)‖`, m.
    pub position_error_m: f64,
    /// Angle of `R_target · R(q)ᵀ`, rad (reported for position-only solves too, where it is not
    /// minimised).
    pub rotation_error_rad: f64,
    /// Newton iterations over all attempts.
    pub iterations: usize,
    /// Random restarts used (0: solved from the seed).
    pub restarts: usize,
}

/// An inverse kinematics solver: joint values that put the chain's tip at `target`
/// (`base → tip`), starting from `seed`.
pub trait InverseKinematicsSolver {
    /// Solves for `target` from `seed` (length `robot.dof()`). Returns
    /// [`KinematicsError::Unreachable`] with the best attempt when no solution within the
    /// solver's tolerance is found.
    fn solve(
        &self,
        robot: &Robot,
        target: &Isometry3<f64>,
        seed: &[f64],
    ) -> Result<IkSolution, KinematicsError>;
}

/// The pose error `e = [p_t − p; log(R_t Rᵀ)]` in the base frame (so that `e ≈ J Δq`), as
/// `(position part, rotation part)`; `log` is the SO(3) logarithm (rotation vector).
#[inline]
pub(crate) fn pose_error(
    target: &Isometry3<f64>,
    current: &Isometry3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    (dp, dr)
}

/// Checks a target pose for NaN/∞.
pub(crate) fn check_target(target: &Isometry3<f64>) -> Result<(), KinematicsError> {
    let t = target.translation.vector;
    let r = target.rotation.coords;
    if t.iter().chain(r.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(KinematicsError::NonFinite {
            what: "target pose",
        })
    }
}

/// Clamps `q` into the joint limits in place.
#[inline]
pub(crate) fn clamp_to_limits(robot: &Robot, q: &mut [f64]) {
    for ((v, lo), hi) in q
        .iter_mut()
        .zip(robot.lower_limits_rad())
        .zip(robot.upper_limits_rad())
    {
        *v = v.clamp(*lo, *hi);
    }
}

/// Draws a uniform random configuration within the joint limits (continuous joints: `[−π, π]`).
pub(crate) fn random_configuration(robot: &Robot, rng: &mut ChaCha8Rng, out: &mut [f64]) {
    for ((v, lo), hi) in out
        .iter_mut()
        .zip(robot.lower_limits_rad())
        .zip(robot.upper_limits_rad())
    {
        let lo = if lo.is_finite() {
            *lo
        } else {
            -std::f64::consts::PI
        };
        let hi = if hi.is_finite() {
            *hi
        } else {
            std::f64::consts::PI
        };
        *v = if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        };
    }
}

/// The Moore–Penrose pseudo-inverse `J⁺` of an `m×n` matrix as the paper defines it (Eq. 3–4):
/// `J⁺ = Jᵀ(JJᵀ)⁻¹` when `J` has full row rank and is well conditioned (`m ≤ n`,
/// `σ_min > 1e-3 σ_max`), otherwise
/// the SVD pseudo-inverse `V Σ⁺ Uᵀ` with singular values below `rank_tol · σ_max` dropped.
/// Satisfies `J J⁺ J = J`.
pub fn pseudo_inverse(j: &DMatrix<f64>, rank_tol: f64) -> Result<DMatrix<f64>, KinematicsError> {
    if !j.iter().all(|v| v.is_finite()) {
        return Err(KinematicsError::NonFinite { what: "matrix" });
    }
    if !(rank_tol.is_finite() && rank_tol >= 0.0) {
        return Err(KinematicsError::InvalidParameter(format!(
            "rank_tol = {rank_tol}"
        )));
    }
    let (m, n) = j.shape();
    let svd = j.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    // Full row rank and well conditioned (σ_min > 1e-3 σ_max, so cond(JJᵀ) < 1e6 and the
    // normal-equation form is accurate to ~1e-10): the paper's Jᵀ(JJᵀ)⁻¹.
    if m <= n && m > 0 && smin > 1e-3 * smax {
        if let Some(inv) = (j * j.transpose()).try_inverse() {
            return Ok(j.transpose() * inv);
        }
    }
    svd.pseudo_inverse(rank_tol * smax)
        .map_err(|e| KinematicsError::InvalidParameter(format!("SVD pseudo-inverse: {e}")))
}

/// Solves a Cartesian path point by point — the paper's "teaching reproduction" task
/// (Table 2). Pose `i` is solved from the solution of pose `i − 1` (pose 0 from `seed`); if any
/// joint of solution `i ≥ 1` differs from solution `i − 1` by more than `max_joint_step_rad`,
/// the path is refused with [`KinematicsError::PathJump`] naming the point and joint. An
/// unsolvable point gives [`KinematicsError::PathPointUnreachable`] with its index.
/// Deterministic: the same path and seed give bit-identical joints.
pub fn ik_path(
    solver: &dyn InverseKinematicsSolver,
    robot: &Robot,
    poses: &[Isometry3<f64>],
    seed: &[f64],
    max_joint_step_rad: f64,
) -> Result<Vec<Vec<f64>>, KinematicsError> {
    if !(max_joint_step_rad.is_finite() && max_joint_step_rad > 0.0) {
        return Err(KinematicsError::InvalidParameter(format!(
            "max_joint_step_rad must be finite and positive, got {max_joint_step_rad}"
        )));
    }
    robot.check_q(seed, "seed")?;
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(poses.len());
    for (index, pose) in poses.iter().enumerate() {
        let prev = out.last().map_or(seed, |q| q.as_slice());
        let sol = match solver.solve(robot, pose, prev) {
            Ok(s) => s,
            Err(KinematicsError::Unreachable { best }) => {
                return Err(KinematicsError::PathPointUnreachable { index, best })
            }
            Err(e) => return Err(e),
        };
        if index > 0 {
            let (joint, jump_rad) = sol
                .q
                .iter()
                .zip(prev)
                .map(|(a, b)| (a - b).abs())
                .enumerate()
                .fold(
                    (0, 0.0),
                    |best, (j, d)| if d > best.1 { (j, d) } else { best },
                );
            if jump_rad > max_joint_step_rad {
                return Err(KinematicsError::PathJump {
                    index,
                    joint,
                    jump_rad,
                });
            }
        }
        out.push(sol.q);
    }
    Ok(out)
}
