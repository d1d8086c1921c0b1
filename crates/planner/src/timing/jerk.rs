//! Jerk-limited time-optimal parametrisation (TOPP3) by copp's second-order-cone programme
//! (`topp3_socp`, Clarabel), started from the TOPP-RA solution of the same grid.
//!
//! # The problem
//!
//! On the grid `s_0 … s_N` of [`super::time_optimal`], with the state `a = ṡ²` and `b = s̈`
//! at every station, the joint jerk is
//!
//! ```text
//! q⃛_j = q'''_j(s) ṡ³ + 3 q''_j(s) ṡ s̈ + q'_j(s) s⃛,
//! ```
//!
//! and `|q⃛_j| ≤ J_j` is added to the velocity and acceleration rows. copp holds
//! `c = s⃛ / ṡ = db/ds` constant on an interval (so `b` is linear and `a` quadratic in `s`:
//! `a_{k+1} = a_k + (b_k + b_{k+1}) Δ_k`), and a constant `s⃛` on the first and last
//! interval, where the motion starts and ends at rest (`a = b = 0`). The jerk rows are not
//! convex in `a`; copp linearises them around a reference profile, which is the TOPP-RA
//! solution `a_ref` (the fastest profile without a jerk limit); `a ≤ a_ref` is imposed too.
//! The linearisation is an inner approximation, so a solution satisfies the rows it was
//! given (Wang et al., *Int. J. Mach. Tools Manuf.* 215, 2026).
//!
//! # Between the stations
//!
//! As for the second-order timing, the rows hold at the stations only. The continuous
//! trajectory is evaluated on every interval at [`CHECK_POINTS`] evenly spaced points (ends
//! included, each on the interval's own spline piece, so both sides of a knot are seen) and
//! the time is stretched by `ρ = max(1, |q̇_j|/v_j, √(|q̈_j|/a_j), ∛(|q⃛_j|/J_j))` (`q⃛ → q⃛/ρ³`
//! under `t → ρ t`). Unlike the second-order check this one is sampled, not exact.
//!
//! # The grid and the solver
//!
//! - `q'''` of the cubic spline jumps at its knots: a knot station gets the jerk rows of the
//!   pieces on both sides.
//! - Both ends are refined (`grade_ends`), and long paths get intervals of at most
//!   [`MAX_INTERVAL_RAD`].
//! - The programme is posed on `σ = s / L`, so short moves do not meet the solver's absolute
//!   tolerances; waypoints closer than [`super::JERK_MERGE_TOLERANCE_RAD`] are merged before.
//! - Clarabel's "insufficient progress" is accepted when the profile keeps the interval
//!   dynamics ([`MAX_DYNAMICS_DEFECT`]).

use copp::robot::Robot as CoppRobot;
use copp::solver::topp3_socp::{
    s_to_t_topp3, t_to_s_topp3, topp3_socp, ClarabelOptionsBuilder, LinearizationModeTopp3,
    Topp3ProblemBuilder, Topp3Profile,
};
use copp::InterpolationMode;
use nalgebra::DMatrix;

use super::spline::CubicSpline;
use super::TimingError;

/// Longest grid interval of the jerk-limited timing, rad of path parameter: paths longer than
/// 15 rad get more than [`super::TimingOptions::jerk_grid_intervals`] intervals (a straight
/// 30 rad move: +1.8 % over the double-S optimum with 150 intervals, +0.9 % with this bound).
pub const MAX_INTERVAL_RAD: f64 = 0.1;

/// Largest `J_j v_j / a_j²` the conic programme is posed with (the limits are conditioned
/// within the given ones above it).
pub const MAX_JERK_NUMBER: f64 = 200.0;

