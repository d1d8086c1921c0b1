//! The scene readers on the MotionBenchMaker files (MoveIt YAML) and our JSON, and the errors
//! on malformed input: each names the field.

use std::path::PathBuf;

use m2acd_scene::{MotionPlanRequest, Scene, SceneError, Shape};

fn mbm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm")
}

fn field_of(e: SceneError) -> String {
    match e {
        SceneError::Field { field, .. } => field,
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn every_mbm_scene_and_request_reads() {
    let families = std::fs::read_dir(mbm().join("problems")).unwrap();
    let mut scenes = 0;
    for f in families {
        let dir = f.unwrap().path();
        for k in 1..=15 {
            let scene = Scene::from_file(dir.join(format!("scene{k:04}.yaml"))).unwrap();
            assert!(!scene.obstacles.is_empty(), "{dir:?} {k}");
            for o in &scene.obstacles {
                assert!(matches!(
                    o.shape,
                    Shape::Box { .. } | Shape::Cylinder { .. }
                ));
                assert!((o.pose.rotation.norm() - 1.0).abs() < 1e-12);
            }
            let req =
                MotionPlanRequest::from_file(dir.join(format!("request{k:04}.yaml"))).unwrap();
            let joints: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
            assert_eq!(req.start_for(&joints).unwrap().len(), 7);
            assert_eq!(req.goal_for(&joints).unwrap().len(), 7);
            scenes += 1;
        }
    }
    assert_eq!(scenes, 105);
}

#[test]
fn cage_scene_values_match_the_file() {
    // Values copied from tests/data/mbm/problems/cage_panda/scene0001.yaml by hand.
    let scene = Scene::from_file(mbm().join("problems/cage_panda/scene0001.yaml")).unwrap();
    let cube = scene.get("Cube1").unwrap();
    assert_eq!(
        cube.shape,
        Shape::Box {
            half_extents_m: [0.035, 0.035, 0.035]
        }
    );
    let t = cube.pose.translation.vector;
    assert_eq!(
        [t.x, t.y, t.z],
        [0.7444402652852363, -0.1411031622851692, 0.2599367587044526]
    );
    // orientation [0, 0, -0.03996434360673529, 0.999201106504633] (x, y, z, w): a yaw.
    let (r, p, y) = cube.pose.rotation.euler_angles();
    assert!(r.abs() < 1e-12 && p.abs() < 1e-12);
    assert!((y - 2.0 * (-0.03996434360673529f64).atan2(0.999201106504633)).abs() < 1e-9);
    let req =
        MotionPlanRequest::from_file(mbm().join("problems/cage_panda/request0001.yaml")).unwrap();
    assert_eq!(req.start.len(), 9);
    assert_eq!(req.start[3], ("panda_joint4".to_string(), -2.356));
    assert_eq!(
        req.goal[0],
        ("panda_joint1".to_string(), -0.5545218656333819)
    );
}

#[test]
fn moveit_cylinder_is_height_then_radius() {
    let yaml = "world:\n  collision_objects:\n    - id: post\n      primitives:\n        - type: cylinder\n          dimensions: [0.4, 0.05]\n      primitive_poses:\n        - position: {x: 0.5, y: 0, z: 0.2}\n          orientation: {x: 0, y: 0, z: 0, w: 1}\n";
    let s = Scene::from_moveit_yaml_str(yaml, ".").unwrap();
    assert_eq!(
        s.obstacles[0].shape,
        Shape::Cylinder {
            radius_m: 0.05,
            half_height_m: 0.2
        }
    );
}

#[test]
fn moveit_object_pose_composes_with_primitive_poses() {
    let yaml = "world:\n  collision_objects:\n    - id: o\n      pose: {position: [1, 0, 0], orientation: [0, 0, 0.7071067811865476, 0.7071067811865476]}\n      primitives:\n        - {type: box, dimensions: [0.1, 0.1, 0.1]}\n        - {type: sphere, dimensions: [0.1]}\n      primitive_poses:\n        - {position: [0.5, 0, 0]}\n        - {position: [0, 0, 0]}\n";
    let s = Scene::from_moveit_yaml_str(yaml, ".").unwrap();
    assert_eq!(s.obstacles.len(), 2);
    assert_eq!(s.obstacles[1].name, "o/1");
    // Yaw 90°: the local +x offset becomes +y.
    let t = s.obstacles[0].pose.translation.vector;
    assert!((t.x - 1.0).abs() < 1e-12 && (t.y - 0.5).abs() < 1e-12 && t.z.abs() < 1e-12);
}

#[test]
fn malformed_moveit_files_name_the_field() {
    let bad = [
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - type: box\n      primitive_poses:\n        - position: [0, 0, 0]\n", "world.collision_objects[0].primitives[0].dimensions"),
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: box, dimensions: [1, 2]}\n      primitive_poses:\n        - position: [0, 0, 0]\n", "world.collision_objects[0].primitives[0].dimensions"),
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: box, dimensions: [1, 2, 3]}\n      primitive_poses: []\n", "world.collision_objects[0].primitive_poses"),
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: cone, dimensions: [1, 2]}\n      primitive_poses:\n        - position: [0, 0, 0]\n", "world.collision_objects[0].primitives[0].type"),
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: box, dimensions: [1, 2, 3]}\n      primitive_poses:\n        - position: [0, zero, 0]\n", "world.collision_objects[0].primitive_poses[0].position"),
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: box, dimensions: [1, -2, 3]}\n      primitive_poses:\n        - position: [0, 0, 0]\n", "world.collision_objects[0].primitives[0].dimensions"),
        ("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: box, dimensions: [1, 2, 3]}\n      primitive_poses:\n        - {position: [0, 0, 0], orientation: [0, 0, 0, 0]}\n", "world.collision_objects[0].primitive_poses[0].orientation"),
        ("robot_state: {}\n", "world"),
    ];
    for (yaml, field) in bad {
        let e = Scene::from_moveit_yaml_str(yaml, ".").unwrap_err();
        assert_eq!(field_of(e), field, "{yaml}");
    }
    assert!(matches!(
        Scene::from_moveit_yaml_str("world: [unclosed", "."),
        Err(SceneError::Syntax { .. })
    ));
    let e = MotionPlanRequest::from_yaml_str(
        "start_state:\n  joint_state:\n    name: [a, b]\n    position: [1]\n",
    )
    .unwrap_err();
    assert_eq!(field_of(e), "start_state.joint_state.position");
    let r = MotionPlanRequest::from_yaml_str(
        "start_state:\n  joint_state:\n    name: [a]\n    position: [1]\n",
    )
    .unwrap();
    assert_eq!(
        field_of(r.goal_for(&["a".into()]).unwrap_err()),
        "goal_constraints[0].joint_constraints"
    );
}

