//! Arc length, time parametrisation and the smoothness comparison.

mod common;

use common::{check_limits_by_finite_differences, helix, jitter};
use m2acd_nurbs::metrics::{g1_variation, max_jerk};
use m2acd_nurbs::{
    approximate, compare_smoothness, interpolate, resample, smooth_keypoints, ApproximationOptions,
    ArcLengthTable, InterpolationOptions, NurbsCurve, NurbsError, TimingLimits,
};
use nalgebra::{Vector2, Vector3};

/// Time steps and monotone `u`, then the speed and acceleration limits from finite differences
/// of the sampled positions (see `common::check_limits_by_finite_differences`).
fn check_limits<const D: usize>(s: &[m2acd_nurbs::Sample<D>], lim: &TimingLimits) -> (f64, f64) {
    for w in s.windows(2) {
        assert!(w[1].u >= w[0].u - 1e-15, "u goes back");
    }
    check_limits_by_finite_differences(s, lim, ACCEL_FD_TOL)
}

/// Relative slack on the second-difference acceleration: it differs from the true acceleration
/// by O(Δt · jerk) where the profile switches between accelerating, cruising and braking.
const ACCEL_FD_TOL: f64 = 0.02;

#[test]
fn arc_length_of_exact_shapes() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let arc = NurbsCurve::new(
        2,
        vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        vec![
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 1.0),
        ],
        vec![1.0, h, 1.0],
    )
    .unwrap();
    let t = ArcLengthTable::new(&arc, 32);
    assert!(
        (t.length() - std::f64::consts::FRAC_PI_2).abs() < 1e-12,
        "{}",
        t.length()
    );
    // Inverse: the point at arc length s is at angle s.
    for i in 0..=20 {
        let s = t.length() * i as f64 / 20.0;
        let p = arc.point(t.param_at(&arc, s));
        assert!((p.y.atan2(p.x) - s).abs() < 1e-10, "s={s}");
    }
}

#[test]
fn straight_line_trapezoid() {
    let pts = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.5, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
    ];
    let c = interpolate(&pts, &InterpolationOptions::default()).unwrap();
    let lim = TimingLimits {
        period_s: 0.016,
        max_speed: 0.5,
        max_accel: 1.0,
    };
    let s = resample(&c, &lim).unwrap();
    let (v_ratio, _) = check_limits(&s, &lim);
    // the cruise is really at the limit, measured from positions
    assert!(v_ratio > 0.999, "{v_ratio}");
    // 1 m at 1e-9 m/s is 1e9 s, 6e10 samples: an error, not an allocation of their size.
    let slow = TimingLimits {
        max_speed: 1e-9,
        ..lim
    };
    match resample(&c, &slow) {
        Err(NurbsError::InvalidOption(m)) => assert!(m.contains("samples"), "{m}"),
        other => panic!("{:?}", other.map(|s| s.len())),
    }
    let long = TimingLimits {
        period_s: 0.01,
        max_speed: 1e-4,
        max_accel: 1.0,
    };
    // 1e4 s of cruise: 1e6 samples of 0.01 s, just above the cap; 10× the period is below.
    assert!(resample(&c, &long).is_err());
    let n = resample(
        &c,
        &TimingLimits {
            period_s: 0.1,
            ..long
        },
    )
    .unwrap()
    .len();
    assert!((99_000..=m2acd_nurbs::MAX_SAMPLES).contains(&n), "{n}");
    // Trapezoid with a_t = a/√2 on a straight line: T = L/v + v/a_t.
    let a_t = 1.0 / std::f64::consts::SQRT_2;
    let t_expect = 1.0 / 0.5 + 0.5 / a_t;
    let last = s.last().unwrap();
    // Never faster than the optimum, and within a grid cell of it.
    assert!(
        last.time_s >= t_expect - 1e-9 && last.time_s < t_expect * 1.005,
        "{} vs {t_expect}",
        last.time_s
    );
    assert!((last.position - pts[2]).norm() < 1e-12 && last.velocity.norm() < 1e-9);
    assert_eq!(s[0].position, pts[0]);
    let vpeak = s.iter().map(|x| x.velocity.norm()).fold(0.0, f64::max);
    assert!((vpeak - 0.5).abs() < 1e-9, "cruise {vpeak}");
    // Mid-cruise velocity points along +x.
    let mid = &s[s.len() / 2];
    assert!((mid.velocity - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-9);
}

