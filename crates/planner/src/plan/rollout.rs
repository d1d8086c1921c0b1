//! Step 2, the **rollout**: the policy acts (deterministically) until success, termination or
//! `max_steps`; the TCP positions after every step, start included, are the raw path.

use m2acd_sim::ReachTask;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{PlanError, RolloutFrame};
use crate::policy::Policy;

/// What a rollout produced.
pub(super) struct Rollout {
    /// Every frame, the start first.
    pub frames: Vec<RolloutFrame>,
    /// The TCP positions, m (`base` frame), start first.
    pub raw: Vec<[f64; 3]>,
    /// The episode ended in success.
    pub success: bool,
    /// Policy steps taken.
    pub steps: usize,
}

/// Gaussian noise on the policy's actions, for the rollouts after the first one of a plan
/// among obstacles ([`crate::auto::SceneOptions::policy_attempts`]).
///
/// Each action becomes `a_t = clip(π(s_t) + σ·ε_t, −1, 1)` per component, with `ε_t ~ N(0, I)`
/// drawn from a ChaCha8 stream seeded by `seed` (Box–Muller), so a noisy rollout is as
/// deterministic as the policy's own. Action units: 1 is the task's `max_step_m` per step.
///
/// Why: a deterministic policy that stops against an obstacle (the safety filter holding the
/// tool) stops there every time; the same policy with the exploration it was trained with,
/// stronger, leaves most such stalls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionNoise {
    /// Seed of the noise stream.
    pub seed: u64,
    /// Standard deviation `σ` of every component, action units (1 = `max_step_m`).
    pub std: f32,
}

/// A stream of independent standard normal samples (Box–Muller on a seeded ChaCha8 stream).
pub(crate) struct Normal {
    rng: ChaCha8Rng,
    spare: Option<f32>,
}

impl Normal {
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// The next sample: `√(−2 ln u₁)·(cos 2πu₂, sin 2πu₂)` gives two, the second kept.
    pub(crate) fn sample(&mut self) -> f32 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u₁ in (0, 1]: ln u₁ is finite.
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some((r * s) as f32);
        (r * c) as f32
    }
}

/// How a rollout departs from the policy acting alone until the episode ends (the default:
/// it does not).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RolloutRule {
    /// Gaussian noise on the policy's actions.
    pub noise: Option<ActionNoise>,
    /// Stop, unsuccessful, once the joints have stood still — bit for bit the same angles —
    /// for this many consecutive steps: the policy pushes against an obstacle, the safety
    /// filter holds the tool, and a deterministic policy then stays (of the 600 validation
    /// problems, no rollout of the embedded obstacle policy that reached its target had stood
    /// still for even 5 steps; 97 of the 117 that did not had, for 10 or more).
    pub give_up_still_steps: Option<u32>,
}

/// Rolls `policy` out in `task` from its current state, under `rule`.
pub(super) fn run(
    policy: &Policy,
    task: &mut ReachTask,
    rule: &RolloutRule,
) -> Result<Rollout, PlanError> {
    let mut frames = vec![frame(task, 0.0, [0.0; 3], false, false)];
    let mut raw = vec![task.tcp_position_m()];
    let mut action = [0.0f32; 3];
    let mut steps = 0;
    let mut normal = rule.noise.map(|n| (Normal::new(n.seed), n.std));
    // The joints before the current run of still steps, and its length.
    let mut still_q = task.joint_positions_rad().to_vec();
    let mut still_steps = 0u32;
    let success = loop {
        policy.act(task.observation(), &mut action)?;
        if let Some((normal, std)) = normal.as_mut() {
            for a in &mut action {
                *a = (*a + *std * normal.sample()).clamp(-1.0, 1.0);
            }
        }
        let out = task.step(action)?;
        steps += 1;
        raw.push(task.tcp_position_m());
        let success = out.info.success;
        frames.push(frame(
            task,
            out.info.reward.total,
            action,
            success,
            out.info.collided,
        ));
        if out.terminated || out.truncated {
            break success;
        }
        if let Some(limit) = rule.give_up_still_steps {
            if task.joint_positions_rad() == still_q.as_slice() {
                still_steps += 1;
                if still_steps >= limit {
                    break false;
                }
            } else {
                still_steps = 0;
                still_q.copy_from_slice(task.joint_positions_rad());
            }
        }
    };

    Ok(Rollout {
        frames,
        raw,
        success,
        steps,
    })
}

fn frame(
    task: &ReachTask,
    reward: f64,
    action: [f32; 3],
    success: bool,
    collided: bool,
) -> RolloutFrame {
    let tcp = task.tcp_pose();
    let t = task.target_m();
    let p = tcp.translation.vector;
    RolloutFrame {
        time_s: task.time_s(),
        q_rad: task.joint_positions_rad().to_vec(),
        qd_rad_s: task.joint_velocities_rad_s().to_vec(),
        link_poses: task.link_poses(),
        tcp,
        reward,
        action,
        distance_m: (p - Vector3::from(t)).norm(),
        success,
        collided,
    }
}

#[cfg(test)]
mod tests {
    use super::Normal;

    /// The Box–Muller stream against N(0, 1): mean, variance, the share within one standard
    /// deviation (erf(1/√2) = 0.682689) and the fourth moment (3), on 200k samples; and the
    /// same seed gives the same stream.
    #[test]
    fn the_noise_is_standard_normal_and_seeded() {
        let n = 200_000;
        let mut g = Normal::new(7);
        let z: Vec<f64> = (0..n).map(|_| g.sample() as f64).collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let m4 = z.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n as f64;
        let within = z.iter().filter(|v| v.abs() < 1.0).count() as f64 / n as f64;
        // Standard errors: mean 1/√n = 0.0022, variance √(2/n) = 0.0032, share 0.001,
        // fourth moment √(96/n) = 0.022; bounds at about 4 of them.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.013, "variance {var}");
        assert!(
            (within - 0.682_689).abs() < 0.005,
            "share within 1σ {within}"
        );
        assert!((m4 - 3.0).abs() < 0.09, "fourth moment {m4}");
        let mut a = Normal::new(7);
        let mut b = Normal::new(7);
        let mut c = Normal::new(8);
        let sa: Vec<u32> = (0..64).map(|_| a.sample().to_bits()).collect();
        let sb: Vec<u32> = (0..64).map(|_| b.sample().to_bits()).collect();
        let sc: Vec<u32> = (0..64).map(|_| c.sample().to_bits()).collect();
        assert_eq!(sa, sb);
        assert_ne!(sa, sc);
    }
}
