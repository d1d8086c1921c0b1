//! `m2acd ik`: inverse kinematics. Prints the joint values and the solve's diagnostics as one
//! JSON object.

use clap::{Args, ValueEnum};
use m2acd_kinematics::{build_solver, IkOptions, SolverKind};

use super::{parse_list, pose_from, CliError, RobotArgs};

/// Which solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverChoice {
    /// `Scr3Decoupled` for SCR3-like chains, otherwise `NewtonMp`.
    Auto,
    /// Newton-MP on the full chain.
    Newton,
    /// The SCR3 decoupled solver.
    Decoupled,
}

/// Arguments of `m2acd ik`.
#[derive(Debug, Clone, Args)]
pub struct IkArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// TCP position in the base frame, m: `x,y,z`.
    #[arg(long, allow_hyphen_values = true)]
    pub position: String,
    /// TCP orientation as URDF roll,pitch,yaw (R = Rz Ry Rx), rad. Default: identity.
    #[arg(long, allow_hyphen_values = true)]
    pub rpy: Option<String>,
    /// TCP orientation as a quaternion `x,y,z,w`.
    #[arg(long, allow_hyphen_values = true)]
    pub quaternion: Option<String>,
    /// Seed joint values, comma separated, rad. Default: all zeros clamped into the limits.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<String>,
    /// Solver.
    #[arg(long, value_enum, default_value_t = SolverChoice::Auto)]
    pub solver: SolverChoice,
    /// Match the position only (Newton-MP).
    #[arg(long)]
    pub position_only: bool,
    /// Position tolerance, m.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1e-9)]
    pub tolerance_m: f64,
    /// Rotation tolerance, rad.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1e-9)]
    pub tolerance_rad: f64,
}

/// Runs `m2acd ik`.
pub fn run(args: &IkArgs) -> Result<(), CliError> {
    let robot = args.robot.load()?;
    let target = pose_from(
        &args.position,
        args.rpy.as_deref(),
        args.quaternion.as_deref(),
    )?;
    let seed = match &args.seed {
        Some(s) => {
            let seed = parse_list(s, "--seed")?;
            if seed.len() == robot.dof() {
                super::check_within_limits(&robot, &seed, "--seed")?;
            }
            seed
        }
        None => robot.neutral_q(),
    };
    let kind = match args.solver {
        SolverChoice::Auto => SolverKind::Auto,
        SolverChoice::Newton => SolverKind::NewtonMp,
        SolverChoice::Decoupled => SolverKind::Scr3Decoupled,
    };
    let options = IkOptions {
        position_tolerance_m: args.tolerance_m,
        rotation_tolerance_rad: args.tolerance_rad,
        position_only: args.position_only,
        ..IkOptions::default()
    };
    let (kind, solver) = build_solver(kind, &robot, &options).map_err(|e| {
        if args.position_only && kind == SolverKind::Scr3Decoupled {
            CliError::Argument("--position-only needs --solver newton".into())
        } else {
            CliError::Kinematics(e)
        }
    })?;
    let sol = solver.solve(&robot, &target, &seed)?;
    let out = serde_json::json!({
        "robot": robot.name(),
        "solver": if kind == SolverKind::Scr3Decoupled { "scr3-decoupled" } else { "newton-mp" },
        "q_rad": sol.q,
        "position_error_m": sol.position_error_m,
        "rotation_error_rad": sol.rotation_error_rad,
        "iterations": sol.iterations,
        "restarts": sol.restarts,
    });
    outln!("{out}");
    Ok(())
}
