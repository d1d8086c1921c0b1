//! Least-squares approximation with pinned ends (NB §9.4.1) and an optional bending penalty.

use nalgebra::SVector;

use crate::banded::BandMatrix;
use crate::basis::{basis_funs, ders_basis_funs, find_span, MAX_DEGREE, MAX_DERIV, ORDER_BUF};
use crate::interpolate::{interpolate, InterpolationOptions};
use crate::params::{dedup_points, parameters, Parametrization};
use crate::{NurbsCurve, NurbsError};

/// What [`approximate`] aims for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ApproximationTarget {
    /// Exactly this many control points (`degree + 1 ..= points`; the upper end is interpolation).
    ControlPoints(usize),
    /// The fewest control points whose fit has max error `max_k |Q_k − C(ū_k)| <= tolerance`
    /// (in the points' units). Found by doubling then bisection on the count. A tolerance below
    /// the data's noise fits the noise: prefer [`ApproximationTarget::NoiseLevel`] for measured
    /// or policy paths.
    Tolerance(f64),
    /// The default. The fewest control points whose RMS residual is at most the data's own noise
    /// level (the discrepancy principle): `rms_error <= max(σ̂ √D, floor)`, with `σ̂` the
    /// per-coordinate noise estimated by [`noise_sigma`] and `floor` (points' units, ≥ 0) a lower
    /// bound on how closely to fit. A fit closer than the noise would follow it.
    NoiseLevel {
        /// Smallest RMS residual aimed for, however clean the data (default 1e-4, 0.1 mm).
        floor: f64,
    },
}

/// Options for [`approximate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproximationOptions {
    /// Degree `p` (default 3). Lowered to `points − 1` for fewer points.
    pub degree: usize,
    /// Control-point count, tolerance or noise level (default `NoiseLevel { floor: 1e-4 }`).
    pub target: ApproximationTarget,
    /// Parameters of the data points (default chord length).
    pub parametrization: Parametrization,
    /// Bending penalty weight `λ >= 0` (default 0): minimises
    /// `Σ_k |Q_k − C(ū_k)|² + λ · n_pts · ∫_0^1 |C''(u)|² du`. The `n_pts` factor makes `λ`
    /// independent of the number of points; `λ ≈ 1e-6..1e-4` is mild to strong for metre-scale
    /// paths. With a `Tolerance` or `NoiseLevel` target the control-point count is chosen on the
    /// unpenalised fit and the penalty is then applied at that count, so a larger `λ` always
    /// gives a curve that bends less (it never buys its tolerance back with more control
    /// points); the report's errors are those of the penalised curve and may exceed the target.
    pub smoothing: f64,
}

impl Default for ApproximationOptions {
    fn default() -> Self {
        Self {
            degree: 3,
            target: ApproximationTarget::NoiseLevel { floor: 1e-4 },
            parametrization: Parametrization::ChordLength,
            smoothing: 0.0,
        }
    }
}

/// A fit and its diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproximationReport<const D: usize> {
    /// The fitted curve (non-rational, weights 1; ends pinned at the first and last point).
    pub curve: NurbsCurve<D>,
    /// `max_k |Q_k − C(ū_k)|` over the de-duplicated points (points' units).
    pub max_error: f64,
    /// Root-mean-square of the same residuals.
    pub rms_error: f64,
    /// Parameters `ū_k` assigned to the de-duplicated points.
    pub params: Vec<f64>,
    /// Number of fits tried (1 for a fixed count).
    pub fits_tried: usize,
}

/// Least-squares fit (see [`approximate_with_report`]); returns only the curve.
pub fn approximate<const D: usize>(
    points: &[SVector<f64, D>],
    opts: &ApproximationOptions,
) -> Result<NurbsCurve<D>, NurbsError> {
    approximate_with_report(points, opts).map(|r| r.curve)
}

