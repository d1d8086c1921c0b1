//! The paper's decoupled IK for the SCR3's S-R-S layout: θ1–θ4 place the wrist centre by
//! Newton-MP on the 3×4 wrist Jacobian, θ5–θ7 orient the tool in closed form.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Matrix3, Matrix3x4, Rotation3, UnitQuaternion, Vector3, Vector4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{check_target, pose_error, IkSolution, InverseKinematicsSolver};
use crate::error::KinematicsError;
use crate::robot::{JointKind, Robot};

/// Decoupled SCR3 inverse kinematics (paper, "Kinematic solution").
///
/// Requires a 7-joint revolute chain whose joints 5, 6, 7 have axes `z`, `y`, `z` in their own
/// frames and whose joint 6 and 7 origins are pure translations along `z` (so the three axes meet
/// at the wrist centre `w`, the origin of joint 6's frame); otherwise
/// [`KinematicsError::NotScr3`]. Then `p_tcp − w = R_tcp · d` with a constant `d`, so:
///
/// 1. `w_t = p_t − R_t d`; θ1–θ4 by Newton-MP on `w(θ1..θ4)` with the 3×4 Jacobian `J_w`
///    (`J⁺ = J_wᵀ(J_w J_wᵀ)⁻¹`, damped when singular), the redundancy resolved in the null space
///    towards the seed: `ΔΘ = z + J⁺(e − J_w z)`, `z = null_space_gain · (Θ_ref − Θ)`, i.e.
///    `J⁺e + (I − J⁺J_w) z`; `ω` halved while `‖e‖` does not decrease (Eq. 5); joint limits by
///    clamping. `Θ_ref` is the seed (or, after a restart, the restart's starting point).
/// 2. θ5–θ7 from `(⁰₄T)⁻¹ · ⁰₇T`: with `A = ⁰₄T · O₅` (joint 5's frame at θ5 = 0),
///    `M = R_Aᵀ R_t R_toolᵀ = Rz(θ5) Ry(θ6) Rz(θ7)`, so `θ6 = ±atan2(√(M₀₂² + M₁₂²), M₂₂)`,
///    `θ5 = atan2(±M₁₂, ±M₀₂)`, `θ7 = atan2(±M₂₁, ∓M₂₀)`; of the two solutions (and their 2π
///    shifts) within the limits the one nearest the seed is taken. At `sin θ6 ≈ 0` only
///    `θ5 + θ7` is defined; θ5 stays at the seed.
///
/// On failure (Newton stalls or no wrist solution within limits) θ1–θ4 restart from uniform random
/// values (ChaCha8 seeded with `seed`: deterministic), up to `max_restarts` times. The result
/// is verified with the full FK before it is returned.
#[derive(Debug, Clone, PartialEq)]
pub struct Scr3Decoupled {
    /// Success threshold on the TCP position error, m. Default `1e-9`.
    pub position_tolerance_m: f64,
    /// Success threshold on the TCP rotation error, rad. Default `1e-9`.
    pub rotation_tolerance_rad: f64,
    /// Newton iterations per attempt. Default `50`.
    pub max_iterations: usize,
    /// Random restarts of θ1–θ4. Default `200`.
    pub max_restarts: usize,
    /// Halvings of `ω` per iteration. Default `20`.
    pub max_halvings: usize,
    /// `λ` of the damped pseudo-inverse near singularities. Default `1e-4`.
    pub damping: f64,
    /// Relative Cholesky pivot below which `J_w J_wᵀ` counts as rank deficient. Default `1e-12`.
    pub rank_tolerance: f64,
    /// Gain of the null-space pull towards the seed (dimensionless, per iteration). Default `0.5`.
    pub null_space_gain: f64,
    /// Seed of the restart generator. Default `0`.
    pub seed: u64,
}

impl Default for Scr3Decoupled {
    fn default() -> Self {
        Self {
            position_tolerance_m: 1e-9,
            rotation_tolerance_rad: 1e-9,
            max_iterations: 50,
            max_restarts: 200,
            max_halvings: 20,
            damping: 1e-4,
            rank_tolerance: 1e-12,
            null_space_gain: 0.5,
            seed: 0,
        }
    }
}

