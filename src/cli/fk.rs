//! `m2acd fk`: forward kinematics. Prints the TCP pose (base frame) as one JSON object.

use clap::Args;

use super::{parse_list, pose_json, CliError, RobotArgs};

/// Arguments of `m2acd fk`.
#[derive(Debug, Clone, Args)]
pub struct FkArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Joint values, comma separated, rad (m for prismatic joints), e.g. `0,0.6,0,1.2,0,0.9,0`;
    /// each within its joint's limits.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Also print every link's pose along the chain.
    #[arg(long)]
    pub links: bool,
}

/// Runs `m2acd fk`.
pub fn run(args: &FkArgs) -> Result<(), CliError> {
    let robot = args.robot.load()?;
    let q = parse_list(&args.q, "--q")?;
    // A wrong count is the kinematics' own message (it names both counts).
    if q.len() == robot.dof() {
        super::check_within_limits(&robot, &q, "--q")?;
    }
    let tcp = robot.fk(&q)?;
    let mut out = serde_json::json!({
        "robot": robot.name(),
        "frame": robot.link_names()[0],
        "tip": robot.link_names().last(),
        "q_rad": q,
        "tcp": pose_json(&tcp),
    });
    if args.links {
        let poses = robot.link_poses(&q)?;
        let links: serde_json::Map<String, serde_json::Value> = robot
            .link_names()
            .iter()
            .zip(&poses)
            .map(|(n, t)| (n.clone(), pose_json(t)))
            .collect();
        out["links"] = serde_json::Value::Object(links);
    }
    outln!("{out}");
    Ok(())
}
