//! The paper's Newton-MP (Newton iteration with the Moore–Penrose inverse) on any chain.

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{
    check_target, clamp_to_limits, pose_error, random_configuration, IkSolution,
    InverseKinematicsSolver,
};
use crate::error::KinematicsError;
use crate::linalg::solve_spd;
use crate::robot::Robot;

/// Newton-MP inverse kinematics (paper Eq. 2–5) for any chain, full 6-D pose or position only.
///
/// With the pose error `F(Θ) = [p_t − p(Θ); log(R_t R(Θ)ᵀ)]` (base frame) and the geometric
/// Jacobian `J(Θ) = F'(Θ)` (Eq. 3), each iteration takes the Newton step of Eq. 2 with the
/// Moore–Penrose inverse of Eq. 5 in place of `F'⁻¹` (the Jacobian is not square):
///
/// `Θ(k+1) = clamp(Θ(k) + ω · J⁺ F(Θ(k)))`, `J⁺ = Jᵀ(JJᵀ)⁻¹` (Eq. 2 and 5),
///
/// (the paper's `Θ − ω J⁺ F` with `F` signed as current − target), `clamp` keeping the joint
/// limits. Where `JJᵀ` is numerically singular (a Cholesky pivot below
/// `rank_tolerance · max diag`), the damped pseudo-inverse `Jᵀ(JJᵀ + λ²I)⁻¹` (= the SVD
/// pseudo-inverse with `σ ↦ σ/(σ² + λ²)`, `λ = damping`) is used instead (Eq. 5's
/// "not full rank" case). The step factor `ω` starts at `initial_step` (`ω₀`) and is halved
/// while `‖F‖` does not decrease (Step 4: "ω should be updated to ½ω"), at most `max_halvings`
/// times. The paper starts at `ω₀ = ½` (Step 2, [`NewtonMp::paper`]); our default is 1, the
/// full Newton step, which converges quadratically near a solution where ½ converges only
/// linearly (halving still guards the far steps).
///
/// Of Eq. 4's "complete constrained equation" we use only the first criterion, in our own
/// form: the residual must decrease from one iterate to the next (the line search above), and an
/// attempt succeeds when the position error is ≤ `position_tolerance_m` and (unless
/// `position_only`) the rotation error is ≤ `rotation_tolerance_rad` (default 1e-9, not the
/// paper's 1e-5 on `NORM(F, 3)`). Not used: the torque criterion `NORM(τ(k+1), 4) <
/// NORM(τ(k), 4) < 1e-5` (kinematics has no torques; the paper does not say which torque) and
/// `NORM(Θ(k), 4) < 1e-5` (read literally it asks the joint vector itself to vanish).
///
/// An attempt is abandoned when the line search fails, when `|ΔΘ| < step_tolerance_rad` without
/// success, or after `max_iterations`. Then a restart from a uniform random configuration within
/// the limits is tried (ChaCha8 seeded with `seed`, so every call is deterministic), up to
/// `max_restarts`. Position only: `F` and `J` keep their first three rows (the 3×n
/// translational Jacobian).
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonMp {
    /// Success threshold on `‖p_t − p‖`, m. Default `1e-9`.
    pub position_tolerance_m: f64,
    /// Success threshold on the rotation angle of `R_t Rᵀ`, rad. Default `1e-9`.
    pub rotation_tolerance_rad: f64,
    /// `δ`: an attempt whose step `|ΔΘ|` falls below this without success is abandoned, rad.
    /// Default `1e-14`.
    pub step_tolerance_rad: f64,
    /// Newton iterations per attempt (Newton converges quadratically or not at all, so a short
    /// attempt followed by a restart is cheaper than a long one). Default `20`.
    pub max_iterations: usize,
    /// Random restarts after the attempt from the seed. Default `300`.
    pub max_restarts: usize,
    /// Halvings of `ω` per iteration. Default `8`.
    pub max_halvings: usize,
    /// `ω₀`, the step factor each line search starts from, in `(0, 1]`. Default `1.0` (full
    /// Newton step); the paper's value is `0.5` ([`NewtonMp::paper`]).
    pub initial_step: f64,
    /// `λ` of the damped pseudo-inverse used near singularities. Default `1e-4`.
    pub damping: f64,
    /// Relative Cholesky pivot below which `JJᵀ` counts as rank deficient. Default `1e-12`.
    pub rank_tolerance: f64,
    /// Trust-region cap: a Newton step whose largest joint component exceeds this is scaled down
    /// to it before the line search (keeps far-from-solution steps from being wasted on the joint
    /// limits), rad. Default `1.0`.
    pub max_step_rad: f64,
    /// Solve for the position of the tip only (3×n Jacobian). Default `false`.
    pub position_only: bool,
    /// Seed of the restart generator. Default `0`.
    pub seed: u64,
}

