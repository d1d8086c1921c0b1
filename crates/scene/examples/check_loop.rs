//! One kind of query of `benches/collision.rs`, repeated without criterion: for counting
//! instructions (valgrind), which a loaded machine does not disturb, and for a quick
//! best-of-batches time.
//!
//! ```sh
//! cargo build --release -p m2acd-scene --example check_loop
//! # FAMILY: bookshelf_small | cage | table_pick | scr3_task; QUERY: random | free | min | motion
//! valgrind --tool=callgrind target/release/examples/check_loop table_pick free 3
//! ```
//!
//! The queries are those of the bench (the first scene of the family, the same seeded random
//! configurations): `random` is `is_valid` over all of them, `free` over the valid ones, `min`
//! `min_distance` over the valid ones, `motion` `motion_valid` of the free 0.05 rad segments;
//! `scr3_task` is `contacts` of the SCR3 among the reach task's table and box (padding 1e-4 m,
//! base and first link allowed on the table, as the simulator builds it) at random
//! configurations. Each batch is 512 queries; instructions per query are the difference of
//! two runs with different batch counts divided by 512 per extra batch.

use std::path::PathBuf;
use std::time::Instant;

use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, CollisionOptions, Obstacle, Scene, Shape};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn configurations(model: &CollisionModel, n: usize) -> Vec<Vec<f64>> {
    let r = model.robot();
    let (lo, hi) = (r.lower_limits_rad(), r.upper_limits_rad());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| {
            (0..r.dof())
                .map(|i| rng.random_range(lo[i]..hi[i]))
                .collect()
        })
        .collect()
}

fn scr3_task() -> CollisionModel {
    let scr3 = Robot::scr3();
    let table = Obstacle {
        name: "table".into(),
        shape: Shape::Box {
            half_extents_m: [2.0, 2.0, 0.05],
        },
        pose: Isometry3::translation(0.0, 0.0, -0.05),
        support: true,
    };
    let block = Obstacle {
        name: "obstacle_0".into(),
        shape: Shape::Box {
            half_extents_m: [0.05, 0.2, 0.15],
        },
        pose: Isometry3::translation(0.45, 0.0, 0.15),
        support: false,
    };
    let first = scr3.joint_child_links()[0];
    let options = CollisionOptions {
        padding_m: 1e-4,
        support_exempt_links: Some(scr3.link_names()[..=first].to_vec()),
        ..CollisionOptions::default()
    };
    CollisionModel::new(&scr3, &Scene::new().with(table).with(block), &options).unwrap()
}

fn panda_in(family: &str) -> CollisionModel {
    let mbm = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm");
    let urdf = std::fs::read_to_string(mbm.join("robot/panda_spherized.urdf")).unwrap();
    let srdf = std::fs::read_to_string(mbm.join("robot/panda.srdf")).unwrap();
    let robot = Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap();
    let dir = mbm.join("problems").join(format!("{family}_panda"));
    let scene = Scene::from_file(dir.join("scene0001.yaml")).unwrap();
    let options = CollisionOptions::default().with_srdf(&srdf).unwrap();
    CollisionModel::new(&robot, &scene, &options).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let family = args.get(1).map(String::as_str).unwrap_or("table_pick");
    let query = args.get(2).map(String::as_str).unwrap_or("free");
    let batches: usize = args.get(3).map(|v| v.parse().unwrap()).unwrap_or(200);
    let model = if family == "scr3_task" {
        scr3_task()
    } else {
        panda_in(family)
    };
    let mut ws = model.workspace();
    let all = configurations(&model, 1024);
    let valid: Vec<Vec<f64>> = all
        .iter()
        .filter(|q| model.is_valid(&mut ws, q).unwrap())
        .cloned()
        .collect();
    let segments: Vec<(Vec<f64>, Vec<f64>)> = if query == "motion" {
        valid
            .iter()
            .filter_map(|q| {
                let q1: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
                model
                    .motion_valid(&mut ws, q, &q1)
                    .unwrap()
                    .then(|| (q.clone(), q1))
            })
            .collect()
    } else {
        Vec::new()
    };
    let mut i = 0;
    let mut best = f64::INFINITY;
    for _ in 0..batches {
        let t = Instant::now();
        for _ in 0..512 {
            match (family, query) {
                ("scr3_task", _) => {
                    i = (i + 1) % all.len();
                    std::hint::black_box(model.contacts(&mut ws, &all[i]).unwrap());
                }
                (_, "random") => {
                    i = (i + 1) % all.len();
                    std::hint::black_box(model.is_valid(&mut ws, &all[i]).unwrap());
                }
                (_, "free") => {
                    i = (i + 1) % valid.len();
                    std::hint::black_box(model.is_valid(&mut ws, &valid[i]).unwrap());
                }
                (_, "min") => {
                    i = (i + 1) % valid.len();
                    std::hint::black_box(model.min_distance(&mut ws, &valid[i]).unwrap());
                }
                (_, "motion") => {
                    i = (i + 1) % segments.len();
                    let (a, b) = &segments[i];
                    std::hint::black_box(model.motion_valid(&mut ws, a, b).unwrap());
                }
                _ => panic!("unknown query {query}"),
            }
        }
        best = best.min(t.elapsed().as_secs_f64() / 512.0);
    }
    println!(
        "{family} {query}: best batch {:.0} ns per query ({batches} batches of 512)",
        best * 1e9
    );
}
