//! The reach task's rewards: the paper's two-stage reward (TSR) and the two ablations.
//!
//! # TSR, as implemented here (paper Eq. 12, 20–22 and the three reward rules)
//!
//! Let `d` be the TCP–target distance after the step and `d_prev` before it (metres, base frame).
//!
//! * **Capture weight (Eq. 20).** `ρ_d = (r_max − d)² / (r_max − r_min)²` for
//!   `r_min < d < r_max`, `ρ_d = 1` for `d ≤ r_min`, `ρ_d = 0` for `d ≥ r_max`.
//!   The paper calls it a capture probability; its Eq. 12/22 `R = ρ_min·R_near + ρ_max·R_approaching`
//!   weights the close term by it. We read `ρ_min := ρ_d` and `ρ_max := 1 − ρ_d`, so the two
//!   stages blend continuously: far from the target only the approach term counts, inside
//!   `r_min` only the close term.
//! * **Approach term `R_approaching`** (progress toward the target):
//!   `clip((d_prev − d) / approach_scale_m, −1, 1)`, `approach_scale_m` defaulting to the maximal
//!   Cartesian step so that a full step straight at the target earns ≈ 1.
//! * **Close term `R_near`** (precision near the target): the same progress measured on a finer
//!   scale, `clip((d_prev − d) / close_scale_m, −1, 1)`, so that millimetre corrections near the
//!   target are as visible to the agent as centimetre moves far from it. Both terms are
//!   differences of a potential (`−d / scale`), i.e. potential-based shaping: hovering near the
//!   target earns nothing, only reaching it does (this is Eq. 21's "reached the grasping position"
//!   criterion, read as the Euclidean `d ≤ success_radius_m` and paid as `success_bonus`).
//! * **Rules.** (1) leaving the workspace: `workspace_penalty` (the maximum penalty, −1 by
//!   default) and termination; (2) not reaching the target within `max_steps`: `timeout_penalty`
//!   on the truncating step; (3) ordinary motion: nothing beyond the two terms above.
//!   A contact between the robot and the table, an obstacle or a non-adjacent link of itself
//!   (from rapier's narrow phase) costs `collision_penalty` per step in contact.
//!
//! Per-step shaping lies in [−1, 1]; the terminal bonus and penalties are added on top.
//!
//! # Ablations (paper Table 4, "M2ACD without TSR")
//! * `Dense`: `−d / dense_scale_m` (default 1 m, i.e. −distance in metres), plus the success
//!   bonus and the workspace penalty.
//! * `Sparse`: `0` on the step that reaches the target, `−1` otherwise.

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Which reward function an episode is scored with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// The paper's two-stage reward (default).
    #[default]
    Tsr,
    /// Negative distance.
    Dense,
    /// 0 on success, −1 otherwise.
    Sparse,
}

impl std::str::FromStr for RewardKind {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "tsr" => Ok(Self::Tsr),
            "dense" => Ok(Self::Dense),
            "sparse" => Ok(Self::Sparse),
            other => Err(SimError::InvalidConfig(format!(
                "unknown reward kind `{other}` (expected tsr, dense or sparse)"
            ))),
        }
    }
}

/// Every reward coefficient, with the defaults documented per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RewardConfig {
    /// Reward function (default `Tsr`).
    pub kind: RewardKind,
    /// `r_min` of Eq. 20 in metres: inside it the capture weight is 1 (default 0.03 m).
    pub r_min_m: f64,
    /// `r_max` of Eq. 20 in metres: outside it the capture weight is 0 (default 0.12 m).
    pub r_max_m: f64,
    /// Distance change that earns a full approach reward of 1 (default 0.02 m = `max_step_m`).
    pub approach_scale_m: f64,
    /// Distance change that earns a full close reward of 1 (default 0.005 m).
    pub close_scale_m: f64,
    /// Bonus on the step that reaches the target (default 1.0; TSR and Dense).
    pub success_bonus: f64,
    /// Rule (1): penalty for leaving the workspace, which also terminates (default −1.0).
    pub workspace_penalty: f64,
    /// Rule (2): penalty on the step that truncates the episode (default −0.5; TSR only).
    pub timeout_penalty: f64,
    /// Penalty per step in which the robot touches the table, an obstacle or itself (default −0.5).
    pub collision_penalty: f64,
    /// `Dense`: the distance that costs 1 per step, in metres (default 1.0 m).
    pub dense_scale_m: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            kind: RewardKind::Tsr,
            r_min_m: 0.03,
            r_max_m: 0.12,
            approach_scale_m: 0.02,
            close_scale_m: 0.005,
            success_bonus: 1.0,
            workspace_penalty: -1.0,
            timeout_penalty: -0.5,
            collision_penalty: -0.5,
            dense_scale_m: 1.0,
        }
    }
}

