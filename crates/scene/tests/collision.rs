//! The collision model against independent references: parry's own queries for the closed-form
//! distances, hand-computed distances of a one-link arm, the SRDF's pairs, the MotionBenchMaker
//! facts measured with pybullet (tests/data/mbm/README.md), and the motion-check bound
//! recomputed from forward kinematics.

use std::path::PathBuf;

use m2acd_kinematics::Robot;
use m2acd_scene::{
    Closest, CollisionError, CollisionModel, CollisionOptions, MotionPlanRequest, Obstacle,
    RobotGeometry, Scene, Shape,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mbm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm")
}

fn panda() -> (Robot, String) {
    let urdf = std::fs::read_to_string(mbm().join("robot/panda_spherized.urdf")).unwrap();
    let srdf = std::fs::read_to_string(mbm().join("robot/panda.srdf")).unwrap();
    (
        Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap(),
        srdf,
    )
}

fn panda_model(scene: &Scene) -> CollisionModel {
    let (robot, srdf) = panda();
    let options = CollisionOptions::default().with_srdf(&srdf).unwrap();
    CollisionModel::new(&robot, scene, &options).unwrap()
}

/// A one-joint arm: `link1` turns about the base's `z` and carries `geometry` at `(0.5, 0, 0)`.
fn one_link(geometry: &str) -> Robot {
    let urdf = format!(
        r#"<robot name="one"><link name="base"/><link name="link1"><collision><origin xyz="0.5 0 0" rpy="0 0 0"/><geometry>{geometry}</geometry></collision></link>
        <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"#
    );
    Robot::from_urdf_str(&urdf, "base", "link1").unwrap()
}

fn obstacle(name: &str, shape: Shape, x: f64, y: f64, z: f64) -> Obstacle {
    Obstacle::new(name, shape, Isometry3::translation(x, y, z)).unwrap()
}

