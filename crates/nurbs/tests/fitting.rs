//! Interpolation, approximation, key points and the smoothing claim.

mod common;

use common::{helix, jitter};
use m2acd_nurbs::metrics::{sample_by_arc_length, total_turning_rad};
use m2acd_nurbs::{
    approximate, approximate_with_report, interpolate, keypoints, parameters, smooth_keypoints,
    ApproximationOptions, ApproximationTarget, InterpolationOptions, NurbsError, Parametrization,
};
use nalgebra::{SVector, Vector3};

fn wavy(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            Vector3::new(
                t,
                (3.0 * t).sin() * 0.5,
                (t * t - 0.3 * t).cos() * 0.2 + 0.1 * (7.0 * t).sin(),
            )
        })
        .collect()
}

#[test]
fn interpolation_passes_through_every_point() {
    for &n in &[2usize, 3, 4, 5, 11, 100, 1000] {
        let pts = wavy(n);
        for param in [
            Parametrization::ChordLength,
            Parametrization::Centripetal,
            Parametrization::Uniform,
        ] {
            let opts = InterpolationOptions {
                parametrization: param,
                ..Default::default()
            };
            let c = interpolate(&pts, &opts).unwrap();
            assert_eq!(c.degree(), 3.min(n - 1));
            let u = parameters(&pts, param).unwrap();
            for (p, &uk) in pts.iter().zip(&u) {
                assert!(
                    (c.point(uk) - p).norm() < 1e-12,
                    "n={n} {param:?}: {}",
                    (c.point(uk) - p).norm()
                );
            }
        }
    }
}

#[test]
fn cubic_interpolant_is_c2_at_interior_knots() {
    let c = interpolate(&wavy(30), &InterpolationOptions::default()).unwrap();
    let k = c.knots().to_vec();
    let mut checked = 0;
    for &u in &k[4..k.len() - 4] {
        let l = c.derivatives_left(u, 3).unwrap();
        let r = c.derivatives(u, 3).unwrap();
        for order in 0..3 {
            let scale = r.values[order].norm().max(1.0);
            assert!(
                (l.values[order] - r.values[order]).norm() < 1e-9 * scale,
                "order {order} jumps at {u}"
            );
        }
        // The third derivative is piecewise constant and does jump (so the test can fail).
        checked += 1;
    }
    assert!(checked > 20);
    // G0 is checked above (order 0); a curve could only break it with an interior knot of
    // multiplicity degree + 1, which the constructor refuses:
    let broken = m2acd_nurbs::NurbsCurve::new(
        2,
        vec![0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0],
        (0..6).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect(),
        vec![1.0; 6],
    );
    assert!(
        matches!(broken, Err(NurbsError::InvalidKnots(_))),
        "{broken:?}"
    );
}

#[test]
fn end_tangents_paper_method() {
    let pts = wavy(11);
    let d0 = Vector3::new(1.0, 1.0, 0.0);
    let dn = Vector3::new(0.0, 0.0, -1.0);
    let opts = InterpolationOptions {
        end_tangents: Some((d0, dn)),
        ..Default::default()
    };
    let c = interpolate(&pts, &opts).unwrap();
    assert_eq!(c.control_points().len(), pts.len() + 2); // paper: n + 3 vertices for n + 1 points
    let u = parameters(&pts, Parametrization::ChordLength).unwrap();
    // Paper Eq. 24: the interior knots are the data parameters.
    assert_eq!(&c.knots()[4..c.knots().len() - 4], &u[1..u.len() - 1]);
    for (p, &uk) in pts.iter().zip(&u) {
        assert!((c.point(uk) - p).norm() < 1e-12);
    }
    let t0 = c.derivatives(0.0, 1).unwrap().values[1];
    let t1 = c.derivatives(1.0, 1).unwrap().values[1];
    assert!((t0.normalize() - d0.normalize()).norm() < 1e-12);
    assert!((t1.normalize() - dn.normalize()).norm() < 1e-12);
    // Other degrees use NB Eq. 9.22.
    let c5 = interpolate(
        &pts,
        &InterpolationOptions {
            degree: 5,
            ..opts.clone()
        },
    )
    .unwrap();
    for (p, &uk) in pts.iter().zip(&u) {
        assert!((c5.point(uk) - p).norm() < 1e-12);
    }
    assert!(
        (c5.derivatives(0.0, 1).unwrap().values[1].normalize() - d0.normalize()).norm() < 1e-12
    );
    let zero = InterpolationOptions {
        end_tangents: Some((Vector3::zeros(), dn)),
        ..Default::default()
    };
    assert!(matches!(
        interpolate(&pts, &zero),
        Err(NurbsError::InvalidOption(_))
    ));
}

