//! The segment check of the motion planners: conservative advancement on the collision
//! model's clearance.
//!
//! Along the joint-space segment `q(t) = q0 + t (q1 − q0)`, `t ∈ [0, 1]`, no collision point
//! moves more than `S · Δt` over a parameter step `Δt`, with `S ≥ Σᵢ rᵢ |q1ᵢ − q0ᵢ|` the sweep
//! bound of the model ([`CollisionModel::motion_intervals`] `×` its `motion_resolution_m`).
//! If configuration `q(t)` has clearance `c = d − padding > 0` (its smallest signed distance
//! `d` over every tested pair, [`CollisionModel::min_distance`]), no pair can close a gap of
//! `c` while every point moves less than `c / 2` (a robot–robot pair moves at both ends), so
//! the whole interval `[t − c / (2S), t + c / (2S)]` is free (the bound does not depend on the
//! direction of travel). [`CollisionModel::safe_step`] gives a larger radius where it can: per
//! pair, `c / S_pair` with only the joints that move the pair, or longer where the pair's
//! points lie near the joint axes at `q(t)` (the levers of the configuration,
//! `m2acd_scene`'s `model/lever.rs`). Where the radius is below half
//! the model's `motion_resolution_m` (in swept distance) it is that half instead, exactly the
//! guarantee of [`CollisionModel::motion_valid`] (no point moves more than the resolution
//! between two checked configurations). The ends are certified first, then the middle of each
//! interval still uncovered, depth first; before all that, plain contact tests of the far end
//! and of configurations 10 cm of sweep apart ([`Checker::coarse_free`]) fail most colliding
//! segments cheaply.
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
    /// Uncovered parameter intervals of [`Checker::certify`].
    stack: Vec<(f64, f64)>,
    /// Distance queries made (for the search statistics).
    pub queries: usize,
}

impl Checker {
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            q: vec![0.0; dof],
            dq: vec![0.0; dof],
            stack: Vec::with_capacity(64),
            queries: 0,
        }
    }

    /// Whether every configuration of `q0 → q1` is free (see the module docs): the coarse
    /// tests of [`Self::coarse_free`], then the advancement of [`Self::certify`].
    pub(crate) fn segment_free(
        &mut self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        q0: &[f64],
        q1: &[f64],
    ) -> Result<bool, MotionError> {
        Ok(self.coarse_free(model, ws, q0, q1)? && self.certify(model, ws, q0, q1)?)
    }

    /// The plain contact tests of `q1` and of configurations of `q0 → q1` spaced by at most
    /// `COARSE_M` of swept distance, in bisection order: `false` proves a collision, `true`
    /// proves nothing between the tested configurations (a lazy planner's edge test; see
    /// [`Self::certify`]).
    pub(crate) fn coarse_free(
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
        let sweep = sweep_m(model, q0, q1)?;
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
                self.set_q(q0, q1, k as f64 / parts as f64);
                self.queries += 1;
                if !model.is_valid(ws, &self.q)? {
                    return Ok(false);
                }
                k += stride;
            }
            stride = half;
        }
        Ok(true)
    }

    /// Conservative advancement (see the module docs): `true` certifies every configuration
    /// of `q0 → q1` free.
    pub(crate) fn certify(
        &mut self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        q0: &[f64],
        q1: &[f64],
    ) -> Result<bool, MotionError> {
        for (d, (a, b)) in self.dq.iter_mut().zip(q0.iter().zip(q1)) {
            *d = b - a;
        }
        // Half the resolution step: configurations checked this close cover the gap between
        // them with the guarantee of `motion_valid`.
        let min_half = model.motion_resolution_m() / sweep_m(model, q0, q1)? / 2.0;
        // The ends, then the middles of what is left uncovered, depth first.
        let mut covered = [0.0_f64; 2];
        for (end, t) in [(0, 0.0), (1, 1.0)] {
            match self.certified_radius(model, ws, q0, q1, t)? {
                Some(h) => covered[end] = h.max(min_half),
                None => return Ok(false),
            }
        }
        self.stack.clear();
        self.stack.push((covered[0], 1.0 - covered[1]));
        while let Some((lo, hi)) = self.stack.pop() {
            if lo >= hi {
                continue;
            }
            let t = 0.5 * (lo + hi);
            let Some(h) = self.certified_radius(model, ws, q0, q1, t)? else {
                return Ok(false);
            };
            let h = h.max(min_half);
            self.stack.push((t + h, hi));
            self.stack.push((lo, t - h));
        }
        Ok(true)
    }

    /// The `h` such that every `q(t')`, `|t' − t| ≤ h`, is free (`None` when `q(t)` is in
    /// contact): [`CollisionModel::safe_step`] along `q1 − q0`, which depends on the
    /// direction's magnitudes only and so holds backwards as well.
    fn certified_radius(
        &mut self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        q0: &[f64],
        q1: &[f64],
        t: f64,
    ) -> Result<Option<f64>, MotionError> {
        self.set_q(q0, q1, t);
        self.queries += 1;
        let step = model.safe_step(ws, &self.q, &self.dq)?;
        Ok((step > 0.0).then_some(step))
    }

    /// `q(t) = q0 + t (q1 − q0)` into `self.q` (`q1` itself at `t = 1`).
    fn set_q(&mut self, q0: &[f64], q1: &[f64], t: f64) {
        if t == 1.0 {
            self.q.copy_from_slice(q1);
        } else {
            for ((v, a), b) in self.q.iter_mut().zip(q0).zip(q1) {
                *v = a + (b - a) * t;
            }
        }
    }
}

/// `S` of the module docs: the model's bound on how far a collision point moves along
/// `q0 → q1`, m (a whole number of resolution steps).
fn sweep_m(model: &CollisionModel, q0: &[f64], q1: &[f64]) -> Result<f64, MotionError> {
    Ok(model.motion_intervals(q0, q1)? as f64 * model.motion_resolution_m())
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

    /// The index of the first segment of `path` that [`Self::free`] does not accept.
    pub(crate) fn first_blocked(
        &mut self,
        path: &[Vec<f64>],
    ) -> Result<Option<usize>, MotionError> {
        for (k, w) in path.windows(2).enumerate() {
            if !self.free(&w[0], &w[1])? {
                return Ok(Some(k));
            }
        }
        Ok(None)
    }
}