impl Default for NewtonMp {
    fn default() -> Self {
        Self {
            position_tolerance_m: 1e-9,
            rotation_tolerance_rad: 1e-9,
            step_tolerance_rad: 1e-14,
            max_iterations: 20,
            max_restarts: 300,
            max_halvings: 8,
            initial_step: 1.0,
            damping: 1e-4,
            rank_tolerance: 1e-12,
            max_step_rad: 1.0,
            position_only: false,
            seed: 0,
        }
    }
}

impl NewtonMp {
    /// The defaults (see the field docs).
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets both success tolerances (m, rad).
    pub fn with_tolerances(mut self, position_m: f64, rotation_rad: f64) -> Self {
        self.position_tolerance_m = position_m;
        self.rotation_tolerance_rad = rotation_rad;
        self
    }
    /// Sets the iterations per attempt.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    /// Sets the number of random restarts.
    pub fn with_max_restarts(mut self, n: usize) -> Self {
        self.max_restarts = n;
        self
    }
    /// Position-only solving.
    pub fn with_position_only(mut self, on: bool) -> Self {
        self.position_only = on;
        self
    }
    /// Sets the restart seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// The paper's Newton-MP: `ω₀ = ½` (Step 2), and 100 iterations per attempt instead of 20:
    /// with `ω ≤ ½` each step removes at most half of the linearised error, so reaching 1e-9 from
    /// a 0.1 error takes ≥ 27 iterations (measured: the default 20 fails every target).
    pub fn paper() -> Self {
        Self::default()
            .with_initial_step(0.5)
            .with_max_iterations(100)
    }
    /// Sets `ω₀` (see [`NewtonMp::initial_step`]).
    pub fn with_initial_step(mut self, omega0: f64) -> Self {
        self.initial_step = omega0;
        self
    }
    /// Sets the damping `λ`.
    pub fn with_damping(mut self, damping: f64) -> Self {
        self.damping = damping;
        self
    }

    fn validate(&self) -> Result<(), KinematicsError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.position_tolerance_m) || !pos(self.rotation_tolerance_rad) {
            return Err(KinematicsError::InvalidParameter(
                "tolerances must be finite and > 0".into(),
            ));
        }
        if !(self.step_tolerance_rad.is_finite() && self.step_tolerance_rad >= 0.0) {
            return Err(KinematicsError::InvalidParameter(
                "step_tolerance_rad must be finite and ≥ 0".into(),
            ));
        }
        if !(pos(self.damping) && self.rank_tolerance.is_finite() && self.rank_tolerance >= 0.0) {
            return Err(KinematicsError::InvalidParameter(
                "damping must be > 0, rank_tolerance ≥ 0".into(),
            ));
        }
        if !pos(self.max_step_rad) {
            return Err(KinematicsError::InvalidParameter(
                "max_step_rad must be finite and > 0".into(),
            ));
        }
        if !(self.initial_step.is_finite() && self.initial_step > 0.0 && self.initial_step <= 1.0) {
            return Err(KinematicsError::InvalidParameter(format!(
                "initial_step (ω₀) must be in (0, 1], got {}",
                self.initial_step
            )));
        }
        if self.max_iterations == 0 {
            return Err(KinematicsError::InvalidParameter(
                "max_iterations must be ≥ 1".into(),
            ));
        }
        Ok(())
    }
}

/// Residual `‖F‖²` and the two reported errors.
#[inline]
fn residual(
    target: &Isometry3<f64>,
    t: &Isometry3<f64>,
    position_only: bool,
) -> (f64, f64, f64, [f64; 6]) {
    let (dp, dr) = pose_error(target, t);
    let pe = dp.norm();
    let re = dr.norm();
    let r2 = if position_only {
        pe * pe
    } else {
        pe * pe + re * re
    };
    (r2, pe, re, [dp.x, dp.y, dp.z, dr.x, dr.y, dr.z])
}

