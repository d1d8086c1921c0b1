//! Clearance tables of robot–robot pairs: a precomputed lower bound of a self pair's signed
//! distance over a grid of the joints between its links, so that the pairs that sit close in
//! most configurations (the Panda's wrist against its hand) cost one lookup instead of tens of
//! sphere tests.
//!
//! **Which pairs.** A tested pair `(a, b)` whose links carry spheres only and are separated
//! by one or two revolute joints with finite limits (`J`, the joints whose child lies between
//! the two chain links). Their relative pose, and so their distance `d(q)`, depends on `q_J`
//! alone: the joints above both links move them rigidly together.
//!
//! **The bound.** Each joint `j ∈ J` is cut into `n_j` cells of width `h_j` over its limits.
//! At a cell's centre `c` the pair's distance `d(c)` is computed (the spheres' closed form,
//! the other joints at the neutral configuration). Turning joint `j` by `δ` moves any point of
//! the far link's sphere centres, relative to the near link, by at most `r_j |δ|`, where `r_j`
//! bounds the distance from joint `j`'s axis point to those centres (the link offsets from
//! joint `j` down to the far link plus the centre's offset: lengths that no joint changes),
//! so for every `q` of the cell
//!
//! ```text
//! d(q) ≥ d(c) − Σ_{j ∈ J} r_j h_j / 2,
//! ```
//!
//! stored (rounded down by 1 µm, in `f32`) as the cell's bound. A query outside the joint
//! limits has no cell and gets `−∞` (no cull).
//!
//! **Use.** A query skips the pair when the bound already clears its threshold (the padding
//! for contact tests, the running minimum for distances, the step limit of
//! [`super::CollisionModel::safe_step`]): the pair's exact distance could not have changed the
//! answer, so **no answer changes** — only the work does.
//!
//! **Size.** `n_j = ⌈r_j (hi_j − lo_j) / (2 TARGET_MARGIN_M)⌉`, at most [`MAX_CELLS_PER_AXIS`]:
//! the bound is within a few mm of the distance. Cells far from contact (a coarse cell's
//! bound beyond [`FAR_M`]) are filled from the coarse cell without evaluating each one.

use m2acd_kinematics::{JointKind, Robot};

use super::{RobotLink, RobotShape};
use crate::shape::Shape;

/// Wanted margin `r_j h_j / 2` per joint, m.
const TARGET_MARGIN_M: f64 = 1.5e-3;
/// Largest number of cells along one joint.
pub(super) const MAX_CELLS_PER_AXIS: usize = 256;
/// Cells per coarse cell along each joint (the first pass of the build).
const COARSE: usize = 8;
/// A coarse cell whose bound is beyond this fills its fine cells with that bound: precision
/// there would only tighten culls that already hold.
const FAR_M: f64 = 0.05;
/// Rounding of the stored bounds towards −∞, m (covers the `f32` conversion and the FK's
/// round-off).
const ROUND_DOWN_M: f64 = 1e-6;

/// One joint of a table.
#[derive(Debug, Clone, Copy)]
struct Axis {
    joint: usize,
    lo: f64,
    /// `n / (hi − lo)`.
    inv_h: f64,
    n: usize,
}

/// The clearance table of one robot–robot pair (see the module docs).
#[derive(Debug, Clone)]
pub(super) struct PairTable {
    /// The joints between the pair's links (one or two), first axis slowest in `lower_m`.
    axes: Vec<Axis>,
    /// Lower bound of the pair's signed distance over each cell, m.
    lower_m: Vec<f32>,
    /// `Σ r_j h_j / 2` of the fine cells, m: how far a near-contact bound lies below the
    /// distance at the cell's centre (kept for the tests).
    #[cfg_attr(not(test), allow(dead_code))]
    margin_m: f64,
}

impl PairTable {
    /// A lower bound of the pair's signed distance at `q` (`−∞` outside the joint limits).
    #[inline]
    pub(super) fn lower_bound(&self, q: &[f64]) -> f64 {
        let mut idx = 0;
        for a in &self.axes {
            let u = (q[a.joint] - a.lo) * a.inv_h;
            // The last cell includes the upper limit.
            if !(u >= 0.0 && u <= a.n as f64) {
                return f64::NEG_INFINITY;
            }
            idx = idx * a.n + (u as usize).min(a.n - 1);
        }
        f64::from(self.lower_m[idx])
    }
}

