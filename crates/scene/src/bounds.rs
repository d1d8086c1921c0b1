//! Closed-form lower bounds of the signed distance between shapes that parry answers by GJK
//! (cylinders, capsules, boxes), used by [`crate::model`] to rule pairs out before asking
//! parry. A bound never exceeds the true signed distance, so a pair whose bound is clear of
//! the threshold (by more than parry's round-off) is one parry would also call clear: the
//! verdicts are parry's, only the clearly separated pairs skip it.
//!
//! - **Capsules.** A cylinder of radius `r` and half height `h` lies inside the capsule of the
//!   same `r` and `h` (segment `±h` along the axis). For two capsules with segment distance
//!   `s > 0` the signed distance is exactly `s − r₁ − r₂` (separate or penetrating: the
//!   distance between segments is convex and 1-Lipschitz in a translation), and shrinking a
//!   shape never lowers the signed distance, so `s − r₁ − r₂` bounds the cylinders' from below.
//!   Crossing segments (`s = 0`) give no bound (`−∞`).
//! - **Separating axes.** For any unit direction `n`, the gap between the shapes' projections
//!   on `n` bounds the distance from below when positive, and minus their overlap bounds minus
//!   the penetration depth when negative. A box against a cylinder or capsule: the box's three
//!   face normals and the cylinder's axis; two cylinders/capsules: both axes and their cross
//!   product (what the capsule bound misses at a cylinder's flat end). Along a direction at
//!   `aₙ = a·n` to the axis a cylinder spans `±(h|aₙ| + r√(1 − aₙ²))`, a capsule `±(h|aₙ| + r)`.
//!
//! Upper bounds, for "certainly touching": a cylinder contains the capsule of radius
//! `ρ = min(r, h)` around `±(h − ρ)` of its axis, and a shape contains any ball inside it, so
//! the signed distance of those inner shapes bounds the pair's from above.

use nalgebra::Vector3;

/// Distance between the segments `p1 → q1` and `p2 → q2` (Ericson, *Real-Time Collision
/// Detection*, 5.1.9).
pub(crate) fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let (a, b) = segment_closest_points(p1, q1, p2, q2);
    (a - b).norm()
}

/// The closest points of the segments `p1 → q1` and `p2 → q2`.
pub(crate) fn segment_closest_points(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    const EPS: f64 = 1e-18;
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p1 + d1 * s, p2 + d2 * t)
}

/// A segment shape: centre, unit axis, half length of the segment and radius (a capsule, or
/// the capsule around a cylinder).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Swept {
    pub center: Vector3<f64>,
    pub axis: Vector3<f64>,
    pub half_height: f64,
    pub radius: f64,
    /// A cylinder (flat ends) rather than a capsule.
    pub cylinder: bool,
}

impl Swept {
    /// Half the extent of the shape's projection on the unit direction `n`.
    #[inline]
    fn extent(&self, n: &Vector3<f64>) -> f64 {
        let an = self.axis.dot(n);
        let across = if self.cylinder {
            (1.0 - an * an).max(0.0).sqrt()
        } else {
            1.0
        };
        self.half_height * an.abs() + self.radius * across
    }

    /// The point of the (solid) shape nearest `y`: `y` itself inside.
    #[inline]
    fn nearest_point(&self, y: &Vector3<f64>) -> Vector3<f64> {
        let r = y - self.center;
        let a = r.dot(&self.axis);
        let ac = a.clamp(-self.half_height, self.half_height);
        if self.cylinder {
            let radial = r - self.axis * a;
            let len = radial.norm();
            let radial = if len > self.radius {
                radial * (self.radius / len)
            } else {
                radial
            };
            self.center + self.axis * ac + radial
        } else {
            let on_axis = self.center + self.axis * ac;
            let off = y - on_axis;
            let len = off.norm();
            if len > self.radius {
                on_axis + off * (self.radius / len)
            } else {
                *y
            }
        }
    }

