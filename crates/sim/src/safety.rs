//! The safety filter (issue 13): a discrete control-barrier-function projection of the TCP
//! displacement a policy asks for, so that the arm slides along an obstacle instead of
//! running into it.
//!
//! Let `h_l(p)` be the clearance of link `l` to the obstacles and the table (m, the collision
//! model's signed distance less its padding; robot–robot pairs are not part of it) at the
//! joint configuration the step IK gives for the TCP position `p` (tool orientation held),
//! capped at `2 · active_m`. A step `p → p + δ` keeps, for every link, the barrier condition
//!
//! ```text
//! h_l(p + δ) ≥ h_l(p) − γ · (h_l(p) − m)                            (1)
//! ```
//!
//! (margin `m`, gain `0 < γ ≤ 1`): it closes at most the fraction `γ` of a link's clearance
//! above the margin, and below the margin the link must move away. The filter acts only when
//! some `h_l(p)` is below `active_m`. It first tries the asked `δ`; if (1) fails there, it
//! linearises `h_l(p + δ) ≈ h_l(p) + g_l·δ`, with `g_l = ∇ₚh_l` from forward differences of
//! step `probe_m` along x, y and z (three more IK solves and clearance queries), and takes the
//! smallest change of `δ` that meets the linearised (1) of every link closer than `active_m`,
//! the projection onto the intersection of the half-spaces `g_l·δ ≥ c_l` (Dykstra's
//! alternating projections, [`SafetyFilter::project`]):
//!
//! ```text
//! c_l = −γ · (h_l(p) − m)
//! δ'  = argmin |δ' − δ|²  subject to  g_l·δ' ≥ c_l  for every such l     (2)
//! ```
//!
//! then clamps each axis of `δ'` to `±max_step_m`. The component of `δ` along an obstacle's
//! surface is kept, so a policy pushing into a bar slides along it; one barrier per link lets
//! an arm squeezed between two bars keep off both. `δ'` is checked against (1) itself; if it
//! fails, `δ'/2`, then `δ'/4`, then no move at all (the step holds the TCP). (1) is a
//! heuristic, not a certificate: `h_l` is not smooth where a link's nearest obstacle changes,
//! and the step's motion is still checked as without the filter (a contact still ends the
//! episode). Off by default (`TaskConfig::safety_filter = None`): the task is then exactly as
//! before.

use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// Parameters of the safety filter (see the module docs for the math).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyFilter {
    /// Clearance `m` the filter steers to keep, metres (default 0.005 m).
    pub margin_m: f64,
    /// Fraction `γ` of the clearance above the margin that one step may close (default 0.5).
    pub gain: f64,
    /// The filter acts only when the clearance is below this, metres (default 0.06 m: more
    /// than a full step of the TCP, `√3 · 0.02 m`).
    pub active_m: f64,
    /// Forward-difference step of the clearance gradient, metres (default 0.002 m).
    pub probe_m: f64,
}

impl Default for SafetyFilter {
    fn default() -> Self {
        Self {
            margin_m: 0.005,
            gain: 0.5,
            active_m: 0.06,
            probe_m: 0.002,
        }
    }
}

