//! Arc-length table and time parametrisation under speed and acceleration limits.

use nalgebra::SVector;

use crate::{NurbsCurve, NurbsError};

/// Limits for [`resample`], in the curve's length unit `L` (metres for TCP paths in `base`,
/// radians for joint paths).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingLimits {
    /// Sampling period in seconds (default 0.016 s, the controller's 16 ms cycle).
    pub period_s: f64,
    /// Maximum path speed `|dC/dt|`, `L/s` (default 0.25).
    pub max_speed: f64,
    /// Maximum acceleration magnitude `|d²C/dt²|` (tangential and centripetal together),
    /// `L/s²` (default 1.0).
    pub max_accel: f64,
}

impl Default for TimingLimits {
    fn default() -> Self {
        Self {
            period_s: 0.016,
            max_speed: 0.25,
            max_accel: 1.0,
        }
    }
}

/// One time sample of a re-timed curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const D: usize> {
    /// Time since the start, s.
    pub time_s: f64,
    /// Curve parameter at this time.
    pub u: f64,
    /// `C(u(t))`, `L`.
    pub position: SVector<f64, D>,
    /// `dC/dt = T ṡ`, `L/s` (`T` the unit tangent).
    pub velocity: SVector<f64, D>,
    /// `d²C/dt² = T s̈ + κN ṡ²`, `L/s²`.
    pub acceleration: SVector<f64, D>,
}

/// Cumulative arc length `s(u) = ∫ |C'(u)| du` on a grid of parameters, by 5-point
/// Gauss–Legendre quadrature on each grid cell; inverted with safeguarded Newton steps.
#[derive(Debug, Clone, PartialEq)]
pub struct ArcLengthTable {
    /// Grid parameters, increasing, from the domain start to its end.
    pub u: Vec<f64>,
    /// Arc length at each grid parameter, `s[0] = 0`, `L`.
    pub s: Vec<f64>,
}

const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

impl ArcLengthTable {
    /// Builds the table with `cells_per_span >= 1` equal cells in each non-empty knot span.
    pub fn new<const D: usize>(curve: &NurbsCurve<D>, cells_per_span: usize) -> Self {
        let c = cells_per_span.max(1);
        let k = curve.knots();
        let p = curve.degree();
        let mut u = vec![k[p]];
        let mut s = vec![0.0];
        let mut ev = curve.evaluator();
        for i in p..k.len() - p - 1 {
            let (a, b) = (k[i], k[i + 1]);
            if b <= a {
                continue;
            }
            for j in 0..c {
                let ua = a + (b - a) * j as f64 / c as f64;
                let ub = if j + 1 == c {
                    b
                } else {
                    a + (b - a) * (j + 1) as f64 / c as f64
                };
                let h = 0.5 * (ub - ua);
                let len: f64 = GL5
                    .iter()
                    .map(|&(x, w)| w * h * ev.derivatives(ua + h * (x + 1.0), 1).values[1].norm())
                    .sum();
                u.push(ub);
                s.push(s[s.len() - 1] + len);
            }
        }
        Self { u, s }
    }

    /// Total length `L`.
    pub fn length(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// Parameter `u` with `s(u) = s_target` (clamped to `[0, L]`): bracketed by the table, then
    /// Newton on `s(u) − s_target` with `s'(u) = |C'(u)|`, falling back to bisection.
    pub fn param_at<const D: usize>(&self, curve: &NurbsCurve<D>, s_target: f64) -> f64 {
        let st = if s_target.is_nan() {
            0.0
        } else {
            s_target.clamp(0.0, self.length())
        };
        let i = match self.s.partition_point(|&v| v <= st) {
            0 => 0,
            j if j >= self.s.len() => self.s.len() - 2,
            j => j - 1,
        };
        let (mut lo, mut hi) = (self.u[i], self.u[i + 1]);
        let (s_lo, s_hi) = (self.s[i], self.s[i + 1]);
        if s_hi <= s_lo {
            return lo;
        }
        let mut u = lo + (hi - lo) * (st - s_lo) / (s_hi - s_lo);
        for _ in 0..30 {
            // s(u) from the cell start by 5-point quadrature.
            let h = 0.5 * (u - self.u[i]);
            let mut su = s_lo;
            for &(x, w) in &GL5 {
                su += w
                    * h
                    * curve
                        .derivatives(self.u[i] + h * (x + 1.0), 1)
                        .map(|d| d.values[1].norm())
                        .unwrap_or(0.0);
            }
            let f = su - st;
            if f.abs() <= 1e-13 * self.length().max(1e-300) {
                break;
            }
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let ds = curve
                .derivatives(u, 1)
                .map(|d| d.values[1].norm())
                .unwrap_or(0.0);
            let mut next = if ds > 0.0 { u - f / ds } else { f64::NAN };
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - u).abs() <= 1e-15 * (1.0 + u.abs()) {
                u = next;
                break;
            }
            u = next;
        }
        u
    }
}

/// Unit tangent `T = C'/|C'|` and curvature vector `κN = (C'' − (T·C'')T)/|C'|²` at `u`.
fn frame<const D: usize>(
    curve: &NurbsCurve<D>,
    u: f64,
) -> Option<(SVector<f64, D>, SVector<f64, D>)> {
    let d = curve.derivatives(u, 2).ok()?;
    let c1 = d.values[1];
    let sp = c1.norm();
    if !(sp > 0.0) || !sp.is_finite() {
        return None;
    }
    let t = c1 / sp;
    let kn = (d.values[2] - t * t.dot(&d.values[2])) / (sp * sp);
    Some((t, kn))
}

