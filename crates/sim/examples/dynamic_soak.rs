//! Soak test of the `Dynamic` mode: random actions, resets from the env's own RNG stream,
//! until `SimError::PhysicsDiverged` or a step budget. Prints the step of the first failure.
//! The loop is the one of `tests/dynamic_soak.rs` (`tests/support/soak.rs`).
//!
//! `cargo run -p m2acd-sim --example dynamic_soak -- SEED STEPS [SEEDS]` (the dev profile: its
//! debug assertions are what detect rapier's contact-graph corruption).

#[path = "../tests/support/soak.rs"]
mod support;

fn main() {
    let args: Vec<u64> = match std::env::args().skip(1).map(|a| a.parse()).collect() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("dynamic_soak: integer arguments SEED STEPS [SEEDS] expected ({e})");
            std::process::exit(2);
        }
    };
    let first_seed = args.first().copied().unwrap_or(0);
    let budget = args.get(1).copied().unwrap_or(100_000);
    let seeds = args.get(2).copied().unwrap_or(1);
    let t0 = std::time::Instant::now();
    let (mut total, mut failures) = (0u64, 0u64);
    for seed in first_seed..first_seed + seeds {
        match support::soak(seed, budget) {
            Ok(resets) => {
                total += budget;
                println!("seed {seed}: {budget} steps, {resets} resets, no failure");
            }
            Err((k, m)) => {
                failures += 1;
                total += k;
                println!("seed {seed}: PhysicsDiverged at step {k}: {m}");
            }
        }
    }
    println!(
        "{failures} failures in {total} steps ({:.1} s)",
        t0.elapsed().as_secs_f64()
    );
}
