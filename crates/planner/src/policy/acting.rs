//! Acting: the deterministic action of a loaded policy (no exploration noise at planning time),
//! by the rule its algorithm prescribes (see the [`crate::policy`] module docs).

use super::mlp::Mlp;
use super::{Policy, PolicyError};

/// How a policy turns an observation into an action (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActingRule {
    /// The paper's Eq. 8: each actor's action scored by `Q1 + Q2`, the higher score wins.
    M2acdEq8,
    /// DARC: `a_1` if `Q1(s, a_1) ≥ Q2(s, a_2)` else `a_2`.
    Darc,
    /// The single actor `actor1`.
    Actor,
}

/// Scratch buffers of one forward pass.
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    pub(super) obs: Vec<f32>,
    pub(super) critic_in: Vec<f32>,
    pub(super) a: Vec<f32>,
    pub(super) b: Vec<f32>,
    pub(super) action1: Vec<f32>,
    pub(super) action2: Vec<f32>,
}

impl Policy {
    /// The deterministic action for `observation`, written into `action` (clipped to the
    /// action box). Allocates nothing.
    pub fn act(&self, observation: &[f32], action: &mut [f32]) -> Result<(), PolicyError> {
        let obs_dim = self.observation_dim();
        let act_dim = self.action_dim();
        if action.len() != act_dim {
            return Err(PolicyError::BadActionBuffer {
                expected: act_dim,
                got: action.len(),
            });
        }
        if observation.len() != obs_dim || observation.iter().any(|v| !v.is_finite()) {
            return Err(PolicyError::BadObservation {
                expected: obs_dim,
                got: observation.len(),
            });
        }
        let mut guard = self.scratch.borrow_mut();
        let s = &mut *guard;
        match &self.normalization {
            Some((mean, std)) => {
                for i in 0..obs_dim {
                    s.obs[i] = (observation[i] - mean[i]) / std[i];
                }
            }
            None => s.obs.copy_from_slice(observation),
        }
        let out = self.actor1.forward(&s.obs, &mut s.a, &mut s.b);
        s.action1.copy_from_slice(out);
        let chosen_first = match self.rule {
            ActingRule::Actor => true,
            ActingRule::M2acdEq8 | ActingRule::Darc => {
                let (actor2, c1, c2) = (
                    self.actor2.as_ref().expect("checked at load"),
                    self.critic1.as_ref().expect("checked at load"),
                    self.critic2.as_ref().expect("checked at load"),
                );
                let out = actor2.forward(&s.obs, &mut s.a, &mut s.b);
                s.action2.copy_from_slice(out);
                s.critic_in[..obs_dim].copy_from_slice(&s.obs);
                let Scratch {
                    critic_in,
                    a,
                    b,
                    action1,
                    action2,
                    ..
                } = s;
                let mut q = |critic: &Mlp, action: &[f32]| -> f32 {
                    critic_in[obs_dim..].copy_from_slice(action);
                    critic.forward(critic_in, a, b)[0]
                };
                if self.rule == ActingRule::M2acdEq8 {
                    let score1 = q(c1, action1) + q(c2, action1);
                    let score2 = q(c1, action2) + q(c2, action2);
                    score1 >= score2
                } else {
                    q(c1, action1) >= q(c2, action2)
                }
            }
        };
        let src = if chosen_first { &s.action1 } else { &s.action2 };
        for (dst, v) in action.iter_mut().zip(src) {
            *dst = v.clamp(self.action_low, self.action_high);
        }
        Ok(())
    }
}
