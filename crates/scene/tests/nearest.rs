//! `CollisionModel::nearest_obstacle` against brute force: the obstacles' surfaces sampled
//! densely, the nearest sample found by scanning all of them.

use std::f64::consts::PI;
use std::sync::Arc;

use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, CollisionOptions, Obstacle, Scene, Shape, TriangleMesh};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Surface samples of a primitive in its own frame, at most `step` apart (m).
fn surface_samples(shape: &Shape, step: f64) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    let grid = |len: f64| ((len / step).ceil() as usize).max(1);
    // A disc of radius r at height z (rings), and a cylinder side between z0 and z1.
    let disc = |out: &mut Vec<Point3<f64>>, r: f64, z: f64| {
        for i in 0..=grid(r) {
            let rr = r * i as f64 / grid(r) as f64;
            let n = grid(2.0 * PI * rr).max(1);
            for k in 0..n {
                let a = 2.0 * PI * k as f64 / n as f64;
                out.push(Point3::new(rr * a.cos(), rr * a.sin(), z));
            }
        }
    };
    let side = |out: &mut Vec<Point3<f64>>, r: f64, z0: f64, z1: f64| {
        let n = grid(2.0 * PI * r);
        for j in 0..=grid(z1 - z0) {
            let z = z0 + (z1 - z0) * j as f64 / grid(z1 - z0) as f64;
            for k in 0..n {
                let a = 2.0 * PI * k as f64 / n as f64;
                out.push(Point3::new(r * a.cos(), r * a.sin(), z));
            }
        }
    };
    let hemisphere = |out: &mut Vec<Point3<f64>>, r: f64, zc: f64, up: bool| {
        let m = grid(PI * r / 2.0);
        for j in 0..=m {
            let polar = (PI / 2.0) * j as f64 / m as f64;
            let rr = r * polar.sin();
            let n = grid(2.0 * PI * rr).max(1);
            for k in 0..n {
                let a = 2.0 * PI * k as f64 / n as f64;
                let z = r * polar.cos();
                out.push(Point3::new(
                    rr * a.cos(),
                    rr * a.sin(),
                    zc + if up { z } else { -z },
                ));
            }
        }
    };
    match shape {
        Shape::Box { half_extents_m: h } => {
            for axis in 0..3 {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for sign in [-1.0, 1.0] {
                    for i in 0..=grid(2.0 * h[u]) {
                        for j in 0..=grid(2.0 * h[v]) {
                            let mut p = [0.0; 3];
                            p[axis] = sign * h[axis];
                            p[u] = -h[u] + 2.0 * h[u] * i as f64 / grid(2.0 * h[u]) as f64;
                            p[v] = -h[v] + 2.0 * h[v] * j as f64 / grid(2.0 * h[v]) as f64;
                            out.push(Point3::from(p));
                        }
                    }
                }
            }
        }
        Shape::Sphere { radius_m: r } => {
            hemisphere(&mut out, *r, 0.0, true);
            hemisphere(&mut out, *r, 0.0, false);
        }
        Shape::Cylinder {
            radius_m: r,
            half_height_m: h,
        } => {
            side(&mut out, *r, -h, *h);
            disc(&mut out, *r, -h);
            disc(&mut out, *r, *h);
        }
        Shape::Capsule {
            radius_m: r,
            half_height_m: h,
        } => {
            side(&mut out, *r, -h, *h);
            hemisphere(&mut out, *r, *h, true);
            hemisphere(&mut out, *r, -h, false);
        }
        Shape::Mesh(_) => unreachable!("primitives only"),
    }
    out
}

fn random_shape(rng: &mut ChaCha8Rng) -> Shape {
    let kind = rng.random_range(0..4);
    let mut len = || rng.random_range(0.02..0.15);
    match kind {
        0 => Shape::Box {
            half_extents_m: [len(), len(), len()],
        },
        1 => Shape::Sphere { radius_m: len() },
        2 => Shape::Cylinder {
            radius_m: len(),
            half_height_m: len(),
        },
        _ => Shape::Capsule {
            radius_m: len(),
            half_height_m: len(),
        },
    }
}

fn random_pose(rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    let t = Translation3::new(
        rng.random_range(0.2..0.6),
        rng.random_range(-0.3..0.3),
        rng.random_range(0.05..0.5),
    );
    let axis = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let r = UnitQuaternion::from_scaled_axis(axis.normalize() * rng.random_range(0.0..PI));
    Isometry3::from_parts(t, r)
}

fn model(scene: &Scene) -> CollisionModel {
    CollisionModel::new(&Robot::scr3(), scene, &CollisionOptions::default()).unwrap()
}