/// The limits the programme is posed with on a path of length `length` (rad): the given ones,
/// tightened where they would leave the programme badly scaled. Clarabel's solutions break the
/// interval dynamics or turn `ṡ²` negative when the dimensionless `N_j = J_j v_j / a_j²`
/// (unchanged by a change of the time unit) is far from 1: an SCR3 shelf path failed at
/// `N = 1,600` and at `N = 0.016`. Tighter limits keep the given ones, so the result is
/// always within them. Per joint:
///
/// - `v_j → min(v_j, 2 (L/2)^{2/3} J_j^{1/3}, 2 √(a_j L))`, then `a_j → min(a_j, 2 √(J_j v_j))`.
///   These do not bind. From rest to rest, a joint that reaches speed `v` travels at least
///   `2 v^{3/2} / √J_j` under the jerk limit and `v² / a_j` under the acceleration limit, so
///   `v ≤ (L/2)^{2/3} J_j^{1/3}` and `v ≤ √(a_j L)` for a joint that travels `L`. A joint
///   whose acceleration reaches `a` changes its speed by at least `a² / J_j`, so
///   `a ≤ √(2 J_j v)`. `L` is the path's chord length, which bounds a joint's travel along
///   the polyline. The spline can overshoot it a little at corners, which the factors of 2
///   (2.8× the travel) and √2 cover.
/// - Then, where `N_j > MAX` ([`MAX_JERK_NUMBER`]): `J_j → MAX a_j² / v_j`. A ramp to `a_j`
///   then takes `a_j / J_j = v_j / (MAX a_j)`, 0.5 % of the time `v_j / a_j` in which the
///   joint can reach the speed it can reach on this path. The trajectory is about that much
///   longer per acceleration switch than the given limit allows.
///
/// This keeps `N_j` within `1/4 … MAX`.
pub(super) fn conditioned(limits: &super::JointLimits, length: f64) -> super::JointLimits {
    let mut out = limits.clone();
    let Some(j_max) = out.max_jerk_rad_s3.as_mut() else {
        return out;
    };
    for ((j, a), v) in j_max
        .iter_mut()
        .zip(out.max_acceleration_rad_s2.iter_mut())
        .zip(out.max_velocity_rad_s.iter_mut())
    {
        *v = v
            .min(2.0 * (0.5 * length).powf(2.0 / 3.0) * j.cbrt())
            .min(2.0 * (*a * length).sqrt());
        *a = a.min(2.0 * (*j * *v).sqrt());
        if *j * *v / (*a * *a) > MAX_JERK_NUMBER {
            *j = MAX_JERK_NUMBER * *a * *a / *v;
        }
    }
    out
}

/// Most stations [`grade_ends`] adds at each end.
const MAX_GRADED_STATIONS: usize = 20;

/// Refines the grid at both ends, where the motion starts and ends at rest.
///
/// copp models the first and the last interval as one constant-`s⃛` block from rest, so the
/// whole acceleration ramp of the start has to fit into the first interval of length `Δ`:
/// there `b = 2a / (3Δ)`, and `b ≤ a_j`-like bounds then cap `ṡ` at the block's end at
/// `√(1.5 Δ a)`, as if the jerk limit were `≈ a^{3/2} / √Δ`, whatever the given one. The
/// fastest ramp of joint `j` from rest to its acceleration limit covers `a_j³ / (6 J_j²)`
/// (jerk `J_j` for `a_j / J_j` s); the first interval is halved (the station at its middle, then
/// at the middle of the new first, …) until it is no longer than the smallest such distance
/// (path parameter and joint displacement agree within the chord-length parametrisation's
/// `‖q'‖ ≈ 1`), at most [`MAX_GRADED_STATIONS`] times; the same at the end.
pub(super) fn grade_ends(
    grid_s: &mut Vec<f64>,
    interval_piece: &mut Vec<usize>,
    a_max: &[f64],
    j_max: &[f64],
) {
    let target = a_max
        .iter()
        .zip(j_max)
        .map(|(a, j)| a.powi(3) / (6.0 * j * j))
        .fold(f64::INFINITY, f64::min);
    let n = grid_s.len();
    let (first, last) = (grid_s[1], grid_s[n - 1] - grid_s[n - 2]);
    let halvings = |h: f64| {
        let mut k = 0;
        while k < MAX_GRADED_STATIONS && h / 2f64.powi(k as i32) > target {
            k += 1;
        }
        k
    };
    let (head, tail) = (halvings(first), halvings(last));
    let length = grid_s[n - 1];
    let mut s = Vec::with_capacity(n + head + tail);
    let mut pieces = Vec::with_capacity(n - 1 + head + tail);
    s.push(0.0);
    for k in (1..=head).rev() {
        s.push(first / 2f64.powi(k as i32));
        pieces.push(interval_piece[0]);
    }
    s.extend_from_slice(&grid_s[1..n - 1]);
    pieces.extend_from_slice(&interval_piece[..n - 2]);
    for k in 1..=tail {
        s.push(length - last / 2f64.powi(k as i32));
        pieces.push(interval_piece[n - 2]);
    }
    s.push(length);
    pieces.push(interval_piece[n - 2]);
    *grid_s = s;
    *interval_piece = pieces;
}