impl RewardConfig {
    /// Checks ranges: `0 < r_min < r_max`, positive scales, finite bonus/penalties,
    /// penalties ≤ 0 and bonus ≥ 0.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |m: &str| Err(SimError::InvalidConfig(format!("reward: {m}")));
        let all = [
            self.r_min_m,
            self.r_max_m,
            self.approach_scale_m,
            self.close_scale_m,
            self.success_bonus,
            self.workspace_penalty,
            self.timeout_penalty,
            self.collision_penalty,
            self.dense_scale_m,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return bad("all coefficients must be finite");
        }
        if !(self.r_min_m > 0.0 && self.r_min_m < self.r_max_m) {
            return bad("need 0 < r_min_m < r_max_m");
        }
        if self.approach_scale_m <= 0.0 || self.close_scale_m <= 0.0 || self.dense_scale_m <= 0.0 {
            return bad("scales must be positive");
        }
        if self.success_bonus < 0.0 {
            return bad("success_bonus must be >= 0");
        }
        if self.workspace_penalty > 0.0
            || self.timeout_penalty > 0.0
            || self.collision_penalty > 0.0
        {
            return bad("penalties must be <= 0");
        }
        Ok(())
    }

    /// The capture weight `ρ_d` of Eq. 20 at TCP–target distance `distance_m`, in [0, 1].
    pub fn capture_weight(&self, distance_m: f64) -> f64 {
        if distance_m <= self.r_min_m {
            1.0
        } else if distance_m >= self.r_max_m {
            0.0
        } else {
            let num = self.r_max_m - distance_m;
            let den = self.r_max_m - self.r_min_m;
            (num * num) / (den * den)
        }
    }

    /// Scores one step. Pure: the same [`StepEvents`] always give the same [`RewardBreakdown`].
    pub fn evaluate(&self, ev: &StepEvents) -> RewardBreakdown {
        let mut b = RewardBreakdown {
            capture_weight: self.capture_weight(ev.distance_m),
            ..RewardBreakdown::default()
        };
        match self.kind {
            RewardKind::Tsr => {
                let delta = ev.prev_distance_m - ev.distance_m;
                b.approach = (delta / self.approach_scale_m).clamp(-1.0, 1.0);
                b.close = (delta / self.close_scale_m).clamp(-1.0, 1.0);
                // Eq. 22 with ρ_min = ρ_d, ρ_max = 1 − ρ_d.
                b.shaping = b.capture_weight * b.close + (1.0 - b.capture_weight) * b.approach;
                if ev.success {
                    b.terminal += self.success_bonus;
                }
                if ev.left_workspace {
                    b.terminal += self.workspace_penalty;
                }
                if ev.timed_out && !ev.success && !ev.left_workspace {
                    b.terminal += self.timeout_penalty;
                }
                if ev.collided {
                    b.collision = self.collision_penalty;
                }
            }
            RewardKind::Dense => {
                b.shaping = -ev.distance_m / self.dense_scale_m;
                if ev.success {
                    b.terminal += self.success_bonus;
                }
                if ev.left_workspace {
                    b.terminal += self.workspace_penalty;
                }
            }
            RewardKind::Sparse => {
                b.shaping = if ev.success { 0.0 } else { -1.0 };
            }
        }
        b.total = b.shaping + b.terminal + b.collision;
        b
    }
}

/// What happened in one step, as far as the reward is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepEvents {
    /// TCP–target distance before the step, metres.
    pub prev_distance_m: f64,
    /// TCP–target distance after the step, metres.
    pub distance_m: f64,
    /// `distance_m <= success_radius_m`.
    pub success: bool,
    /// The TCP left the workspace bounds (rule 1).
    pub left_workspace: bool,
    /// This step hit `max_steps` (rule 2).
    pub timed_out: bool,
    /// A robot contact with the table, an obstacle or itself.
    pub collided: bool,
}

