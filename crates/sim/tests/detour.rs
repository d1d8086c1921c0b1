//! The detour field (`m2acd_sim::detour`) and the reward's detour term, against closed-form
//! geodesics and the task without the term.

use m2acd_sim::detour::{DetourField, DetourParams};
use m2acd_sim::{collision_model, Aabb, BoxObstacle, ControlMode, Family, ReachTask, TaskConfig};

const WORKSPACE: Aabb = Aabb {
    min_m: [-0.9, -0.9, 0.01],
    max_m: [0.9, 0.9, 1.2],
};

fn params(cell_m: f64) -> DetourParams {
    DetourParams {
        cell_m,
        probe_radius_m: 0.04,
        probe_height_m: 0.0,
        margin_m: 0.3,
    }
}

/// The shortest way from `s` over a disk of radius `r` about `c` to its top `c + (0, r)`, in
/// the plane (`s` below and left of the disk): the tangent `√(‖c − s‖² − r²)`, then the arc
/// `r·(φ + β)` that turns the heading `φ + β` (`φ` the bearing of `c`, `β = asin(r/‖c − s‖)`)
/// down to horizontal.
fn over_disk(s: [f64; 2], c: [f64; 2], r: f64) -> f64 {
    let (dx, dy) = (c[0] - s[0], c[1] - s[1]);
    let l = dx.hypot(dy);
    (l * l - r * r).sqrt() + r * (dy.atan2(dx) + (r / l).asin())
}

fn robot() -> m2acd_kinematics::Robot {
    ReachTask::new(TaskConfig::kinematic())
        .unwrap()
        .robot()
        .clone()
}

/// A thin wall (thickness `2t`) across the line from start to target, taller than the
/// lattice, ending at `y = y_edge`. In the horizontal plane its region within the probe's
/// radius `r` of the wall is a slab with two rounded corners, disks of radius `r` about
/// `(x_w ∓ t, y_edge)`: the shortest way goes by the tangent and arc over the first, the flat
/// `2t` and the second, so by symmetry `δ = 2·over_disk + 2t − ‖s − t‖`.
#[test]
fn the_detour_behind_a_wall_is_the_way_round_its_edge() {
    let robot = robot();
    let (x_w, y_edge, half_t) = (0.45, 0.05, 0.01);
    let wall = BoxObstacle {
        center_m: [x_w, y_edge - 0.5, 0.6],
        half_extents_m: [half_t, 0.5, 0.6],
    };
    let model = collision_model(&robot, &[wall]).unwrap();
    let (s, t) = ([0.3, -0.05, 0.3], [0.6, -0.05, 0.3]);
    let expected =
        2.0 * over_disk([s[0], s[1]], [x_w - half_t, y_edge], 0.04) + 2.0 * half_t - (t[0] - s[0]);
    // The lattice resolves the blocked region to a node (the way round moves out by up to `h`)
    // and its 98 directions overestimate a segment by up to ~2 %.
    for h in [0.01, 0.03] {
        let field = DetourField::build(&model, s, t, &WORKSPACE, &params(h))
            .unwrap()
            .expect("a field among obstacles");
        let got = field.detour_m(s);
        assert!(
            (got - expected).abs() < 0.03 * expected + h,
            "h {h}: detour at the start {got:.4} m, the way round the edge {expected:.4} m"
        );
    }
    let field = DetourField::build(&model, s, t, &WORKSPACE, &params(0.01))
        .unwrap()
        .unwrap();
    let got = field.detour_m(s);
    // On the target's side of the wall the line of sight is free: no detour.
    assert!(field.detour_m([0.55, -0.05, 0.3]) < 0.005);
    // The detour shrinks along the way round: at the edge it is (almost) gone.
    assert!(field.detour_m([x_w - 0.02, y_edge + 0.06, 0.3]) < 0.25 * got);
}

