//! `plan --scene`'s planner: the policy first, checked against the scene, RRT-Connect as the
//! fallback. Both ways exercised, and free space over the whole region in front of the robot.

use m2acd_planner::auto::{
    plan_in_scene, scene_model, PlannerChoice, SceneOptions, ScenePlanError,
};
use m2acd_planner::plan::{start_joints, task_for, PlanRequest, Smoothing, TrajectoryLimits};
use m2acd_planner::{default_policy, Plan};
use m2acd_scene::{CollisionModel, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn request(start_m: [f64; 3], target_m: [f64; 3]) -> PlanRequest {
    PlanRequest {
        start_m,
        start_rpy_rad: None,
        target_m,
        smoothing: Smoothing::default(),
        limits: TrajectoryLimits::default(),
    }
}

fn wall() -> Scene {
    Scene::from_json_str(
        r#"{"obstacles": [{"type": "box", "name": "wall", "size_m": [0.12, 0.04, 0.25], "position_m": [0.5, 0.0, 0.125]}]}"#,
        ".",
    )
    .unwrap()
}

/// Independent re-check of a joint path: every pair of consecutive configurations, sampled so
/// no joint moves more than 0.005 rad, each configuration tested on its own.
fn path_free(model: &CollisionModel, path: &[Vec<f64>]) -> bool {
    let mut ws = model.workspace();
    path.windows(2).all(|w| {
        let (a, b) = (&w[0], &w[1]);
        let max = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        let n = ((max / 0.005).ceil() as usize).max(1);
        (0..=n).all(|k| {
            let t = k as f64 / n as f64;
            let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect();
            model.is_valid(&mut ws, &q).unwrap()
        })
    })
}

/// [`path_free`] of a plan's output joint trajectory.
fn trajectory_free(model: &CollisionModel, plan: &Plan) -> bool {
    let joints: Vec<Vec<f64>> = plan.joints.iter().map(|s| s.q_rad.clone()).collect();
    path_free(model, &joints)
}

/// Distance from the last TCP sample of `plan` to `target_m`, m.
fn end_error_m(plan: &Plan, target_m: [f64; 3]) -> f64 {
    let end = plan.tcp_path.last().unwrap().position_m;
    (0..3)
        .map(|k| (end[k] - target_m[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// RRT-Connect alone (`plan_in_scene`, default options) on held-out problem `seed` of `family`.
fn rrt_on_held_out(
    gen: &m2acd_sim::ProblemGenerator,
    policy: &m2acd_planner::Policy,
    family: m2acd_sim::Family,
    seed: u64,
) -> (m2acd_sim::Problem, m2acd_planner::auto::ScenePlan) {
    rrt_on_held_out_with(gen, policy, family, seed, true)
}

/// [`rrt_on_held_out`], with the plain RRT-Connect or (`plain` false) the default one.
fn rrt_on_held_out_with(
    gen: &m2acd_sim::ProblemGenerator,
    policy: &m2acd_planner::Policy,
    family: m2acd_sim::Family,
    seed: u64,
    plain: bool,
) -> (m2acd_sim::Problem, m2acd_planner::auto::ScenePlan) {
    let p = gen
        .generate(family, m2acd_sim::families::TEST_SEED_OFFSET + seed)
        .unwrap();
    let mut options = SceneOptions {
        planner: PlannerChoice::RrtConnect,
        ..SceneOptions::default()
    };
    if plain {
        // The plain RRT-Connect (uniform sampling, trees taking turns) on which most of
        // these problems were found.
        options.motion.planner.dynamic_domain = None;
        options.motion.planner.balance = false;
    }
    let sp = plan_in_scene(policy, &request(p.start_m, p.target_m), &p.scene, &options)
        .unwrap_or_else(|e| panic!("{} {seed}: {e}", family.name()));
    (p, sp)
}

#[test]
fn a_wall_in_the_way_makes_auto_fall_back_and_the_result_is_free() {
    let policy = default_policy().unwrap();
    let req = request([0.5, -0.2, 0.15], [0.5, 0.2, 0.15]);
    // In free space the policy's own plan is used.
    let free = plan_in_scene(&policy, &req, &Scene::new(), &SceneOptions::default()).unwrap();
    assert_eq!(free.planner, "policy");
    assert!(free.policy_rejected.is_none());
    // The wall stands on the policy's path: its plan is rejected, RRT-Connect's is used.
    let scene = wall();
    let model = scene_model(&policy, &scene).unwrap();
    assert!(
        !trajectory_free(&model, &free.plan),
        "the policy's plan must cross the wall"
    );
    let out = plan_in_scene(&policy, &req, &scene, &SceneOptions::default()).unwrap();
    assert_ne!(out.planner, "policy");
    // The reason is the policy's own first rollout's, with how many noisy ones followed.
    let why = out.policy_rejected.as_deref().unwrap();
    assert!(
        why.starts_with("the policy's rollout collides at step"),
        "{why}"
    );
    assert!(
        why.ends_with("; 3 more rollouts with action noise did not pass either"),
        "{why}"
    );
    assert_eq!(out.policy_attempts, 4);
    assert!(trajectory_free(&model, &out.plan));
    assert!(out.min_clearance_m > 0.0);
    let e = end_error_m(&out.plan, req.target_m);
    assert!(e < 1e-6, "ends {e} m from the target");
    // `policy` alone refuses; `rrt-connect` alone gives the same plan as the fallback.
    let only = SceneOptions {
        planner: PlannerChoice::Policy,
        ..SceneOptions::default()
    };
    match plan_in_scene(&policy, &req, &scene, &only) {
        Err(e @ ScenePlanError::PolicyRejected(_)) => assert!(!e.is_bad_input()),
        other => panic!("{:?}", other.map(|p| p.planner)),
    }
    let rrt = SceneOptions {
        planner: PlannerChoice::RrtConnect,
        ..SceneOptions::default()
    };
    let r = plan_in_scene(&policy, &req, &scene, &rrt).unwrap();
    let qs = |p: &Plan| -> Vec<u64> {
        p.joints
            .iter()
            .flat_map(|s| s.q_rad.iter().map(|v| v.to_bits()))
            .collect()
    };
    assert_eq!(
        qs(&r.plan),
        qs(&out.plan),
        "deterministic, and the same as the fallback"
    );
}

#[test]
fn auto_gives_a_valid_trajectory_for_every_reachable_pair_in_front_of_the_robot_and_the_policy_most(
) {
    // The region of the issue: radius 0.3–0.65 m, azimuth ±90°, z 0.05–0.55 m, any distance.
    let policy = default_policy().unwrap();
    let task = task_for(&policy).unwrap();
    let model = scene_model(&policy, &Scene::new()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let draw = |rng: &mut ChaCha8Rng| -> [f64; 3] {
        let r: f64 = rng.random_range(0.3..0.65);
        let a: f64 = rng.random_range(-std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2);
        [r * a.cos(), r * a.sin(), rng.random_range(0.05..0.55)]
    };
    let (mut pairs, mut by_policy, mut refused) = (0, 0, 0);
    while pairs < 100 {
        let req = request(draw(&mut rng), draw(&mut rng));
        // Reachable: both poses (tool down) have an IK solution free of the table.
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
            // A bounded loop: a reachability check that refuses everything fails here
            // instead of hanging (about 1 draw in 5 is refused).
            assert!(refused < 2_000, "{refused} draws refused for {pairs} pairs");
            continue;
        }
        pairs += 1;
        let out = plan_in_scene(&policy, &req, &Scene::new(), &SceneOptions::default())
            .unwrap_or_else(|e| panic!("{:?} -> {:?}: {e}", req.start_m, req.target_m));
        if out.planner == "policy" {
            by_policy += 1;
        }
        assert!(trajectory_free(&model, &out.plan), "{:?}", req.target_m);
        let e = end_error_m(&out.plan, req.target_m);
        assert!(
            e <= 0.0101,
            "{:?} -> {:?} ends {e} m away",
            req.start_m,
            req.target_m
        );
    }
    println!("{pairs} reachable pairs, {by_policy} by the policy, {refused} draws refused");
    // Issue 13's goal for the default policy, trained over this whole region: >= 95 % of the
    // pairs by the policy alone, its plan accepted by the scene check (the policy trained in
    // the 0.4 x 0.7 m box managed 55).
    assert!(
        by_policy >= 95,
        "the embedded policy planned {by_policy} of {pairs}"
    );
}

/// Held-out scene-family problems on which RRT-Connect once failed its final validation
/// ("segment 19 of the final path collides", "the timed trajectory collides"): conservative
/// advancement rested on parry's distances of the SCR3's cylinder pairs, which can be long.
/// Each must now plan, and its trajectory must be free when re-checked independently.
#[test]
fn scene_family_problems_that_broke_conservative_advancement_plan() {
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let policy = default_policy().unwrap();
    for (family, seed) in [
        (Family::Cage, 1),
        (Family::Cage, 4),
        (Family::Wall, 15),
        (Family::Clutter, 12),
    ] {
        let (p, sp) = rrt_on_held_out(&gen, &policy, family, seed);
        let model = gen.model_with(&p.scene).unwrap();
        let mut ws = model.workspace();
        for w in sp.plan.joints.windows(2) {
            assert!(model
                .motion_valid(&mut ws, &w[0].q_rad, &w[1].q_rad)
                .unwrap());
        }
        let end = sp.plan.joints.last().unwrap();
        let tcp = model.robot().fk(&end.q_rad).unwrap().translation.vector;
        assert!((tcp - nalgebra::Vector3::from(p.target_m)).norm() < 0.01);
    }
}

/// Held-out problems where RRT-Connect's first attempt (seed 0) returned a path that its own
/// final check rejects: cage 93, whose timed spline still touched an obstacle after the
/// polyline tolerance was tightened three times (the path passed 0.3 mm from it), and clutter
/// 59, whose segment 8 the final certification did not cover although the search accepted it
/// (the path passed 0.8 mm from an obstacle, where a cylinder's bound can be a little short).
/// `plan_in_scene` plans them again with the next seed, and the trajectory it returns is free
/// when re-checked here every 0.005 rad. Without the retry each of these was an internal error.
#[test]
fn a_path_the_final_check_rejects_is_planned_again_with_the_next_seed() {
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let policy = default_policy().unwrap();
    // Clutter 59's first attempt passes its validation since the certification's steps rest
    // on the levers of the configuration (`m2acd_scene`'s `model/lever.rs`), and cage 93's
    // since the shortcuts must gain 0.01 rad (`MotionOptions::shortcut_min_gain_rad`): both
    // visit other configurations. The plain search no longer needs a retry on any of the 600
    // held-out problems; the default one (dynamic domain, balance) does on shelf 58.
    for (family, seed, plain, attempts) in [
        (Family::Cage, 93, true, 1),
        (Family::Clutter, 59, true, 1),
        (Family::Shelf, 58, false, 2),
    ] {
        let (p, sp) = rrt_on_held_out_with(&gen, &policy, family, seed, plain);
        assert_eq!(sp.rrt_attempts, attempts, "{} {seed}", family.name());
        let model = scene_model(&policy, &p.scene).unwrap();
        assert!(
            trajectory_free(&model, &sp.plan),
            "{} {seed}: the trajectory collides",
            family.name()
        );
        let e = end_error_m(&sp.plan, p.target_m);
        assert!(e < 0.01, "{} {seed}: ends {e} m away", family.name());
    }
}

/// Held-out problems on which RRT-Connect's first attempt was rejected by its own final check
/// while conservative advancement rested on 80 % of parry's distances for the SCR3's cylinder
/// pairs (table_pick 66, cage 31 and 65, clutter 66 with the refined bounds; cage 55 and 85
/// with the bounds before them): with the refined closed-form bounds alone, each plans at the
/// first attempt. (Shelf 24, the third of the latter, is left out: its search takes most of
/// the 1 s budget, too close to it on a loaded machine.)
#[test]
fn problems_whose_certification_rested_on_parry_plan_at_the_first_attempt() {
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let policy = default_policy().unwrap();
    for (family, seed) in [
        (Family::TablePick, 66),
        (Family::Cage, 31),
        (Family::Cage, 55),
        (Family::Cage, 65),
        (Family::Cage, 85),
        (Family::Clutter, 66),
    ] {
        let (_, sp) = rrt_on_held_out(&gen, &policy, family, seed);
        assert_eq!(sp.rrt_attempts, 1, "{} {seed}", family.name());
    }
}

/// The embedded obstacle policy round the README's wall, from (0.45, −0.15, 0.17) to
/// (0.45, 0.15, 0.17) m, slides along it (safety filter) at a few millimetres: the default
/// key-point curve cuts that corner into the wall (independent dense re-check), and
/// `plan_in_scene` then smooths the same rollout again within 1 mm (`RESMOOTHING`) and returns
/// that plan, which is free. (A search over a grid of such pairs for the policy embedded on
/// 2026-12-21 found three whose key-point curve cuts in; the README's own pair no longer does.)
#[test]
fn a_policy_path_whose_key_point_curve_cuts_into_an_obstacle_is_smoothed_again() {
    use m2acd_planner::auto::RESMOOTHING;
    use m2acd_planner::plan::plan_in;

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let scene = wall();
    let model = scene_model(&policy, &scene).unwrap();
    let req = request([0.45, -0.15, 0.17], [0.45, 0.15, 0.17]);
    let first = plan_in(&policy, &req, &scene).unwrap();
    assert!(first.diagnostics.success);
    assert!(
        !trajectory_free(&model, &first),
        "the key-point curve is free here"
    );
    let options = SceneOptions {
        planner: PlannerChoice::Policy,
        ..SceneOptions::default()
    };
    let sp = plan_in_scene(&policy, &req, &scene, &options).unwrap();
    assert_eq!(sp.planner, "policy");
    assert!(trajectory_free(&model, &sp.plan));
    let again = plan_in(
        &policy,
        &PlanRequest {
            smoothing: RESMOOTHING,
            ..req
        },
        &scene,
    )
    .unwrap();
    assert_eq!(sp.plan.joints, again.joints);
    assert_eq!(sp.plan.rollout.len(), first.rollout.len());
    assert!(end_error_m(&sp.plan, req.target_m) <= 0.01);
}

/// `SceneOptions::policy_attempts`: where the policy's own rollout stops short among the bars
/// of a cage, a later rollout with action noise reaches the target, and its plan is what
/// `plan_in_scene` returns — checked here again, densely, against the scene; the same request
/// gives the same plan bit for bit; with one attempt the policy is refused as before; and the
/// first rollout, given up once the arm stood still, is a prefix of the full one, which stays.
#[test]
fn a_later_noisy_rollout_solves_what_the_first_does_not_and_its_plan_is_free() {
    use m2acd_planner::auto::GIVE_UP_STILL_STEPS;
    use m2acd_planner::plan::{plan_in, plan_in_with, RolloutRule};
    use m2acd_sim::families::TEST_SEED_OFFSET;
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let generator = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let only = SceneOptions {
        planner: PlannerChoice::Policy,
        ..SceneOptions::default()
    };
    assert!(only.policy_attempts > 1);
    let once = SceneOptions {
        policy_attempts: 1,
        ..only.clone()
    };
    let mut later = 0;
    let mut still_checked = 0;
    for k in 0..30 {
        let p = generator
            .generate(Family::Cage, TEST_SEED_OFFSET + k)
            .unwrap();
        let req = request(p.start_m, p.target_m);
        let Ok(sp) = plan_in_scene(&policy, &req, &p.scene, &only) else {
            continue;
        };
        if sp.policy_attempts == 1 {
            continue;
        }
        later += 1;
        let model = scene_model(&policy, &p.scene).unwrap();
        assert_eq!(sp.planner, "policy");
        // The first rollout's plan is not usable: it stops short (or fails later in the
        // pipeline), and one attempt gives no plan.
        let first = plan_in(&policy, &req, &p.scene);
        assert!(
            first.as_ref().map_or(true, |f| !f.diagnostics.success
                || !trajectory_free(&model, f)),
            "cage {k}: the first rollout's plan would have done"
        );
        match plan_in_scene(&policy, &req, &p.scene, &once) {
            Err(ScenePlanError::PolicyRejected(why)) => {
                assert!(!why.contains("more rollout"), "cage {k}: {why}")
            }
            other => panic!("cage {k}: {:?}", other.map(|p| p.policy_attempts)),
        }
        // Where the first rollout stood still, giving it up after `GIVE_UP_STILL_STEPS` lost
        // nothing: the full rollout is the same up to there and then stays where it stood.
        if let Ok(full) = &first {
            let cut = plan_in_with(
                &policy,
                &req,
                &p.scene,
                &RolloutRule {
                    noise: None,
                    give_up_still_steps: Some(GIVE_UP_STILL_STEPS),
                },
            )
            .unwrap();
            let (n, m) = (cut.rollout.len(), full.rollout.len());
            if n < m {
                still_checked += 1;
                assert!(!cut.diagnostics.success);
                for (a, b) in cut.rollout.iter().zip(&full.rollout) {
                    assert_eq!(a.q_rad, b.q_rad, "cage {k}: not a prefix");
                }
                let last = &cut.rollout[n - 1].q_rad;
                let still = GIVE_UP_STILL_STEPS as usize;
                assert!(cut.rollout[n - 1 - still..]
                    .iter()
                    .all(|f| &f.q_rad == last));
                assert!(
                    full.rollout[n..].iter().all(|f| &f.q_rad == last),
                    "cage {k}: the full rollout moved again after standing still"
                );
            }
        }
        // The returned plan: free when re-checked densely, at the target, deterministic.
        assert!(trajectory_free(&model, &sp.plan), "cage {k}");
        assert!(sp.plan.diagnostics.success);
        assert!(end_error_m(&sp.plan, p.target_m) <= 0.01);
        let again = plan_in_scene(&policy, &req, &p.scene, &only).unwrap();
        assert_eq!(again.policy_attempts, sp.policy_attempts);
        assert_eq!(
            again.plan.joints, sp.plan.joints,
            "cage {k}: not deterministic"
        );
        if later == 3 {
            break;
        }
    }
    assert_eq!(
        later, 3,
        "fewer than 3 of 30 held-out cage problems needed a later rollout"
    );
    assert!(still_checked > 0, "no first rollout stood still");
}

/// A noise standard deviation that is not a finite number ≥ 0 is refused as bad input before
/// anything is planned.
#[test]
fn a_bad_policy_noise_std_is_refused() {
    use m2acd_planner::plan::PlanError;

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let req = request([0.5, -0.2, 0.15], [0.5, 0.2, 0.15]);
    for std in [f32::NAN, -0.1, f32::INFINITY] {
        let options = SceneOptions {
            policy_noise_std: std,
            ..SceneOptions::default()
        };
        match plan_in_scene(&policy, &req, &wall(), &options) {
            Err(e @ ScenePlanError::Plan(PlanError::InvalidRequest(_))) => {
                assert!(e.is_bad_input());
                assert!(e.to_string().contains("policy_noise_std"), "{e}");
            }
            other => panic!("{std}: {:?}", other.map(|p| p.planner)),
        }
    }
}

/// RRT-Connect's Luby restarts: on the held-out shelf problem 45, whose search needs tens of
/// thousands of iterations, the default search restarts and still returns a path that is free
/// when re-checked densely, the same bit for bit twice; on problems solved within the base
/// (held-out shelf 0, cage 0) the search never restarts and its path is bit for bit the one
/// without restarts. Iteration budgets only (deterministic, unlike a time limit).
#[test]
fn restarts_reset_the_search_deterministically_and_change_nothing_below_the_base() {
    use m2acd_planner::motion::{self, Budget, Goal, MotionOptions, MotionRequest};
    use m2acd_sim::families::TEST_SEED_OFFSET;
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};
    use nalgebra::{Isometry3, Translation3};

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let generator = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let task = task_for(&policy).unwrap();
    let options = |restart_iterations: u64| {
        let mut o = MotionOptions {
            budget: Budget {
                time_limit_s: 1e6,
                max_iterations: 1_000_000,
            },
            ..MotionOptions::default()
        };
        o.planner.restart_iterations = restart_iterations;
        // The plain RRT-Connect, on which shelf 45 needs more than the base.
        o.planner.dynamic_domain = None;
        o.planner.balance = false;
        o
    };
    assert!(MotionOptions::default().planner.restart_iterations > 0);
    let mut restarted = 0;
    for (family, index) in [(Family::Shelf, 45), (Family::Shelf, 0), (Family::Cage, 0)] {
        let p = generator
            .generate(family, TEST_SEED_OFFSET + index)
            .unwrap();
        let model = scene_model(&policy, &p.scene).unwrap();
        let (start_q, rotation) = start_joints(&task, &request(p.start_m, p.target_m)).unwrap();
        let t = p.target_m;
        let req = MotionRequest {
            start_rad: start_q,
            goal: Goal::Pose(Isometry3::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                rotation,
            )),
        };
        let base = MotionOptions::default().planner.restart_iterations;
        let with = motion::motion_plan(&model, &req, &options(base)).unwrap();
        let without = motion::motion_plan(&model, &req, &options(0)).unwrap();
        assert_eq!(without.stats.restarts, 0);
        if without.stats.iterations <= base as usize {
            assert_eq!(with.stats.restarts, 0, "{family:?} {index}");
            assert_eq!(with.path_rad, without.path_rad, "{family:?} {index}");
            continue;
        }
        assert_eq!(index, 45, "only shelf 45 needs more than the base");
        assert!(with.stats.restarts >= 1, "{:?}", with.stats);
        restarted += 1;
        let again = motion::motion_plan(&model, &req, &options(base)).unwrap();
        assert_eq!(with.path_rad, again.path_rad);
        assert!(path_free(&model, &with.path_rad), "{family:?} {index}");
    }
    assert_eq!(restarted, 1, "shelf 45 needs more than the base");
}

/// Every joint of `plan`'s samples within its velocity limit (`JointLimits::from_robot`, 1 %
/// for the discretisation), by finite differences of consecutive samples.
fn assert_within_velocity_limits(model: &CollisionModel, plan: &Plan, name: &str) {
    let v_max = m2acd_planner::timing::JointLimits::from_robot(model.robot()).max_velocity_rad_s;
    for w in plan.joints.windows(2) {
        let dt = w[1].time_s - w[0].time_s;
        assert!(dt > 0.0);
        for (j, v) in v_max.iter().enumerate() {
            let speed = (w[1].q_rad[j] - w[0].q_rad[j]).abs() / dt;
            assert!(
                speed <= v * 1.01,
                "{name}, joint {j}: {speed} rad/s over {v}"
            );
        }
    }
}

/// `PolicyTiming::Joint`: the same rollout and path, timed again under the joint limits — the
/// velocity limits hold (finite differences of the samples), the trajectory is free when
/// re-checked densely, it ends where the TCP-timed one ends, and it is shorter in time (the
/// TCP speed limit no longer holds).
#[test]
fn joint_timing_of_the_policy_path_keeps_the_joint_limits_and_is_faster() {
    use m2acd_planner::auto::PolicyTiming;
    use m2acd_sim::families::TEST_SEED_OFFSET;
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let generator = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let tcp = SceneOptions {
        planner: PlannerChoice::Policy,
        ..SceneOptions::default()
    };
    let joint = SceneOptions {
        policy_timing: PolicyTiming::Joint,
        ..tcp.clone()
    };
    assert_eq!(SceneOptions::default().policy_timing, PolicyTiming::Tcp);
    let mut checked = 0;
    for (family, k) in [
        (Family::TablePick, 0),
        (Family::Bin, 1),
        (Family::Shelf, 0),
        (Family::Wall, 2),
    ] {
        let p = generator.generate(family, TEST_SEED_OFFSET + k).unwrap();
        let req = request(p.start_m, p.target_m);
        let Ok(a) = plan_in_scene(&policy, &req, &p.scene, &tcp) else {
            continue;
        };
        let b = plan_in_scene(&policy, &req, &p.scene, &joint).unwrap();
        assert_eq!(b.planner, "policy");
        assert_eq!(a.policy_attempts, b.policy_attempts);
        let bits =
            |v: &[[f64; 3]]| -> Vec<u64> { v.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(
            bits(&a.plan.raw_tcp_m),
            bits(&b.plan.raw_tcp_m),
            "the same rollout"
        );
        let model = scene_model(&policy, &p.scene).unwrap();
        assert!(trajectory_free(&model, &b.plan), "{} {k}", family.name());
        assert_eq!(
            a.plan.joints.last().unwrap().q_rad,
            b.plan.joints.last().unwrap().q_rad,
            "the same end"
        );
        assert!(end_error_m(&b.plan, p.target_m) < 0.011);
        assert_within_velocity_limits(&model, &b.plan, &format!("{} {k}", family.name()));
        assert!(
            b.plan.diagnostics.duration_s < a.plan.diagnostics.duration_s,
            "{} {k}: {} s re-timed against {} s",
            family.name(),
            b.plan.diagnostics.duration_s,
            a.plan.diagnostics.duration_s
        );
        checked += 1;
    }
    assert!(
        checked >= 3,
        "only {checked} problems planned by the policy"
    );
}

/// Total turning of a TCP path resampled every 5 mm of its length: the sum of the angles
/// between consecutive chords, rad (`∫ κ ds` in the limit).
fn turning_rad(points: &[[f64; 3]]) -> f64 {
    let v = |p: &[f64; 3]| nalgebra::Vector3::from(*p);
    let mut samples = vec![v(&points[0])];
    let mut carry = 0.0;
    for w in points.windows(2) {
        let (a, b) = (v(&w[0]), v(&w[1]));
        let len = (b - a).norm();
        let mut s = 0.005 - carry;
        while s <= len {
            samples.push(a + (b - a) * (s / len));
            s += 0.005;
        }
        carry = len - (s - 0.005);
    }
    samples
        .windows(3)
        .map(|w| (w[1] - w[0]).angle(&(w[2] - w[1])))
        .sum()
}

/// `PolicyTiming::Simplified`: the same rollout, simplified and smoothed as RRT-Connect's path
/// is and timed under the joint limits — free when re-checked densely, the same end as the
/// TCP-timed plan, within the joint velocity limits (finite differences), turning less in all
/// than the paper's NURBS curve (5 mm resampling), and shorter than RRT-Connect's path on the
/// same problem.
#[test]
fn simplified_policy_paths_turn_less_than_the_nurbs_curve_and_are_shorter_than_rrt_connect() {
    use m2acd_planner::auto::PolicyTiming;
    use m2acd_sim::families::TEST_SEED_OFFSET;
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let generator = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let tcp = SceneOptions {
        planner: PlannerChoice::Policy,
        ..SceneOptions::default()
    };
    let simplified = SceneOptions {
        policy_timing: PolicyTiming::Simplified,
        ..tcp.clone()
    };
    let rrt = SceneOptions {
        planner: PlannerChoice::RrtConnect,
        ..SceneOptions::default()
    };
    assert_eq!("simplified".parse(), Ok(PolicyTiming::Simplified));
    let mut checked = 0;
    for (family, k) in [
        (Family::TablePick, 0),
        (Family::Bin, 1),
        (Family::Shelf, 0),
        (Family::Wall, 2),
    ] {
        let p = generator.generate(family, TEST_SEED_OFFSET + k).unwrap();
        let req = request(p.start_m, p.target_m);
        let Ok(a) = plan_in_scene(&policy, &req, &p.scene, &tcp) else {
            continue;
        };
        let b = plan_in_scene(&policy, &req, &p.scene, &simplified).unwrap();
        let name = format!("{} {k}", family.name());
        assert_eq!(b.planner, "policy");
        assert_eq!(
            a.plan.raw_tcp_m, b.plan.raw_tcp_m,
            "{name}: the same rollout"
        );
        let model = scene_model(&policy, &p.scene).unwrap();
        assert!(trajectory_free(&model, &b.plan), "{name}");
        assert_eq!(
            a.plan.joints.last().unwrap().q_rad,
            b.plan.joints.last().unwrap().q_rad,
            "{name}: the same end"
        );
        assert_within_velocity_limits(&model, &b.plan, &name);
        let positions =
            |p: &Plan| -> Vec<[f64; 3]> { p.tcp_path.iter().map(|s| s.position_m).collect() };
        let length = |p: &[[f64; 3]]| -> f64 {
            p.windows(2)
                .map(|w| (nalgebra::Vector3::from(w[1]) - nalgebra::Vector3::from(w[0])).norm())
                .sum()
        };
        let (turn_a, turn_b) = (
            turning_rad(&positions(&a.plan)),
            turning_rad(&positions(&b.plan)),
        );
        assert!(
            turn_b < turn_a,
            "{name}: turning {turn_b} rad against the NURBS curve's {turn_a}"
        );
        let r = plan_in_scene(&policy, &req, &p.scene, &rrt).unwrap();
        let (len_b, len_r) = (length(&positions(&b.plan)), length(&positions(&r.plan)));
        assert!(
            len_b < len_r,
            "{name}: {len_b} m against RRT-Connect's {len_r} m"
        );
        checked += 1;
    }
    assert!(
        checked >= 3,
        "only {checked} problems planned by the policy"
    );
}

/// TCP positions (FK) of a plan's joint samples, with their times.
fn tcp_of_samples(model: &CollisionModel, plan: &Plan) -> Vec<(f64, nalgebra::Vector3<f64>)> {
    plan.joints
        .iter()
        .map(|s| {
            let p = model.robot().fk(&s.q_rad).unwrap().translation.vector;
            (s.time_s, p)
        })
        .collect()
}

/// Largest chord speed and largest second-difference acceleration of the TCP positions of a
/// plan's samples (an independent measure: no Jacobian), m/s and m/s².
fn tcp_speed_and_accel(model: &CollisionModel, plan: &Plan) -> (f64, f64) {
    let p = tcp_of_samples(model, plan);
    let mut speed: f64 = 0.0;
    let mut accel: f64 = 0.0;
    for w in p.windows(3) {
        let (d0, d1) = (w[1].0 - w[0].0, w[2].0 - w[1].0);
        // The final sample may follow the one before by less than the period.
        if d0 < 1e-3 || d1 < 1e-3 {
            continue;
        }
        let (v0, v1) = ((w[1].1 - w[0].1) / d0, (w[2].1 - w[1].1) / d1);
        speed = speed.max(v0.norm()).max(v1.norm());
        accel = accel.max(((v1 - v0) / (0.5 * (d0 + d1))).norm());
    }
    (speed, accel)
}

/// `SceneOptions::joint_timed_tcp_limits`: RRT-Connect's trajectory (held-out shelf 3) and
/// the policy's under `--policy-timing simplified` (held-out table_pick 0) keep a TCP speed
/// limit, and then an acceleration limit, that their unlimited trajectories exceed, measured
/// on the TCP positions of the samples (chords and second differences, not the Jacobian the
/// planner uses). The path is the same, run slower: the same end bit for bit, free when
/// re-checked densely; under the speed limit alone the duration grows by less than the
/// uniform stretch's 2× and stays above the TCP path's length at the limit speed. Infinite
/// limits give the unlimited plan bit for bit; bad limits are refused.
#[test]
fn joint_timed_trajectories_keep_the_tcp_limits_when_given() {
    use m2acd_planner::auto::{PolicyTiming, TcpLimits};
    use m2acd_planner::plan::PlanError;
    use m2acd_sim::families::TEST_SEED_OFFSET;
    use m2acd_sim::{Family, ProblemGenerator, TaskConfig};

    let policy = m2acd_planner::obstacle_policy().unwrap();
    let generator = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    for (family, k, planner) in [
        (Family::Shelf, 3, PlannerChoice::RrtConnect),
        (Family::TablePick, 0, PlannerChoice::Policy),
    ] {
        let name = format!("{} {k}", family.name());
        let p = generator.generate(family, TEST_SEED_OFFSET + k).unwrap();
        let req = request(p.start_m, p.target_m);
        let model = scene_model(&policy, &p.scene).unwrap();
        let free = SceneOptions {
            planner,
            policy_timing: PolicyTiming::Simplified,
            ..SceneOptions::default()
        };
        let a = plan_in_scene(&policy, &req, &p.scene, &free).unwrap();
        // Limits that are none change nothing, bit for bit.
        let unlimited = SceneOptions {
            joint_timed_tcp_limits: Some(TcpLimits {
                max_speed_m_s: f64::INFINITY,
                max_accel_m_s2: f64::INFINITY,
            }),
            ..free.clone()
        };
        let same = plan_in_scene(&policy, &req, &p.scene, &unlimited).unwrap();
        let bits = |p: &Plan| -> Vec<u64> {
            p.joints
                .iter()
                .flat_map(|s| s.q_rad.iter().chain([&s.time_s]).map(|x| x.to_bits()))
                .collect()
        };
        assert_eq!(bits(&a.plan), bits(&same.plan), "{name}");
        let (speed, accel) = tcp_speed_and_accel(&model, &a.plan);
        for (limits, what) in [
            (
                TcpLimits {
                    max_speed_m_s: 0.5 * speed,
                    max_accel_m_s2: f64::INFINITY,
                },
                "speed",
            ),
            (
                TcpLimits {
                    max_speed_m_s: f64::INFINITY,
                    max_accel_m_s2: 0.3 * accel,
                },
                "acceleration",
            ),
        ] {
            let options = SceneOptions {
                joint_timed_tcp_limits: Some(limits),
                ..free.clone()
            };
            let b = plan_in_scene(&policy, &req, &p.scene, &options).unwrap();
            assert_eq!(a.planner, b.planner, "{name}, {what}");
            let (v, acc) = tcp_speed_and_accel(&model, &b.plan);
            assert!(
                v <= limits.max_speed_m_s * (1.0 + 1e-3),
                "{name}, {what}: {v} m/s over {}",
                limits.max_speed_m_s
            );
            assert!(
                acc <= limits.max_accel_m_s2 * 1.02,
                "{name}, {what}: {acc} m/s² over {}",
                limits.max_accel_m_s2
            );
            assert_eq!(a.plan.joints[0].q_rad, b.plan.joints[0].q_rad);
            assert_eq!(
                a.plan.joints.last().unwrap().q_rad,
                b.plan.joints.last().unwrap().q_rad,
                "{name}, {what}: the same end"
            );
            assert!(trajectory_free(&model, &b.plan), "{name}, {what}");
            let stretch = b.plan.diagnostics.duration_s / a.plan.diagnostics.duration_s;
            if what == "speed" {
                // Halving the peak speed by a uniform stretch doubles the duration; the
                // speed bound along the path (binding only where the TCP is fast) does
                // better, and no law can beat the TCP path's length at the limit speed.
                let tcp = tcp_of_samples(&model, &b.plan);
                let length: f64 = tcp.windows(2).map(|w| (w[1].1 - w[0].1).norm()).sum();
                let least = length / limits.max_speed_m_s;
                assert!(
                    stretch < 1.9 && b.plan.diagnostics.duration_s >= least,
                    "{name}: stretch {stretch}, {} s against at least {least} s",
                    b.plan.diagnostics.duration_s
                );
            } else {
                // The uniform stretch to 0.3× the peak acceleration is 1/√0.3 = 1.83×.
                assert!(stretch > 1.0 && stretch < 1.8, "{name}: stretch {stretch}");
            }
        }
    }

    let req = request([0.5, -0.2, 0.15], [0.5, 0.2, 0.15]);
    for (speed, accel, field) in [
        (f64::NAN, 1.0, "max_speed_m_s"),
        (0.0, 1.0, "max_speed_m_s"),
        (0.2, -1.0, "max_accel_m_s2"),
        (0.2, f64::NAN, "max_accel_m_s2"),
    ] {
        let options = SceneOptions {
            joint_timed_tcp_limits: Some(TcpLimits {
                max_speed_m_s: speed,
                max_accel_m_s2: accel,
            }),
            ..SceneOptions::default()
        };
        match plan_in_scene(&policy, &req, &wall(), &options) {
            Err(e @ ScenePlanError::Plan(PlanError::InvalidRequest(_))) => {
                assert!(e.is_bad_input());
                assert!(e.to_string().contains(field), "{e}");
            }
            other => panic!("{speed} {accel}: {:?}", other.map(|p| p.planner)),
        }
    }
}
