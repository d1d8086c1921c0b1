//! Soak test of the `Dynamic` mode: random actions, resets from the env's own RNG stream,
//! until `SimError::PhysicsDiverged` or a step budget. Prints the step of the first failure.
//!
//! `cargo run --release -p m2acd-sim --example dynamic_soak -- SEED STEPS [SEEDS]`

use m2acd_sim::{ReachTask, SimError, TaskConfig};

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("integer arguments"))
        .collect();
    let first_seed = args.first().copied().unwrap_or(0);
    let budget = args.get(1).copied().unwrap_or(100_000);
    let seeds = args.get(2).copied().unwrap_or(1);
    let t0 = std::time::Instant::now();
    let mut total = 0u64;
    let mut failures = 0u64;
    for seed in first_seed..first_seed + seeds {
        let mut task = ReachTask::new(TaskConfig::default()).unwrap();
        task.reset(seed).unwrap();
        let mut rng = seed.wrapping_mul(0x9e3779b97f4a7c15) | 1;
        let mut resets = 0u64;
        let mut outcome = None;
        for k in 0..budget {
            let mut a = [0f32; 3];
            for v in &mut a {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                *v = (rng >> 40) as f32 / (1u64 << 23) as f32 - 1.0;
            }
            match task.step(a) {
                Ok(out) => {
                    if out.terminated || out.truncated {
                        task.reset_next().unwrap();
                        resets += 1;
                    }
                }
                Err(SimError::PhysicsDiverged(m)) => {
                    outcome = Some((k + 1, m));
                    break;
                }
                Err(e) => panic!("seed {seed} step {k}: {e}"),
            }
        }
        match outcome {
            Some((k, m)) => {
                failures += 1;
                total += k;
                println!("seed {seed}: PhysicsDiverged at step {k} after {resets} resets: {m}");
            }
            None => {
                total += budget;
                println!("seed {seed}: {budget} steps, {resets} resets, no failure");
            }
        }
    }
    println!(
        "{failures} failures in {total} steps ({:.1} s)",
        t0.elapsed().as_secs_f64()
    );
}