#[test]
fn curved_path_respects_limits_and_is_deterministic() {
    let noisy = jitter(&helix(80, 1.0), 0.002, 5);
    let c = smooth_keypoints(&noisy, 11, &InterpolationOptions::default()).unwrap();
    let lim = TimingLimits {
        period_s: 0.016,
        max_speed: 0.25,
        max_accel: 0.5,
    };
    let s = resample(&c, &lim).unwrap();
    let (v_ratio, a_ratio) = check_limits(&s, &lim);
    // a limit is active somewhere, else the check above would be vacuous (second differences of
    // 16 ms samples see ~0.88 of the acceleration limit on this curve, chords ~0.74 of the speed)
    assert!(v_ratio > 0.7 && a_ratio > 0.8, "{v_ratio} {a_ratio}");
    assert!(s.len() > 10);
    let again = resample(&c, &lim).unwrap();
    assert_eq!(s, again);
    // Smoothing lowers the jerk of the timed motion: the interpolant through the noisy points
    // themselves, timed under the same limits, jerks more.
    let raw = interpolate(&noisy, &InterpolationOptions::default()).unwrap();
    let s_raw = resample(&raw, &lim).unwrap();
    check_limits(&s_raw, &lim);
    assert!(
        max_jerk(&s) < max_jerk(&s_raw),
        "smoothed {} vs raw {}",
        max_jerk(&s),
        max_jerk(&s_raw)
    );
    let bad = TimingLimits {
        max_speed: f64::NAN,
        ..lim
    };
    assert!(matches!(
        resample(&c, &bad),
        Err(NurbsError::InvalidOption(_))
    ));
    let bad = TimingLimits {
        period_s: 0.0,
        ..lim
    };
    assert!(matches!(
        resample(&c, &bad),
        Err(NurbsError::InvalidOption(_))
    ));
}

#[test]
fn smoothing_improves_tangential_continuity() {
    // A 40-point jittery TCP path like the policy's (~1 mm steps in z of 2 mm noise).
    let raw = jitter(&helix(40, 0.5), 0.002, 11);
    let c = smooth_keypoints(&raw, 11, &InterpolationOptions::default()).unwrap();
    let r = compare_smoothness(&raw, &c);
    assert_eq!(r.samples, 40);
    assert!((r.g1_raw - g1_variation(&raw)).abs() < 1e-15);
    assert!(r.g1_smoothed < r.g1_raw, "{r:?}");
    let imp = r.g1_improvement_percent.unwrap();
    assert!(imp > 50.0, "{imp}");
    assert!(r.max_turning_smoothed_rad < r.max_turning_raw_rad);
    assert!(r.jerk_smoothed < r.jerk_raw);
    // G0 with the task: the smoothed path starts and ends where the policy's path does (the
    // curve's own continuity holds by construction: interior knot multiplicity <= degree).
    assert!((c.point(0.0) - raw[0]).norm() < 1e-12);
    assert!((c.point(1.0) - raw[raw.len() - 1]).norm() < 1e-12);
    assert!(r.max_deviation < 0.01);
    // The approximation path gives the same kind of improvement.
    let a = approximate(
        &raw,
        &ApproximationOptions {
            target: m2acd_nurbs::ApproximationTarget::ControlPoints(8),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(compare_smoothness(&raw, &a).g1_smoothed < r.g1_raw);
    // A straight line has G1 variation 0 and no improvement ratio.
    let line = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 1.0, 0.0),
        Vector3::new(2.0, 2.0, 0.0),
    ];
    let lc = interpolate(&line, &InterpolationOptions::default()).unwrap();
    let lr = compare_smoothness(&line, &lc);
    assert!(lr.g1_raw < 1e-12);
    assert!(lr.g1_smoothed < 1e-12, "{lr:?}");
    assert!(lr.g1_improvement_percent.is_none(), "{lr:?}");
    // The same for a line whose samples carry rounding noise (1/39 steps): the two G1 values
    // are rounding errors, and their ratio was reported as an "improvement" of -33 %.
    let noisy: Vec<Vector3<f64>> = (0..40)
        .map(|i| {
            let t = i as f64 / 39.0;
            Vector3::new(t, t, t)
        })
        .collect();
    let nc = interpolate(&noisy, &InterpolationOptions::default()).unwrap();
    let nr = compare_smoothness(&noisy, &nc);
    assert!(nr.g1_raw > 0.0 || nr.g1_smoothed > 0.0, "{nr:?}"); // the noise is there
    assert!(nr.g1_improvement_percent.is_none(), "{nr:?}");
}

/// `max_jerk` against a motion whose jerk is known: `a(t) = j·t` along x sampled every 16 ms
/// has jerk `j` everywhere, with one step of `3j` inserted.
#[test]
fn max_jerk_of_a_known_motion() {
    let j = 2.5;
    let mk = |t: f64, a: f64| m2acd_nurbs::Sample::<3> {
        time_s: t,
        u: t,
        position: Vector3::zeros(),
        velocity: Vector3::zeros(),
        acceleration: Vector3::new(a, 0.0, 0.0),
    };
    let mut s: Vec<_> = (0..50)
        .map(|i| mk(i as f64 * 0.016, j * i as f64 * 0.016))
        .collect();
    assert!((max_jerk(&s) - j).abs() < 1e-9, "{}", max_jerk(&s));
    let t = s[49].time_s + 0.016;
    s.push(mk(t, s[49].acceleration.x + 3.0 * j * 0.016));
    assert!((max_jerk(&s) - 3.0 * j).abs() < 1e-9, "{}", max_jerk(&s));
}
