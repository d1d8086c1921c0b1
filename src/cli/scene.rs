//! `m2acd scene generate`: one problem of a scene family (issue 13) as a JSON scene file.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use m2acd_sim::families::TEST_SEED_OFFSET;
use m2acd_sim::{Family, ProblemGenerator, TaskConfig};

use super::CliError;

/// `m2acd scene ...`
#[derive(Debug, Args)]
pub struct SceneArgs {
    #[command(subcommand)]
    command: SceneCommand,
}

#[derive(Debug, Subcommand)]
enum SceneCommand {
    /// Generate one reach problem among obstacles for the SCR3: a scene plus a start and target
    /// TCP position (tool down), both collision-free and reachable.
    Generate(GenerateArgs),
}

/// Arguments of `m2acd scene generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// `table_pick`, `wall`, `shelf`, `bin`, `cage` or `clutter`.
    #[arg(long)]
    family: String,
    /// The problem's seed; the same family and seed give the same problem. Seeds from
    /// 1000000000 on are the held-out test split that training never draws.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    seed: u64,
    /// Add 1000000000 to the seed: the problem of the held-out test split.
    #[arg(long)]
    test: bool,
    /// Output file (our JSON scene format with a `problem` object; `m2acd plan --scene` reads
    /// it). Printed to stdout when absent.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `m2acd scene ...`.
pub fn run(args: &SceneArgs) -> Result<(), CliError> {
    match &args.command {
        SceneCommand::Generate(g) => generate(g),
    }
}

fn generate(args: &GenerateArgs) -> Result<(), CliError> {
    let family = Family::ALL
        .into_iter()
        .find(|f| f.name() == args.family)
        .ok_or_else(|| {
            CliError::Argument(format!(
                "--family: unknown scene family `{}` (known: {})",
                args.family,
                Family::ALL.map(|f| f.name()).join(", ")
            ))
        })?;
    let seed = if args.test {
        args.seed
            .checked_add(TEST_SEED_OFFSET)
            .ok_or_else(|| CliError::Argument(format!("--seed {} --test overflows", args.seed)))?
    } else {
        args.seed
    };
    let generator = ProblemGenerator::new(&TaskConfig::kinematic())
        .map_err(|e| CliError::Argument(e.to_string()))?;
    let problem = generator
        .generate(family, seed)
        .map_err(|e| CliError::Argument(e.to_string()))?;
    let text = serde_json::to_string_pretty(&problem.to_json())
        .map_err(|e| CliError::Argument(e.to_string()))?
        + "\n";
    match &args.out {
        Some(path) => {
            m2acd::output::write_text_file(path, &text)?;
            let p = &problem;
            outln!(
                "{} seed {}: {} obstacle{}, start {:?} m, target {:?} m -> {}",
                family.name(),
                p.seed,
                p.scene.obstacles.len(),
                if p.scene.obstacles.len() == 1 {
                    ""
                } else {
                    "s"
                },
                p.start_m,
                p.target_m,
                path.display()
            );
        }
        None => out!("{text}"),
    }
    Ok(())
}
