//! The planners on the held-out problems of the scene families (issue 13), one table row per
//! family and planner:
//!
//! `cargo run --release -p m2acd-planner --example bench_scenes -- [--per-family N] [--policy DIR]
//! [--families F,G] [--planners P,Q] [--time-limit S] [--seed-base N] [--policy-attempts K]
//! [--noise-std S] [--policy-timing joint|simplified] [--max-jerk J] [--shortcut-attempts N]
//! [--shortcut-min-gain RAD] [--tcp-max-speed M_S] [--tcp-max-accel M_S2] [--plain-rrt-connect]
//! [--why]` (default every family and planner, the
//! planners' 1 s budget — a longer one lets `valgrind --tool=callgrind` count instructions —,
//! and the held-out problems, seeds `TEST_SEED_OFFSET + 0…N−1`; `--seed-base 900000000` takes
//! problems of the training split instead, for validation; `--policy-attempts`, `--noise-std`
//! and `--policy-timing` override `SceneOptions`' policy rollouts, their action noise and the
//! timing of the policy's path; `--max-jerk J` limits every joint's jerk to `J` rad/s³ in the
//! joint-space timings (RRT-Connect's, the policy's under `joint` and `simplified`);
//! `--shortcut-attempts N` sets the simplification's random shortcuts (default 100) and
//! `--shortcut-min-gain RAD` the least a shortcut must gain (default 0.01 rad);
//! `--tcp-max-speed` and `--tcp-max-accel` make the joint-timed trajectories keep TCP limits
//! too (`SceneOptions::joint_timed_tcp_limits`, as `plan --max-speed` does);
//! `--plain-rrt-connect` turns RRT-Connect's dynamic domain and
//! tree balance off; `--why` prints to stderr why each
//! unsolved problem failed and which ones a later policy rollout solved)
//!
//! - `straight`: the straight-line scripted policy (`Δ / max(‖Δ‖∞, max_step)`) in the obstacle
//!   task (Kinematic mode, every step's motion checked); success = reached with no contact.
//! - `straight-filter`: the same with the task's safety filter on (its defaults,
//!   `m2acd_sim::safety`): the baseline a policy trained with the filter has to beat.
//! - `rrt-connect`: `plan_in_scene` with RRT-Connect (1 s budget), to the target pose.
//! - `policy` / `auto`: `plan_in_scene` with the policy of `--policy` (default: the embedded
//!   free-space default; `--policy policies/obstacles` for the obstacle policy) alone, or with the RRT-Connect fallback; "alone" is up to `policy_attempts`
//!   rollouts of the policy (the first as it acts, the others with action noise), the column
//!   "by a later policy rollout" counts the problems solved by one after the first.
//!
//! Success of a planner: a trajectory whose every sample is collision-free (re-checked by
//! `plan_in_scene`) ending at the target. Times are wall-clock medians over the solved
//! problems; lengths are of the output TCP path; G1 (paper Eq. 30) of the output TCP path
//! resampled every 5 mm of its length and its total turning on the same resampling, rad
//! (`shape_per_spacing`: the planners' own `g1_smoothed` are
//! taken on different samplings — the policy's curve at as many points as the rollout has,
//! RRT-Connect's 16 ms samples — and do not compare across planners), and of the output joint
//! trajectory resampled every 0.01 rad of its joint-space length; jerk is the third divided
//! difference of the output joint samples times 6 (`Δ³q / h³` on equal steps; windows with a
//! step under 1 ms, at the exact end, are left out), its largest magnitude and its RMS over
//! windows and joints, and the log dimensionless jerk `ln((T⁵ / L²) ∫ ‖q⃛‖² dt)` of the joint
//! trajectory, which compares trajectories of different durations and lengths (lower is
//! smoother; with the second-order timing the jerk is impulsive at the acceleration switches
//! and its sampled value grows with the sampling rate, so compare it under `--max-jerk`). When both run, a
//! second table compares the policy and RRT-Connect on the problems both solved, with how
//! many of RRT-Connect's results were the direct joint motion (its planner's first try: the
//! straight joint segment to a collision-free IK solution of the target), how far apart
//! (joint space) the two trajectories end, each at its own IK solution of the target, and
//! the length of their output joint paths. The column
//! "re-timed in joint space" times each output joint path again as RRT-Connect's is timed
//! (`timing::time_optimal` under the joint limits, default options; not re-checked against the
//! scene): the policy's own timing keeps the paper's TCP speed limit of 0.25 m/s.