/// Least-squares approximation with `C(0) = Q_0`, `C(1) = Q_m` (NB §9.4.1, Eq. 9.63–9.67, knots
/// Eq. 9.68–9.69). The normal matrix `NᵀN (+ λ n_pts K)` is banded with half-bandwidth `p`, so a
/// fit costs O(m p² + n p²). Input cleaning as in [`crate::interpolate`].
pub fn approximate_with_report<const D: usize>(
    points: &[SVector<f64, D>],
    opts: &ApproximationOptions,
) -> Result<ApproximationReport<D>, NurbsError> {
    if opts.degree == 0 || opts.degree > MAX_DEGREE {
        return Err(NurbsError::InvalidDegree {
            degree: opts.degree,
            max: MAX_DEGREE,
        });
    }
    if !(opts.smoothing.is_finite() && opts.smoothing >= 0.0) {
        return Err(NurbsError::InvalidOption(format!(
            "smoothing {} must be finite and >= 0",
            opts.smoothing
        )));
    }
    let (q, _) = dedup_points(points)?;
    if q.len() < 2 {
        return Err(NurbsError::TooFewPoints {
            needed: 2,
            got: q.len(),
        });
    }
    let p = opts.degree.min(q.len() - 1);
    let ubar = parameters(&q, opts.parametrization)?;
    let lambda = opts.smoothing * q.len() as f64;
    let m1 = q.len();
    match opts.target {
        ApproximationTarget::ControlPoints(c) => {
            if c < p + 1 || c > m1 {
                return Err(NurbsError::InvalidOption(format!(
                    "{c} control points; need {}..={m1}",
                    p + 1
                )));
            }
            let curve = fit(&q, &ubar, p, c, lambda, opts.parametrization)?;
            Ok(report(curve, &q, ubar, 1))
        }
        ApproximationTarget::Tolerance(tol) => {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(NurbsError::InvalidOption(format!(
                    "tolerance {tol} must be finite and > 0"
                )));
            }
            let c = fewest_control_points(&q, &ubar, p, opts.parametrization, tol, false)?;
            finish(&q, ubar, p, c, lambda, opts.parametrization)
        }
        ApproximationTarget::NoiseLevel { floor } => {
            if !(floor.is_finite() && floor >= 0.0) {
                return Err(NurbsError::InvalidOption(format!(
                    "noise-level floor {floor} must be finite and >= 0"
                )));
            }
            let aim = (noise_sigma(&q) * (D as f64).sqrt()).max(floor);
            let c = if aim > 0.0 {
                fewest_control_points(&q, &ubar, p, opts.parametrization, aim, true)?
            } else {
                (m1, 0) // noise-free and no floor: interpolate
            };
            finish(&q, ubar, p, c, lambda, opts.parametrization)
        }
    }
}

/// The penalised fit at `c` control points and its report (`fits_tried` counts the search).
fn finish<const D: usize>(
    q: &[SVector<f64, D>],
    ubar: Vec<f64>,
    p: usize,
    (c, tried): (usize, usize),
    lambda: f64,
    param: Parametrization,
) -> Result<ApproximationReport<D>, NurbsError> {
    let curve = fit(q, &ubar, p, c, lambda, param)?;
    Ok(report(curve, q, ubar, tried + usize::from(lambda > 0.0)))
}