#[test]
fn nearest_surface_points_match_brute_force_on_random_scenes() {
    const STEP_M: f64 = 0.003;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut checked = (0, 0);
    for scene_i in 0..6 {
        let mut scene = Scene::new();
        let mut samples = Vec::new();
        for k in 0..rng.random_range(1..5) {
            let shape = random_shape(&mut rng);
            let pose = random_pose(&mut rng);
            for s in surface_samples(&shape, STEP_M) {
                samples.push((k, pose * s));
            }
            scene = scene.with(Obstacle::new(format!("o{k}"), shape, pose).unwrap());
        }
        // A support obstacle must be ignored even when it is the nearest.
        let table = Obstacle::new(
            "table",
            Shape::Box {
                half_extents_m: [1.0, 1.0, 0.01],
            },
            Isometry3::translation(0.4, 0.0, -0.01),
        )
        .unwrap()
        .as_support();
        scene = scene.with(table);
        let m = model(&scene);
        for _ in 0..60 {
            let p = Point3::new(
                rng.random_range(0.0..0.8),
                rng.random_range(-0.5..0.5),
                rng.random_range(0.0..0.6),
            );
            let near = m.nearest_obstacle([p.x, p.y, p.z]).unwrap();
            let brute = samples
                .iter()
                .map(|(k, s)| ((s - p).norm(), *k))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap();
            let exact = Point3::from(near.point_m);
            // The returned point is on the winning obstacle's surface: within the sampling step
            // of a sample of it, and its distance agrees with the nearest sample's.
            let on_surface = samples
                .iter()
                .filter(|(k, _)| *k == near.obstacle)
                .map(|(_, s)| (s - exact).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                on_surface < STEP_M,
                "scene {scene_i}: {on_surface} off the surface"
            );
            assert!(
                ((exact - p).norm() - brute.0).abs() < STEP_M,
                "scene {scene_i}: nearest {:?} at {}, brute force {brute:?}",
                near,
                (exact - p).norm()
            );
            assert!((near.signed_distance_m.abs() - (exact - p).norm()).abs() < 1e-9);
            if near.signed_distance_m < 0.0 {
                checked.1 += 1;
            } else {
                checked.0 += 1;
            }
        }
    }
    assert!(checked.0 > 100, "outside points checked: {checked:?}");
}

#[test]
fn inside_points_have_negative_distance_and_reach_the_nearest_face() {
    let shapes = [
        Shape::Box {
            half_extents_m: [0.1, 0.05, 0.2],
        },
        Shape::Sphere { radius_m: 0.1 },
        Shape::Cylinder {
            radius_m: 0.08,
            half_height_m: 0.15,
        },
        Shape::Capsule {
            radius_m: 0.06,
            half_height_m: 0.1,
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for shape in shapes {
        let pose = random_pose(&mut rng);
        let m = model(&Scene::new().with(Obstacle::new("o", shape.clone(), pose).unwrap()));
        let samples: Vec<_> = surface_samples(&shape, 0.002)
            .into_iter()
            .map(|s| pose * s)
            .collect();
        let mut inside = 0;
        for _ in 0..200 {
            let local = Point3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.2..0.2),
            );
            if shape.signed_distance(&local).unwrap() >= 0.0 {
                continue;
            }
            inside += 1;
            let p = pose * local;
            let near = m.nearest_obstacle([p.x, p.y, p.z]).unwrap();
            let brute = samples
                .iter()
                .map(|s| (s - p).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(near.signed_distance_m < 0.0);
            assert!(
                (-near.signed_distance_m - brute).abs() < 0.002,
                "{shape:?} at {local}"
            );
        }
        assert!(inside > 20, "{shape:?}: {inside} inside points");
    }
}

#[test]
fn a_mesh_is_projected_like_the_box_it_encloses() {
    let h = [0.1, 0.07, 0.05];
    let mut vertices_m = Vec::new();
    for i in 0..8 {
        vertices_m.push([
            if i & 1 == 0 { -h[0] } else { h[0] },
            if i & 2 == 0 { -h[1] } else { h[1] },
            if i & 4 == 0 { -h[2] } else { h[2] },
        ]);
    }
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let pose = Isometry3::translation(0.4, 0.1, 0.3);
    let mesh = Shape::Mesh(Arc::new(TriangleMesh {
        vertices_m,
        triangles,
    }));
    let m_mesh = model(&Scene::new().with(Obstacle::new("mesh", mesh, pose).unwrap()));
    let m_box = model(
        &Scene::new().with(Obstacle::new("box", Shape::Box { half_extents_m: h }, pose).unwrap()),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..100 {
        let p = [
            rng.random_range(0.1..0.7),
            rng.random_range(-0.2..0.4),
            rng.random_range(0.0..0.6),
        ];
        let a = m_mesh.nearest_obstacle(p).unwrap();
        let b = m_box.nearest_obstacle(p).unwrap();
        if b.signed_distance_m > 0.0 {
            assert!((a.signed_distance_m - b.signed_distance_m).abs() < 1e-5);
            for i in 0..3 {
                assert!((a.point_m[i] - b.point_m[i]).abs() < 1e-5);
            }
        }
    }
    assert!(model(&Scene::new()).nearest_obstacle([0.0; 3]).is_none());
}
