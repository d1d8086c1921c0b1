//! Path simplification: fewer, shorter segments, every one re-checked.
//!
//! 1. **Vertex reduction** (greedy): from each kept waypoint, jump to the farthest later
//!    waypoint that a free straight motion reaches.
//! 2. **Shortcuts** (random, continuous): two points drawn uniformly by arc length on
//!    different segments are joined directly when that motion is free and shorter by at
//!    least `shortcut_min_gain_rad`; the waypoints between them are dropped.
//!    `shortcut_attempts` draws from a seeded stream.
//!
//! Both steps only ever replace a piece of the path by a straight motion that
//! the segment check (`super::checker`) accepted, so the path stays free.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::checker::Space;
use super::MotionError;

/// Euclidean joint distance `‖a − b‖`, rad.
pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Σ of the segment lengths, rad.
pub fn path_length_rad(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| dist(&w[0], &w[1])).sum()
}

/// Drops repeated consecutive waypoints (zero-length segments).
pub(crate) fn dedup(path: &mut Vec<Vec<f64>>) {
    path.dedup_by(|b, a| dist(a, b) == 0.0);
}

/// Step 1: greedy vertex reduction.
pub(crate) fn reduce_vertices(
    sp: &mut Space<'_>,
    path: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, MotionError> {
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut next = i + 1;
        for j in (i + 2..path.len()).rev() {
            if sp.free(&path[i], &path[j])? {
                next = j;
                break;
            }
        }
        out.push(path[next].clone());
        i = next;
    }
    Ok(out)
}

/// The point at fraction `t` of segment `k`.
fn point_on(path: &[Vec<f64>], k: usize, t: f64) -> Vec<f64> {
    path[k]
        .iter()
        .zip(&path[k + 1])
        .map(|(a, b)| a + (b - a) * t)
        .collect()
}

/// Segment index and fraction of arc length `s` along `path` (cumulative lengths `cum`).
fn locate(cum: &[f64], s: f64) -> (usize, f64) {
    let k = match cum.binary_search_by(|c| c.total_cmp(&s)) {
        Ok(k) => k,
        Err(k) => k.saturating_sub(1),
    }
    .min(cum.len() - 2);
    let len = cum[k + 1] - cum[k];
    let t = if len > 0.0 {
        ((s - cum[k]) / len).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (k, t)
}

/// Step 2: random continuous shortcuts.
pub(crate) fn shortcut(
    sp: &mut Space<'_>,
    mut path: Vec<Vec<f64>>,
    attempts: usize,
    min_gain_rad: f64,
    seed: u64,
) -> Result<Vec<Vec<f64>>, MotionError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..attempts {
        if path.len() < 3 {
            break;
        }
        let mut cum = Vec::with_capacity(path.len());
        cum.push(0.0);
        for w in path.windows(2) {
            cum.push(cum.last().unwrap() + dist(&w[0], &w[1]));
        }
        let total = *cum.last().unwrap();
        let (s0, s1) = {
            let a = rng.random_range(0.0..=total);
            let b = rng.random_range(0.0..=total);
            (a.min(b), a.max(b))
        };
        let (k0, t0) = locate(&cum, s0);
        let (k1, t1) = locate(&cum, s1);
        if k0 == k1 {
            continue; // same segment: already straight
        }
        let p0 = point_on(&path, k0, t0);
        let p1 = point_on(&path, k1, t1);
        // Shorter by at least `min_gain_rad` (and shorter at all when it is 0).
        let gain = (s1 - s0) - dist(&p0, &p1);
        if gain <= 0.0 || gain < min_gain_rad {
            continue;
        }
        if !sp.free(&p0, &p1)? {
            continue;
        }
        // path[..=k0], p0, p1, path[k1+1..]
        let mut next = Vec::with_capacity(path.len());
        next.extend_from_slice(&path[..=k0]);
        next.push(p0);
        next.push(p1);
        next.extend_from_slice(&path[k1 + 1..]);
        dedup(&mut next);
        path = next;
    }
    Ok(path)
}
