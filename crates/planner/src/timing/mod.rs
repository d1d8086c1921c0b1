//! Time-optimal parametrisation of a joint-space path under per-joint velocity and
//! acceleration limits (TOPP), by reachability analysis (TOPP-RA) from the [`copp`] crate.
//!
//! # The problem
//!
//! Given waypoints `p_0 … p_m ∈ ℝⁿ` (rad), [`time_optimal`] builds a geometric path `q(s)`,
//! `s ∈ [0, L]`, and finds the fastest time law `s(t)` from rest to rest such that for every
//! joint `j` and every instant
//!
//! ```text
//! |q̇_j|  = |q'_j(s) ṡ|                 ≤ v_j
//! |q̈_j|  = |q''_j(s) ṡ² + q'_j(s) s̈|   ≤ a_j
//! ```
//!
//! With the state `x = ṡ²` and the control `u = s̈` (so `dx/ds = 2u`) both constraints are
//! linear in `(x, u)` at a fixed `s`: `x ≤ min_j (v_j / q'_j(s))²` and
//! `−a_j ≤ q''_j(s) x + q'_j(s) u ≤ a_j`. TOPP-RA (Pham & Pham 2018) discretises `s` on a grid
//! `0 = s_0 < … < s_N = L`, holds `u_i` constant on `[s_i, s_{i+1}]`
//! (`x_{i+1} = x_i + 2 u_i Δ_i`), computes the backward reachable sets of `x_i` from
//! `x_N = 0` and then picks the largest reachable `x_i` forward from `x_0 = 0`. copp imposes
//! the velocity bound at every grid point and the acceleration rows of both ends of every
//! interval on its control (`q''(s_i) x_i + q'(s_i) u_i` and
//! `q''(s_{i+1}) x_{i+1} + q'(s_{i+1}) u_i`, toppra's "interpolation" discretisation). The
//! time is `t_{i+1} − t_i = 2 Δ_i / (√x_i + √x_{i+1})`, exact for the constant `u_i`.
//!
//! # The path
//!
//! Consecutive duplicate waypoints (closer than [`DUPLICATE_TOLERANCE_RAD`]) are dropped. The
//! path is the **natural cubic spline** (C², `q'' = 0` at both ends) through the remaining
//! *knots* over the cumulative chord length `s_k = Σ_{i<k} ‖p_{i+1} − p_i‖₂`, i.e. exactly
//! `scipy.interpolate.CubicSpline(knots_s, knots_rad, bc_type="natural")`; two knots give the
//! straight segment. [`JointTrajectory::knots_s`] and [`JointTrajectory::knots_rad`] return the
//! knots so that the path can be rebuilt elsewhere (`benches/compare_timing.py` hands it to
//! `toppra`).
//!
//! A spline through the waypoints is not the polyline between them: it overshoots at corners.
//! Callers that checked the straight segments (for collisions) set
//! [`TimingOptions::polyline_tolerance_rad`]: the straight segments are then subdivided
//! uniformly (all knots stay on the polyline) until the spline stays within that distance of
//! the polyline, at the price of slowing down more at the corners (a polyline corner itself
//! can only be passed at rest). Either way [`JointTrajectory::max_deviation_from_polyline_rad`]
//! reports the deviation, and the returned samples lie on the spline, so they can be checked
//! again directly.
//!
//! # Limits between grid points
//!
//! The discretisation enforces the limits at the grid points only; in between, with `x`
//! linear in `s` while the path bends, a joint can exceed its limit by `O(Δs²)` (about 0.2 %
//! of the velocity limit with the default grid on random Panda paths). After each solve the
//! continuous trajectory is checked on every grid interval, exactly: there
//! `q̈_j(s) = q''_j(s) x(s) + q'_j(s) u_i` is a quadratic in `s`, and `|q̇_j|` peaks where
//! `q̈_j = 0` (`d(q̇_j²)/ds = 2 q'_j q̈_j`), i.e. at the ends or at a root of that quadratic.
//! Where a limit is exceeded it is lowered at both grid points of the interval by the excess
//! (acceleration rows are added only there) and the problem is solved again
//! ([`TimingOptions::refine_rounds`] times, default none). If the largest ratio
//! `ρ = max(|q̇_j|/v_j, √(|q̈_j|/a_j))` is still above one, the time is stretched by `ρ`
//! (`t → ρ t`, `q̇ → q̇/ρ`, `q̈ → q̈/ρ²`), which keeps the path and brings every joint within
//! its limits everywhere. [`JointTrajectory::limit_stretch`] reports `ρ` (1.0003–1.003 on the
//! paths of `benches/compare_timing.py`, 1.0000–1.0005 after one round).
//!
//! # Jerk
//!
//! The second-order timing switches `s̈` at once, so the joint jerk is unbounded there (on the
//! 16 ms samples, up to about `2 a_j / 0.016 s`). With [`JointLimits::max_jerk_rad_s3`] set,
//! [`time_optimal`] also keeps `|q⃛_j| ≤ J_j`: the TOPP-RA profile of a coarser grid
//! ([`TimingOptions::jerk_grid_intervals`]) is the start of copp's third-order programme
//! (TOPP3-SOCP, [`TimingOptions::jerk_rounds`] rounds), the samples carry the jerk
//! ([`JointTrajectory::qddd_rad_s3`]); see [`jerk`] for the model and its checks. The
//! programme is posed with limits conditioned within the given ones where `J_j v_j / a_j²` is
//! far from 1 (`jerk::conditioned`; the solver failed or converged badly there). On straight
//! moves its durations are within 1 % of the analytic double-S optimum, and within 2 % for
//! jerk limits from 0.0125 to 2.5·10¹¹ `a_j² / v_j` (`tests/timing.rs`).
//!
//! # TCP limits
//!
//! [`time_optimal_with_tcp`] adds `‖J_v(q) q̇‖ ≤ v_tcp` and `‖p̈‖ ≤ a_tcp` for the robot's TCP
//! `p`: at every grid station `x ≤ (v_tcp / ‖J_v q'(s)‖)²`, a velocity bound of the joints'
//! kind, and `p̈ = A x + B u` (linear in the state and control) kept inside an inscribed
//! 16-gon of the disc, general second-order rows of the same programme, which stays
//! time-optimal under all. They are imposed at the stations only.
//!
//! # Sampling
//!
//! The result is sampled every [`TimingOptions::period_s`] from `t = 0` (at rest at the first
//! waypoint) to the exact end `t = T` (at rest at the last one, an extra final sample unless
//! `T` is a multiple of the period). Positions are `q(s(t))` on the spline, velocities and
//! accelerations the analytic `q̇`, `q̈` of the piecewise-constant-`s̈` time law.
//!
//! Everything is deterministic: the same input gives bit-identical output.

pub mod jerk;
mod spline;

use copp::robot::Robot as CoppRobot;
use copp::solver::topp2_ra::{topp2_ra, ReachSet2OptionsBuilder, Topp2ProblemBuilder};
use nalgebra::{DMatrix, Matrix6xX};

use crate::motion::simplify::dist;
use spline::CubicSpline;

/// Consecutive waypoints closer than this (Euclidean norm in joint space, rad) are the same
/// waypoint: the later one is dropped.
pub const DUPLICATE_TOLERANCE_RAD: f64 = 1e-9;

/// With a jerk limit, consecutive waypoints closer than this (rad) are merged (the later one
/// dropped; the last waypoint replaces its predecessor, so the path still ends exactly there).
/// A spline piece over a chord of micro-radians, such as the tiny corner arcs of a blend
/// halved many times, has a third derivative of order `1/h²` that leaves the conic programme
/// ill-conditioned (Clarabel: insufficient progress); the merged path stays within this
/// distance of the given one.
pub const JERK_MERGE_TOLERANCE_RAD: f64 = 1e-5;

/// Default acceleration limit of a joint without a datasheet value, as a multiple of its
/// velocity limit (1/s): full speed is reached in 0.5 s. URDF has no acceleration limits.
pub const DEFAULT_ACCELERATION_PER_VELOCITY_PER_S: f64 = 2.0;

