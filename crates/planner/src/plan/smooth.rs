//! Step 3, **smoothing**: NURBS through key points (the paper's method, Fig. 11), a
//! least-squares approximation within a tolerance, or none (the raw polyline interpolated).
//! Consecutive duplicates (a policy standing still) carry no shape and are dropped; after a
//! successful rollout the last point is the target itself.

use m2acd_nurbs::{
    approximate, compare_smoothness, interpolate, smooth_keypoints_paper, ApproximationOptions,
    ApproximationTarget, InterpolationOptions, NurbsCurve, SmoothnessReport,
};
use nalgebra::Vector3;

use super::{PlanError, Smoothing};

/// The points a curve is fitted through, the curve, and its smoothness against the points.
pub(super) fn smooth(
    raw: &[[f64; 3]],
    success: bool,
    target_m: [f64; 3],
    smoothing: &Smoothing,
) -> Result<(NurbsCurve<3>, SmoothnessReport), PlanError> {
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
    let report = compare_smoothness(&points, &curve);

    Ok((curve, report))
}