/// What the build needs of the model.
pub(super) struct PairSource<'a> {
    pub robot: &'a Robot,
    pub links: &'a [RobotLink],
    pub shapes: &'a [RobotShape],
    pub joint_child: &'a [usize],
    /// `step[c]`: distance between the origins of chain links `c − 1` and `c`.
    pub step_m: &'a [f64],
}

impl PairSource<'_> {
    /// The table of pair `(a, b)`, if it is one of the pairs of the module docs.
    pub(super) fn table(&self, a: usize, b: usize) -> Option<PairTable> {
        let (la, lb) = (&self.links[a], &self.links[b]);
        let sphere = |k: usize| matches!(self.shapes[k].shape, Shape::Sphere { .. });
        if !la.shapes.clone().chain(lb.shapes.clone()).all(sphere) {
            return None;
        }
        let (lo_c, hi_c) = (
            la.chain_link.min(lb.chain_link),
            la.chain_link.max(lb.chain_link),
        );
        let joints: Vec<usize> = (0..self.joint_child.len())
            .filter(|&j| self.joint_child[j] > lo_c && self.joint_child[j] <= hi_c)
            .collect();
        if joints.is_empty() || joints.len() > 2 {
            return None;
        }
        let (lower, upper, kinds) = (
            self.robot.lower_limits_rad(),
            self.robot.upper_limits_rad(),
            self.robot.joint_kinds(),
        );
        // `r_j` of the module docs, for the far link's sphere centres.
        let far = if la.chain_link > lb.chain_link {
            la
        } else {
            lb
        };
        let reach: Vec<f64> = joints
            .iter()
            .map(|&j| {
                let along: f64 = self.step_m[self.joint_child[j] + 1..=far.chain_link]
                    .iter()
                    .sum();
                far.shapes
                    .clone()
                    .map(|k| along + self.shapes[k].local.translation.vector.norm())
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut axes = Vec::new();
        for (&j, &r) in joints.iter().zip(&reach) {
            let (lo, hi) = (lower[j], upper[j]);
            if kinds[j] != JointKind::Revolute || !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return None;
            }
            let want = (r * (hi - lo) / (2.0 * TARGET_MARGIN_M)).ceil();
            // A multiple of the coarse factor, so coarse cells tile the fine grid.
            let n = ((want as usize).clamp(COARSE, MAX_CELLS_PER_AXIS) / COARSE) * COARSE;
            axes.push(Axis {
                joint: j,
                lo,
                inv_h: n as f64 / (hi - lo),
                n,
            });
        }
        let margin = |scale: f64| -> f64 {
            axes.iter()
                .zip(&reach)
                .map(|(ax, r)| r * scale / ax.inv_h / 2.0)
                .sum()
        };
        let (fine_margin, coarse_margin) = (margin(1.0), margin(COARSE as f64));

        let mut eval = PairEval::new(self, a, b);
        let dims: Vec<usize> = axes.iter().map(|ax| ax.n).collect();
        let total: usize = dims.iter().product();
        let mut lower_m = vec![f32::NAN; total];
        // Cell centre of axis `ax`, cell `k` of a grid `scale` times coarser.
        let centre =
            |ax: &Axis, k: usize, scale: usize| ax.lo + (k as f64 + 0.5) * scale as f64 / ax.inv_h;
        let coarse_dims: Vec<usize> = dims.iter().map(|n| n / COARSE).collect();
        let coarse_total: usize = coarse_dims.iter().product();
        for ck in 0..coarse_total {
            let cidx = unravel(ck, &coarse_dims);
            for (ax, &k) in axes.iter().zip(&cidx) {
                eval.q[ax.joint] = centre(ax, k, COARSE);
            }
            let coarse_bound = eval.distance() - coarse_margin;
            // Fine cells of this coarse cell.
            let fine_per: usize = COARSE.pow(axes.len() as u32);
            for fk in 0..fine_per {
                let sub = unravel(fk, &vec![COARSE; axes.len()]);
                let fidx: Vec<usize> = cidx.iter().zip(&sub).map(|(c, s)| c * COARSE + s).collect();
                let bound = if coarse_bound > FAR_M {
                    coarse_bound
                } else {
                    for (ax, &k) in axes.iter().zip(&fidx) {
                        eval.q[ax.joint] = centre(ax, k, 1);
                    }
                    eval.distance() - fine_margin
                };
                lower_m[ravel(&fidx, &dims)] = round_down(bound);
            }
        }
        Some(PairTable {
            axes,
            lower_m,
            margin_m: fine_margin,
        })
    }
}

