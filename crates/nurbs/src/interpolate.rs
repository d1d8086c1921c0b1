//! Global curve interpolation (NB §9.2.1–9.2.2; paper Eq. 23–26) as a banded solve.

use nalgebra::SVector;

use crate::banded::BandMatrix;
use crate::basis::{basis_funs, find_span, MAX_DEGREE, ORDER_BUF};
use crate::params::{dedup_points, parameters, Parametrization};
use crate::{NurbsCurve, NurbsError};

/// Options for [`interpolate`].
#[derive(Debug, Clone, PartialEq)]
pub struct InterpolationOptions<const D: usize> {
    /// Degree `p` (default 3, cubic). Lowered to `points − 1` when there are fewer points.
    pub degree: usize,
    /// Parameter assignment (default chord length, paper Eq. 24).
    pub parametrization: Parametrization,
    /// Optional end tangent *directions* `(D_0, D_n)` (any non-zero length). They are normalised
    /// and scaled by the total chord length `d`, so `C'(0) = d·D_0/|D_0|` (NB §9.2.2). With
    /// tangents the curve has `n + 3` control points; for `p = 3` the knots are the data
    /// parameters themselves (paper Eq. 23–26, the tridiagonal system of NB A9.2-style), for
    /// other degrees NB Eq. 9.22. Default `None`: NB §9.2.1 with averaged knots (Eq. 9.8).
    pub end_tangents: Option<(SVector<f64, D>, SVector<f64, D>)>,
}

impl<const D: usize> Default for InterpolationOptions<D> {
    fn default() -> Self {
        Self {
            degree: 3,
            parametrization: Parametrization::ChordLength,
            end_tangents: None,
        }
    }
}

/// Clamped averaged knot vector (NB Eq. 9.8): `u_{j+p} = (1/p) Σ_{i=j}^{j+p-1} ū_i`,
/// `j = 1..n-p`, for `n + 1` parameters.
pub(crate) fn averaged_knots(ubar: &[f64], p: usize) -> Vec<f64> {
    let n = ubar.len() - 1;
    let mut k = Vec::with_capacity(n + p + 2);
    k.extend(std::iter::repeat_n(0.0, p + 1));
    // Running window sum for O(n).
    let mut sum: f64 = ubar[1..=p.min(n)].iter().sum();
    for j in 1..=n.saturating_sub(p) {
        if j > 1 {
            sum += ubar[j + p - 1] - ubar[j - 1];
        }
        k.push(sum / p as f64);
    }
    k.extend(std::iter::repeat_n(1.0, p + 1));
    k
}

/// Interpolates `points` with a clamped B-spline (all weights 1) that passes through every
/// distinct point: `C(ū_k) = Q_k`.
///
/// Consecutive duplicates are dropped first ([`dedup_points`]); fewer than `degree + 1` distinct
/// points lower the degree; one distinct point is [`NurbsError::TooFewPoints`]. Collinear points
/// with chord-length parameters give an exact straight line: the data are then an affine
/// function of `ū`, which clamped B-splines reproduce exactly (linear precision, Greville
/// abscissae), and the interpolant is unique. The collocation system `N P = Q` (NB Eq. 9.7;
/// with end tangents, the extra rows of Eq. 9.21 / paper Eq. 25–26) is banded and solved in
/// O(n p²) time and O(n p) memory.
pub fn interpolate<const D: usize>(
    points: &[SVector<f64, D>],
    opts: &InterpolationOptions<D>,
) -> Result<NurbsCurve<D>, NurbsError> {
    if opts.degree == 0 || opts.degree > MAX_DEGREE {
        return Err(NurbsError::InvalidDegree {
            degree: opts.degree,
            max: MAX_DEGREE,
        });
    }
    let (q, _) = dedup_points(points)?;
    if q.len() < 2 {
        return Err(NurbsError::TooFewPoints {
            needed: 2,
            got: q.len(),
        });
    }
    let ubar = parameters(&q, opts.parametrization)?;
    match &opts.end_tangents {
        None => interpolate_plain(&q, &ubar, opts.degree.min(q.len() - 1)),
        Some((d0, dn)) => {
            for (i, d) in [d0, dn].into_iter().enumerate() {
                if d.iter().any(|c| !c.is_finite()) {
                    return Err(NurbsError::NonFinite {
                        what: "end_tangents",
                        index: i,
                    });
                }
                if !(d.norm() > 0.0) {
                    return Err(NurbsError::InvalidOption("zero end tangent".into()));
                }
            }
            let chord: f64 = q.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            let d0 = d0.normalize() * chord;
            let dn = dn.normalize() * chord;
            // n + 3 control points allow degree up to n + 2 = points + 1.
            let p = opts.degree.min(q.len() + 1);
            interpolate_tangents(&q, &ubar, p, d0, dn)
        }
    }
}