    /// The inner capsule (segment half length, radius) of the module docs.
    #[inline]
    fn inner(&self) -> (f64, f64) {
        if self.cylinder {
            let rho = self.radius.min(self.half_height);
            (self.half_height - rho, rho)
        } else {
            (self.half_height, self.radius)
        }
    }
}

/// Lower bound of the signed distance of two capsules/cylinders: the capsule bound (`−∞` when
/// the segments cross) and the separating axes along both axes and their cross product.
pub(crate) fn swept_swept_bound(a: &Swept, b: &Swept) -> f64 {
    let s = segment_distance(
        &(a.center - a.axis * a.half_height),
        &(a.center + a.axis * a.half_height),
        &(b.center - b.axis * b.half_height),
        &(b.center + b.axis * b.half_height),
    );
    let capsules = if s > 1e-9 {
        s - a.radius - b.radius
    } else {
        f64::NEG_INFINITY
    };
    if !(a.cylinder || b.cylinder) {
        return capsules;
    }
    let d = b.center - a.center;
    let gap = |n: &Vector3<f64>| d.dot(n).abs() - a.extent(n) - b.extent(n);
    let mut best = capsules.max(gap(&a.axis)).max(gap(&b.axis));
    let c = a.axis.cross(&b.axis);
    let cn = c.norm();
    if cn > 1e-6 {
        best = best.max(gap(&(c / cn)));
    }
    best
}

/// [`swept_swept_bound`] tightened, when it is not above `target` and one of the shapes is a
/// cylinder (two capsules' bound is exact), by the gaps of the projections on the directions
/// of the pairs that alternating projections between the two shapes visit, from the closest
/// points of the two axes: `x_a ← P_a(x_b)`, `x_b ← P_b(x_a)`, `n = (x_b − x_a)/‖x_b − x_a‖`.
/// The projections converge to a nearest pair of the two convex shapes, so the direction
/// becomes the separating normal and the gap the distance (its error is of second order in
/// the direction's); every iterate's gap is a lower bound, so nothing rests on convergence.
/// Stops once the bound exceeds `target`, the points stop moving (`PROJECTION_TOL_M`) or after
/// `PROJECTIONS` rounds. Where the capsule and axis bounds are loose — a cylinder's flat end
/// beside another's side, as the SCR3's wrist links sit tool-down — this finds the gap.
pub(crate) fn swept_swept_refined(a: &Swept, b: &Swept, target: f64) -> f64 {
    let mut best = swept_swept_bound(a, b);
    if best > target || !(a.cylinder || b.cylinder) {
        return best;
    }
    let (mut xa, mut xb) = segment_closest_points(
        &(a.center - a.axis * a.half_height),
        &(a.center + a.axis * a.half_height),
        &(b.center - b.axis * b.half_height),
        &(b.center + b.axis * b.half_height),
    );
    let d = b.center - a.center;
    for _ in 0..PROJECTIONS {
        let moved = xa;
        xa = a.nearest_point(&xb);
        xb = b.nearest_point(&xa);
        let m = xb - xa;
        let len = m.norm();
        if len < 1e-12 {
            break;
        }
        let n = m / len;
        best = best.max(d.dot(&n) - a.extent(&n) - b.extent(&n));
        if best > target || (xa - moved).norm() < PROJECTION_TOL_M {
            break;
        }
    }
    best
}

/// Upper bound of the signed distance of two capsules/cylinders (their inner capsules').
pub(crate) fn swept_swept_upper(a: &Swept, b: &Swept) -> f64 {
    let ((ha, ra), (hb, rb)) = (a.inner(), b.inner());
    segment_distance(
        &(a.center - a.axis * ha),
        &(a.center + a.axis * ha),
        &(b.center - b.axis * hb),
        &(b.center + b.axis * hb),
    ) - ra
        - rb
}

/// Upper bound of the signed distance of a box of half extents `h` and a capsule/cylinder in
/// the box's frame: balls of the inner capsule at its two ends and its centre.
pub(crate) fn box_swept_upper(h: &[f64; 3], s: &Swept) -> f64 {
    let (l, rho) = s.inner();
    [-l, 0.0, l]
        .iter()
        .map(|t| {
            let p = s.center + s.axis * *t;
            crate::shape::sdf_box(h, p.x, p.y, p.z) - rho
        })
        .fold(f64::INFINITY, f64::min)
}