/// Points per grid interval (ends included) at which the continuous trajectory is checked
/// against the limits after the solve.
pub const CHECK_POINTS: usize = 5;

/// A solved third-order profile on the grid, in the normalised parameter `σ = s / L`.
pub(super) struct Profile {
    /// The path length `L`.
    length: f64,
    /// The grid `σ_k = s_k / L`.
    s: Vec<f64>,
    /// `a_k = σ̇²` at the stations.
    a: Vec<f64>,
    /// `b_k = σ̈` at the stations.
    b: Vec<f64>,
    /// Stationary intervals at the start and the end (constant `s⃛`).
    pub stationary: (usize, usize),
    /// Station times `t(s_k)`, s, in the solver's clock.
    pub t: Vec<f64>,
}

/// `(ṡ, s̈, s⃛)` of a profile.
pub(super) type PathState = (f64, f64, f64);

fn solver_error(e: copp::diag::CoppError) -> TimingError {
    TimingError::Solver(format!("jerk-limited timing: {e}"))
}

fn constraint_error(e: copp::diag::ConstraintError) -> TimingError {
    TimingError::Solver(format!("jerk-limited timing: {e}"))
}

/// Solves TOPP3 on the grid; `a_ref` is the TOPP-RA profile of the same grid and limits.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve(
    spline: &CubicSpline,
    grid_s: &[f64],
    interval_piece: &[usize],
    q: &DMatrix<f64>,
    d1: &DMatrix<f64>,
    d2: &DMatrix<f64>,
    a_ref: &[f64],
    v_max: &[f64],
    a_max: &[f64],
    j_max: &[f64],
    rounds: usize,
) -> Result<Profile, TimingError> {
    let n = grid_s.len();
    let dof = v_max.len();
    // The programme is posed on σ = s / L ∈ [0, 1] (q' → q' L, q'' → q'' L², q''' → q''' L³,
    // a → a / L², b → b / L, the same clock): the path's own scale then leaves the
    // programme's numbers, which the solver's absolute tolerances need on short moves (σ̇²
    // still grows as 1 / L²).
    let length = grid_s[n - 1];
    let (l2, l3) = (length * length, length * length * length);
    let sigma: Vec<f64> = grid_s.iter().map(|s| s / length).collect();
    let d1 = d1 * length;
    let d2 = d2 * l2;
    let d3 = DMatrix::from_fn(dof, n, |j, i| {
        spline.third_on_piece(interval_piece[i.min(interval_piece.len() - 1)], j) * l3
    });
    let a_ref: Vec<f64> = a_ref.iter().map(|a| a / l2).collect();
    let a_ref = a_ref.as_slice();
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
    let (v_min, a_min, j_min) = (neg(v_max), neg(a_max), neg(j_max));
    let mut robot = CoppRobot::with_capacity(dof, 2 * n);
    robot
        .with_s(&sigma)
        .map_err(constraint_error)?
        .with_q(
            &q.as_view(),
            &d1.as_view(),
            &d2.as_view(),
            Some(&d3.as_view()),
            0,
        )
        .map_err(constraint_error)?
        .with_axial_velocity((v_max, n), (v_min.as_slice(), n), 0)
        .map_err(constraint_error)?
        .with_axial_acceleration((a_max, n), (a_min.as_slice(), n), 0)
        .map_err(constraint_error)?
        .with_axial_jerk((j_max, n), (j_min.as_slice(), n), 0)
        .map_err(constraint_error)?;
    // q''' jumps at a knot: the axial rows above use the piece after the station, so a knot
    // station gets the rows of the piece before it too (q' and q'' are continuous there).
    for i in 1..n - 1 {
        let (left, right) = (interval_piece[i - 1], interval_piece[i]);
        if left == right {
            continue;
        }
        let col = |m: &DMatrix<f64>| DMatrix::from_fn(dof, 1, |j, _| m[(j, i)]);
        let jerk_a = DMatrix::from_fn(dof, 1, |j, _| spline.third_on_piece(left, j) * l3);
        let jerk_b = col(&d2) * 3.0;
        let jerk_c = col(&d1);
        let jerk_d = DMatrix::<f64>::zeros(dof, 1);
        for (bound, negative) in [(1.0, false), (-1.0, true)] {
            let limit = DMatrix::from_fn(dof, 1, |j, _| bound * j_max[j]);
            robot
                .constraints
                .with_constraint_3order(
                    &jerk_a.as_view(),
                    &jerk_b.as_view(),
                    &jerk_c.as_view(),
                    &jerk_d.as_view(),
                    &limit.as_view(),
                    i,
                    negative,
                )
                .map_err(constraint_error)?;
        }
    }
    robot
        .constraints
        .amax_substitute(a_ref, 0)
        .map_err(constraint_error)?;
    // Clarabel's "insufficient progress" (it stalls short of its optimality tolerances, seen on
    // paths whose segments differ in length by 100× or more) is accepted when the profile
    // keeps copp's interval dynamics (below): the rows are then at most slightly violated, and
    // the check after the solve stretches the time for whatever is.
    let options = ClarabelOptionsBuilder::new()
        .allow_almost_solved(true)
        .allow_insufficient_progress(true)
        .build()
        .map_err(solver_error)?;
    // Sequential convex programming: the rows linearised at the TOPP-RA profile first, then
    // at the best solution so far (a feasible point of the nonlinear rows, so each round's
    // programme is feasible). A round's profile is kept when it is faster; a round that fails
    // ends the rounds with the best profile so far.
    let mut best: Option<(Topp3Profile, f64)> = None;
    for round in 0..rounds.max(1) {
        let (a_lin, b_lin) = match &best {
            Some((p, _)) => (p.a.clone(), Some(p.b.clone())),
            None => (a_ref.to_vec(), None),
        };
        let mut builder = Topp3ProblemBuilder::new(&mut robot, 0, &a_lin, (0.0, 0.0), (0.0, 0.0));
        if let Some(b_lin) = &b_lin {
            builder = builder
                .with_linearization_mode(LinearizationModeTopp3::GivenFeasibleAdaptive(b_lin));
        }
        let solved = builder
            .build_with_linearization()
            .and_then(|problem| topp3_socp(&problem, &options));
        match solved {
            Ok(profile) => {
                match profile_defect(&sigma, &profile.a, &profile.b, profile.num_stationary) {
                    None => {
                        // Kept only when faster than the previous round's.
                        let t = s_to_t_topp3(&sigma, profile.as_parts(), 0.0)
                            .map(|(t, _)| t)
                            .unwrap_or(f64::INFINITY);
                        if best.as_ref().is_none_or(|(_, tb)| t < *tb) {
                            best = Some((profile, t));
                        }
                    }
                    Some(why) if round == 0 => {
                        return Err(TimingError::Solver(format!("jerk-limited timing: {why}")))
                    }
                    Some(_) => break,
                }
            }
            Err(e) if round == 0 => return Err(solver_error(e)),
            Err(_) => break,
        }
    }
    let (a, b, stationary) = best.expect("round 0 solved or returned").0.into_parts();
    let (_, t) = s_to_t_topp3(&sigma, (&a, &b, stationary), 0.0).map_err(solver_error)?;
    Ok(Profile {
        length,
        s: sigma,
        a,
        b,
        stationary,
        t,
    })
}