impl InverseKinematicsSolver for NewtonMp {
    fn solve(
        &self,
        robot: &Robot,
        target: &Isometry3<f64>,
        seed: &[f64],
    ) -> Result<IkSolution, KinematicsError> {
        self.validate()?;
        check_target(target)?;
        robot.check_q(seed, "seed")?;
        let n = robot.dof();
        let m = if self.position_only { 3 } else { 6 };
        // Workspace, allocated once per solve; nothing allocates inside the iteration.
        let mut q = seed.to_vec();
        let mut q_try = vec![0.0; n];
        let mut dq = vec![0.0; n];
        let mut jac = vec![0.0; 6 * n];
        let mut best = IkSolution {
            q: q.clone(),
            position_error_m: f64::INFINITY,
            rotation_error_rad: f64::INFINITY,
            iterations: 0,
            restarts: 0,
        };
        let mut best_score = f64::INFINITY;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut iterations = 0usize;
        for attempt in 0..=self.max_restarts {
            if attempt == 0 {
                clamp_to_limits(robot, &mut q);
            } else {
                random_configuration(robot, &mut rng, &mut q);
            }
            let mut t = robot.fk_jacobian_into(&q, &mut jac);
            let (mut r2, mut pe, mut re, mut e) = residual(target, &t, self.position_only);
            for _ in 0..self.max_iterations {
                let done = pe <= self.position_tolerance_m
                    && (self.position_only || re <= self.rotation_tolerance_rad);
                if done {
                    break;
                }
                iterations += 1;
                // y = (JJᵀ)⁻¹ F, ΔΘ = Jᵀ y.
                let mut a = [0.0_f64; 36];
                for r in 0..m {
                    for c in 0..=r {
                        let mut s = 0.0;
                        for k in 0..n {
                            s += jac[6 * k + r] * jac[6 * k + c];
                        }
                        a[r * 6 + c] = s;
                        a[c * 6 + r] = s;
                    }
                }
                let Some((y, _)) = solve_spd(&a, m, &e, self.rank_tolerance, self.damping) else {
                    break;
                };
                for (k, d) in dq.iter_mut().enumerate() {
                    let col = &jac[6 * k..6 * k + m];
                    *d = col.iter().zip(&y[..m]).map(|(j, y)| j * y).sum();
                }
                let dmax = dq.iter().fold(0.0_f64, |a, d| a.max(d.abs()));
                if dmax > self.max_step_rad {
                    let k = self.max_step_rad / dmax;
                    dq.iter_mut().for_each(|d| *d *= k);
                }
                // Step 4 (Eq. 4's first criterion): halve ω, from ω₀, while the residual
                // does not decrease.
                let mut omega = self.initial_step;
                let mut accepted = false;
                for _ in 0..=self.max_halvings {
                    for ((qt, qv), d) in q_try.iter_mut().zip(&q).zip(&dq) {
                        *qt = qv + omega * d;
                    }
                    clamp_to_limits(robot, &mut q_try);
                    let tt = robot.fk_unchecked(&q_try);
                    let (r2t, _, _, _) = residual(target, &tt, self.position_only);
                    if r2t < r2 {
                        accepted = true;
                        break;
                    }
                    omega *= 0.5;
                }
                if !accepted {
                    break;
                }
                let step2: f64 = q_try.iter().zip(&q).map(|(a, b)| (a - b) * (a - b)).sum();
                std::mem::swap(&mut q, &mut q_try);
                t = robot.fk_jacobian_into(&q, &mut jac);
                (r2, pe, re, e) = residual(target, &t, self.position_only);
                if step2.sqrt() < self.step_tolerance_rad
                    && !(pe <= self.position_tolerance_m
                        && (self.position_only || re <= self.rotation_tolerance_rad))
                {
                    break;
                }
            }
            let _ = r2;
            let ok = pe <= self.position_tolerance_m
                && (self.position_only || re <= self.rotation_tolerance_rad);
            let score = if self.position_only { pe } else { pe + re };
            if ok {
                return Ok(IkSolution {
                    q,
                    position_error_m: pe,
                    rotation_error_rad: re,
                    iterations,
                    restarts: attempt,
                });
            }
            if score < best_score {
                best_score = score;
                best.q.copy_from_slice(&q);
                best.position_error_m = pe;
                best.rotation_error_rad = re;
            }
            let _ = t;
        }
        best.iterations = iterations;
        best.restarts = self.max_restarts;
        Err(KinematicsError::Unreachable { best })
    }
}
