//! `m2acd motion-plan` and `m2acd bench-mbm`: RRT-Connect among the obstacles of a scene
//! (`m2acd_planner::motion`), written to files.
//!
//! Exit codes: 0 planned; 2 bad input (a malformed file, a start or goal in collision, an
//! unreachable goal pose, joint values out of limits); 3 no plan within the time limit. Files
//! are written all or nothing.

use std::path::{Path, PathBuf};

use clap::Args;
use m2acd::output::ros2::record_joint_trajectory;
use m2acd::output::{write_csv_files, write_csv_files_and_mcap, CsvFile};
use m2acd_kinematics::Robot;
use m2acd_planner::auto::{motion_plan_timed_within, ScenePlanError, TimedMotion};
use m2acd_planner::motion::{self, Budget, Goal, MotionError, MotionOptions, MotionRequest};
use m2acd_planner::timing::{JointLimits, TimingOptions};
use m2acd_scene::{CollisionModel, CollisionOptions, MotionPlanRequest, Scene};
use m2acd_sim::JointSampleRef;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::{parse_list, CliError};

/// The robot of a motion planning command.
#[derive(Debug, Clone, Args)]
pub struct MotionRobotArgs {
    /// `scr3`, `panda`, or the path of a URDF file (its chain: `--base`/`--tip`, by default the
    /// root link and the child of the last movable joint).
    #[arg(long, default_value = "scr3")]
    pub robot: String,
    /// Base link of a URDF file's chain.
    #[arg(long)]
    pub base: Option<String>,
    /// Tip link of a URDF file's chain (the frame of `--goal-pose`).
    #[arg(long)]
    pub tip: Option<String>,
    /// SRDF whose `disable_collisions` pairs are not checked.
    #[arg(long)]
    pub srdf: Option<PathBuf>,
    /// Safety margin around the robot's collision shapes, m.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub padding: f64,
}

impl MotionRobotArgs {
    fn robot(&self) -> Result<Robot, CliError> {
        super::load_robot(&self.robot, self.base.as_deref(), self.tip.as_deref())
    }

    fn options(&self) -> Result<CollisionOptions, CliError> {
        let mut options = CollisionOptions::default().with_padding(self.padding);
        if let Some(p) = &self.srdf {
            let xml = std::fs::read_to_string(p)
                .map_err(|e| CliError::Argument(format!("--srdf {}: {e}", p.display())))?;
            options = options.with_srdf(&xml)?;
        }
        // Relative mesh paths of a URDF file are resolved against its folder.
        if !matches!(self.robot.as_str(), "scr3" | "panda") {
            options.mesh_dir = Path::new(&self.robot).parent().map(Path::to_path_buf);
        }
        Ok(options)
    }

    /// The robot and its collision model in `scene`.
    pub fn model(&self, scene: &Scene) -> Result<CollisionModel, CliError> {
        let robot = self.robot()?;
        Ok(CollisionModel::new(&robot, scene, &self.options()?)?)
    }
}

