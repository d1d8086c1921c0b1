//! Subcommands of the `m2acd` binary, one module each, and what they share.

/// `println!` for the subcommands' standard output, through [`write_stdout`]: a reader that
/// closes the pipe early (`m2acd bench-mbm … | head`) ends the program quietly instead of
/// panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}
/// `print!` through [`write_stdout`] (see [`outln!`]).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::write_stdout(format_args!($($arg)*))
    };
}

pub mod fk;
pub mod ik;
pub mod motion;
pub mod plan;
pub mod scene;

use std::io::Write;

use clap::Args;
use m2acd_kinematics::{KinematicsError, Robot};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// An error of a subcommand: printed as one line; exit code [`CliError::exit_code`].
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// From the kinematics crate.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// A malformed argument value.
    #[error("{0}")]
    Argument(String),
    /// A policy that cannot be loaded or used.
    #[error(transparent)]
    Policy(#[from] m2acd::policy::PolicyError),
    /// A plan that cannot be made.
    #[error(transparent)]
    Plan(#[from] m2acd::plan::PlanError),
    /// Output files that cannot be written.
    #[error(transparent)]
    Output(#[from] m2acd::output::OutputError),
    /// A scene or request file that cannot be read.
    #[error(transparent)]
    Scene(#[from] m2acd_scene::SceneError),
    /// A collision model that cannot be built.
    #[error(transparent)]
    Collision(#[from] m2acd_scene::CollisionError),
    /// A motion plan that cannot be made.
    #[error(transparent)]
    Motion(m2acd_planner::motion::MotionError),
    /// A plan among obstacles that cannot be made.
    #[error(transparent)]
    ScenePlan(#[from] m2acd_planner::auto::ScenePlanError),
}

impl CliError {
    /// 3 when a planner ran out of its budget without a plan, 1 for an internal error, 2 for
    /// everything else (bad input).
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Motion(m2acd_planner::motion::MotionError::NoPlan { .. }) => 3,
            CliError::Motion(m2acd_planner::motion::MotionError::Internal(_)) => 1,
            CliError::ScenePlan(m2acd_planner::auto::ScenePlanError::Internal(_)) => 1,
            CliError::ScenePlan(e) if !e.is_bad_input() => 3,
            _ => 2,
        }
    }
}

/// `result` as it is, after printing a failure as the one JSON object of `--json` when `json`
/// is set: `{"success": false, "error": …, "exit_code": …}` on stdout, beside the line on
/// stderr, so that a caller parsing stdout gets an object whatever happened.
pub fn with_json_failure(json: bool, result: Result<(), CliError>) -> Result<(), CliError> {
    if let (true, Err(e)) = (json, &result) {
        outln!(
            "{}",
            serde_json::json!({
                "success": false,
                "error": e.to_string().replace('\n', " "),
                "exit_code": e.exit_code(),
            })
        );
    }
    result
}

/// Which robot: `scr3`, `panda`, or a URDF file (its chain `--base` → `--tip`).
#[derive(Debug, Clone, Args)]
pub struct RobotArgs {
    /// `scr3`, `panda`, or the path of a URDF file (its chain: `--base`/`--tip`, by default the
    /// root link and the child of the last movable joint).
    #[arg(long, default_value = "scr3")]
    pub robot: String,
    /// Base link of a URDF file's chain.
    #[arg(long)]
    pub base: Option<String>,
    /// Tip link of a URDF file's chain.
    #[arg(long)]
    pub tip: Option<String>,
}

impl RobotArgs {
    /// Loads the robot ([`load_robot`]).
    pub fn load(&self) -> Result<Robot, CliError> {
        load_robot(&self.robot, self.base.as_deref(), self.tip.as_deref())
    }
}

/// The robot of `--robot` (`scr3`, `panda` or a URDF file) and its chain `--base` → `--tip`
/// (a URDF file's default: its root link and the child of its last movable joint). The
/// built-in robots have their own chains, so `--base`/`--tip` with them is an error rather
/// than ignored, and so is a chain without a movable joint.
pub fn load_robot(robot: &str, base: Option<&str>, tip: Option<&str>) -> Result<Robot, CliError> {
    let robot = match robot {
        "scr3" | "panda" => {
            if base.is_some() || tip.is_some() {
                return Err(CliError::Argument(format!(
                    "--base/--tip choose the chain of a URDF file; the built-in {robot} has its \
                     own (give its URDF file to choose another)"
                )));
            }
            if robot == "scr3" {
                Robot::scr3()
            } else {
                Robot::panda()
            }
        }
        path => {
            let xml = std::fs::read_to_string(path).map_err(|e| {
                CliError::Argument(format!(
                    "cannot read --robot {path} ({e}); --robot is scr3, panda or a URDF file"
                ))
            })?;
            let (base, tip) = match (base, tip) {
                (Some(b), Some(t)) => (b.to_string(), t.to_string()),
                (b, t) => {
                    let (db, dt) = Robot::default_chain(&xml)?;
                    (b.map_or(db, str::to_string), t.map_or(dt, str::to_string))
                }
            };
            let robot = Robot::from_urdf_str(&xml, &base, &tip)?;
            if robot.dof() == 0 {
                return Err(CliError::Argument(format!(
                    "--robot {path}: the chain {base} -> {tip} has no movable joint"
                )));
            }
            robot
        }
    };
    Ok(robot)
}

/// Each value of `q` (of `flag`; one per joint) is finite and within its joint's limits: else
/// a message naming the joint.
pub fn check_within_limits(robot: &Robot, q: &[f64], flag: &str) -> Result<(), CliError> {
    let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
    for (j, &v) in q.iter().enumerate() {
        if !v.is_finite() {
            return Err(CliError::Argument(format!(
                "{flag}: joint `{}` is non-finite ({v})",
                robot.joint_names()[j]
            )));
        }
        if v < lo[j] || v > hi[j] {
            return Err(CliError::Argument(format!(
                "{flag}: joint `{}` = {v} is outside its limits [{}, {}]",
                robot.joint_names()[j],
                lo[j],
                hi[j]
            )));
        }
    }
    Ok(())
}

/// Parses a comma-separated list of numbers (`what` names it in errors).
pub fn parse_list(text: &str, what: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| CliError::Argument(format!("{what}: `{}` is not a number", s.trim())))
        })
        .collect()
}

