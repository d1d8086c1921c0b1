//! Scene families and the obstacle-aware reach task (issue 13).

use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, CollisionOptions, Obstacle, Scene, Shape};
use m2acd_sim::families::TEST_SEED_OFFSET;
use m2acd_sim::observation::{observation_names, OBSTACLE_DIM, OBSTACLE_OFFSET, OBS_DIM};
use m2acd_sim::{
    task_scene, ControlMode, Family, Problem, ProblemGenerator, ReachTask, TaskConfig,
};
use nalgebra::{Isometry3, Point3};

const PER_FAMILY: u64 = 8;

fn problems() -> Vec<Problem> {
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let mut out = Vec::new();
    for family in Family::ALL {
        for seed in 0..PER_FAMILY {
            out.push(gen.generate(family, seed).unwrap());
        }
    }
    out
}

/// The straight-line scripted policy: `Δ / max(‖Δ‖∞, max_step)`, so the TCP moves along the
/// segment to the target (per-axis clipping would bend the path).
fn straight(task: &ReachTask) -> [f32; 3] {
    let o = task.observation();
    let d = [o[20], o[21], o[22]];
    let step = task.config().max_step_m as f32;
    let inf = d.iter().fold(step, |m, v| m.max(v.abs()));
    d.map(|v| v / inf)
}

#[test]
fn generators_are_deterministic_and_split_by_seed() {
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    for family in Family::ALL {
        let a = gen.generate(family, 5).unwrap();
        let b = gen.generate(family, 5).unwrap();
        assert_eq!(a, b, "{}", family.name());
        assert_eq!(a.to_json().to_string(), b.to_json().to_string());
        let c = gen.generate(family, 6).unwrap();
        assert_ne!(a.start_m, c.start_m, "{}", family.name());
        assert!(!a.is_test());
        assert!(gen.generate(family, TEST_SEED_OFFSET).unwrap().is_test());
    }
}

#[test]
fn generated_starts_and_targets_are_reachable_tool_down_and_free() {
    let robot = Robot::scr3();
    let tool_down = robot
        .fk(&m2acd_sim::task::home_q_rad(&robot))
        .unwrap()
        .rotation;
    let options = CollisionOptions {
        support_exempt_links: Some(vec!["base_link".into(), "link1".into()]),
        ..CollisionOptions::default()
    };
    for p in problems() {
        // An independent model: the table and the problem's obstacles, built from scratch.
        let mut scene = task_scene(&[]);
        scene.obstacles.extend(p.scene.obstacles.iter().cloned());
        assert!(!p.scene.obstacles.is_empty());
        let model = CollisionModel::new(&robot, &scene, &options).unwrap();
        let mut ws = model.workspace();
        for (q, x) in [(&p.start_q_rad, p.start_m), (&p.target_q_rad, p.target_m)] {
            let tcp = robot.fk(q).unwrap();
            let err = (tcp.translation.vector - nalgebra::Vector3::from(x)).norm();
            assert!(err < 1e-3, "{} {}: IK error {err}", p.family.name(), p.seed);
            assert!(tcp.rotation.angle_to(&tool_down) < 1e-2);
            assert!(robot.within_limits(q));
            assert!(
                model.is_valid(&mut ws, q).unwrap(),
                "{} {}: {:?}",
                p.family.name(),
                p.seed,
                model.contacts(&mut ws, q).unwrap()
            );
            // In front of the robot, above the table.
            let r = x[0].hypot(x[1]);
            assert!((0.3..=0.65).contains(&r) && x[0] >= -1e-9 && (0.05..=0.55).contains(&x[2]));
        }
        // The problem file is a scene our reader takes back.
        let back = Scene::from_json_str(&p.to_json().to_string(), ".").unwrap();
        assert_eq!(back.obstacles.len(), p.scene.obstacles.len());
        if p.family != Family::Clutter {
            assert!(!p.straight_line_free);
        }
    }
}

#[test]
fn the_straight_line_policy_fails_the_blocked_problems() {
    let mut task = ReachTask::new(TaskConfig::obstacles(ControlMode::Kinematic)).unwrap();
    let (mut blocked, mut failed) = (0, 0);
    let (mut free, mut free_solved) = (0, 0);
    for p in problems() {
        task.reset_to_problem(&p).unwrap();
        let success = loop {
            let out = task.step(straight(&task)).unwrap();
            if out.terminated || out.truncated {
                break out.info.success;
            }
        };
        if p.straight_line_free {
            free += 1;
            free_solved += success as usize;
        } else {
            blocked += 1;
            failed += (!success) as usize;
        }
    }
    // The generator's straight-line test and the env's steps (joint speed limit, IK per step)
    // differ a little; nearly every blocked problem must still defeat the straight line.
    assert!(
        failed * 100 >= blocked * 95,
        "{failed} of {blocked} blocked problems failed"
    );
    // And the problems it calls free the straight line solves.
    assert!(
        free_solved * 10 >= free * 8,
        "{free_solved} of {free} free problems solved"
    );
}