#[test]
fn closed_form_distances_match_parry() {
    let shapes = [
        Shape::Box {
            half_extents_m: [0.1, 0.2, 0.3],
        },
        Shape::Sphere { radius_m: 0.15 },
        Shape::Cylinder {
            radius_m: 0.1,
            half_height_m: 0.25,
        },
        Shape::Capsule {
            radius_m: 0.08,
            half_height_m: 0.2,
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let tiny = 1e-4f32;
    let ball = parry3d::shape::Ball::new(tiny);
    for shape in &shapes {
        let (parry, r) = shape.to_parry(false).unwrap();
        let at = |iso: &Isometry3<f64>| {
            let q = iso.rotation.quaternion();
            let t = iso.translation.vector;
            parry3d::math::Pose::from_parts(
                parry3d::math::Vector::new(t.x as f32, t.y as f32, t.z as f32),
                parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
            )
        };
        let mut inside = 0;
        for _ in 0..2000 {
            let p = Point3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            );
            let d = shape.signed_distance(&p).unwrap();
            let pp = at(&Isometry3::translation(p.x, p.y, p.z));
            let sp = at(&r);
            if d > 1e-3 {
                let pd = parry3d::query::distance(&pp, &ball, &sp, parry.as_ref())
                    .unwrap()
                    .distance as f64;
                assert!(
                    (pd + tiny as f64 - d).abs() < 2e-5,
                    "{shape:?} at {p}: {d} vs parry {pd}"
                );
            } else if d < -1e-3 {
                inside += 1;
                let c = parry3d::query::contact(&pp, &ball, &sp, parry.as_ref(), 0.0)
                    .unwrap()
                    .expect("penetrating");
                let depth = c.dist as f64 + tiny as f64;
                assert!(
                    (depth - d).abs() < 2e-5,
                    "{shape:?} at {p}: {d} vs parry {depth}"
                );
            }
        }
        assert!(inside > 10, "{shape:?}: only {inside} points inside");
        // A NaN coordinate, wherever it is, gives NaN (not a distance).
        for k in 0..3 {
            let mut p = Point3::new(0.0, 0.0, 0.0);
            p[k] = f64::NAN;
            assert!(
                shape.signed_distance(&p).unwrap().is_nan(),
                "{shape:?} at {p}"
            );
        }
    }
}

#[test]
fn one_link_arm_distances_are_analytic() {
    // A sphere of 0.1 m at radius 0.5 m from the axis, among a sphere, a box and a cylinder.
    let robot = one_link(r#"<sphere radius="0.1"/>"#);
    let scene = Scene::from_obstacles(vec![
        obstacle("ball", Shape::Sphere { radius_m: 0.1 }, 0.0, 0.8, 0.0),
        obstacle(
            "block",
            Shape::Box {
                half_extents_m: [0.05, 0.3, 0.3],
            },
            0.9,
            0.0,
            0.0,
        ),
        obstacle(
            "post",
            Shape::Cylinder {
                radius_m: 0.05,
                half_height_m: 0.2,
            },
            -0.8,
            0.0,
            0.0,
        ),
    ]);
    let model = CollisionModel::new(&robot, &scene, &CollisionOptions::default()).unwrap();
    let mut ws = model.workspace();
    for k in 0..=600 {
        let th = -3.0 + 6.0 * k as f64 / 600.0;
        let c = Vector3::new(0.5 * th.cos(), 0.5 * th.sin(), 0.0);
        let d_ball = (c - Vector3::new(0.0, 0.8, 0.0)).norm() - 0.2;
        // The box face x = 0.85 is nearest while |y| < 0.3 (always: |c_y| ≤ 0.5 only matters
        // near θ = 0 where c_y is small); corner cases are outside the reach of the sphere.
        let dx = 0.85 - c.x;
        let dy = (c.y.abs() - 0.3).max(0.0);
        let d_block = (dx.max(0.0).powi(2) + dy.powi(2)).sqrt() - 0.1;
        let d_post = ((c - Vector3::new(-0.8, 0.0, 0.0)).xy().norm() - 0.05) - 0.1;
        let (want, name) = [(d_ball, "ball"), (d_block, "block"), (d_post, "post")]
            .into_iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        let got = model.min_distance(&mut ws, &[th]).unwrap();
        assert!(
            (got.distance_m - want).abs() < 1e-12,
            "θ {th}: {got:?} vs {want}"
        );
        assert_eq!(got.other, Closest::Obstacle(name.into()));
        assert_eq!(model.is_valid(&mut ws, &[th]).unwrap(), want > 0.0);
    }
}

#[test]
fn parry_pairs_match_hand_computed_gaps() {
    // A cylinder link (not a sphere: parry's GJK path) against a box and a capsule.
    let robot = one_link(r#"<cylinder radius="0.05" length="0.2"/>"#);
    let scene = Scene::from_obstacles(vec![obstacle(
        "block",
        Shape::Box {
            half_extents_m: [0.05, 0.05, 0.05],
        },
        0.7,
        0.0,
        0.0,
    )]);
    let model = CollisionModel::new(&robot, &scene, &CollisionOptions::default()).unwrap();
    let mut ws = model.workspace();
    // θ = 0: the cylinder's side x = 0.55 faces the box's x = 0.65.
    let d = model.min_distance(&mut ws, &[0.0]).unwrap().distance_m;
    assert!((d - 0.1).abs() < 1e-5, "{d}");
    // Lift the box into the cylinder: penetration 0.02 along z (cylinder top z = 0.1).
    let scene = Scene::from_obstacles(vec![obstacle(
        "block",
        Shape::Box {
            half_extents_m: [0.05, 0.05, 0.05],
        },
        0.5,
        0.0,
        0.13,
    )]);
    let model = model.with_scene(&scene).unwrap();
    let d = model.min_distance(&mut ws, &[0.0]).unwrap().distance_m;
    assert!((d + 0.02).abs() < 1e-5, "{d}");
    assert!(!model.is_valid(&mut ws, &[0.0]).unwrap());
    // Padding: a 0.1 m gap is a contact with 0.11 m padding, not with 0.09 m.
    let scene = Scene::from_obstacles(vec![obstacle(
        "block",
        Shape::Box {
            half_extents_m: [0.05, 0.05, 0.05],
        },
        0.7,
        0.0,
        0.0,
    )]);
    for (pad, valid) in [(0.09, true), (0.11, false)] {
        let m = CollisionModel::new(
            &robot,
            &scene,
            &CollisionOptions::default().with_padding(pad),
        )
        .unwrap();
        let mut ws = m.workspace();
        assert_eq!(m.is_valid(&mut ws, &[0.0]).unwrap(), valid, "padding {pad}");
    }
}

#[test]
fn a_contact_in_the_middle_of_a_motion_is_caught() {
    let robot = one_link(r#"<sphere radius="0.1"/>"#);
    // A 1 cm wall across the sphere's circle at θ = 0.
    let scene = Scene::from_obstacles(vec![obstacle(
        "wall",
        Shape::Box {
            half_extents_m: [0.2, 0.005, 0.2],
        },
        0.5,
        0.0,
        0.0,
    )]);
    let model = CollisionModel::new(&robot, &scene, &CollisionOptions::default()).unwrap();
    let mut ws = model.workspace();
    assert!(model.is_valid(&mut ws, &[-0.5]).unwrap());
    assert!(model.is_valid(&mut ws, &[0.5]).unwrap());
    assert!(!model.motion_valid(&mut ws, &[-0.5], &[0.5]).unwrap());
    assert!(model.motion_valid(&mut ws, &[0.5], &[2.0]).unwrap());
    // Resolution: the sphere's far side is 0.6 m from the axis, so 1 rad needs 200 intervals.
    assert_eq!(model.motion_intervals(&[-0.5], &[0.5]).unwrap(), 200);
}

#[test]
fn motion_checks_keep_every_point_within_the_resolution() {
    let model = panda_model(&Scene::new());
    let (robot, _) = panda();
    let geometry = RobotGeometry::from_urdf(robot.urdf_xml(), robot.link_names(), None).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut worst = 0.0f64;
    for _ in 0..30 {
        let q0: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
        let q1: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
        let n = model.motion_intervals(&q0, &q1).unwrap();
        let at = |k: usize| -> Vec<(Vector3<f64>, UnitQuaternion<f64>, f64)> {
            let t = k as f64 / n as f64;
            let q: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| a + (b - a) * t).collect();
            let poses = robot.link_poses(&q).unwrap();
            geometry
                .links
                .iter()
                .flat_map(|l| {
                    let p = poses[l.chain_link] * l.offset;
                    l.shapes.iter().map(move |s| {
                        let w = p * s.origin;
                        (
                            w.translation.vector,
                            w.rotation,
                            s.shape.bounding_radius_m(),
                        )
                    })
                })
                .collect()
        };
        let mut prev = at(0);
        for k in 1..=n {
            let cur = at(k);
            for (a, b) in prev.iter().zip(&cur) {
                // Any point within the shape's bounding ball moves at most this far.
                let moved = (a.0 - b.0).norm() + a.2 * a.1.angle_to(&b.1);
                worst = worst.max(moved / model.motion_resolution_m());
            }
            prev = cur;
        }
    }
    assert!(
        worst <= 1.0,
        "a point moved {worst} resolutions between checks"
    );
    // The bound is not wildly loose either (else motion checks would waste time).
    assert!(worst > 0.2, "bound is {:.1}x loose", 1.0 / worst);
}

/// `motion_valid` skips configurations its clearances prove free (spherized robots among
/// primitives); its answers must be those of checking every one of the `n + 1`
/// configurations. Segments of every length from random starts in MBM scenes, with and
/// without padding, many of them grazing obstacles.
#[test]
fn certified_motions_equal_checking_every_configuration() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut free, mut blocked) = (0, 0);
    for (family, padding) in [
        ("bookshelf_small", 0.0),
        ("cage", 0.0),
        ("table_pick", 0.01),
    ] {
        let dir = mbm().join("problems").join(format!("{family}_panda"));
        let scene = Scene::from_file(dir.join("scene0002.yaml")).unwrap();
        let (robot, srdf) = panda();
        let options = CollisionOptions::default()
            .with_srdf(&srdf)
            .unwrap()
            .with_padding(padding);
        let model = CollisionModel::new(&robot, &scene, &options).unwrap();
        let mut ws = model.workspace();
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        for k in 0..300 {
            let q0: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
            if !model.is_valid(&mut ws, &q0).unwrap() {
                continue;
            }
            let step = [0.02, 0.2, 1.0, 2.5][k % 4];
            let q1: Vec<f64> = q0
                .iter()
                .map(|v| v + rng.random_range(-step..step))
                .collect();
            let n = model.motion_intervals(&q0, &q1).unwrap();
            let every = (0..=n).all(|j| {
                let t = j as f64 / n as f64;
                let q: Vec<f64> = if j == n {
                    q1.clone()
                } else {
                    q0.iter().zip(&q1).map(|(a, b)| a + (b - a) * t).collect()
                };
                model.is_valid(&mut ws, &q).unwrap()
            });
            assert_eq!(
                model.motion_valid(&mut ws, &q0, &q1).unwrap(),
                every,
                "{family}: {q0:?} -> {q1:?}"
            );
            if every {
                free += 1;
            } else {
                blocked += 1;
            }
        }
    }
    assert!(
        free > 100 && blocked > 100,
        "{free} free, {blocked} blocked"
    );
}

#[test]
fn srdf_pairs_are_honoured() {
    let (robot, srdf) = panda();
    let with = CollisionModel::new(
        &robot,
        &Scene::new(),
        &CollisionOptions::default().with_srdf(&srdf).unwrap(),
    )
    .unwrap();
    let without = CollisionModel::new(&robot, &Scene::new(), &CollisionOptions::default()).unwrap();
    let disabled = m2acd_scene::srdf_disabled_pairs(&srdf).unwrap();
    let is_disabled = |a: &str, b: &str| {
        disabled
            .iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
    };
    assert!(with.self_pairs().iter().all(|(a, b)| !is_disabled(a, b)));
    assert!(without.self_pairs().len() > with.self_pairs().len());
    // Adjacent links are never tested, with or without the SRDF.
    assert!(!without
        .self_pairs()
        .contains(&("panda_link1", "panda_link2")));
    // Random configurations: every self contact the SRDF removes is one of its pairs.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let (mut ws1, mut ws2) = (with.workspace(), without.workspace());
    let mut removed = 0;
    for _ in 0..3000 {
        let q: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
        let a = with.contacts(&mut ws1, &q).unwrap().self_collision;
        let b = without.contacts(&mut ws2, &q).unwrap().self_collision;
        assert!(!a || b);
        if b && !a {
            let p = without.min_distance(&mut ws2, &q).unwrap();
            let Closest::Link(other) = &p.other else {
                panic!("{p:?}")
            };
            assert!(is_disabled(&p.link, other), "{p:?}");
            removed += 1;
        }
    }
    assert!(removed > 0, "the sweep never met an SRDF pair in contact");
}

#[test]
fn mbm_starts_and_goals_are_free_and_straight_lines_collide() {
    let (robot, _) = panda();
    let mut blocked = 0;
    let mut total = 0;
    for f in std::fs::read_dir(mbm().join("problems")).unwrap() {
        let dir = f.unwrap().path();
        for k in 1..=15 {
            let scene = Scene::from_file(dir.join(format!("scene{k:04}.yaml"))).unwrap();
            let req =
                MotionPlanRequest::from_file(dir.join(format!("request{k:04}.yaml"))).unwrap();
            let model = panda_model(&scene);
            let mut ws = model.workspace();
            let start = req.start_for(robot.joint_names()).unwrap();
            let goal = req.goal_for(robot.joint_names()).unwrap();
            for (what, q) in [("start", &start), ("goal", &goal)] {
                let p = model.min_distance(&mut ws, q).unwrap();
                assert!(
                    model.is_valid(&mut ws, q).unwrap(),
                    "{dir:?} {k} {what}: {p}, {} m",
                    p.distance_m
                );
                assert!(p.distance_m > 0.0);
            }
            blocked += !model.motion_valid(&mut ws, &start, &goal).unwrap() as usize;
            total += 1;
        }
    }
    // pybullet on the full set: the straight line collides in 88–100 % of every family.
    assert!(
        blocked * 100 >= 85 * total,
        "{blocked} of {total} straight lines blocked"
    );
}

#[test]
fn bad_query_input_is_an_error() {
    let model = panda_model(&Scene::new());
    let mut ws = model.workspace();
    assert!(matches!(
        model.is_valid(&mut ws, &[0.0; 6]),
        Err(CollisionError::WrongDof {
            expected: 7,
            got: 6
        })
    ));
    assert!(matches!(
        model.min_distance(&mut ws, &[0.0, f64::NAN, 0.0, -1.0, 0.0, 1.0, 0.0]),
        Err(CollisionError::NonFinite { index: 1, .. })
    ));
    let mut out = [false; 2];
    assert!(matches!(
        model.are_valid(&mut ws, &[0.0; 13], &mut out),
        Err(CollisionError::RaggedBatch { .. })
    ));
    // Ends that do not pair with the starts: named as such, not as a ragged batch (both are
    // whole configurations).
    let q = [0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.0];
    let (q0s, q1s): (Vec<f64>, Vec<f64>) = (q.repeat(2), q.to_vec());
    match model.motions_valid(&mut ws, &q0s, &q1s, &mut out) {
        Err(CollisionError::InvalidOption(m)) => {
            assert!(m.contains("14 start and 7 end values"), "{m}")
        }
        other => panic!("{other:?}"),
    }
    let (robot, _) = panda();
    let bad = CollisionOptions {
        disabled_pairs: vec![("panda_link1".into(), "no_such_link".into())],
        ..CollisionOptions::default()
    };
    assert!(matches!(
        CollisionModel::new(&robot, &Scene::new(), &bad).unwrap_err(),
        CollisionError::MissingLink(l) if l == "no_such_link"
    ));
    assert!(CollisionModel::new(
        &robot,
        &Scene::new(),
        &CollisionOptions::default().with_padding(-1.0)
    )
    .is_err());
}

#[test]
fn batches_equal_single_queries() {
    let scene =
        Scene::from_file(mbm().join("problems/bookshelf_small_panda/scene0001.yaml")).unwrap();
    let model = panda_model(&scene);
    let (robot, _) = panda();
    let mut ws = model.workspace();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let qs: Vec<f64> = (0..7 * 200)
        .map(|k| rng.random_range(lo[k % 7]..hi[k % 7]))
        .collect();
    let mut out = vec![false; 200];
    model.are_valid(&mut ws, &qs, &mut out).unwrap();
    let d = model.min_distances(&mut ws, &qs).unwrap();
    let mut valid = 0;
    for i in 0..200 {
        let q = &qs[7 * i..7 * i + 7];
        assert_eq!(out[i], model.is_valid(&mut ws, q).unwrap());
        // is_valid and min_distance agree with each other (padding 0).
        assert_eq!(out[i], d[i].distance_m > 0.0, "{i}: {:?}", d[i]);
        valid += out[i] as usize;
    }
    assert!(valid > 20 && valid < 180, "{valid} valid of 200");
    let _ = Translation3::new(0.0, 0.0, 0.0);
}

#[test]
fn safe_steps_are_free_all_the_way_and_zero_in_contact() {
    // Conservative advancement: every configuration q + t·dq with t ≤ safe_step must be free,
    // checked on a dense grid; a configuration in contact gets 0.
    let dir = mbm().join("problems/cage_panda");
    let model = panda_model(&Scene::from_file(dir.join("scene0001.yaml")).unwrap());
    let mut ws = model.workspace();
    let robot = model.robot().clone();
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut free_tested, mut zero, mut positive) = (0, 0, 0);
    while free_tested < 150 {
        let q: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
        let dq: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
        let t = model.safe_step(&mut ws, &q, &dq).unwrap();
        if !model.is_valid(&mut ws, &q).unwrap() {
            assert_eq!(t, 0.0, "a configuration in contact must get a zero step");
            zero += 1;
            continue;
        }
        assert!(t > 0.0);
        positive += 1;
        free_tested += 1;
        let t_max = t.min(2.0);
        for k in 0..=200 {
            let s = t_max * k as f64 / 200.0;
            let qs: Vec<f64> = q.iter().zip(&dq).map(|(a, d)| a + d * s).collect();
            if !robot.within_limits(&qs) {
                break;
            }
            assert!(
                model.is_valid(&mut ws, &qs).unwrap(),
                "q + {s}·dq collides within the safe step {t}"
            );
        }
    }
    assert!(
        zero > 10 && positive >= 150,
        "zero {zero}, positive {positive}"
    );
    // A motion of the last joint alone leaves every pair above it unchanged: its safe step is
    // set by the links that joint moves only, so it is longer than a whole-arm motion's.
    let req = MotionPlanRequest::from_file(dir.join("request0001.yaml")).unwrap();
    let q = req.start_for(robot.joint_names()).unwrap();
    let wrist = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let all = [1.0; 7];
    let t_wrist = model.safe_step(&mut ws, &q, &wrist).unwrap();
    let t_all = model.safe_step(&mut ws, &q, &all).unwrap();
    assert!(t_wrist > t_all, "{t_wrist} vs {t_all}");
    assert!(model
        .safe_step(&mut ws, &q, &[0.0; 7])
        .unwrap()
        .is_infinite());
}