/// The wrist geometry extracted from the chain.
struct Wrist {
    /// Offset of the wrist centre from joint 5's frame origin along its z axis, m.
    h5: f64,
    /// `d`: wrist centre relative to the TCP, in the TCP frame, m.
    d_tcp: Vector3<f64>,
    /// Rotation of the fixed tool transform (joint 7 frame → TCP).
    r_tool: UnitQuaternion<f64>,
}

fn is_axis(v: &Vector3<f64>, e: Vector3<f64>) -> bool {
    (v - e).norm() < 1e-12
}

fn wrist_of(robot: &Robot) -> Result<Wrist, KinematicsError> {
    let segs = robot.segments();
    if segs.len() != 7 {
        return Err(KinematicsError::NotScr3(format!(
            "{} joints, need 7",
            segs.len()
        )));
    }
    if segs.iter().any(|s| s.kind != JointKind::Revolute) {
        return Err(KinematicsError::NotScr3(
            "all joints must be revolute".into(),
        ));
    }
    if !is_axis(&segs[4].axis, Vector3::z())
        || !is_axis(&segs[5].axis, Vector3::y())
        || !is_axis(&segs[6].axis, Vector3::z())
    {
        return Err(KinematicsError::NotScr3(
            "joints 5, 6, 7 need axes z, y, z".into(),
        ));
    }
    for s in &segs[5..7] {
        let t = s.origin.translation.vector;
        if s.origin.rotation.angle() > 1e-12 || t.x.abs() > 1e-12 || t.y.abs() > 1e-12 {
            return Err(KinematicsError::NotScr3(
                "joints 6 and 7 must be offset along the previous joint's z axis only".into(),
            ));
        }
    }
    let h5 = segs[5].origin.translation.vector.z;
    let h6 = segs[6].origin.translation.vector.z;
    let tool = robot.tool();
    let d_from_w = Vector3::new(0.0, 0.0, h6) + tool.translation.vector; // in the joint-7 frame at θ7
    let d_tcp = -(tool.rotation.inverse() * d_from_w);
    Ok(Wrist {
        h5,
        d_tcp,
        r_tool: tool.rotation,
    })
}

/// `2π`-shifts of `v` (by −2π, 0, +2π) within `[lo, hi]`, the one nearest `near`.
fn nearest_within(v: f64, near: f64, lo: f64, hi: f64) -> Option<f64> {
    [v - 2.0 * PI, v, v + 2.0 * PI]
        .into_iter()
        .filter(|x| *x >= lo && *x <= hi)
        .min_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()))
}

