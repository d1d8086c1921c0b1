//! `m2acd plan` and `m2acd replay`: a policy rollout, NURBS smoothing and a timed joint
//! trajectory, written to files (see `m2acd::output`).
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use m2acd::output::{write_plan, Format, McapProfile, McapRequest, SceneInfo};
use m2acd::plan::{replay, Plan, PlanError, PlanRequest, Smoothing, TrajectoryLimits};
use m2acd::policy::Policy;
use m2acd_kinematics::Robot;
use m2acd_planner::auto::{
    plan_in_scene, PlannerChoice, PolicyTiming, SceneOptions, ScenePlanError,
};
use m2acd_planner::motion::MotionError;
use m2acd_planner::timing::JointLimits;
use m2acd_scene::{Obstacle, Scene};
use m2acd_sim::{box_obstacles, TaskConfig};

use super::CliError;

/// Smoothing method of `--smooth`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SmoothArg {
    /// Interpolate `--keypoints` key points (the paper's method).
    Keypoints,
    /// Least-squares approximation within `--tolerance`.
    Approximate,
    /// Interpolate every raw point (keeps the jitter).
    None,
}

/// File format of `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Comma-separated values.
    Csv,
    /// JSON objects of columns.
    Json,
    /// The joint trajectory as a ROS 2 `control_msgs/action/FollowJointTrajectory` goal
    /// (`joint_trajectory.yaml`, for `ros2 action send_goal`); TCP paths as CSV.
    Ros2Yaml,
}

/// Channel profile of `--mcap-profile`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum McapProfileArg {
    /// ROS 2 bag (CDR, standard message types): ros2 bag, rosbags, Foxglove.
    Ros2,
    /// The older JSON channels (foxglove.* / m2acd.* schemas), Foxglove only.
    Json,
}

/// Options shared by `plan` and `replay`.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Policy directory with policy.json + policy.safetensors (default: the embedded policy;
    /// for `plan --scene` with obstacles, the embedded obstacle policy).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// How the raw TCP path is smoothed.
    #[arg(long, value_enum, default_value = "keypoints")]
    pub smooth: SmoothArg,
    /// Number of key points for `--smooth keypoints`.
    #[arg(long, allow_negative_numbers = true, default_value_t = 11)]
    pub keypoints: usize,
    /// Tolerance of `--smooth approximate`, m.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.002)]
    pub tolerance: f64,
    /// TCP speed limit of the output trajectory, m/s (default 0.25). For `plan` it bounds
    /// every trajectory written: the policy's TCP-timed path and the joint-timed ones
    /// (RRT-Connect's, the direct motion's, the policy's under `--policy-timing
    /// joint|simplified`), which are also within the joint limits.
    #[arg(long, allow_negative_numbers = true)]
    pub max_speed: Option<f64>,
    /// TCP acceleration limit of the output trajectory, m/s² (default 1.0; as `--max-speed`).
    #[arg(long, allow_negative_numbers = true)]
    pub max_accel: Option<f64>,
    /// Output directory of the trajectory files.
    #[arg(long, default_value = "m2acd-out")]
    pub out: PathBuf,
    /// Also record the episode and the trajectory to this MCAP file (a ROS 2 bag by default).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Channels of the `--mcap` recording.
    #[arg(long, value_enum, default_value = "ros2")]
    pub mcap_profile: McapProfileArg,
    /// Format of the trajectory files.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: FormatArg,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `m2acd plan`.
