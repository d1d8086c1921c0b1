//! Prints the collision model's answers on a fixed set of queries, one per line, so that two
//! builds (before and after a change of the model's internals) can be compared line for line:
//! `cargo run --release -p m2acd-scene --example verdicts > FILE`, then
//! `python3 crates/scene/examples/compare_verdicts.py OLD NEW`.
//!
//! Queries: every MotionBenchMaker dev scene (7 families x 15, spherized Panda, SRDF pairs
//! disabled) at `--configs` random configurations each (`is_valid`, `contacts`,
//! `min_distance` with its pair), short random segments (`motion_valid`), the start → goal
//! line; and the SCR3 among the reach task's table and a box (padding 1e-4 m, base and first
//! link allowed on the table, as the simulator builds it) at random configurations.

use std::path::PathBuf;

use m2acd_kinematics::Robot;
use m2acd_scene::{
    CollisionModel, CollisionOptions, MotionPlanRequest, Obstacle, Proximity, Scene, Shape,
};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mbm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm")
}

fn random_q(model: &CollisionModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let r = model.robot();
    let (lo, hi) = (r.lower_limits_rad(), r.upper_limits_rad());
    (0..r.dof())
        .map(|i| rng.random_range(lo[i].max(-3.1)..hi[i].min(3.1)))
        .collect()
}

fn prox(p: &Proximity) -> String {
    format!("{:.17e} {} {:?}", p.distance_m, p.link, p.other)
}

fn run(tag: &str, model: &CollisionModel, n: usize, seed: u64, extra: &[(Vec<f64>, Vec<f64>)]) {
    let mut ws = model.workspace();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for k in 0..n {
        let q = random_q(model, &mut rng);
        let v = model.is_valid(&mut ws, &q).unwrap();
        let c = model.contacts(&mut ws, &q).unwrap();
        let d = model.min_distance(&mut ws, &q).unwrap();
        println!(
            "{tag} q{k} valid={v} table={} obstacle={} self={} min={}",
            c.table,
            c.obstacle,
            c.self_collision,
            prox(&d)
        );
        // A short segment from q in a random direction (mostly free near free configurations).
        let step: f64 = [0.02, 0.1, 0.4][k % 3];
        let q1: Vec<f64> = q
            .iter()
            .map(|v| v + rng.random_range(-step..step))
            .collect();
        let m = model.motion_valid(&mut ws, &q, &q1).unwrap();
        println!("{tag} q{k} motion={m}");
    }
    for (i, (a, b)) in extra.iter().enumerate() {
        let m = model.motion_valid(&mut ws, a, b).unwrap();
        println!("{tag} extra{i} motion={m}");
    }
}