fn wrap_pi(v: f64) -> f64 {
    let w = (v + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

impl Scr3Decoupled {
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
    /// Sets the number of random restarts.
    pub fn with_max_restarts(mut self, n: usize) -> Self {
        self.max_restarts = n;
        self
    }
    /// Sets the restart seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    fn validate(&self) -> Result<(), KinematicsError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.position_tolerance_m)
            || !pos(self.rotation_tolerance_rad)
            || !pos(self.damping)
        {
            return Err(KinematicsError::InvalidParameter(
                "tolerances and damping must be finite and > 0".into(),
            ));
        }
        if !(self.null_space_gain.is_finite() && (0.0..=1.0).contains(&self.null_space_gain)) {
            return Err(KinematicsError::InvalidParameter(
                "null_space_gain must be in [0, 1]".into(),
            ));
        }
        if !(self.rank_tolerance.is_finite() && self.rank_tolerance >= 0.0)
            || self.max_iterations == 0
        {
            return Err(KinematicsError::InvalidParameter(
                "rank_tolerance ≥ 0, max_iterations ≥ 1".into(),
            ));
        }
        Ok(())
    }
}

/// `A = ⁰₄T · O₅` (joint 5's frame at θ5 = 0) for θ1–θ4.
#[inline]
fn frame_a(robot: &Robot, q: &Vector4<f64>) -> Isometry3<f64> {
    let segs = robot.segments();
    let mut t = Isometry3::identity();
    for i in 0..4 {
        t = t * segs[i].origin * segs[i].motion(q[i]);
    }
    t * segs[4].origin
}

/// Wrist centre and its 3×4 Jacobian for θ1–θ4.
#[inline]
fn wrist_and_jacobian(robot: &Robot, q: &Vector4<f64>, h5: f64) -> (Vector3<f64>, Matrix3x4<f64>) {
    let segs = robot.segments();
    let mut t = Isometry3::identity();
    let mut z = [Vector3::zeros(); 4];
    let mut p = [Vector3::zeros(); 4];
    for i in 0..4 {
        t *= segs[i].origin;
        z[i] = t.rotation * segs[i].axis.into_inner();
        p[i] = t.translation.vector;
        t *= segs[i].motion(q[i]);
    }
    let t = t * segs[4].origin;
    let w = t * nalgebra::Point3::new(0.0, 0.0, h5);
    let mut j = Matrix3x4::zeros();
    for i in 0..4 {
        j.set_column(i, &z[i].cross(&(w.coords - p[i])));
    }
    (w.coords, j)
}

#[inline]
fn wrist_only(robot: &Robot, q: &Vector4<f64>, h5: f64) -> Vector3<f64> {
    (frame_a(robot, q) * nalgebra::Point3::new(0.0, 0.0, h5)).coords
}

impl InverseKinematicsSolver for Scr3Decoupled {
    fn solve(
        &self,
        robot: &Robot,
        target: &Isometry3<f64>,
        seed: &[f64],
    ) -> Result<IkSolution, KinematicsError> {
        self.validate()?;
        let wrist = wrist_of(robot)?;
        check_target(target)?;
        robot.check_q(seed, "seed")?;
        let lo = robot.lower_limits_rad();
        let hi = robot.upper_limits_rad();
        let clamp4 = |q: &mut Vector4<f64>| {
            for i in 0..4 {
                q[i] = q[i].clamp(lo[i], hi[i]);
            }
        };
        let w_t = target.translation.vector + target.rotation * wrist.d_tcp;
        // R_t R_toolᵀ: the joint-7 frame's target orientation.
        let r7 = (target.rotation * wrist.r_tool.inverse()).to_rotation_matrix();
        let q_seed4 = Vector4::new(seed[0], seed[1], seed[2], seed[3]);
        let mut q4 = q_seed4;
        clamp4(&mut q4);
        // The null-space reference: the (clamped) seed, or the restart's starting point.
        let mut q_ref4 = q4;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let wrist_tol = 0.5 * self.position_tolerance_m;
        let mut iterations = 0usize;
        let mut best: Option<(f64, IkSolution)> = None;
        let mut q_full = [0.0_f64; 7];

        for attempt in 0..=self.max_restarts {
            if attempt > 0 {
                let mut tmp = [0.0; 7];
                super::random_configuration(robot, &mut rng, &mut tmp);
                q4 = Vector4::new(tmp[0], tmp[1], tmp[2], tmp[3]);
                q_ref4 = q4;
            }
            // Step 1: θ1–θ4 place the wrist centre.
            let (mut w, mut jw) = wrist_and_jacobian(robot, &q4, wrist.h5);
            let mut e = w_t - w;
            let mut r2 = e.norm_squared();
            for _ in 0..self.max_iterations {
                if r2.sqrt() <= wrist_tol {
                    break;
                }
                iterations += 1;
                let a: Matrix3<f64> = jw * jw.transpose();
                let max_diag = a.diagonal().max();
                let zpull = (q_ref4 - q4) * self.null_space_gain;
                let rhs = e - jw * zpull;
                let y = match a.cholesky() {
                    Some(ch)
                        if (0..3).all(|i| {
                            let l = ch.l_dirty()[(i, i)];
                            l * l > self.rank_tolerance * max_diag
                        }) =>
                    {
                        ch.solve(&rhs)
                    }
                    _ => match (a + Matrix3::identity() * (self.damping * self.damping)).cholesky()
                    {
                        Some(ch) => ch.solve(&rhs),
                        None => break,
                    },
                };
                let dq = zpull + jw.transpose() * y;
                let mut omega = 1.0;
                let mut accepted = None;
                for _ in 0..=self.max_halvings {
                    let mut qt = q4 + dq * omega;
                    clamp4(&mut qt);
                    let wt = wrist_only(robot, &qt, wrist.h5);
                    let r2t = (w_t - wt).norm_squared();
                    if r2t < r2 {
                        accepted = Some(qt);
                        break;
                    }
                    omega *= 0.5;
                }
                let Some(qt) = accepted else { break };
                q4 = qt;
                (w, jw) = wrist_and_jacobian(robot, &q4, wrist.h5);
                e = w_t - w;
                r2 = e.norm_squared();
            }
            // Step 2: θ5–θ7 in closed form.
            let a = frame_a(robot, &q4);
            let m: Rotation3<f64> = a.rotation.to_rotation_matrix().inverse() * r7;
            let m = m.matrix();
            let s6 = (m[(0, 2)] * m[(0, 2)] + m[(1, 2)] * m[(1, 2)]).sqrt();
            let b = s6.atan2(m[(2, 2)]);
            let mut cands: [Option<[f64; 3]>; 2] = [None, None];
            if s6 > 1e-9 {
                let a1 = m[(1, 2)].atan2(m[(0, 2)]);
                let c1 = m[(2, 1)].atan2(-m[(2, 0)]);
                cands[0] = Some([a1, b, c1]);
                cands[1] = Some([wrap_pi(a1 + PI), -b, wrap_pi(c1 + PI)]);
            } else {
                // θ6 ≈ 0: M ≈ Rz(θ5 + θ7).
                let sum = m[(1, 0)].atan2(m[(0, 0)]);
                let a5 = seed[4].clamp(lo[4], hi[4]);
                cands[0] = Some([a5, b, wrap_pi(sum - a5)]);
            }
            let mut chosen: Option<([f64; 3], f64)> = None;
            for c in cands.into_iter().flatten() {
                if c[1] < lo[5] || c[1] > hi[5] {
                    continue;
                }
                let (Some(v5), Some(v7)) = (
                    nearest_within(c[0], seed[4], lo[4], hi[4]),
                    nearest_within(c[2], seed[6], lo[6], hi[6]),
                ) else {
                    continue;
                };
                let v = [v5, c[1], v7];
                let dist =
                    (v5 - seed[4]).powi(2) + (c[1] - seed[5]).powi(2) + (v7 - seed[6]).powi(2);
                if chosen.is_none_or(|(_, d)| dist < d) {
                    chosen = Some((v, dist));
                }
            }
            let wrist_q = chosen.map_or([seed[4], seed[5], seed[6]], |(v, _)| v);
            for i in 0..4 {
                q_full[i] = q4[i];
            }
            q_full[4..7].copy_from_slice(&wrist_q);
            let mut qc = q_full;
            super::clamp_to_limits(robot, &mut qc);
            let t = robot.fk_unchecked(&qc);
            let (dp, dr) = pose_error(target, &t);
            let (pe, re) = (dp.norm(), dr.norm());
            let sol = IkSolution {
                q: qc.to_vec(),
                position_error_m: pe,
                rotation_error_rad: re,
                iterations,
                restarts: attempt,
            };
            if chosen.is_some()
                && pe <= self.position_tolerance_m
                && re <= self.rotation_tolerance_rad
            {
                return Ok(sol);
            }
            let score = pe + re;
            if best.as_ref().is_none_or(|(s, _)| score < *s) {
                best = Some((score, sol));
            }
        }
        let (_, mut best) = best.expect("at least one attempt ran");
        best.iterations = iterations;
        best.restarts = self.max_restarts;
        Err(KinematicsError::Unreachable { best })
    }
}