#[test]
fn json_round_trip_and_defaults() {
    let text = r#"{"obstacles": [
        {"type": "box", "size_m": [0.1, 0.2, 0.3], "position_m": [0.5, 0, 0.15], "name": "crate", "extra": 1},
        {"type": "sphere", "radius_m": 0.05, "position_m": [0.4, 0.2, 0.3]},
        {"type": "cylinder", "radius_m": 0.03, "height_m": 0.4, "position_m": [0.3, -0.2, 0.2], "quaternion_xyzw": [0, 0, 0, 2]},
        {"type": "capsule", "radius_m": 0.03, "height_m": 0.2, "position_m": [0.3, 0.2, 0.2], "support": true},
        {"type": "mesh", "vertices_m": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "triangles": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]], "position_m": [1, 1, 1]}
    ]}"#;
    let s = Scene::from_json_str(text, ".").unwrap();
    assert_eq!(s.obstacles.len(), 5);
    assert_eq!(s.obstacles[0].name, "crate");
    assert_eq!(s.obstacles[1].name, "obstacle_1");
    assert!(s.obstacles[3].support && !s.obstacles[0].support);
    // The quaternion is normalised.
    assert!((s.obstacles[2].pose.rotation.coords.norm() - 1.0).abs() < 1e-15);
    let back = Scene::from_json_str(&s.to_json().to_string(), ".").unwrap();
    assert_eq!(back, s);
}

