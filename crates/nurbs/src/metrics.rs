//! Smoothness metrics for the paper's claims (Eq. 29–30) and a raw-vs-smoothed comparison.
//!
//! All polyline metrics work on a sequence of samples `c_0..c_m` (raw policy points, or points
//! of a curve sampled evenly in arc length with [`sample_by_arc_length`]).

use nalgebra::SVector;

use crate::timing::{ArcLengthTable, Sample};
use crate::NurbsCurve;

/// G0 (Eq. 29): the largest gap `|C_i(u_end) − C_{i+1}(u_start)|` between consecutive
/// polynomial segments, i.e. between the left and right limits at each interior knot, `L`.
/// A B-spline with interior multiplicity ≤ p is G0 by construction, so this is rounding-level.
pub fn g0_max_gap<const D: usize>(curve: &NurbsCurve<D>) -> f64 {
    let k = curve.knots();
    let p = curve.degree();
    let mut gap = 0.0_f64;
    for i in p + 1..k.len() - p - 1 {
        if k[i] > k[i - 1] {
            let u = k[i];
            // Left limit: evaluate with the previous span's polynomial.
            let left = curve.point_in_span(i - 1, u);
            let right = curve.point_in_span(i, u);
            gap = gap.max((left - right).norm());
        }
    }
    gap
}

/// G1 vectors (Eq. 30): `g_i = (c_{i+1} − c_i)/s_i` with `s_i = |c_{i+1} − c_i|` — the unit
/// chord direction between consecutive samples. Zero-length steps are skipped.
pub fn g1_vectors<const D: usize>(samples: &[SVector<f64, D>]) -> Vec<SVector<f64, D>> {
    samples
        .windows(2)
        .filter_map(|w| {
            let d = w[1] - w[0];
            let s = d.norm();
            (s > 0.0).then(|| d / s)
        })
        .collect()
}

/// G1 variation (dimensionless; about the mean turn per step in rad) at or below which a
/// curve counts as straight: unit tangents of a straight line computed in `f64` differ by
/// `~1e-16`.
pub const STRAIGHT_G1: f64 = 1e-12;

/// The variation of G1 (the paper: "the variation in G1 indicates tangential continuity, and
/// the larger G1 indicates less continuity"): the mean of `|g_{i+1} − g_i|` over consecutive
/// G1 vectors (dimensionless, `2 sin(θ_i/2)` for turning angle `θ_i`; 0 for a straight line).
/// Returns 0 for fewer than two G1 vectors.
pub fn g1_variation<const D: usize>(samples: &[SVector<f64, D>]) -> f64 {
    let g = g1_vectors(samples);
    if g.len() < 2 {
        return 0.0;
    }
    g.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>() / (g.len() - 1) as f64
}

/// Turning angles `θ_i = ∠(c_i − c_{i−1}, c_{i+1} − c_i)` in rad, skipping zero-length steps.
pub fn turning_angles<const D: usize>(samples: &[SVector<f64, D>]) -> Vec<f64> {
    g1_vectors(samples)
        .windows(2)
        .map(|w| w[0].dot(&w[1]).clamp(-1.0, 1.0).acos())
        .collect()
}

/// Largest turning angle between consecutive steps, rad.
pub fn max_turning_angle_rad<const D: usize>(samples: &[SVector<f64, D>]) -> f64 {
    turning_angles(samples).into_iter().fold(0.0, f64::max)
}

/// Sum of turning angles, rad (for a smooth curve, densely sampled: `∫ κ ds`).
pub fn total_turning_rad<const D: usize>(samples: &[SVector<f64, D>]) -> f64 {
    turning_angles(samples).into_iter().sum()
}

/// Curvature `κ(u) = sqrt(|C'|²|C''|² − (C'·C'')²) / |C'|³` in `1/L` (any dimension); 0 where
/// the tangent vanishes.
pub fn curvature<const D: usize>(curve: &NurbsCurve<D>, u: f64) -> f64 {
    let Ok(d) = curve.derivatives(u, 2) else {
        return 0.0;
    };
    let (c1, c2) = (d.values[1], d.values[2]);
    let sp2 = c1.norm_squared();
    if !(sp2 > 0.0) {
        return 0.0;
    }
    let cross2 = (sp2 * c2.norm_squared() - c1.dot(&c2).powi(2)).max(0.0);
    let k = cross2.sqrt() / (sp2 * sp2.sqrt());
    if k.is_finite() {
        k
    } else {
        0.0
    }
}

/// `count >= 2` points of `curve` evenly spaced in arc length (first and last are the ends).
pub fn sample_by_arc_length<const D: usize>(
    curve: &NurbsCurve<D>,
    count: usize,
) -> Vec<SVector<f64, D>> {
    let count = count.max(2);
    let table = ArcLengthTable::new(curve, 16);
    let len = table.length();
    (0..count)
        .map(|i| curve.point(table.param_at(curve, len * i as f64 / (count - 1) as f64)))
        .collect()
}