/// A low wall spanning the lattice sideways: the way over its top is the one left, the same
/// construction in the vertical plane (the rounded top edges about `(x_w ∓ t, z_top)`).
#[test]
fn the_detour_over_a_low_wall_climbs_over_its_top() {
    let robot = robot();
    let (x_w, z_top, half_t) = (0.45, 0.3, 0.01);
    let wall = BoxObstacle {
        center_m: [x_w, 0.0, z_top / 2.0],
        half_extents_m: [half_t, 0.9, z_top / 2.0],
    };
    let model = collision_model(&robot, &[wall]).unwrap();
    let (s, t) = ([0.3, 0.0, 0.1], [0.6, 0.0, 0.1]);
    let field = DetourField::build(&model, s, t, &WORKSPACE, &params(0.01))
        .unwrap()
        .unwrap();
    let expected =
        2.0 * over_disk([s[0], s[2]], [x_w - half_t, z_top], 0.04) + 2.0 * half_t - (t[0] - s[0]);
    let got = field.detour_m(s);
    assert!(
        (got - expected).abs() < 0.03 * expected + 0.01,
        "detour {got:.4} m, over the top {expected:.4} m"
    );
}

#[test]
fn free_space_has_no_field_and_the_reward_is_unchanged() {
    let robot = robot();
    let model = collision_model(&robot, &[]).unwrap();
    let none = DetourField::build(
        &model,
        [0.3, 0.0, 0.3],
        [0.5, 0.1, 0.2],
        &WORKSPACE,
        &params(0.03),
    )
    .unwrap();
    assert!(none.is_none());
    // Free-space episodes: the same rewards bit for bit with the term on and off.
    let mut off = ReachTask::new(TaskConfig::kinematic()).unwrap();
    let mut cfg = TaskConfig::kinematic();
    cfg.reward.detour_weight = 1.0;
    let mut on = ReachTask::new(cfg).unwrap();
    for seed in 0..3 {
        off.reset(seed).unwrap();
        on.reset(seed).unwrap();
        for k in 0..30 {
            let a = [0.7, -0.3 + 0.02 * k as f32, 0.2];
            let (x, y) = (off.step(a).unwrap(), on.step(a).unwrap());
            assert_eq!(x.reward.to_bits(), y.reward.to_bits());
            if x.terminated || x.truncated {
                break;
            }
        }
    }
}

/// On the generator's wall problems the straight line is blocked: the start has a detour, and
/// over an episode the term telescopes to `w·(δ_start − δ_end)/approach_scale_m`.
#[test]
fn wall_problems_start_with_a_detour_and_the_term_telescopes() {
    let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg.scene_families = vec![Family::Wall.name().into()];
    cfg.reward.detour_weight = 1.0;
    let mut task = ReachTask::new(cfg.clone()).unwrap();
    let mut starts = vec![];
    for seed in 0..5 {
        let problem = task.generator().generate(Family::Wall, seed).unwrap();
        task.reset_to_problem(&problem).unwrap();
        let start = task.detour_m();
        starts.push(start);
        let mut sum = 0.0;
        for _ in 0..40 {
            let out = task.step([0.0, 0.0, 1.0]).unwrap();
            sum += out.info.reward.detour;
            if out.terminated || out.truncated {
                break;
            }
        }
        let expected = (start - task.detour_m()) / cfg.reward.approach_scale_m;
        assert!((sum - expected).abs() < 1e-9, "{sum} vs {expected}");
    }
    // The TCP's own way is blocked on most wall problems (on the rest only the arm's is).
    let blocked = starts.iter().filter(|d| **d > 0.02).count();
    assert!(blocked >= 3, "detours at the start {starts:?}");
}

#[test]
fn bad_detour_parameters_are_rejected() {
    for (k, v) in [
        ("detour_weight", -1.0),
        ("detour_cell_m", 0.0),
        ("detour_probe_radius_m", -0.1),
        ("detour_margin_m", f64::NAN),
    ] {
        let mut cfg = TaskConfig::kinematic();
        match k {
            "detour_weight" => cfg.reward.detour_weight = v,
            "detour_cell_m" => cfg.reward.detour_cell_m = v,
            "detour_probe_radius_m" => cfg.reward.detour_probe_radius_m = v,
            _ => cfg.reward.detour_margin_m = v,
        }
        let err = ReachTask::new(cfg).err().expect("rejected").to_string();
        assert!(err.contains(k), "{err}");
    }
}
