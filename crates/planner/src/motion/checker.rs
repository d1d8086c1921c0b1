//! The segment check of the motion planners: conservative advancement on the collision
//! model's clearance.
//!
//! Along the joint-space segment `q(t) = q0 + t (q1 − q0)`, `t ∈ [0, 1]`, no collision point
//! moves more than `S · Δt` over a parameter step `Δt`, with `S ≥ Σᵢ rᵢ |q1ᵢ − q0ᵢ|` the sweep
//! bound of the model ([`CollisionModel::motion_intervals`] `×` its `motion_resolution_m`).
//! If configuration `q(t)` has clearance `c = d − padding > 0` (its smallest signed distance
//! `d` over every tested pair, [`CollisionModel::min_distance`]), no pair can close a gap of
//! `c` while every point moves less than `c / 2` (a robot–robot pair moves at both ends), so
//! the whole interval `[t, t + c / (2S)]` is free. Where the clearance is below the model's
//! `motion_resolution_m` the step is that resolution instead, exactly the guarantee of
//! [`CollisionModel::motion_valid`] (no point moves more than the resolution between two
//! checked configurations). The segment is advanced from both ends towards the middle, after
//! a plain test of the far end.
//!
//! Far from obstacles a step is the clearance, not 3 mm: a free 1 rad extension of the Panda
//! takes tens of distance queries instead of hundreds of contact tests.

use m2acd_scene::{CollisionModel, CollisionWorkspace};

use super::MotionError;

/// Spacing (in swept metres) down to which a segment gets plain contact tests before the
/// advancement.
const COARSE_M: f64 = 0.1;

/// Scratch of the checker.
#[derive(Debug, Clone, Default)]
pub(crate) struct Checker {
    q: Vec<f64>,
    dq: Vec<f64>,
    dq_back: Vec<f64>,
    /// Distance queries made (for the search statistics).
    pub queries: usize,
}

impl Checker {
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            q: vec![0.0; dof],
            dq: vec![0.0; dof],
            dq_back: vec![0.0; dof],
            queries: 0,
        }
    }

    /// Whether every configuration of `q0 → q1` is free (see the module docs).
    pub(crate) fn segment_free(
        &mut self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        q0: &[f64],
        q1: &[f64],
    ) -> Result<bool, MotionError> {
        self.queries += 1;
        if !model.is_valid(ws, q1)? {
            return Ok(false);
        }
        let res = model.motion_resolution_m();
        let sweep = model.motion_intervals(q0, q1)? as f64 * res;
        // Coarse contact tests first, in bisection order (a colliding segment usually fails
        // here, cheaply), down to a spacing of `COARSE_M` of sweep.
        let mut parts = 2usize;
        while sweep / parts as f64 > COARSE_M * 2.0 && parts < 1 << 10 {
            parts *= 2;
        }
        let mut stride = parts;
        while stride > 1 {
            let half = stride / 2;
            let mut k = half;
            while k < parts {
                // Odd multiples of `half` only: the coarser levels were tested before.
                let t = k as f64 / parts as f64;
                for ((v, a), b) in self.q.iter_mut().zip(q0).zip(q1) {
                    *v = a + (b - a) * t;
                }
                self.queries += 1;
                if !model.is_valid(ws, &self.q)? {
                    return Ok(false);
                }
                k += stride;
            }
            stride = half;
        }
        // Conservative advancement from both ends.
        for ((f, b), (a, c)) in self
            .dq
            .iter_mut()
            .zip(self.dq_back.iter_mut())
            .zip(q0.iter().zip(q1))
        {
            *f = c - a;
            *b = a - c;
        }
        let min_step = res / sweep;
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        let mut from_start = true;
        while lo < hi {
            let t = if from_start { lo } else { hi };
            for ((v, a), b) in self.q.iter_mut().zip(q0).zip(q1) {
                *v = a + (b - a) * t;
            }
            if t == 1.0 {
                self.q.copy_from_slice(q1);
            }
            self.queries += 1;
            let dq = if from_start { &self.dq } else { &self.dq_back };
            let step = model.safe_step(ws, &self.q, dq)?;
            if step <= 0.0 {
                return Ok(false);
            }
            if from_start {
                lo += step.max(min_step);
            } else {
                hi -= step.max(min_step);
            }
            from_start = !from_start;
        }
        Ok(true)
    }
}

/// A model, a workspace and the checker: what the simplification and smoothing steps query.
pub(crate) struct Space<'a> {
    pub model: &'a CollisionModel,
    pub ws: &'a mut CollisionWorkspace,
    pub ck: Checker,
}

impl<'a> Space<'a> {
    pub(crate) fn new(model: &'a CollisionModel, ws: &'a mut CollisionWorkspace) -> Self {
        Self {
            model,
            ws,
            ck: Checker::new(model.dof()),
        }
    }

    /// [`Checker::segment_free`].
    pub(crate) fn free(&mut self, q0: &[f64], q1: &[f64]) -> Result<bool, MotionError> {
        self.ck.segment_free(self.model, self.ws, q0, q1)
    }
}
