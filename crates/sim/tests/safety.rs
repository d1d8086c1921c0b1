//! The safety filter (`TaskConfig::safety_filter`, `m2acd_sim::safety`): checked against an
//! independent clearance query, on scene-family problems where the straight line runs into
//! the obstacles.

use m2acd_scene::{CollisionModel, CollisionOptions};
use m2acd_sim::{task_scene, ControlMode, Family, Problem, ReachTask, SafetyFilter, TaskConfig};

#[path = "support/pairs.rs"]
mod pairs;
use pairs::all_link_pairs;

/// The straight-line scripted policy: `Δ / max(‖Δ‖∞, max_step)`.
fn straight(task: &ReachTask) -> [f32; 3] {
    let o = task.observation();
    let d = [o[20], o[21], o[22]];
    let step = task.config().max_step_m as f32;
    let inf = d.iter().fold(step, |m, v| m.max(v.abs()));
    d.map(|v| (v / inf).clamp(-1.0, 1.0))
}

/// Problems whose straight line is blocked (the generator keeps only such problems outside
/// `clutter`).
fn problems(task: &ReachTask) -> Vec<Problem> {
    let gen = task.generator();
    [Family::TablePick, Family::Wall, Family::Cage, Family::Shelf]
        .iter()
        .flat_map(|&f| (0..5).map(move |s| gen.generate(f, s).unwrap()))
        .collect()
}

/// The clearance the filter bounds, measured another way: one full `min_distance` query (not
/// the per-link, culled query the filter uses) on a model of the table and the problem's
/// obstacles with every robot–robot pair disabled, less the padding.
struct Reference {
    robot: m2acd_kinematics::Robot,
    options: CollisionOptions,
}

impl Reference {
    fn new(task: &ReachTask) -> Self {
        let robot = task.robot().clone();
        let first_moving = robot.joint_child_links().first().copied().unwrap_or(0);
        let options = CollisionOptions {
            padding_m: task.collision_model().padding_m(),
            support_exempt_links: Some(robot.link_names()[..=first_moving].to_vec()),
            disabled_pairs: all_link_pairs(&robot),
            ..CollisionOptions::default()
        };
        Self { robot, options }
    }

    fn model(&self, p: &Problem) -> CollisionModel {
        let mut scene = task_scene(&[]);
        scene.obstacles.extend(p.scene.obstacles.iter().cloned());
        CollisionModel::new(&self.robot, &scene, &self.options).unwrap()
    }
}

#[derive(Default, Debug)]
struct Tally {
    episodes: usize,
    collided: usize,
    reached: usize,
    filtered_steps: usize,
    near_steps: usize,
}

fn run(filter: Option<SafetyFilter>, check: bool) -> Tally {
    let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg.safety_filter = filter;
    let mut task = ReachTask::new(cfg).unwrap();
    let reference = Reference::new(&task);
    let pad = task.collision_model().padding_m();
    let mut t = Tally::default();
    for p in problems(&task) {
        let model = reference.model(&p);
        let mut ws = model.workspace();
        let mut h = |q: &[f64]| model.min_distance(&mut ws, q).unwrap().distance_m - pad;
        task.reset_to_problem(&p).unwrap();
        t.episodes += 1;
        let mut before = h(task.joint_positions_rad());
        loop {
            let out = task.step(straight(&task)).unwrap();
            let after = h(task.joint_positions_rad());
            t.filtered_steps += out.info.safety_filtered as usize;
            if let (true, Some(f)) = (check, filter) {
                if before < f.active_m {
                    t.near_steps += 1;
                    // Condition (1) for every link implies it for their minimum.
                    assert!(
                        after >= f.floor_m(before) - 1e-9,
                        "{:?} {} step {}: clearance {before} -> {after}, floor {}",
                        p.family,
                        p.seed,
                        out.info.episode_step,
                        f.floor_m(before)
                    );
                }
            }
            before = after;
            if out.terminated || out.truncated {
                t.collided += out.info.collided as usize;
                t.reached += out.info.success as usize;
                break;
            }
        }
    }
    t
}

/// Without the filter the straight line runs into the obstacles; with it, no step near an
/// obstacle closes the independently measured clearance faster than condition (1) allows,
/// so no episode ends on a contact, and sliding along the surfaces reaches some targets that
/// the straight line alone never reaches.
#[test]
fn the_filter_keeps_the_straight_line_off_the_obstacles() {
    let off = run(None, false);
    let on = run(Some(SafetyFilter::default()), true);
    eprintln!("off {off:?}\non  {on:?}");
    assert!(off.collided * 10 >= off.episodes * 8, "{off:?}");
    assert_eq!(on.collided, 0, "{on:?}");
    assert!(on.near_steps > 100 && on.filtered_steps > 50, "{on:?}");
    assert!(on.reached > off.reached, "{on:?} vs {off:?}");
}

/// The same seeds give the same episodes with the filter on, bit for bit.
#[test]
fn the_filtered_task_is_deterministic() {
    let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg.safety_filter = Some(SafetyFilter::default());
    let (mut a, mut b) = (
        ReachTask::new(cfg.clone()).unwrap(),
        ReachTask::new(cfg).unwrap(),
    );
    for seed in 0..4 {
        assert_eq!(a.reset(seed).unwrap(), b.reset(seed).unwrap());
        loop {
            let act = straight(&a);
            let (ra, rb) = (a.step(act).unwrap(), b.step(act).unwrap());
            assert_eq!(ra.info, rb.info);
            assert_eq!(a.observation(), b.observation());
            if ra.terminated || ra.truncated {
                break;
            }
        }
    }
}

/// Bad parameters are refused at construction, naming the field.
#[test]
fn bad_filter_parameters_are_config_errors() {
    let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg.safety_filter = Some(SafetyFilter {
        gain: 2.0,
        ..SafetyFilter::default()
    });
    let err = ReachTask::new(cfg).err().expect("refused").to_string();
    assert!(err.contains("safety_filter.gain"), "{err}");
    let err = TaskConfig::from_json(r#"{"safety_filter": {"margin": 0.01}}"#)
        .expect_err("unknown field refused")
        .to_string();
    assert!(err.contains("margin"), "{err}");
}