/// Arguments of `m2acd motion-plan`.
#[derive(Debug, Clone, Args)]
pub struct MotionPlanArgs {
    #[command(flatten)]
    pub robot: MotionRobotArgs,
    /// Scene file: our JSON, or a MoveIt PlanningScene YAML (`.yaml`/`.yml`). The scene is
    /// taken as given: include the table if the robot stands on one.
    #[arg(long)]
    pub scene: PathBuf,
    /// Start configuration `q1,..,qn`, rad.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "request")]
    pub start: Option<String>,
    /// MoveIt MotionPlanRequest YAML: its start state (and its joint goal, unless `--goal` or
    /// `--goal-pose` is given).
    #[arg(long)]
    pub request: Option<PathBuf>,
    /// Goal configuration `q1,..,qn`, rad, taken as given (a continuous joint's goal 2π above
    /// its start is a full turn; a `--goal-pose`'s IK solutions are unwound to within π of the
    /// start instead).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "goal_pose")]
    pub goal: Option<String>,
    /// Goal pose of the tip in the `base` frame: `x,y,z` (m; orientation free) or
    /// `x,y,z,roll,pitch,yaw` (rad, URDF convention).
    #[arg(long, allow_hyphen_values = true)]
    pub goal_pose: Option<String>,
    /// Seed of the planner's random streams.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    pub seed: u64,
    /// Search time limit, s.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub time_limit: f64,
    /// Limit the joint jerk too, rad/s³: one value for every joint or one per joint
    /// (`J1,..,Jn`). The timing then solves a conic programme (TOPP3, tens to hundreds of ms)
    /// instead of TOPP-RA alone; without it the acceleration switches at once.
    #[arg(long, allow_hyphen_values = true)]
    pub max_jerk: Option<String>,
    /// Limit the tip's (TCP's) speed too, m/s: inside the time-optimal programme, and held at
    /// every output sample (default: the joint limits only).
    #[arg(long, allow_negative_numbers = true)]
    pub max_tcp_speed: Option<f64>,
    /// Limit the tip's (TCP's) acceleration too, m/s² (as `--max-tcp-speed`).
    #[arg(long, allow_negative_numbers = true)]
    pub max_tcp_accel: Option<f64>,
    /// Output directory (`joint_path.csv`: the waypoints, rad; `joint_trajectory.csv`: the
    /// time-optimal trajectory under the joint limits, `time_s`, q (rad), qd (rad/s), every
    /// 16 ms; default `m2acd-out`, as `plan`'s).
    #[arg(long, default_value = "m2acd-out")]
    pub out: PathBuf,
    /// Also record the timed trajectory to this MCAP file, a ROS 2 bag: `/robot_description`,
    /// `/joint_states` + `/tf` every 16 ms, `/m2acd/joint_trajectory`, and `/m2acd/markers`
    /// with the scene's obstacles, the tip's path and the goal (written with the CSV files,
    /// all or nothing).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn motion_err(e: MotionError) -> CliError {
    CliError::Motion(e)
}

fn read_scene(path: &Path) -> Result<Scene, CliError> {
    Ok(Scene::from_file(path)?)
}

fn request_of(args: &MotionPlanArgs, robot: &Robot) -> Result<MotionRequest, CliError> {
    let joints = robot.joint_names().to_vec();
    let file = match &args.request {
        Some(p) => Some(MotionPlanRequest::from_file(p)?),
        None => None,
    };
    let start_rad = match (&args.start, &file) {
        (Some(s), _) => parse_list(s, "--start")?,
        (None, Some(r)) => r.start_for(&joints)?,
        (None, None) => {
            return Err(CliError::Argument(
                "give the start: --start q1,..,qn or --request FILE".into(),
            ))
        }
    };
    let goal = match (&args.goal, &args.goal_pose, &file) {
        (Some(g), _, _) => Goal::Joints(parse_list(g, "--goal")?),
        (None, Some(p), _) => {
            let v = parse_list(p, "--goal-pose")?;
            let rotation = match v.len() {
                3 => UnitQuaternion::identity(),
                6 => UnitQuaternion::from_euler_angles(v[3], v[4], v[5]),
                n => {
                    return Err(CliError::Argument(format!(
                        "--goal-pose: expected x,y,z or x,y,z,roll,pitch,yaw, got {n} values"
                    )))
                }
            };
            Goal::Pose(Isometry3::from_parts(
                Translation3::new(v[0], v[1], v[2]),
                rotation,
            ))
        }
        (None, None, Some(r)) if !r.goal.is_empty() => Goal::Joints(r.goal_for(&joints)?),
        _ => {
            return Err(CliError::Argument(
                "give the goal: --goal q1,..,qn, --goal-pose x,y,z[,r,p,y] or a --request with joint goal constraints".into(),
            ))
        }
    };
    Ok(MotionRequest { start_rad, goal })
}

/// The `joint_path.csv` of a path: a header of joint names (rad), one waypoint per row.
fn joint_path_file(robot: &Robot, path: &[Vec<f64>]) -> CsvFile {
    CsvFile {
        name: "joint_path.csv".into(),
        columns: robot.joint_names().to_vec(),
        rows: path.to_vec(),
    }
}

/// Runs `m2acd motion-plan`.
pub fn run_motion_plan(args: &MotionPlanArgs) -> Result<(), CliError> {
    super::with_json_failure(args.json, motion_plan_command(args))
}

