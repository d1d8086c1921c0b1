//! Motion planning among obstacles on MotionBenchMaker problems (the spherized Panda), and the
//! planner's contracts: determinism, bad input, collision-free output re-checked densely.

use std::path::PathBuf;

use m2acd_kinematics::Robot;
use m2acd_planner::motion::{self, Goal, MotionError, MotionOptions, MotionRequest};
use m2acd_scene::{CollisionModel, CollisionOptions, MotionPlanRequest, Scene};

fn mbm() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm")
}

fn panda() -> (Robot, CollisionOptions) {
    let urdf = std::fs::read_to_string(mbm().join("robot/panda_spherized.urdf")).unwrap();
    let srdf = std::fs::read_to_string(mbm().join("robot/panda.srdf")).unwrap();
    let robot = Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap();
    (robot, CollisionOptions::default().with_srdf(&srdf).unwrap())
}

fn problem(family: &str, k: usize) -> (CollisionModel, MotionRequest) {
    let (robot, options) = panda();
    let dir = mbm().join("problems").join(format!("{family}_panda"));
    let scene = Scene::from_file(dir.join(format!("scene{k:04}.yaml"))).unwrap();
    let req = MotionPlanRequest::from_file(dir.join(format!("request{k:04}.yaml"))).unwrap();
    let joints = robot.joint_names().to_vec();
    let request = MotionRequest {
        start_rad: req.start_for(&joints).unwrap(),
        goal: Goal::Joints(req.goal_for(&joints).unwrap()),
    };
    (
        CollisionModel::new(&robot, &scene, &options).unwrap(),
        request,
    )
}

/// Independent re-check: every segment sampled so that no joint moves more than `step_rad`
/// between two samples, each sample tested on its own.
fn dense_free(model: &CollisionModel, path: &[Vec<f64>], step_rad: f64) -> bool {
    let mut ws = model.workspace();
    for w in path.windows(2) {
        let max = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let n = ((max / step_rad).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let q: Vec<f64> = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| a + (b - a) * t)
                .collect();
            if !model.is_valid(&mut ws, &q).unwrap() {
                return false;
            }
        }
    }
    true
}