#[test]
fn a_contact_in_the_middle_of_a_step_is_caught() {
    // A 2 mm plate halfway along one long step (6 cm); both ends are clear of it.
    let mut cfg = TaskConfig::kinematic();
    cfg.max_step_m = 0.06;
    cfg.max_joint_speed_rad_s = 100.0;
    let mut task = ReachTask::new(cfg.clone()).unwrap();
    task.reset(3).unwrap();
    let tcp = task.tcp_position_m();
    let plate = Obstacle::new(
        "plate",
        Shape::Box {
            half_extents_m: [0.001, 0.05, 0.01],
        },
        Isometry3::translation(tcp[0] + 0.03, tcp[1], tcp[2]),
    )
    .unwrap();
    let scene = Scene::new().with(plate);
    let q0 = task.joint_positions_rad().to_vec();
    let target = [tcp[0] + 0.2, tcp[1], tcp[2]];
    for check_motion in [false, true] {
        cfg.check_motion = check_motion;
        let mut t = ReachTask::new(cfg.clone()).unwrap();
        t.set_scene(&scene).unwrap();
        t.reset_to(&q0, target).unwrap();
        assert!(!t.contacts().any(), "the start is free");
        let out = t.step([1.0, 0.0, 0.0]).unwrap();
        let end = t.tcp_position_m();
        assert!(end[0] > tcp[0] + 0.059, "the step went through: {end:?}");
        assert!(!out.info.contacts.any(), "the end is free");
        assert_eq!(out.info.swept_collision, check_motion);
        assert_eq!(out.info.collided, check_motion);
    }
}

