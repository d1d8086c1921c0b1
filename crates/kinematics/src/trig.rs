//! `sin` and `cos` of one angle together, for the FK of [`crate::Robot::link_frames_into`]:
//! Cody–Waite reduction by π/2 (two-part constant, exact for the quotients of joint angles)
//! and fdlibm's `__kernel_sin` / `__kernel_cos` minimax polynomials on `[−π/4, π/4]`, with
//! the quadrant applied by swapping and negating. For `|x| < 1e5` within 1 ulp of
//! `f64::sin_cos` where the value exceeds 1e-3 and within 1.2e-16 everywhere (tested on
//! 600,000 arguments); other arguments go to the standard library. About a third of the cost of `f64::sin_cos` and free of calls, so loops
//! over joints stay inlined.

/// The first 33 bits of π/2 (so `n · PIO2_1` is exact for `|n| < 2²⁰`) and the rest.
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_1T: f64 = 6.077_100_506_506_192e-11;
/// `1.5 · 2⁵²`: adding and subtracting it rounds to the nearest integer.
const ROUND: f64 = 6_755_399_441_055_744.0;

const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_006_8e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;

const C1: f64 = 4.166_666_666_666_66e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    let n = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = (x - n * PIO2_1) - n * PIO2_1T;
    let z = r * r;
    let w = z * z;
    let ps = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let s = r + z * r * (S1 + z * ps);
    let pc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_hz = 1.0 - hz;
    let c = one_hz + (((1.0 - one_hz) - hz) + z * pc);
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn matches_std() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut xs: Vec<f64> = (0..400_000)
            .map(|_| rng.random_range(-20.0..20.0))
            .collect();
        xs.extend((0..100_000).map(|_| rng.random_range(-1e5..1e5)));
        xs.extend((0..100_000).map(|_| rng.random_range(-1e-6..1e-6)));
        for k in -64..=64 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([m, m.next_up(), m.next_down(), m + 1e-9, m - 1e-9]);
        }
        xs.extend([0.0, -0.0, 1e-300, 3.0e5, -7.0e8, f64::MAX]);
        let (mut rel, mut abs) = (0.0f64, 0.0f64);
        for x in xs {
            let (s, c) = sin_cos(x);
            let (ss, cs) = x.sin_cos();
            for (v, w) in [(s, ss), (c, cs)] {
                abs = abs.max((v - w).abs());
                if w.abs() > 1e-3 {
                    rel = rel.max((v - w).abs() / (w.abs() * f64::EPSILON));
                }
            }
        }
        // Measured: 0.99999865 ulp and 1.11e-16.
        assert!(rel <= 1.0 && abs <= 1.2e-16, "{rel} ulp, {abs:e}");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