#[test]
fn malformed_json_names_the_field() {
    let bad = [
        (r#"{}"#, "obstacles"),
        (
            r#"{"obstacles": [{"type": "box", "position_m": [0,0,0]}]}"#,
            "obstacles[0].size_m",
        ),
        (
            r#"{"obstacles": [{"type": "box", "size_m": [1, 1], "position_m": [0,0,0]}]}"#,
            "obstacles[0].size_m",
        ),
        (
            r#"{"obstacles": [{"type": "torus", "position_m": [0,0,0]}]}"#,
            "obstacles[0].type",
        ),
        (
            r#"{"obstacles": [{"type": "sphere", "radius_m": "big", "position_m": [0,0,0]}]}"#,
            "obstacles[0].radius_m",
        ),
        (
            r#"{"obstacles": [{"type": "sphere", "radius_m": 0.1}]}"#,
            "obstacles[0].position_m",
        ),
        (
            r#"{"obstacles": [{"type": "sphere", "radius_m": 0.0, "position_m": [0,0,0]}]}"#,
            "obstacles[0]",
        ),
        (
            r#"{"obstacles": [{"type": "sphere", "radius_m": 0.1, "position_m": [0,0,0]}, {"type": "box", "size_m": [1,1,1], "position_m": [0,0,0], "quaternion_xyzw": [0,0,0,0]}]}"#,
            "obstacles[1].quaternion_xyzw",
        ),
        (
            r#"{"obstacles": [{"type": "mesh", "vertices_m": [[0,0,0]], "triangles": [[0,1,2]], "position_m": [0,0,0]}]}"#,
            "obstacles[0].triangles[0]",
        ),
        // Beyond 10 km (`MAX_EXTENT_M`): parry, in f32, panicked on a vertex at 1e39 m and on
        // a cylinder of radius 1e20 m.
        (
            r#"{"obstacles": [{"type": "mesh", "position_m": [0.5,0,0.1], "vertices_m": [[0,0,0],[1e39,0,0],[0,1e39,0],[0,0,1e39]], "triangles": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]]}]}"#,
            "obstacles[0]",
        ),
        (
            r#"{"obstacles": [{"type": "cylinder", "position_m": [1e20,0,0.1], "radius_m": 1e20, "height_m": 0.1}]}"#,
            "obstacles[0]",
        ),
        (
            r#"{"obstacles": [{"type": "sphere", "radius_m": 0.1, "position_m": [2e4,0,0]}]}"#,
            "obstacles[0]",
        ),
    ];
    for (text, field) in bad {
        assert_eq!(
            field_of(Scene::from_json_str(text, ".").unwrap_err()),
            field,
            "{text}"
        );
    }
    // A bad size is quoted as written (the full edge or length), not as the half the shape
    // stores: JSON and MoveIt alike.
    for (e, quoted) in [
        (
            Scene::from_json_str(
                r#"{"obstacles": [{"type": "box", "size_m": [0.1, 0.1, -0.1], "position_m": [0,0,0]}]}"#,
                ".",
            )
            .unwrap_err(),
            "got -0.1",
        ),
        (
            Scene::from_json_str(
                r#"{"obstacles": [{"type": "cylinder", "radius_m": 0.1, "height_m": -0.4, "position_m": [0,0,0]}]}"#,
                ".",
            )
            .unwrap_err(),
            "got -0.4",
        ),
        (
            Scene::from_moveit_yaml_str(
                "world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: cylinder, dimensions: [-0.14, 0.03]}\n      primitive_poses:\n        - position: [0, 0, 0]\n",
                ".",
            )
            .unwrap_err(),
            "got -0.14",
        ),
    ] {
        assert!(e.to_string().contains(quoted), "{quoted}: {e}");
    }
}

#[test]
fn stl_and_obj_meshes_load() {
    let dir = std::env::temp_dir().join(format!("m2acd-scene-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A unit tetrahedron as OBJ and as ASCII STL.
    std::fs::write(
        dir.join("t.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    let stl = "solid t\n facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n  endloop\n endfacet\n facet normal 0 -1 0\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 0 1\n  endloop\n endfacet\n facet normal -1 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 0 1\n   vertex 0 1 0\n  endloop\n endfacet\n facet normal 1 1 1\n  outer loop\n   vertex 1 0 0\n   vertex 0 1 0\n   vertex 0 0 1\n  endloop\n endfacet\nendsolid t\n";
    std::fs::write(dir.join("t.stl"), stl).unwrap();
    std::fs::write(dir.join("broken.stl"), "solid x\n facet oops\n").unwrap();
    let text = r#"{"obstacles": [
        {"type": "mesh", "path": "t.obj", "scale": [2, 2, 2], "position_m": [0,0,0]},
        {"type": "mesh", "path": "t.stl", "position_m": [0,0,0]}]}"#;
    std::fs::write(dir.join("s.json"), text).unwrap();
    let s = Scene::from_file(dir.join("s.json")).unwrap();
    for (o, scale) in s.obstacles.iter().zip([2.0, 1.0]) {
        let Shape::Mesh(m) = &o.shape else { panic!() };
        assert_eq!(m.triangles.len(), 4);
        let max = m.vertices_m.iter().flatten().fold(0.0f64, |a, b| a.max(*b));
        assert_eq!(max, scale);
    }
    std::fs::write(
        dir.join("b.json"),
        r#"{"obstacles": [{"type": "mesh", "path": "broken.stl", "position_m": [0,0,0]}]}"#,
    )
    .unwrap();
    assert!(matches!(
        Scene::from_file(dir.join("b.json")),
        Err(SceneError::Mesh { .. })
    ));
    assert!(matches!(
        Scene::from_file(dir.join("missing.json")),
        Err(SceneError::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}

/// Aliases load as the copies they stand for, but a text that expands to millions of nodes
/// (an alias bomb of a few hundred bytes) is a syntax error, found before the loader builds it.
#[test]
fn moveit_aliases_load_and_an_alias_bomb_is_refused() {
    let aliased = "world:\n  collision_objects:\n    - id: a\n      primitives: [{type: box, dimensions: &d [0.1, 0.2, 0.3]}]\n      primitive_poses: [&p {position: [0.5, 0, 0.2]}]\n    - id: b\n      primitives: [{type: box, dimensions: *d}]\n      primitive_poses: [*p]\n";
    let expanded = "world:\n  collision_objects:\n    - id: a\n      primitives: [{type: box, dimensions: [0.1, 0.2, 0.3]}]\n      primitive_poses: [{position: [0.5, 0, 0.2]}]\n    - id: b\n      primitives: [{type: box, dimensions: [0.1, 0.2, 0.3]}]\n      primitive_poses: [{position: [0.5, 0, 0.2]}]\n";
    let a = Scene::from_moveit_yaml_str(aliased, ".").unwrap();
    let e = Scene::from_moveit_yaml_str(expanded, ".").unwrap();
    assert_eq!(a.obstacles.len(), 2);
    for (x, y) in a.obstacles.iter().zip(&e.obstacles) {
        assert_eq!((&x.name, &x.shape, x.pose), (&y.name, &y.shape, y.pose));
    }
    // Ten copies of the level below, eight levels: 10⁸ scalars from 400 bytes.
    let mut bomb = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
    for k in 1..8 {
        let p = format!("*a{}", k - 1);
        bomb += &format!("a{k}: &a{k} [{}]\n", vec![p; 10].join(", "));
    }
    bomb += "world: {}\n";
    match Scene::from_moveit_yaml_str(&bomb, ".") {
        Err(SceneError::Syntax { message, .. }) => {
            assert!(message.contains("aliases"), "{message}")
        }
        other => panic!("{other:?}"),
    }
}

/// A scene file that is not JSON / YAML at all is named in the error (one `--scene` among
/// other files on a command line).
#[test]
fn a_file_that_does_not_parse_is_named() {
    let dir = std::env::temp_dir().join(format!("m2acd-scene-syntax-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in [
        ("cut.json", "{\"obstacles\": ["),
        ("cut.yaml", "world: [unclosed"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = Scene::from_file(&path).unwrap_err();
        assert!(matches!(e, SceneError::Syntax { .. }), "{e:?}");
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