/// Franka Emika Panda joint acceleration limits, rad/s², Franka's datasheet values ("Robot and
/// interface specifications", `q̈_max`). Planning configurations often scale them down; pass
/// your own with [`JointLimits::with_max_acceleration`].
pub const PANDA_MAX_ACCELERATION_RAD_S2: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

/// Franka Emika Panda joint jerk limits, rad/s³, from the same datasheet (`q⃛_max`). Not applied
/// by [`JointLimits::from_robot`] (jerk limiting is opt-in, it costs a conic programme): pass
/// them with [`JointLimits::with_max_jerk`].
pub const PANDA_MAX_JERK_RAD_S3: [f64; 7] =
    [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];

/// Relative excess over a limit that counts as within it (rounding).
const LIMIT_SLACK: f64 = 1e-9;

/// Most knots the densification for [`TimingOptions::polyline_tolerance_rad`] may create.
pub const MAX_KNOTS: usize = 20_000;

/// Per-joint limits, symmetric (`|q̇_j| ≤ v_j`, `|q̈_j| ≤ a_j`), all finite and positive.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// `v_j`, rad/s (m/s for a prismatic joint).
    pub max_velocity_rad_s: Vec<f64>,
    /// `a_j`, rad/s² (m/s²).
    pub max_acceleration_rad_s2: Vec<f64>,
    /// `J_j`, rad/s³ (m/s³): `Some` makes [`time_optimal`] limit the jerk as well
    /// (`|q⃛_j| ≤ J_j`, the [`jerk`] module: a conic programme, about 10–100× the time of the
    /// second-order timing). `None` (default): velocity and acceleration only, and the
    /// acceleration switches at once where the limits change which joint is active.
    pub max_jerk_rad_s3: Option<Vec<f64>>,
}

impl JointLimits {
    /// The robot's limits: velocities from its URDF
    /// ([`m2acd_kinematics::Robot::velocity_limits_rad_s`]); accelerations, which URDF does not
    /// carry, are [`PANDA_MAX_ACCELERATION_RAD_S2`] for the
    /// 7-joint robot named `panda` and [`DEFAULT_ACCELERATION_PER_VELOCITY_PER_S`] times the
    /// velocity limit for any other robot. Override them with
    /// [`JointLimits::with_max_acceleration`] (or by setting the field). No jerk limit
    /// ([`JointLimits::with_max_jerk`] adds one; [`PANDA_MAX_JERK_RAD_S3`] for the Panda).
    pub fn from_robot(robot: &m2acd_kinematics::Robot) -> JointLimits {
        let v = robot.velocity_limits_rad_s().to_vec();
        let a = if robot.name() == "panda" && robot.dof() == PANDA_MAX_ACCELERATION_RAD_S2.len() {
            PANDA_MAX_ACCELERATION_RAD_S2.to_vec()
        } else {
            v.iter()
                .map(|v| v * DEFAULT_ACCELERATION_PER_VELOCITY_PER_S)
                .collect()
        };
        JointLimits {
            max_velocity_rad_s: v,
            max_acceleration_rad_s2: a,
            max_jerk_rad_s3: None,
        }
    }

    /// The same limits with other acceleration limits, rad/s².
    pub fn with_max_acceleration(mut self, max_acceleration_rad_s2: Vec<f64>) -> JointLimits {
        self.max_acceleration_rad_s2 = max_acceleration_rad_s2;
        self
    }

    /// The same limits with jerk limits, rad/s³.
    pub fn with_max_jerk(mut self, max_jerk_rad_s3: Vec<f64>) -> JointLimits {
        self.max_jerk_rad_s3 = Some(max_jerk_rad_s3);
        self
    }

    /// The limits of the same motions run `k` times slower (`k ≥ 1`): `v_j / k`, `a_j / k²`,
    /// `J_j / k³`. Timed under them, a path's time-optimal law is `s(t / k)` of its law under
    /// these limits (TOPP-RA's programme scales exactly: `ṡ² → ṡ² / k²`, `s̈ → s̈ / k²`), so
    /// every joint-space and Cartesian speed along it is divided by `k`, every acceleration
    /// by `k²`.
    pub fn slowed_by(&self, k: f64) -> JointLimits {
        JointLimits {
            max_velocity_rad_s: self.max_velocity_rad_s.iter().map(|v| v / k).collect(),
            max_acceleration_rad_s2: self
                .max_acceleration_rad_s2
                .iter()
                .map(|a| a / (k * k))
                .collect(),
            max_jerk_rad_s3: self
                .max_jerk_rad_s3
                .as_ref()
                .map(|j| j.iter().map(|j| j / (k * k * k)).collect()),
        }
    }

    /// Number of joints (the length of the velocity limits).
    pub fn dof(&self) -> usize {
        self.max_velocity_rad_s.len()
    }
}

/// How the path is built, discretised and sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingOptions {
    /// Sample period of the output, s (default 0.016).
    pub period_s: f64,
    /// Number of TOPP-RA grid intervals `N` (default 1,000): every spline piece `k` of
    /// parameter length `h_k` gets `max(4, ⌈N h_k / L⌉)` equal intervals, so the grid holds
    /// every knot and has at least `N` intervals. More is closer to the continuous optimum
    /// and slower (time `O(N n)`): against 8,000 intervals, 1,000 give +0.02–0.03 % on random
    /// Panda paths and +0.3–0.6 % on RRT-like ones (about `O(1/N²)`, BENCHMARKS.md).
    pub grid_intervals: usize,
    /// `Some(ε)`: subdivide the straight segments between the waypoints until the spline is
    /// within `ε` rad (Euclidean, joint space) of the polyline, measured at 16 points per
    /// spline piece. `None` (default): the spline through the waypoints as they are.
    pub polyline_tolerance_rad: Option<f64>,
    /// Rounds of local tightening after the first solve (default 0): where the continuous
    /// trajectory exceeds a limit between two grid points, that limit is lowered at both
    /// points by the excess and the problem solved again. What is left after the last round
    /// is removed by the global time stretch, so the limits hold everywhere either way. 0:
    /// one solve and the stretch; 1 costs a second solve (about 1.4× the time) for
    /// trajectories 0.03–0.3 % shorter on the paths of `benches/compare_timing.py` (with 0 they
    /// are +0.14 % mean, +0.30 % max against toppra's). The rounds stop early once every limit
    /// holds.
    pub refine_rounds: usize,
    /// Grid intervals of the jerk-limited timing (default 150), used instead of
    /// [`TimingOptions::grid_intervals`] when [`JointLimits::max_jerk_rad_s3`] is set: the
    /// conic programme costs far more per interval than TOPP-RA.
    pub jerk_grid_intervals: usize,
    /// Convex programmes solved for the jerk-limited timing (default 3; 0 counts as 1): the
    /// jerk rows linearised at the TOPP-RA profile, then at the previous solution. On random
    /// Panda paths the second is 1–5 % faster than the first and a third changes < 0.1 %; on
    /// short straight moves the third brings the duration from within 2 % to within 1 % of
    /// the analytic double-S optimum.
    pub jerk_rounds: usize,
}

impl Default for TimingOptions {
    fn default() -> Self {
        TimingOptions {
            period_s: 0.016,
            grid_intervals: 1000,
            polyline_tolerance_rad: None,
            refine_rounds: 0,
            jerk_grid_intervals: 150,
            jerk_rounds: 3,
        }
    }
}

