//! The reach task's rewards: the paper's two-stage reward (TSR), its two one-stage halves and
//! the dense and sparse ablations.
//!
//! # TSR, as implemented here (paper Eq. 12, 20–22 and the three reward rules)
//!
//! Let `d` be the TCP–target distance after the step and `d_prev` before it (metres, base frame).
//!
//! * **Capture weight (Eq. 20).** `ρ(x) = (r_max − x)² / (r_max − r_min)²` for
//!   `r_min < x < r_max`, `ρ(x) = 1` for `x ≤ r_min`, `ρ(x) = 0` for `x ≥ r_max`.
//!   The paper calls it a capture probability; its Eq. 12/22 `R = ρ_min·R_near + ρ_max·R_approaching`
//!   weights the close term by it. We read `ρ_min := ρ` and `ρ_max := 1 − ρ`, so the two
//!   stages blend continuously: far from the target only the approach stage counts, inside
//!   `r_min` only the close stage.
//! * **Shaping: a potential difference.** `F = Φ(d_prev) − Φ(d)` with
//!   `Φ(d) = ∫₀ᵈ g(x) dx` and the *gain* `g(x) = ρ(x)/close_scale_m + (1 − ρ(x))/approach_scale_m`:
//!   the weight of Eq. 20 decides, at every distance the TCP passes through, whether a metre of
//!   progress is paid at the approach rate (far) or the finer close rate (near). `Φ` is in
//!   closed form ([`RewardConfig::potential`]). Because `F` telescopes, any closed loop of TCP
//!   positions earns exactly zero undiscounted shaping (up to rounding), and any path from `d₀`
//!   to `d₁` earns `Φ(d₀) − Φ(d₁)` however it wiggles: only reaching the target pays
//!   (Ng, Harada & Russell 1999 potential-based shaping, undiscounted form). With the defaults a
//!   full 2 cm step straight at the target earns 1 far away and up to 4 inside `r_min`.
//!   `R_approaching` and `R_near` of Eq. 22 are the two parts of `F`:
//!   `approach = ∫_d^{d_prev} (1 − ρ)/approach_scale_m` and `close = ∫_d^{d_prev} ρ/close_scale_m`.
//! * **Success (Eq. 21)** is read as the Euclidean `d ≤ success_radius_m` and paid as
//!   `success_bonus`.
//! * **Rules.** (1) leaving the workspace: `workspace_penalty` (the maximum penalty, −1 by
//!   default) and termination; (2) not reaching the target within `max_steps`: `timeout_penalty`
//!   on the truncating step; (3) ordinary motion: nothing beyond the shaping above.
//!   A contact between the robot and the table, an obstacle or a non-adjacent link of itself
//!   (from rapier's narrow phase) costs `collision_penalty` per step in contact.
//! * **Clearance (optional, off by default; not the paper's).** With `clearance_weight = w > 0`
//!   every step also pays
//!   `clearance = −w · max(0, 1 − c / clearance_margin_m)`, in `[−w, 0]`, where `c ≥ 0` is the
//!   robot's clearance to the scene's obstacles after the step: the smallest signed distance
//!   between any robot collision shape and any obstacle that is not a support (**the table does
//!   not count**, as in the obstacle observation: targets lie down to 5 cm above it), minus the
//!   collision model's contact padding, clamped at 0 (`c = 0`: in contact). It is 0 from
//!   `c ≥ clearance_margin_m` (default 0.05 m) on and falls linearly to `−w` at contact. `c` is
//!   measured by the env ([`crate::ReachTask::step`], `CollisionModel::min_obstacle_distance`
//!   at the measured joints after the step, culled at the margin) and passed in
//!   [`StepEvents::clearance_m`]. In free space (no obstacle besides the table) `c = +∞` and
//!   the term is 0. It is applied with the TSR kinds only, like the collision penalty (a
//!   weight > 0 with `Dense` or `Sparse` is rejected), on every step including a colliding one
//!   (which then pays `collision_penalty − w`). With `w = 0` (the default) the term is skipped
//!   altogether: no query runs, `clearance` is 0 and `total` is computed exactly as without it.
//!
//! * **Detour (optional, off by default; not the paper's).** With `detour_weight = w_δ > 0`
//!   every step also pays `detour = w_δ · (δ_prev − δ) / approach_scale_m`, where `δ` is the
//!   TCP's detour in the episode's [`crate::detour::DetourField`]: how much longer than the
//!   straight line the obstacle-avoiding path from the TCP to the target is. Another
//!   potential difference: moving along that path (where the straight line is blocked) earns
//!   what a straight approach earns in free space; every closed loop earns nothing. No field,
//!   `δ ≡ 0`, in an episode without obstacles besides the table. TSR kinds only, like the
//!   clearance term; with `w_δ = 0` nothing is built and `total` is exactly as without it.
//!
//! # Where this reading departs from the paper
//! * Eq. 21 is per axis in the paper (`S − G < Δ` for each of x, y, z: a box around the
//!   target); we use a Euclidean ball of radius `success_radius_m`.
//! * The paper does not define `R_near` and `R_approaching`; the two progress rates above are
//!   ours. Nor does it say how `ρ` enters; we integrate it into the potential's gain. An earlier
//!   version of this module weighted per-step progress by `ρ(d)` *after* the step and clipped each
//!   term to ±1: that is not a potential difference, and oscillating between 3.95 cm and 3.0 cm
//!   netted ≈ +0.1 per two steps, with γ = 0.9 as much as the success bonus.
//! * The paper calls `r_min` the distance "within which a significant reward value is given"
//!   and says the success probability there is "close to 90 %"; we set `ρ = 1` inside `r_min`
//!   and keep a separate, smaller `success_radius_m` (1 cm) for Eq. 21.
//!
//! # Ablations
//! * `ApproachOnly`: TSR with `ρ ≡ 0` (one stage at the approach rate); `CloseOnly`: `ρ ≡ 1`
//!   (one stage at the close rate). Same terminal terms and penalties as TSR.
//! * `Dense` (paper Table 4, "M2ACD without TSR"): `−d / dense_scale_m` (default 1 m, i.e.
//!   −distance in metres), plus the success bonus and the workspace penalty. A full step changes
//!   it by 0.02 with the default scale; `dense_scale_m = approach_scale_m` gives it TSR's
//!   per-step change (±1 per full step) for an ablation that does not compare reward scales.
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
    /// TSR's potential with `ρ ≡ 0`: progress paid at the approach rate everywhere.
    ApproachOnly,
    /// TSR's potential with `ρ ≡ 1`: progress paid at the close rate everywhere.
    CloseOnly,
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
            "approach_only" => Ok(Self::ApproachOnly),
            "close_only" => Ok(Self::CloseOnly),
            "dense" => Ok(Self::Dense),
            "sparse" => Ok(Self::Sparse),
            other => Err(SimError::InvalidConfig(format!(
                "unknown reward kind `{other}` (expected tsr, approach_only, close_only, dense or sparse)"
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
    /// Far-stage gain of the TSR potential: progress of this many metres earns 1 where `ρ = 0`
    /// (default 0.02 m = `max_step_m`).
    pub approach_scale_m: f64,
    /// Near-stage gain of the TSR potential: progress of this many metres earns 1 where `ρ = 1`
    /// (default 0.005 m).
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
    /// Weight `w` of the optional clearance term `−w · max(0, 1 − c / clearance_margin_m)`
    /// per step (module docs; TSR kinds only). Default 0.0: off, the reward is TSR's exactly.
    pub clearance_weight: f64,
    /// Clearance (robot to the non-table obstacles) from which on the clearance term is 0,
    /// metres (default 0.05 m).
    pub clearance_margin_m: f64,
    /// Weight `w_δ` of the optional detour term `w_δ · (δ_prev − δ) / approach_scale_m`
    /// per step (module docs, [`crate::detour`]; TSR kinds only). Default 0.0: off, no field
    /// is built and the reward is TSR's exactly.
    pub detour_weight: f64,
    /// Lattice cell of the detour field, m (default 0.03 m).
    pub detour_cell_m: f64,
    /// Radius of the detour field's vertical probe above the TCP, m (default 0.02 m).
    pub detour_probe_radius_m: f64,
    /// Height of that probe above the TCP, m (default 0: the TCP point alone).
    pub detour_probe_height_m: f64,
    /// The detour lattice spans the box of start TCP and target grown by this, m (default 0.25 m).
    pub detour_margin_m: f64,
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
            clearance_weight: 0.0,
            clearance_margin_m: 0.05,
            detour_weight: 0.0,
            detour_cell_m: 0.03,
            detour_probe_radius_m: 0.02,
            detour_probe_height_m: 0.0,
            detour_margin_m: 0.25,
        }
    }
}

