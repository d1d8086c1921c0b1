//! Key-point selection and the paper's key-point smoothing ("11 critical points", Fig. 11).

use nalgebra::SVector;

use crate::interpolate::{interpolate, InterpolationOptions};
use crate::params::dedup_points;
use crate::{NurbsCurve, NurbsError};

/// Options for [`keypoints_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeypointOptions {
    /// Share of the selection measure that comes from turning rather than arc length, in
    /// `[0, 1]` (default 0.3). 0 spaces key points evenly by arc length; higher values place
    /// more of them where the path turns.
    pub turning_share: f64,
    /// Half-width, in points, of the window over which the turning at a point is measured
    /// (default 2): the angle between `Q_i − Q_{i−w}` and `Q_{i+w} − Q_i`. A window above 1
    /// keeps single-sample jitter from looking like a corner.
    pub turning_window: usize,
}

impl Default for KeypointOptions {
    fn default() -> Self {
        Self {
            turning_share: 0.3,
            turning_window: 2,
        }
    }
}

/// [`keypoints_with`] with default options.
pub fn keypoints<const D: usize>(
    points: &[SVector<f64, D>],
    k: usize,
) -> Result<Vec<usize>, NurbsError> {
    keypoints_with(points, k, &KeypointOptions::default())
}

/// Indices (into `points`, strictly increasing) of `k` critical points, the first and last
/// always included. If there are at most `k` distinct points, all distinct indices are returned.
///
/// Measure: `M_i = (1 − τ) s_i / s_n + τ θ_i / θ_n`, with `s_i` the cumulative chord length and
/// `θ_i` the cumulative windowed turning angle (τ = `turning_share`; τ is ignored when the
/// path does not turn). Key point `j` is the point whose `M` is nearest `j/(k−1)`, kept
/// strictly increasing.
pub fn keypoints_with<const D: usize>(
    points: &[SVector<f64, D>],
    k: usize,
    opts: &KeypointOptions,
) -> Result<Vec<usize>, NurbsError> {
    if k < 2 {
        return Err(NurbsError::InvalidOption(format!(
            "k = {k}; need at least 2 key points"
        )));
    }
    if !(opts.turning_share.is_finite() && (0.0..=1.0).contains(&opts.turning_share)) {
        return Err(NurbsError::InvalidOption(format!(
            "turning_share {} not in [0, 1]",
            opts.turning_share
        )));
    }
    let (q, idx) = dedup_points(points)?;
    if q.len() < 2 {
        return Err(NurbsError::TooFewPoints {
            needed: 2,
            got: q.len(),
        });
    }
    let n = q.len();
    if n <= k {
        return Ok(idx);
    }
    let mut s = vec![0.0; n];
    for i in 1..n {
        s[i] = s[i - 1] + (q[i] - q[i - 1]).norm();
    }
    let w = opts.turning_window.max(1);
    let mut th = vec![0.0; n];
    for i in 1..n {
        let mut t = 0.0;
        if i + 1 < n {
            let a = q[i] - q[i.saturating_sub(w)];
            let b = q[(i + w).min(n - 1)] - q[i];
            let (na, nb) = (a.norm(), b.norm());
            if na > 0.0 && nb > 0.0 {
                t = (a.dot(&b) / (na * nb)).clamp(-1.0, 1.0).acos();
            }
        }
        th[i] = th[i - 1] + t;
    }
    let tau = if th[n - 1] > 0.0 {
        opts.turning_share
    } else {
        0.0
    };
    let meas: Vec<f64> = (0..n)
        .map(|i| {
            (1.0 - tau) * s[i] / s[n - 1]
                + if tau > 0.0 {
                    tau * th[i] / th[n - 1]
                } else {
                    0.0
                }
        })
        .collect();
    let mut out = Vec::with_capacity(k);
    out.push(0usize);
    let mut cursor = 0usize;
    for j in 1..k - 1 {
        let target = j as f64 / (k - 1) as f64;
        while cursor + 1 < n && meas[cursor + 1] < target {
            cursor += 1;
        }
        let mut pick = if cursor + 1 < n
            && (meas[cursor + 1] - target).abs() < (target - meas[cursor]).abs()
        {
            cursor + 1
        } else {
            cursor
        };
        let prev = *out.last().unwrap_or(&0);
        // Keep strictly increasing and leave room for the remaining picks and the last point.
        let remaining = k - 1 - j;
        pick = pick.max(prev + 1).min(n - 1 - remaining);
        out.push(pick);
    }
    out.push(n - 1);
    Ok(out.into_iter().map(|i| idx[i]).collect())
}

/// Key-point smoothing: pick `k` key points ([`keypoints`]; the paper uses `k = 11`) and
/// interpolate them with `opts` ([`interpolate`]; with the default options NB §9.2.1's
/// averaged knots, *not* the paper's Eq. 23–26 — see [`smooth_keypoints_paper`]). The paper
/// does not say how its 11 "critical points" are chosen: the selection rule of [`keypoints`]
/// (arc length blended with windowed turning) is our own.
pub fn smooth_keypoints<const D: usize>(
    points: &[SVector<f64, D>],
    k: usize,
    opts: &InterpolationOptions<D>,
) -> Result<NurbsCurve<D>, NurbsError> {
    let idx = keypoints(points, k)?;
    let sel: Vec<SVector<f64, D>> = idx.iter().map(|&i| points[i]).collect();
    interpolate(&sel, opts)
}

/// The paper's form of key-point smoothing: the `k` key points of [`keypoints`] (our selection
/// rule) interpolated by the paper's Eq. 23–26 — chord-length parameters (Eq. 24) as the
/// interior knots (Eq. 23) and the two end tangents `p'_0`, `p'_n` as extra conditions (Eq. 25,
/// `n + 3` control points, Eq. 26). The paper does not say where its end tangents come from;
/// we take the Bessel estimate (NB Eq. 9.30–9.31: the tangent at the end of the parabola through
/// the first, resp. last, three key points in chord-length parameters), or the chord for two.
pub fn smooth_keypoints_paper<const D: usize>(
    points: &[SVector<f64, D>],
    k: usize,
) -> Result<NurbsCurve<D>, NurbsError> {
    let idx = keypoints(points, k)?;
    let sel: Vec<SVector<f64, D>> = idx.iter().map(|&i| points[i]).collect();
    let opts = InterpolationOptions {
        end_tangents: Some(bessel_end_tangents(&sel)),
        ..InterpolationOptions::default()
    };
    interpolate(&sel, &opts)
}

/// Bessel end tangents (NB Eq. 9.30–9.31) of points with distinct neighbours: at each end the
/// derivative of the parabola through the three end points, chord-length parametrised.
pub fn bessel_end_tangents<const D: usize>(
    q: &[SVector<f64, D>],
) -> (SVector<f64, D>, SVector<f64, D>) {
    let n = q.len();
    if n < 3 {
        let d = q[n - 1] - q[0];
        return (d, d);
    }
    // Parabola through (0, a), (h1, b), (h1 + h2, c): derivative at 0 and at h1 + h2.
    let end = |a: SVector<f64, D>, b: SVector<f64, D>, c: SVector<f64, D>| {
        let (h1, h2) = ((b - a).norm(), (c - b).norm());
        let (d1, d2) = ((b - a) / h1, (c - b) / h2);
        // at the first point: (1 + h1/(h1+h2))·d1 − h1/(h1+h2)·d2
        let w = h1 / (h1 + h2);
        (1.0 + w) * d1 - w * d2
    };
    let t0 = end(q[0], q[1], q[2]);
    let tn = -end(q[n - 1], q[n - 2], q[n - 3]);
    (t0, tn)
}