/// A timed joint trajectory from rest to rest, sampled every `period_s` plus the exact end.
///
/// `time_s[k] = k · period_s` for all samples but the last, which is at
/// `duration_s` (`duration_s − time_s[K−1] ∈ (0, period_s]`). The vectors are parallel:
/// `q_rad[k][j]` is joint `j` at `time_s[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Joint positions `q(s(t))`, rad; exactly the first and the last waypoint at the ends.
    pub q_rad: Vec<Vec<f64>>,
    /// Joint velocities `q'(s) ṡ`, rad/s; zero at the first and last sample.
    pub qd_rad_s: Vec<Vec<f64>>,
    /// Joint accelerations `q''(s) ṡ² + q'(s) s̈`, rad/s² (second-order timing: `s̈` is
    /// piecewise constant, the value of the grid interval the sample falls in, at the end the
    /// last interval's; jerk-limited: `s̈` continuous, 0 at both ends).
    pub qdd_rad_s2: Vec<Vec<f64>>,
    /// Joint jerks `q''' ṡ³ + 3 q'' ṡ s̈ + q' s⃛`, rad/s³, when the timing limited them
    /// ([`JointLimits::max_jerk_rad_s3`]); `None` otherwise (the jerk of the second-order
    /// timing is unbounded where `s̈` switches).
    pub qddd_rad_s3: Option<Vec<Vec<f64>>>,
    /// Total time `T`, s; 0 for a path that does not move.
    pub duration_s: f64,
    /// The spline's knot parameters `s_k` (cumulative chord length, rad).
    pub knots_s: Vec<f64>,
    /// The spline's knots, rad: the waypoints without duplicates, plus the subdivision points
    /// of [`TimingOptions::polyline_tolerance_rad`].
    pub knots_rad: Vec<Vec<f64>>,
    /// The TOPP-RA grid `s_0 … s_N`.
    pub grid_s: Vec<f64>,
    /// `ṡ²` at the grid points, in the solver's time before the stretch (`ṡ²/ρ²` after it).
    pub grid_sd_squared: Vec<f64>,
    /// The time stretch `ρ ≥ 1` applied to keep the limits between grid points.
    pub limit_stretch: f64,
    /// Largest Euclidean distance (rad) of the path from the polyline through the waypoints,
    /// measured at 16 points per spline piece, at every grid point and at every sample; each
    /// point is compared with the straight segment its spline piece spans, which bounds its
    /// distance to the whole polyline from above. 0 (up to rounding) for a straight segment.
    pub max_deviation_from_polyline_rad: f64,
}

/// Why [`time_optimal`] failed: the input was invalid, or the calculation failed on valid
/// input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// Fewer than two waypoints.
    #[error("a path needs at least 2 waypoints, got {0}")]
    TooFewWaypoints(usize),
    /// A waypoint or a limit vector has another length than the limits' velocity vector.
    #[error("{what} has {got} values, the limits are for {expected} joints")]
    WrongDof {
        /// Which input (`"waypoint 3"`, `"max_acceleration_rad_s2"`).
        what: String,
        /// Its length.
        got: usize,
        /// The number of joints of [`JointLimits::max_velocity_rad_s`].
        expected: usize,
    },
    /// A waypoint value is NaN or infinite.
    #[error("waypoint {waypoint} joint {joint} is not finite ({value})")]
    NotFinite {
        /// Waypoint index.
        waypoint: usize,
        /// Joint index.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// A velocity or acceleration limit is not finite and positive.
    #[error("{what}[{joint}] = {value} is not a finite positive limit (joints counted from 0, base first{hint})", hint = if *what == "max_jerk_rad_s3" { "" } else { "; from a URDF, its `<limit velocity>`" })]
    InvalidLimit {
        /// `"max_velocity_rad_s"`, `"max_acceleration_rad_s2"` or `"max_jerk_rad_s3"`.
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The calculation failed on valid input (solver infeasibility or numerical failure, or
    /// a polyline tolerance that needs more than [`MAX_KNOTS`] knots).
    #[error("time parametrisation failed: {0}")]
    Solver(String),
}

/// The most samples a trajectory of [`time_optimal`] may have (10⁶: 4.4 h at 16 ms).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Refuses `path` when its trajectory would have more than [`MAX_SAMPLES`] samples of
/// `period_s`, from the joint travel alone (no joint moves faster than its limit, so the
/// duration is at least each joint's travel over its speed): before any work, where a
/// continuous joint asked to turn 10⁵ rad took minutes and gigabytes. `path`'s waypoints have
/// `limits.dof()` values each.
pub fn check_sample_count(
    path: &[Vec<f64>],
    limits: &JointLimits,
    period_s: f64,
) -> Result<(), TimingError> {
    for (joint, &value) in limits.max_velocity_rad_s.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(TimingError::InvalidLimit {
                what: "max_velocity_rad_s",
                joint,
                value,
            });
        }
    }
    let min_duration_s = (0..limits.dof())
        .map(|j| {
            let travel: f64 = path.windows(2).map(|w| (w[1][j] - w[0][j]).abs()).sum();
            travel / limits.max_velocity_rad_s[j]
        })
        .fold(0.0, f64::max);
    if min_duration_s / period_s > MAX_SAMPLES as f64 {
        return Err(TimingError::InvalidOption(format!(
            "the trajectory would take at least {min_duration_s:.3e} s, more than {MAX_SAMPLES} \
             samples of {period_s} s"
        )));
    }
    Ok(())
}

/// The smallest jerk limit, rad/s³, from which the jerk-limited timing is measured to work on
/// every plan tried (the SCR3's held-out plans; straight moves from 0.05): a failure below it
/// says so ([`jerk_range_note`]).
const JERK_MEASURED_FROM_RAD_S3: f64 = 0.1;

/// What is known of the jerk-limited timing's range, for a failure under the jerk limits
/// `j_max` (rad/s³): `Some` when the smallest lies below 0.1 rad/s³. The conic solver is
/// measured to time straight moves from 0.05 rad/s³ and the SCR3's held-out plans from
/// 0.1 rad/s³ up (BENCHMARKS, *Time-optimal timing*), and fails below about 0.01.
pub fn jerk_range_note(j_max: &[f64]) -> Option<String> {
    let smallest = j_max.iter().copied().fold(f64::INFINITY, f64::min);
    (smallest < JERK_MEASURED_FROM_RAD_S3).then(|| {
        format!(
            "the smallest jerk limit is {smallest:e} rad/s³; the jerk-limited timing is measured \
             to work from about {JERK_MEASURED_FROM_RAD_S3} rad/s³ up: raise the jerk limit"
        )
    })
}

/// A failure of the jerk-limited programme, with [`jerk_range_note`] where it applies.
fn jerk_hint(e: TimingError, j_max: &[f64]) -> TimingError {
    match (e, jerk_range_note(j_max)) {
        (TimingError::Solver(m), Some(note)) => TimingError::Solver(format!("{m} ({note})")),
        (e, _) => e,
    }
}

/// Refuses a timed duration of more than [`MAX_SAMPLES`] samples of `period_s` before they
/// are made: the joint travel of [`check_sample_count`] does not bound it where TCP limits
/// slow the motion (a TCP speed of 10⁻⁹ m/s took tens of gigabytes).
fn check_duration(duration_s: f64, period_s: f64) -> Result<(), TimingError> {
    if duration_s / period_s > MAX_SAMPLES as f64 {
        return Err(TimingError::InvalidOption(format!(
            "the trajectory would take {duration_s:.3e} s, more than {MAX_SAMPLES} samples of \
             {period_s} s: raise the limits"
        )));
    }
    Ok(())
}

/// The time-optimal trajectory along the spline through `path` (waypoints, rad) from rest to
/// rest under `limits`, sampled every `options.period_s`. See the [module docs](self) for the
/// path, the discretisation and the guarantees.
///
/// A path whose waypoints are all the same gives a single sample at `t = 0`.
///
/// # Errors
/// [`TimingError::TooFewWaypoints`], [`TimingError::WrongDof`], [`TimingError::NotFinite`],
/// [`TimingError::InvalidLimit`] and [`TimingError::InvalidOption`] for invalid input;
/// [`TimingError::Solver`] when the calculation fails.
pub fn time_optimal(
    path: &[Vec<f64>],
    limits: &JointLimits,
    options: &TimingOptions,
) -> Result<JointTrajectory, TimingError> {
    time_optimal_within(path, limits, options, None)
}

/// Bounds on the speed and the acceleration of a robot's TCP, `‖J_v(q) q̇‖ ≤ max_speed_m_s`
/// and `‖p̈‖ ≤ max_accel_m_s2` (`J_v` the linear rows of
/// [`m2acd_kinematics::Robot::jacobian`], the TCP `p` in the base frame), for
/// [`time_optimal_with_tcp`] and `m2acd_planner::auto`'s joint-timed trajectories.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpLimits {
    /// Largest TCP speed, m/s (> 0; `f64::INFINITY`: none).
    pub max_speed_m_s: f64,
    /// Largest TCP acceleration, m/s² (> 0; `f64::INFINITY`: none).
    pub max_accel_m_s2: f64,
}