/// The fewest control points (doubling, then bisection) whose *unpenalised* fit has max error
/// (or, with `rms`, RMS error) `<= aim`; with the number of fits tried.
fn fewest_control_points<const D: usize>(
    q: &[SVector<f64, D>],
    ubar: &[f64],
    p: usize,
    param: Parametrization,
    aim: f64,
    rms: bool,
) -> Result<(usize, usize), NurbsError> {
    let m1 = q.len();
    let tried = std::cell::Cell::new(0);
    let attempt = |c: usize| -> Result<f64, NurbsError> {
        tried.set(tried.get() + 1);
        let curve = fit(q, ubar, p, c, 0.0, param)?;
        let r = report(curve, q, ubar.to_vec(), 0);
        Ok(if rms { r.rms_error } else { r.max_error })
    };
    let mut lo = p + 1; // largest count known to fail (or the minimum)
    let e0 = attempt(lo)?;
    if e0 <= aim {
        return Ok((lo, tried.get()));
    }
    let mut best = e0;
    let mut hi = lo;
    loop {
        if hi == m1 {
            return Err(NurbsError::ToleranceUnreachable {
                tolerance: aim,
                best,
            });
        }
        hi = (hi * 2).min(m1);
        let e = attempt(hi)?;
        best = best.min(e);
        if e <= aim {
            break;
        }
        lo = hi;
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if attempt(mid)? <= aim {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((hi, tried.get()))
}

/// Per-coordinate noise `σ̂` of points sampled along a smooth curve: each interior point's offset
/// from the midpoint of its neighbours, `e_k = Q_k − (Q_{k−1} + Q_{k+1})/2`, has covariance
/// `1.5 σ² I` under independent noise (plus `h²C''/4` from the curve itself, small for dense
/// samples), so `σ̂² = median |e_k|² / (1.5 · med χ²_D)` (median of χ²_D by Wilson–Hilferty).
/// The median keeps a few genuine corners from passing for noise. 0 for fewer than 3 points.
pub fn noise_sigma<const D: usize>(points: &[SVector<f64, D>]) -> f64 {
    if points.len() < 3 {
        return 0.0;
    }
    let mut e2: Vec<f64> = points
        .windows(3)
        .map(|w| (w[1] - 0.5 * (w[0] + w[2])).norm_squared())
        .collect();
    e2.sort_by(f64::total_cmp);
    let n = e2.len();
    let med = if n % 2 == 1 {
        e2[n / 2]
    } else {
        0.5 * (e2[n / 2 - 1] + e2[n / 2])
    };
    let d = D as f64;
    let chi2_median = d * (1.0 - 2.0 / (9.0 * d)).powi(3);
    (med / (1.5 * chi2_median)).sqrt()
}

fn report<const D: usize>(
    curve: NurbsCurve<D>,
    q: &[SVector<f64, D>],
    ubar: Vec<f64>,
    fits_tried: usize,
) -> ApproximationReport<D> {
    let mut ev = curve.evaluator();
    let (mut mx, mut ss) = (0.0_f64, 0.0);
    for (p, &u) in q.iter().zip(&ubar) {
        let e = (ev.point(u) - p).norm();
        mx = mx.max(e);
        ss += e * e;
    }
    let rms = (ss / q.len() as f64).sqrt();
    ApproximationReport {
        curve,
        max_error: mx,
        rms_error: rms,
        params: ubar,
        fits_tried,
    }
}

/// Knots for `n + 1` control points and `m + 1` data points: the averaged knots (NB Eq. 9.8) of
/// `n + 1` virtual parameters `v_i = ū(i·m/n)` (ū linearly interpolated at fractional indices).
/// Like NB Eq. 9.68–9.69 this puts data in every knot span, and in addition satisfies the
/// Schoenberg–Whitney condition for the *interior* points (data point `round(i·m/n)` lies in the
/// support of `N_i`, strictly increasing in `i`), so the pinned-end normal matrix is
/// non-singular for every count up to `m + 1`; NB Eq. 9.69 alone is singular for counts near `m`.
fn approximation_knots(ubar: &[f64], p: usize, n_ctrl: usize) -> Vec<f64> {
    let m = ubar.len() - 1;
    let n = n_ctrl - 1;
    let virt: Vec<f64> = (0..=n)
        .map(|i| {
            if i == n {
                return 1.0;
            }
            let x = i as f64 * m as f64 / n as f64;
            let k = (x.floor() as usize).min(m - 1);
            let a = x - k as f64;
            (1.0 - a) * ubar[k] + a * ubar[k + 1]
        })
        .collect();
    crate::interpolate::averaged_knots(&virt, p)
}

/// 5-point Gauss–Legendre nodes and weights on [-1, 1] (exact to degree 9, so the penalty
/// Gram matrix is exact for `p <= 5`).
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

fn fit<const D: usize>(
    q: &[SVector<f64, D>],
    ubar: &[f64],
    p: usize,
    n_ctrl: usize,
    lambda: f64,
    param: Parametrization,
) -> Result<NurbsCurve<D>, NurbsError> {
    if n_ctrl == q.len() {
        let o = InterpolationOptions {
            degree: p,
            parametrization: param,
            end_tangents: None,
        };
        return interpolate(q, &o);
    }
    let n = n_ctrl - 1;
    let knots = approximation_knots(ubar, p, n_ctrl);
    let (q0, qm) = (q[0], q[q.len() - 1]);
    let unknowns = n - 1; // P_1..P_{n-1}
    let mut ctrl = Vec::with_capacity(n_ctrl);
    ctrl.push(q0);
    if unknowns > 0 {
        let mut a = BandMatrix::zeros(unknowns, p, p);
        let mut rhs = vec![SVector::<f64, D>::zeros(); unknowns];
        let mut nb = [0.0; ORDER_BUF];
        for (k, (qk, &u)) in q.iter().zip(ubar).enumerate().take(q.len() - 1).skip(1) {
            let _ = k;
            let s = find_span(p, &knots, u);
            basis_funs(s, u, p, &knots, &mut nb);
            // R_k = Q_k − N_0(ū_k) Q_0 − N_n(ū_k) Q_m (NB Eq. 9.63).
            let mut r = *qk;
            for j in 0..=p {
                let col = s - p + j;
                if col == 0 {
                    r -= q0 * nb[j];
                } else if col == n {
                    r -= qm * nb[j];
                }
            }
            for ja in 0..=p {
                let ca = s - p + ja;
                if ca == 0 || ca == n {
                    continue;
                }
                rhs[ca - 1] += r * nb[ja];
                for jb in 0..=p {
                    let cb = s - p + jb;
                    if cb == 0 || cb == n {
                        continue;
                    }
                    a.add(ca - 1, cb - 1, nb[ja] * nb[jb]);
                }
            }
        }
        if lambda > 0.0 && p >= 2 {
            let mut nd = [[0.0; ORDER_BUF]; MAX_DERIV + 1];
            for s in p..=n {
                let (ua, ub) = (knots[s], knots[s + 1]);
                if ub <= ua {
                    continue;
                }
                let h = 0.5 * (ub - ua);
                for (x, w) in GL5 {
                    let u = ua + h * (x + 1.0);
                    ders_basis_funs(s, u, p, 2, &knots, &mut nd);
                    let wt = lambda * w * h;
                    for ja in 0..=p {
                        let ca = s - p + ja;
                        if ca == 0 || ca == n {
                            continue;
                        }
                        for jb in 0..=p {
                            let cb = s - p + jb;
                            let v = wt * nd[2][ja] * nd[2][jb];
                            if cb == 0 {
                                rhs[ca - 1] -= q0 * v;
                            } else if cb == n {
                                rhs[ca - 1] -= qm * v;
                            } else {
                                a.add(ca - 1, cb - 1, v);
                            }
                        }
                    }
                }
            }
        }
        a.solve_in_place(&mut rhs)?;
        ctrl.extend(rhs);
    }
    ctrl.push(qm);
    NurbsCurve::non_rational(p, knots, ctrl)
}