/// `x − ROUND_DOWN_M` as `f32`, never above `x`.
fn round_down(x: f64) -> f32 {
    let mut v = (x - ROUND_DOWN_M) as f32;
    while f64::from(v) > x {
        v = v.next_down();
    }
    v
}

fn unravel(mut k: usize, dims: &[usize]) -> Vec<usize> {
    let mut out = vec![0; dims.len()];
    for (o, &n) in out.iter_mut().zip(dims).rev() {
        *o = k % n;
        k /= n;
    }
    out
}

fn ravel(idx: &[usize], dims: &[usize]) -> usize {
    idx.iter().zip(dims).fold(0, |acc, (&i, &n)| acc * n + i)
}

/// The exact distance of one pair at a configuration (the build's evaluator).
struct PairEval<'s, 'a> {
    src: &'s PairSource<'a>,
    a: usize,
    b: usize,
    q: Vec<f64>,
    frames: Vec<[f64; 12]>,
    /// Link `b`'s sphere centres and radii (scratch).
    placed_b: Vec<([f64; 3], f64)>,
}

impl<'s, 'a> PairEval<'s, 'a> {
    fn new(src: &'s PairSource<'a>, a: usize, b: usize) -> Self {
        Self {
            src,
            a,
            b,
            q: src.robot.neutral_q(),
            frames: vec![[0.0; 12]; src.robot.link_names().len()],
            placed_b: Vec::new(),
        }
    }

    /// `min ‖cᵢ − cⱼ‖ − rᵢ − rⱼ` over the two links' spheres at `self.q`.
    fn distance(&mut self) -> f64 {
        self.src
            .robot
            .link_frames_into(&self.q, &mut self.frames)
            .expect("the neutral configuration with in-limit joints is valid");
        let place = |l: &RobotLink, k: usize| -> [f64; 3] {
            let f = &self.frames[l.chain_link];
            let l = &self.src.shapes[k].local.translation;
            let (x, y, z) = (l.x, l.y, l.z);
            [
                f[0] * x + f[1] * y + f[2] * z + f[3],
                f[4] * x + f[5] * y + f[6] * z + f[7],
                f[8] * x + f[9] * y + f[10] * z + f[11],
            ]
        };
        let (la, lb) = (&self.src.links[self.a], &self.src.links[self.b]);
        let mut pb = std::mem::take(&mut self.placed_b);
        pb.clear();
        pb.extend(
            lb.shapes
                .clone()
                .map(|k| (place(lb, k), self.src.shapes[k].radius)),
        );
        let mut best = f64::INFINITY;
        for i in la.shapes.clone() {
            let (ci, ri) = (place(la, i), self.src.shapes[i].radius);
            for (cj, rj) in &pb {
                let d =
                    ((ci[0] - cj[0]).powi(2) + (ci[1] - cj[1]).powi(2) + (ci[2] - cj[2]).powi(2))
                        .sqrt()
                        - ri
                        - rj;
                best = best.min(d);
            }
        }
        self.placed_b = pb;
        best
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::sync::Arc;

    use m2acd_kinematics::Robot;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::super::{CollisionModel, CollisionOptions};
    use super::*;
    use crate::Scene;

    fn mbm() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm")
    }

    fn panda(scene: &Scene) -> CollisionModel {
        let urdf = std::fs::read_to_string(mbm().join("robot/panda_spherized.urdf")).unwrap();
        let srdf = std::fs::read_to_string(mbm().join("robot/panda.srdf")).unwrap();
        let robot = Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap();
        let options = CollisionOptions::default().with_srdf(&srdf).unwrap();
        CollisionModel::new(&robot, scene, &options).unwrap()
    }

    fn random_q(model: &CollisionModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let r = model.robot();
        r.lower_limits_rad()
            .iter()
            .zip(r.upper_limits_rad())
            .map(|(&l, &h)| rng.random_range(l..=h))
            .collect()
    }

    /// `min ‖cᵢ − cⱼ‖ − rᵢ − rⱼ` over links `a` and `b`'s spheres, placed by the model's own
    /// FK at `q` (every joint as given).
    fn sphere_pair_distance(
        model: &CollisionModel,
        ws: &mut super::super::CollisionWorkspace,
        q: &[f64],
        a: usize,
        b: usize,
    ) -> f64 {
        model.place(ws, q).unwrap();
        model.place_link(ws, a);
        model.place_link(ws, b);
        let mut best = f64::INFINITY;
        for i in model.links[a].shapes.clone() {
            for j in model.links[b].shapes.clone() {
                let d = (model.shape_center(ws, i) - model.shape_center(ws, j)).norm()
                    - model.shape_r[i]
                    - model.shape_r[j];
                best = best.min(d);
            }
        }
        best
    }