/// Largest relative defect of copp's interval dynamics `a_{k+1} = a_k + (b_k + b_{k+1}) Δ_k`
/// that a profile may have (solved ones show 1e-11).
pub const MAX_DYNAMICS_DEFECT: f64 = 1e-8;

/// Why a returned profile is unusable: wrong length, not finite, a negative `a`, or ordinary
/// intervals whose ends break the interval dynamics by more than [`MAX_DYNAMICS_DEFECT`]
/// (relative to the largest `a`); `None` when usable.
fn profile_defect(
    sigma: &[f64],
    a: &[f64],
    b: &[f64],
    stationary: (usize, usize),
) -> Option<String> {
    let n = sigma.len();
    if a.len() != n || b.len() != n || a.iter().chain(b).any(|v| !v.is_finite()) {
        return Some("the solver returned an invalid profile".into());
    }
    let a_max = a.iter().cloned().fold(0.0, f64::max);
    if a_max <= 0.0 || a.iter().any(|&v| v < 0.0) {
        return Some("the solver returned a profile with ṡ² < 0 or no motion".into());
    }
    let mut worst = (stationary.0..(n - 1).saturating_sub(stationary.1))
        .map(|k| (a[k + 1] - a[k] - (b[k] + b[k + 1]) * (sigma[k + 1] - sigma[k])).abs())
        .fold(0.0, f64::max);
    // At rest at both ends, and the constant-s⃛ blocks from and to rest: `s = K t³` gives
    // `3 Δ b = 2 a` at the head block's end and `3 Δ b = −2 a` at the tail block's start.
    worst = worst
        .max(a[0].abs())
        .max(b[0].abs())
        .max(a[n - 1].abs())
        .max(b[n - 1].abs());
    let (head, tail) = stationary;
    if head > 0 {
        worst = worst.max((3.0 * (sigma[head] - sigma[0]) * b[head] - 2.0 * a[head]).abs());
    }
    if tail > 0 {
        let k = n - 1 - tail;
        worst = worst.max((3.0 * (sigma[n - 1] - sigma[k]) * b[k] + 2.0 * a[k]).abs());
    }
    let worst = worst / a_max;
    (worst > MAX_DYNAMICS_DEFECT).then(|| {
        format!("the solver's profile breaks the interval dynamics by {worst:.1e} (relative)")
    })
}