/// Lower bound of the signed distance of a box of half extents `h` (centred, axis-aligned in
/// its frame) and a capsule/cylinder given in the box's frame: separating axes along the
/// three face normals and the segment's axis.
pub(crate) fn box_swept_bound(h: &[f64; 3], s: &Swept) -> f64 {
    let a = &s.axis;
    let extent = |ai: f64| {
        let across = if s.cylinder {
            (1.0 - ai * ai).max(0.0).sqrt()
        } else {
            1.0
        };
        s.half_height * ai.abs() + s.radius * across
    };
    let faces = (0..3)
        .map(|i| s.center[i].abs() - h[i] - extent(a[i]))
        .fold(f64::NEG_INFINITY, f64::max);
    let box_along_axis = h[0] * a.x.abs() + h[1] * a.y.abs() + h[2] * a.z.abs();
    let own = if s.cylinder {
        s.half_height
    } else {
        s.half_height + s.radius
    };
    let along_axis = s.center.dot(a).abs() - own - box_along_axis;
    faces.max(along_axis)
}

/// The parameter `t ∈ [0, 1]` of the point of the segment `p → q` nearest the box of half
/// extents `h` (centred, axis-aligned), and that point's distance from the box (0 inside).
///
/// The squared distance `f(t) = Σᵢ max(|pᵢ + t dᵢ| − hᵢ, 0)²` (`d = q − p`) is convex and
/// piecewise quadratic, with breaks where a coordinate crosses a face plane (`pᵢ + t dᵢ = ±hᵢ`,
/// at most six). On each piece the active coordinates are fixed, `f(t) = A t² + 2B t + C`,
/// and its minimum on the piece is at `clamp(−B/A)`: the exact minimum is the smallest of
/// these (at most seven pieces).
pub(crate) fn segment_box_nearest(h: &[f64; 3], p: &Vector3<f64>, q: &Vector3<f64>) -> (f64, f64) {
    let d = q - p;
    let mut breaks = [0.0f64; 8];
    breaks[0] = 0.0;
    let mut n = 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for face in [-h[i], h[i]] {
                let t = (face - p[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    breaks[n] = t;
                    n += 1;
                }
            }
        }
    }
    breaks[n] = 1.0;
    n += 1;
    breaks[..n].sort_unstable_by(f64::total_cmp);
    let gap2 = |t: f64| -> f64 {
        (0..3)
            .map(|i| {
                let e = ((p[i] + t * d[i]).abs() - h[i]).max(0.0);
                e * e
            })
            .sum()
    };
    let (mut best_t, mut best) = (0.0, gap2(0.0));
    for w in breaks[..n].windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let tm = 0.5 * (t0 + t1);
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..3 {
            let x = p[i] + tm * d[i];
            let offset = if x > h[i] {
                p[i] - h[i]
            } else if x < -h[i] {
                p[i] + h[i]
            } else {
                continue;
            };
            a += d[i] * d[i];
            b += offset * d[i];
        }
        let t = if a > 0.0 { (-b / a).clamp(t0, t1) } else { t0 };
        for t in [t, t1] {
            let g = gap2(t);
            if g < best {
                (best_t, best) = (t, g);
            }
        }
    }
    (best_t, best.sqrt())
}

/// Alternating projections tried by the refined bounds.
const PROJECTIONS: usize = 48;

/// Alternating projections stop once a point moves less than this, m.
const PROJECTION_TOL_M: f64 = 1e-7;

/// The half extent of the box of half extents `h` along the unit direction `n`.
#[inline]
fn box_extent(h: &[f64; 3], n: &Vector3<f64>) -> f64 {
    h[0] * n.x.abs() + h[1] * n.y.abs() + h[2] * n.z.abs()
}

