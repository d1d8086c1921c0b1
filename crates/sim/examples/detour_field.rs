//! The cost of the reward's detour field: builds it for the first 20 problems of each scene
//! family (training split) with the default lattice and prints the mean build time and
//! lattice size. `cargo run --release -p m2acd-sim --example detour_field`.

use m2acd_sim::detour::DetourField;
use m2acd_sim::{ControlMode, Family, ReachTask, TaskConfig};

fn main() {
    let mut cfg = TaskConfig::obstacles(ControlMode::Kinematic);
    cfg.reward.detour_weight = 1.0;
    let task = ReachTask::new(cfg.clone()).expect("the obstacle task");
    let params = cfg.reward.detour_params();
    println!("| family | build ms (mean of 20) | lattice nodes (mean) | detour at the start m (median) |");
    println!("|---|---|---|---|");
    for f in Family::ALL {
        let problems: Vec<_> = (0..20)
            .map(|s| task.generator().generate(f, s).expect("a problem"))
            .collect();
        let models: Vec<_> = problems
            .iter()
            .map(|p| task.generator().model_with(&p.scene).expect("a model"))
            .collect();
        let (mut nodes, mut starts) = (0, vec![]);
        let t = std::time::Instant::now();
        for (p, m) in problems.iter().zip(&models) {
            if let Some(field) =
                DetourField::build(m, p.start_m, p.target_m, &cfg.workspace, &params).unwrap()
            {
                nodes += field.dims().iter().product::<usize>();
                starts.push(field.detour_m(p.start_m));
            }
        }
        let ms = t.elapsed().as_secs_f64() / 20.0 * 1e3;
        starts.sort_by(f64::total_cmp);
        let median = starts.get(starts.len() / 2).copied().unwrap_or(0.0);
        println!("| {} | {ms:.1} | {} | {median:.3} |", f.name(), nodes / 20);
    }
}