#[test]
fn collinear_points_give_an_exact_line() {
    let a = Vector3::new(0.2, -0.1, 0.4);
    let dir = Vector3::new(0.3, 0.5, -0.2);
    let ts = [0.0, 0.05, 0.3, 0.31, 0.6, 0.9, 1.0];
    let pts: Vec<_> = ts.iter().map(|&t| a + dir * t).collect();
    let c = interpolate(&pts, &InterpolationOptions::default()).unwrap();
    for i in 0..=200 {
        let u = i as f64 / 200.0;
        // C(u) = a + u·dir exactly (chord-length parameters are affine in t).
        assert!((c.point(u) - (a + dir * u)).norm() < 1e-14, "u={u}");
    }
    let ap = approximate(
        &wavy(3)
            .iter()
            .map(|_| a)
            .chain(pts.iter().copied())
            .collect::<Vec<_>>(),
        &ApproximationOptions::default(),
    )
    .unwrap();
    for i in 0..=20 {
        let p = ap.point(i as f64 / 20.0);
        let off = (p - a) - dir.normalize() * (p - a).dot(&dir.normalize());
        assert!(off.norm() < 1e-12);
    }
}

#[test]
fn degenerate_inputs() {
    let p = Vector3::new(1.0, 2.0, 3.0);
    let q = Vector3::new(2.0, 2.0, 3.0);
    // Duplicates are dropped: [p, p, q, q] is the segment p-q, degree lowered to 1.
    let c = interpolate(&[p, p, q, q], &InterpolationOptions::default()).unwrap();
    assert_eq!(c.degree(), 1);
    assert!((c.point(0.5) - (p + q) * 0.5).norm() < 1e-15);
    // Three distinct points: quadratic.
    let r = Vector3::new(2.0, 3.0, 3.0);
    assert_eq!(
        interpolate(&[p, q, q, r], &InterpolationOptions::default())
            .unwrap()
            .degree(),
        2
    );
    assert_eq!(
        interpolate(&[p, p, p], &InterpolationOptions::default()),
        Err(NurbsError::TooFewPoints { needed: 2, got: 1 })
    );
    assert_eq!(
        interpolate::<3>(&[], &InterpolationOptions::default()),
        Err(NurbsError::TooFewPoints { needed: 2, got: 0 })
    );
    let bad = [p, Vector3::new(f64::NAN, 0.0, 0.0), q];
    assert_eq!(
        interpolate(&bad, &InterpolationOptions::default()),
        Err(NurbsError::NonFinite {
            what: "points",
            index: 1
        })
    );
    assert!(matches!(
        approximate(&bad, &ApproximationOptions::default()),
        Err(NurbsError::NonFinite { .. })
    ));
    assert!(matches!(
        keypoints(&bad, 3),
        Err(NurbsError::NonFinite { .. })
    ));
    assert!(matches!(
        interpolate(
            &[p, q],
            &InterpolationOptions {
                degree: 0,
                ..Default::default()
            }
        ),
        Err(NurbsError::InvalidDegree { .. })
    ));
    let opts = ApproximationOptions {
        target: ApproximationTarget::Tolerance(-1.0),
        ..Default::default()
    };
    assert!(matches!(
        approximate(&[p, q, r], &opts),
        Err(NurbsError::InvalidOption(_))
    ));
    let opts = ApproximationOptions {
        target: ApproximationTarget::ControlPoints(10),
        ..Default::default()
    };
    assert!(matches!(
        approximate(&[p, q, r], &opts),
        Err(NurbsError::InvalidOption(_))
    ));
}