fn motion_plan_command(args: &MotionPlanArgs) -> Result<(), CliError> {
    let scene = read_scene(&args.scene)?;
    let model = args.robot.model(&scene)?;
    let robot = model.robot().clone();
    let request = request_of(args, &robot)?;
    let position_only = matches!(&args.goal_pose, Some(p) if p.split(',').count() == 3);
    let mut options = MotionOptions {
        seed: args.seed,
        budget: Budget {
            time_limit_s: args.time_limit,
            ..Budget::default()
        },
        ..MotionOptions::default()
    };
    options.goal.position_only = position_only;
    // The motion plan and its time-optimal timing under the joint limits, replanned with the
    // next seeds when a final check rejects the path (`motion_plan_timed`).
    let mut limits = JointLimits::from_robot(&robot);
    if let Some(text) = &args.max_jerk {
        limits = limits.with_max_jerk(super::parse_max_jerk(text, robot.dof())?);
    }
    let timing = TimingOptions {
        polyline_tolerance_rad: Some(0.01),
        ..TimingOptions::default()
    };
    let tcp = super::tcp_limits_of(
        ("--max-tcp-speed", args.max_tcp_speed),
        ("--max-tcp-accel", args.max_tcp_accel),
    )?;
    let result =
        motion_plan_timed_within(&model, &request, &options, &limits, &timing, tcp.as_ref());
    let TimedMotion {
        plan,
        trajectory: traj,
        attempts,
        timing_time_s,
    } = match result {
        Ok(p) => p,
        Err(e) => {
            return Err(match e {
                ScenePlanError::Motion(e) => motion_err(e),
                e => CliError::ScenePlan(e),
            });
        }
    };
    let n = robot.dof();
    let mut columns = vec!["time_s".to_string()];
    columns.extend(robot.joint_names().iter().map(|j| format!("{j}_rad")));
    columns.extend(robot.joint_names().iter().map(|j| format!("{j}_rad_s")));
    let rows = (0..traj.time_s.len())
        .map(|k| {
            let mut r = Vec::with_capacity(1 + 2 * n);
            r.push(traj.time_s[k]);
            r.extend(&traj.q_rad[k]);
            r.extend(&traj.qd_rad_s[k]);
            r
        })
        .collect();
    let trajectory_file = CsvFile {
        name: "joint_trajectory.csv".into(),
        columns,
        rows,
    };
    let csv = [joint_path_file(&robot, &plan.path_rad), trajectory_file];
    let files = match &args.mcap {
        None => write_csv_files(&args.out, &csv)?,
        Some(path) => {
            let samples: Vec<JointSampleRef<'_>> = (0..traj.time_s.len())
                .map(|k| JointSampleRef {
                    time_s: traj.time_s[k],
                    q_rad: &traj.q_rad[k],
                    qd_rad_s: &traj.qd_rad_s[k],
                })
                .collect();
            // The goal marker: the goal pose's position, or the tip at the goal joints.
            let goal_m = match &request.goal {
                Goal::Pose(p) => Some(p.translation.vector),
                Goal::Joints(q) => robot.fk(q).ok().map(|p| p.translation.vector),
            }
            .map(|t| [t.x, t.y, t.z]);
            let record = |staging: &Path| {
                record_joint_trajectory(&robot, &scene.obstacles, &samples, goal_m, staging)
            };
            write_csv_files_and_mcap(&args.out, &csv, Some((path, &record)))?
        }
    };
    let files: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "success": true,
                "planner": plan.planner,
                "planning_time_s": plan.planning_time_s,
                "simplify_time_s": plan.simplify_time_s,
                "timing_time_s": timing_time_s,
                "attempts": attempts,
                "waypoints": plan.path_rad.len(),
                "stages_dropped": plan.stages_dropped,
                "path_length_rad": plan.path_length_rad(),
                "duration_s": traj.duration_s,
                "min_clearance_m": plan.min_clearance_m,
                "files": files,
            })
        );
    } else {
        outln!(
            "planned by {}: {} waypoints, path length {:.3} rad, min clearance {:.4} m",
            plan.planner,
            plan.path_rad.len(),
            plan.path_length_rad(),
            plan.min_clearance_m.unwrap_or(f64::NAN)
        );
        outln!(
            "trajectory {:.3} s, {} samples every {} s",
            traj.duration_s,
            traj.time_s.len(),
            timing.period_s
        );
        outln!(
            "planning {:.2} ms, simplification {:.2} ms, timing {:.2} ms{}",
            plan.planning_time_s * 1e3,
            plan.simplify_time_s * 1e3,
            timing_time_s * 1e3,
            if attempts > 1 {
                format!(" (attempt {attempts}: the earlier paths failed a final check)")
            } else {
                String::new()
            }
        );
        for f in &files {
            outln!("wrote {f}");
        }
    }
    Ok(())
}

