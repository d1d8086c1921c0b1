//! Joint-space smoothing by corner rounding, re-checked for collisions.
//!
//! A simplified path is a polyline `w_0 … w_m`: a time-optimal timing has to stop at every
//! corner. Each interior corner `w_k` is replaced by the quadratic Bézier arc
//! `B(t) = (1−t)² a_k + 2t(1−t) w_k + t² b_k` with `a_k = w_k − d_k u_{k−1}`,
//! `b_k = w_k + d_k u_k` (`u` the unit segment directions), which is tangent to both segments:
//! the path becomes G1 (a line, an arc, a line, …). The whole path is one degree-2 NURBS curve
//! of the `m2acd-nurbs` crate (one Bézier span per line or arc, interior knots of multiplicity
//! 2, knot spacing the chord length of each span).
//!
//! The blend distance starts at `d_k = blend_fraction · min(|w_k − w_{k−1}|, |w_{k+1} − w_k|)`
//! (so neighbouring arcs never overlap for `blend_fraction ≤ 0.5`). An arc leaves the polyline,
//! so it is checked: sampled at `n + 1` points with `n = ⌈√(‖a − 2w + b‖ / (4 tol))⌉` — the chord
//! of a quadratic arc over a parameter step `h` deviates from it by at most `‖B''‖h²/8 =
//! ‖a − 2w + b‖h²/4` — and every chord is checked by the segment check (`super::checker`). A
//! colliding arc's `d_k` is halved (up to `max_halvings` times), then the corner stays sharp.
//!
//! The result is the polyline through those samples (the line pieces as their two ends): the
//! exact path that was checked, within `tol` of the smooth curve.

use m2acd_nurbs::NurbsCurve;
use nalgebra::SVector;

use super::checker::Space;
use super::simplify::dist;
use super::MotionError;

/// Options of the corner rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothOptions {
    /// Initial blend distance as a fraction of the shorter adjacent segment (0 < f ≤ 0.5,
    /// default 0.5).
    pub blend_fraction: f64,
    /// How often a colliding arc's blend distance is halved before the corner stays sharp
    /// (default 6).
    pub max_halvings: usize,
    /// Largest distance between the smooth curve and the returned polyline, rad (default 1e-3).
    pub tolerance_rad: f64,
}

impl Default for SmoothOptions {
    fn default() -> Self {
        Self {
            blend_fraction: 0.5,
            max_halvings: 6,
            tolerance_rad: 1e-3,
        }
    }
}

impl SmoothOptions {
    pub(crate) fn validate(&self) -> Result<(), MotionError> {
        if !(self.blend_fraction > 0.0 && self.blend_fraction <= 0.5) {
            return Err(MotionError::InvalidInput(format!(
                "blend_fraction must be in (0, 0.5], got {}",
                self.blend_fraction
            )));
        }
        if !(self.tolerance_rad.is_finite() && self.tolerance_rad > 0.0) {
            return Err(MotionError::InvalidInput(format!(
                "tolerance_rad must be finite and > 0, got {}",
                self.tolerance_rad
            )));
        }
        Ok(())
    }
}

/// Spans shorter than this are not kept (their knot interval would vanish), rad.
const MIN_SPAN_RAD: f64 = 1e-9;

/// One Bézier span of the rounded path: a line (`corner == None`) or the arc of a corner.
struct Span {
    ctrl: [Vec<f64>; 3],
    corner: Option<usize>,
    /// Samples of the span (interior points of an arc); a line needs none.
    samples: usize,
}

/// The spans of `path` with blend distances `d` (one per interior corner; 0: sharp).
fn spans(path: &[Vec<f64>], d: &[f64], tol: f64) -> Vec<Span> {
    let m = path.len() - 1;
    let unit = |k: usize| -> Vec<f64> {
        let l = dist(&path[k], &path[k + 1]);
        path[k]
            .iter()
            .zip(&path[k + 1])
            .map(|(a, b)| (b - a) / l)
            .collect()
    };
    let along = |p: &[f64], u: &[f64], s: f64| -> Vec<f64> {
        p.iter().zip(u).map(|(a, b)| a + b * s).collect()
    };
    let mid = |a: &[f64], b: &[f64]| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect()
    };
    let mut out = Vec::new();
    let mut from = path[0].clone();
    for k in 0..m {
        // Line piece of segment k: from `from` to the start of corner k+1's arc.
        let to = if k + 1 < m && d[k] > 0.0 {
            along(&path[k + 1], &unit(k), -d[k])
        } else {
            path[k + 1].clone()
        };
        // (A line shorter than `MIN_SPAN_RAD` is left out: the next arc then starts from
        // `from`, within `MIN_SPAN_RAD` of its first control point; the chord is checked.)
        if dist(&from, &to) > MIN_SPAN_RAD {
            out.push(Span {
                ctrl: [from.clone(), mid(&from, &to), to.clone()],
                corner: None,
                samples: 1,
            });
        }
        if k + 1 < m && d[k] > 0.0 {
            let to = if dist(&from, &to) <= MIN_SPAN_RAD {
                from.clone()
            } else {
                to
            };
            let b = along(&path[k + 1], &unit(k + 1), d[k]);
            let curv: f64 = (0..to.len())
                .map(|i| {
                    let c = to[i] - 2.0 * path[k + 1][i] + b[i];
                    c * c
                })
                .sum::<f64>()
                .sqrt();
            let n = ((curv / (4.0 * tol)).sqrt().ceil() as usize).max(2);
            out.push(Span {
                ctrl: [to, path[k + 1].clone(), b.clone()],
                corner: Some(k),
                samples: n,
            });
            from = b;
        } else {
            from = path[k + 1].clone();
        }
    }
    out
}

