//! The reward's optional clearance term (issue 13's ablation): off it changes nothing, on it is
//! `−w · max(0, 1 − c / margin)` with `c` the robot's clearance to the non-table obstacles.

use m2acd_scene::{Closest, CollisionModel, CollisionOptions, Obstacle, Scene, Shape};
use m2acd_sim::{ControlMode, Family, Problem, ReachTask, TaskConfig};
use nalgebra::Isometry3;

#[path = "support/pairs.rs"]
mod pairs;
use pairs::all_link_pairs;

/// The straight-line scripted policy (`Δ / max(‖Δ‖∞, max_step)`), bent by a fixed wobble so
/// that the arm sweeps near the obstacles from several sides.
fn action(task: &ReachTask, k: usize) -> [f32; 3] {
    let o = task.observation();
    let d = [o[20], o[21], o[22]];
    let step = task.config().max_step_m as f32;
    let inf = d.iter().fold(step, |m, v| m.max(v.abs()));
    let w = 0.3 * ((k as f32) * 0.7).sin();
    [d[0] / inf, d[1] / inf + w, d[2] / inf - w].map(|v| v.clamp(-1.0, 1.0))
}

fn problems(task: &ReachTask) -> Vec<Problem> {
    let gen = task.generator();
    [Family::Wall, Family::Cage, Family::Shelf, Family::Clutter]
        .iter()
        .flat_map(|&f| (0..3).map(move |s| gen.generate(f, s).unwrap()))
        .collect()
}

/// Weight 0 (the default) against a config that lacks both clearance fields (as written before
/// the term existed): the same seeded episodes give the same rewards, observations and ends,
/// bit for bit, whatever the margin, and no clearance is measured.
#[test]
fn weight_zero_is_bit_identical_to_a_config_without_the_term() {
    let obst = TaskConfig::obstacles(ControlMode::Kinematic);
    let mut json: serde_json::Value = serde_json::from_str(&obst.to_json()).unwrap();
    let reward = json["reward"].as_object_mut().unwrap();
    assert!(reward.remove("clearance_weight").is_some());
    assert!(reward.remove("clearance_margin_m").is_some());
    let without = TaskConfig::from_json(&json.to_string()).unwrap();
    let mut off = obst.clone();
    off.reward.clearance_weight = 0.0;
    off.reward.clearance_margin_m = 0.3; // irrelevant while the weight is 0
    let mut a = ReachTask::new(without).unwrap();
    let mut b = ReachTask::new(off).unwrap();
    let mut steps = 0;
    for seed in 0..6 {
        let oa = a.reset(seed).unwrap().to_vec();
        let ob = b.reset(seed).unwrap().to_vec();
        assert_eq!(oa, ob);
        for k in 0..200 {
            let act = action(&a, k);
            let (ra, rb) = (a.step(act).unwrap(), b.step(act).unwrap());
            steps += 1;
            assert_eq!(
                ra.reward.to_bits(),
                rb.reward.to_bits(),
                "seed {seed} step {k}"
            );
            assert_eq!(
                ra.info.reward.total.to_bits(),
                rb.info.reward.total.to_bits()
            );
            assert_eq!(ra.info, rb.info);
            assert_eq!(rb.info.clearance_m, None);
            assert_eq!(rb.info.reward.clearance, 0.0);
            assert_eq!(a.observation(), b.observation());
            if ra.terminated || ra.truncated {
                break;
            }
        }
    }
    assert!(steps > 100, "{steps} steps");
}

/// With `w > 0` every step's term is `−w · max(0, 1 − c/m)`, `c` recomputed here by the
/// collision model's own `min_distance` on a model of the scene's obstacles alone (no table)
/// with every robot–robot pair disabled, at the step's end configuration; the rest of the
/// reward, the observation and the motion are those of the same episode with the term off.
#[test]
fn the_term_is_the_clearance_ramp_of_an_independent_distance_query() {
    let (w, m) = (0.25, 0.05);
    let mut cfg_on = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg_on.reward.clearance_weight = w;
    cfg_on.reward.clearance_margin_m = m;
    let mut on = ReachTask::new(cfg_on).unwrap();
    let mut off = ReachTask::new(TaskConfig::obstacles(ControlMode::Kinematic)).unwrap();
    let pad = on.collision_model().padding_m();
    let robot = on.robot().clone();
    let options = CollisionOptions {
        padding_m: pad,
        disabled_pairs: all_link_pairs(&robot),
        ..CollisionOptions::default()
    };
    let (mut inside, mut contact, mut beyond) = (0, 0, 0);
    for p in problems(&on) {
        let model = CollisionModel::new(&robot, &p.scene, &options).unwrap();
        let mut ws = model.workspace();
        on.reset_to_problem(&p).unwrap();
        off.reset_to_problem(&p).unwrap();
        for k in 0..200 {
            let act = action(&on, k);
            let (ro, rf) = (on.step(act).unwrap(), off.step(act).unwrap());
            assert_eq!(on.observation(), off.observation());
            let q = on.joint_positions_rad().to_vec();
            let d = model.min_distance(&mut ws, &q).unwrap().distance_m;
            let c = (d - pad).max(0.0);
            let want = -w * (1.0 - c / m).max(0.0);
            let got = ro.info.reward.clearance;
            assert!(
                (got - want).abs() <= 1e-9,
                "{:?} {} step {k}: term {got}, independent {want} (c = {c})",
                p.family,
                p.seed
            );
            let reported = ro.info.clearance_m.expect("measured with the term on");
            assert!((reported - c.min(m)).abs() <= 1e-9, "{reported} vs {c}");
            assert_eq!(ro.info.reward.total, rf.info.reward.total + got);
            assert_eq!(ro.reward, ro.info.reward.total as f32);
            assert_eq!(ro.info.reward.shaping, rf.info.reward.shaping);
            assert_eq!(ro.info.reward.collision, rf.info.reward.collision);
            assert_eq!((ro.terminated, ro.truncated), (rf.terminated, rf.truncated));
            match c {
                c if c <= 0.0 => contact += 1,
                c if c < m => inside += 1,
                _ => beyond += 1,
            }
            if ro.terminated || ro.truncated {
                break;
            }
        }
    }
    // The episodes exercise every part of the ramp.
    assert!(
        inside >= 10 && beyond >= 10,
        "{inside} inside, {beyond} beyond, {contact} in contact"
    );
}