use std::time::Instant;

use m2acd_planner::auto::{plan_in_scene, PlannerChoice, SceneOptions};
use m2acd_planner::motion::simplify::dist;
use m2acd_planner::plan::{PlanRequest, Smoothing, TrajectoryLimits};
use m2acd_planner::timing::{time_optimal, JointLimits, TimingOptions};
use m2acd_planner::Policy;
use m2acd_sim::families::TEST_SEED_OFFSET;
use m2acd_sim::{ControlMode, Family, ProblemGenerator, ReachTask, TaskConfig};

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Arc-length spacing of the G1 column, m.
const G1_SPACING_M: f64 = 0.005;
/// Joint-space arc-length spacing of the joint G1 column, rad.
const G1_JOINT_SPACING_RAD: f64 = 0.01;

/// The joint jerks of the output samples: `6 · q[t_k, …, t_{k+3}]` (the third divided
/// difference, a weighted mean of `q⃛` over the four samples; `Δ³q / h³` on equal steps),
/// every joint, over the windows whose steps are all at least 1 ms (the exact end can follow
/// its sample by less).
fn jerks(joints: &[m2acd_planner::plan::JointSample]) -> Vec<f64> {
    let mut out = Vec::new();
    for w in joints.windows(4) {
        let t: [f64; 4] = std::array::from_fn(|i| w[i].time_s);
        if (0..3).any(|i| t[i + 1] - t[i] < 1e-3) {
            continue;
        }
        for j in 0..w[0].q_rad.len() {
            let d1: [f64; 3] =
                std::array::from_fn(|i| (w[i + 1].q_rad[j] - w[i].q_rad[j]) / (t[i + 1] - t[i]));
            let d2: [f64; 2] = std::array::from_fn(|i| (d1[i + 1] - d1[i]) / (t[i + 2] - t[i]));
            out.push(6.0 * (d2[1] - d2[0]) / (t[3] - t[0]));
        }
    }
    out
}

/// Largest |jerk| of the output samples ([`jerks`]), rad/s³.
fn max_jerk(joints: &[m2acd_planner::plan::JointSample]) -> f64 {
    jerks(joints).iter().fold(0.0, |m, j| m.max(j.abs()))
}