/// The most samples [`resample`] returns (10⁶: 4.4 h at 16 ms); a longer trajectory is an
/// error, not an allocation of its size.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Re-times `curve` from rest to rest, sampled every `period_s` (the last sample is at the exact
/// end time, so the final interval may be shorter).
///
/// Profile: on the arc-length grid (64 cells per knot span) the speed limit at each node is
/// `min(v_max, sqrt(a_n / κ_max))` with `κ_max` the largest curvature seen on the adjacent
/// cells ×1.25, `a_n = a_t = a_max/√2`; forward and backward passes bound the tangential
/// acceleration by `a_t` (constant per cell, `v² ` linear in `s`: the trapezoidal profile,
/// generalised to curvature). Hence `|ṡ| <= v_max` and `|a| <= sqrt(a_t² + a_n²) = a_max`.
/// Errors: non-finite or non-positive limits, a zero-length curve, a vanishing tangent, more
/// than [`MAX_SAMPLES`] samples.
pub fn resample<const D: usize>(
    curve: &NurbsCurve<D>,
    limits: &TimingLimits,
) -> Result<Vec<Sample<D>>, NurbsError> {
    for (name, v) in [
        ("period_s", limits.period_s),
        ("max_speed", limits.max_speed),
        ("max_accel", limits.max_accel),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(NurbsError::InvalidOption(format!(
                "{name} = {v} must be finite and > 0"
            )));
        }
    }
    let table = ArcLengthTable::new(curve, 64);
    let total = table.length();
    if !(total > 0.0) || !total.is_finite() {
        return Err(NurbsError::Degenerate("zero-length curve".into()));
    }
    let nn = table.u.len();
    let a_t = limits.max_accel / std::f64::consts::SQRT_2;
    let a_n = a_t;
    // Curvature bound per cell (ends, quarter points, middle).
    let mut kcell = vec![0.0_f64; nn - 1];
    for (i, kc) in kcell.iter_mut().enumerate() {
        let (ua, ub) = (table.u[i], table.u[i + 1]);
        let mut km = 0.0_f64;
        for f in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let (_, kn) = frame(curve, ua + f * (ub - ua))
                .ok_or_else(|| NurbsError::Degenerate("vanishing tangent".into()))?;
            km = km.max(kn.norm());
        }
        *kc = km * 1.25;
    }
    let mut v = vec![0.0_f64; nn];
    for i in 0..nn {
        let mut lim = limits.max_speed;
        for c in [i.wrapping_sub(1), i] {
            if c < nn - 1 && kcell[c] > 0.0 {
                lim = lim.min((a_n / kcell[c]).sqrt());
            }
        }
        v[i] = lim;
    }
    v[0] = 0.0;
    v[nn - 1] = 0.0;
    for i in 1..nn {
        let ds = table.s[i] - table.s[i - 1];
        v[i] = v[i].min((v[i - 1] * v[i - 1] + 2.0 * a_t * ds).sqrt());
    }
    for i in (0..nn - 1).rev() {
        let ds = table.s[i + 1] - table.s[i];
        v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * a_t * ds).sqrt());
    }
    // Cell times and accelerations (constant s̈ per cell).
    let mut t = vec![0.0_f64; nn];
    let mut acc = vec![0.0_f64; nn - 1];
    for i in 0..nn - 1 {
        let ds = table.s[i + 1] - table.s[i];
        let vs = v[i] + v[i + 1];
        let dt = if ds > 0.0 && vs > 0.0 {
            2.0 * ds / vs
        } else {
            0.0
        };
        acc[i] = if dt > 0.0 {
            (v[i + 1] - v[i]) / dt
        } else {
            0.0
        };
        t[i + 1] = t[i] + dt;
    }
    let t_end = t[nn - 1];
    let steps_f = (t_end / limits.period_s).ceil();
    if !(steps_f <= MAX_SAMPLES as f64) {
        return Err(NurbsError::InvalidOption(format!(
            "the timed curve would take {t_end:.3e} s, {steps_f:.3e} samples of {} s (at most \
             {MAX_SAMPLES}): raise max_speed ({}) or max_accel ({}), or the period",
            limits.period_s, limits.max_speed, limits.max_accel
        )));
    }
    let steps = steps_f as usize;
    let mut out = Vec::with_capacity(steps + 1);
    let mut cell = 0usize;
    for k in 0..=steps {
        let time = if k == steps {
            t_end
        } else {
            (k as f64 * limits.period_s).min(t_end)
        };
        while cell + 1 < nn - 1 && t[cell + 1] <= time {
            cell += 1;
        }
        let tau = (time - t[cell]).max(0.0);
        let sdot = (v[cell] + acc[cell] * tau).clamp(0.0, v[cell].max(v[cell + 1]));
        let s = (table.s[cell] + v[cell] * tau + 0.5 * acc[cell] * tau * tau)
            .clamp(table.s[cell], table.s[cell + 1]);
        let u = table.param_at(curve, s);
        let (tan, kn) =
            frame(curve, u).ok_or_else(|| NurbsError::Degenerate("vanishing tangent".into()))?;
        let sddot = if k == steps { acc[nn - 2] } else { acc[cell] };
        out.push(Sample {
            time_s: time,
            u,
            position: curve.point(u),
            velocity: tan * sdot,
            acceleration: tan * sddot + kn * (sdot * sdot),
        });
        if k == steps {
            break;
        }
    }
    Ok(out)
}