/// Samples of the degree-2 NURBS curve of `spans`: `(points, span index of each chord)`.
fn sample_curve<const D: usize>(spans: &[Span]) -> Result<Vec<(Vec<f64>, usize)>, MotionError> {
    let v = |p: &[f64]| SVector::<f64, D>::from_column_slice(p);
    let mut ctrl = vec![v(&spans[0].ctrl[0])];
    let mut knots = vec![0.0; 3];
    let mut u = 0.0;
    let mut bounds = Vec::with_capacity(spans.len());
    for s in spans {
        ctrl.push(v(&s.ctrl[1]));
        ctrl.push(v(&s.ctrl[2]));
        let len = dist(&s.ctrl[0], &s.ctrl[1]) + dist(&s.ctrl[1], &s.ctrl[2]);
        let next = u + len.max(f64::MIN_POSITIVE);
        bounds.push((u, next));
        knots.push(next);
        knots.push(next);
        u = next;
    }
    // Clamped: the last knot has multiplicity 3.
    knots.push(u);
    let curve = NurbsCurve::<D>::non_rational(2, knots, ctrl)
        .map_err(|e| MotionError::Internal(format!("corner-rounding curve: {e}")))?;
    let mut out = vec![(spans[0].ctrl[0].clone(), 0)];
    for (i, (s, &(u0, u1))) in spans.iter().zip(&bounds).enumerate() {
        for j in 1..=s.samples {
            let p = if j == s.samples {
                // The span's end exactly (the next span starts there).
                s.ctrl[2].clone()
            } else {
                let t = u0 + (u1 - u0) * j as f64 / s.samples as f64;
                curve.point(t).as_slice().to_vec()
            };
            out.push((p, i));
        }
    }
    Ok(out)
}

macro_rules! dispatch_dof {
    ($dof:expr, $spans:expr, $($d:literal)*) => {
        match $dof {
            $($d => sample_curve::<$d>($spans),)*
            other => Err(MotionError::InvalidInput(format!(
                "joint-space smoothing supports 1 to 12 joints, the robot has {other}"
            ))),
        }
    };
}

/// Rounds the corners of `path` (see the module docs); returns the checked polyline and the
/// number of corners rounded.
pub(crate) fn round_corners(
    sp: &mut Space<'_>,
    path: &[Vec<f64>],
    options: &SmoothOptions,
) -> Result<(Vec<Vec<f64>>, usize), MotionError> {
    options.validate()?;
    if path.len() < 3 {
        return Ok((path.to_vec(), 0));
    }
    let corners = path.len() - 2;
    let mut d: Vec<f64> = (0..corners)
        .map(|k| {
            options.blend_fraction
                * dist(&path[k], &path[k + 1]).min(dist(&path[k + 1], &path[k + 2]))
        })
        .collect();
    // A corner is settled once its arc passed (or it went sharp).
    let mut settled = vec![false; corners];
    let mut halvings = vec![0usize; corners];
    loop {
        let sps = spans(path, &d, options.tolerance_rad);
        let pts = dispatch_dof!(sp.model.dof(), &sps, 1 2 3 4 5 6 7 8 9 10 11 12)?;
        let mut failed = vec![false; corners];
        for w in pts.windows(2) {
            let span = &sps[w[1].1];
            let Some(k) = span.corner else { continue };
            if settled[k] || failed[k] {
                continue;
            }
            if !sp.free(&w[0].0, &w[1].0)? {
                failed[k] = true;
            }
        }
        let mut again = false;
        for k in 0..corners {
            if settled[k] {
                continue;
            }
            if failed[k] {
                halvings[k] += 1;
                if halvings[k] > options.max_halvings {
                    d[k] = 0.0;
                    settled[k] = true;
                } else {
                    d[k] *= 0.5;
                    if d[k] <= MIN_SPAN_RAD {
                        d[k] = 0.0;
                        settled[k] = true;
                    }
                }
                // The samples must be those of the final blend distances: evaluate again.
                again = true;
            } else {
                settled[k] = true;
            }
        }
        if !again {
            let rounded = d.iter().filter(|&&x| x > 0.0).count();
            let mut out: Vec<Vec<f64>> = pts.into_iter().map(|(p, _)| p).collect();
            super::simplify::dedup(&mut out);
            return Ok((out, rounded));
        }
    }
}
