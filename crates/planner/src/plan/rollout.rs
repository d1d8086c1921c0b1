//! Step 2, the **rollout**: the policy acts (deterministically) until success, termination or
//! `max_steps`; the TCP positions after every step, start included, are the raw path.

use m2acd_sim::ReachTask;
use nalgebra::Vector3;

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

/// Rolls `policy` out in `task` from its current state.
pub(super) fn run(policy: &Policy, task: &mut ReachTask) -> Result<Rollout, PlanError> {
    let mut frames = vec![frame(task, 0.0, [0.0; 3], false, false)];
    let mut raw = vec![task.tcp_position_m()];
    let mut action = [0.0f32; 3];
    let mut steps = 0;
    let success = loop {
        policy.act(task.observation(), &mut action)?;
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