/// In free space (the table alone) the term never costs anything and no distance is measured
/// against the table.
#[test]
fn free_space_and_the_table_cost_nothing() {
    let mut cfg = TaskConfig::kinematic();
    cfg.reward.clearance_weight = 1.0;
    let mut task = ReachTask::new(cfg).unwrap();
    for seed in 0..3 {
        task.reset(seed).unwrap();
        for k in 0..60 {
            // Straight down to the table: the tool gets close to it.
            let out = task
                .step(if k % 2 == 0 {
                    [0.0, 0.0, -1.0]
                } else {
                    action(&task, k)
                })
                .unwrap();
            assert_eq!(out.info.clearance_m, Some(f64::INFINITY));
            assert_eq!(out.info.reward.clearance, 0.0);
            if out.terminated || out.truncated {
                break;
            }
        }
    }
}

/// The table does not count: with one obstacle far away (so the clearance is measured), the
/// tool pushed down onto the table pays nothing, although the table is then the arm's
/// nearest obstacle well inside the margin.
#[test]
fn the_table_does_not_count() {
    let mut cfg = TaskConfig::kinematic();
    cfg.reward.clearance_weight = 1.0;
    let margin = cfg.reward.clearance_margin_m;
    let mut task = ReachTask::new(cfg).unwrap();
    let mut near_table = 0;
    for seed in 0..4 {
        task.reset(seed).unwrap();
        let (q0, target) = (task.joint_positions_rad().to_vec(), task.target_m());
        let far = Obstacle::new(
            "far",
            Shape::Sphere { radius_m: 0.05 },
            Isometry3::translation(-0.6, 0.6, 1.0),
        )
        .unwrap();
        task.set_scene(&Scene::new().with(far)).unwrap();
        task.reset_to(&q0, target).unwrap();
        for _ in 0..40 {
            let out = task.step([0.0, 0.0, -1.0]).unwrap();
            assert_eq!(out.info.clearance_m, Some(margin));
            assert_eq!(out.info.reward.clearance, 0.0);
            let mut ws = task.collision_model().workspace();
            let p = task
                .collision_model()
                .min_distance(&mut ws, task.joint_positions_rad())
                .unwrap();
            if p.other == Closest::Obstacle("table".into()) && p.distance_m < margin {
                near_table += 1;
            }
            if out.terminated || out.truncated {
                break;
            }
        }
    }
    assert!(near_table >= 4, "{near_table} steps near the table");
}

#[test]
fn bad_clearance_settings_are_rejected_with_the_field_named() {
    for (json, field) in [
        (
            r#"{"reward":{"clearance_margin_m":-0.05}}"#,
            "clearance_margin_m",
        ),
        (
            r#"{"reward":{"clearance_margin_m":0}}"#,
            "clearance_margin_m",
        ),
        (r#"{"reward":{"clearance_weight":-1}}"#, "clearance_weight"),
        (
            r#"{"reward":{"kind":"dense","clearance_weight":0.1}}"#,
            "clearance_weight",
        ),
    ] {
        let e = TaskConfig::from_json(json).unwrap_err().to_string();
        assert!(e.contains(field), "{json}: {e}");
    }
    let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg.reward.clearance_margin_m = f64::NAN;
    let e = ReachTask::new(cfg).err().expect("NaN margin").to_string();
    assert!(e.contains("clearance_margin_m"), "{e}");
    let ok = TaskConfig::from_json(r#"{"reward":{"clearance_weight":0.1}}"#).unwrap();
    assert_eq!(ok.reward.clearance_weight, 0.1);
    assert_eq!(ok.reward.clearance_margin_m, 0.05);
}
