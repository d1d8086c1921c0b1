//! `N` reach tasks stepped together on rayon's thread pool, with gymnasium 1.x `NEXT_STEP`
//! autoreset, writing into caller-provided buffers.
//!
//! Autoreset: the step that ends an episode returns its terminal observation and flags as
//! usual; the *next* `step` call resets that env from its own RNG stream (seeded by
//! [`VecEnv::reset`]), ignores its action and returns the reset observation with reward 0 and
//! both flags false. A run is therefore reproducible from its reset seeds and actions.
//! Parallelism: `step` uses the current rayon pool (wrap the call in `ThreadPool::install` to
//! choose the thread count); results do not depend on the number of threads.

use rayon::prelude::*;

use crate::config::TaskConfig;
use crate::observation::{ACTION_DIM, OBS_DIM};
use crate::task::{ReachTask, StepInfo};
use crate::SimError;

/// What one env's part of a parallel `step` produced, on its own cache line(s) so that the two
/// threads writing neighbouring envs never share one.
#[repr(align(64))]
#[derive(Default)]
struct Slot {
    needs_reset: bool,
    autoreset: bool,
    reward: f32,
    terminated: bool,
    truncated: bool,
    info: StepInfo,
    error: Option<SimError>,
}

/// A batch of [`ReachTask`]s.
pub struct VecEnv {
    envs: Vec<ReachTask>,
    /// Per-env scratch of `step` (and the pending-reset flag).
    slots: Vec<Slot>,
    infos: Vec<StepInfo>,
    autoreset: Vec<bool>,
}

fn check_len(name: &'static str, expected: usize, actual: usize) -> Result<(), SimError> {
    if expected == actual {
        Ok(())
    } else {
        Err(SimError::BufferLength {
            name,
            expected,
            actual,
        })
    }
}

impl VecEnv {
    /// `num_envs ≥ 1` copies of the task (SCR3).
    pub fn new(config: TaskConfig, num_envs: usize) -> Result<Self, SimError> {
        if num_envs == 0 {
            return Err(SimError::InvalidConfig("num_envs must be >= 1".into()));
        }
        let envs = (0..num_envs)
            .map(|_| ReachTask::new(config.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self::from_tasks(envs))
    }

    /// Wraps existing tasks (e.g. built with [`ReachTask::with_robot`]).
    pub fn from_tasks(envs: Vec<ReachTask>) -> Self {
        let n = envs.len();
        Self {
            envs,
            slots: (0..n).map(|_| Slot::default()).collect(),
            infos: vec![StepInfo::default(); n],
            autoreset: vec![false; n],
        }
    }

    /// Length of one env's observation (every env's must be the same; [`OBS_DIM`] for an
    /// empty batch).
    pub fn observation_dim(&self) -> usize {
        self.envs.first().map_or(OBS_DIM, |e| e.observation_dim())
    }

    fn check_dims(&self) -> Result<usize, SimError> {
        let d = self.observation_dim();
        if let Some(e) = self.envs.iter().find(|e| e.observation_dim() != d) {
            return Err(SimError::InvalidConfig(format!(
                "the envs' observations differ in length ({d} and {})",
                e.observation_dim()
            )));
        }
        Ok(d)
    }

    /// Number of envs.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// The envs (read-only).
    pub fn envs(&self) -> &[ReachTask] {
        &self.envs
    }

    /// Diagnostics of the last `step` per env (default for envs that were just reset).
    pub fn infos(&self) -> &[StepInfo] {
        &self.infos
    }

    /// Which envs were auto-reset (action ignored) by the last `step`.
    pub fn autoreset_mask(&self) -> &[bool] {
        &self.autoreset
    }

    /// Resets env `i` with `seeds[i]`; `obs_out` is `num_envs × observation_dim()`, row-major.
    pub fn reset(&mut self, seeds: &[u64], obs_out: &mut [f32]) -> Result<(), SimError> {
        let n = self.envs.len();
        let d = self.check_dims()?;
        check_len("seeds", n, seeds.len())?;
        check_len("obs_out", n * d, obs_out.len())?;
        self.envs
            .par_iter_mut()
            .zip(obs_out.par_chunks_mut(d))
            .zip(seeds.par_iter())
            .try_for_each(|((env, out), &seed)| -> Result<(), SimError> {
                out.copy_from_slice(env.reset(seed)?);
                Ok(())
            })?;
        self.slots.iter_mut().for_each(|s| s.needs_reset = false);
        self.autoreset.iter_mut().for_each(|v| *v = false);
        self.infos.iter_mut().for_each(|v| *v = StepInfo::default());
        Ok(())
    }

    /// Steps every env. `actions` is `num_envs × 3`; outputs are `num_envs × observation_dim()` and
    /// `num_envs`. A non-finite action anywhere is an error and no env is stepped.
    pub fn step(
        &mut self,
        actions: &[f32],
        obs_out: &mut [f32],
        reward_out: &mut [f32],
        terminated_out: &mut [bool],
        truncated_out: &mut [bool],
    ) -> Result<(), SimError> {
        let n = self.envs.len();
        let d = self.check_dims()?;
        check_len("actions", n * ACTION_DIM, actions.len())?;
        check_len("obs_out", n * d, obs_out.len())?;
        check_len("reward_out", n, reward_out.len())?;
        check_len("terminated_out", n, terminated_out.len())?;
        check_len("truncated_out", n, truncated_out.len())?;
        for (k, &v) in actions.iter().enumerate() {
            // Actions of envs about to auto-reset are ignored, but must still be finite
            // so that a NaN from the policy is never silently swallowed.
            if !v.is_finite() {
                return Err(SimError::NonFiniteAction { index: k, value: v });
            }
        }
        // One zip over the env and its slot (one job per env, no per-call allocation); the
        // results are scattered into the caller's buffers afterwards, in env order.
        self.envs
            .par_iter_mut()
            .zip(self.slots.par_iter_mut())
            .zip(obs_out.par_chunks_mut(d))
            .zip(actions.par_chunks(ACTION_DIM))
            .for_each(|(((env, slot), out), a)| {
                slot.error = None;
                if slot.needs_reset {
                    match env.reset_next() {
                        Ok(o) => out.copy_from_slice(o),
                        Err(e) => {
                            // The reset is retried by the next `step`.
                            slot.error = Some(e);
                            return;
                        }
                    }
                    slot.needs_reset = false;
                    slot.autoreset = true;
                    slot.info = StepInfo::default();
                    (slot.reward, slot.terminated, slot.truncated) = (0.0, false, false);
                    return;
                }
                slot.autoreset = false;
                match env.step([a[0], a[1], a[2]]) {
                    Ok(o) => {
                        out.copy_from_slice(env.observation());
                        slot.needs_reset = o.terminated || o.truncated;
                        slot.info = o.info;
                        (slot.reward, slot.terminated, slot.truncated) =
                            (o.reward, o.terminated, o.truncated);
                    }
                    Err(e) => slot.error = Some(e),
                }
            });
        for (i, slot) in self.slots.iter().enumerate() {
            self.autoreset[i] = slot.autoreset;
            if slot.error.is_none() {
                self.infos[i] = slot.info;
            }
        }
        // Outputs up to the first failed env (in env order), whose error is returned.
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if let Some(e) = slot.error.take() {
                return Err(e);
            }
            reward_out[i] = slot.reward;
            terminated_out[i] = slot.terminated;
            truncated_out[i] = slot.truncated;
        }
        Ok(())
    }
}