/// Fills the band rows of a collocation system and solves it.
fn solve_rows<const D: usize>(
    n_ctrl: usize,
    p: usize,
    knots: &[f64],
    rows: &[(f64, usize)],
    special: &[(usize, [(usize, f64); 2])],
    mut rhs: Vec<SVector<f64, D>>,
) -> Result<Vec<SVector<f64, D>>, NurbsError> {
    // Bandwidths from the actual row structure.
    let mut spans = Vec::with_capacity(rows.len());
    let (mut kl, mut ku) = (1usize, 1usize);
    // Rows come with sorted parameters: advance the span instead of searching (O(1) amortised).
    let last_span = knots.len() - p - 2;
    let mut s = p;
    for &(u, row) in rows {
        if u < knots[s] || s > last_span {
            s = find_span(p, knots, u);
        }
        while s < last_span && u >= knots[s + 1] {
            s += 1;
        }
        spans.push(s);
        kl = kl.max(row.saturating_sub(s - p));
        ku = ku.max(s.saturating_sub(row));
    }
    let mut a = BandMatrix::zeros(n_ctrl, kl, ku);
    let mut nb = [0.0; ORDER_BUF];
    for (&(u, row), &s) in rows.iter().zip(&spans) {
        basis_funs(s, u, p, knots, &mut nb);
        for (j, v) in nb.iter().enumerate().take(p + 1) {
            if *v != 0.0 {
                a.set(row, s - p + j, *v);
            }
        }
    }
    for &(row, entries) in special {
        for (col, v) in entries {
            a.set(row, col, v);
        }
    }
    a.solve_in_place(&mut rhs)?;
    Ok(rhs)
}

fn interpolate_plain<const D: usize>(
    q: &[SVector<f64, D>],
    ubar: &[f64],
    p: usize,
) -> Result<NurbsCurve<D>, NurbsError> {
    let knots = averaged_knots(ubar, p);
    let rows: Vec<(f64, usize)> = ubar.iter().copied().zip(0..).collect();
    let ctrl = solve_rows(q.len(), p, &knots, &rows, &[], q.to_vec())?;
    let mut ctrl = ctrl;
    // The end conditions are exact: C(0) = P_0, C(1) = P_n.
    ctrl[0] = q[0];
    let last = q.len() - 1;
    ctrl[last] = q[last];
    NurbsCurve::non_rational(p, knots, ctrl)
}

fn interpolate_tangents<const D: usize>(
    q: &[SVector<f64, D>],
    ubar: &[f64],
    p: usize,
    d0: SVector<f64, D>,
    dn: SVector<f64, D>,
) -> Result<NurbsCurve<D>, NurbsError> {
    let n = q.len() - 1;
    let n_ctrl = n + 3;
    let mut knots = Vec::with_capacity(n_ctrl + p + 1);
    knots.extend(std::iter::repeat_n(0.0, p + 1));
    if p == 3 {
        // Paper Eq. 23-24: the interior knots are the data parameters ū_1..ū_{n-1}.
        knots.extend_from_slice(&ubar[1..n]);
    } else {
        // NB Eq. 9.22: u_{j+p+1} = (1/p) Σ_{i=j}^{j+p-1} ū_i, j = 0..n-p+1.
        for j in 0..(n + 2).saturating_sub(p) {
            let s: f64 = ubar[j..j + p].iter().sum();
            knots.push(s / p as f64);
        }
    }
    knots.extend(std::iter::repeat_n(1.0, p + 1));
    if knots.len() != n_ctrl + p + 1 {
        return Err(NurbsError::InvalidOption(format!(
            "degree {p} too high for {} points with end tangents",
            n + 1
        )));
    }
    // Rows: 0: P_0 = Q_0; 1: (p/u_{p+1})(P_1 - P_0) = D_0; 2..=n: C(ū_k) = Q_k, k = 1..n-1;
    // n+1: (p/(1-u_{m-p-1}))(P_{n+2} - P_{n+1}) = D_n; n+2: P_{n+2} = Q_n (NB Eq. 9.11-9.13).
    let m = knots.len() - 1;
    let a0 = p as f64 / knots[p + 1];
    let an = p as f64 / (1.0 - knots[m - p - 1]);
    let rows: Vec<(f64, usize)> = (1..n).map(|k| (ubar[k], k + 1)).collect();
    let special = [
        (0, [(0, 1.0), (1, 0.0)]),
        (1, [(0, -a0), (1, a0)]),
        (n + 1, [(n + 1, -an), (n + 2, an)]),
        (n + 2, [(n + 1, 0.0), (n + 2, 1.0)]),
    ];
    let mut rhs = Vec::with_capacity(n_ctrl);
    rhs.push(q[0]);
    rhs.push(d0);
    rhs.extend_from_slice(&q[1..n]);
    rhs.push(dn);
    rhs.push(q[n]);
    let ctrl = solve_rows(n_ctrl, p, &knots, &rows, &special, rhs)?;
    NurbsCurve::non_rational(p, knots, ctrl)
}