impl Profile {
    /// Duration in the solver's clock, s.
    pub fn duration_s(&self) -> f64 {
        *self.t.last().expect("a grid")
    }

    /// `ṡ² = L² σ̇²` at the stations.
    pub fn sd_squared(&self) -> Vec<f64> {
        self.a
            .iter()
            .map(|a| a * self.length * self.length)
            .collect()
    }

    /// `s(τ)` at the solver times `tau` (increasing, within `[0, duration]`).
    pub fn positions(&self, tau: &[f64]) -> Result<Vec<f64>, TimingError> {
        if tau.is_empty() {
            return Ok(Vec::new());
        }
        let s = t_to_s_topp3(
            &self.s,
            (&self.a, &self.b, self.stationary),
            &self.t,
            InterpolationMode::NonUniformTimeGrid(tau),
        )
        .map_err(solver_error)?;
        if s.len() != tau.len() || s.iter().any(|v| !v.is_finite()) {
            return Err(TimingError::Solver(
                "jerk-limited timing: s(t) outside the profile".into(),
            ));
        }
        Ok(s.iter().map(|x| x * self.length).collect())
    }

    /// `(ṡ, s̈, s⃛)` at `s` on interval `k` (`s_k ≤ s ≤ s_{k+1}`), by copp's model of the
    /// interval: constant `s⃛` in the stationary blocks at the ends, constant `db/ds`
    /// elsewhere, anchored where copp anchors it.
    pub fn state(&self, k: usize, s: f64) -> PathState {
        let (sd, sdd, sddd) = self.state_sigma(k, s / self.length);
        (sd * self.length, sdd * self.length, sddd * self.length)
    }

    /// `(σ̇, σ̈, σ⃛)` at `σ` on interval `k`.
    fn state_sigma(&self, k: usize, s: f64) -> PathState {
        let n = self.s.len() - 1;
        let (head, tail) = self.stationary;
        if k < head {
            // s − s_0 = K t³ from rest, K fixed by the block's end (copp's `d3u_over_6`).
            let (s0, sh) = (self.s[0], self.s[head]);
            let ah = self.a[head];
            let kk = ah.sqrt() * ah / (27.0 * (sh - s0).powi(2));
            let t = ((s - s0).max(0.0) / kk).cbrt();
            return (3.0 * kk * t * t, 6.0 * kk * t, 6.0 * kk);
        }
        if k >= n - tail {
            let (st, sf) = (self.s[n - tail], self.s[n]);
            let at = self.a[n - tail];
            let kk = at.sqrt() * at / (27.0 * (sf - st).powi(2));
            let tau = ((sf - s).max(0.0) / kk).cbrt();
            return (3.0 * kk * tau * tau, -6.0 * kk * tau, 6.0 * kk);
        }
        let h = self.s[k + 1] - self.s[k];
        let c = (self.b[k + 1] - self.b[k]) / h;
        let last_ordinary = k + 1 == n - tail;
        let right = self.a[k] > 0.0 && (self.a[k + 1] == 0.0 || last_ordinary);
        let (a, b) = if right {
            let r = self.s[k + 1] - s;
            (
                self.a[k + 1] - 2.0 * self.b[k + 1] * r + c * r * r,
                self.b[k + 1] - c * r,
            )
        } else {
            let r = s - self.s[k];
            (
                self.a[k] + 2.0 * self.b[k] * r + c * r * r,
                self.b[k] + c * r,
            )
        };
        let sd = a.max(0.0).sqrt();
        (sd, b, c * sd)
    }
}

