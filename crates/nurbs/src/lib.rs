//! NURBS curves for smoothing jittery robot paths: evaluation, interpolation, least-squares
//! approximation, key-point smoothing, arc-length time parametrisation and smoothness metrics.
//!
//! The algorithms follow *The NURBS Book* (Piegl & Tiller, 2nd ed.; cited as "NB") and the
//! paper's "NURBS curve smoothing" section (Eq. 23–30):
//!
//! * [`NurbsCurve`] — a clamped rational B-spline over `SVector<f64, D>` (NB Eq. 4.1), with point
//!   and derivative evaluation (NB A2.1–A2.3, A4.1–A4.2) that never allocates, and a span-caching
//!   [`Evaluator`] for many parameters.
//! * [`interpolate`] — global interpolation solved as a banded system in O(n) time and memory:
//!   NB §9.2.1 with averaged knots by default, or with end tangents NB §9.2.2 / the paper's
//!   Eq. 23–26 (data parameters as knots, `n + 3` control points).
//! * [`approximate`] — least squares with pinned ends (NB §9.4.1), by control-point count, by
//!   tolerance or (the default) by the data's own noise level ([`noise_sigma`]), with an
//!   optional bending penalty.
//! * [`keypoints`] / [`smooth_keypoints`] / [`smooth_keypoints_paper`] — the paper's
//!   "11 critical points" method (the selection rule is ours; `_paper` interpolates them with the
//!   paper's Eq. 23–26 end-tangent form).
//! * [`ArcLengthTable`] / [`resample`] — time parametrisation at a fixed period under speed and
//!   acceleration limits.
//! * [`metrics`] — G0 (Eq. 29), G1 (Eq. 30), turning, curvature, jerk and
//!   [`compare_smoothness`].
//!
//! Degenerate input: consecutive duplicate points are **dropped** (see [`dedup_points`]); fewer
//! distinct points than `degree + 1` **lowers the degree** (to `points − 1`, at least 1); a
//! single distinct point or a non-finite coordinate is an error.

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]
// Index loops mirror the NURBS Book's algorithms (A2.2, A2.3, A4.2), which index several arrays
// with the same counter.
#![allow(clippy::needless_range_loop)]

mod approximate;
mod banded;
pub mod basis;
mod curve;
mod error;
mod interpolate;
mod keypoints;
pub mod metrics;
mod params;
mod timing;

pub use approximate::{
    approximate, approximate_with_report, noise_sigma, ApproximationOptions, ApproximationReport,
    ApproximationTarget,
};
pub use basis::MAX_DEGREE;
pub use curve::{Derivatives, Evaluator, NurbsCurve};
pub use error::NurbsError;
pub use interpolate::{interpolate, InterpolationOptions};
pub use keypoints::{
    bessel_end_tangents, keypoints, keypoints_with, smooth_keypoints, smooth_keypoints_paper,
    KeypointOptions,
};
pub use metrics::{compare_smoothness, SmoothnessReport};
pub use params::{dedup_points, parameters, Parametrization};
pub use timing::{resample, ArcLengthTable, Sample, TimingLimits, MAX_SAMPLES};
