//! `m2acd`: the command-line planner. A small clap dispatcher with one module per subcommand in
//! `src/cli/`. Errors print one line on stderr and exit with code 2 (bad input), 3 (no plan within the
//! time limit) or 1 (an internal error).

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Trajectory planning for 7-axis cobots (Newton-MP IK, M2ACD policies, NURBS smoothing).
#[derive(Debug, Parser)]
#[command(name = "m2acd", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Forward kinematics: the TCP pose for joint values.
    Fk(cli::fk::FkArgs),
    /// Inverse kinematics: joint values for a TCP pose.
    Ik(cli::ik::IkArgs),
    /// Plan from a start to a target TCP position with a trained policy, smoothed by NURBS.
    Plan(cli::plan::PlanArgs),
    /// Replay one training-distribution episode (by seed) with a policy; same outputs as plan.
    Replay(cli::plan::ReplayArgs),
    /// Plan a collision-free joint path among the obstacles of a scene (RRT-Connect).
    MotionPlan(cli::motion::MotionPlanArgs),
    /// Solve every MotionBenchMaker problem under a folder and summarise per family.
    BenchMbm(cli::motion::BenchMbmArgs),
    /// Scenes: generate reach problems among obstacles (`scene generate --family F --seed N`).
    Scene(cli::scene::SceneArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Help, version and a bare `m2acd` print clap's full text; a usage error is one line
        // (clap's first, without its usage block and tips), exit code 2 like all bad input.
        Err(e)
            if e.use_stderr()
                && e.kind() != clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand =>
        {
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("bad arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            eprintln!("m2acd: {first} (see --help)");
            return ExitCode::from(2);
        }
        Err(e) => e.exit(),
    };
    let result = match &cli.command {
        Command::Fk(args) => cli::fk::run(args),
        Command::Ik(args) => cli::ik::run(args),
        Command::Plan(args) => cli::plan::run_plan(args),
        Command::Replay(args) => cli::plan::run_replay(args),
        Command::MotionPlan(args) => cli::motion::run_motion_plan(args),
        Command::BenchMbm(args) => cli::motion::run_bench_mbm(args),
        Command::Scene(args) => cli::scene::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("m2acd: {}", e.to_string().replace('\n', " "));
            ExitCode::from(e.exit_code())
        }
    }
}
