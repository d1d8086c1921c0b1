//! Free space, the whole front of the robot (issue 13's goal for the default policy): how many
//! reachable start/target pairs the policy alone plans, and why it refuses the rest.
//!
//! `cargo run --release -p m2acd-planner --example front_pairs -- [--policy DIR] [--pairs 100] [--seed 12]`
//!
//! Pairs are drawn as `tests/auto.rs` draws them (the same seed gives the same pairs): start and
//! target each uniform in radius 0.3–0.65 m, azimuth ±90° and height 0.05–0.55 m (`base` frame),
//! tool down; a draw is refused when either pose has no IK solution free of the table. Each pair
//! is planned with `--planner policy` (`plan_in_scene` in an empty scene: the rollout reached
//! the target and every segment of the rollout and of the output trajectory is free) and, when
//! the policy is refused, with `auto` (the RRT-Connect fallback). Prints one summary line, the
//! refusal reasons by kind, and the median planning time of each planner.

use std::collections::BTreeMap;
use std::time::Instant;

use m2acd_planner::auto::{plan_in_scene, scene_model, PlannerChoice, SceneOptions};
use m2acd_planner::plan::{start_joints, task_for, PlanRequest, Smoothing, TrajectoryLimits};
use m2acd_planner::Policy;
use m2acd_scene::Scene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// The reason's kind: its text up to the first digit (numbers differ from pair to pair).
fn kind(reason: &str) -> String {
    let cut = reason
        .find(|c: char| c.is_ascii_digit() || c == '[')
        .unwrap_or(reason.len());
    reason[..cut].trim().to_string()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let pairs: usize = arg("--pairs").and_then(|v| v.parse().ok()).unwrap_or(100);
    let seed: u64 = arg("--seed").and_then(|v| v.parse().ok()).unwrap_or(12);
    let policy = match arg("--policy") {
        Some(dir) => Policy::load_dir(&dir).expect("policy"),
        None => m2acd_planner::default_policy().expect("embedded policy"),
    };
    let task = task_for(&policy).expect("task");
    let model = scene_model(&policy, &Scene::new()).expect("model");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draw = |rng: &mut ChaCha8Rng| -> [f64; 3] {
        let r: f64 = rng.random_range(0.3..0.65);
        let a: f64 = rng.random_range(-std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2);
        [r * a.cos(), r * a.sin(), rng.random_range(0.05..0.55)]
    };
    let (mut done, mut refused, mut by_policy, mut by_auto) = (0, 0, 0, 0);
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let (mut t_policy, mut t_auto) = (Vec::new(), Vec::new());
    while done < pairs {
        let req = PlanRequest {
            start_m: draw(&mut rng),
            start_rpy_rad: None,
            target_m: draw(&mut rng),
            smoothing: Smoothing::default(),
            limits: TrajectoryLimits::default(),
        };
        let reachable = |p: [f64; 3]| {
            let mut r = req;
            r.start_m = p;
            start_joints(&task, &r).is_ok_and(|(q, _)| {
                let mut ws = model.workspace();
                model.is_valid(&mut ws, &q).unwrap()
            })
        };
        if !reachable(req.start_m) || !reachable(req.target_m) {
            refused += 1;
            continue;
        }
        done += 1;
        let only = SceneOptions {
            planner: PlannerChoice::Policy,
            ..SceneOptions::default()
        };
        let t = Instant::now();
        match plan_in_scene(&policy, &req, &Scene::new(), &only) {
            Ok(_) => {
                by_policy += 1;
                by_auto += 1;
                t_policy.push(t.elapsed().as_secs_f64() * 1e3);
            }
            Err(e) => {
                *reasons.entry(kind(&e.to_string())).or_default() += 1;
                let t = Instant::now();
                if plan_in_scene(&policy, &req, &Scene::new(), &SceneOptions::default()).is_ok() {
                    by_auto += 1;
                    t_auto.push(t.elapsed().as_secs_f64() * 1e3);
                }
            }
        }
    }
    println!(
        "{done} reachable pairs ({refused} draws refused): policy alone {by_policy}, auto {by_auto}"
    );
    println!(
        "median planning ms: policy {:.1} (its {} successes), fallback {:.1} (its {})",
        median(&mut t_policy),
        t_policy.len(),
        median(&mut t_auto),
        t_auto.len()
    );
    for (k, n) in reasons {
        println!("  refused {n}: {k}");
    }
}
