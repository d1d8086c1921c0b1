//! Evaluation: hand-built curves, exact rational shapes, derivatives, validation.

use m2acd_nurbs::{NurbsCurve, NurbsError};
use nalgebra::{Vector2, Vector3};

#[test]
fn quadratic_bezier_known_values() {
    // C(u) = (1-u)² P0 + 2u(1-u) P1 + u² P2 with P = (0,0), (1,2), (2,0).
    let c = NurbsCurve::non_rational(
        2,
        vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 2.0),
            Vector2::new(2.0, 0.0),
        ],
    )
    .unwrap();
    for &(u, x, y) in &[
        (0.0, 0.0, 0.0),
        (0.25, 0.5, 0.75),
        (0.5, 1.0, 1.0),
        (1.0, 2.0, 0.0),
    ] {
        let p = c.point(u);
        assert!(
            (p.x - x).abs() < 1e-15 && (p.y - y).abs() < 1e-15,
            "u={u}: {p:?}"
        );
    }
    let d = c.derivatives(0.5, 2).unwrap();
    // C'(u) = (2, 4 - 8u), C'' = (0, -8).
    assert!((d.values[1] - Vector2::new(2.0, 0.0)).norm() < 1e-14);
    assert!((d.values[2] - Vector2::new(0.0, -8.0)).norm() < 1e-13);
}

#[test]
fn nb_example_2_3_curve() {
    // Cubic with knots {0,0,0,0,1/2,1,1,1,1} and control points on a known cubic: the curve
    // x(u) = u reproduces the identity when control points are the Greville abscissae.
    let knots = vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0];
    let grev: Vec<f64> = (0..5)
        .map(|i| (knots[i + 1] + knots[i + 2] + knots[i + 3]) / 3.0)
        .collect();
    let c = NurbsCurve::non_rational(
        3,
        knots,
        grev.iter()
            .map(|&g| Vector2::new(g, 2.0 * g + 1.0))
            .collect(),
    )
    .unwrap();
    for i in 0..=50 {
        let u = i as f64 / 50.0;
        let p = c.point(u);
        assert!((p.x - u).abs() < 1e-14 && (p.y - (2.0 * u + 1.0)).abs() < 1e-14);
    }
}

fn quarter_circle() -> NurbsCurve<2> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    NurbsCurve::new(
        2,
        vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        vec![
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 1.0),
        ],
        vec![1.0, h, 1.0],
    )
    .unwrap()
}

#[test]
fn quarter_circle_is_exact() {
    let c = quarter_circle();
    for i in 0..=1000 {
        let u = i as f64 / 1000.0;
        let p = c.point(u);
        assert!((p.norm() - 1.0).abs() < 1e-15, "u={u} r={}", p.norm());
        // Tangent is perpendicular to the radius; curvature is 1.
        let d = c.derivatives(u, 2).unwrap();
        assert!(d.values[1].dot(&p).abs() < 1e-13);
        let k = m2acd_nurbs::metrics::curvature(&c, u);
        assert!((k - 1.0).abs() < 1e-12, "kappa={k}");
    }
    // Symmetric: C(1/2) = (1/√2, 1/√2).
    let m = c.point(0.5);
    assert!((m.x - m.y).abs() < 1e-15);
}

#[test]
fn weights_pull_curve_and_validate() {
    let mut c = quarter_circle();
    let before = c.point(0.5);
    c.set_weight(1, 3.0).unwrap();
    let after = c.point(0.5);
    let p1 = Vector2::new(1.0, 1.0);
    assert!((after - p1).norm() < (before - p1).norm());
    assert_eq!(
        c.set_weight(1, 0.0),
        Err(NurbsError::InvalidWeight {
            index: 1,
            value: 0.0
        })
    );
    assert!(matches!(
        c.set_weight(1, f64::NAN),
        Err(NurbsError::InvalidWeight { .. })
    ));
    assert_eq!(
        c.set_weight(7, 1.0),
        Err(NurbsError::IndexOutOfRange { index: 7, len: 3 })
    );
}