#[derive(Debug, Clone, Args)]
pub struct PlanArgs {
    /// Start TCP position X Y Z, m, base frame (required unless the `--scene` file has a
    /// `problem.start_m`, as `m2acd scene generate` writes).
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    pub start: Option<Vec<f64>>,
    /// Target TCP position X Y Z, m, base frame (required unless the `--scene` file has a
    /// `problem.target_m`).
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    pub target: Option<Vec<f64>>,
    /// Start tool orientation roll pitch yaw, rad (default: suction cup pointing down).
    #[arg(long, num_args = 3, value_names = ["R", "P", "Y"], allow_negative_numbers = true)]
    pub start_rpy: Option<Vec<f64>>,
    /// Obstacles (our JSON or a MoveIt PlanningScene YAML), in addition to the table.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// `auto` (the policy, RRT-Connect when its plan fails or collides), `policy` or
    /// `rrt-connect`.
    #[arg(long, default_value = "auto")]
    pub planner: String,
    /// RRT-Connect's search time limit, s.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub time_limit: f64,
    /// Seed of RRT-Connect's random streams.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    pub seed: u64,
    /// Policy rollouts before its plan is given up (`policy`, `auto`; 1 to 64): the first as
    /// the policy acts, the others with Gaussian noise on its actions (seeded by their index).
    #[arg(long, allow_negative_numbers = true, default_value_t = SceneOptions::default().policy_attempts)]
    pub policy_attempts: u32,
    /// How the policy's path is smoothed and timed: `tcp` (the paper's NURBS curve under
    /// `--max-speed` and `--max-accel`), `joint` (that curve's joint path timed again
    /// time-optimally under the joint limits, as RRT-Connect's is, and checked again; faster,
    /// still within `--max-speed` and `--max-accel`) or `simplified` (the rollout simplified and its
    /// corners rounded exactly as RRT-Connect's path, then timed as `joint`; the smoothest and
    /// fastest trajectories, a few ms more planning).
    #[arg(long, default_value = "tcp")]
    pub policy_timing: String,
    /// Limit the joint jerk of the joint-timed trajectories too (RRT-Connect's, and the
    /// policy's under `--policy-timing joint|simplified`), rad/s³: one value for every joint
    /// or one per joint. Planning then solves a conic programme (TOPP3) per timing, tens to
    /// hundreds of ms.
    #[arg(long, allow_hyphen_values = true)]
    pub max_jerk: Option<String>,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Arguments of `m2acd replay`.
#[derive(Debug, Clone, Args)]
pub struct ReplayArgs {
    /// Seed of the training-distribution episode.
    #[arg(long, allow_negative_numbers = true)]
    pub seed: u64,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// What `plan` adds to the report: which planner made the plan, and its clearance.
struct SceneReport<'a> {
    planner: &'static str,
    min_clearance_m: f64,
    policy_rejected: Option<&'a str>,
    policy_attempts: u32,
}

fn three(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

impl OutputArgs {
    fn policy(&self) -> Result<Policy, CliError> {
        self.policy_for(&Scene::new())
    }

    /// `--policy`, else the embedded policy for `scene`: the obstacle policy when it has
    /// obstacles, the free-space default otherwise.
    fn policy_for(&self, scene: &Scene) -> Result<Policy, CliError> {
        Ok(match &self.policy {
            Some(dir) => Policy::load_dir(dir)?,
            None if !scene.obstacles.is_empty() => m2acd::obstacle_policy()?,
            None => m2acd::default_policy()?,
        })
    }

    fn smoothing(&self) -> Smoothing {
        match self.smooth {
            SmoothArg::Keypoints => Smoothing::Keypoints(self.keypoints),
            SmoothArg::Approximate => Smoothing::Approximate {
                tolerance_m: self.tolerance,
            },
            SmoothArg::None => Smoothing::None,
        }
    }

    fn limits(&self) -> TrajectoryLimits {
        let defaults = TrajectoryLimits::default();
        TrajectoryLimits {
            tcp_max_speed_m_s: self.max_speed.unwrap_or(defaults.tcp_max_speed_m_s),
            tcp_max_accel_m_s2: self.max_accel.unwrap_or(defaults.tcp_max_accel_m_s2),
            ..defaults
        }
    }

    fn report(
        &self,
        policy: &Policy,
        plan: &Plan,
        scene: Option<&SceneReport<'_>>,
        scene_obstacles: &[Obstacle],
    ) -> Result<(), CliError> {
        let format = match self.format {
            FormatArg::Csv => Format::Csv,
            FormatArg::Json => Format::Json,
            FormatArg::Ros2Yaml => Format::Ros2Yaml,
        };
        let files = match &self.mcap {
            None => write_plan(plan, &self.out, format, None)?,
            Some(path) => {
                // The policy's task config (obstacles, success radius) and the planner's robot,
                // without building a second simulator (that cost ~20 ms, more than the plan).
                let config = match policy.env().get("task_config") {
                    Some(v) if !v.is_null() => serde_json::from_value::<TaskConfig>(v.clone())
                        .map_err(|e| PlanError::TaskConfig(e.to_string()))?,
                    _ => TaskConfig::default(),
                };
                let robot = Robot::scr3();
                // The markers show the task's own boxes and the `--scene` obstacles, not the
                // table the robot stands on (Foxglove draws a ground grid there).
                let mut obstacles = box_obstacles(&config.obstacles);
                obstacles.extend(scene_obstacles.iter().cloned());
                let request = McapRequest {
                    path,
                    profile: match self.mcap_profile {
                        McapProfileArg::Ros2 => McapProfile::Ros2,
                        McapProfileArg::Json => McapProfile::Json,
                    },
                    robot: &robot,
                    scene: SceneInfo {
                        obstacles: &obstacles,
                        target_radius_m: config.success_radius_m,
                    },
                };
                write_plan(plan, &self.out, format, Some(&request))?
            }
        };
        let d = &plan.diagnostics;
        let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
        if self.json {
            let out = serde_json::json!({
                "success": d.success,
                "steps": d.steps,
                "final_error_m": d.final_error_m,
                "path_length_m": d.path_length_m,
                "raw_path_length_m": d.raw_path_length_m,
                "g1_raw": d.g1_raw,
                "g1_smoothed": d.g1_smoothed,
                "max_joint_speed_rad_s": d.max_joint_speed_rad_s,
                "duration_s": d.duration_s,
                "slowdowns": d.slowdowns,
                "planning_time_s": d.planning_time_s,
                "files": names,
            });
            let mut out = out;
            if let Some(r) = scene {
                out["planner"] = r.planner.into();
                out["min_clearance_m"] = r.min_clearance_m.into();
                out["policy_rejected"] = r.policy_rejected.into();
                out["policy_attempts"] = r.policy_attempts.into();
            }
            outln!("{out}");
        } else {
            let verdict = if d.success {
                "reached"
            } else {
                "did NOT reach"
            };
            match scene {
                Some(r) if r.planner != "policy" => {
                    if let Some(why) = r.policy_rejected {
                        outln!("policy not used: {why}");
                    }
                    outln!(
                        "planned by {} (final error {:.2} mm)",
                        r.planner,
                        d.final_error_m * 1e3
                    );
                }
                Some(r) if r.policy_attempts > 1 => outln!(
                    "{verdict} the target in {} policy steps (final error {:.2} mm) on rollout {}, with action noise ({} did not do)",
                    d.steps,
                    d.final_error_m * 1e3,
                    r.policy_attempts,
                    match r.policy_attempts {
                        2 => "the first rollout".to_string(),
                        k => format!("the first {} rollouts", k - 1),
                    }
                ),
                _ => outln!(
                    "{verdict} the target in {} policy steps (final error {:.2} mm)",
                    d.steps,
                    d.final_error_m * 1e3
                ),
            }
            if let Some(r) = scene {
                outln!(
                    "planner {}, min clearance {:.1} mm",
                    r.planner,
                    r.min_clearance_m * 1e3
                );
            }
            outln!(
                "path {:.3} m (raw {:.3} m), G1 variation raw {:.4} -> smoothed {:.4}",
                d.path_length_m,
                d.raw_path_length_m,
                d.g1_raw,
                d.g1_smoothed
            );
            outln!(
                "trajectory {:.3} s, {} samples, max joint speed {:.3} rad/s; planned in {:.1} ms",
                d.duration_s,
                plan.joints.len(),
                d.max_joint_speed_rad_s,
                d.planning_time_s * 1e3
            );
            for n in &names {
                outln!("wrote {n}");
            }
        }
        Ok(())
    }
}

/// The `problem` object of a JSON scene file (`m2acd scene generate`), if it has one.
fn scene_problem(path: &std::path::Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut doc: serde_json::Value = serde_json::from_str(&text).ok()?;
    doc.get_mut("problem").map(serde_json::Value::take)
}

/// `given`, else `problem[key]` (three finite numbers), else an argument error naming `flag`.
fn point_or_problem(
    given: Option<&[f64]>,
    problem: Option<&serde_json::Value>,
    key: &str,
    flag: &str,
) -> Result<[f64; 3], CliError> {
    if let Some(v) = given {
        return Ok(three(v));
    }
    let Some(value) = problem.and_then(|p| p.get(key)) else {
        return Err(CliError::Argument(format!(
            "--{flag} X Y Z is required (or a --scene JSON file with `problem.{key}`, as `m2acd scene generate` writes)"
        )));
    };
    let x: Option<Vec<f64>> = value
        .as_array()
        .and_then(|a| a.iter().map(serde_json::Value::as_f64).collect());
    match x {
        Some(x) if x.len() == 3 => Ok(three(&x)),
        _ => Err(CliError::Argument(format!(
            "`problem.{key}` of the --scene file must be three numbers x, y, z in m, got {value} \
             (or give --{flag} X Y Z)"
        ))),
    }
}

/// Runs `m2acd plan`.
pub fn run_plan(args: &PlanArgs) -> Result<(), CliError> {
    super::with_json_failure(args.output.json, plan_command(args))
}

fn plan_command(args: &PlanArgs) -> Result<(), CliError> {
    let problem = match &args.scene {
        Some(p) if args.start.is_none() || args.target.is_none() => scene_problem(p),
        _ => None,
    };
    let start_m = point_or_problem(args.start.as_deref(), problem.as_ref(), "start_m", "start")?;
    let target_m = point_or_problem(
        args.target.as_deref(),
        problem.as_ref(),
        "target_m",
        "target",
    )?;
    let scene = match &args.scene {
        Some(p) => Scene::from_file(p)?,
        None => Scene::new(),
    };
    let policy = args.output.policy_for(&scene)?;
    let request = PlanRequest {
        start_m,
        start_rpy_rad: args.start_rpy.as_deref().map(three),
        target_m,
        smoothing: args.output.smoothing(),
        limits: args.output.limits(),
    };
    let planner: PlannerChoice = args.planner.parse().map_err(CliError::Argument)?;
    let policy_timing: PolicyTiming = args.policy_timing.parse().map_err(CliError::Argument)?;
    if args.policy_attempts == 0 {
        return Err(CliError::Argument(
            "--policy-attempts: at least 1 (the policy's own rollout), got 0".into(),
        ));
    }
    if args.policy_attempts > m2acd_planner::auto::MAX_POLICY_ATTEMPTS {
        return Err(CliError::Argument(format!(
            "--policy-attempts: at most {}, got {}",
            m2acd_planner::auto::MAX_POLICY_ATTEMPTS,
            args.policy_attempts
        )));
    }
    // Checked here, not only when RRT-Connect runs.
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        return Err(CliError::Argument(format!(
            "--time-limit must be finite and > 0, got {}",
            args.time_limit
        )));
    }
    let mut options = SceneOptions {
        planner,
        ..SceneOptions::default()
    };
    options.motion.seed = args.seed;
    options.motion.budget.time_limit_s = args.time_limit;
    options.policy_attempts = args.policy_attempts;
    options.policy_timing = policy_timing;
    // One pair of TCP limits for every trajectory `plan` writes: the policy's TCP-timed one and
    // the joint-timed ones (RRT-Connect's, the direct motion's, the policy's under
    // `--policy-timing joint|simplified`), the defaults included.
    options.joint_timed_tcp_limits = super::tcp_limits_of(
        ("--max-speed", Some(request.limits.tcp_max_speed_m_s)),
        ("--max-accel", Some(request.limits.tcp_max_accel_m_s2)),
    )?;
    if let Some(text) = &args.max_jerk {
        if policy_timing == PolicyTiming::Tcp && planner != PlannerChoice::RrtConnect {
            return Err(CliError::Argument(
                "--max-jerk limits the joint-timed trajectories; the policy's plan under \
                 --policy-timing tcp is timed along the TCP path: add --policy-timing joint or \
                 simplified, or --planner rrt-connect"
                    .into(),
            ));
        }
        let task = m2acd_planner::plan::task_for(&policy)?;
        let robot = task.robot();
        options.joint_limits = Some(
            JointLimits::from_robot(robot).with_max_jerk(super::parse_max_jerk(text, robot.dof())?),
        );
    }
    let result = plan_in_scene(&policy, &request, &scene, &options).map_err(|e| match e {
        // The fallback's goal is the target with the start's tool orientation (held along
        // every plan): say so, in the user's terms.
        ScenePlanError::Motion(MotionError::GoalUnreachable { .. }) => CliError::Argument(format!(
            "the target {:?} m with the start's tool orientation{} is unreachable ({e})",
            request.target_m,
            if args.start_rpy.is_some() {
                " (--start-rpy)"
            } else {
                " (tool down)"
            },
        )),
        e => CliError::ScenePlan(e),
    })?;
    args.output.report(
        &policy,
        &result.plan,
        Some(&SceneReport {
            planner: result.planner,
            min_clearance_m: result.min_clearance_m,
            policy_rejected: result.policy_rejected.as_deref(),
            policy_attempts: result.policy_attempts,
        }),
        &scene.obstacles,
    )
}

/// Runs `m2acd replay`.
pub fn run_replay(args: &ReplayArgs) -> Result<(), CliError> {
    super::with_json_failure(
        args.output.json,
        (|| {
            let policy = args.output.policy()?;
            let plan = replay(
                &policy,
                args.seed,
                &args.output.smoothing(),
                &args.output.limits(),
            )?;
            args.output.report(&policy, &plan, None, &[])
        })(),
    )
}