/// The TCP limits of two optional flags `(name, value)`, speed (m/s) then acceleration (m/s²),
/// each finite and > 0: `None` when neither is given, and a limit not given is none.
pub fn tcp_limits_of(
    speed: (&str, Option<f64>),
    accel: (&str, Option<f64>),
) -> Result<Option<m2acd_planner::auto::TcpLimits>, CliError> {
    for (flag, value) in [speed, accel] {
        if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(CliError::Argument(format!(
                "{flag} must be finite and > 0, got {v}"
            )));
        }
    }
    Ok(
        (speed.1.is_some() || accel.1.is_some()).then(|| m2acd_planner::auto::TcpLimits {
            max_speed_m_s: speed.1.unwrap_or(f64::INFINITY),
            max_accel_m_s2: accel.1.unwrap_or(f64::INFINITY),
        }),
    )
}

/// Parses `--max-jerk`: one jerk limit for every joint or one per joint (rad/s³), each finite
/// and positive.
pub fn parse_max_jerk(text: &str, dof: usize) -> Result<Vec<f64>, CliError> {
    let v = parse_list(text, "--max-jerk")?;
    if let Some(bad) = v.iter().find(|j| !(j.is_finite() && **j > 0.0)) {
        return Err(CliError::Argument(format!(
            "--max-jerk: {bad} is not a finite positive jerk limit (rad/s³)"
        )));
    }
    match v.len() {
        1 => Ok(vec![v[0]; dof]),
        n if n == dof => Ok(v),
        n => Err(CliError::Argument(format!(
            "--max-jerk: expected 1 value (every joint) or {dof} (one per joint), got {n}"
        ))),
    }
}

/// Parses a list of exactly `n` numbers.
pub fn parse_fixed(text: &str, what: &str, n: usize) -> Result<Vec<f64>, CliError> {
    let v = parse_list(text, what)?;
    if v.len() != n {
        return Err(CliError::Argument(format!(
            "{what}: expected {n} values, got {}",
            v.len()
        )));
    }
    Ok(v)
}

/// A pose as JSON: `position_m`, `quaternion_xyzw`, `rpy_rad` (URDF roll-pitch-yaw).
pub fn pose_json(t: &Isometry3<f64>) -> serde_json::Value {
    let p = t.translation.vector;
    let q = t.rotation.coords; // (x, y, z, w)
    let (r, pi, y) = t.rotation.euler_angles();
    let z = m2acd::output::unsigned_zero;
    serde_json::json!({
        "position_m": [z(p.x), z(p.y), z(p.z)],
        "quaternion_xyzw": [z(q.x), z(q.y), z(q.z), z(q.w)],
        "rpy_rad": [z(r), z(pi), z(y)],
    })
}

/// Builds a pose from a position (m) and either roll-pitch-yaw (rad) or a quaternion `x,y,z,w`.
pub fn pose_from(
    position: &str,
    rpy: Option<&str>,
    quaternion: Option<&str>,
) -> Result<Isometry3<f64>, CliError> {
    let p = parse_fixed(position, "--position", 3)?;
    let rotation = match (rpy, quaternion) {
        (Some(_), Some(_)) => {
            return Err(CliError::Argument(
                "give either --rpy or --quaternion, not both".into(),
            ))
        }
        (Some(rpy), None) => {
            let r = parse_fixed(rpy, "--rpy", 3)?;
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2])
        }
        (None, Some(quat)) => {
            let q = parse_fixed(quat, "--quaternion", 4)?;
            let raw = nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]);
            if raw.norm().is_nan() || raw.norm() <= 1e-9 {
                return Err(CliError::Argument(
                    "--quaternion: zero or non-finite".into(),
                ));
            }
            UnitQuaternion::from_quaternion(raw)
        }
        (None, None) => UnitQuaternion::identity(),
    };
    Ok(Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        rotation,
    ))
}

/// Writes to standard output and flushes it. A closed pipe (the reader has all it wants, as
/// `head` does) ends the program with exit code 0, as Unix tools end on `SIGPIPE`, whose
/// default the Rust runtime ignores; any other failure to write is reported on stderr with
/// exit code 1. Files the subcommand wrote are complete either way (they are renamed into
/// place whole).
pub fn write_stdout(args: std::fmt::Arguments<'_>) {
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("m2acd: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}