fn rational_cubic() -> NurbsCurve<3> {
    NurbsCurve::new(
        3,
        vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.55, 0.55, 1.0, 1.0, 1.0, 1.0],
        vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 0.4, 0.2),
            Vector3::new(0.5, 0.5, -0.1),
            Vector3::new(0.7, 0.1, 0.3),
            Vector3::new(1.0, 0.2, 0.0),
            Vector3::new(1.2, 0.6, 0.4),
            Vector3::new(1.5, 0.4, 0.1),
        ],
        vec![1.0, 0.7, 1.8, 1.0, 0.5, 1.3, 1.0],
    )
    .unwrap()
}

#[test]
fn derivatives_match_central_differences() {
    let c = rational_cubic();
    let h = 1e-5;
    for i in 1..40 {
        let u = i as f64 / 40.0;
        if (u - 0.3).abs() < 2.0 * h || (u - 0.55).abs() < 2.0 * h {
            continue;
        }
        let d = c.derivatives(u, 3).unwrap();
        let dm = c.derivatives(u - h, 3).unwrap();
        let dp = c.derivatives(u + h, 3).unwrap();
        for k in 0..3 {
            let fd = (dp.values[k] - dm.values[k]) / (2.0 * h);
            let scale = d.values[k + 1].norm().max(1.0);
            assert!(
                (fd - d.values[k + 1]).norm() < 1e-6 * scale,
                "u={u} k={k}: {fd:?} vs {:?}",
                d.values[k + 1]
            );
        }
        assert!((d.values[0] - c.point(u)).norm() < 1e-15);
    }
    assert_eq!(c.derivatives(0.5, 4), Err(NurbsError::DerivativeOrder(4)));
}

#[test]
fn evaluator_matches_point_and_clamps() {
    let c = rational_cubic();
    let us: Vec<f64> = (0..=1000).map(|i| i as f64 / 1000.0).collect();
    let mut out = Vec::new();
    c.points_into(&us, &mut out);
    for (u, p) in us.iter().zip(&out) {
        assert_eq!(*p, c.point(*u));
    }
    // Unsorted too.
    let mut ev = c.evaluator();
    for &u in &[0.9, 0.1, 0.55, 0.3, 1.0, 0.0, 0.56] {
        assert_eq!(ev.point(u), c.point(u));
        assert_eq!(ev.derivatives(u, 2), c.derivatives(u, 2).unwrap());
    }
    assert_eq!(c.point(-1.0), c.point(0.0));
    assert_eq!(c.point(2.0), c.point(1.0));
    assert!(c.point(f64::NAN).iter().all(|v| v.is_finite()));
    assert!(c.try_point(f64::NAN).is_err());
    assert!(c.try_point(1.5).is_err());
}

#[test]
fn constructor_rejects_bad_definitions() {
    let pts = vec![
        Vector2::new(0.0, 0.0),
        Vector2::new(1.0, 0.0),
        Vector2::new(2.0, 0.0),
    ];
    let w = vec![1.0; 3];
    let k = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    assert!(matches!(
        NurbsCurve::new(0, k.clone(), pts.clone(), w.clone()),
        Err(NurbsError::InvalidDegree { .. })
    ));
    assert!(matches!(
        NurbsCurve::new(3, k.clone(), pts.clone(), w.clone()),
        Err(NurbsError::InvalidDefinition(_))
    ));
    assert!(matches!(
        NurbsCurve::new(
            2,
            vec![0.0, 0.0, 0.5, 1.0, 1.0, 1.0],
            pts.clone(),
            w.clone()
        ),
        Err(NurbsError::InvalidKnots(_))
    ));
    assert!(matches!(
        NurbsCurve::new(
            2,
            vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            pts.clone(),
            w.clone()
        ),
        Err(NurbsError::InvalidKnots(_))
    ));
    assert!(matches!(
        NurbsCurve::new(
            2,
            vec![0.0, 0.0, 0.0, f64::NAN, 1.0, 1.0],
            pts.clone(),
            w.clone()
        ),
        Err(NurbsError::NonFinite { .. })
    ));
    assert!(matches!(
        NurbsCurve::new(2, k.clone(), pts.clone(), vec![1.0, -1.0, 1.0]),
        Err(NurbsError::InvalidWeight { index: 1, .. })
    ));
    let mut bad = pts.clone();
    bad[1].x = f64::INFINITY;
    assert!(matches!(
        NurbsCurve::new(2, k, bad, w),
        Err(NurbsError::NonFinite {
            what: "control_points",
            index: 1
        })
    ));
}
