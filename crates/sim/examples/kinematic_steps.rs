//! `Kinematic` steps of the reach task exactly as `benches/sim.rs`'s `sim_single_env/Kinematic`
//! runs them (same actions, resets from the env's own RNG), without criterion: for counting
//! instructions, which a loaded machine does not disturb.
//!
//! ```sh
//! cargo build -p m2acd-sim --example kinematic_steps
//! valgrind --tool=callgrind target/debug/examples/kinematic_steps 20000
//! ```
//!
//! Prints the wall time per step too (mean, and median and minimum over batches of 1,000).

use std::time::Instant;

use m2acd_sim::{ControlMode, ReachTask, TaskConfig};

/// The action sequence of `benches/sim.rs`.
fn actions(n: usize) -> Vec<[f32; 3]> {
    let mut s = 0x2545f4914f6cdd1du64;
    (0..n)
        .map(|_| {
            let mut a = [0f32; 3];
            for v in &mut a {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                *v = (s >> 40) as f32 / (1u64 << 23) as f32 - 1.0;
            }
            a
        })
        .collect()
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|v| v.parse().expect("number of steps"))
        .unwrap_or(100_000);
    let acts = actions(4096);
    let mut task = ReachTask::new(TaskConfig {
        mode: ControlMode::Kinematic,
        ..TaskConfig::default()
    })
    .unwrap();
    task.reset(1).unwrap();
    let (mut resets, mut contacts, mut k) = (0, 0, 0);
    let mut batches = Vec::new();
    let t0 = Instant::now();
    for _ in 0..n.div_ceil(1000) {
        let t = Instant::now();
        for _ in 0..1000 {
            let out = task.step(acts[k % acts.len()]).unwrap();
            k += 1;
            contacts += out.info.contacts.any() as usize;
            if out.terminated || out.truncated {
                task.reset_next().unwrap();
                resets += 1;
            }
        }
        batches.push(t.elapsed().as_secs_f64() / 1000.0);
    }
    let mean = t0.elapsed().as_secs_f64() / k as f64;
    batches.sort_by(f64::total_cmp);
    println!(
        "{k} steps, {resets} resets, {contacts} steps in contact: {:.2} µs per step (batches: median {:.2}, min {:.2})",
        mean * 1e6,
        batches[batches.len() / 2] * 1e6,
        batches[0] * 1e6
    );
}