/// Arguments of `m2acd bench-mbm`.
#[derive(Debug, Clone, Args)]
pub struct BenchMbmArgs {
    /// Folder with MotionBenchMaker problems (`sceneNNNN.yaml` + `requestNNNN.yaml`), searched
    /// recursively; the family is the problem folder's name without its `_ROBOT` suffix.
    pub dir: PathBuf,
    #[command(flatten)]
    pub robot: MotionRobotArgs,
    /// Search time limit per problem, s.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub time_limit: f64,
    /// Seed of the planner's random streams (the same for every problem).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    pub seed: u64,
    /// Longest RRT-Connect extension, rad.
    #[arg(long, allow_negative_numbers = true, default_value_t = m2acd_planner::motion::RrtConnect::default().range_rad)]
    pub range: f64,
    /// Certify every tree edge as it is added, instead of only the edges of candidate paths
    /// (RRT-Connect without lazy edges; for comparison)
    #[arg(long)]
    pub eager_edges: bool,
    /// Base of RRT-Connect's Luby restarts, iterations (0: never restart).
    #[arg(long, allow_negative_numbers = true, default_value_t = m2acd_planner::motion::RrtConnect::default().restart_iterations)]
    pub restart_iterations: u64,
    /// RRT-Connect's dynamic-domain radius after a node's first failed extension, rad
    /// (0: no dynamic domain, plain uniform sampling; the smallest radius is 1 rad or this,
    /// whichever is less).
    #[arg(long, allow_negative_numbers = true, default_value_t = m2acd_planner::motion::rrt_connect::DynamicDomain::default().radius_rad)]
    pub domain_radius: f64,
    /// Let RRT-Connect's trees strictly take turns instead of growing the smaller one.
    #[arg(long)]
    pub no_balance: bool,
    /// The least a random shortcut must shorten the path by, rad (0: any shortening).
    #[arg(long, allow_negative_numbers = true, default_value_t = MotionOptions::default().shortcut_min_gain_rad)]
    pub shortcut_min_gain: f64,
    /// Joint step of the independent re-check of every returned path, rad (at least 0.0001).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.005)]
    pub recheck_step: f64,
    /// Output directory: `FAMILY/NNNN/joint_path.csv` per solved problem.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// One JSON line per problem, then one per family.
    #[arg(long)]
    pub json: bool,
}

/// A MotionBenchMaker problem on disk.
struct Problem {
    family: String,
    index: String,
    scene: PathBuf,
    request: PathBuf,
}

fn find_problems(dir: &Path, robot_name: &str, out: &mut Vec<Problem>) -> Result<(), CliError> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| CliError::Argument(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            find_problems(&p, robot_name, out)?;
            continue;
        }
        let Some(name) = p.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let Some(index) = name
            .strip_prefix("scene")
            .and_then(|n| n.strip_suffix(".yaml"))
        else {
            continue;
        };
        let request = p.with_file_name(format!("request{index}.yaml"));
        if !request.is_file() {
            return Err(CliError::Argument(format!(
                "{}: no {} beside it",
                p.display(),
                request.display()
            )));
        }
        let folder = dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let family = folder
            .strip_suffix(&format!("_{robot_name}"))
            .unwrap_or(folder)
            .to_string();
        out.push(Problem {
            family,
            index: index.to_string(),
            scene: p.clone(),
            request,
        });
    }
    Ok(())
}