impl RewardConfig {
    /// Checks ranges: `0 < r_min < r_max`, positive scales, finite bonus/penalties,
    /// penalties ≤ 0 and bonus ≥ 0, `clearance_weight` finite and ≥ 0 (and 0 unless the kind
    /// is a TSR kind), `clearance_margin_m` finite and > 0.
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
        if !(self.clearance_margin_m.is_finite() && self.clearance_margin_m > 0.0) {
            return Err(SimError::InvalidConfig(format!(
                "reward: clearance_margin_m must be finite and > 0, got {}",
                self.clearance_margin_m
            )));
        }
        // The optional terms: a finite weight >= 0, and > 0 only with a TSR kind.
        for (name, w) in [
            ("clearance_weight", self.clearance_weight),
            ("detour_weight", self.detour_weight),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                return Err(SimError::InvalidConfig(format!(
                    "reward: {name} must be finite and >= 0 (0 = off), got {w}"
                )));
            }
            if w > 0.0 && !self.tsr_kind() {
                return Err(SimError::InvalidConfig(format!(
                    "reward: {name} > 0 applies to the TSR kinds only (tsr, approach_only, close_only)"
                )));
            }
        }
        for (name, v, lo) in [
            ("detour_cell_m", self.detour_cell_m, 0.005),
            ("detour_probe_radius_m", self.detour_probe_radius_m, 0.0),
            ("detour_probe_height_m", self.detour_probe_height_m, 0.0),
            ("detour_margin_m", self.detour_margin_m, 0.0),
        ] {
            if !(v.is_finite() && v >= lo) {
                return Err(SimError::InvalidConfig(format!(
                    "reward: {name} must be finite and >= {lo}, got {v}"
                )));
            }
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

    /// `∫₀ᵈ ρ(x) dx` for the capture weight the kind uses (Eq. 20 for TSR, 0 or 1 for the
    /// one-stage ablations), in closed form. `d` is clamped to ≥ 0.
    fn integrated_weight(&self, d: f64) -> f64 {
        let d = d.max(0.0);
        match self.kind {
            RewardKind::ApproachOnly => 0.0,
            RewardKind::CloseOnly => d,
            _ => {
                let span = self.r_max_m - self.r_min_m;
                if d <= self.r_min_m {
                    d
                } else if d < self.r_max_m {
                    let rest = self.r_max_m - d;
                    self.r_min_m + (span.powi(3) - rest.powi(3)) / (3.0 * span * span)
                } else {
                    self.r_min_m + span / 3.0
                }
            }
        }
    }

    /// The two parts `(approach, close)` of the shaping potential at distance `d`:
    /// `∫₀ᵈ (1 − ρ)/approach_scale_m` and `∫₀ᵈ ρ/close_scale_m`.
    fn potential_parts(&self, d: f64) -> (f64, f64) {
        let d = d.max(0.0);
        let near = self.integrated_weight(d);
        (
            (d - near) / self.approach_scale_m,
            near / self.close_scale_m,
        )
    }

    /// The shaping potential `Φ(d) = ∫₀ᵈ g(x) dx`, `g = ρ/close_scale_m + (1 − ρ)/approach_scale_m`
    /// (TSR and its one-stage ablations; see the module doc). Increasing in `d`, `Φ(0) = 0`;
    /// a step from `d_prev` to `d` is paid `Φ(d_prev) − Φ(d)`.
    pub fn potential(&self, distance_m: f64) -> f64 {
        let (a, c) = self.potential_parts(distance_m);
        a + c
    }

    /// The clearance term is on (`clearance_weight > 0` and a TSR kind): the env must then
    /// measure [`StepEvents::clearance_m`].
    pub fn clearance_active(&self) -> bool {
        self.clearance_weight > 0.0 && self.tsr_kind()
    }

    /// TSR or one of its one-stage ablations (the kinds the optional terms apply to).
    fn tsr_kind(&self) -> bool {
        matches!(
            self.kind,
            RewardKind::Tsr | RewardKind::ApproachOnly | RewardKind::CloseOnly
        )
    }

    /// The clearance term `−w · max(0, 1 − c / clearance_margin_m)` at clearance `c`
    /// (metres, negative taken as 0, `+∞`: nothing near), whether or not it is active.
    pub fn clearance_term(&self, clearance_m: f64) -> f64 {
        let c = clearance_m.max(0.0);
        -self.clearance_weight * (1.0 - c / self.clearance_margin_m).max(0.0)
    }

    /// The detour term is on (`detour_weight > 0` and a TSR kind): the env must then build the
    /// episode's [`crate::detour::DetourField`] and pass [`StepEvents::detour_m`].
    pub fn detour_active(&self) -> bool {
        self.detour_weight > 0.0 && self.tsr_kind()
    }

    /// The lattice parameters of the detour field.
    pub fn detour_params(&self) -> crate::detour::DetourParams {
        crate::detour::DetourParams {
            cell_m: self.detour_cell_m,
            probe_radius_m: self.detour_probe_radius_m,
            probe_height_m: self.detour_probe_height_m,
            margin_m: self.detour_margin_m,
        }
    }

    /// Scores one step. Pure: the same [`StepEvents`] always give the same [`RewardBreakdown`].
    pub fn evaluate(&self, ev: &StepEvents) -> RewardBreakdown {
        let mut b = RewardBreakdown {
            capture_weight: self.capture_weight(ev.distance_m),
            ..RewardBreakdown::default()
        };
        match self.kind {
            RewardKind::Tsr | RewardKind::ApproachOnly | RewardKind::CloseOnly => {
                // Eq. 22 as a potential difference: F = Φ(d_prev) − Φ(d), split into its
                // approach (ρ_max = 1 − ρ) and close (ρ_min = ρ) parts.
                let (a0, c0) = self.potential_parts(ev.prev_distance_m);
                let (a1, c1) = self.potential_parts(ev.distance_m);
                b.approach = a0 - a1;
                b.close = c0 - c1;
                b.shaping = self.potential(ev.prev_distance_m) - self.potential(ev.distance_m);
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
        // Off (the default): skipped, so `total` is bit for bit the sum above.
        if self.clearance_active() {
            b.clearance = self.clearance_term(ev.clearance_m);
            b.total += b.clearance;
        }
        // Off (the default): skipped as well.
        if self.detour_active() {
            b.detour =
                self.detour_weight * (ev.prev_detour_m - ev.detour_m) / self.approach_scale_m;
            b.total += b.detour;
        }
        b
    }
}

/// What happened in one step, as far as the reward is concerned.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// The robot's clearance to the non-table obstacles after the step, metres (module docs;
    /// any value `≥ clearance_margin_m` means "nothing near"). Read only when
    /// [`RewardConfig::clearance_active`]; `+∞` by default (free space).
    pub clearance_m: f64,
    /// The detour `δ` of [`crate::detour`] at the TCP before the step, metres (0 without a
    /// field). Read only when [`RewardConfig::detour_active`].
    pub prev_detour_m: f64,
    /// The detour `δ` at the TCP after the step, metres.
    pub detour_m: f64,
}

impl Default for StepEvents {
    fn default() -> Self {
        Self {
            prev_distance_m: 0.0,
            distance_m: 0.0,
            success: false,
            left_workspace: false,
            timed_out: false,
            collided: false,
            clearance_m: f64::INFINITY,
            prev_detour_m: 0.0,
            detour_m: 0.0,
        }
    }
}

/// The reward of one step and its parts (diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardBreakdown {
    /// Eq. 20 capture weight `ρ_d` after the step.
    pub capture_weight: f64,
    /// `R_approaching`: the far-stage part of the potential difference (TSR kinds only).
    pub approach: f64,
    /// `R_near`: the near-stage part of the potential difference (TSR kinds only).
    pub close: f64,
    /// The per-step part: `Φ(d_prev) − Φ(d)` (Eq. 22) for the TSR kinds, the distance or
    /// failure term for Dense and Sparse.
    pub shaping: f64,
    /// Success bonus and workspace/timeout penalties.
    pub terminal: f64,
    /// Collision penalty.
    pub collision: f64,
    /// The optional clearance term, in `[−clearance_weight, 0]` (0 when off).
    pub clearance: f64,
    /// The optional detour term `w_δ · (δ_prev − δ) / approach_scale_m` (0 when off).
    pub detour: f64,
    /// `shaping + terminal + collision` (`+ clearance`, `+ detour` when those terms are on):
    /// the reward the agent gets.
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

    /// The gain `g(x) = dΦ/dx` written out from Eq. 20, independently of the closed form.
    fn gain(c: &RewardConfig, x: f64) -> f64 {
        let rho = c.capture_weight(x);
        rho / c.close_scale_m + (1.0 - rho) / c.approach_scale_m
    }

    #[test]
    fn potential_is_the_integral_of_the_two_stage_gain() {
        let c = RewardConfig::default();
        assert_eq!(c.potential(0.0), 0.0);
        // composite Simpson on 20 000 panels against the closed form, across both breakpoints
        for &d in &[0.004, 0.03, 0.0395, 0.07, 0.12, 0.3, 0.9] {
            let n = 20_000;
            let h = d / n as f64;
            let mut s = gain(&c, 0.0) + gain(&c, d);
            for i in 1..n {
                s += gain(&c, i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let simpson = s * h / 3.0;
            assert!(
                (c.potential(d) - simpson).abs() < 1e-6,
                "d = {d}: {} vs {simpson}",
                c.potential(d)
            );
        }
        // its derivative is the gain: close rate inside r_min, approach rate beyond r_max
        for &x in &[0.01, 0.05, 0.08, 0.11, 0.2] {
            let h = 1e-7;
            let fd = (c.potential(x + h) - c.potential(x - h)) / (2.0 * h);
            assert!(
                (fd - gain(&c, x)).abs() < 1e-4 * gain(&c, x),
                "x = {x}: {fd}"
            );
        }
        assert!((gain(&c, 0.01) - 200.0).abs() < 1e-9);
        assert!((gain(&c, 0.5) - 50.0).abs() < 1e-9);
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
        // inside r_min the close rate pays: a full 2 cm step earns 0.02 / 0.005 = 4
        let near = c.evaluate(&ev(0.03, 0.01));
        assert!((near.total - 4.0).abs() < 1e-9, "{near:?}");
        assert!((near.close - 4.0).abs() < 1e-9 && near.approach.abs() < 1e-12);
        // the two parts of Eq. 22 add up to the shaping
        for &(p, d) in &[(0.05, 0.03), (0.13, 0.11), (0.1, 0.06), (0.02, 0.04)] {
            let b = c.evaluate(&ev(p, d));
            assert!((b.approach + b.close - b.shaping).abs() < 1e-12, "{b:?}");
            assert!(b.approach * b.close >= 0.0, "{b:?}");
        }
    }

    /// The review's counterexample: oscillating between 3.95 cm and 3.0 cm used to net +0.1 per
    /// two steps. Now a round trip nets zero and, discounted, oscillating forever is worth less
    /// than stepping in once and staying.
    #[test]
    fn oscillating_near_the_target_earns_nothing() {
        let c = RewardConfig::default();
        let fwd = c.evaluate(&ev(0.0395, 0.030)).total;
        let back = c.evaluate(&ev(0.030, 0.0395)).total;
        assert!(fwd > 0.0);
        assert!((fwd + back).abs() < 1e-12, "round trip nets {}", fwd + back);
        let mut net = 0.0;
        for _ in 0..1000 {
            net += c.evaluate(&ev(0.0395, 0.030)).total + c.evaluate(&ev(0.030, 0.0395)).total;
        }
        assert!(net.abs() < 1e-9, "1000 round trips net {net}");
        let gamma: f64 = 0.9;
        let oscillate: f64 = (0..400)
            .map(|t| gamma.powi(t) * if t % 2 == 0 { fwd } else { back })
            .sum();
        let step_in_and_stay = fwd;
        assert!(
            oscillate < step_in_and_stay - 1e-3,
            "{oscillate} vs {step_in_and_stay}"
        );
    }

    fn dist(p: [f64; 3]) -> f64 {
        (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
    }

    proptest::proptest! {
        /// Any closed loop of TCP positions (target at the origin) that never reaches the target
        /// earns zero undiscounted shaping, for every kind built on the potential and for random
        /// valid `r_min`, `r_max` and scales.
        #[test]
        fn closed_loops_earn_zero_shaping(
            pts in proptest::collection::vec(
                (-0.25f64..0.25, -0.25f64..0.25, -0.25f64..0.25), 2..40),
            r_min in 0.011f64..0.05,
            extra in 0.01f64..0.2,
            a_scale in 0.005f64..0.05,
            c_scale in 0.001f64..0.02,
            kind in proptest::sample::select(vec![
                RewardKind::Tsr, RewardKind::ApproachOnly, RewardKind::CloseOnly]),
        ) {
            let c = RewardConfig {
                kind,
                r_min_m: r_min,
                r_max_m: r_min + extra,
                approach_scale_m: a_scale,
                close_scale_m: c_scale,
                ..RewardConfig::default()
            };
            let mut loop_pts: Vec<[f64; 3]> = pts
                .iter()
                .map(|&(x, y, z)| [x, y, z])
                .filter(|p| dist(*p) > 0.01)
                .collect();
            proptest::prop_assume!(loop_pts.len() >= 2);
            loop_pts.push(loop_pts[0]);
            let mut total = 0.0;
            let mut abs_sum = 0.0;
            for w in loop_pts.windows(2) {
                let b = c.evaluate(&ev(dist(w[0]), dist(w[1])));
                proptest::prop_assert_eq!(b.terminal, 0.0);
                total += b.total;
                abs_sum += b.total.abs();
            }
            proptest::prop_assert!(total.abs() <= 1e-12 * (1.0 + abs_sum) * loop_pts.len() as f64,
                "loop nets {} (|steps| sum {})", total, abs_sum);
        }

        /// An open path earns `Φ(start) − Φ(end)` however it wiggles.
        #[test]
        fn open_paths_earn_the_potential_drop(
            ds in proptest::collection::vec(0.0f64..0.4, 2..40),
        ) {
            let c = RewardConfig::default();
            let total: f64 = ds.windows(2).map(|w| c.evaluate(&ev(w[0], w[1])).shaping).sum();
            let drop = c.potential(ds[0]) - c.potential(*ds.last().unwrap());
            proptest::prop_assert!((total - drop).abs() < 1e-9, "{} vs {}", total, drop);
        }
    }

    #[test]
    fn terminals_add() {
        let c = RewardConfig::default();
        let mut e = ev(0.012, 0.008);
        e.success = true;
        let s = c.evaluate(&e);
        assert!((s.total - (s.shaping + 1.0)).abs() < 1e-12 && s.shaping > 0.0);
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
    fn one_stage_ablations_pay_one_rate() {
        let mut c = RewardConfig {
            kind: RewardKind::ApproachOnly,
            ..RewardConfig::default()
        };
        for &(p, d) in &[(0.03, 0.01), (0.1, 0.08), (0.4, 0.38)] {
            assert!((c.evaluate(&ev(p, d)).total - (p - d) / 0.02).abs() < 1e-9);
        }
        c.kind = RewardKind::CloseOnly;
        for &(p, d) in &[(0.03, 0.01), (0.1, 0.08), (0.4, 0.38)] {
            assert!((c.evaluate(&ev(p, d)).total - (p - d) / 0.005).abs() < 1e-9);
        }
        assert_eq!(
            "approach_only".parse::<RewardKind>().unwrap(),
            RewardKind::ApproachOnly
        );
        assert_eq!(
            "close_only".parse::<RewardKind>().unwrap(),
            RewardKind::CloseOnly
        );
        let json = serde_json::to_string(&RewardKind::CloseOnly).unwrap();
        assert_eq!(json, "\"close_only\"");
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

    #[test]
    fn clearance_settings_are_validated() {
        let ok = RewardConfig {
            clearance_weight: 0.1,
            ..RewardConfig::default()
        };
        assert!(ok.validate().is_ok());
        for (bad, needle) in [
            (
                RewardConfig {
                    clearance_margin_m: -0.05,
                    ..ok.clone()
                },
                "clearance_margin_m",
            ),
            (
                RewardConfig {
                    clearance_margin_m: 0.0,
                    ..ok.clone()
                },
                "clearance_margin_m",
            ),
            (
                RewardConfig {
                    clearance_margin_m: f64::NAN,
                    ..ok.clone()
                },
                "clearance_margin_m",
            ),
            (
                RewardConfig {
                    clearance_weight: f64::NAN,
                    ..ok.clone()
                },
                "clearance_weight",
            ),
            (
                RewardConfig {
                    clearance_weight: -0.1,
                    ..ok.clone()
                },
                "clearance_weight",
            ),
            (
                RewardConfig {
                    clearance_weight: f64::INFINITY,
                    ..ok.clone()
                },
                "clearance_weight",
            ),
            (
                RewardConfig {
                    kind: RewardKind::Dense,
                    ..ok.clone()
                },
                "TSR kinds only",
            ),
        ] {
            let e = bad.validate().expect_err(needle).to_string();
            assert!(e.contains(needle), "{e}");
        }
    }

    #[test]
    fn clearance_term_is_linear_inside_the_margin_and_zero_beyond() {
        let c = RewardConfig {
            clearance_weight: 0.2,
            clearance_margin_m: 0.05,
            ..RewardConfig::default()
        };
        assert!(c.clearance_active());
        for &(clear, want) in &[
            (0.0, -0.2),
            (-0.01, -0.2),
            (0.01, -0.16),
            (0.025, -0.1),
            (0.05, 0.0),
            (0.3, 0.0),
            (f64::INFINITY, 0.0),
        ] {
            let mut e = ev(0.3, 0.28);
            e.clearance_m = clear;
            let b = c.evaluate(&e);
            assert!((b.clearance - want).abs() < 1e-12, "c = {clear}: {b:?}");
            let base = RewardConfig::default().evaluate(&e);
            assert_eq!(b.total, base.total + b.clearance, "c = {clear}");
            assert_eq!(b.shaping, base.shaping);
        }
        // On a colliding step both penalties apply.
        let mut e = ev(0.3, 0.3);
        e.collided = true;
        e.clearance_m = 0.0;
        assert!((c.evaluate(&e).total - (-0.5 - 0.2)).abs() < 1e-12);
    }

    proptest::proptest! {
        /// Weight 0 (the default) gives the reward of a config without the term, bit for bit,
        /// whatever clearance the step reports, for every kind.
        #[test]
        fn clearance_weight_zero_is_bit_identical(
            prev in 0.0f64..0.5,
            d in 0.0f64..0.5,
            clear in -0.1f64..0.2,
            flags in 0u8..16,
            margin in 0.001f64..0.3,
            kind in proptest::sample::select(vec![
                RewardKind::Tsr, RewardKind::ApproachOnly, RewardKind::CloseOnly,
                RewardKind::Dense, RewardKind::Sparse]),
        ) {
            let e = StepEvents {
                prev_distance_m: prev,
                distance_m: d,
                success: flags & 1 != 0,
                left_workspace: flags & 2 != 0,
                timed_out: flags & 4 != 0,
                collided: flags & 8 != 0,
                clearance_m: clear,
                prev_detour_m: 0.1,
                detour_m: 0.05,
            };
            let base = RewardConfig { kind, ..RewardConfig::default() };
            let off = RewardConfig { clearance_margin_m: margin, ..base.clone() };
            proptest::prop_assert!(!off.clearance_active());
            let (a, b) = (base.evaluate(&e), off.evaluate(&e));
            proptest::prop_assert_eq!(a.total.to_bits(), b.total.to_bits());
            proptest::prop_assert_eq!(b.clearance, 0.0);
            // The same step without a measured clearance (the pre-term default) too.
            let free = StepEvents { clearance_m: f64::INFINITY, ..e };
            proptest::prop_assert_eq!(base.evaluate(&free).total.to_bits(), a.total.to_bits());
            // With the detour term off, the detours the env passes are not read.
            let no_detour = StepEvents { prev_detour_m: 0.0, detour_m: 0.0, ..e };
            proptest::prop_assert_eq!(base.evaluate(&no_detour).total.to_bits(), a.total.to_bits());
            proptest::prop_assert_eq!(a.detour, 0.0);
        }
    }
}