impl TcpLimits {
    /// `Err` naming the limit that is not `> 0` (NaN included).
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("max_speed_m_s", self.max_speed_m_s),
            ("max_accel_m_s2", self.max_accel_m_s2),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(format!("the TCP limit {name} must be > 0, got {v}"));
            }
        }
        Ok(())
    }
}

/// `(J(q), dJ/dt)` along `dir`, the second by the central difference
/// `(J(q + h dir) − J(q − h dir)) / 2h`; `plus` and `minus` are the caller's buffers (dof).
pub(crate) fn jacobian_and_rate(
    robot: &m2acd_kinematics::Robot,
    q: &[f64],
    dir: &[f64],
    h: f64,
    plus: &mut [f64],
    minus: &mut [f64],
) -> Result<(Matrix6xX<f64>, Matrix6xX<f64>), m2acd_kinematics::KinematicsError> {
    for j in 0..q.len() {
        plus[j] = q[j] + h * dir[j];
        minus[j] = q[j] - h * dir[j];
    }
    let jac = robot.jacobian(q)?;
    let rate = (robot.jacobian(plus)? - robot.jacobian(minus)?) / (2.0 * h);
    Ok((jac, rate))
}

/// Sides of the polygon that stands for the TCP acceleration's disc in [`time_optimal_with_tcp`]
/// (inscribed: rows `d_k · p̈ ≤ cos(π/16) a_max` along 16 directions `d_k` of the plane of `p̈`
/// put the polygon's corners on the circle, so `‖p̈‖ ≤ a_max`, reached at the corners only, and
/// the polygon gives up at most `1 − cos(π/16) ≈ 1.9 %` of the disc's radius between them).
pub const TCP_ACCEL_POLYGON_SIDES: usize = 16;

/// [`time_optimal`] whose TCP also keeps `tcp` at every grid station, inside the same
/// programme, so the law is time-optimal under the joint limits and the TCP limits together
/// (a TCP limit binds only where the TCP is fast or accelerates hard):
///
/// - **speed**: `ṡ² ≤ (v_tcp / ‖J_v(q(s_i)) q'(s_i)‖)²`, a velocity bound of the same kind as
///   the joints' (TOPP-RA's `x ≤ …`), handed to copp as the per-station joint bounds
///   `v_tcp |q'_j| / ‖J_v q'‖` of every moving joint;
/// - **acceleration**: `p̈ = A x + B u` with `B = J_v q'` and `A = J_v q'' + (dJ_v/ds) q'` (the
///   second by a central difference of `J_v` along `q'`), linear in `(x, u) = (ṡ², s̈)`; it
///   lies in the plane of `A` and `B`, where the disc `‖p̈‖ ≤ a_tcp` is replaced by the
///   inscribed polygon of [`TCP_ACCEL_POLYGON_SIDES`] sides: one row `d_k · (A x + B u) ≤
///   a_tcp cos(π/16)` per side, copp's general second-order rows.
///
/// Between the stations the bounds are not checked (the joints' are, see the module docs);
/// callers that need them at the samples measure them (as `m2acd_planner::auto` does).
///
/// # Errors
/// As [`time_optimal`]; [`TimingError::InvalidOption`] for a limit that is not positive (or
/// NaN) or a robot of another dof than the limits.
pub fn time_optimal_with_tcp(
    path: &[Vec<f64>],
    limits: &JointLimits,
    options: &TimingOptions,
    robot: &m2acd_kinematics::Robot,
    tcp: &TcpLimits,
) -> Result<JointTrajectory, TimingError> {
    tcp.validate().map_err(TimingError::InvalidOption)?;
    if robot.dof() != limits.dof() {
        return Err(TimingError::InvalidOption(format!(
            "the robot has {} joints, the limits are for {}",
            robot.dof(),
            limits.dof()
        )));
    }
    time_optimal_within(path, limits, options, Some((robot, tcp)))
}

