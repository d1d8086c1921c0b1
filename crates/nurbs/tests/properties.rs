//! Property tests: no NaN, tolerance honoured, limits honoured.

mod common;

use m2acd_nurbs::{
    approximate_with_report, interpolate, resample, ApproximationOptions, ApproximationTarget,
    InterpolationOptions, TimingLimits,
};
use nalgebra::Vector3;
use proptest::prelude::*;

fn cloud() -> impl Strategy<Value = Vec<Vector3<f64>>> {
    prop_oneof![
        3 => prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 2..60),
        1 => prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 2..2000),
        // Random walks with repeated points.
        1 => prop::collection::vec((0usize..3, -0.01f64..0.01), 2..500).prop_map(|steps| {
            let mut p = Vector3::<f64>::zeros();
            steps.into_iter().map(|(axis, d)| { if d.abs() > 0.002 { p[axis] += d; } [p.x, p.y, p.z] }).collect::<Vec<[f64; 3]>>()
        }),
    ]
    .prop_map(|v| v.into_iter().map(Vector3::from).collect::<Vec<_>>())
}

fn finite(c: &m2acd_nurbs::NurbsCurve<3>) -> bool {
    (0..=200).all(|i| {
        let d = c.derivatives(i as f64 / 200.0, 3).unwrap();
        d.values.iter().all(|v| v.iter().all(|x| x.is_finite()))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn interpolation_and_approximation_never_nan(pts in cloud(), tol in 0.001f64..0.5) {
        match interpolate(&pts, &InterpolationOptions::default()) {
            Ok(c) => prop_assert!(finite(&c)),
            Err(e) => prop_assert!(matches!(e, m2acd_nurbs::NurbsError::TooFewPoints { .. } | m2acd_nurbs::NurbsError::Singular { .. }), "{e}"),
        }
        match approximate_with_report(&pts, &ApproximationOptions { target: ApproximationTarget::Tolerance(tol), ..Default::default() }) {
            Ok(r) => {
                prop_assert!(finite(&r.curve));
                prop_assert!(r.max_error <= tol, "max error {} > {}", r.max_error, tol);
                prop_assert!(r.max_error.is_finite() && r.rms_error <= r.max_error + 1e-15);
            }
            Err(e) => prop_assert!(matches!(e, m2acd_nurbs::NurbsError::TooFewPoints { .. }), "{e}"),
        }
    }

    #[test]
    fn resampling_respects_limits(pts in prop::collection::vec(prop::array::uniform3(-0.5f64..0.5), 3..25),
                                  vmax in 0.05f64..1.0, amax in 0.1f64..3.0) {
        let pts: Vec<Vector3<f64>> = pts.into_iter().map(Into::into).collect();
        let c = interpolate(&pts, &InterpolationOptions::default()).unwrap();
        let lim = TimingLimits { period_s: 0.016, max_speed: vmax, max_accel: amax };
        match resample(&c, &lim) {
            Ok(s) => {
                // from the sampled positions, not the sampler's own (clamped) ṡ
                if s.len() >= 3 {
                    common::check_limits_by_finite_differences(&s, &lim, 0.02);
                }
                let last = s.last().unwrap();
                prop_assert!((last.position - c.point(1.0)).norm() < 1e-9);
            }
            // A cusp (vanishing tangent) is reported, never sampled through.
            Err(e) => prop_assert!(matches!(e, m2acd_nurbs::NurbsError::Degenerate(_)), "{e}"),
        }
    }
}
