//! Collision-model benchmarks: the spherized Panda in MotionBenchMaker scenes (one
//! configuration, a whole joint segment at the default resolution, the minimum distance), and
//! the SCR3 among the reach task's table and box.
//!
//! `cargo bench -p m2acd-scene --bench collision`

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, CollisionOptions, MotionPlanRequest, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mbm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm")
}

fn panda_in(family: &str, k: usize) -> (CollisionModel, MotionPlanRequest) {
    let urdf = std::fs::read_to_string(mbm().join("robot/panda_spherized.urdf")).unwrap();
    let srdf = std::fs::read_to_string(mbm().join("robot/panda.srdf")).unwrap();
    let robot = Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap();
    let dir = mbm().join("problems").join(format!("{family}_panda"));
    let scene = Scene::from_file(dir.join(format!("scene{k:04}.yaml"))).unwrap();
    let req = MotionPlanRequest::from_file(dir.join(format!("request{k:04}.yaml"))).unwrap();
    let options = CollisionOptions::default().with_srdf(&srdf).unwrap();
    (CollisionModel::new(&robot, &scene, &options).unwrap(), req)
}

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

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("collision");
    for family in ["bookshelf_small", "cage", "table_pick"] {
        let (model, req) = panda_in(family, 1);
        let mut ws = model.workspace();
        let qs = configurations(&model, 1024);
        // Random configurations: a mix of valid and colliding ones, as a sampling planner sees.
        let mut i = 0;
        g.bench_function(format!("panda_{family}/is_valid_random"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                model.is_valid(&mut ws, &qs[i]).unwrap()
            })
        });
        // The valid ones only: every pair has to be ruled out (the worst case of a check).
        let valid: Vec<Vec<f64>> = qs
            .iter()
            .filter(|q| model.is_valid(&mut ws, q).unwrap())
            .cloned()
            .collect();
        let mut j = 0;
        g.bench_function(format!("panda_{family}/is_valid_free"), |b| {
            b.iter(|| {
                j = (j + 1) % valid.len();
                model.is_valid(&mut ws, &valid[j]).unwrap()
            })
        });
        g.bench_function(format!("panda_{family}/min_distance"), |b| {
            b.iter(|| {
                j = (j + 1) % valid.len();
                model.min_distance(&mut ws, &valid[j]).unwrap().distance_m
            })
        });
        // A free segment of 0.3 rad per joint from a free configuration.
        let segments: Vec<(Vec<f64>, Vec<f64>)> = valid
            .iter()
            .filter_map(|q| {
                let q1: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
                model
                    .motion_valid(&mut ws, q, &q1)
                    .ok()
                    .filter(|ok| *ok)
                    .map(|_| (q.clone(), q1))
            })
            .collect();
        let mut k = 0;
        let intervals = model
            .motion_intervals(&segments[0].0, &segments[0].1)
            .unwrap();
        g.bench_function(
            format!("panda_{family}/motion_valid_free_0.05rad_x7 ({intervals} intervals)"),
            |b| {
                b.iter(|| {
                    k = (k + 1) % segments.len();
                    model
                        .motion_valid(&mut ws, &segments[k].0, &segments[k].1)
                        .unwrap()
                })
            },
        );
        let start = req.start_for(model.robot().joint_names()).unwrap();
        let goal = req.goal_for(model.robot().joint_names()).unwrap();
        g.bench_function(format!("panda_{family}/motion_valid_start_goal"), |b| {
            b.iter(|| model.motion_valid(&mut ws, &start, &goal).unwrap())
        });
    }
    let scr3 = Robot::scr3();
    let scene = Scene::new();
    let model = CollisionModel::new(&scr3, &scene, &CollisionOptions::default()).unwrap();
    let qs = configurations(&model, 1024);
    g.bench_function("scr3_free_space/contacts", |b| {
        b.iter_batched_ref(
            || model.workspace(),
            |ws| {
                for q in qs.iter().take(16) {
                    std::hint::black_box(model.contacts(ws, q).unwrap());
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