fn main() {
    let configs: usize = std::env::args()
        .skip_while(|a| a != "--configs")
        .nth(1)
        .map(|v| v.parse().expect("--configs N"))
        .unwrap_or(300);
    let urdf = std::fs::read_to_string(mbm().join("robot/panda_spherized.urdf")).unwrap();
    let srdf = std::fs::read_to_string(mbm().join("robot/panda.srdf")).unwrap();
    let robot = Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap();
    let options = CollisionOptions::default().with_srdf(&srdf).unwrap();
    let families = [
        "bookshelf_small",
        "bookshelf_tall",
        "bookshelf_thin",
        "box",
        "cage",
        "table_pick",
        "table_under_pick",
    ];
    for (fi, family) in families.iter().enumerate() {
        let dir = mbm().join("problems").join(format!("{family}_panda"));
        for k in 1..=15 {
            let scene = Scene::from_file(dir.join(format!("scene{k:04}.yaml"))).unwrap();
            let req =
                MotionPlanRequest::from_file(dir.join(format!("request{k:04}.yaml"))).unwrap();
            let model = CollisionModel::new(&robot, &scene, &options).unwrap();
            let start = req.start_for(robot.joint_names()).unwrap();
            let goal = req.goal_for(robot.joint_names()).unwrap();
            run(
                &format!("{family}/{k}"),
                &model,
                configs,
                (fi * 100 + k) as u64,
                &[(start, goal)],
            );
            let padded =
                CollisionModel::new(&robot, &scene, &options.clone().with_padding(0.02)).unwrap();
            run(
                &format!("{family}/{k}/pad"),
                &padded,
                configs / 10,
                (fi * 100 + k + 50) as u64,
                &[],
            );
        }
    }
    // The simulator's reach task (crates/sim world::task_scene + collision_model).
    let scr3 = Robot::scr3();
    let table = Obstacle {
        name: "table".into(),
        shape: Shape::Box {
            half_extents_m: [2.0, 2.0, 0.05],
        },
        pose: Isometry3::translation(0.0, 0.0, -0.05),
        support: true,
    };
    let boxes = [
        ([0.45, 0.0, 0.15], [0.05, 0.2, 0.15]),
        ([0.3, 0.3, 0.3], [0.1, 0.05, 0.3]),
    ];
    for (bi, (c, h)) in boxes.iter().enumerate() {
        let scene = Scene::new().with(table.clone()).with(Obstacle {
            name: "obstacle_0".into(),
            shape: Shape::Box { half_extents_m: *h },
            pose: Isometry3::translation(c[0], c[1], c[2]),
            support: false,
        });
        let first_moving = scr3.joint_child_links()[0];
        let options = CollisionOptions {
            padding_m: 1e-4,
            support_exempt_links: Some(scr3.link_names()[..=first_moving].to_vec()),
            ..CollisionOptions::default()
        };
        let model = CollisionModel::new(&scr3, &scene, &options).unwrap();
        run(
            &format!("scr3/{bi}"),
            &model,
            configs * 20,
            900 + bi as u64,
            &[],
        );
    }
    // Shapes of every kind against every kind (no spheres only): a one-link arm.
    let kinds = [
        r#"<box size="0.1 0.2 0.3"/>"#,
        r#"<cylinder radius="0.05" length="0.3"/>"#,
        r#"<capsule radius="0.05" length="0.3"/>"#,
        r#"<sphere radius="0.08"/>"#,
    ];
    let obstacles = vec![
        Obstacle::new(
            "b",
            Shape::Box {
                half_extents_m: [0.1, 0.05, 0.2],
            },
            Isometry3::translation(0.5, 0.2, 0.0),
        )
        .unwrap(),
        Obstacle::new(
            "c",
            Shape::Cylinder {
                radius_m: 0.05,
                half_height_m: 0.2,
            },
            Isometry3::translation(-0.5, 0.1, 0.1),
        )
        .unwrap(),
        Obstacle::new(
            "k",
            Shape::Capsule {
                radius_m: 0.04,
                half_height_m: 0.1,
            },
            Isometry3::translation(0.0, -0.5, 0.0),
        )
        .unwrap(),
        Obstacle::new(
            "s",
            Shape::Sphere { radius_m: 0.1 },
            Isometry3::translation(0.0, 0.55, 0.1),
        )
        .unwrap(),
    ];
    for (ki, g) in kinds.iter().enumerate() {
        let urdf = format!(
            r#"<robot name="one"><link name="base"/><link name="link1"><collision><origin xyz="0.5 0 0" rpy="0.3 0.2 0.1"/><geometry>{g}</geometry></collision></link>
            <link name="link2"><collision><origin xyz="0.2 0 0" rpy="0 1.5 0"/><geometry>{g}</geometry></collision></link>
            <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
            <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"#
        );
        let robot = Robot::from_urdf_str(&urdf, "base", "link2").unwrap();
        let model = CollisionModel::new(
            &robot,
            &Scene::from_obstacles(obstacles.clone()),
            &CollisionOptions::default(),
        )
        .unwrap();
        run(
            &format!("one/{ki}"),
            &model,
            configs * 3,
            950 + ki as u64,
            &[],
        );
    }
}