    /// The stored bound never exceeds the pair's distance, recomputed from scratch at random
    /// configurations of all seven joints (the other joints are not fixed at neutral here).
    #[test]
    fn bounds_are_below_the_exact_pair_distance() {
        let model = panda(&Scene::new());
        let with: Vec<usize> = (0..model.self_pairs.len())
            .filter(|&k| model.self_pair_tables[k].is_some())
            .collect();
        assert!(
            with.len() >= 3,
            "the Panda's wrist pairs should have tables: {:?}",
            model.self_pairs()
        );
        let mut ws = model.workspace();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst_gap: f64 = 0.0;
        for &k in &with {
            let (a, b) = model.self_pairs[k];
            let table = model.self_pair_tables[k].as_ref().unwrap();
            for _ in 0..3000 {
                let q = random_q(&model, &mut rng);
                let exact = sphere_pair_distance(&model, &mut ws, &q, a, b);
                let bound = table.lower_bound(&q);
                assert!(
                    bound <= exact,
                    "pair {:?}: bound {bound} above the distance {exact} at {q:?}",
                    model.self_pairs()[k]
                );
                if exact < FAR_M {
                    worst_gap = worst_gap.max(exact - bound);
                }
            }
        }
        // Informative as well as sound: near contact the bound is within twice the margin
        // (the centre's distance is within one margin of the distance anywhere in the cell).
        let margin = with
            .iter()
            .map(|&k| model.self_pair_tables[k].as_ref().unwrap().margin_m)
            .fold(0.0, f64::max);
        assert!(margin < 6e-3, "margin {margin}");
        assert!(
            worst_gap <= 2.0 * margin + 2.0 * ROUND_DOWN_M,
            "bound {worst_gap} m below the distance (margin {margin})"
        );
        // Outside the joint limits there is no cell.
        let mut q = model.robot.neutral_q();
        q[5] = model.robot.upper_limits_rad()[5] + 0.1;
        for &k in &with {
            let t = model.self_pair_tables[k].as_ref().unwrap();
            if t.axes.iter().any(|a| a.joint == 5) {
                assert_eq!(t.lower_bound(&q), f64::NEG_INFINITY);
            }
        }
    }

    /// The tables change no answer: every query of a model with them equals the same query of
    /// the model without them, bit for bit (random configurations of a cage scene, with and
    /// without padding).
    #[test]
    fn tables_change_no_answer() {
        let scene = Scene::from_file(mbm().join("problems/cage_panda/scene0001.yaml")).unwrap();
        for padding in [0.0, 0.02] {
            let mut with = panda(&scene);
            with.padding_m = padding;
            let mut without = with.clone();
            without.self_pair_tables = Arc::new(vec![None; without.self_pairs.len()]);
            let (mut w1, mut w2) = (with.workspace(), without.workspace());
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let mut self_contacts = 0;
            for _ in 0..4000 {
                let q = random_q(&with, &mut rng);
                let dq: Vec<f64> = (0..q.len()).map(|_| rng.random_range(-0.5..0.5)).collect();
                let c1 = with.contacts(&mut w1, &q).unwrap();
                assert_eq!(c1, without.contacts(&mut w2, &q).unwrap());
                self_contacts += usize::from(c1.self_collision);
                assert_eq!(
                    with.is_valid(&mut w1, &q).unwrap(),
                    without.is_valid(&mut w2, &q).unwrap()
                );
                let (p1, p2) = (
                    with.min_distance(&mut w1, &q).unwrap(),
                    without.min_distance(&mut w2, &q).unwrap(),
                );
                assert_eq!(p1.distance_m.to_bits(), p2.distance_m.to_bits());
                assert_eq!((p1.link, p1.other), (p2.link, p2.other));
                assert_eq!(
                    with.safe_step(&mut w1, &q, &dq).unwrap().to_bits(),
                    without.safe_step(&mut w2, &q, &dq).unwrap().to_bits()
                );
                let q1: Vec<f64> = q.iter().zip(&dq).map(|(a, d)| a + d * 0.2).collect();
                assert_eq!(
                    with.motion_valid(&mut w1, &q, &q1).unwrap(),
                    without.motion_valid(&mut w2, &q, &q1).unwrap()
                );
            }
            assert!(
                self_contacts > 20,
                "too few self contacts to compare: {self_contacts}"
            );
        }
    }
}