/// [`time_optimal`], with the TCP bounds of [`time_optimal_with_tcp`] if any.
fn time_optimal_within(
    path: &[Vec<f64>],
    limits: &JointLimits,
    options: &TimingOptions,
    tcp: Option<(&m2acd_kinematics::Robot, &TcpLimits)>,
) -> Result<JointTrajectory, TimingError> {
    validate(path, limits, options)?;
    let dof = limits.dof();
    let v_max = &limits.max_velocity_rad_s;
    let a_max = &limits.max_acceleration_rad_s2;
    check_sample_count(path, limits, options.period_s)?;

    // 1. Waypoints without consecutive duplicates: the polyline. The jerk-limited timing
    // merges waypoints closer than `JERK_MERGE_TOLERANCE_RAD` (the last one stays exact).
    let merge = if limits.max_jerk_rad_s3.is_some() {
        JERK_MERGE_TOLERANCE_RAD
    } else {
        DUPLICATE_TOLERANCE_RAD
    };
    let mut poly: Vec<Vec<f64>> = vec![path[0].clone()];
    for (i, p) in path.iter().enumerate().skip(1) {
        let gap = dist(p, poly.last().expect("non-empty"));
        if gap > merge {
            poly.push(p.clone());
        } else if i + 1 == path.len() && gap > DUPLICATE_TOLERANCE_RAD {
            // The last waypoint replaces the kept ones it is within the tolerance of (never
            // the first).
            while poly.len() > 1 && dist(p, poly.last().expect("non-empty")) <= merge {
                poly.pop();
            }
            if dist(p, poly.last().expect("non-empty")) > DUPLICATE_TOLERANCE_RAD {
                poly.push(p.clone());
            }
        }
    }
    if poly.len() < 2 {
        return Ok(JointTrajectory {
            time_s: vec![0.0],
            q_rad: vec![poly[0].clone()],
            qd_rad_s: vec![vec![0.0; dof]],
            qdd_rad_s2: vec![vec![0.0; dof]],
            qddd_rad_s3: limits
                .max_jerk_rad_s3
                .as_ref()
                .map(|_| vec![vec![0.0; dof]]),
            duration_s: 0.0,
            knots_s: vec![0.0],
            knots_rad: poly,
            grid_s: vec![0.0],
            grid_sd_squared: vec![0.0],
            limit_stretch: 1.0,
            max_deviation_from_polyline_rad: 0.0,
        });
    }

    // 2. The spline, densified until it is within the tolerance of the polyline.
    let (spline, piece_segment) = fit_path(&poly, options.polyline_tolerance_rad)?;

    // 3. The grid: every knot, each piece cut into equal intervals.
    let length = spline.length();
    // With a jerk limit, the limits the conic programme is well posed with, within the given.
    let conditioned;
    let (limits, v_max, a_max) = if limits.max_jerk_rad_s3.is_some() {
        conditioned = jerk::conditioned(limits, length);
        (
            &conditioned,
            &conditioned.max_velocity_rad_s,
            &conditioned.max_acceleration_rad_s2,
        )
    } else {
        (limits, v_max, a_max)
    };
    let grid_intervals = if limits.max_jerk_rad_s3.is_some() {
        options
            .jerk_grid_intervals
            .max((length / jerk::MAX_INTERVAL_RAD).ceil() as usize)
    } else {
        options.grid_intervals
    };
    let mut grid_s = vec![0.0];
    let mut interval_piece = Vec::new();
    for k in 0..spline.pieces() {
        let (s0, s1) = (spline.s[k], spline.s[k + 1]);
        let n = ((grid_intervals as f64 * (s1 - s0) / length).ceil() as usize).max(4);
        for i in 1..=n {
            grid_s.push(if i == n {
                s1
            } else {
                s0 + (s1 - s0) * i as f64 / n as f64
            });
            interval_piece.push(k);
        }
    }
    if let Some(j_max) = &limits.max_jerk_rad_s3 {
        jerk::grade_ends(&mut grid_s, &mut interval_piece, a_max, j_max);
    }
    let n_grid = grid_s.len();

    // 4. Path derivatives at the grid points and the TOPP-RA solve.
    let mut q_g = DMatrix::<f64>::zeros(dof, n_grid);
    let mut d1_g = DMatrix::<f64>::zeros(dof, n_grid);
    let mut d2_g = DMatrix::<f64>::zeros(dof, n_grid);
    let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    for (i, &s) in grid_s.iter().enumerate() {
        // A grid point is evaluated on the piece of the interval starting there (the last
        // point on the last piece); the spline is C², so either side gives the same values.
        let k = if i < interval_piece.len() {
            interval_piece[i]
        } else {
            spline.pieces() - 1
        };
        spline.eval_on_piece(k, s, &mut q, &mut d1, &mut d2);
        for j in 0..dof {
            q_g[(j, i)] = q[j];
            d1_g[(j, i)] = d1[j];
            d2_g[(j, i)] = d2[j];
        }
    }
    let mut problem = Topp2::new(&grid_s, &q_g, &d1_g, &d2_g, v_max, a_max)?;
    let mut ratios = vec![[0.0f64; 2]; (n_grid - 1) * dof];
    // The station limits of the last round (the original ones at first, with the TCP speed
    // bound if any).
    let mut v_station = DMatrix::from_fn(dof, n_grid, |j, _| v_max[j]);
    if let Some((robot, tcp)) = tcp {
        if tcp.max_speed_m_s.is_finite() {
            tcp_speed_station_bounds(robot, tcp, &q_g, &d1_g, &mut v_station)?;
            problem.tighten(&v_station, &[])?;
        }
        if tcp.max_accel_m_s2.is_finite() {
            problem.add_tcp_accel_rows(robot, tcp, &q_g, &d1_g, &d2_g)?;
        }
    }
    let mut a_station = DMatrix::from_fn(dof, n_grid, |j, _| a_max[j]);
    let mut round = 0;
    let (x, u, ratio) = loop {
        let x = problem.solve()?;
        // 5. Controls u_i and the peak limit ratios between the grid points.
        let u: Vec<f64> = (0..n_grid - 1)
            .map(|i| (x[i + 1] - x[i]) / (2.0 * (grid_s[i + 1] - grid_s[i])))
            .collect();
        interval_limit_ratios(
            &spline,
            &grid_s,
            &interval_piece,
            &x,
            &u,
            v_max,
            a_max,
            &mut ratios,
        );
        let ratio = ratios.iter().map(|r| r[0].max(r[1])).fold(0.0, f64::max);
        if ratio <= 1.0 + LIMIT_SLACK || round == options.refine_rounds {
            break (x, u, ratio);
        }
        // Tighten the limits at both ends of every offending interval by its excess (the
        // larger of its two intervals' at a grid point): x is linear in s on an interval, so
        // the peak inside comes down with the ends. Velocity bounds are per station anyway;
        // acceleration rows are added only on the runs of stations that need them (every row
        // costs every later solve).
        let mut acc_runs: Vec<(usize, Vec<f64>)> = Vec::new();
        for node in 0..n_grid {
            let mut tighter_a = vec![f64::INFINITY; dof];
            let mut any_a = false;
            for j in 0..dof {
                let mut rv: f64 = 1.0;
                let mut ra: f64 = 1.0;
                for i in [node.wrapping_sub(1), node] {
                    if i < n_grid - 1 {
                        rv = rv.max(ratios[i * dof + j][0]);
                        ra = ra.max(ratios[i * dof + j][1]);
                    }
                }
                v_station[(j, node)] /= rv;
                if ra > 1.0 + LIMIT_SLACK {
                    a_station[(j, node)] /= ra * ra;
                    tighter_a[j] = a_station[(j, node)];
                    any_a = true;
                }
            }
            if any_a {
                match acc_runs.last_mut() {
                    Some((start, values)) if *start + values.len() / dof == node => {
                        values.extend_from_slice(&tighter_a)
                    }
                    _ => acc_runs.push((node, tighter_a)),
                }
            }
        }
        problem.tighten(&v_station, &acc_runs)?;
        round += 1;
    };
    let robot = problem.robot;
    ROBOT_CACHE.with(|c| *c.borrow_mut() = Some(robot));
    if let Some(j_max) = &limits.max_jerk_rad_s3 {
        // 5'. The jerk-limited profile from the TOPP-RA one, and its samples.
        let profile = jerk::solve(
            &spline,
            &grid_s,
            &interval_piece,
            &q_g,
            &d1_g,
            &d2_g,
            &x,
            v_max,
            a_max,
            j_max,
            options.jerk_rounds,
        )
        .map_err(|e| jerk_hint(e, j_max))?;
        return jerk_limited_samples(
            &spline,
            &piece_segment,
            &poly,
            grid_s,
            &interval_piece,
            profile,
            limits,
            j_max,
            options,
        )
        .map_err(|e| jerk_hint(e, j_max));
    }
    let mut t = vec![0.0; n_grid];
    for i in 0..n_grid - 1 {
        let denom = x[i].sqrt() + x[i + 1].sqrt();
        if denom.is_nan() || denom <= 0.0 {
            return Err(TimingError::Solver(format!(
                "the solver stopped on the path at s = {} (ṡ = 0 at two consecutive grid points)",
                grid_s[i]
            )));
        }
        t[i + 1] = t[i] + 2.0 * (grid_s[i + 1] - grid_s[i]) / denom;
    }
    let solver_duration = t[n_grid - 1];
    if !solver_duration.is_finite() || solver_duration <= 0.0 {
        return Err(TimingError::Solver(format!(
            "non-finite or zero duration {solver_duration}"
        )));
    }
    let stretch = ratio.max(1.0);
    let duration = solver_duration * stretch;
    check_duration(duration, options.period_s)?;

    // 6. Samples every period (in the stretched clock) and the exact end.
    let mut times: Vec<f64> = Vec::new();
    let mut k = 0usize;
    loop {
        let tk = k as f64 * options.period_s;
        // A sample within 1e-9 s of the end is the end.
        if tk >= duration - 1e-9 {
            break;
        }
        times.push(tk);
        k += 1;
    }
    times.push(duration);
    let mut traj_q = Vec::with_capacity(times.len());
    let mut traj_qd = Vec::with_capacity(times.len());
    let mut traj_qdd = Vec::with_capacity(times.len());
    let mut seg = 0usize;
    let mut sample_deviation: f64 = 0.0;
    for (idx, &tk) in times.iter().enumerate() {
        let last = idx + 1 == times.len();
        let (s, sd, sdd, piece) = if last {
            (length, 0.0, u[n_grid - 2], spline.pieces() - 1)
        } else {
            let tau_total = tk / stretch;
            while seg + 1 < n_grid - 1 && t[seg + 1] <= tau_total {
                seg += 1;
            }
            let tau = tau_total - t[seg];
            let v0 = x[seg].sqrt();
            let sd = (v0 + u[seg] * tau).max(0.0);
            let s =
                (grid_s[seg] + tau * (v0 + 0.5 * u[seg] * tau)).clamp(grid_s[seg], grid_s[seg + 1]);
            (s, sd, u[seg], interval_piece[seg])
        };
        spline.eval_on_piece(piece, s, &mut q, &mut d1, &mut d2);
        let seg_k = piece_segment[piece];
        sample_deviation =
            sample_deviation.max(segment_distance(&q, &poly[seg_k], &poly[seg_k + 1]));
        let (sd, sdd) = (sd / stretch, sdd / (stretch * stretch));
        traj_q.push(q.clone());
        traj_qd.push(d1.iter().map(|d| d * sd).collect::<Vec<f64>>());
        traj_qdd.push(
            d1.iter()
                .zip(&d2)
                .map(|(d1, d2)| d2 * sd * sd + d1 * sdd)
                .collect::<Vec<f64>>(),
        );
    }
    // At rest at the first and last waypoint, exactly (the spline's value at s = L is the
    // last knot up to rounding).
    *traj_q.last_mut().expect("two samples") = poly.last().expect("two waypoints").clone();
    traj_qd[0] = vec![0.0; dof];
    *traj_qd.last_mut().expect("two samples") = vec![0.0; dof];

    // 7. Deviation from the polyline: spline pieces, grid points, samples.
    let deviation = path_deviation(&spline, &piece_segment, &poly, &grid_s, &interval_piece)
        .max(sample_deviation);

    Ok(JointTrajectory {
        time_s: times,
        q_rad: traj_q,
        qd_rad_s: traj_qd,
        qdd_rad_s2: traj_qdd,
        qddd_rad_s3: None,
        duration_s: duration,
        knots_s: spline.s.clone(),
        knots_rad: spline.q.clone(),
        grid_s,
        grid_sd_squared: x,
        limit_stretch: stretch,
        max_deviation_from_polyline_rad: deviation,
    })
}