/// Joint velocity, acceleration and jerk at `s` on spline piece `piece`, for the path state
/// `(ṡ, s̈, s⃛)`, written into the three slices.
pub(super) fn joint_derivatives(
    spline: &CubicSpline,
    piece: usize,
    s: f64,
    state: PathState,
    q: &mut [f64],
    out: [&mut [f64]; 3],
) {
    let (sd, sdd, sddd) = state;
    let [qd, qdd, qddd] = out;
    // q' and q'' into the velocity and acceleration slices first, then scaled in place.
    spline.eval_on_piece(piece, s, q, qd, qdd);
    for j in 0..spline.dof() {
        let (d1, d2, d3) = (qd[j], qdd[j], spline.third_on_piece(piece, j));
        qd[j] = d1 * sd;
        qdd[j] = d2 * sd * sd + d1 * sdd;
        qddd[j] = d3 * sd * sd * sd + 3.0 * d2 * sd * sdd + d1 * sddd;
    }
}

/// The largest limit ratio `max(|q̇_j|/v_j, √(|q̈_j|/a_j), ∛(|q⃛_j|/J_j))` of the continuous
/// trajectory, at [`CHECK_POINTS`] points of every interval.
pub(super) fn peak_ratio(
    spline: &CubicSpline,
    interval_piece: &[usize],
    profile: &Profile,
    v_max: &[f64],
    a_max: &[f64],
    j_max: &[f64],
) -> f64 {
    let dof = spline.dof();
    let mut q = vec![0.0; dof];
    let (mut qd, mut qdd, mut qddd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let mut worst: f64 = 0.0;
    for (k, &piece) in interval_piece.iter().enumerate() {
        let (s0, s1) = (
            profile.s[k] * profile.length,
            profile.s[k + 1] * profile.length,
        );
        for p in 0..CHECK_POINTS {
            let s = s0 + (s1 - s0) * p as f64 / (CHECK_POINTS - 1) as f64;
            let state = profile.state(k, s);
            joint_derivatives(
                spline,
                piece,
                s,
                state,
                &mut q,
                [&mut qd, &mut qdd, &mut qddd],
            );
            for j in 0..dof {
                worst = worst
                    .max(qd[j].abs() / v_max[j])
                    .max((qdd[j].abs() / a_max[j]).sqrt())
                    .max((qddd[j].abs() / j_max[j]).cbrt());
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::profile_defect;

    #[test]
    fn profiles_that_break_the_interval_dynamics_are_refused() {
        // On a uniform grid of 4 intervals (Δ = 0.25) from rest to rest: the head block's
        // `3 Δ b_1 = 2 a_1`, the ordinary intervals' `a_{k+1} = a_k + (b_k + b_{k+1}) Δ`, and
        // the tail block's `3 Δ b_3 = −2 a_3`.
        let sigma = [0.0, 0.25, 0.5, 0.75, 1.0];
        let b = [0.0, 0.8, 0.0, -0.8, 0.0];
        let a = vec![0.0, 0.3, 0.5, 0.3, 0.0];
        // One stationary interval at each end, as copp returns from rest to rest.
        assert_eq!(profile_defect(&sigma, &a, &b, (1, 1)), None);
        let mut broken = a.clone();
        broken[2] *= 1.0 + 1e-6;
        assert!(profile_defect(&sigma, &broken, &b, (1, 1))
            .unwrap()
            .contains("interval dynamics"));
        // The end blocks' equalities broken, the ordinary intervals' kept.
        let blocks = [0.0, 0.9, -0.1, -0.7, 0.0];
        assert!(profile_defect(&sigma, &a, &blocks, (1, 1)).is_some());
        let mut moving_end = a.clone();
        moving_end[4] = 1e-3;
        assert!(profile_defect(&sigma, &moving_end, &b, (1, 1)).is_some());
        let mut negative = a.clone();
        negative[2] = -1e-9;
        assert!(profile_defect(&sigma, &negative, &b, (1, 1)).is_some());
        assert!(profile_defect(&sigma, &a[..4], &b, (1, 1)).is_some());
        let mut nan = a;
        nan[1] = f64::NAN;
        assert!(profile_defect(&sigma, &nan, &b, (1, 1)).is_some());
    }
}
