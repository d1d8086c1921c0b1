//! Independent checks of `m2acd_planner::timing`: limits recomputed from the sampled positions
//! by finite differences, the analytic trapezoid / bang-bang durations, rest at both ends,
//! sampling, determinism, the polyline tolerance and the input errors.

use m2acd_kinematics::Robot;
use m2acd_planner::timing::jerk::MAX_JERK_NUMBER;
use m2acd_planner::timing::{
    time_optimal, JointLimits, JointTrajectory, TimingError, TimingOptions,
    PANDA_MAX_ACCELERATION_RAD_S2,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn panda_limits() -> JointLimits {
    JointLimits::from_robot(&Robot::panda())
}

/// `n` random waypoints within the Panda's joint limits (ChaCha8, `seed`).
fn random_path(seed: u64, n: usize) -> Vec<Vec<f64>> {
    let robot = Robot::panda();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            robot
                .lower_limits_rad()
                .iter()
                .zip(robot.upper_limits_rad())
                .map(|(lo, hi)| rng.random_range(*lo..*hi))
                .collect()
        })
        .collect()
}

/// Largest `|Δq/Δt| / v_j` and `|second divided difference| / a_j` of the samples. The first
/// divided difference is the mean velocity over the step and twice the second one a weighted
/// mean of `q̈` (Peano kernel ≥ 0), so neither can exceed the continuous maximum.
fn finite_difference_ratios(traj: &JointTrajectory, limits: &JointLimits) -> (f64, f64) {
    let (t, q) = (&traj.time_s, &traj.q_rad);
    let mut worst_v: f64 = 0.0;
    let mut worst_a: f64 = 0.0;
    for k in 0..t.len() - 1 {
        let h = t[k + 1] - t[k];
        for (j, v_max) in limits.max_velocity_rad_s.iter().enumerate() {
            let v = (q[k + 1][j] - q[k][j]) / h;
            worst_v = worst_v.max(v.abs() / v_max);
        }
    }
    for k in 1..t.len() - 1 {
        let (h1, h2) = (t[k] - t[k - 1], t[k + 1] - t[k]);
        // A very short last step makes the divided difference all rounding noise.
        if h1.min(h2) < 1e-3 {
            continue;
        }
        for (j, a_max) in limits.max_acceleration_rad_s2.iter().enumerate() {
            let d2 =
                2.0 * ((q[k + 1][j] - q[k][j]) / h2 - (q[k][j] - q[k - 1][j]) / h1) / (h1 + h2);
            worst_a = worst_a.max(d2.abs() / a_max);
        }
    }
    (worst_v, worst_a)
}

/// Time of the fastest rest-to-rest move over `d` with speed `v` and acceleration `a`.
fn trapezoid(d: f64, v: f64, a: f64) -> f64 {
    if d > v * v / a {
        d / v + v / a
    } else {
        2.0 * (d / a).sqrt()
    }
}

fn check_sampling(traj: &JointTrajectory, period: f64) {
    let n = traj.time_s.len();
    assert!(n >= 2);
    for (k, &t) in traj.time_s[..n - 1].iter().enumerate() {
        assert_eq!(t, k as f64 * period);
    }
    assert_eq!(traj.time_s[n - 1], traj.duration_s);
    let last_step = traj.duration_s - traj.time_s[n - 2];
    assert!(last_step > 0.0 && last_step <= period + 1e-9, "{last_step}");
    assert_eq!(traj.q_rad.len(), n);
    assert_eq!(traj.qd_rad_s.len(), n);
    assert_eq!(traj.qdd_rad_s2.len(), n);
}

#[test]
fn random_paths_respect_the_limits_by_finite_differences() {
    let limits = panda_limits();
    let options = TimingOptions::default();
    for seed in 0..20u64 {
        let path = random_path(seed, 5 + (seed as usize % 11));
        let traj = time_optimal(&path, &limits, &options).unwrap();
        check_sampling(&traj, options.period_s);
        let (rv, ra) = finite_difference_ratios(&traj, &limits);
        assert!(rv <= 1.0 + 1e-9, "seed {seed}: velocity ratio {rv}");
        assert!(ra <= 1.0 + 1e-6, "seed {seed}: acceleration ratio {ra}");
        // Time-optimal: some joint is at (or close to) a limit. 16 ms finite differences
        // average, so "close" is loose here.
        assert!(
            rv.max(ra) > 0.9,
            "seed {seed}: far from every limit ({rv}, {ra})"
        );
        // The reported velocities and accelerations are within the limits too.
        for (qd, qdd) in traj.qd_rad_s.iter().zip(&traj.qdd_rad_s2) {
            for j in 0..7 {
                let (rv, ra) = (
                    qd[j].abs() / limits.max_velocity_rad_s[j],
                    qdd[j].abs() / limits.max_acceleration_rad_s2[j],
                );
                assert!(
                    rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-9,
                    "seed {seed} joint {j}: {rv} {ra} stretch {}",
                    traj.limit_stretch
                );
            }
        }
        assert!(traj.limit_stretch >= 1.0 && traj.limit_stretch < 1.01);
    }
}