/// Largest distance of the spline from the polyline at 16 points per piece and at every grid
/// point, each compared with the segment its piece spans.
fn path_deviation(
    spline: &CubicSpline,
    piece_segment: &[usize],
    poly: &[Vec<f64>],
    grid_s: &[f64],
    interval_piece: &[usize],
) -> f64 {
    let mut q = vec![0.0; spline.dof()];
    let mut deviation = spline_deviation(spline, piece_segment, poly, 16);
    for (i, &s) in grid_s.iter().enumerate() {
        let k = interval_piece[i.min(interval_piece.len() - 1)];
        spline.position_on_piece(k, s, &mut q);
        deviation = deviation.max(segment_distance(
            &q,
            &poly[piece_segment[k]],
            &poly[piece_segment[k] + 1],
        ));
    }
    deviation
}

/// Steps 6 and 7 for a jerk-limited profile: the stretch `ρ` from the sampled check of the
/// [`jerk`] module, the samples every period in the stretched clock, and the deviation.
#[allow(clippy::too_many_arguments)]
fn jerk_limited_samples(
    spline: &CubicSpline,
    piece_segment: &[usize],
    poly: &[Vec<f64>],
    grid_s: Vec<f64>,
    interval_piece: &[usize],
    profile: jerk::Profile,
    limits: &JointLimits,
    j_max: &[f64],
    options: &TimingOptions,
) -> Result<JointTrajectory, TimingError> {
    let dof = limits.dof();
    let ratio = jerk::peak_ratio(
        spline,
        interval_piece,
        &profile,
        &limits.max_velocity_rad_s,
        &limits.max_acceleration_rad_s2,
        j_max,
    );
    let solver_duration = profile.duration_s();
    if !(ratio.is_finite() && solver_duration.is_finite() && solver_duration > 0.0) {
        return Err(TimingError::Solver(format!(
            "jerk-limited timing: duration {solver_duration} s, limit ratio {ratio}"
        )));
    }
    let stretch = ratio.max(1.0);
    let duration = solver_duration * stretch;
    check_duration(duration, options.period_s)?;
    // t = 0 always, the later multiples of the period before the end, then the end.
    let mut times: Vec<f64> = vec![0.0];
    let mut k = 1usize;
    while (k as f64) * options.period_s < duration - 1e-9 {
        times.push(k as f64 * options.period_s);
        k += 1;
    }
    // Interior samples in the solver's clock; s(t) from copp's own inverse map.
    let tau: Vec<f64> = times[1..]
        .iter()
        .map(|t| (t / stretch).min(solver_duration))
        .collect();
    let mut s_of_t = vec![0.0];
    s_of_t.extend(profile.positions(&tau)?);
    s_of_t.push(spline.length());
    times.push(duration);
    let n_intervals = grid_s.len() - 1;
    let mut q = vec![0.0; dof];
    let (mut qd, mut qdd, mut qddd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let (mut traj_q, mut traj_qd, mut traj_qdd, mut traj_qddd) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut seg = 0usize;
    let mut sample_deviation: f64 = 0.0;
    for &s in &s_of_t {
        let s = s.clamp(0.0, spline.length());
        while seg + 1 < n_intervals && grid_s[seg + 1] <= s {
            seg += 1;
        }
        let piece = interval_piece[seg];
        let (sd, sdd, sddd) = profile.state(seg, s);
        let state = (sd / stretch, sdd / stretch.powi(2), sddd / stretch.powi(3));
        jerk::joint_derivatives(
            spline,
            piece,
            s,
            state,
            &mut q,
            [&mut qd, &mut qdd, &mut qddd],
        );
        let seg_k = piece_segment[piece];
        sample_deviation =
            sample_deviation.max(segment_distance(&q, &poly[seg_k], &poly[seg_k + 1]));
        traj_q.push(q.clone());
        traj_qd.push(qd.clone());
        traj_qdd.push(qdd.clone());
        traj_qddd.push(qddd.clone());
    }
    // At rest at both ends, exactly.
    traj_q[0] = poly[0].clone();
    *traj_q.last_mut().expect("two samples") = poly.last().expect("two waypoints").clone();
    for v in [&mut traj_qd, &mut traj_qdd] {
        v[0] = vec![0.0; dof];
        *v.last_mut().expect("two samples") = vec![0.0; dof];
    }
    let deviation =
        path_deviation(spline, piece_segment, poly, &grid_s, interval_piece).max(sample_deviation);
    Ok(JointTrajectory {
        time_s: times,
        q_rad: traj_q,
        qd_rad_s: traj_qd,
        qdd_rad_s2: traj_qdd,
        qddd_rad_s3: Some(traj_qddd),
        duration_s: duration,
        knots_s: spline.s.clone(),
        knots_rad: spline.q.clone(),
        grid_s,
        grid_sd_squared: profile.sd_squared(),
        limit_stretch: stretch,
        max_deviation_from_polyline_rad: deviation,
    })
}

fn validate(
    path: &[Vec<f64>],
    limits: &JointLimits,
    options: &TimingOptions,
) -> Result<(), TimingError> {
    let dof = limits.dof();
    if path.len() < 2 {
        return Err(TimingError::TooFewWaypoints(path.len()));
    }
    if dof == 0 {
        return Err(TimingError::InvalidOption(
            "the limits are for 0 joints".into(),
        ));
    }
    // The limits given: velocity (its length is the dof), acceleration, and the jerk if any.
    let mut given = vec![
        ("max_velocity_rad_s", &limits.max_velocity_rad_s),
        ("max_acceleration_rad_s2", &limits.max_acceleration_rad_s2),
    ];
    if let Some(jerk) = &limits.max_jerk_rad_s3 {
        given.push(("max_jerk_rad_s3", jerk));
    }
    for &(what, values) in &given {
        if values.len() != dof {
            return Err(TimingError::WrongDof {
                what: what.into(),
                got: values.len(),
                expected: dof,
            });
        }
    }
    for (what, values) in given {
        for (joint, &value) in values.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(TimingError::InvalidLimit { what, joint, value });
            }
        }
    }
    for (waypoint, p) in path.iter().enumerate() {
        if p.len() != dof {
            return Err(TimingError::WrongDof {
                what: format!("waypoint {waypoint}"),
                got: p.len(),
                expected: dof,
            });
        }
        for (joint, &value) in p.iter().enumerate() {
            if !value.is_finite() {
                return Err(TimingError::NotFinite {
                    waypoint,
                    joint,
                    value,
                });
            }
        }
    }
    if !(options.period_s.is_finite() && options.period_s > 0.0) {
        return Err(TimingError::InvalidOption(format!(
            "period_s = {} is not finite and positive",
            options.period_s
        )));
    }
    if options.grid_intervals == 0 {
        return Err(TimingError::InvalidOption("grid_intervals = 0".into()));
    }
    if limits.max_jerk_rad_s3.is_some() && options.jerk_grid_intervals < 8 {
        return Err(TimingError::InvalidOption(format!(
            "jerk_grid_intervals = {} (at least 8)",
            options.jerk_grid_intervals
        )));
    }
    if let Some(tol) = options.polyline_tolerance_rad {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(TimingError::InvalidOption(format!(
                "polyline_tolerance_rad = {tol} is not finite and positive"
            )));
        }
    }
    Ok(())
}