impl SafetyFilter {
    /// Checks the ranges: `margin_m ≥ 0`, `0 < gain ≤ 1`, `active_m > margin_m`,
    /// `probe_m > 0`, all finite.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |m: String| Err(SimError::InvalidConfig(format!("safety_filter.{m}")));
        let all = [self.margin_m, self.gain, self.active_m, self.probe_m];
        if all.iter().any(|v| !v.is_finite()) {
            return bad(format!("fields must be finite, got {self:?}"));
        }
        if self.margin_m < 0.0 {
            return bad(format!("margin_m must be >= 0, got {}", self.margin_m));
        }
        if !(self.gain > 0.0 && self.gain <= 1.0) {
            return bad(format!("gain must be in (0, 1], got {}", self.gain));
        }
        if self.active_m <= self.margin_m {
            return bad(format!(
                "active_m must be > margin_m, got {} <= {}",
                self.active_m, self.margin_m
            ));
        }
        if self.probe_m <= 0.0 {
            return bad(format!("probe_m must be > 0, got {}", self.probe_m));
        }
        Ok(())
    }

    /// Whether the filter acts at clearance `h_m` (`h_m < active_m`).
    pub fn active_at(&self, h_m: f64) -> bool {
        h_m < self.active_m
    }

    /// The lowest clearance condition (1) allows after a step from clearance `h_m`:
    /// `h − γ (h − m)`.
    pub fn floor_m(&self, h_m: f64) -> f64 {
        h_m - self.gain * (h_m - self.margin_m)
    }

    /// Whether a step that takes the links' clearances from `before_m` to `after_m` meets
    /// condition (1) for every link.
    pub fn allows(&self, before_m: &[f64], after_m: &[f64]) -> bool {
        before_m
            .iter()
            .zip(after_m)
            .all(|(&h0, &h1)| h1 >= self.floor_m(h0))
    }

    /// Projection (2) of the displacement `delta_m` onto the intersection of the half-spaces
    /// `g·δ ≥ −γ (h − m)` of the `barriers` `(h, g)` (clearance m, gradient m per m), by
    /// Dykstra's alternating projections (`PROJECTION_SWEEPS` sweeps; each half-space
    /// projection is `δ + max(0, c − g·δ) g / |g|²`); then each axis clamped to
    /// `±max_step_m`. Barriers with a zero gradient are left out. When the half-spaces do
    /// not intersect, the result is a compromise that the caller's check of (1) refuses.
    pub fn project(
        &self,
        delta_m: [f64; 3],
        barriers: &[(f64, [f64; 3])],
        max_step_m: f64,
    ) -> [f64; 3] {
        const PROJECTION_SWEEPS: usize = 64;
        let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let mut x = delta_m;
        // Dykstra's correction of each half-space: on the stack for up to 16 barriers (a 7-axis
        // arm has about 10 links), on the heap beyond.
        let mut stack = [[0.0f64; 3]; 16];
        let mut heap = Vec::new();
        let corr: &mut [[f64; 3]] = if barriers.len() <= stack.len() {
            &mut stack[..barriers.len()]
        } else {
            heap.resize(barriers.len(), [0.0; 3]);
            &mut heap
        };
        for _ in 0..PROJECTION_SWEEPS {
            let mut moved = 0.0f64;
            for (k, &(h, g)) in barriers.iter().enumerate() {
                let gg = dot(&g, &g);
                if gg.is_nan() || gg <= 1e-12 {
                    continue;
                }
                let y: [f64; 3] = std::array::from_fn(|i| x[i] + corr[k][i]);
                let lack = (-self.gain * (h - self.margin_m) - dot(&g, &y)).max(0.0);
                let next: [f64; 3] = std::array::from_fn(|i| y[i] + lack * g[i] / gg);
                corr[k] = std::array::from_fn(|i| y[i] - next[i]);
                moved = moved.max((0..3).map(|i| (next[i] - x[i]).abs()).fold(0.0, f64::max));
                x = next;
            }
            if moved < 1e-12 {
                break;
            }
        }
        x.map(|v| v.clamp(-max_step_m, max_step_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_meets_the_linearised_condition_and_keeps_the_tangent() {
        let f = SafetyFilter::default();
        // Obstacle below: clearance grows with z.
        let grad = [0.0, 0.0, 1.0];
        let h = 0.02;
        let c = -f.gain * (h - f.margin_m);
        let d = f.project([0.01, -0.005, -0.02], &[(h, grad)], 0.02);
        // g·δ' = c, the x and y parts unchanged.
        assert!((d[2] - c).abs() < 1e-15, "{d:?}");
        assert_eq!((d[0], d[1]), (0.01, -0.005));
        // A step that already meets it is left alone.
        assert_eq!(
            f.project([0.0, 0.0, -0.001], &[(h, grad)], 0.02),
            [0.0, 0.0, -0.001]
        );
        // Below the margin it must move away.
        let d = f.project([0.0, 0.0, 0.0], &[(0.001, grad)], 0.02);
        assert!(d[2] > 0.0);
        // Oblique gradient: the minimal change is along g.
        let g = [0.6, 0.0, 0.8];
        let d0 = [-0.02, 0.01, -0.01];
        let d = f.project(d0, &[(h, g)], 0.05);
        let gd: f64 = (0..3).map(|i| g[i] * d[i]).sum();
        assert!((gd - c).abs() < 1e-12);
        let change = [d[0] - d0[0], d[1] - d0[1], d[2] - d0[2]];
        assert!((change[0] * 0.8 - change[2] * 0.6).abs() < 1e-15 && change[1] == 0.0);
    }

    #[test]
    fn two_barriers_give_the_projection_onto_their_wedge() {
        // Floor below (z) and a wall at +x: pushing down and into the wall, the closest
        // allowed step sits on both planes, y untouched. The analytic answer: x = c1, z = c2.
        let f = SafetyFilter::default();
        let (h1, h2) = (0.015, 0.025);
        let bars = [(h1, [-1.0, 0.0, 0.0]), (h2, [0.0, 0.0, 1.0])];
        let d = f.project([0.02, 0.007, -0.02], &bars, 0.02);
        let c1 = -f.gain * (h1 - f.margin_m);
        let c2 = -f.gain * (h2 - f.margin_m);
        assert!(
            (d[0] + c1).abs() < 1e-9 && (d[2] - c2).abs() < 1e-9,
            "{d:?}"
        );
        assert_eq!(d[1], 0.007);
        // Oblique planes (not orthogonal): check the KKT conditions instead. Both active,
        // the change a non-negative combination of the two normals.
        let (g1, g2) = ([-0.8, 0.0, 0.6], [0.0, 0.6, 0.8]);
        let bars = [(h1, g1), (h2, g2)];
        let d0 = [0.02, -0.02, -0.02];
        let d = f.project(d0, &bars, 1.0);
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        assert!((dot(g1, d) - -f.gain * (h1 - f.margin_m)).abs() < 1e-9);
        assert!((dot(g2, d) - -f.gain * (h2 - f.margin_m)).abs() < 1e-9);
        let ch = [d[0] - d0[0], d[1] - d0[1], d[2] - d0[2]];
        // ch = a g1 + b g2 with a, b >= 0: solve from the x and y components.
        let (a, b) = (ch[0] / g1[0], ch[1] / g2[1]);
        assert!(a >= 0.0 && b >= 0.0, "{a} {b}");
        assert!((a * g1[2] + b * g2[2] - ch[2]).abs() < 1e-9);
    }

    #[test]
    fn allows_checks_every_link() {
        let f = SafetyFilter::default();
        assert!(f.allows(&[0.02, 0.1], &[0.0125, 0.09]));
        assert!(!f.allows(&[0.02, 0.1], &[0.0124, 0.09]));
        assert!(!f.allows(&[0.02, 0.1], &[0.02, 0.05]));
    }

    #[test]
    fn bad_parameters_are_refused() {
        for f in [
            SafetyFilter {
                gain: 0.0,
                ..Default::default()
            },
            SafetyFilter {
                gain: 1.5,
                ..Default::default()
            },
            SafetyFilter {
                margin_m: -0.001,
                ..Default::default()
            },
            SafetyFilter {
                active_m: 0.004,
                ..Default::default()
            },
            SafetyFilter {
                probe_m: 0.0,
                ..Default::default()
            },
            SafetyFilter {
                margin_m: f64::NAN,
                ..Default::default()
            },
        ] {
            assert!(f.validate().is_err(), "{f:?}");
        }
        assert!(SafetyFilter::default().validate().is_ok());
    }
}