#[test]
fn mbm_problems_are_solved_and_every_path_is_free_when_rechecked() {
    let families = [
        "table_pick",
        "table_under_pick",
        "box",
        "bookshelf_small",
        "bookshelf_tall",
        "bookshelf_thin",
        "cage",
    ];
    let options = MotionOptions {
        budget: motion::Budget {
            time_limit_s: 10.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut rejected = 0;
    for family in families {
        for k in 1..=3 {
            let (model, request) = problem(family, k);
            let plan = motion::motion_plan(&model, &request, &options)
                .unwrap_or_else(|e| panic!("{family} {k}: {e}"));
            rejected += plan.stats.rejected_edges;
            // The lazy search certifies the path it returns, edge by edge.
            assert!(
                dense_free(&model, &plan.raw_path_rad, 0.005),
                "{family} {k}: the search's path collides when re-checked at 0.005 rad"
            );
            let Goal::Joints(goal) = &request.goal else {
                unreachable!()
            };
            assert_eq!(&plan.path_rad[0], &request.start_rad);
            assert_eq!(plan.path_rad.last().unwrap(), goal);
            assert!(
                dense_free(&model, &plan.path_rad, 0.005),
                "{family} {k}: the returned path collides when re-checked at 0.005 rad"
            );
            assert!(plan.min_clearance_m.unwrap() > 0.0, "{family} {k}");
            // The straight line collides on these problems (the README of the data), so the
            // search must have run, and simplification must not lengthen the path.
            assert!(
                plan.path_length_rad() <= motion::path_length_rad(&plan.raw_path_rad) + 1e-9,
                "{family} {k}"
            );
        }
    }
    // Some candidate paths passed the coarse tests and failed certification (an edge grazing
    // a shelf board between two tested configurations), so the cut was exercised above.
    assert!(
        rejected > 0,
        "no edge was rejected: the lazy path was not exercised"
    );
}

#[test]
fn the_same_seed_gives_the_same_path_bit_for_bit_and_another_seed_another() {
    let (model, request) = problem("bookshelf_small", 2);
    let options = MotionOptions::default();
    let a = motion::motion_plan(&model, &request, &options).unwrap();
    let b = motion::motion_plan(&model, &request, &options).unwrap();
    assert_eq!(a.planner, "rrt-connect");
    let bits = |p: &[Vec<f64>]| -> Vec<u64> { p.iter().flatten().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&a.raw_path_rad), bits(&b.raw_path_rad));
    assert_eq!(bits(&a.path_rad), bits(&b.path_rad));
    let c = motion::motion_plan(&model, &request, &MotionOptions { seed: 7, ..options }).unwrap();
    assert_ne!(bits(&a.raw_path_rad), bits(&c.raw_path_rad));
}

#[test]
fn bad_requests_are_typed_errors() {
    let (model, request) = problem("box", 1);
    let opts = MotionOptions::default();
    let mut r = request.clone();
    r.start_rad.pop();
    assert!(matches!(
        motion::motion_plan(&model, &r, &opts),
        Err(MotionError::InvalidInput(_))
    ));
    let mut r = request.clone();
    r.start_rad[3] = f64::NAN;
    assert!(matches!(
        motion::motion_plan(&model, &r, &opts),
        Err(MotionError::InvalidInput(_))
    ));
    let mut r = request.clone();
    r.start_rad[0] = 5.0;
    match motion::motion_plan(&model, &r, &opts) {
        Err(MotionError::OutOfLimits { joint, .. }) => assert_eq!(joint, "panda_joint1"),
        other => panic!("{other:?}"),
    }
    let bad = MotionOptions {
        budget: motion::Budget {
            time_limit_s: 0.0,
            ..Default::default()
        },
        ..opts
    };
    assert!(matches!(
        motion::motion_plan(&model, &request, &bad),
        Err(MotionError::InvalidInput(_))
    ));
    // An iteration budget of one sample cannot solve a problem whose straight line collides.
    let tiny = MotionOptions {
        budget: motion::Budget {
            max_iterations: 1,
            ..Default::default()
        },
        ..opts
    };
    match motion::motion_plan(&model, &request, &tiny) {
        Err(e @ MotionError::NoPlan { .. }) => assert!(!e.is_bad_input()),
        other => panic!("{other:?}"),
    }
    // A tiny range makes one CONNECT tens of millions of steps long (minutes): the time limit
    // still ends the search, inside CONNECT.
    let crawl = MotionOptions {
        budget: motion::Budget {
            time_limit_s: 0.2,
            ..Default::default()
        },
        planner: motion::RrtConnect {
            range_rad: 1e-7,
            ..Default::default()
        },
        ..opts
    };
    let clock = std::time::Instant::now();
    match motion::motion_plan(&model, &request, &crawl) {
        Err(MotionError::NoPlan { .. }) => {}
        other => panic!("{other:?}"),
    }
    let took = clock.elapsed().as_secs_f64();
    assert!(took < 10.0, "a 0.2 s limit took {took} s");
}

#[test]
fn a_goal_in_collision_names_the_link_and_the_obstacle() {
    // (table_pick 41 of the full set has its goal 3 mm inside `Object3`; the dev subset has no
    // such problem, so one is made: a ball around the goal's flange.)
    let (model, request) = problem("table_pick", 1);
    let Goal::Joints(goal) = &request.goal else {
        unreachable!()
    };
    let mut ws = model.workspace();
    let tip = model.robot().fk(goal).unwrap().translation.vector;
    // A sphere obstacle around the tip: the goal collides with it, the start does not.
    let scene = Scene::from_json_str(&format!(
        r#"{{"obstacles": [{{"type": "sphere", "name": "ball", "radius_m": 0.05, "position_m": [{}, {}, {}]}}]}}"#,
        tip.x, tip.y, tip.z
    ), ".")
    .unwrap();
    let model = model.with_scene(&scene).unwrap();
    assert!(model.is_valid(&mut ws, &request.start_rad).unwrap());
    match motion::motion_plan(&model, &request, &MotionOptions::default()) {
        Err(e @ MotionError::GoalInCollision(_)) => {
            let msg = e.to_string();
            assert!(msg.contains("obstacle `ball`"), "{msg}");
            assert!(msg.contains("panda_"), "{msg}");
            assert!(e.is_bad_input());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_pose_goal_is_reached_by_a_collision_free_ik_solution() {
    let (model, request) = problem("bookshelf_tall", 1);
    let Goal::Joints(goal) = &request.goal else {
        unreachable!()
    };
    let target = model.robot().fk(goal).unwrap();
    let pose_request = MotionRequest {
        start_rad: request.start_rad.clone(),
        goal: Goal::Pose(target),
    };
    let plan = motion::motion_plan(&model, &pose_request, &MotionOptions::default()).unwrap();
    let reached = model.robot().fk(&plan.goal_rad).unwrap();
    assert!((reached.translation.vector - target.translation.vector).norm() < 1e-6);
    assert!(reached.rotation.angle_to(&target.rotation) < 1e-6);
    assert!(dense_free(&model, &plan.path_rad, 0.005));
}

/// The dynamic domain and the tree balance (the defaults) against the plain RRT-Connect
/// (uniform sampling, the trees in strict turns) on the first five cage problems, seeds 0 and
/// 1: every problem solved by both with a path free when re-checked at 0.005 rad, samples
/// dropped by the domain, and less than half of the plain search's collision queries in all
/// (11.8k against 87k and 12.7k against 50k when this was written).
#[test]
fn dynamic_domain_and_balance_solve_the_cage_with_fewer_collision_queries() {
    let plain_planner = motion::RrtConnect {
        dynamic_domain: None,
        balance: false,
        ..Default::default()
    };
    assert!(motion::RrtConnect::default().dynamic_domain.is_some());
    assert!(motion::RrtConnect::default().balance);
    for seed in [0, 1] {
        let (mut queries, mut plain_queries, mut dropped) = (0, 0, 0);
        for k in 1..=5 {
            let (model, request) = problem("cage", k);
            let options = MotionOptions {
                seed,
                budget: motion::Budget {
                    time_limit_s: 100.0,
                    ..Default::default()
                },
                smooth: None,
                shortcut_attempts: 0,
                measure_clearance: false,
                ..Default::default()
            };
            let plan = motion::motion_plan(&model, &request, &options).unwrap();
            let plain = motion::motion_plan(
                &model,
                &request,
                &MotionOptions {
                    planner: plain_planner,
                    ..options
                },
            )
            .unwrap();
            for p in [&plan, &plain] {
                assert!(
                    dense_free(&model, &p.raw_path_rad, 0.005),
                    "cage {k}, seed {seed}"
                );
            }
            assert_eq!(plain.stats.rejected_samples, 0);
            dropped += plan.stats.rejected_samples;
            queries += plan.stats.collision_queries;
            plain_queries += plain.stats.collision_queries;
        }
        assert!(dropped > 0, "seed {seed}: the domain dropped no sample");
        assert!(
            2 * queries < plain_queries,
            "seed {seed}: {queries} queries against the plain search's {plain_queries}"
        );
    }
}

/// The dynamic domain's radius rule: `∞` until the first failure, then the initial radius,
/// shrinking by `1 − α` per failure down to the smallest radius, growing by `1 + α` per success.
#[test]
fn dynamic_domain_radius_follows_the_rule() {
    let dd = motion::rrt_connect::DynamicDomain {
        radius_rad: 4.0,
        min_radius_rad: 3.9,
        alpha: 0.01,
    };
    let mut r = f64::INFINITY;
    dd.update(&mut r, false);
    assert_eq!(
        r,
        f64::INFINITY,
        "a success leaves an unbounded node unbounded"
    );
    dd.update(&mut r, true);
    assert_eq!(r, 4.0);
    dd.update(&mut r, true);
    assert!((r - 3.96).abs() < 1e-12, "{r}");
    for _ in 0..10 {
        dd.update(&mut r, true);
    }
    assert_eq!(r, 3.9, "clamped at the smallest radius");
    dd.update(&mut r, false);
    assert!((r - 3.939).abs() < 1e-12, "{r}");
}

/// A dynamic domain that cannot work is bad input, not a panic or an endless search.
#[test]
fn a_bad_dynamic_domain_is_invalid_input() {
    let (model, request) = problem("cage", 1);
    for dd in [
        (f64::INFINITY, 1.0, 1e-4),
        (4.0, 0.0, 1e-4),
        (1.0, 2.0, 1e-4),
        (4.0, 1.0, 1.0),
        (4.0, 1.0, f64::NAN),
    ] {
        let options = MotionOptions {
            planner: motion::RrtConnect {
                dynamic_domain: Some(motion::rrt_connect::DynamicDomain {
                    radius_rad: dd.0,
                    min_radius_rad: dd.1,
                    alpha: dd.2,
                }),
                ..Default::default()
            },
            ..Default::default()
        };
        match motion::motion_plan(&model, &request, &options) {
            Err(e @ MotionError::InvalidInput(_)) => assert!(e.is_bad_input()),
            other => panic!("{dd:?}: {other:?}"),
        }
    }
}

/// `simplify_path` on a search's raw path is `motion_plan`'s own simplification, bit for bit
/// (same seed); a path with a colliding segment and an empty path are invalid input.
#[test]
fn simplify_path_is_the_planners_simplification_and_refuses_colliding_paths() {
    let (model, request) = problem("bookshelf_small", 2);
    let options = MotionOptions::default();
    let plan = motion::motion_plan(&model, &request, &options).unwrap();
    assert!(plan.raw_path_rad.len() > 2);
    let mut ws = model.workspace();
    let again =
        motion::simplify_path(&model, &mut ws, &plan.raw_path_rad, "given", &options).unwrap();
    assert_eq!(again.planner, "given");
    let bits = |p: &[Vec<f64>]| -> Vec<u64> { p.iter().flatten().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&again.path_rad), bits(&plan.path_rad));
    // The straight line from start to goal collides on this problem (the data's README).
    let Goal::Joints(goal) = &request.goal else {
        unreachable!()
    };
    let straight = vec![request.start_rad.clone(), goal.clone()];
    match motion::simplify_path(&model, &mut ws, &straight, "given", &options) {
        Err(e @ MotionError::InvalidInput(_)) => {
            assert!(e.to_string().contains("segment 0"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        motion::simplify_path(&model, &mut ws, &[], "given", &options),
        Err(MotionError::InvalidInput(_))
    ));
}

/// The validation's fallback: with a coarse motion resolution (3 cm instead of 3 mm), the
/// pieces of checked segments that the shortcuts and the corner rounding keep often graze an
/// obstacle between the configurations their parents' checks visited. Every problem is still
/// solved — the stage before is validated instead (`stages_dropped`) — and every segment of
/// every returned path passes the segment check on its own.
#[test]
fn a_path_the_validation_rejects_falls_back_to_the_stage_before() {
    let (robot, _) = panda();
    let mut dropped = 0;
    let mut plans = 0;
    for (family, k) in [
        ("bookshelf_thin", 5),
        ("bookshelf_tall", 3),
        ("table_pick", 6),
        ("cage", 2),
    ] {
        let (_, request) = problem(family, k);
        let dir = mbm().join("problems").join(format!("{family}_panda"));
        let scene = Scene::from_file(dir.join(format!("scene{k:04}.yaml"))).unwrap();
        let srdf = std::fs::read_to_string(mbm().join("robot/panda.srdf")).unwrap();
        let options = CollisionOptions {
            motion_resolution_m: 0.03,
            ..CollisionOptions::default().with_srdf(&srdf).unwrap()
        };
        let coarse = CollisionModel::new(&robot, &scene, &options).unwrap();
        for seed in 0..6 {
            let plan = motion::motion_plan(
                &coarse,
                &request,
                &MotionOptions {
                    seed,
                    // Every shortening taken: the shortcuts of a few milliradians that the
                    // default minimum gain refuses are the ones whose pieces graze here (with
                    // the default, none of these 24 plans falls back).
                    shortcut_min_gain_rad: 0.0,
                    ..MotionOptions::default()
                },
            )
            .unwrap_or_else(|e| panic!("{family} {k} seed {seed}: {e}"));
            plans += 1;
            dropped += plan.stages_dropped;
            let mut ws = coarse.workspace();
            for w in plan.path_rad.windows(2) {
                assert!(motion::segment_free(&coarse, &mut ws, &w[0], &w[1]).unwrap());
            }
        }
    }
    // 5 of 24 plans when this was written.
    assert!(
        plans == 24 && dropped > 0,
        "no validation fell back: the test does not reach the fallback"
    );
}

/// `MotionOptions::shortcut_min_gain_rad`: a minimum no shortcut can meet takes none (the
/// path of no shortcut attempts, bit for bit); the default leaves fewer waypoints than taking
/// every shortening, on paths as short and as free; a negative or NaN minimum is bad input.
#[test]
fn shortcuts_that_gain_less_than_the_minimum_are_not_taken() {
    let base = MotionOptions {
        budget: motion::Budget {
            time_limit_s: 100.0,
            ..Default::default()
        },
        smooth: None,
        measure_clearance: false,
        ..Default::default()
    };
    assert_eq!(base.shortcut_min_gain_rad, 0.01);
    let (mut waypoints, mut waypoints_any) = (0, 0);
    let (mut length, mut length_any) = (0.0, 0.0);
    for (family, k) in [
        ("bookshelf_small", 1),
        ("bookshelf_tall", 2),
        ("cage", 1),
        ("cage", 2),
        ("table_under_pick", 3),
    ] {
        let (model, request) = problem(family, k);
        let plan = |o: MotionOptions| motion::motion_plan(&model, &request, &o).unwrap();
        let none = plan(MotionOptions {
            shortcut_min_gain_rad: 1e6,
            ..base
        });
        let no_attempts = plan(MotionOptions {
            shortcut_attempts: 0,
            ..base
        });
        assert_eq!(none.path_rad, no_attempts.path_rad, "{family} {k}");
        let default = plan(base);
        let any = plan(MotionOptions {
            shortcut_min_gain_rad: 0.0,
            ..base
        });
        assert_eq!(
            default.raw_path_rad, any.raw_path_rad,
            "{family} {k}: the same search"
        );
        for p in [&default, &any] {
            assert!(dense_free(&model, &p.path_rad, 0.005), "{family} {k}");
        }
        waypoints += default.path_rad.len();
        waypoints_any += any.path_rad.len();
        length += motion::path_length_rad(&default.path_rad);
        length_any += motion::path_length_rad(&any.path_rad);
    }
    assert!(
        waypoints < waypoints_any,
        "{waypoints} waypoints with the minimum gain, {waypoints_any} without"
    );
    assert!(
        length < 1.01 * length_any,
        "{length} rad with the minimum gain, {length_any} without"
    );
    let (model, request) = problem("cage", 1);
    for g in [-0.01, f64::NAN, f64::INFINITY] {
        let bad = MotionOptions {
            shortcut_min_gain_rad: g,
            ..base
        };
        assert!(matches!(
            motion::motion_plan(&model, &request, &bad),
            Err(MotionError::InvalidInput(_))
        ));
    }
}
