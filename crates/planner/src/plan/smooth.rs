//! Step 3, **smoothing**: NURBS through key points (the paper's method, Fig. 11), a
//! least-squares approximation within a tolerance, or none (the raw polyline interpolated).
//! Consecutive duplicates (a policy standing still) carry no shape and are dropped; after a
//! successful rollout the last point is the target itself.

use m2acd_nurbs::metrics::{g1_variation, sample_by_arc_length};
use m2acd_nurbs::{
    approximate, interpolate, smooth_keypoints_paper, ApproximationOptions, ApproximationTarget,
    InterpolationOptions, NurbsCurve,
};
use nalgebra::Vector3;

use super::{PlanError, Smoothing};

/// The G1 numbers (paper Eq. 30) of the points a curve is fitted through and of the curve:
/// the `g1_raw` and `g1_smoothed` of `m2acd_nurbs::compare_smoothness`, computed the same way
/// (the curve sampled by arc length at as many points), without the rest of its report, which
/// the plan does not use.
pub(super) struct G1 {
    /// G1 variation of the points.
    pub raw: f64,
    /// G1 variation of the curve's arc-length samples.
    pub smoothed: f64,
}

/// The curve through the rollout's points, and the G1 numbers of both.
pub(super) fn smooth(
    raw: &[[f64; 3]],
    success: bool,
    target_m: [f64; 3],
    smoothing: &Smoothing,
) -> Result<(NurbsCurve<3>, G1), PlanError> {
    let mut points: Vec<Vector3<f64>> = Vec::with_capacity(raw.len() + 1);
    for p in raw {
        let v = Vector3::from(*p);
        if points.last().is_none_or(|l| (l - v).norm() > 1e-9) {
            points.push(v);
        }
    }
    if success {
        let t = Vector3::from(target_m);
        if points.len() > 1 && (points[points.len() - 1] - t).norm() > 1e-9 {
            // Replace the last (within success radius) point by the target itself.
            let last = points.len() - 1;
            points[last] = t;
        }
    }
    if points.len() < 2 {
        return Err(PlanError::RolloutDidNotMove);
    }
    let curve: NurbsCurve<3> = match smoothing {
        // The paper's form: Eq. 23–26 (end tangents) through our own key-point selection.
        Smoothing::Keypoints(k) => smooth_keypoints_paper(&points, *k)?,
        Smoothing::Approximate { tolerance_m } => approximate(
            &points,
            &ApproximationOptions {
                target: ApproximationTarget::Tolerance(*tolerance_m),
                ..ApproximationOptions::default()
            },
        )?,
        Smoothing::None => interpolate(&points, &InterpolationOptions::default())?,
    };
    let g1 = G1 {
        raw: g1_variation(&points),
        smoothed: g1_variation(&sample_by_arc_length(&curve, points.len().max(2))),
    };
    Ok((curve, g1))
}