#[test]
fn the_obstacle_encoding_matches_the_scene_at_the_control_points() {
    let robot = Robot::scr3();
    let mut task = ReachTask::new(TaskConfig::obstacles(ControlMode::Kinematic)).unwrap();
    assert_eq!(task.observation_dim(), OBS_DIM + OBSTACLE_DIM);
    assert_eq!(observation_names(true).len(), task.observation_dim());
    let range = task.config().obstacle_range_m;
    let children = robot.joint_child_links();
    let mut checked = 0;
    for seed in 0..20 {
        task.reset(seed).unwrap();
        for k in 0..5 {
            if k > 0 {
                let out = task.step(straight(&task)).unwrap();
                if out.terminated || out.truncated {
                    break;
                }
            }
            let scene = task.scene().clone();
            let poses = robot.link_poses(task.joint_positions_rad()).unwrap();
            let elbow = poses[children[3]].translation.vector;
            let wrist = poses[children[5]].translation.vector;
            let points = [
                nalgebra::Vector3::from(task.tcp_position_m()),
                wrist,
                (wrist + elbow) / 2.0,
                elbow,
            ];
            let o = task.observation();
            for (i, p) in points.iter().enumerate() {
                // Brute force: the least signed distance over the obstacles, each by its
                // own closed form in its own frame.
                let d = scene
                    .obstacles
                    .iter()
                    .map(|ob| {
                        let local = ob.pose.inverse() * Point3::from(*p);
                        ob.shape.signed_distance(&local).unwrap()
                    })
                    .fold(f64::INFINITY, f64::min);
                let base = OBSTACLE_OFFSET + 4 * i;
                let v = [o[base], o[base + 1], o[base + 2]].map(f64::from);
                let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                let clear = f64::from(o[base + 3]);
                assert!(
                    (clear - d.clamp(-range, range)).abs() < 1e-5,
                    "{clear} vs {d}"
                );
                if d.abs() < range {
                    assert!((len - d.abs()).abs() < 1e-5, "{len} vs {d}");
                } else {
                    assert!((len - range).abs() < 1e-5);
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 200);
}

#[test]
fn obstacle_episodes_are_reproducible_from_their_seed() {
    let mut a = ReachTask::new(TaskConfig::obstacles(ControlMode::Kinematic)).unwrap();
    let mut b = ReachTask::new(TaskConfig::obstacles(ControlMode::Kinematic)).unwrap();
    for seed in [0u64, 1, 17] {
        let oa = a.reset(seed).unwrap().to_vec();
        // b runs another episode first: nothing may carry over.
        b.reset(seed + 1000).unwrap();
        b.step([0.3, 0.1, -0.2]).unwrap();
        let ob = b.reset(seed).unwrap().to_vec();
        assert_eq!(oa, ob);
        assert_eq!(a.problem(), b.problem());
        assert!(a.problem().is_some_and(|p| !p.is_test()));
        let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
        cfg.scene_split = m2acd_sim::SceneSplit::Test;
        let mut t = ReachTask::new(cfg).unwrap();
        t.reset(seed).unwrap();
        assert!(t.problem().is_some_and(|p| p.is_test()));
        for _ in 0..10 {
            let sa = a.step(straight(&a)).unwrap();
            let sb = b.step(straight(&b)).unwrap();
            assert_eq!(a.observation(), b.observation());
            assert_eq!(sa.reward, sb.reward);
            if sa.terminated || sa.truncated {
                break;
            }
        }
    }
}

#[test]
fn unknown_families_are_config_errors() {
    let mut cfg = TaskConfig::kinematic();
    cfg.scene_families = vec!["kitchen".into()];
    let err = ReachTask::new(cfg).err().unwrap().to_string();
    assert!(err.contains("kitchen"), "{err}");
    let mut cfg = TaskConfig::kinematic();
    cfg.obstacle_range_m = 0.0;
    assert!(ReachTask::new(cfg).is_err());
}

#[test]
fn safe_steps_of_the_scr3_among_family_obstacles_are_free_all_the_way() {
    // The SCR3's links are cylinders: its pairs with boxes and cylinders have no closed form,
    // and conservative advancement must not rest on parry's (sometimes long) distances.
    // Configurations near the problems' starts and targets, dense grid along each safe step.
    let gen = ProblemGenerator::new(&TaskConfig::kinematic()).unwrap();
    let robot = Robot::scr3();
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    let mut rng_state = 0x9e3779b97f4a7c15u64;
    let mut uniform = move || {
        rng_state ^= rng_state << 13;
        rng_state ^= rng_state >> 7;
        rng_state ^= rng_state << 17;
        (rng_state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tested = 0;
    for family in [Family::Cage, Family::Wall, Family::Clutter, Family::Shelf] {
        for seed in 0..6 {
            let p = gen.generate(family, TEST_SEED_OFFSET + seed).unwrap();
            let model = gen.model_with(&p.scene).unwrap();
            let mut ws = model.workspace();
            for base in [&p.start_q_rad, &p.target_q_rad] {
                for _ in 0..15 {
                    let q: Vec<f64> = (0..7)
                        .map(|i| (base[i] + 0.3 * (uniform() - 0.5)).clamp(lo[i], hi[i]))
                        .collect();
                    let dq: Vec<f64> = (0..7).map(|_| 2.0 * uniform() - 1.0).collect();
                    let t = model.safe_step(&mut ws, &q, &dq).unwrap();
                    if !model.is_valid(&mut ws, &q).unwrap() || t < 1e-4 {
                        continue;
                    }
                    tested += 1;
                    let t_max = t.min(1.0);
                    for k in 0..=400 {
                        let s = t_max * k as f64 / 400.0;
                        let qs: Vec<f64> = q.iter().zip(&dq).map(|(a, d)| a + d * s).collect();
                        if !robot.within_limits(&qs) {
                            break;
                        }
                        assert!(
                            model.is_valid(&mut ws, &qs).unwrap(),
                            "{} {seed}: q + {s}·dq collides within the safe step {t}",
                            family.name()
                        );
                    }
                }
            }
        }
    }
    assert!(tested > 300, "{tested} steps tested");
}

/// A configuration of the held-out cage problem 13 (sample 63 of its RRT-Connect trajectory,
/// 2026-12-20) where parry's GJK reported distance 0 for the flange's cylinder and bar 9 while
/// the pair is free: `min_distance` said 0 (and the planner's `min_clearance_m` with it) while
/// `is_valid` said free. The closed-form lower bound now overrules parry's false contact.
#[test]
fn a_false_parry_contact_does_not_make_min_distance_zero() {
    let gen = ProblemGenerator::new(&TaskConfig::obstacles(ControlMode::Kinematic)).unwrap();
    let p = gen.generate(Family::Cage, TEST_SEED_OFFSET + 13).unwrap();
    let model =
        CollisionModel::new(&Robot::scr3(), &p.scene, &CollisionOptions::default()).unwrap();
    let mut ws = model.workspace();
    let q = [
        -0.14156964176705644,
        0.35607245892067796,
        -0.5511986895085283,
        1.2834634890439116,
        0.08051780979208582,
        1.1233946609683683,
        -0.3337809205210936,
    ];
    assert!(model.is_valid(&mut ws, &q).unwrap());
    let d = model.min_distance(&mut ws, &q).unwrap();
    assert!(d.distance_m > 1e-4, "{d}");
}