#[test]
fn approximation_by_count_and_tolerance() {
    let pts = jitter(&helix(400, 2.0), 0.001, 3);
    let c = approximate(
        &pts,
        &ApproximationOptions {
            target: ApproximationTarget::ControlPoints(30),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(c.control_points().len(), 30);
    assert_eq!(c.point(0.0), pts[0]);
    assert_eq!(c.point(1.0), pts[pts.len() - 1]);
    for tol in [0.01, 0.004, 0.002, 0.0005] {
        let r = approximate_with_report(
            &pts,
            &ApproximationOptions {
                target: ApproximationTarget::Tolerance(tol),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(r.max_error <= tol, "tol {tol}: {}", r.max_error);
        assert!(r.curve.control_points().len() < pts.len() || tol < 0.001);
    }
    // A smoothing penalty reduces bending.
    let bend = |c: &m2acd_nurbs::NurbsCurve<3>| total_turning_rad(&sample_by_arc_length(c, 2000));
    let sharp = approximate(
        &pts,
        &ApproximationOptions {
            target: ApproximationTarget::ControlPoints(150),
            ..Default::default()
        },
    )
    .unwrap();
    let smooth = approximate(
        &pts,
        &ApproximationOptions {
            target: ApproximationTarget::ControlPoints(150),
            smoothing: 1e-5,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        bend(&smooth) < bend(&sharp),
        "{} !< {}",
        bend(&smooth),
        bend(&sharp)
    );
}

#[test]
fn helix_jitter_smoothing_is_real() {
    let clean = helix(200, 2.0);
    let noisy = jitter(&clean, 0.002, 42);
    let reference = interpolate(&clean, &InterpolationOptions::default()).unwrap();
    let turn = |c: &m2acd_nurbs::NurbsCurve<3>| total_turning_rad(&sample_by_arc_length(c, 4000));
    let t_ref = turn(&reference);
    // Analytic: κ L = (R / (R² + c²)) · 2 turns · 2π sqrt(R² + c²), c = pitch / 2π.
    let (r, cc) = (0.1_f64, 0.05 / std::f64::consts::TAU);
    let t_exact = r / (r * r + cc * cc) * 2.0 * std::f64::consts::TAU * (r * r + cc * cc).sqrt();
    assert!(
        (t_ref - t_exact).abs() < 0.01 * t_exact,
        "{t_ref} vs {t_exact}"
    );
    let approx = approximate(
        &noisy,
        &ApproximationOptions {
            target: ApproximationTarget::Tolerance(0.006),
            ..Default::default()
        },
    )
    .unwrap();
    let t_app = turn(&approx);
    let interp = interpolate(&noisy, &InterpolationOptions::default()).unwrap();
    let t_int = turn(&interp);
    assert!(
        (t_app - t_exact).abs() < 0.2 * t_exact,
        "approximation turning {t_app} vs {t_exact}"
    );
    assert!(
        (t_int - t_exact).abs() > 0.2 * t_exact,
        "interpolation turning {t_int} vs {t_exact}"
    );
    // The paper's key-point method also smooths.
    let kp = smooth_keypoints(&noisy, 25, &InterpolationOptions::default()).unwrap();
    let t_kp = turn(&kp);
    assert!(
        (t_kp - t_exact).abs() < 0.2 * t_exact,
        "key points turning {t_kp} vs {t_exact}"
    );
    eprintln!(
        "turning: exact {t_exact:.3} approx {t_app:.3} interp {t_int:.3} keypoints {t_kp:.3}"
    );
}

#[test]
fn keypoint_selection() {
    let pts = wavy(100);
    let k = keypoints(&pts, 11).unwrap();
    assert_eq!(k.len(), 11);
    assert_eq!((k[0], k[10]), (0, 99));
    assert!(k.windows(2).all(|w| w[0] < w[1]));
    // Fewer points than k: all of them (duplicates dropped).
    let few = [pts[0], pts[0], pts[5], pts[9]];
    assert_eq!(keypoints(&few, 11).unwrap(), vec![0, 2, 3]);
    assert!(keypoints(&pts, 1).is_err());
    // A sharp corner attracts a key point.
    let mut corner: Vec<Vector3<f64>> = (0..50)
        .map(|i| Vector3::new(i as f64 / 49.0, 0.0, 0.0))
        .collect();
    corner.extend((1..50).map(|i| Vector3::new(1.0, i as f64 / 49.0, 0.0)));
    let k = keypoints(&corner, 6).unwrap();
    assert!(k.iter().any(|&i| (48..=50).contains(&i)), "{k:?}");
}

#[test]
fn seven_dimensional_joint_paths() {
    let pts: Vec<SVector<f64, 7>> = (0..60)
        .map(|i| {
            let t = i as f64 / 59.0;
            SVector::<f64, 7>::from_fn(|j, _| ((j + 1) as f64 * t).sin() * 0.5 + j as f64 * 0.1)
        })
        .collect();
    let c = interpolate(&pts, &InterpolationOptions::default()).unwrap();
    let u = parameters(&pts, Parametrization::ChordLength).unwrap();
    for (p, &uk) in pts.iter().zip(&u) {
        assert!((c.point(uk) - p).norm() < 1e-12);
    }
    let a = approximate(
        &pts,
        &ApproximationOptions {
            target: ApproximationTarget::Tolerance(1e-3),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(a.control_points().len() < pts.len());
    let s = smooth_keypoints(&pts, 11, &InterpolationOptions::default()).unwrap();
    assert_eq!(s.control_points().len(), 11);
}

#[test]
fn fits_are_deterministic() {
    let pts = jitter(&helix(300, 1.5), 0.002, 9);
    let a = approximate(&pts, &ApproximationOptions::default()).unwrap();
    let b = approximate(&pts, &ApproximationOptions::default()).unwrap();
    assert_eq!(a, b);
    let ia = interpolate(&pts, &InterpolationOptions::default()).unwrap();
    let ib = interpolate(&pts, &InterpolationOptions::default()).unwrap();
    assert_eq!(ia.control_points(), ib.control_points());
    assert!(a
        .control_points()
        .iter()
        .zip(b.control_points())
        .all(|(x, y)| x
            .iter()
            .zip(y.iter())
            .all(|(p, q)| p.to_bits() == q.to_bits())));
}

/// Largest distance of the curve (2000 arc-length samples) from the true helix of
/// `common::helix(_, turns)` (radius 0.1 m, pitch 0.05 m), by a dense search over the helix.
fn off_true_helix(c: &m2acd_nurbs::NurbsCurve<3>, turns: f64) -> f64 {
    let truth = helix(40_001, turns);
    sample_by_arc_length(c, 2000)
        .iter()
        .map(|p| {
            truth
                .iter()
                .map(|t| (t - p).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn bending_energy(c: &m2acd_nurbs::NurbsCurve<3>) -> f64 {
    (0..=2000)
        .map(|i| c.derivatives(i as f64 / 2000.0, 2).unwrap().values[2].norm_squared() / 2001.0)
        .sum()
}

/// The review's case: 100 points of a helix with 2 mm noise. The default fit must follow the
/// helix, not the noise (a 2 mm max-error tolerance cannot tell them apart), and the bending
/// penalty must smooth, judged against the true curve.
#[test]
fn noisy_helix_default_and_penalty_against_the_true_curve() {
    let turns = 1.0;
    let clean = helix(100, turns);
    let noisy = jitter(&clean, 0.002, 1);
    let turn = |c: &m2acd_nurbs::NurbsCurve<3>| total_turning_rad(&sample_by_arc_length(c, 100));
    let t_true = total_turning_rad(&clean);
    let fit = |target, smoothing| {
        approximate(
            &noisy,
            &ApproximationOptions {
                target,
                smoothing,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let sigma = m2acd_nurbs::noise_sigma(&noisy);
    assert!((sigma - 0.002).abs() < 0.0004, "noise estimate {sigma}");
    // on the clean helix only the curve's own second difference h²κ/2 (≈ 0.2 mm at 6.4 mm
    // spacing) is left, well under the noise
    assert!(
        m2acd_nurbs::noise_sigma(&clean) < 1.5e-4,
        "{}",
        m2acd_nurbs::noise_sigma(&clean)
    );

    let dflt = fit(ApproximationOptions::default().target, 0.0);
    let tight = fit(ApproximationTarget::Tolerance(0.002), 0.0);
    let (d_def, d_tight) = (off_true_helix(&dflt, turns), off_true_helix(&tight, turns));
    let (t_def, t_tight) = (turn(&dflt), turn(&tight));
    eprintln!(
        "helix: true turning {t_true:.2}; default {t_def:.2} rad {:.1} mm ({} ctrl); \
         tolerance 2 mm {t_tight:.2} rad {:.1} mm ({} ctrl)",
        d_def * 1e3,
        dflt.control_points().len(),
        d_tight * 1e3,
        tight.control_points().len()
    );
    assert!(d_def < 0.003, "default is {d_def} m off the true helix");
    assert!(
        (t_def - t_true).abs() < 0.15 * t_true,
        "default turning {t_def} vs {t_true}"
    );
    assert!(
        t_tight > 2.0 * t_true,
        "a 2 mm tolerance no longer chases the noise? {t_tight}"
    );

    // The penalty smooths: at the count a 6 mm tolerance picks, a larger λ bends less and turns
    // less, and the mild end stays as close to the true helix.
    let base = fit(ApproximationTarget::Tolerance(0.006), 0.0);
    let d_base = off_true_helix(&base, turns);
    let mut last = (bending_energy(&base), turn(&base));
    eprintln!("λ = 0: {:.2} rad, {:.1} mm", last.1, d_base * 1e3);
    for lambda in [1e-6, 1e-5, 1e-4] {
        let c = fit(ApproximationTarget::Tolerance(0.006), lambda);
        assert_eq!(c.control_points().len(), base.control_points().len());
        let now = (bending_energy(&c), turn(&c));
        let d = off_true_helix(&c, turns);
        eprintln!("λ = {lambda:e}: {:.2} rad, {:.1} mm", now.1, d * 1e3);
        assert!(
            now.0 < last.0,
            "λ = {lambda}: bending {} !< {}",
            now.0,
            last.0
        );
        assert!(
            now.1 <= last.1 + 1e-9,
            "λ = {lambda}: turning {} > {}",
            now.1,
            last.1
        );
        if lambda == 1e-6 {
            assert!(
                d < d_base + 0.0005,
                "λ = {lambda}: {d} m off (unpenalised {d_base})"
            );
        }
        last = now;
    }
}

/// Policy-like data (what the planner feeds the approximation): an arc of radius 0.25 m that
/// descends 0.1 m, in steps of ~2 cm, with 2 mm noise on the interior points; the ends are exact,
/// as in the planner (the measured start and the target itself). The default fit stays within
/// noise of the true arc and turns about as much as it does.
#[test]
fn policy_steps_default_fit_follows_the_true_path() {
    let truth = |s: f64| {
        let a = s * std::f64::consts::FRAC_PI_2;
        Vector3::new(0.25 * a.cos(), 0.25 * a.sin(), 0.3 - 0.1 * s)
    };
    let n = 22; // quarter arc ≈ 0.41 m in 21 steps ≈ 2 cm
    let clean: Vec<_> = (0..n).map(|i| truth(i as f64 / (n - 1) as f64)).collect();
    let dense: Vec<_> = (0..=20_000).map(|i| truth(i as f64 / 20_000.0)).collect();
    let t_true = total_turning_rad(&dense);
    for seed in 0..5 {
        let mut noisy = jitter(&clean, 0.002, 100 + seed);
        noisy[0] = clean[0];
        noisy[n - 1] = clean[n - 1];
        let c = approximate(&noisy, &ApproximationOptions::default()).unwrap();
        let off = sample_by_arc_length(&c, 500)
            .iter()
            .map(|p| {
                dense
                    .iter()
                    .map(|t| (t - p).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        let t = total_turning_rad(&sample_by_arc_length(&c, 500));
        let t_noisy = total_turning_rad(&noisy);
        eprintln!(
            "policy path seed {seed}: {} ctrl, {:.1} mm off, turning {t:.2} (true {t_true:.2}, raw {t_noisy:.2})",
            c.control_points().len(),
            off * 1e3
        );
        assert!(off < 0.004, "seed {seed}: {off} m off the true path");
        assert!(
            (t - t_true).abs() < 0.35 * t_true,
            "seed {seed}: turning {t} vs {t_true}"
        );
    }
}

/// The planner's two key-point forms side by side on policy-like paths (a quarter arc descending
/// 0.1 m, ~2 cm steps, 2 mm noise, 11 key points): NB §9.2.1 averaged knots (`smooth_keypoints`
/// with default options) against the paper's Eq. 23–26 with Bessel end tangents
/// (`smooth_keypoints_paper`). Both pass through the key points; the paper form leaves along
/// the Bessel tangents. Reports G1 (Eq. 30) and the deviation from the true path of each
/// (`cargo test -p m2acd-nurbs --test fitting keypoint_forms -- --nocapture`).
#[test]
fn keypoint_forms_measured_both_ways() {
    use m2acd_nurbs::{bessel_end_tangents, compare_smoothness, smooth_keypoints_paper};
    let truth = |s: f64| {
        let a = s * std::f64::consts::FRAC_PI_2;
        Vector3::new(0.25 * a.cos(), 0.25 * a.sin(), 0.3 - 0.1 * s)
    };
    let dense: Vec<_> = (0..=20_000).map(|i| truth(i as f64 / 20_000.0)).collect();
    let off = |c: &m2acd_nurbs::NurbsCurve<3>| {
        sample_by_arc_length(c, 500)
            .iter()
            .map(|p| {
                dense
                    .iter()
                    .map(|t| (t - p).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    let (mut g_avg, mut g_pap, mut d_avg, mut d_pap) = (0.0, 0.0, 0.0, 0.0);
    let runs = 10;
    for seed in 0..runs {
        let clean: Vec<_> = (0..22).map(|i| truth(i as f64 / 21.0)).collect();
        let noisy = jitter(&clean, 0.002, 200 + seed);
        let avg = smooth_keypoints(&noisy, 11, &InterpolationOptions::default()).unwrap();
        let pap = smooth_keypoints_paper(&noisy, 11).unwrap();
        let idx = keypoints(&noisy, 11).unwrap();
        let sel: Vec<_> = idx.iter().map(|&i| noisy[i]).collect();
        assert_eq!(
            pap.control_points().len(),
            sel.len() + 2,
            "Eq. 26: n + 3 vertices"
        );
        let u = parameters(&sel, Parametrization::ChordLength).unwrap();
        for (p, &uk) in sel.iter().zip(&u) {
            assert!((pap.point(uk) - p).norm() < 1e-12 && (avg.point(uk) - p).norm() < 1e-12);
        }
        let (t0, _) = bessel_end_tangents(&sel);
        let d0 = pap.derivatives(0.0, 1).unwrap().values[1];
        assert!((d0.normalize() - t0.normalize()).norm() < 1e-9);
        g_avg += compare_smoothness(&noisy, &avg).g1_smoothed / runs as f64;
        g_pap += compare_smoothness(&noisy, &pap).g1_smoothed / runs as f64;
        d_avg += off(&avg) / runs as f64;
        d_pap += off(&pap) / runs as f64;
    }
    eprintln!(
        "key-point forms over {runs} noisy policy-like paths: averaged knots G1 {g_avg:.4}, \
         {:.2} mm off the true path; paper Eq. 23-26 G1 {g_pap:.4}, {:.2} mm off",
        d_avg * 1e3,
        d_pap * 1e3
    );
}