#[test]
fn starts_and_ends_at_rest_at_the_first_and_last_waypoint() {
    let limits = panda_limits();
    let path = random_path(7, 9);
    let traj = time_optimal(&path, &limits, &TimingOptions::default()).unwrap();
    let (first, last) = (&traj.q_rad[0], traj.q_rad.last().unwrap());
    assert_eq!(first, &path[0]);
    assert_eq!(last, &path[8]);
    assert!(traj.qd_rad_s[0].iter().all(|v| *v == 0.0));
    assert!(traj.qd_rad_s.last().unwrap().iter().all(|v| *v == 0.0));
    // Just after the start and before the end the speed is small (it grows from 0 at a
    // bounded acceleration).
    let n = traj.time_s.len();
    for j in 0..7 {
        let a = limits.max_acceleration_rad_s2[j];
        assert!(traj.qd_rad_s[1][j].abs() <= a * traj.time_s[1] * (1.0 + 1e-9));
        let dt_end = traj.time_s[n - 1] - traj.time_s[n - 2];
        assert!(traj.qd_rad_s[n - 2][j].abs() <= a * dt_end * (1.0 + 1e-9));
    }
}

#[test]
fn the_samples_reported_velocity_matches_the_positions() {
    // Mean of the reported velocity over a step (trapezoidal rule) against Δq/Δt.
    let limits = panda_limits();
    let traj = time_optimal(&random_path(3, 6), &limits, &TimingOptions::default()).unwrap();
    for k in 0..traj.time_s.len() - 1 {
        let h = traj.time_s[k + 1] - traj.time_s[k];
        for j in 0..7 {
            let fd = (traj.q_rad[k + 1][j] - traj.q_rad[k][j]) / h;
            let mean = 0.5 * (traj.qd_rad_s[k][j] + traj.qd_rad_s[k + 1][j]);
            // The trapezoidal rule is exact up to h²/12 · max|q⃛|.
            assert!((fd - mean).abs() < 0.05, "k {k} j {j}: {fd} vs {mean}");
        }
    }
}

#[test]
fn one_joint_straight_segment_has_the_trapezoid_duration() {
    let limits = panda_limits();
    for (joint, d) in [(0usize, 2.0f64), (1, 0.2), (3, 1.0), (6, 3.0), (5, 0.05)] {
        let mut a = vec![0.1; 7];
        let mut b = a.clone();
        a[joint] = -d / 2.0;
        b[joint] = d / 2.0;
        let traj = time_optimal(&[a, b], &limits, &TimingOptions::default()).unwrap();
        let expected = trapezoid(
            d,
            limits.max_velocity_rad_s[joint],
            limits.max_acceleration_rad_s2[joint],
        );
        let rel = (traj.duration_s - expected).abs() / expected;
        assert!(
            rel < 1e-5,
            "joint {joint} d {d}: {} s vs {expected} s ({rel:.2e})",
            traj.duration_s
        );
        assert!(traj.duration_s >= expected * (1.0 - 1e-12));
        assert!(traj.max_deviation_from_polyline_rad < 1e-12);
        // The other joints do not move at all.
        for q in &traj.q_rad {
            for (j, v) in q.iter().enumerate() {
                if j != joint {
                    assert_eq!(*v, 0.1);
                }
            }
        }
    }
}

#[test]
fn multi_joint_straight_segment_is_the_trapezoid_of_the_slowest_joint_ratio() {
    // Along q0 + σ d (σ the arc length), |q̇_j| = |d_j| σ̇ / ‖d‖: the path speed is capped by
    // min_j v_j ‖d‖/|d_j| and the path acceleration by min_j a_j ‖d‖/|d_j|.
    let limits = panda_limits();
    let a = vec![0.0, -0.5, 0.3, -2.0, 0.0, 1.0, -1.0];
    let b = vec![1.5, 0.5, -0.3, -0.5, 2.0, 2.5, 1.5];
    let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| y - x).collect();
    let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    let vs = (0..7)
        .map(|j| limits.max_velocity_rad_s[j] * len / d[j].abs())
        .fold(f64::INFINITY, f64::min);
    let as_ = (0..7)
        .map(|j| limits.max_acceleration_rad_s2[j] * len / d[j].abs())
        .fold(f64::INFINITY, f64::min);
    let expected = trapezoid(len, vs, as_);
    let traj = time_optimal(&[a, b], &limits, &TimingOptions::default()).unwrap();
    let rel = (traj.duration_s - expected).abs() / expected;
    assert!(rel < 1e-5, "{} vs {expected} ({rel:.2e})", traj.duration_s);
}

#[test]
fn bang_bang_when_the_speed_limit_is_not_reached() {
    let limits = JointLimits {
        max_velocity_rad_s: vec![10.0, 10.0],
        max_acceleration_rad_s2: vec![2.0, 4.0],
        max_jerk_rad_s3: None,
    };
    let traj = time_optimal(
        &[vec![0.0, 0.0], vec![1.0, 0.0]],
        &limits,
        &TimingOptions::default(),
    )
    .unwrap();
    let expected = 2.0 * (1.0f64 / 2.0).sqrt();
    assert!((traj.duration_s - expected).abs() < 1e-9 * expected);
}

#[test]
fn deterministic_bit_for_bit() {
    let limits = panda_limits();
    let path = random_path(11, 12);
    for options in [
        TimingOptions::default(),
        TimingOptions {
            polyline_tolerance_rad: Some(0.02),
            ..TimingOptions::default()
        },
    ] {
        let a = time_optimal(&path, &limits, &options).unwrap();
        // Another problem in between (larger grid, other limits): nothing carries over.
        let other = TimingOptions {
            grid_intervals: 3000,
            ..options.clone()
        };
        time_optimal(&random_path(12, 5), &limits, &other).unwrap();
        let b = time_optimal(&path, &limits, &options).unwrap();
        let bits = |t: &JointTrajectory| {
            let mut v: Vec<u64> = vec![t.duration_s.to_bits(), t.limit_stretch.to_bits()];
            for rows in [&t.q_rad, &t.qd_rad_s, &t.qdd_rad_s2] {
                v.extend(rows.iter().flatten().map(|x| x.to_bits()));
            }
            v.extend(t.time_s.iter().map(|x| x.to_bits()));
            v
        };
        assert_eq!(bits(&a), bits(&b));
    }
}