/// Euclidean distance of `q` from the segment `a`–`b`.
fn segment_distance(q: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let (mut dd, mut qd) = (0.0, 0.0);
    for j in 0..q.len() {
        let d = b[j] - a[j];
        dd += d * d;
        qd += (q[j] - a[j]) * d;
    }
    let lambda = if dd > 0.0 {
        (qd / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut sum = 0.0;
    for j in 0..q.len() {
        let e = q[j] - (a[j] + lambda * (b[j] - a[j]));
        sum += e * e;
    }
    sum.sqrt()
}

/// The spline through `poly` (no duplicates), each straight segment cut into equal parts no
/// longer than `h` (`h = ∞`: not cut), and for every spline piece the polyline segment it
/// spans.
fn spline_through(poly: &[Vec<f64>], h: f64) -> (CubicSpline, Vec<usize>) {
    let mut s = vec![0.0];
    let mut q = vec![poly[0].clone()];
    let mut piece_segment = Vec::new();
    for (seg, w) in poly.windows(2).enumerate() {
        let len = dist(&w[0], &w[1]);
        let parts = if h.is_finite() {
            ((len / h).ceil() as usize).max(1)
        } else {
            1
        };
        let s0 = *s.last().expect("non-empty");
        for i in 1..=parts {
            if i == parts {
                q.push(w[1].clone());
                s.push(s0 + len);
            } else {
                let f = i as f64 / parts as f64;
                q.push(
                    w[0].iter()
                        .zip(&w[1])
                        .map(|(a, b)| a + f * (b - a))
                        .collect(),
                );
                s.push(s0 + f * len);
            }
            piece_segment.push(seg);
        }
    }
    (CubicSpline::natural(s, q), piece_segment)
}

/// Largest distance of the spline from the polyline segment each piece spans, at
/// `per_piece` evenly spaced points per piece (ends excluded: they are knots on the polyline).
fn spline_deviation(
    spline: &CubicSpline,
    piece_segment: &[usize],
    poly: &[Vec<f64>],
    per_piece: usize,
) -> f64 {
    let mut q = vec![0.0; spline.dof()];
    let mut worst: f64 = 0.0;
    for (k, &seg) in piece_segment.iter().enumerate() {
        let (s0, s1) = (spline.s[k], spline.s[k + 1]);
        for i in 1..=per_piece {
            let s = s0 + (s1 - s0) * i as f64 / (per_piece + 1) as f64;
            spline.position_on_piece(k, s, &mut q);
            worst = worst.max(segment_distance(&q, &poly[seg], &poly[seg + 1]));
        }
    }
    worst
}

/// The spline through the polyline, densified until within `tolerance` of it.
fn fit_path(
    poly: &[Vec<f64>],
    tolerance: Option<f64>,
) -> Result<(CubicSpline, Vec<usize>), TimingError> {
    let (mut spline, mut piece_segment) = spline_through(poly, f64::INFINITY);
    let Some(tol) = tolerance else {
        return Ok((spline, piece_segment));
    };
    let mut h = poly
        .windows(2)
        .map(|w| dist(&w[0], &w[1]))
        .fold(0.0, f64::max);
    loop {
        let dev = spline_deviation(&spline, &piece_segment, poly, 16);
        if dev <= tol {
            return Ok((spline, piece_segment));
        }
        // The overshoot at a corner shrinks about in proportion to the knot spacing.
        h *= (0.7 * tol / dev).clamp(0.05, 0.5);
        let knots: f64 = poly
            .windows(2)
            .map(|w| (dist(&w[0], &w[1]) / h).ceil().max(1.0))
            .sum::<f64>()
            + 1.0;
        if knots > MAX_KNOTS as f64 {
            return Err(TimingError::Solver(format!(
                "keeping the spline within {tol} rad of the polyline needs more than {MAX_KNOTS} knots (deviation {dev:.3e} rad with {} knots)",
                spline.s.len()
            )));
        }
        (spline, piece_segment) = spline_through(poly, h);
    }
}

thread_local! {
    /// The last copp problem buffers of this thread, reused by the next call: they are several
    /// MB for the default grid, and fresh ones cost about a fifth of a call in page faults.
    static ROBOT_CACHE: std::cell::RefCell<Option<CoppRobot<usize>>> =
        const { std::cell::RefCell::new(None) };
}

/// A cleared copp problem for `dof` joints, from this thread's cache when there is one.
fn take_cached_robot(dof: usize, n: usize) -> CoppRobot<usize> {
    let cached = ROBOT_CACHE.with(|c| c.borrow_mut().take());
    match cached {
        Some(mut robot) if robot.dim() == dof => {
            // `clear` resets the stations, the validity of every row and the `ṡ²` bounds;
            // rows are rewritten before they are read again.
            robot.constraints.clear(false);
            robot
        }
        // copp's `with_s` reserves twice the stations it appends; reserving that up front
        // saves a reallocation of every buffer.
        _ => CoppRobot::with_capacity(dof, 2 * n),
    }
}

/// copp's TOPP-RA problem on the grid: the path derivatives and the limits per station.
struct Topp2 {
    robot: CoppRobot<usize>,
    n: usize,
}

fn constraint_error(e: copp::diag::ConstraintError) -> TimingError {
    TimingError::Solver(e.to_string())
}

impl Topp2 {
    /// The problem with the limits `v_max`, `a_max` at every station.
    fn new(
        grid_s: &[f64],
        q: &DMatrix<f64>,
        d1: &DMatrix<f64>,
        d2: &DMatrix<f64>,
        v_max: &[f64],
        a_max: &[f64],
    ) -> Result<Topp2, TimingError> {
        let n = grid_s.len();
        let dof = v_max.len();
        let v_min: Vec<f64> = v_max.iter().map(|v| -v).collect();
        let a_min: Vec<f64> = a_max.iter().map(|a| -a).collect();
        let mut robot = take_cached_robot(dof, n);
        robot
            .with_s(grid_s)
            .map_err(constraint_error)?
            .with_q(&q.as_view(), &d1.as_view(), &d2.as_view(), None, 0)
            .map_err(constraint_error)?
            .with_axial_velocity((v_max, n), (v_min.as_slice(), n), 0)
            .map_err(constraint_error)?
            .with_axial_acceleration((a_max, n), (a_min.as_slice(), n), 0)
            .map_err(constraint_error)?;
        Ok(Topp2 { robot, n })
    }

    /// Adds the rows of the TCP acceleration bound at every station (see
    /// [`time_optimal_with_tcp`]).
    fn add_tcp_accel_rows(
        &mut self,
        robot: &m2acd_kinematics::Robot,
        tcp: &TcpLimits,
        q_g: &DMatrix<f64>,
        d1_g: &DMatrix<f64>,
        d2_g: &DMatrix<f64>,
    ) -> Result<(), TimingError> {
        // Half-width of the central difference of `J_v` along `q'`, in path parameter (rad).
        const H: f64 = 1e-5;
        let kin = |e: m2acd_kinematics::KinematicsError| {
            TimingError::InvalidOption(format!("TCP acceleration bound: {e}"))
        };
        let sides = TCP_ACCEL_POLYGON_SIDES;
        let bound = tcp.max_accel_m_s2 * (std::f64::consts::PI / sides as f64).cos();
        let n = q_g.ncols();
        let mut rows_a = DMatrix::<f64>::zeros(sides, n);
        let mut rows_b = DMatrix::<f64>::zeros(sides, n);
        let rows_max = DMatrix::<f64>::from_element(sides, n, bound);
        let dof = q_g.nrows();
        let (mut plus, mut minus) = (vec![0.0; dof], vec![0.0; dof]);
        for i in 0..n {
            let q: Vec<f64> = q_g.column(i).iter().copied().collect();
            let dir: Vec<f64> = d1_g.column(i).iter().copied().collect();
            let (jac, dj) =
                jacobian_and_rate(robot, &q, &dir, H, &mut plus, &mut minus).map_err(kin)?;
            let jv = jac.fixed_rows::<3>(0);
            let b: nalgebra::Vector3<f64> = jv * d1_g.column(i);
            let a: nalgebra::Vector3<f64> =
                jv * d2_g.column(i) + dj.fixed_rows::<3>(0) * d1_g.column(i);
            // An orthonormal basis of the plane of `a` and `b` (a line, or nothing, when they
            // are parallel or zero: then the rows along the line, or none).
            let scale = a.norm().max(b.norm());
            if !(scale > 0.0 && scale.is_finite()) {
                continue;
            }
            let e1 = if b.norm() > 1e-12 * scale {
                b.normalize()
            } else {
                a.normalize()
            };
            let rest = a - e1 * e1.dot(&a);
            let planar = rest.norm() > 1e-12 * scale;
            let e2 = if planar {
                rest.normalize()
            } else {
                nalgebra::Vector3::zeros()
            };
            for k in 0..sides {
                let angle = 2.0 * std::f64::consts::PI * k as f64 / sides as f64;
                let d = e1 * angle.cos() + e2 * angle.sin();
                rows_a[(k, i)] = d.dot(&a);
                rows_b[(k, i)] = d.dot(&b);
            }
        }
        self.robot
            .constraints
            .with_constraint_2order(
                &rows_a.as_view(),
                &rows_b.as_view(),
                &rows_max.as_view(),
                0,
                false,
            )
            .map_err(constraint_error)?;
        Ok(())
    }

    /// Adds tighter per-station velocity limits (`dof × n`; copp keeps the smaller bound on
    /// `ṡ²`) and acceleration rows on runs of stations: `(first station, limits)`, the limits
    /// station after station (`dof` each, `+∞` for no row).
    fn tighten(
        &mut self,
        v_station: &DMatrix<f64>,
        acc_runs: &[(usize, Vec<f64>)],
    ) -> Result<(), TimingError> {
        let v_min = -v_station;
        self.robot
            .with_axial_velocity(&v_station.as_view(), &v_min.as_view(), 0)
            .map_err(constraint_error)?;
        let dof = v_station.nrows();
        for (start, values) in acc_runs {
            let a = DMatrix::from_column_slice(dof, values.len() / dof, values);
            let a_min = -&a;
            self.robot
                .with_axial_acceleration(&a.as_view(), &a_min.as_view(), *start)
                .map_err(constraint_error)?;
        }
        Ok(())
    }

    /// `ṡ²` at the grid points, 0 at both ends.
    fn solve(&self) -> Result<Vec<f64>, TimingError> {
        let solver = |e: copp::diag::CoppError| TimingError::Solver(e.to_string());
        let problem = Topp2ProblemBuilder::new(&self.robot, (0, self.n - 1), (0.0, 0.0))
            .build()
            .map_err(solver)?;
        let options = ReachSet2OptionsBuilder::new().build().map_err(solver)?;
        let x = topp2_ra(&problem, &options).map_err(solver)?;
        if x.len() != self.n || x.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(TimingError::Solver(
                "TOPP-RA returned an invalid profile".into(),
            ));
        }
        Ok(x)
    }
}

/// Lowers the per-station joint velocity bounds `v_station` (`dof × n`) so that at every station
/// `ṡ ≤ v_tcp / ‖J_v(q) q'‖` (see [`time_optimal_with_tcp`]): joint `j`'s bound
/// `|q'_j| ṡ ≤ v` gives `ṡ ≤ v / |q'_j|`, so `v = v_tcp |q'_j| / ‖J_v q'‖` puts that bound on
/// `ṡ`; joints with `q'_j = 0` keep theirs.
fn tcp_speed_station_bounds(
    robot: &m2acd_kinematics::Robot,
    tcp: &TcpLimits,
    q_g: &DMatrix<f64>,
    d1_g: &DMatrix<f64>,
    v_station: &mut DMatrix<f64>,
) -> Result<(), TimingError> {
    let dof = q_g.nrows();
    for i in 0..q_g.ncols() {
        let q: Vec<f64> = q_g.column(i).iter().copied().collect();
        let jac = robot
            .jacobian(&q)
            .map_err(|e| TimingError::InvalidOption(format!("TCP speed bound: {e}")))?;
        let v = jac.fixed_rows::<3>(0) * d1_g.column(i);
        let per_sd = v.norm();
        if per_sd.is_nan() || per_sd <= 0.0 {
            continue;
        }
        let sd_max = tcp.max_speed_m_s / per_sd;
        for j in 0..dof {
            let slope = d1_g[(j, i)].abs();
            if slope > 0.0 {
                v_station[(j, i)] = v_station[(j, i)].min(sd_max * slope);
            }
        }
    }
    Ok(())
}

/// For every grid interval `i` and joint `j`, `ratios[i · dof + j] = [max |q̇_j|/v_j,
/// √(max |q̈_j|/a_j)]` of the continuous trajectory on the interval.
///
/// On interval `i` (inside spline piece `k`), `x(s) = x_i + 2 u_i (s − s_i)` and
/// `q̈_j(s) = q''_j(s) x(s) + q'_j(s) u_i` is a quadratic in `s` (`q''` linear, `q'`
/// quadratic): its extreme is found exactly from three values. Since
/// `d(q̇_j²)/ds = 2 q'_j (q''_j x + q'_j u_i) = 2 q'_j q̈_j`, `|q̇_j|` is extreme where `q̈_j = 0`
/// (or `q'_j = 0`, a minimum): the roots of that quadratic and the interval ends give the
/// velocity maximum exactly as well.
#[allow(clippy::too_many_arguments)]
fn interval_limit_ratios(
    spline: &CubicSpline,
    grid_s: &[f64],
    interval_piece: &[usize],
    x: &[f64],
    u: &[f64],
    v_max: &[f64],
    a_max: &[f64],
    ratios: &mut [[f64; 2]],
) {
    let dof = spline.dof();
    let mut q = vec![0.0; dof];
    let mut d1 = [vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]];
    let mut d2 = [vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]];
    for i in 0..grid_s.len() - 1 {
        let k = interval_piece[i];
        let (s0, s1) = (grid_s[i], grid_s[i + 1]);
        let ds = s1 - s0;
        let xs = [x[i], x[i] + u[i] * ds, x[i + 1]];
        for p in 0..3 {
            let s = s0 + 0.5 * p as f64 * ds;
            spline.eval_on_piece(k, s, &mut q, &mut d1[p], &mut d2[p]);
        }
        for j in 0..dof {
            let f: [f64; 3] = std::array::from_fn(|p| d2[p][j] * xs[p].max(0.0) + d1[p][j] * u[i]);
            // q̈_j(τ) = A τ² + B τ + f0 on τ ∈ [0, 1].
            let a = 2.0 * f[2] - 4.0 * f[1] + 2.0 * f[0];
            let b = f[2] - f[0] - a;
            let mut acc_peak = f[0].abs().max(f[2].abs());
            if a != 0.0 {
                let vertex = -b / (2.0 * a);
                if vertex > 0.0 && vertex < 1.0 {
                    acc_peak = acc_peak.max((f[0] + vertex * (b + vertex * a)).abs());
                }
            }
            let mut vel_peak = (d1[0][j] * xs[0].max(0.0).sqrt())
                .abs()
                .max((d1[2][j] * xs[2].max(0.0).sqrt()).abs());
            let (roots, count) = quadratic_roots_in_unit(a, b, f[0]);
            for &tau in &roots[..count] {
                let s = s0 + tau * ds;
                let xt = (x[i] + 2.0 * u[i] * (s - s0)).max(0.0);
                vel_peak = vel_peak.max((spline.slope_on_piece(k, j, s) * xt.sqrt()).abs());
            }
            ratios[i * dof + j] = [vel_peak / v_max[j], (acc_peak / a_max[j]).sqrt()];
        }
    }
}

/// The roots of `a τ² + b τ + c` in the open interval (0, 1): `(roots, count)`.
fn quadratic_roots_in_unit(a: f64, b: f64, c: f64) -> ([f64; 2], usize) {
    let mut cand = [f64::NAN; 2];
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return (cand, 0);
    }
    if a.abs() <= 1e-12 * scale {
        if b != 0.0 {
            cand[0] = -c / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // The numerically stable pair.
            let qq = -0.5 * (b + b.signum() * disc.sqrt());
            if qq != 0.0 {
                cand = [qq / a, c / qq];
            }
        }
    }
    let mut roots = [0.0; 2];
    let mut count = 0;
    for t in cand {
        if t > 0.0 && t < 1.0 {
            roots[count] = t;
            count += 1;
        }
    }
    (roots, count)
}