/// Whether every segment of `path`, sampled so that no joint moves more than `step_rad`
/// between samples, has every sample free.
fn recheck(model: &CollisionModel, path: &[Vec<f64>], step_rad: f64) -> Result<bool, CliError> {
    let mut ws = model.workspace();
    let mut q = vec![0.0; model.dof()];
    for w in path.windows(2) {
        let max = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let n = ((max / step_rad).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            for ((v, a), b) in q.iter_mut().zip(&w[0]).zip(&w[1]) {
                *v = a + (b - a) * t;
            }
            if !model.is_valid(&mut ws, &q)? {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// The nearest-rank quantile of sorted values; `None` when there are none.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    Some(sorted[k])
}

/// A summary cell: milliseconds with 3 decimals, or `-` when no problem was solved.
fn ms_cell(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |s| format!("{:.3}", s * 1e3))
}

/// Runs `m2acd bench-mbm`.
pub fn run_bench_mbm(args: &BenchMbmArgs) -> Result<(), CliError> {
    // Finer than 0.1 mrad, a re-check visits millions of configurations per path.
    if !(args.recheck_step.is_finite() && args.recheck_step >= 1e-4) {
        return Err(CliError::Argument(format!(
            "--recheck-step must be >= 0.0001 rad, got {}",
            args.recheck_step
        )));
    }
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        return Err(CliError::Argument(format!(
            "--time-limit must be finite and > 0, got {}",
            args.time_limit
        )));
    }
    let robot = args.robot.robot()?;
    let options = args.robot.options()?;
    let mut problems = Vec::new();
    find_problems(&args.dir, robot.name(), &mut problems)?;
    if problems.is_empty() {
        return Err(CliError::Argument(format!(
            "{}: no sceneNNNN.yaml + requestNNNN.yaml problems found",
            args.dir.display()
        )));
    }
    let joints = robot.joint_names().to_vec();
    // The model is built once; each problem swaps its scene in.
    let base_model = CollisionModel::new(&robot, &Scene::new(), &options)?;
    let plan_options = MotionOptions {
        seed: args.seed,
        budget: Budget {
            time_limit_s: args.time_limit,
            ..Budget::default()
        },
        measure_clearance: false,
        planner: motion::RrtConnect {
            range_rad: args.range,
            lazy: !args.eager_edges,
            restart_iterations: args.restart_iterations,
            // Anything but 0 is a domain (a negative or NaN radius is refused by the planner).
            dynamic_domain: (args.domain_radius != 0.0).then(|| {
                let d = motion::rrt_connect::DynamicDomain::default();
                motion::rrt_connect::DynamicDomain {
                    radius_rad: args.domain_radius,
                    min_radius_rad: d.min_radius_rad.min(args.domain_radius),
                    ..d
                }
            }),
            balance: !args.no_balance,
        },
        shortcut_min_gain_rad: args.shortcut_min_gain,
        ..MotionOptions::default()
    };
    let g = args.shortcut_min_gain;
    if !(g.is_finite() && g >= 0.0) {
        return Err(CliError::Argument(format!(
            "--shortcut-min-gain must be finite and >= 0, got {g}"
        )));
    }
    // Bad search parameters are the command's fault, not each problem's.
    plan_options
        .planner
        .validate()
        .map_err(|e| CliError::Argument(format!("--range / --domain-radius: {e}")))?;
    // Per family: (problems, solvable, solved, planning times, simplification times, rechecks failed).
    type Family = (usize, usize, usize, Vec<f64>, Vec<f64>, usize);
    let mut families: Vec<(String, Family)> = Vec::new();
    for p in &problems {
        // Name the file: one bad problem among hundreds.
        let named = |path: &Path, e: m2acd_scene::SceneError| match e {
            m2acd_scene::SceneError::Io { .. } | m2acd_scene::SceneError::Syntax { .. } => {
                CliError::from(e)
            }
            e => CliError::Argument(format!("{}: {e}", path.display())),
        };
        let scene = Scene::from_file(&p.scene).map_err(|e| named(&p.scene, e))?;
        let req = MotionPlanRequest::from_file(&p.request).map_err(|e| named(&p.request, e))?;
        let model = base_model.with_scene(&scene)?;
        // A request for other joints is most often the wrong `--robot` (scr3 by default).
        let for_robot = |e: m2acd_scene::SceneError| {
            CliError::Argument(format!(
                "{}: {e} (the joints of --robot {}: {})",
                p.request.display(),
                args.robot.robot,
                joints.join(", ")
            ))
        };
        let request = MotionRequest {
            start_rad: req.start_for(&joints).map_err(for_robot)?,
            goal: Goal::Joints(req.goal_for(&joints).map_err(for_robot)?),
        };
        let result = motion::motion_plan(&model, &request, &plan_options);
        let slot = match families.iter().position(|(f, _)| *f == p.family) {
            Some(i) => i,
            None => {
                families.push((p.family.clone(), (0, 0, 0, Vec::new(), Vec::new(), 0)));
                families.len() - 1
            }
        };
        let fam = &mut families[slot].1;
        fam.0 += 1;
        let mut line = serde_json::json!({
            "family": p.family,
            "index": p.index,
        });
        match result {
            Ok(plan) => {
                let free = recheck(&model, &plan.path_rad, args.recheck_step)?;
                let file = match &args.out {
                    Some(out) => {
                        let dir = out.join(&p.family).join(&p.index);
                        let f = write_csv_files(&dir, &[joint_path_file(&robot, &plan.path_rad)])?;
                        serde_json::json!(f[0].display().to_string())
                    }
                    None => serde_json::Value::Null,
                };
                fam.1 += 1;
                fam.2 += 1;
                fam.3.push(plan.planning_time_s);
                fam.4.push(plan.simplify_time_s);
                if !free {
                    fam.5 += 1;
                }
                line["success"] = true.into();
                line["solvable"] = true.into();
                line["planner"] = plan.planner.into();
                line["planning_time_s"] = plan.planning_time_s.into();
                line["simplify_time_s"] = plan.simplify_time_s.into();
                line["iterations"] = plan.stats.iterations.into();
                line["collision_queries"] = plan.stats.collision_queries.into();
                line["rejected_edges"] = plan.stats.rejected_edges.into();
                line["rejected_samples"] = plan.stats.rejected_samples.into();
                line["nodes"] = plan.stats.nodes.into();
                line["waypoints"] = plan.path_rad.len().into();
                line["stages_dropped"] = plan.stages_dropped.into();
                line["path_length_rad"] = plan.path_length_rad().into();
                line["recheck_free"] = free.into();
                line["joint_path"] = file;
            }
            Err(e) => {
                let unsolvable = matches!(
                    e,
                    MotionError::StartInCollision(_) | MotionError::GoalInCollision(_)
                );
                if !unsolvable {
                    fam.1 += 1;
                }
                line["success"] = false.into();
                line["solvable"] = (!unsolvable).into();
                line["error"] = e.to_string().into();
                if let MotionError::NoPlan { elapsed_s, .. } = e {
                    line["planning_time_s"] = elapsed_s.into();
                }
                line["joint_path"] = serde_json::Value::Null;
            }
        }
        if args.json {
            outln!("{line}");
        } else if line["success"] != true || line["recheck_free"] == false {
            outln!(
                "{} {}: {}",
                p.family,
                p.index,
                line.get("error")
                    .and_then(|e| e.as_str())
                    .unwrap_or("path fails the re-check")
            );
        }
    }
    if !args.json {
        outln!(
            "{:<18} {:>8} {:>8} {:>8} {:>12} {:>12} {:>12} {:>12} {:>9}",
            "family",
            "problems",
            "solvable",
            "solved%",
            "plan_med_ms",
            "plan_p95_ms",
            "simp_med_ms",
            "simp_p95_ms",
            "recheck_x"
        );
    }
    for (name, (n, solvable, solved, mut plan_t, mut simp_t, bad)) in families {
        plan_t.sort_by(f64::total_cmp);
        simp_t.sort_by(f64::total_cmp);
        let pct = (solvable > 0).then(|| 100.0 * solved as f64 / solvable as f64);
        if args.json {
            outln!(
                "{}",
                serde_json::json!({
                    "summary": true,
                    "family": name,
                    "problems": n,
                    "solvable": solvable,
                    "solved": solved,
                    "success_pct": pct,
                    "planning_time_s": {"median": quantile(&plan_t, 0.5), "p95": quantile(&plan_t, 0.95)},
                    "simplify_time_s": {"median": quantile(&simp_t, 0.5), "p95": quantile(&simp_t, 0.95)},
                    "recheck_failed": bad,
                })
            );
        } else {
            outln!(
                "{:<18} {:>8} {:>8} {:>8} {:>12} {:>12} {:>12} {:>12} {:>9}",
                name,
                n,
                solvable,
                pct.map_or_else(|| "-".into(), |p| format!("{p:.1}")),
                ms_cell(quantile(&plan_t, 0.5)),
                ms_cell(quantile(&plan_t, 0.95)),
                ms_cell(quantile(&simp_t, 0.5)),
                ms_cell(quantile(&simp_t, 0.95)),
                bad
            );
        }
    }
    Ok(())
}