#[test]
fn duplicate_waypoints_are_dropped() {
    let limits = panda_limits();
    let path = random_path(5, 5);
    let mut doubled = Vec::new();
    for p in &path {
        doubled.push(p.clone());
        doubled.push(p.clone());
    }
    let a = time_optimal(&path, &limits, &TimingOptions::default()).unwrap();
    let b = time_optimal(&doubled, &limits, &TimingOptions::default()).unwrap();
    assert_eq!(a, b);
    // All the same: no motion, one sample.
    let still = time_optimal(
        &[path[0].clone(), path[0].clone()],
        &limits,
        &TimingOptions::default(),
    )
    .unwrap();
    assert_eq!(still.duration_s, 0.0);
    assert_eq!(still.time_s, vec![0.0]);
    assert_eq!(still.q_rad, vec![path[0].clone()]);
}

#[test]
fn polyline_tolerance_bounds_the_deviation() {
    let limits = panda_limits();
    let path = random_path(2, 8);
    let free = time_optimal(&path, &limits, &TimingOptions::default()).unwrap();
    assert!(free.max_deviation_from_polyline_rad > 0.05);
    for tol in [0.05, 0.01] {
        let options = TimingOptions {
            polyline_tolerance_rad: Some(tol),
            ..TimingOptions::default()
        };
        let traj = time_optimal(&path, &limits, &options).unwrap();
        assert!(
            traj.max_deviation_from_polyline_rad <= tol * 1.01,
            "tol {tol}: {}",
            traj.max_deviation_from_polyline_rad
        );
        // Independent check of every sample against the whole polyline.
        for q in &traj.q_rad {
            let d = path
                .windows(2)
                .map(|w| segment_distance(q, &w[0], &w[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(d <= traj.max_deviation_from_polyline_rad + 1e-12);
        }
        let (rv, ra) = finite_difference_ratios(&traj, &limits);
        assert!(rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-6, "{rv} {ra}");
        // Closer to the corners is slower.
        assert!(traj.duration_s > free.duration_s);
        // Every knot is on the polyline.
        for k in &traj.knots_rad {
            let d = path
                .windows(2)
                .map(|w| segment_distance(k, &w[0], &w[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-12);
        }
    }
}

fn segment_distance(q: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
    let dd: f64 = d.iter().map(|x| x * x).sum();
    let l = (q
        .iter()
        .zip(a)
        .zip(&d)
        .map(|((q, a), d)| (q - a) * d)
        .sum::<f64>()
        / dd)
        .clamp(0.0, 1.0);
    q.iter()
        .zip(a)
        .zip(&d)
        .map(|((q, a), d)| (q - a - l * d).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn limits_from_robots() {
    let panda = panda_limits();
    assert_eq!(
        panda.max_acceleration_rad_s2,
        PANDA_MAX_ACCELERATION_RAD_S2.to_vec()
    );
    assert_eq!(
        panda.max_velocity_rad_s,
        vec![2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
    );
    let scr3 = JointLimits::from_robot(&Robot::scr3());
    assert_eq!(scr3.dof(), 7);
    for (v, a) in scr3
        .max_velocity_rad_s
        .iter()
        .zip(&scr3.max_acceleration_rad_s2)
    {
        assert_eq!(*a, 2.0 * v);
    }
    let custom = scr3.clone().with_max_acceleration(vec![1.0; 7]);
    assert_eq!(custom.max_acceleration_rad_s2, vec![1.0; 7]);
    assert_eq!(custom.max_velocity_rad_s, scr3.max_velocity_rad_s);
}

#[test]
fn bad_input_is_an_input_error() {
    let limits = panda_limits();
    let ok = random_path(1, 3);
    let options = TimingOptions::default();
    let err = |path: &[Vec<f64>], limits: &JointLimits, options: &TimingOptions| {
        time_optimal(path, limits, options).unwrap_err()
    };
    assert_eq!(
        err(&ok[..1], &limits, &options),
        TimingError::TooFewWaypoints(1)
    );
    assert_eq!(err(&[], &limits, &options), TimingError::TooFewWaypoints(0));
    let mut short = ok.clone();
    short[1].pop();
    assert!(matches!(
        err(&short, &limits, &options),
        TimingError::WrongDof {
            got: 6,
            expected: 7,
            ..
        }
    ));
    let mut nan = ok.clone();
    nan[2][4] = f64::NAN;
    assert!(matches!(
        err(&nan, &limits, &options),
        TimingError::NotFinite {
            waypoint: 2,
            joint: 4,
            ..
        }
    ));
    let mut inf = ok.clone();
    inf[0][0] = f64::INFINITY;
    assert!(matches!(
        err(&inf, &limits, &options),
        TimingError::NotFinite { .. }
    ));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut l = limits.clone();
        l.max_velocity_rad_s[3] = bad;
        assert!(matches!(
            err(&ok, &l, &options),
            TimingError::InvalidLimit {
                what: "max_velocity_rad_s",
                joint: 3,
                ..
            }
        ));
        let mut l = limits.clone();
        l.max_acceleration_rad_s2[6] = bad;
        assert!(matches!(
            err(&ok, &l, &options),
            TimingError::InvalidLimit {
                what: "max_acceleration_rad_s2",
                joint: 6,
                ..
            }
        ));
    }
    let mut l = limits.clone();
    l.max_acceleration_rad_s2.pop();
    assert!(matches!(
        err(&ok, &l, &options),
        TimingError::WrongDof { .. }
    ));
    for o in [
        TimingOptions {
            period_s: 0.0,
            ..TimingOptions::default()
        },
        TimingOptions {
            period_s: f64::NAN,
            ..TimingOptions::default()
        },
        TimingOptions {
            grid_intervals: 0,
            ..TimingOptions::default()
        },
        TimingOptions {
            polyline_tolerance_rad: Some(-0.1),
            ..TimingOptions::default()
        },
    ] {
        assert!(matches!(
            err(&ok, &limits, &o),
            TimingError::InvalidOption(_)
        ));
    }
}

#[test]
fn solver_failure_is_not_an_input_error() {
    // A tolerance that needs far more knots than allowed: the input is valid, the
    // calculation gives up.
    let limits = panda_limits();
    let options = TimingOptions {
        polyline_tolerance_rad: Some(1e-9),
        ..TimingOptions::default()
    };
    assert!(matches!(
        time_optimal(&random_path(4, 6), &limits, &options),
        Err(TimingError::Solver(_))
    ));
}

#[test]
fn local_refinement_is_shorter_than_the_stretch_alone_and_both_keep_the_limits() {
    let limits = panda_limits();
    let stretch_only = TimingOptions {
        refine_rounds: 0,
        ..TimingOptions::default()
    };
    let one_round = TimingOptions {
        refine_rounds: 1,
        ..TimingOptions::default()
    };
    for seed in 20..25u64 {
        let path = random_path(seed, 8);
        let refined = time_optimal(&path, &limits, &one_round).unwrap();
        let stretched = time_optimal(&path, &limits, &stretch_only).unwrap();
        for traj in [&refined, &stretched] {
            let (rv, ra) = finite_difference_ratios(traj, &limits);
            assert!(
                rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-6,
                "seed {seed}: {rv} {ra}"
            );
        }
        // Between grid points the unrefined solution exceeds some limit, by well under 1 %.
        assert!(stretched.limit_stretch > 1.0 && stretched.limit_stretch < 1.01);
        assert!(refined.limit_stretch < stretched.limit_stretch);
        assert!(refined.duration_s < stretched.duration_s);
        assert!(refined.duration_s > stretched.duration_s * 0.99);
    }
}

#[test]
fn awkward_but_valid_paths_are_timed() {
    let limits = panda_limits();
    let options = TimingOptions::default();
    let a = vec![0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0];
    let mut b = a.clone();
    b[0] = 1.0;
    b[3] = -1.0;
    let mut tiny = a.clone();
    tiny[2] += 1e-6;
    let long_walk = random_path(30, 300);
    let cases: Vec<(&str, Vec<Vec<f64>>)> = vec![
        ("there and back", vec![a.clone(), b.clone(), a.clone()]),
        ("tiny step", vec![a.clone(), tiny, b.clone()]),
        ("collinear", {
            let mid: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
            vec![a.clone(), mid, b.clone()]
        }),
        ("300 waypoints", long_walk),
    ];
    for (name, path) in cases {
        for tolerance in [None, Some(0.05)] {
            let opts = TimingOptions {
                polyline_tolerance_rad: tolerance,
                ..options.clone()
            };
            let traj = time_optimal(&path, &limits, &opts)
                .unwrap_or_else(|e| panic!("{name} {tolerance:?}: {e}"));
            let (rv, ra) = finite_difference_ratios(&traj, &limits);
            assert!(rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-6, "{name}: {rv} {ra}");
            assert_eq!(traj.q_rad.last().unwrap(), path.last().unwrap(), "{name}");
        }
    }
    // One joint.
    let one = JointLimits {
        max_velocity_rad_s: vec![1.0],
        max_acceleration_rad_s2: vec![1.0],
        max_jerk_rad_s3: None,
    };
    let traj = time_optimal(&[vec![0.0], vec![1.0], vec![0.5]], &one, &options).unwrap();
    assert!(traj.duration_s > 2.0);
}

/// `limits` without their jerk limit (the second-order timing of the same path).
fn jerk_free(limits: &JointLimits) -> JointLimits {
    JointLimits {
        max_jerk_rad_s3: None,
        ..limits.clone()
    }
}

/// Fastest rest-to-rest move over `h` under speed `v`, acceleration `a` and jerk `j` limits:
/// the seven-phase double-S profile (Biagiotti & Melchiorri, *Trajectory Planning for Automatic
/// Machines and Robots*, 2008, §3.4).
fn double_s(h: f64, v: f64, a: f64, j: f64) -> f64 {
    // Acceleration phase to full speed: jerk-limited ramps, with or without a constant part.
    let (tj, ta) = if v * j >= a * a {
        (a / j, a / j + v / a)
    } else {
        ((v / j).sqrt(), 2.0 * (v / j).sqrt())
    };
    if h >= v * ta {
        return h / v + ta;
    }
    // Full speed is not reached.
    if h >= 2.0 * a.powi(3) / (j * j) {
        let tj = a / j;
        let ta = tj / 2.0 + ((tj / 2.0).powi(2) + h / a).sqrt();
        2.0 * ta
    } else {
        let _ = tj;
        4.0 * (h / (2.0 * j)).cbrt()
    }
}

/// Largest `|6 · third divided difference| / J_j` of the samples: the divided difference over
/// four samples is a weighted mean of `q⃛ / 6` (its Peano kernel, a B-spline, is ≥ 0), so it
/// cannot exceed the continuous maximum.
fn finite_difference_jerk_ratio(traj: &JointTrajectory, max_jerk: &[f64]) -> f64 {
    let (t, q) = (&traj.time_s, &traj.q_rad);
    let mut worst: f64 = 0.0;
    for k in 0..t.len().saturating_sub(3) {
        if (0..3).any(|i| t[k + i + 1] - t[k + i] < 1e-3) {
            continue;
        }
        for (j, jm) in max_jerk.iter().enumerate() {
            let d1: Vec<f64> = (0..3)
                .map(|i| (q[k + i + 1][j] - q[k + i][j]) / (t[k + i + 1] - t[k + i]))
                .collect();
            let d2: Vec<f64> = (0..2)
                .map(|i| (d1[i + 1] - d1[i]) / (t[k + i + 2] - t[k + i]))
                .collect();
            let d3 = (d2[1] - d2[0]) / (t[k + 3] - t[k]);
            worst = worst.max((6.0 * d3).abs() / jm);
        }
    }
    worst
}

#[test]
fn jerk_limited_straight_moves_match_the_double_s_profile() {
    // (distance rad, v, a, j): cruise with a constant-acceleration phase, cruise with
    // jerk-only ramps (a not reached), no cruise, a move too short for full acceleration, the
    // Panda's datasheet limits of joint 1 and a tenth of its jerk, a jerk limit 500× the
    // acceleration limit, and long moves (the grid grows with the length).
    for (h, v, a, j) in [
        (2.0, 1.0, 2.0, 10.0),
        (2.0, 1.0, 4.0, 4.0),
        (0.3, 2.0, 2.0, 10.0),
        (0.05, 2.0, 2.0, 10.0),
        (1.0, 2.6, 15.0, 7500.0),
        (1.0, 2.6, 15.0, 750.0),
        (1.0, 1.0, 2.0, 1e3),
        (5.0, 1.0, 2.0, 10.0),
        (10.0, 1.0, 2.0, 10.0),
        (30.0, 1.0, 2.0, 10.0),
    ] {
        let traj = check_straight_move(h, v, a, j, 0.01);
        // The reported jerk reaches the limit (it is the model's, checked against the
        // positions in `jerk_limited_samples_agree_with_their_finite_differences`): the given
        // one, or the one the programme is posed with where `J v / a²` is above
        // `MAX_JERK_NUMBER` (the 1,000 rad/s³ case: 800).
        let posed = j.min(MAX_JERK_NUMBER * a * a / v);
        let qddd = traj.qddd_rad_s3.as_ref().expect("jerk-limited");
        let peak = qddd.iter().map(|r| r[0].abs()).fold(0.0, f64::max);
        assert!(
            peak <= posed * (1.0 + 1e-6) && peak >= 0.9 * posed,
            "peak jerk {peak} of {posed}"
        );
        // Without the jerk limit the same move is faster (the trapezoid).
        let (path, limits) = straight_move(h, v, a, j);
        let free = time_optimal(&path, &jerk_free(&limits), &TimingOptions::default()).unwrap();
        assert!(free.duration_s < traj.duration_s && free.qddd_rad_s3.is_none());
    }
}

/// Jerk limits far from the scale of the velocity and acceleration limits (`J v / a²` from
/// 0.0125 to 2.5·10¹¹, and up to 2.5·10⁹ with a velocity limit the move cannot reach): every
/// straight move is timed, keeps the given limits (finite differences of the samples), and
/// lasts little longer than the analytic double-S optimum of the given limits: +1.03 % at the
/// low end, where velocity and acceleration limits that cannot bind are lowered (the grid's
/// error on a motion of jerk phases only), within 1 % at the high end (2 % for 10¹² and with
/// the loose velocity limit). Before the limits were conditioned (`jerk::conditioned`) the
/// solver failed on the first move and the two at 10¹², and was 4 % and 14 % over the
/// optimum at 10⁴ and 10⁶; capping the jerk at the velocity limit instead of the speed the
/// move can reach gave +19.6 % for v 100, J 10⁶.
#[test]
fn jerk_limits_far_from_the_acceleration_scale_are_met() {
    for (h, j, within) in [
        (1.0, 0.05, 0.015),
        (0.2, 0.1, 0.015),
        (1.0, 0.5, 0.015),
        (1.0, 1e4, 0.01),
        (1.0, 1e6, 0.01),
        (1.0, 1e12, 0.02),
        (3.0, 1e12, 0.02),
    ] {
        check_straight_move(h, 1.0, 2.0, j, within);
    }
    // A velocity limit far above what the move reaches: the acceleration rules.
    for (h, j) in [(1.0, 1e4), (1.0, 1e6), (0.3, 1e8)] {
        check_straight_move(h, 100.0, 2.0, j, 0.02);
    }
}

/// A straight move of `h` rad under `v`, `a`, `j`: the path and the limits. The second joint
/// moves a tenth as far under ten times the limits, so joint 0 rules.
fn straight_move(h: f64, v: f64, a: f64, j: f64) -> ([Vec<f64>; 2], JointLimits) {
    let limits = JointLimits {
        max_velocity_rad_s: vec![v, 10.0 * v],
        max_acceleration_rad_s2: vec![a, 10.0 * a],
        max_jerk_rad_s3: Some(vec![j, 10.0 * j]),
    };
    ([vec![0.0, 0.0], vec![h, 0.1 * h]], limits)
}

/// The [`straight_move`] timed within `within` of the double-S, its samples regular and within
/// the limits by finite differences; its trajectory.
fn check_straight_move(h: f64, v: f64, a: f64, j: f64, within: f64) -> JointTrajectory {
    let (path, limits) = straight_move(h, v, a, j);
    let reference = double_s(h, v, a, j);
    let options = TimingOptions::default();
    let traj = time_optimal(&path, &limits, &options)
        .unwrap_or_else(|e| panic!("h {h} v {v} a {a} j {j}: {e}"));
    let excess = traj.duration_s / reference - 1.0;
    assert!(
        (-1e-9..within).contains(&excess),
        "h {h} v {v} a {a} j {j}: {} s against the double-S {reference} s",
        traj.duration_s
    );
    check_sampling(&traj, options.period_s);
    let (rv, ra) = finite_difference_ratios(&traj, &limits);
    let rj = finite_difference_jerk_ratio(&traj, &[j, 10.0 * j]);
    assert!(
        rv <= 1.0 + 1e-6 && ra <= 1.0 + 1e-6 && rj <= 1.0 + 1e-6,
        "h {h} v {v} a {a} j {j}: {rv} {ra} {rj}"
    );
    traj
}

#[test]
fn jerk_limited_random_panda_paths_keep_every_limit() {
    let base = panda_limits();
    // Five times the acceleration limits (full acceleration in 0.2 s).
    let jerk: Vec<f64> = base
        .max_acceleration_rad_s2
        .iter()
        .map(|a| 5.0 * a)
        .collect();
    let limits = base.clone().with_max_jerk(jerk.clone());
    let options = TimingOptions {
        polyline_tolerance_rad: Some(0.05),
        ..TimingOptions::default()
    };
    for seed in 0..3u64 {
        let path = random_path(seed, 5);
        let traj = time_optimal(&path, &limits, &options).unwrap();
        check_sampling(&traj, options.period_s);
        assert_eq!(&traj.q_rad[0], &path[0]);
        assert_eq!(traj.q_rad.last().unwrap(), path.last().unwrap());
        // Every limit, recomputed from the positions alone.
        let (rv, ra) = finite_difference_ratios(&traj, &limits);
        let rj = finite_difference_jerk_ratio(&traj, &jerk);
        assert!(
            rv <= 1.0 + 1e-6 && ra <= 1.0 + 1e-6 && rj <= 1.0 + 1e-6,
            "seed {seed}: {rv} {ra} {rj}"
        );
        // ... and the reported jerk at every sample.
        for row in traj.qddd_rad_s3.as_ref().unwrap() {
            for (q, jm) in row.iter().zip(&jerk) {
                assert!(
                    q.abs() <= jm * (1.0 + 1e-6),
                    "seed {seed}: jerk {q} of {jm}"
                );
            }
        }
        assert!(traj.max_deviation_from_polyline_rad <= 0.05 + 1e-12);
        // Without the jerk limit: faster, and far above the limit somewhere.
        let free = time_optimal(&path, &base, &options).unwrap();
        assert!(free.duration_s < traj.duration_s, "seed {seed}");
        assert!(
            finite_difference_jerk_ratio(&free, &jerk) > 3.0,
            "seed {seed}"
        );
        // Bit for bit again.
        assert_eq!(time_optimal(&path, &limits, &options).unwrap(), traj);
    }
}

#[test]
fn bad_jerk_limits_are_input_errors() {
    let path = [vec![0.0, 0.0], vec![1.0, 1.0]];
    let limits = |jerk: Vec<f64>| JointLimits {
        max_velocity_rad_s: vec![1.0, 1.0],
        max_acceleration_rad_s2: vec![1.0, 1.0],
        max_jerk_rad_s3: Some(jerk),
    };
    let options = TimingOptions::default();
    assert!(matches!(
        time_optimal(&path, &limits(vec![1.0]), &options),
        Err(TimingError::WrongDof {
            got: 1,
            expected: 2,
            ..
        })
    ));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            time_optimal(&path, &limits(vec![1.0, bad]), &options),
            Err(TimingError::InvalidLimit {
                what: "max_jerk_rad_s3",
                joint: 1,
                ..
            })
        ));
    }
    let coarse = TimingOptions {
        jerk_grid_intervals: 4,
        ..TimingOptions::default()
    };
    assert!(matches!(
        time_optimal(&path, &limits(vec![1.0, 1.0]), &coarse),
        Err(TimingError::InvalidOption(_))
    ));
}

/// A corner rounded by a blend halved many times leaves a few waypoints micro-radians apart;
/// the jerk-limited timing merges them (`JERK_MERGE_TOLERANCE_RAD`) instead of failing on the
/// spline's huge third derivative there, and still ends exactly at the last waypoint.
#[test]
fn jerk_limited_timing_survives_micro_segments_at_a_corner() {
    use m2acd_planner::timing::JERK_MERGE_TOLERANCE_RAD;
    let corner = [0.4, 0.2, -0.1];
    let mut path = vec![vec![0.0, 0.0, 0.0]];
    // A micro-arc of five points 5e-7 rad apart turning from +x to +y at the corner.
    for k in 0..5 {
        let a = std::f64::consts::FRAC_PI_2 * k as f64 / 4.0;
        let r = 5e-7 / (std::f64::consts::FRAC_PI_2 / 4.0);
        path.push(vec![
            corner[0] + r * a.sin(),
            corner[1] + r * (1.0 - a.cos()),
            corner[2],
        ]);
    }
    path.push(vec![0.4, 0.7, -0.1]);
    path.push(vec![0.4, 0.7, -0.1 + 8e-6]);
    // The end, within the merge tolerance of the last two waypoints.
    path.push(vec![0.4, 0.7, -0.1 + 1e-6]);
    let limits = JointLimits {
        max_velocity_rad_s: vec![1.5; 3],
        max_acceleration_rad_s2: vec![3.0; 3],
        max_jerk_rad_s3: Some(vec![30.0; 3]),
    };
    let options = TimingOptions {
        polyline_tolerance_rad: Some(0.01),
        ..TimingOptions::default()
    };
    let traj = time_optimal(&path, &limits, &options).unwrap();
    assert_eq!(traj.q_rad.last().unwrap(), path.last().unwrap());
    assert_eq!(&traj.q_rad[0], &path[0]);
    let (rv, ra) = finite_difference_ratios(&traj, &limits);
    let rj = finite_difference_jerk_ratio(&traj, &[30.0; 3]);
    assert!(
        rv <= 1.0 + 1e-6 && ra <= 1.0 + 1e-6 && rj <= 1.0 + 1e-6,
        "{rv} {ra} {rj}"
    );
    // Within the polyline tolerance of the merged polyline, itself within the merge
    // tolerance of the given one: every sample against the given polyline.
    assert!(traj.max_deviation_from_polyline_rad <= 0.01 + 1e-12);
    let to_polyline = |q: &[f64]| -> f64 {
        path.windows(2)
            .map(|w| {
                let d: Vec<f64> = w[1].iter().zip(&w[0]).map(|(b, a)| b - a).collect();
                let dd: f64 = d.iter().map(|x| x * x).sum();
                let t = if dd > 0.0 {
                    (q.iter()
                        .zip(&w[0])
                        .zip(&d)
                        .map(|((q, a), d)| (q - a) * d)
                        .sum::<f64>()
                        / dd)
                        .clamp(0.0, 1.0)
                } else {
                    0.0
                };
                q.iter()
                    .zip(&w[0])
                    .zip(&d)
                    .map(|((q, a), d)| (q - a - t * d).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };
    for q in &traj.q_rad {
        assert!(to_polyline(q) <= 0.01 + JERK_MERGE_TOLERANCE_RAD, "{q:?}");
    }
    // Not slowed down by a sliver of a last segment: about the jerk-free duration's order.
    let free = time_optimal(&path, &jerk_free(&limits), &options).unwrap();
    assert!(
        traj.duration_s < 2.0 * free.duration_s,
        "{} s against {} s",
        traj.duration_s,
        free.duration_s
    );
    for w in traj.knots_rad.windows(2) {
        let d: f64 = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d > JERK_MERGE_TOLERANCE_RAD * 0.5, "a knot step of {d} rad");
    }
}

/// The positions come from copp's inverse map `s(t)`, the velocities, accelerations and jerks
/// from our model of copp's intervals (`jerk::Profile::state`): at a 0.5 ms period their
/// central differences agree, which they would not if the two disagreed on the time law.
#[test]
fn jerk_limited_samples_agree_with_their_finite_differences() {
    let base = panda_limits();
    let jerk: Vec<f64> = base
        .max_acceleration_rad_s2
        .iter()
        .map(|a| 5.0 * a)
        .collect();
    let limits = base.with_max_jerk(jerk.clone());
    let options = TimingOptions {
        period_s: 0.0005,
        polyline_tolerance_rad: Some(0.05),
        ..TimingOptions::default()
    };
    let traj = time_optimal(&random_path(7, 4), &limits, &options).unwrap();
    let qd = &traj.qd_rad_s;
    let qdd = &traj.qdd_rad_s2;
    let h = options.period_s;
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for k in 1..traj.time_s.len() - 2 {
        for j in 0..7 {
            let v = (traj.q_rad[k + 1][j] - traj.q_rad[k - 1][j]) / (2.0 * h);
            worst_v = worst_v.max((v - qd[k][j]).abs() / limits.max_velocity_rad_s[j]);
            let a = (qd[k + 1][j] - qd[k - 1][j]) / (2.0 * h);
            worst_a = worst_a.max((a - qdd[k][j]).abs() / limits.max_acceleration_rad_s2[j]);
        }
    }
    // Central differences err by h²/6 · max|q⃛| (velocity) and h²/6 · max|q⁗| (acceleration,
    // up to the jumps of the jerk at the stations: h · J).
    assert!(worst_v < 1e-5, "velocity against positions: {worst_v}");
    assert!(
        worst_a < 0.005,
        "acceleration against velocities: {worst_a}"
    );
}

/// A trajectory of more than `MAX_SAMPLES` samples is refused from the joint travel alone:
/// 10⁵ rad of a joint at the Panda's 2.175 rad/s is 4.6·10⁴ s, 2.9·10⁶ samples of 16 ms. Just
/// under the cap the same kind of path is timed, and lasts at least travel / speed.
#[test]
fn a_trajectory_of_more_than_max_samples_is_invalid_input() {
    let limits = panda_limits();
    let far = vec![vec![0.0; 7], {
        let mut q = vec![0.0; 7];
        q[0] = 1e5;
        q
    }];
    match time_optimal(&far, &limits, &TimingOptions::default()) {
        Err(TimingError::InvalidOption(m)) => assert!(m.contains("samples"), "{m}"),
        other => panic!("{:?}", other.map(|t| t.duration_s)),
    }
    let near = vec![vec![0.0; 7], {
        let mut q = vec![0.0; 7];
        q[0] = 100.0;
        q
    }];
    let t = time_optimal(&near, &limits, &TimingOptions::default()).unwrap();
    assert!(t.duration_s >= 100.0 / limits.max_velocity_rad_s[0]);
    assert!(t.time_s.len() <= m2acd_planner::timing::MAX_SAMPLES);
}

/// Largest chord speed of the TCP (FK of the samples), m/s, over steps of at least 1 ms.
fn tcp_chord_speed(robot: &Robot, traj: &JointTrajectory) -> f64 {
    let p: Vec<_> = traj
        .q_rad
        .iter()
        .map(|q| robot.fk(q).unwrap().translation.vector)
        .collect();
    (1..p.len())
        .filter(|&k| traj.time_s[k] - traj.time_s[k - 1] >= 1e-3)
        .map(|k| (p[k] - p[k - 1]).norm() / (traj.time_s[k] - traj.time_s[k - 1]))
        .fold(0.0, f64::max)
}

/// Largest TCP acceleration by second differences of the FK positions of the samples, m/s²,
/// over equal steps (the last, shorter step left out).
fn tcp_second_difference_accel(robot: &Robot, traj: &JointTrajectory) -> f64 {
    let p: Vec<_> = traj
        .q_rad
        .iter()
        .map(|q| robot.fk(q).unwrap().translation.vector)
        .collect();
    let t = &traj.time_s;
    (1..p.len().saturating_sub(1))
        .filter(|&k| ((t[k + 1] - t[k]) - (t[k] - t[k - 1])).abs() < 1e-9)
        .map(|k| {
            let h = t[k] - t[k - 1];
            (p[k + 1] - 2.0 * p[k] + p[k - 1]).norm() / (h * h)
        })
        .fold(0.0, f64::max)
}

/// `time_optimal_with_tcp` on random SCR3 paths, under half the TCP peak speed of the
/// joint-limited timing, then under 0.4× its peak acceleration: the TCP's chord speeds and
/// second differences (FK of the samples, not the Jacobian) stay within the bound (1 % and
/// 3 %: it is imposed at the grid stations), the joint limits hold, the path ends where it
/// should, and the law is faster than the uniform stretch to the same peak (2× and 1/√0.4).
/// Bad bounds are input errors.
#[test]
fn the_tcp_bounds_hold_and_beat_the_uniform_stretch() {
    use m2acd_planner::timing::{time_optimal_with_tcp, TcpLimits};

    let robot = Robot::scr3();
    let limits = JointLimits::from_robot(&robot);
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let options = TimingOptions::default();
    for _ in 0..5 {
        let path: Vec<Vec<f64>> = (0..4)
            .map(|_| {
                (0..7)
                    .map(|j| rng.random_range(0.5 * lo[j]..0.5 * hi[j]))
                    .collect()
            })
            .collect();
        let free = time_optimal(&path, &limits, &options).unwrap();
        let peak = tcp_chord_speed(&robot, &free);
        let bound = TcpLimits {
            max_speed_m_s: 0.5 * peak,
            max_accel_m_s2: f64::INFINITY,
        };
        let slow = time_optimal_with_tcp(&path, &limits, &options, &robot, &bound).unwrap();
        let v = tcp_chord_speed(&robot, &slow);
        assert!(v <= 0.5 * peak * 1.01, "{v} m/s against {}", 0.5 * peak);
        let (rv, ra) = finite_difference_ratios(&slow, &limits);
        assert!(rv <= 1.0 + 1e-6 && ra <= 1.0 + 1e-6, "{rv} {ra}");
        assert_eq!(slow.q_rad.last(), path.last());
        assert!(
            slow.duration_s > free.duration_s && slow.duration_s < 2.0 * free.duration_s,
            "{} s against {} s free",
            slow.duration_s,
            free.duration_s
        );
        let peak_a = tcp_second_difference_accel(&robot, &free);
        let bound = TcpLimits {
            max_speed_m_s: f64::INFINITY,
            max_accel_m_s2: 0.4 * peak_a,
        };
        let gentle = time_optimal_with_tcp(&path, &limits, &options, &robot, &bound).unwrap();
        let acc = tcp_second_difference_accel(&robot, &gentle);
        assert!(
            acc <= 0.4 * peak_a * 1.03,
            "{acc} m/s² against {}",
            0.4 * peak_a
        );
        let (rv, ra) = finite_difference_ratios(&gentle, &limits);
        assert!(rv <= 1.0 + 1e-6 && ra <= 1.0 + 1e-6, "{rv} {ra}");
        assert!(
            gentle.duration_s > free.duration_s
                && gentle.duration_s < free.duration_s / 0.4f64.sqrt(),
            "{} s against {} s free",
            gentle.duration_s,
            free.duration_s
        );
    }
    let path = [vec![0.0; 7], vec![0.3; 7]];
    for speed in [0.0, -1.0, f64::NAN] {
        let bound = TcpLimits {
            max_speed_m_s: speed,
            max_accel_m_s2: 1.0,
        };
        let e = time_optimal_with_tcp(&path, &limits, &options, &robot, &bound).unwrap_err();
        assert!(matches!(e, TimingError::InvalidOption(_)), "{speed}: {e}");
    }
    let two = JointLimits {
        max_velocity_rad_s: vec![1.0; 2],
        max_acceleration_rad_s2: vec![1.0; 2],
        max_jerk_rad_s3: None,
    };
    let bound = TcpLimits {
        max_speed_m_s: 0.1,
        max_accel_m_s2: f64::INFINITY,
    };
    let e = time_optimal_with_tcp(
        &[vec![0.0; 2], vec![1.0; 2]],
        &two,
        &options,
        &robot,
        &bound,
    )
    .unwrap_err();
    assert!(matches!(e, TimingError::InvalidOption(_)), "{e}");
}
