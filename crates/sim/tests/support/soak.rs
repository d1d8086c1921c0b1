//! The `Dynamic`-mode soak loop shared by `tests/dynamic_soak.rs` and `examples/dynamic_soak.rs`
//! (included by both with `#[path]`): seeded random actions, episodes reset from the env's own RNG
//! stream, until `SimError::PhysicsDiverged` or a step budget.

use m2acd_sim::{ReachTask, SimError, TaskConfig};

/// Steps seeded random `Dynamic` episodes for `steps` env steps; `Ok(resets)`, or
/// `Err((step, message))` at the first `PhysicsDiverged`. Panics on any other error and on a
/// sampled start that is in contact.
pub fn soak(seed: u64, steps: u64) -> Result<u64, (u64, String)> {
    let mut task = ReachTask::new(TaskConfig::default()).unwrap();
    task.reset(seed).unwrap();
    let mut rng = seed.wrapping_mul(0x9e3779b97f4a7c15) | 1;
    let mut resets = 0;
    for k in 0..steps {
        let mut a = [0f32; 3];
        for v in &mut a {
            // xorshift64 -> uniform in [-1, 1)
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            *v = (rng >> 40) as f32 / (1u64 << 23) as f32 - 1.0;
        }
        match task.step(a) {
            Ok(out) => {
                if out.terminated || out.truncated {
                    task.reset_next().unwrap();
                    assert!(
                        !task.contacts().any(),
                        "seed {seed}: sampled start in contact"
                    );
                    resets += 1;
                }
            }
            Err(SimError::PhysicsDiverged(m)) => return Err((k + 1, m)),
            Err(e) => panic!("seed {seed} step {k}: {e}"),
        }
    }
    Ok(resets)
}