/// Along the ray from a free configuration towards one in contact, the safe step stops short
/// of the first contact (found by 4,000 contact tests over the ray; the far end collides, so
/// there is one): the spherized Panda in the cage and the thin bookshelf (robot–scene and
/// robot–robot contacts), and the SCR3's cylinders among primitives. A step that rests on a
/// bound too long for one pair — robot–scene or robot–robot — overshoots here.
#[test]
fn safe_steps_stop_short_of_the_first_contact_on_a_ray() {
    let dir = mbm().join("problems");
    let models = [
        panda_model(&Scene::from_file(dir.join("cage_panda/scene0001.yaml")).unwrap()),
        panda_model(&Scene::from_file(dir.join("bookshelf_thin_panda/scene0005.yaml")).unwrap()),
        scr3_among_primitives(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for model in &models {
        let mut ws = model.workspace();
        let robot = model.robot().clone();
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        let n = robot.dof();
        let random_q = |rng: &mut ChaCha8Rng| -> Vec<f64> {
            (0..n).map(|i| rng.random_range(lo[i]..hi[i])).collect()
        };
        let (mut rays, mut self_first, mut draws) = (0, 0, 0);
        while rays < 150 {
            draws += 1;
            assert!(
                draws < 100_000,
                "{}: too few free/colliding draws",
                robot.name()
            );
            let q = random_q(&mut rng);
            let q_c = random_q(&mut rng);
            if !model.is_valid(&mut ws, &q).unwrap() || model.is_valid(&mut ws, &q_c).unwrap() {
                continue;
            }
            let dq: Vec<f64> = q.iter().zip(&q_c).map(|(a, b)| b - a).collect();
            let step = model.safe_step(&mut ws, &q, &dq).unwrap();
            let samples = 4000;
            let first = (1..=samples)
                .map(|k| k as f64 / samples as f64)
                .find(|&s| {
                    let qs: Vec<f64> = q.iter().zip(&dq).map(|(a, d)| a + d * s).collect();
                    !model.is_valid(&mut ws, &qs).unwrap()
                })
                .expect("the far end is in contact");
            assert!(
                step < first,
                "{}: safe step {step} reaches the contact at {first} (q {q:?}, dq {dq:?})",
                robot.name()
            );
            let qs: Vec<f64> = q.iter().zip(&dq).map(|(a, d)| a + d * first).collect();
            let contact = model.contacts(&mut ws, &qs).unwrap();
            if contact.self_collision && !contact.obstacle && !contact.table {
                self_first += 1;
            }
            rays += 1;
        }
        // Not vacuous: the robot's own links are the first contact on some rays.
        assert!(
            self_first > 0,
            "{}: no ray met a self contact first",
            robot.name()
        );
    }
}

/// The SCR3 among a box, a cylinder and a sphere: pairs of cylinders against each primitive.
fn scr3_among_primitives() -> CollisionModel {
    let mut scr3_scene = Scene::new();
    scr3_scene.obstacles = vec![
        obstacle(
            "box",
            Shape::Box {
                half_extents_m: [0.05, 0.2, 0.15],
            },
            0.45,
            0.0,
            0.3,
        ),
        obstacle(
            "post",
            Shape::Cylinder {
                radius_m: 0.03,
                half_height_m: 0.25,
            },
            0.3,
            0.3,
            0.25,
        ),
        obstacle("ball", Shape::Sphere { radius_m: 0.06 }, 0.2, -0.35, 0.4),
    ];
    CollisionModel::new(&Robot::scr3(), &scr3_scene, &CollisionOptions::default()).unwrap()
}

/// `safe_step` does not depend on what the workspace answered before (it tests the pair that
/// limited the last step first, a hint): bit for bit the step of a fresh workspace, along
/// segments as the segment check walks them and between unrelated configurations, on the
/// Panda in the cage and on the SCR3's cylinders among primitives.
#[test]
fn safe_steps_do_not_depend_on_the_previous_query() {
    let cage = Scene::from_file(mbm().join("problems/cage_panda/scene0001.yaml")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for model in [panda_model(&cage), scr3_among_primitives()] {
        let robot = model.robot().clone();
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        let mut warm = model.workspace();
        let mut positive = 0;
        for _ in 0..60 {
            let q0: Vec<f64> = (0..robot.dof())
                .map(|i| rng.random_range(lo[i]..hi[i]))
                .collect();
            let dq: Vec<f64> = (0..robot.dof())
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            for k in 0..8 {
                let t = k as f64 / 8.0;
                let q: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d * t * 0.5).collect();
                if !robot.within_limits(&q) {
                    continue;
                }
                let fresh = model.safe_step(&mut model.workspace(), &q, &dq).unwrap();
                let got = model.safe_step(&mut warm, &q, &dq).unwrap();
                assert_eq!(got.to_bits(), fresh.to_bits(), "{got} vs {fresh}");
                positive += (fresh > 0.0 && fresh.is_finite()) as usize;
            }
        }
        assert!(positive > 100, "{positive} positive steps");
    }
    // A configuration in contact gets 0 whatever the workspace saw before, also for motions
    // that do not move the touching link (the hint is then that pair, which does not move).
    let model = panda_model(&cage);
    let robot = model.robot().clone();
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut ws = model.workspace();
    let mut contacts = 0;
    while contacts < 20 {
        let q: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
        if model.is_valid(&mut ws, &q).unwrap() {
            continue;
        }
        contacts += 1;
        assert_eq!(model.safe_step(&mut ws, &q, &[1.0; 7]).unwrap(), 0.0);
        for dq in [[0.0; 7], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]] {
            assert_eq!(model.safe_step(&mut ws, &q, &dq).unwrap(), 0.0, "dq {dq:?}");
        }
    }
}

/// `min_distance_below(q, cap)` is `min(min_distance(q), cap)`: on the Panda's spheres in a
/// bookshelf and on the SCR3's cylinders among boxes, cylinders and spheres (pairs parry
/// answers), for caps below, around and above the distance.
#[test]
fn capped_distances_equal_full_queries_below_the_cap() {
    let shelf =
        Scene::from_file(mbm().join("problems/bookshelf_small_panda/scene0001.yaml")).unwrap();
    let scr3 = scr3_among_primitives();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for model in [panda_model(&shelf), scr3] {
        let robot = model.robot().clone();
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        let mut ws = model.workspace();
        let mut below = 0;
        for _ in 0..300 {
            let q: Vec<f64> = (0..robot.dof())
                .map(|i| rng.random_range(lo[i]..hi[i]))
                .collect();
            let d = model.min_distance(&mut ws, &q).unwrap().distance_m;
            for cap in [0.0, 0.01, 0.05, 0.2, d, d + 1e-6, f64::INFINITY] {
                let got = model.min_distance_below(&mut ws, &q, cap).unwrap();
                assert_eq!(got, d.min(cap), "cap {cap}, distance {d}");
                below += (d < cap) as usize;
            }
        }
        assert!(below > 600, "{below} queries below their cap");
    }
}

#[test]
fn min_obstacle_distance_is_the_analytic_gap_to_the_obstacles_culled_at_the_cutoff() {
    // The one-link sphere arm (0.1 m at 0.5 m) above a table 0.15 m below its centre, with a
    // ball at (0, 0.8, 0): analytic gaps, the table only when asked, the cutoff as a cap.
    let robot = one_link(r#"<sphere radius="0.1"/>"#);
    let table = || {
        obstacle(
            "table",
            Shape::Box {
                half_extents_m: [2.0, 2.0, 0.05],
            },
            0.0,
            0.0,
            -0.2,
        )
        .as_support()
    };
    let ball = obstacle("ball", Shape::Sphere { radius_m: 0.1 }, 0.0, 0.8, 0.0);
    let model = CollisionModel::new(
        &robot,
        &Scene::from_obstacles(vec![table(), ball]),
        &CollisionOptions {
            // The arm may touch the table only if exempt; here it is not (its base is).
            support_exempt_links: Some(vec!["base".into()]),
            ..CollisionOptions::default()
        },
    )
    .unwrap();
    let mut ws = model.workspace();
    for k in 0..=300 {
        let th = -3.0 + 6.0 * k as f64 / 300.0;
        let c = Vector3::new(0.5 * th.cos(), 0.5 * th.sin(), 0.0);
        let to_ball = (c - Vector3::new(0.0, 0.8, 0.0)).norm() - 0.2;
        let to_table = 0.15 - 0.1;
        let got = model
            .min_obstacle_distance(&mut ws, &[th], false, f64::INFINITY)
            .unwrap();
        assert!((got - to_ball).abs() < 1e-12, "θ {th}: {got} vs {to_ball}");
        let with_table = model
            .min_obstacle_distance(&mut ws, &[th], true, f64::INFINITY)
            .unwrap();
        assert!((with_table - to_ball.min(to_table)).abs() < 1e-12, "θ {th}");
        // Below the cutoff the same answer, at or beyond it the cutoff.
        for cutoff in [0.02, 0.1, 0.4] {
            let capped = model
                .min_obstacle_distance(&mut ws, &[th], false, cutoff)
                .unwrap();
            if to_ball < cutoff {
                assert!((capped - to_ball).abs() < 1e-12, "θ {th} cutoff {cutoff}");
            } else {
                assert_eq!(capped, cutoff, "θ {th}: {to_ball}");
            }
        }
    }
    // No obstacle besides the table: +∞ without the table, and the cutoff with a finite one.
    let alone = model
        .with_scene(&Scene::from_obstacles(vec![table()]))
        .unwrap();
    let mut ws = alone.workspace();
    assert_eq!(
        alone
            .min_obstacle_distance(&mut ws, &[0.3], false, f64::INFINITY)
            .unwrap(),
        f64::INFINITY
    );
    assert_eq!(
        alone
            .min_obstacle_distance(&mut ws, &[0.3], false, 0.05)
            .unwrap(),
        0.05
    );
    assert!(alone
        .min_obstacle_distance(&mut ws, &[0.3], false, f64::NAN)
        .is_err());
    assert!(alone
        .min_obstacle_distance(&mut ws, &[f64::NAN], false, 0.05)
        .is_err());
}