/// Spatial jerk proxy of samples evenly spaced in arc length: RMS of `|Δ³c_i| / h³` with `h`
/// the mean step, `1/L²` (the third derivative with respect to arc length; multiplied by
/// `v³` it is the jerk at constant speed `v`). 0 for fewer than 4 samples.
pub fn spatial_jerk_rms<const D: usize>(samples: &[SVector<f64, D>]) -> f64 {
    if samples.len() < 4 {
        return 0.0;
    }
    let len: f64 = samples.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let h = len / (samples.len() - 1) as f64;
    if !(h > 0.0) {
        return 0.0;
    }
    let ss: f64 = samples
        .windows(4)
        .map(|w| (w[3] - w[2] * 3.0 + w[1] * 3.0 - w[0]).norm_squared())
        .sum();
    let rms = (ss / (samples.len() - 3) as f64).sqrt() / (h * h * h);
    if rms.is_finite() {
        rms
    } else {
        0.0
    }
}

/// Max jerk `|Δa/Δt|` of time samples ([`crate::resample`] output), `L/s³`.
pub fn max_jerk<const D: usize>(samples: &[Sample<D>]) -> f64 {
    samples
        .windows(2)
        .filter_map(|w| {
            let dt = w[1].time_s - w[0].time_s;
            (dt > 0.0).then(|| (w[1].acceleration - w[0].acceleration).norm() / dt)
        })
        .fold(0.0, f64::max)
}

/// The paper's smoothness comparison ("tangential continuity improves by 275%"), raw policy
/// polyline versus its smoothed curve. The curve is sampled at as many points as the raw
/// polyline has (at least 2), evenly in arc length, so both G1 figures use the same count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothnessReport {
    /// Number of samples in each of the two sequences compared.
    pub samples: usize,
    /// G0 gap of the curve ([`g0_max_gap`]), `L`; the polyline is G0 by construction.
    pub g0_max_gap: f64,
    /// **The G1 number of the raw polyline**: [`g1_variation`] of the raw points (mean
    /// `|Δ(unit chord direction)|`, dimensionless; larger is less continuous).
    pub g1_raw: f64,
    /// **The G1 number of the smoothed curve**: [`g1_variation`] of its arc-length samples.
    pub g1_smoothed: f64,
    /// `(g1_raw / g1_smoothed − 1) × 100`: how many percent the G1 variation is larger before
    /// smoothing than after (the paper's "improves by 275%" reads as a ratio of 3.75). `None`
    /// when `g1_smoothed` is at most [`STRAIGHT_G1`] (a straight line: its unit tangents
    /// differ by rounding only, and a ratio of two rounding errors means nothing).
    pub g1_improvement_percent: Option<f64>,
    /// Largest turning angle between consecutive raw steps, rad.
    pub max_turning_raw_rad: f64,
    /// Largest turning angle between consecutive curve samples, rad.
    pub max_turning_smoothed_rad: f64,
    /// Total turning of the raw polyline, rad.
    pub total_turning_raw_rad: f64,
    /// Total turning of the curve samples, rad.
    pub total_turning_smoothed_rad: f64,
    /// Max curvature of the curve over 32 points per knot span, `1/L`.
    pub max_curvature_smoothed: f64,
    /// [`spatial_jerk_rms`] of the raw points, `1/L²`.
    pub jerk_raw: f64,
    /// [`spatial_jerk_rms`] of the curve samples, `1/L²`.
    pub jerk_smoothed: f64,
    /// Largest distance from a raw point to the nearest curve sample, `L` (how far the
    /// smoothing moved the path).
    pub max_deviation: f64,
}

/// Compares `raw_polyline` with `curve` (see [`SmoothnessReport`]). Non-finite raw points are
/// skipped, so the report is always finite.
pub fn compare_smoothness<const D: usize>(
    raw_polyline: &[SVector<f64, D>],
    curve: &NurbsCurve<D>,
) -> SmoothnessReport {
    let raw: Vec<SVector<f64, D>> = raw_polyline
        .iter()
        .copied()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    let count = raw.len().max(2);
    let smooth = sample_by_arc_length(curve, count);
    let g1_raw = g1_variation(&raw);
    let g1_smoothed = g1_variation(&smooth);
    let k = curve.knots();
    let p = curve.degree();
    let mut kmax = 0.0_f64;
    for i in p..k.len() - p - 1 {
        if k[i + 1] > k[i] {
            for j in 0..=32 {
                kmax = kmax.max(curvature(curve, k[i] + (k[i + 1] - k[i]) * j as f64 / 32.0));
            }
        }
    }
    // Deviation against a denser sampling of the curve.
    let dense = sample_by_arc_length(curve, (count * 8).max(64));
    let max_deviation = raw
        .iter()
        .map(|r| {
            dense
                .iter()
                .map(|c| (c - r).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    SmoothnessReport {
        samples: count,
        g0_max_gap: g0_max_gap(curve),
        g1_raw,
        g1_smoothed,
        g1_improvement_percent: (g1_smoothed > STRAIGHT_G1)
            .then(|| (g1_raw / g1_smoothed - 1.0) * 100.0),
        max_turning_raw_rad: max_turning_angle_rad(&raw),
        max_turning_smoothed_rad: max_turning_angle_rad(&smooth),
        total_turning_raw_rad: total_turning_rad(&raw),
        total_turning_smoothed_rad: total_turning_rad(&smooth),
        max_curvature_smoothed: kmax,
        jerk_raw: spatial_jerk_rms(&raw),
        jerk_smoothed: spatial_jerk_rms(&smooth),
        max_deviation: if max_deviation.is_finite() {
            max_deviation
        } else {
            0.0
        },
    }
}