/// [`box_swept_bound`] tightened, when it is not above `target`:
///
/// 1. **The capsule bound, exact.** The segment's distance `s` from the box
///    ([`segment_box_nearest`]) less the radius is the capsule's signed distance exactly when
///    `s > 0`, and a lower bound of the cylinder's inside it.
/// 2. **A cylinder's separating directions.** Alternating projections between the box and
///    the cylinder from the segment's point nearest the box (`y ← clamp(x)`, `x ← P(y)`), and
///    the gap of the projections on each direction `(x − y)/‖x − y‖` they visit, as in
///    [`swept_swept_refined`]. This recovers what the capsule loses at a cylinder's flat end
///    beside a box's edge.
///
/// Stops once the bound exceeds `target`. Every value returned is a lower bound of the signed
/// distance; nothing rests on an iterative solver's convergence.
pub(crate) fn box_swept_refined(h: &[f64; 3], s: &Swept, target: f64) -> f64 {
    let mut best = box_swept_bound(h, s);
    if best > target {
        return best;
    }
    let (p, q) = (
        s.center - s.axis * s.half_height,
        s.center + s.axis * s.half_height,
    );
    let (t, seg) = segment_box_nearest(h, &p, &q);
    if seg <= 1e-9 {
        return best;
    }
    best = best.max(seg - s.radius);
    if !s.cylinder || best > target {
        return best;
    }
    // Alternating projections between the two convex sets converge to a nearest pair; the
    // gap along the direction of any pair is a lower bound, and it is tight once the
    // direction is (its error is of second order in the angle).
    let clamp = |x: &Vector3<f64>| {
        Vector3::new(
            x.x.clamp(-h[0], h[0]),
            x.y.clamp(-h[1], h[1]),
            x.z.clamp(-h[2], h[2]),
        )
    };
    let mut x = p + (q - p) * t;
    for _ in 0..PROJECTIONS {
        let y = clamp(&x);
        let moved = x;
        x = s.nearest_point(&y);
        let m = x - y;
        let len = m.norm();
        if len < 1e-12 {
            break;
        }
        let n = m / len;
        best = best.max(s.center.dot(&n) - s.extent(&n) - box_extent(h, &n));
        if best > target || (x - moved).norm() < PROJECTION_TOL_M {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Shape;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn pose(rng: &mut ChaCha8Rng, spread: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(
                rng.random_range(-spread..spread),
                rng.random_range(-spread..spread),
                rng.random_range(-spread..spread),
            ),
            UnitQuaternion::from_euler_angles(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ),
        )
    }

    fn parry_signed(sa: &Shape, pa: &Isometry3<f64>, sb: &Shape, pb: &Isometry3<f64>) -> f64 {
        let to = |iso: &Isometry3<f64>| {
            let q = iso.rotation.quaternion();
            let t = iso.translation.vector;
            parry3d::math::Pose::from_parts(
                parry3d::math::Vector::new(t.x as f32, t.y as f32, t.z as f32),
                parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
            )
        };
        let (ga, ra) = sa.to_parry(false).unwrap();
        let (gb, rb) = sb.to_parry(false).unwrap();
        let (p1, p2) = (to(&(pa * ra)), to(&(pb * rb)));
        let d = parry3d::query::distance(&p1, ga.as_ref(), &p2, gb.as_ref())
            .unwrap()
            .distance as f64;
        if d > 0.0 {
            return d;
        }
        parry3d::query::contact(&p1, ga.as_ref(), &p2, gb.as_ref(), 0.0)
            .unwrap()
            .map(|c| (c.dist as f64).min(0.0))
            .unwrap_or(0.0)
    }

    fn swept(shape: &Shape, p: &Isometry3<f64>) -> Swept {
        let (radius, half_height, cylinder) = match *shape {
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => (radius_m, half_height_m, true),
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => (radius_m, half_height_m, false),
            _ => unreachable!(),
        };
        Swept {
            center: p.translation.vector,
            axis: p.rotation * Vector3::z(),
            half_height,
            radius,
            cylinder,
        }
    }

    /// The smallest signed distance from `other` (at the origin) of points sampled densely
    /// on the surface of the cylinder/capsule `shape` at `pose` (a few 1e-5 m long at most).
    fn sampled_gap(shape: &Shape, pose: &Isometry3<f64>, other: &Shape) -> f64 {
        sampled_gap_at(shape, pose, other, 720, 400)
    }

    /// [`sampled_gap`] with `nt` angles and `nz` steps along the axis and across the ends.
    fn sampled_gap_at(
        shape: &Shape,
        pose: &Isometry3<f64>,
        other: &Shape,
        nt: usize,
        nz: usize,
    ) -> f64 {
        let s = swept(shape, pose);
        let helper = if s.axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = s.axis.cross(&helper).normalize();
        let v = s.axis.cross(&u);
        let mut nearest = f64::INFINITY;
        let mut at = |p: Vector3<f64>| {
            let d = other.signed_distance(&p.into()).unwrap();
            nearest = nearest.min(d);
        };
        for i in 0..nt {
            let th = std::f64::consts::TAU * i as f64 / nt as f64;
            let radial = u * th.cos() + v * th.sin();
            for j in 0..=nz {
                let f = j as f64 / nz as f64;
                let z = s.half_height * (2.0 * f - 1.0);
                at(s.center + s.axis * z + radial * s.radius);
                if s.cylinder {
                    for end in [-1.0, 1.0] {
                        at(s.center + s.axis * (end * s.half_height) + radial * (s.radius * f));
                    }
                } else {
                    // The caps: hemispheres.
                    let phi = std::f64::consts::FRAC_PI_2 * f;
                    for end in [-1.0, 1.0] {
                        let c = s.center + s.axis * (end * s.half_height);
                        at(c + (radial * phi.cos() + s.axis * (end * phi.sin())) * s.radius);
                    }
                }
            }
        }
        nearest
    }

    #[test]
    fn segment_distance_of_known_pairs() {
        let v = Vector3::new;
        // Crossing at right angles 1 apart, parallel overlapping, parallel disjoint, a point.
        let cases = [
            (
                v(-1., 0., 0.),
                v(1., 0., 0.),
                v(0., -1., 1.),
                v(0., 1., 1.),
                1.0,
            ),
            (
                v(0., 0., 0.),
                v(2., 0., 0.),
                v(1., 0.5, 0.),
                v(3., 0.5, 0.),
                0.5,
            ),
            (
                v(0., 0., 0.),
                v(1., 0., 0.),
                v(3., 0., 0.),
                v(4., 0., 0.),
                2.0,
            ),
            (
                v(0., 0., 0.),
                v(0., 0., 0.),
                v(0., 3., 4.),
                v(0., 3., 4.),
                5.0,
            ),
            (
                v(0., 0., 0.),
                v(1., 0., 0.),
                v(2., 1., 0.),
                v(2., 1., 0.),
                2f64.sqrt(),
            ),
        ];
        for (p1, q1, p2, q2, want) in cases {
            let d = segment_distance(&p1, &q1, &p2, &q2);
            assert!((d - want).abs() < 1e-12, "{d} vs {want}");
            let d = segment_distance(&q2, &p2, &q1, &p1);
            assert!((d - want).abs() < 1e-12, "{d} vs {want}");
        }
    }

    /// What the model relies on: the lower bounds never exceed the true signed distance
    /// (checked against parry where parry finds the pair apart — its witnesses are points of
    /// the shapes, so its distance is never short — and against dense sampling of the
    /// surfaces where parry calls the pair touching, which it sometimes does for pairs
    /// millimetres apart), and where an upper bound says "overlapping by more than 2 mm"
    /// parry's distance is 0. Both are tight enough to matter. (Upper bounds are not compared
    /// with parry's distances: those run a few % long, e.g. 0.0581 m for a capsule and box
    /// that dense sampling of the capsule's axis puts 0.0512 m apart.)
    #[test]
    fn bounds_never_exceed_parry() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let swept_shapes = [
            Shape::Cylinder {
                radius_m: 0.06,
                half_height_m: 0.12,
            },
            Shape::Capsule {
                radius_m: 0.05,
                half_height_m: 0.2,
            },
            Shape::Cylinder {
                radius_m: 0.2,
                half_height_m: 0.01,
            },
        ];
        let boxes = [[0.3, 0.02, 0.2], [2.0, 2.0, 0.05], [0.05, 0.05, 0.05]];
        let (mut tight, mut n, mut overlapping) = (0, 0, 0);
        let (mut separated, mut plain_clear, mut refined_clear) = (0, 0, 0);
        let mut parry_false_contacts = 0;
        let mut check_lower = |lb: f64, d: f64, gap: &dyn Fn() -> f64| {
            if d > 0.0 {
                assert!(lb <= d + 2e-5, "bound {lb} > parry {d}");
            } else if lb > 0.0 {
                let g = gap();
                assert!(lb <= g + 1e-4, "bound {lb} > sampled gap {g} (parry {d})");
                parry_false_contacts += (lb > 1e-4) as usize;
            }
        };
        let mut check_upper = |ub: f64, d: f64| {
            if ub < -2e-3 {
                assert_eq!(d.min(0.0), d, "upper bound {ub} but parry distance {d}");
                overlapping += 1;
            }
        };
        for _ in 0..3000 {
            for a in &swept_shapes {
                let pa = pose(&mut rng, 0.4);
                for b in &swept_shapes {
                    let pb = pose(&mut rng, 0.4);
                    let lb = swept_swept_bound(&swept(a, &pa), &swept(b, &pb));
                    let refined = swept_swept_refined(&swept(a, &pa), &swept(b, &pb), 1.0);
                    assert!(refined >= lb);
                    let ub = swept_swept_upper(&swept(a, &pa), &swept(b, &pb));
                    let d = parry_signed(a, &pa, b, &pb);
                    let local = pb.inverse() * pa;
                    check_lower(refined, d, &|| sampled_gap(a, &local, b));
                    if d > 0.005 {
                        separated += 1;
                        refined_clear += (refined > 1e-3) as usize;
                        plain_clear += (lb > 1e-3) as usize;
                    }
                    check_upper(ub, d);
                    n += 1;
                    tight += (d > 0.05 && lb > 0.0) as usize;
                }
                for h in &boxes {
                    let pb = pose(&mut rng, 0.4);
                    let local = pb.inverse() * pa;
                    let lb = box_swept_bound(h, &swept(a, &local));
                    let ub = box_swept_upper(h, &swept(a, &local));
                    let bx = Shape::Box { half_extents_m: *h };
                    let d = parry_signed(a, &pa, &bx, &pb);
                    check_lower(lb, d, &|| sampled_gap(a, &local, &bx));
                    check_upper(ub, d);
                    n += 1;
                    tight += (d > 0.05 && lb > 0.0) as usize;
                }
            }
        }
        assert!(tight > n / 10, "{tight} of {n}");
        assert!(overlapping > n / 50, "{overlapping} of {n}");
        assert!(
            parry_false_contacts < n / 1000,
            "{parry_false_contacts} of {n}"
        );
        // Of the pairs parry puts more than 5 mm apart, the refined bound clears nearly all.
        assert!(
            refined_clear * 100 > separated * 97 && refined_clear > plain_clear,
            "{refined_clear} (plain {plain_clear}) of {separated}"
        );
    }

    /// Why the bounds can change a verdict of parry's, for the better: parry 0.31's GJK
    /// reports distance 0 for this cylinder (the SCR3's `link7`) 6.87 mm above a box (the
    /// reach task's obstacle), which the face-normal bound and dense sampling of the
    /// cylinder's surface both put 6.87 mm apart. Such pairs are rare (7 of 200,000 random
    /// poses within 8 cm of the box's top face, up to 6.9 mm apart) and no longer reach parry.
    #[test]
    fn parry_false_contact_is_ruled_out() {
        let h = [0.05, 0.2, 0.15];
        let pb = Isometry3::translation(0.3, 0.1, -0.05);
        let pa = Isometry3::from_parts(
            Translation3::new(0.3722811198947439, -0.1228930497981254, 0.1305748748276932),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                0.6635599115956397,
                0.24681715300498816,
                0.6620606456907829,
                -0.24585613299896064,
            )),
        );
        let cyl = Shape::Cylinder {
            radius_m: 0.035,
            half_height_m: 0.025,
        };
        let d = parry_signed(&cyl, &pa, &Shape::Box { half_extents_m: h }, &pb);
        assert_eq!(d, 0.0, "parry's answer changed: {d}");
        let local = pb.inverse() * pa;
        let s = swept(&cyl, &local);
        let lb = box_swept_bound(&h, &s);
        assert!(lb > 6.8e-3, "{lb}");
        // The cylinder's surface, sampled: every point is at least the bound from the box.
        let u = s.axis.cross(&Vector3::x()).normalize();
        let v = s.axis.cross(&u);
        let mut nearest = f64::INFINITY;
        for i in 0..200 {
            let th = std::f64::consts::TAU * i as f64 / 200.0;
            let radial = u * th.cos() + v * th.sin();
            for j in 0..=50 {
                let f = j as f64 / 50.0;
                for p in [
                    s.center + s.axis * (0.025 * (2.0 * f - 1.0)) + radial * 0.035,
                    s.center - s.axis * 0.025 + radial * (0.035 * f),
                    s.center + s.axis * 0.025 + radial * (0.035 * f),
                ] {
                    nearest = nearest.min(crate::shape::sdf_box(&h, p.x, p.y, p.z));
                }
            }
        }
        assert!(nearest >= lb && nearest < lb + 1e-4, "{nearest} vs {lb}");
    }

    /// The soundness and tightness tally of the refined-bound tests: each pose's refined bound
    /// must not exceed the distance of `shape` (at `local`, in `other`'s frame) sampled densely
    /// (coarsely first: far pairs need no dense sampling); pairs more than 5 mm apart count
    /// as tight where a bound is within 1 mm of that distance.
    #[derive(Default)]
    struct Tally {
        near: usize,
        tight: usize,
        plain_tight: usize,
    }

    impl Tally {
        fn check(
            &mut self,
            shape: &Shape,
            local: &Isometry3<f64>,
            other: &Shape,
            refined: f64,
            plain: f64,
        ) {
            assert!(refined >= plain);
            let coarse = sampled_gap_at(shape, local, other, 90, 40);
            if coarse > 0.1 {
                assert!(refined <= coarse + 1e-12, "{refined} > sampled {coarse}");
                return;
            }
            let g = sampled_gap_at(shape, local, other, 720, 400);
            assert!(refined <= g + 1e-9, "bound {refined} > sampled gap {g}");
            if g > 0.005 {
                self.near += 1;
                self.tight += (g - refined < 1e-3) as usize;
                self.plain_tight += (g - plain < 1e-3) as usize;
            }
        }

        /// Refined within 1 mm in ≥ 97 % of the near pairs, `plain` (named) in < 85 %.
        fn assert_tight(&self, plain: &str) {
            let (n, tight, plain_tight) = (self.near, self.tight, self.plain_tight);
            assert!(n > 60, "{n} near pairs");
            assert!(tight * 100 >= n * 97, "refined within 1 mm: {tight} of {n}");
            assert!(
                plain_tight * 100 < n * 85,
                "{plain} within 1 mm: {plain_tight} of {n}"
            );
        }
    }

    /// The segment–box distance against the minimum over 200,001 points of the segment, on
    /// random segments inside, across and beside random boxes.
    #[test]
    fn segment_box_nearest_matches_dense_sampling() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut v = |spread: f64| {
            Vector3::new(
                rng.random_range(-spread..spread),
                rng.random_range(-spread..spread),
                rng.random_range(-spread..spread),
            )
        };
        let mut inside = 0;
        for case in 0..400 {
            let e = v(0.3);
            let h = [e.x.abs() + 0.01, e.y.abs() + 0.01, e.z.abs() + 0.01];
            let (p, q) = if case % 10 == 0 {
                let p = v(0.5);
                (p, p) // a point
            } else {
                (v(0.5), v(0.5))
            };
            let (t, d) = segment_box_nearest(&h, &p, &q);
            let at = |t: f64| {
                let x = p + (q - p) * t;
                crate::shape::sdf_box(&h, x.x, x.y, x.z).max(0.0)
            };
            assert!((0.0..=1.0).contains(&t));
            assert!(
                (at(t) - d).abs() < 1e-12,
                "the point at t is {} away, not {d}",
                at(t)
            );
            let n = 200_000;
            let brute = (0..=n)
                .map(|i| at(i as f64 / n as f64))
                .fold(f64::INFINITY, f64::min);
            // The sampled minimum is never below the exact one, and within a sample of it.
            assert!(d <= brute + 1e-12, "{d} > sampled {brute}");
            assert!(
                brute - d <= (q - p).norm() / n as f64 + 1e-12,
                "{d} vs sampled {brute}"
            );
            inside += (d == 0.0) as usize;
        }
        assert!(inside > 20 && inside < 300, "{inside} of 400 touch the box");
    }

    /// The refined box bound never exceeds the distance of densely sampled surface points
    /// (which is never below the true distance), and is tight: for cylinders and capsules
    /// more than 5 mm from a box, within 1 mm of the sampled distance in nearly every pose,
    /// where the separating axes alone are not.
    #[test]
    fn refined_box_bound_is_sound_and_tight() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let shapes = [
            Shape::Cylinder {
                radius_m: 0.06,
                half_height_m: 0.12,
            },
            Shape::Cylinder {
                radius_m: 0.2,
                half_height_m: 0.01,
            },
            Shape::Capsule {
                radius_m: 0.05,
                half_height_m: 0.2,
            },
        ];
        let boxes = [[0.3, 0.02, 0.2], [0.05, 0.05, 0.05], [0.4, 0.15, 0.01]];
        let mut tally = Tally::default();
        for case in 0..900 {
            let shape = &shapes[case % 3];
            let h = boxes[(case / 3) % 3];
            let local = pose(&mut rng, 0.45);
            let s = swept(shape, &local);
            let plain = box_swept_bound(&h, &s);
            let refined = box_swept_refined(&h, &s, f64::INFINITY);
            tally.check(
                shape,
                &local,
                &Shape::Box { half_extents_m: h },
                refined,
                plain,
            );
        }
        tally.assert_tight("separating axes");
    }

    /// The refined bound of two cylinders (or a cylinder and a capsule) never exceeds the
    /// distance of densely sampled surface points of one from the other, and is tight: within
    /// 1 mm of it for nearly every pair more than 5 mm apart.
    #[test]
    fn refined_swept_bound_is_sound_and_tight() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let shapes = [
            Shape::Cylinder {
                radius_m: 0.06,
                half_height_m: 0.12,
            },
            Shape::Cylinder {
                radius_m: 0.035,
                half_height_m: 0.025,
            },
            Shape::Capsule {
                radius_m: 0.05,
                half_height_m: 0.2,
            },
        ];
        let mut tally = Tally::default();
        for case in 0..900 {
            let (sa, sb) = (&shapes[case % 3], &shapes[(case / 3) % 2]);
            let (pa, pb) = (pose(&mut rng, 0.25), pose(&mut rng, 0.25));
            let (a, b) = (swept(sa, &pa), swept(sb, &pb));
            let plain = swept_swept_bound(&a, &b);
            let refined = swept_swept_refined(&a, &b, f64::INFINITY);
            // `sb` is a cylinder at the origin in `sb`'s frame: sample `sa`'s surface there.
            tally.check(sa, &(pb.inverse() * pa), sb, refined, plain);
        }
        tally.assert_tight("capsule and axes");
    }
}