/// The reward of one step and its parts (diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardBreakdown {
    /// Eq. 20 capture weight `ρ_d` after the step.
    pub capture_weight: f64,
    /// `R_approaching` (TSR only).
    pub approach: f64,
    /// `R_near` (TSR only).
    pub close: f64,
    /// The per-step part in [−1, 1] (Eq. 22 for TSR).
    pub shaping: f64,
    /// Success bonus and workspace/timeout penalties.
    pub terminal: f64,
    /// Collision penalty.
    pub collision: f64,
    /// `shaping + terminal + collision`: the reward the agent gets.
    pub total: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(prev: f64, d: f64) -> StepEvents {
        StepEvents {
            prev_distance_m: prev,
            distance_m: d,
            ..StepEvents::default()
        }
    }

    #[test]
    fn capture_weight_follows_eq20() {
        let c = RewardConfig::default();
        assert_eq!(c.capture_weight(0.0), 1.0);
        assert_eq!(c.capture_weight(c.r_min_m), 1.0);
        assert_eq!(c.capture_weight(c.r_max_m), 0.0);
        assert_eq!(c.capture_weight(1.0), 0.0);
        let mid = 0.5 * (c.r_min_m + c.r_max_m);
        assert!((c.capture_weight(mid) - 0.25).abs() < 1e-12);
        // monotone decreasing
        let mut last = 2.0;
        for i in 0..100 {
            let w = c.capture_weight(i as f64 * 0.002);
            assert!(w <= last);
            last = w;
        }
    }

    #[test]
    fn tsr_rewards_progress_and_punishes_retreat() {
        let c = RewardConfig::default();
        let fwd = c.evaluate(&ev(0.40, 0.38));
        let back = c.evaluate(&ev(0.38, 0.40));
        let still = c.evaluate(&ev(0.40, 0.40));
        assert!((fwd.total - 1.0).abs() < 1e-9, "{fwd:?}");
        assert!((back.total + 1.0).abs() < 1e-9);
        assert_eq!(still.total, 0.0);
        // near the target the close term dominates: 2 mm progress is worth more than far away
        let near = c.evaluate(&ev(0.012, 0.010));
        let far = c.evaluate(&ev(0.402, 0.400));
        assert!(near.total > 3.0 * far.total, "{near:?} {far:?}");
    }

    #[test]
    fn tsr_shaping_stays_in_unit_range_and_terminals_add() {
        let c = RewardConfig::default();
        for i in 0..200 {
            for j in 0..200 {
                let b = c.evaluate(&ev(i as f64 * 0.003, j as f64 * 0.003));
                assert!((-1.0..=1.0).contains(&b.shaping), "{b:?}");
            }
        }
        let mut e = ev(0.012, 0.008);
        e.success = true;
        let s = c.evaluate(&e);
        assert!(s.total > 1.0);
        let mut e = ev(0.3, 0.3);
        e.left_workspace = true;
        assert_eq!(c.evaluate(&e).total, -1.0);
        let mut e = ev(0.3, 0.3);
        e.timed_out = true;
        assert_eq!(c.evaluate(&e).total, -0.5);
        let mut e = ev(0.3, 0.3);
        e.collided = true;
        assert_eq!(c.evaluate(&e).total, -0.5);
    }

    #[test]
    fn ablations() {
        let mut c = RewardConfig {
            kind: RewardKind::Dense,
            ..RewardConfig::default()
        };
        assert!((c.evaluate(&ev(0.5, 0.25)).total + 0.25).abs() < 1e-12);
        c.kind = RewardKind::Sparse;
        assert_eq!(c.evaluate(&ev(0.5, 0.25)).total, -1.0);
        let mut e = ev(0.02, 0.005);
        e.success = true;
        assert_eq!(c.evaluate(&e).total, 0.0);
        assert_eq!("dense".parse::<RewardKind>().unwrap(), RewardKind::Dense);
        assert!("nope".parse::<RewardKind>().is_err());
    }

    #[test]
    fn validate_rejects_bad_values() {
        let ok = RewardConfig::default();
        assert!(ok.validate().is_ok());
        let bad = [
            RewardConfig {
                r_min_m: 0.2,
                ..ok.clone()
            },
            RewardConfig {
                r_min_m: f64::NAN,
                ..ok.clone()
            },
            RewardConfig {
                close_scale_m: 0.0,
                ..ok.clone()
            },
            RewardConfig {
                workspace_penalty: 1.0,
                ..ok.clone()
            },
            RewardConfig {
                success_bonus: -1.0,
                ..ok.clone()
            },
        ];
        for b in bad {
            assert!(b.validate().is_err(), "{b:?}");
        }
    }
}
