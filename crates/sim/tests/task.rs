//! Reach-task behaviour: sampling, stepping, termination, bad input, determinism.

use m2acd_sim::{
    observation::{DELTA_OFFSET, PREV_ACTION_OFFSET},
    Aabb, ControlMode, ReachTask, Sector, SimError, TaskConfig, OBS_DIM,
};

/// A straight-line "oracle" policy: full steps along target − TCP, scaled down near the target.
fn oracle(task: &ReachTask) -> [f32; 3] {
    let o = task.observation();
    let d = [o[DELTA_OFFSET], o[DELTA_OFFSET + 1], o[DELTA_OFFSET + 2]];
    let step = task.config().max_step_m as f32;
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-9);
    let s = (n / step).min(1.0) / n * 1.0;
    d.map(|v| v * s)
}

fn fnv1a(bytes: impl IntoIterator<Item = u8>, mut h: u64) -> u64 {
    for b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fn run_hash(mode: ControlMode, seed: u64, steps: usize) -> u64 {
    let mut task = ReachTask::new(TaskConfig {
        mode,
        ..TaskConfig::default()
    })
    .unwrap();
    let mut h = 0xcbf29ce484222325;
    let obs = task.reset(seed).unwrap().to_vec();
    h = fnv1a(obs.iter().flat_map(|v| v.to_le_bytes()), h);
    let mut rng = 0x9e3779b97f4a7c15u64;
    for _ in 0..steps {
        let mut a = [0f32; 3];
        for v in &mut a {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            *v = (rng >> 40) as f32 / (1u64 << 23) as f32 - 1.0;
        }
        let out = task.step(a).unwrap();
        h = fnv1a(task.observation().iter().flat_map(|v| v.to_le_bytes()), h);
        h = fnv1a(out.reward.to_le_bytes(), h);
        if out.terminated || out.truncated {
            let obs = task.reset_next().unwrap().to_vec();
            h = fnv1a(obs.iter().flat_map(|v| v.to_le_bytes()), h);
        }
    }
    h
}

#[test]
fn sampled_episodes_are_valid() {
    let cfg = TaskConfig::kinematic();
    let mut task = ReachTask::new(cfg.clone()).unwrap();
    for seed in 0..30 {
        task.reset(seed).unwrap();
        let tcp = task.tcp_position_m();
        let target = task.target_m();
        assert!(
            cfg.sampling_region.contains(tcp),
            "seed {seed}: start {tcp:?}"
        );
        assert!(
            cfg.sampling_region.contains(target),
            "seed {seed}: target {target:?}"
        );
        assert!(target[2] > 0.0);
        let d = task.distance_m();
        assert!(
            d >= cfg.min_target_distance_m - 1e-9 && d <= cfg.max_target_distance_m + 1e-9,
            "seed {seed}: distance {d}"
        );
        // tool pointing down: tcp z axis along −z of the base
        let z = task.tcp_pose().rotation * nalgebra::Vector3::z();
        assert!(z.z < -0.999, "seed {seed}: tool axis {z:?}");
        assert!(!task.contacts().any());
        assert_eq!(task.observation().len(), OBS_DIM);
    }
}

/// With a `sampling_sector`, starts and targets come from the whole sector: both sides of the
/// robot, distances beyond the box's 0.4 m, every pose tool-down, reached and collision-free.
#[test]
fn sector_episodes_cover_the_front_of_the_robot() {
    let cfg = TaskConfig {
        sampling_sector: Some(Sector::FRONT),
        max_target_distance_m: 2.0,
        ..TaskConfig::kinematic()
    };
    let s = Sector::FRONT;
    // 1e-6 m: the sampling IK's acceptance tolerance is far below it.
    let inside = |p: [f64; 3]| {
        let r = p[0].hypot(p[1]);
        let a = p[1].atan2(p[0]);
        r > s.min_radius_m - 1e-6
            && r < s.max_radius_m + 1e-6
            && a.abs() < s.max_azimuth_rad + 1e-5
            && p[2] > s.min_z_m - 1e-6
            && p[2] < s.max_z_m + 1e-6
    };
    let mut task = ReachTask::new(cfg).unwrap();
    let (mut left, mut right, mut far) = (0, 0, 0);
    for seed in 0..60 {
        task.reset(seed).unwrap();
        let tcp = task.tcp_position_m();
        let target = task.target_m();
        assert!(inside(tcp), "seed {seed}: start {tcp:?}");
        assert!(inside(target), "seed {seed}: target {target:?}");
        let z = task.tcp_pose().rotation * nalgebra::Vector3::z();
        assert!(z.z < -0.999, "seed {seed}: tool axis {z:?}");
        assert!(!task.contacts().any(), "seed {seed}");
        left += (tcp[1].atan2(tcp[0]) > 1.0) as u32;
        right += (target[1].atan2(target[0]) < -1.0) as u32;
        far += (task.distance_m() > 0.6) as u32;
    }
    // Uniform azimuth: P(a > 1 rad) = 0.18 each; P(d > 0.6 m) ≈ 0.3. Binomial(60, ·) ≥ 3
    // fails with probability < 1e-3 for each.
    assert!(left >= 3 && right >= 3 && far >= 3, "{left} {right} {far}");
    // The sector replaces the box: a box that holds none of these starts changes nothing.
    let mut other = ReachTask::new(TaskConfig {
        sampling_sector: Some(Sector::FRONT),
        max_target_distance_m: 2.0,
        sampling_region: Aabb {
            min_m: [0.3, -0.1, 0.3],
            max_m: [0.4, 0.0, 0.4],
        },
        ..TaskConfig::kinematic()
    })
    .unwrap();
    task.reset(7).unwrap();
    other.reset(7).unwrap();
    assert_eq!(task.observation(), other.observation());
}

#[test]
fn bad_sectors_are_refused() {
    let with = |s: Sector| TaskConfig {
        sampling_sector: Some(s),
        ..TaskConfig::kinematic()
    };
    let f = Sector::FRONT;
    for (what, bad) in [
        (
            "radius order",
            Sector {
                min_radius_m: 0.7,
                ..f
            },
        ),
        (
            "azimuth beyond pi",
            Sector {
                max_azimuth_rad: 3.5,
                ..f
            },
        ),
        (
            "NaN",
            Sector {
                min_z_m: f64::NAN,
                ..f
            },
        ),
        (
            "outside the workspace",
            Sector {
                max_radius_m: 1.0,
                ..f
            },
        ),
    ] {
        match ReachTask::new(with(bad)) {
            Err(SimError::InvalidConfig(m)) => {
                assert!(m.contains("sampling_sector"), "{what}: {m}")
            }
            other => panic!("{what}: {:?}", other.map(|_| ())),
        }
    }
}

/// The bounding box against a dense sampling of the sector's boundary.
#[test]
fn sector_bounding_box_is_the_tightest_box() {
    for s in [
        Sector::FRONT,
        Sector {
            min_azimuth_rad: 0.3,
            max_azimuth_rad: 2.9,
            ..Sector::FRONT
        },
        Sector {
            min_radius_m: 0.0,
            min_azimuth_rad: -3.0,
            max_azimuth_rad: -0.2,
            ..Sector::FRONT
        },
    ] {
        let b = s.bounding_box();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for i in 0..=20_000 {
            let a =
                s.min_azimuth_rad + (s.max_azimuth_rad - s.min_azimuth_rad) * i as f64 / 20_000.0;
            for r in [s.min_radius_m, s.max_radius_m] {
                let p = Sector::point(r, a, 0.0);
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        for k in 0..2 {
            assert!((b.min_m[k] - lo[k]).abs() < 1e-6, "{s:?}: {b:?} vs {lo:?}");
            assert!((b.max_m[k] - hi[k]).abs() < 1e-6, "{s:?}: {b:?} vs {hi:?}");
        }
        // Just inside and just outside a corner (atan2 may round the corner itself out).
        let a = s.max_azimuth_rad - 1e-9;
        assert!(s.contains(Sector::point(s.max_radius_m - 1e-9, a, s.min_z_m)));
        assert!(!s.contains(Sector::point(s.max_radius_m + 1e-6, a, s.min_z_m)));
        assert!(!s.contains(Sector::point(s.max_radius_m - 1e-9, a + 1e-6, s.min_z_m)));
    }
}

#[test]
fn oracle_reaches_sampled_targets_in_both_modes() {
    for mode in [ControlMode::Kinematic, ControlMode::Dynamic] {
        let mut task = ReachTask::new(TaskConfig {
            mode,
            ..TaskConfig::default()
        })
        .unwrap();
        let mut successes = 0;
        let episodes = if mode == ControlMode::Kinematic {
            20
        } else {
            8
        };
        for seed in 0..episodes {
            task.reset(100 + seed).unwrap();
            let mut ret = 0.0;
            loop {
                let out = task.step(oracle(&task)).unwrap();
                ret += out.reward;
                assert!(task.observation().iter().all(|v| v.is_finite()));
                if out.terminated || out.truncated {
                    if out.info.success {
                        successes += 1;
                        assert!(out.terminated && !out.truncated);
                        assert!(ret > 1.0, "return {ret}");
                    }
                    break;
                }
            }
        }
        assert!(
            successes >= episodes * 9 / 10,
            "{mode:?}: {successes}/{episodes}"
        );
    }
}

#[test]
fn idle_policy_times_out_with_penalty() {
    let mut task = ReachTask::new(TaskConfig::kinematic()).unwrap();
    task.reset(7).unwrap();
    for k in 1..=100 {
        let out = task.step([0.0; 3]).unwrap();
        if k < 100 {
            assert!(!out.truncated && !out.terminated);
            assert_eq!(out.reward, 0.0);
        } else {
            assert!(out.truncated && !out.terminated);
            assert_eq!(out.reward, -0.5);
        }
    }
}

#[test]
fn leaving_the_workspace_terminates_with_max_penalty() {
    let mut cfg = TaskConfig::kinematic();
    cfg.workspace.max_m[2] = 0.52;
    cfg.sampling_region.max_m[2] = 0.45;
    let mut task = ReachTask::new(cfg.clone()).unwrap();
    task.reset(3).unwrap();
    let mut ended = None;
    let mut prev_d = f64::NAN;
    for _ in 0..100 {
        let out = task.step([0.0, 0.0, 1.0]).unwrap();
        if out.terminated {
            ended = Some((prev_d, out));
            break;
        }
        prev_d = out.info.distance_m;
    }
    let (prev_d, out) = ended.expect("climbing must leave the workspace");
    assert!(out.info.left_workspace);
    // the potential difference of the step (Φ from the reward config) plus the −1 penalty
    let shaping = cfg.reward.potential(prev_d) - cfg.reward.potential(out.info.distance_m);
    assert!(
        (out.info.reward.shaping - shaping).abs() < 1e-9,
        "{:?}",
        out.info.reward
    );
    assert!(
        (f64::from(out.reward) - (shaping - 1.0)).abs() < 1e-5,
        "{}",
        out.reward
    );
    assert!(out.info.reward.terminal == -1.0);
}

#[test]
fn bad_input_is_an_error_and_clipping_is_applied() {
    let mut task = ReachTask::new(TaskConfig::kinematic()).unwrap();
    let before = task.reset(1).unwrap().to_vec();
    let e = task.step([f32::NAN, 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, SimError::NonFiniteAction { index: 0, .. }));
    assert!(matches!(
        task.step([0.0, f32::INFINITY, 0.0]),
        Err(SimError::NonFiniteAction { index: 1, .. })
    ));
    assert_eq!(task.observation(), &before[..], "nothing stepped");
    task.step([5.0, -5.0, 0.0]).unwrap();
    assert_eq!(
        &task.observation()[PREV_ACTION_OFFSET..PREV_ACTION_OFFSET + 3],
        &[1.0, -1.0, 0.0]
    );
    // invalid configs and reset_to inputs
    assert!(ReachTask::new(TaskConfig {
        max_steps: 0,
        ..TaskConfig::default()
    })
    .is_err());
    assert!(task.reset_to(&[0.0; 6], [0.5, 0.0, 0.2]).is_err());
    assert!(task
        .reset_to(&[0.0, 0.5, 0.0, 1.6, 0.0, 1.0, 0.0], [f64::NAN, 0.0, 0.2])
        .is_err());
    // The message names the box by its ranges, not as a Rust struct.
    let ws = task.config().workspace;
    match task.reset_to(&[0.0, 0.5, 0.0, 1.6, 0.0, 1.0, 0.0], [5.0, 0.0, 0.2]) {
        Err(SimError::InvalidEpisode(m)) => {
            let want = format!(
                "target [5.0, 0.0, 0.2] m outside the workspace (x ∈ [{}, {}], y ∈ [{}, {}], z ∈ [{}, {}] m)",
                ws.min_m[0], ws.max_m[0], ws.min_m[1], ws.max_m[1], ws.min_m[2], ws.max_m[2]
            );
            assert_eq!(m, want);
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    assert!(task
        .reset_to(&[9.0, 0.5, 0.0, 1.6, 0.0, 1.0, 0.0], [0.5, 0.0, 0.2])
        .is_err());
}

#[test]
fn fig10_task_via_reset_to() {
    use m2acd_kinematics::InverseKinematicsSolver;
    let robot = m2acd_kinematics::Robot::scr3();
    let home = [0.0, 0.5, 0.0, 1.6, 0.0, std::f64::consts::PI - 2.1, 0.0];
    let down = robot.fk(&home).unwrap().rotation;
    let start = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.544768059, 0.022876087, 0.47057345),
        down,
    );
    let q = m2acd_kinematics::Scr3Decoupled::default()
        .solve(&robot, &start, &home)
        .unwrap()
        .q;
    let mut task = ReachTask::new(TaskConfig::kinematic()).unwrap();
    task.reset_to(&q, [0.646975827, 0.026603052, 0.04075532])
        .unwrap();
    assert!(
        (task.distance_m() - 0.442).abs() < 0.01,
        "{}",
        task.distance_m()
    );
    // The same start with a ball around its TCP is refused, naming the pair (it was taken,
    // and the first step ended in a collision); so is a target inside a crate.
    use m2acd_scene::{Obstacle, Scene, Shape};
    for (name, shape, at, needles) in [
        (
            "ball",
            Shape::Sphere { radius_m: 0.05 },
            [0.544768059, 0.022876087, 0.47057345],
            &["the start is in collision", "`ball`"][..],
        ),
        (
            "crate",
            Shape::Box {
                half_extents_m: [0.03, 0.03, 0.03],
            },
            [0.646975827, 0.026603052, 0.05],
            &["is inside obstacle `crate`"][..],
        ),
    ] {
        let pose = nalgebra::Isometry3::translation(at[0], at[1], at[2]);
        task.set_scene(&Scene::new().with(Obstacle::new(name, shape, pose).unwrap()))
            .unwrap();
        let e = task
            .reset_to(&q, [0.646975827, 0.026603052, 0.04075532])
            .unwrap_err()
            .to_string();
        assert!(needles.iter().all(|n| e.contains(n)), "{e}");
    }
    task.set_scene(&m2acd_scene::Scene::new()).unwrap();
    let mut success = false;
    for _ in 0..100 {
        let out = task.step(oracle(&task)).unwrap();
        if out.terminated {
            success = out.info.success;
            break;
        }
    }
    assert!(
        success,
        "Fig. 10 target not reached, distance {}",
        task.distance_m()
    );
}

#[test]
fn same_seed_same_actions_bit_identical() {
    for mode in [ControlMode::Kinematic, ControlMode::Dynamic] {
        let a = run_hash(mode, 42, 150);
        let b = run_hash(mode, 42, 150);
        assert_eq!(a, b, "{mode:?}");
        assert_ne!(a, run_hash(mode, 43, 150), "{mode:?}: seeds must matter");
    }
}

/// Golden hashes pin the trajectories across runs and processes (enhanced-determinism).
/// Regenerate with `GOLDEN_PRINT=1 cargo test -p m2acd-sim golden -- --nocapture` after an
/// intended change of the simulation.
#[test]
fn golden_hashes() {
    let k = run_hash(ControlMode::Kinematic, 2024, 200);
    let d = run_hash(ControlMode::Dynamic, 2024, 120);
    if std::env::var_os("GOLDEN_PRINT").is_some() {
        println!("kinematic {k:#018x} dynamic {d:#018x}");
    }
    assert_eq!(k, GOLDEN_KINEMATIC, "kinematic {k:#018x}");
    assert_eq!(d, GOLDEN_DYNAMIC, "dynamic {d:#018x}");
}

const GOLDEN_KINEMATIC: u64 = 0xee8eadd16244493f;
const GOLDEN_DYNAMIC: u64 = 0x18c44ea4019afbd4;

/// Driving the arm straight down in `Dynamic` mode hits the table: rapier reports the contact,
/// the step pays `collision_penalty` (and the workspace is *not* what stopped it: its floor is
/// moved below the table top, else the default 4 cm floor ends the episode first, which is how
/// the test this replaces passed), and the next episodes start contact-free and identical to a
/// fresh task's.
#[test]
fn table_contact_is_reported_penalised_and_forgotten() {
    let mut cfg = TaskConfig::default();
    cfg.workspace.min_m[2] = -0.2;
    let mut task = ReachTask::new(cfg.clone()).unwrap();
    task.reset(9).unwrap();
    let mut hit = None;
    for _ in 0..100 {
        let out = task.step([0.0, 0.0, -1.0]).unwrap();
        assert!(
            !out.info.left_workspace,
            "left the workspace before touching the table"
        );
        if out.info.collided {
            hit = Some(out);
            break;
        }
        if out.terminated || out.truncated {
            break;
        }
    }
    let hit = hit.expect("driving down never touched the table");
    assert!(hit.info.contacts.table, "{:?}", hit.info.contacts);
    assert_eq!(hit.info.reward.collision, cfg.reward.collision_penalty);
    let expected =
        hit.info.reward.shaping + hit.info.reward.terminal + cfg.reward.collision_penalty;
    assert!(
        (f64::from(hit.reward) - expected).abs() < 1e-6,
        "{:?}",
        hit.info.reward
    );
    for seed in 0..5 {
        let obs = task.reset(seed).unwrap().to_vec();
        assert!(!task.contacts().any());
        let fresh = ReachTask::new(cfg.clone())
            .unwrap()
            .reset(seed)
            .unwrap()
            .to_vec();
        assert_eq!(
            obs, fresh,
            "seed {seed}: reset depends on the collision episode"
        );
    }
}

/// `reset(seed)` gives the same episode whatever ran before it on the same task (in `Dynamic`
/// mode each episode gets a fresh rapier world; a teleported one kept the previous episode's
/// solver state and drifted by ~3e-5 on the first steps).
#[test]
fn dynamic_reset_does_not_depend_on_earlier_episodes() {
    let rollout = |task: &mut ReachTask| -> Vec<f32> {
        let mut out = task.reset(123).unwrap().to_vec();
        for k in 0..30 {
            let a = [(k as f32 * 0.37).sin(), (k as f32 * 0.11).cos(), -0.5];
            let s = task.step(a).unwrap();
            out.extend_from_slice(task.observation());
            if s.terminated || s.truncated {
                break;
            }
        }
        out
    };
    let mut fresh = ReachTask::new(TaskConfig::default()).unwrap();
    let reference = rollout(&mut fresh);
    let mut used = ReachTask::new(TaskConfig::default()).unwrap();
    for seed in 0..5 {
        used.reset(1000 + seed).unwrap();
        for k in 0..(10 + 7 * seed as usize) {
            let s = used.step([1.0, -(k as f32 * 0.3).sin(), 0.2]).unwrap();
            if s.terminated || s.truncated {
                break;
            }
        }
        assert_eq!(rollout(&mut used), reference, "after history {seed}");
    }
}