/// `ln` of the dimensionless jerk of the output joint trajectory, `(T⁵ / L²) ∫ ‖q⃛‖² dt` (`T` its
/// duration, `L` its joint-space path length; Hogan & Sternad 2009, the log as in
/// Balasubramanian et al. 2015): invariant to scaling the trajectory in time or in amplitude,
/// so it compares trajectories of different lengths and durations; lower is smoother. The
/// integral sums the squared [`jerks`] of each window over its middle step (the first and
/// last window over the end steps too).
fn ln_dimensionless_jerk(joints: &[m2acd_planner::plan::JointSample]) -> f64 {
    let (Some(first), Some(last)) = (joints.first(), joints.last()) else {
        return f64::NAN;
    };
    let duration = last.time_s - first.time_s;
    let length: f64 = joints
        .windows(2)
        .map(|w| {
            w[0].q_rad
                .iter()
                .zip(&w[1].q_rad)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    // Each window's jerk stands for its middle step; the first and the last window's also
    // for the steps before and after them, so the integral covers the whole duration.
    let mut integral = 0.0;
    let mut windows = 0;
    let n = joints.len();
    for (k, w) in joints.windows(4).enumerate() {
        let t: [f64; 4] = std::array::from_fn(|i| w[i].time_s);
        if (0..3).any(|i| t[i + 1] - t[i] < 1e-3) {
            continue;
        }
        let mut span = t[2] - t[1];
        if k == 0 {
            span += t[1] - t[0];
        }
        if k + 4 == n || (k + 5 == n && joints[n - 1].time_s - joints[n - 2].time_s < 1e-3) {
            span += t[3] - t[2];
        }
        integral += jerks(w).iter().map(|v| v * v).sum::<f64>() * span;
        windows += 1;
    }
    if windows == 0 || length <= 0.0 {
        return f64::NAN;
    }
    (duration.powi(5) / (length * length) * integral).ln()
}

/// Root mean square of the jerks of the output samples over windows and joints ([`jerks`]),
/// rad/s³.
fn rms_jerk(joints: &[m2acd_planner::plan::JointSample]) -> f64 {
    let j = jerks(joints);
    (j.iter().map(|v| v * v).sum::<f64>() / j.len().max(1) as f64).sqrt()
}

/// A path resampled every `spacing` of arc length along its polyline (the first point, then
/// one every `spacing`).
fn resample_by_length<const D: usize>(
    points: &[[f64; D]],
    spacing: f64,
) -> Vec<nalgebra::SVector<f64, D>> {
    use nalgebra::SVector;
    let p: Vec<SVector<f64, D>> = points.iter().map(|x| SVector::from(*x)).collect();
    let mut out = vec![p[0]];
    let mut carried = 0.0; // arc length since the last emitted point
    for w in p.windows(2) {
        let seg = (w[1] - w[0]).norm();
        let mut s = spacing - carried; // where the next point falls on this segment
        while s <= seg {
            out.push(w[0] + (w[1] - w[0]) * (s / seg));
            s += spacing;
        }
        carried = seg - (s - spacing);
    }
    out
}

/// G1 variation (paper Eq. 30) and total turning of a path resampled every `spacing` of arc
/// length along its polyline ([`resample_by_length`]).
///
/// G1 is the mean `|g_{i+1} − g_i|` of consecutive unit chords of equal length, so paths
/// sampled differently (the policy's at its TCP speed, RRT-Connect's time-optimally in joint
/// space) are compared on their shape alone; a mean per chord: of two paths that turn by the
/// same total, the shorter has the larger G1. The total turning, rad, is the sum of the angles
/// between consecutive chords (`∫ κ ds` in the limit), which does not shrink with the path's
/// length the way a mean per chord does.
fn shape_per_spacing<const D: usize>(points: &[[f64; D]], spacing: f64) -> (f64, f64) {
    let r = resample_by_length(points, spacing);
    (
        m2acd_nurbs::metrics::g1_variation(&r),
        m2acd_nurbs::metrics::total_turning_rad(&r),
    )
}

/// TCP path length m, G1 per 5 mm, total turning rad, duration s, RMS jerk rad/s³ and ln
/// dimensionless jerk of one solved problem.
type Shape = (f64, f64, f64, f64, f64, f64);

/// The last joint configuration (rad) of one solved problem, whether its planner was `direct`
/// (one straight joint motion) and its output joint path length (rad).
type End = (Vec<f64>, bool, f64);

#[derive(Default)]
struct Row {
    solved: usize,
    tried: usize,
    time_ms: Vec<f64>,
    length_m: Vec<f64>,
    g1: Vec<f64>,
    turning: Vec<f64>,
    g1_joint: Vec<f64>,
    /// Problem index → shape of the solved ones.
    by_problem: std::collections::BTreeMap<u64, Shape>,
    /// Problem index → where the solved one ends, and how.
    ends: std::collections::BTreeMap<u64, End>,
    jerk: Vec<f64>,
    rms_jerk: Vec<f64>,
    ln_dimensionless_jerk: Vec<f64>,
    duration_s: Vec<f64>,
    /// The output joint path re-timed time-optimally under the joint limits (as RRT-Connect's
    /// is), s.
    joint_timed_s: Vec<f64>,
    replans: u64,
    later_rollout: u64,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let per_family: u64 = arg("--per-family")
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let policy = match arg("--policy") {
        Some(dir) => Policy::load_dir(&dir).expect("policy"),
        None => m2acd_planner::default_policy().expect("embedded policy"),
    };
    let list = |name: &str| arg(name).map(|v| v.split(',').map(str::to_owned).collect::<Vec<_>>());
    let families = list("--families");
    let planners = list("--planners");
    let time_limit_s: Option<f64> = arg("--time-limit").and_then(|v| v.parse().ok());
    let policy_attempts: Option<u32> =
        arg("--policy-attempts").map(|v| v.parse().expect("--policy-attempts: a positive integer"));
    let noise_std: Option<f32> =
        arg("--noise-std").map(|v| v.parse().expect("--noise-std: a number"));
    let why = args.iter().any(|a| a == "--why");
    let restart_iterations: Option<u64> =
        arg("--restart-iterations").map(|v| v.parse().expect("--restart-iterations: an integer"));
    // RRT-Connect without the dynamic domain and the tree balance (for comparison).
    let plain_rrt = args.iter().any(|a| a == "--plain-rrt-connect");
    let smoothing = match arg("--smoothing") {
        None => Smoothing::Keypoints(11),
        Some(v) if v.starts_with("approx:") => Smoothing::Approximate {
            tolerance_m: v[7..].parse().expect("--smoothing approx:TOL_M"),
        },
        Some(v) => Smoothing::Keypoints(v.parse().expect("--smoothing N or approx:TOL_M")),
    };
    let seed_base: u64 = arg("--seed-base")
        .map(|v| v.parse().expect("--seed-base: an integer"))
        .unwrap_or(TEST_SEED_OFFSET);
    let wanted = |name: &str| {
        planners
            .as_ref()
            .is_none_or(|p| p.iter().any(|q| q == name))
    };
    let policy_timing: Option<m2acd_planner::auto::PolicyTiming> =
        arg("--policy-timing").map(|v| {
            v.parse()
                .expect("--policy-timing: tcp, joint or simplified")
        });
    // A jerk limit for every joint of the joint-timed trajectories, rad/s³.
    let max_jerk_limit: Option<f64> =
        arg("--max-jerk").map(|v| v.parse().expect("--max-jerk: a jerk limit, rad/s³"));
    // Shortcut attempts of the simplification (RRT-Connect's, and the policy's under
    // `simplified`).
    let shortcut_attempts: Option<usize> =
        arg("--shortcut-attempts").map(|v| v.parse().expect("--shortcut-attempts: an integer"));
    let shortcut_min_gain: Option<f64> =
        arg("--shortcut-min-gain").map(|v| v.parse().expect("--shortcut-min-gain: a length, rad"));
    // TCP limits of the joint-timed trajectories (`SceneOptions::joint_timed_tcp_limits`), m/s
    // and m/s²; one given, the other is none.
    let tcp_speed: Option<f64> =
        arg("--tcp-max-speed").map(|v| v.parse().expect("--tcp-max-speed: a speed, m/s"));
    let tcp_accel: Option<f64> =
        arg("--tcp-max-accel").map(|v| v.parse().expect("--tcp-max-accel: an acceleration, m/s²"));
    let tcp_limits =
        (tcp_speed.is_some() || tcp_accel.is_some()).then(|| m2acd_planner::auto::TcpLimits {
            max_speed_m_s: tcp_speed.unwrap_or(f64::INFINITY),
            max_accel_m_s2: tcp_accel.unwrap_or(f64::INFINITY),
        });
    let generator = ProblemGenerator::new(&TaskConfig::kinematic()).expect("generator");
    let joint_limits = JointLimits::from_robot(&m2acd_kinematics::Robot::scr3());
    let mut straight_task =
        ReachTask::new(TaskConfig::obstacles(ControlMode::Kinematic)).expect("task");
    let mut filtered_task = ReachTask::new(TaskConfig {
        safety_filter: Some(m2acd_sim::SafetyFilter::default()),
        ..TaskConfig::obstacles(ControlMode::Kinematic)
    })
    .expect("task");
    println!(
        "| family | planner | solved | median ms | median TCP path m | median G1 per 5 mm | median TCP turning rad | median joint G1 per 0.01 rad | median max jerk rad/s³ | median RMS jerk rad/s³ | median ln dimensionless jerk | median duration s | median duration s, re-timed in joint space | RRT-Connect replans | by a later policy rollout |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut paired = Vec::new();
    for family in Family::ALL {
        if families
            .as_ref()
            .is_some_and(|f| !f.iter().any(|g| g == family.name()))
        {
            continue;
        }
        let mut rows: Vec<(&str, Row)> = [
            "straight",
            "policy",
            "rrt-connect",
            "auto",
            "straight-filter",
        ]
        .into_iter()
        .map(|n| (n, Row::default()))
        .collect();
        for k in 0..per_family {
            let p = generator.generate(family, seed_base + k).expect("problem");
            // The straight line in the task, without and with the safety filter.
            for (slot, task) in [(0, &mut straight_task), (4, &mut filtered_task)] {
                if !wanted(rows[slot].0) {
                    continue;
                }
                task.reset_to_problem(&p).expect("reset");
                let t = Instant::now();
                let success = loop {
                    let o = task.observation();
                    let d = [o[20], o[21], o[22]];
                    let step = task.config().max_step_m as f32;
                    let inf = d.iter().fold(step, |m, v| m.max(v.abs()));
                    let out = task.step(d.map(|v| v / inf)).expect("step");
                    if out.terminated || out.truncated {
                        break out.info.success;
                    }
                };
                let row = &mut rows[slot].1;
                row.tried += 1;
                if success {
                    row.solved += 1;
                    row.time_ms.push(t.elapsed().as_secs_f64() * 1e3);
                }
            }
            let request = PlanRequest {
                start_m: p.start_m,
                start_rpy_rad: None,
                target_m: p.target_m,
                smoothing,
                limits: TrajectoryLimits::default(),
            };
            for (slot, choice) in [
                (1, PlannerChoice::Policy),
                (2, PlannerChoice::RrtConnect),
                (3, PlannerChoice::Auto),
            ] {
                if !wanted(rows[slot].0) {
                    continue;
                }
                let mut options = SceneOptions {
                    planner: choice,
                    ..SceneOptions::default()
                };
                if let Some(t) = time_limit_s {
                    options.motion.budget.time_limit_s = t;
                }
                if let Some(n) = policy_attempts {
                    options.policy_attempts = n;
                }
                if let Some(std) = noise_std {
                    options.policy_noise_std = std;
                }
                if let Some(r) = restart_iterations {
                    options.motion.planner.restart_iterations = r;
                }
                if plain_rrt {
                    options.motion.planner.dynamic_domain = None;
                    options.motion.planner.balance = false;
                }
                if let Some(t) = policy_timing {
                    options.policy_timing = t;
                }
                if let Some(n) = shortcut_attempts {
                    options.motion.shortcut_attempts = n;
                }
                if let Some(g) = shortcut_min_gain {
                    options.motion.shortcut_min_gain_rad = g;
                }
                options.joint_timed_tcp_limits = tcp_limits;
                if let Some(j) = max_jerk_limit {
                    options.joint_limits = Some(joint_limits.clone().with_max_jerk(vec![j; 7]));
                }

                let t = Instant::now();
                let result = plan_in_scene(&policy, &request, &p.scene, &options);
                let ms = t.elapsed().as_secs_f64() * 1e3;
                let row = &mut rows[slot].1;
                row.tried += 1;
                if let Err(e) = &result {
                    if why {
                        eprintln!("WHY {} {k}: {e}", family.name());
                    }
                }
                if let Ok(sp) = result {
                    let d = &sp.plan.diagnostics;
                    row.solved += 1;
                    row.time_ms.push(ms);
                    row.length_m.push(d.path_length_m);
                    let tcp: Vec<[f64; 3]> =
                        sp.plan.tcp_path.iter().map(|s| s.position_m).collect();
                    let (g1, turning) = shape_per_spacing(&tcp, G1_SPACING_M);
                    row.g1.push(g1);
                    row.turning.push(turning);
                    let rms = rms_jerk(&sp.plan.joints);
                    let ldj = ln_dimensionless_jerk(&sp.plan.joints);
                    row.by_problem
                        .insert(k, (d.path_length_m, g1, turning, d.duration_s, rms, ldj));
                    let joint_length: f64 = sp
                        .plan
                        .joints
                        .windows(2)
                        .map(|w| dist(&w[0].q_rad, &w[1].q_rad))
                        .sum();
                    let end = sp.plan.joints.last().map(|s| s.q_rad.clone());
                    row.ends.insert(
                        k,
                        (
                            end.unwrap_or_default(),
                            sp.planner == "direct",
                            joint_length,
                        ),
                    );
                    row.rms_jerk.push(rms);
                    row.ln_dimensionless_jerk.push(ldj);
                    let q: Vec<[f64; 7]> = sp
                        .plan
                        .joints
                        .iter()
                        .map(|s| std::array::from_fn(|j| s.q_rad[j]))
                        .collect();
                    row.g1_joint
                        .push(shape_per_spacing(&q, G1_JOINT_SPACING_RAD).0);
                    row.jerk.push(max_jerk(&sp.plan.joints));
                    row.duration_s.push(d.duration_s);
                    let q_path: Vec<Vec<f64>> =
                        sp.plan.joints.iter().map(|s| s.q_rad.clone()).collect();
                    if let Ok(t) = time_optimal(&q_path, &joint_limits, &TimingOptions::default()) {
                        row.joint_timed_s.push(t.duration_s);
                    }
                    if sp.rrt_attempts > 1 {
                        eprintln!(
                            "{} {k}: {} RRT-Connect attempts",
                            family.name(),
                            sp.rrt_attempts
                        );
                    }
                    row.replans += sp.rrt_attempts.saturating_sub(1);
                    if sp.planner == "policy" && sp.policy_attempts > 1 {
                        row.later_rollout += 1;
                        if why {
                            eprintln!(
                                "LATER {} {k}: rollout {}",
                                family.name(),
                                sp.policy_attempts
                            );
                        }
                    }
                }
            }
        }
        // The policy against RRT-Connect on the problems both solved.
        let (pol, rrt) = (&rows[1].1.by_problem, &rows[2].1.by_problem);
        let both: Vec<(&Shape, &Shape)> = pol
            .iter()
            .filter_map(|(k, a)| rrt.get(k).map(|b| (a, b)))
            .collect();
        if !both.is_empty() {
            let col = |f: &dyn Fn(&Shape) -> f64| {
                let mut a: Vec<f64> = both.iter().map(|(p, _)| f(p)).collect();
                let mut b: Vec<f64> = both.iter().map(|(_, r)| f(r)).collect();
                format!("{:.3} / {:.3}", median(&mut a), median(&mut b))
            };
            // Where the two end (each its own IK solution of the target), and how RRT-Connect's
            // result was found.
            let (pol_ends, rrt_ends) = (&rows[1].1.ends, &rows[2].1.ends);
            let pairs: Vec<(&End, &End)> = pol_ends
                .iter()
                .filter_map(|(k, a)| rrt_ends.get(k).map(|b| (a, b)))
                .collect();
            let direct = pairs.iter().filter(|(_, b)| b.1).count();
            let mut end_gap: Vec<f64> = pairs.iter().map(|(a, b)| dist(&a.0, &b.0)).collect();
            let mut pol_len: Vec<f64> = pairs.iter().map(|(a, _)| a.2).collect();
            let mut rrt_len: Vec<f64> = pairs.iter().map(|(_, b)| b.2).collect();
            paired.push(format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {direct} | {:.2} | {:.2} / {:.2} |",
                family.name(),
                both.len(),
                col(&|m| m.0),
                col(&|m| m.1),
                col(&|m| m.2),
                col(&|m| m.3),
                col(&|m| m.4),
                col(&|m| m.5),
                median(&mut end_gap),
                median(&mut pol_len),
                median(&mut rrt_len)
            ));
        }
        for (name, mut r) in rows {
            if r.tried == 0 {
                continue;
            }
            println!(
                "| {} | {name} | {}/{} | {:.1} | {:.3} | {:.4} | {:.2} | {:.4} | {:.0} | {:.1} | {:.2} | {:.2} | {:.2} | {} | {} |",
                family.name(),
                r.solved,
                r.tried,
                median(&mut r.time_ms),
                median(&mut r.length_m),
                median(&mut r.g1),
                median(&mut r.turning),
                median(&mut r.g1_joint),
                median(&mut r.jerk),
                median(&mut r.rms_jerk),
                median(&mut r.ln_dimensionless_jerk),
                median(&mut r.duration_s),
                median(&mut r.joint_timed_s),
                r.replans,
                r.later_rollout
            );
        }
    }
    if !paired.is_empty() {
        println!();
        println!("| family | solved by both | median TCP path m, policy / RRT-Connect | median G1 per 5 mm | median TCP turning rad | median duration s | median RMS jerk rad/s³ | median ln dimensionless jerk | RRT-Connect's a direct joint motion | median joint distance of the two ends rad | median joint path rad, policy / RRT-Connect |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        for line in paired {
            println!("{line}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{ln_dimensionless_jerk, resample_by_length, shape_per_spacing};
    use m2acd_planner::plan::JointSample;

    /// The minimum-jerk move `q = q0 + Δ (10τ³ − 15τ⁴ + 6τ⁵)`, `τ = t/T`, has
    /// `∫ q⃛² dt = 720 Δ² / T⁵`: its dimensionless jerk is 720 whatever `T` and `Δ`. On 16 ms
    /// samples the estimate is within 2 % of the log for moves of 2 s and more (the planners'
    /// durations); it reads low for short ones (ln 720 − 0.05 at 0.7 s), as the divided
    /// differences average the jerk over 48 ms.
    #[test]
    fn dimensionless_jerk_of_the_minimum_jerk_move() {
        for (duration, delta) in [(2.0, [0.5, -0.3]), (4.3, [0.05, 0.02])] {
            let n = (duration / 0.016_f64).floor() as usize;
            let mut times: Vec<f64> = (0..=n).map(|k| k as f64 * 0.016).collect();
            times.push(duration);
            let joints: Vec<JointSample> = times
                .iter()
                .map(|&t| {
                    let tau: f64 = t / duration;
                    let f = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
                    JointSample {
                        time_s: t,
                        q_rad: delta.iter().map(|d| d * f).collect(),
                        qd_rad_s: vec![0.0; 2],
                    }
                })
                .collect();
            let ldj = ln_dimensionless_jerk(&joints);
            assert!(
                (ldj - 720f64.ln()).abs() < 0.02,
                "T {duration}: {ldj} against ln 720 = {}",
                720f64.ln()
            );
        }
    }

    /// On an arc of radius `r`, chords of length `h` turn by `2·asin(h / 2r)` each: G1 is
    /// `2 sin` of that (Eq. 30's `|g_{i+1} − g_i|`), the total turning that angle times the
    /// number of chord pairs; a straight line gives 0 for both.
    #[test]
    fn g1_and_turning_per_spacing_of_an_arc() {
        let r = 0.2;
        let pts: Vec<[f64; 3]> = (0..=400)
            .map(|i| {
                let t = (i as f64 / 400.0).powi(2) * 2.0; // uneven, 2 rad of arc
                [r * t.cos(), r * t.sin(), 0.1]
            })
            .collect();
        let h = 0.005;
        let angle = 2.0 * (h / (2.0 * r)).asin();
        let (g1, turning) = shape_per_spacing(&pts, h);
        let g1_expected = 2.0 * (angle / 2.0).sin();
        assert!(
            (g1 - g1_expected).abs() < 1e-3 * g1_expected,
            "{g1} vs {g1_expected}"
        );
        let chords = resample_by_length(&pts, h).len() - 1;
        let expected = (chords - 1) as f64 * angle;
        assert!(
            (turning - expected).abs() < 1e-3 * expected,
            "turning {turning} rad vs {expected} ({chords} chords)"
        );
        let line: Vec<[f64; 3]> = (0..50).map(|i| [0.01 * i as f64, 0.0, 0.0]).collect();
        let (g1, turning) = shape_per_spacing(&line, h);
        assert!(g1 < 1e-12);
        assert!(turning < 1e-6);
    }
}
