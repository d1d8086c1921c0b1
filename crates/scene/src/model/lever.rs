//! The levers of a configuration: how far a link can move along a joint-space direction,
//! from the distances of its ball to the joint axes at the configuration itself.
//!
//! [`CollisionModel::safe_step`] bounds the motion of link `l` along `q + t·dq` by
//! `S_l |t|`, `S_l = Σ_j r_j |dq_j|` over the joints `j` above the link, with `r_j` a bound
//! from joint `j`'s origin to any collision point below it that holds in every
//! configuration. At a given configuration the points are usually much nearer the axes than
//! that (the hand is rarely stretched out along joint 1's lever), and a tighter bound gives
//! longer certified steps:
//!
//! - A point `p` of the link moves at speed `≤ Σ_j |dq_j| ρ_j(t)`, `ρ_j` its distance from
//!   joint `j`'s axis (each joint turns `p` about its axis, whatever the others do).
//! - At `t = 0`, `ρ_j(0) ≤ min(‖(c_l − o_j) × z_j‖ + R_l, r_j)`: the link ball's centre `c_l`
//!   and radius `R_l`, joint `j`'s world origin `o_j` and unit axis `z_j`.
//! - Only the joints between `j` and the link move `p` relative to joint `j`'s axis, at speed
//!   at most `V_j = Σ_{k below j, above l} r_k |dq_k|`, and the distance to an axis is
//!   1-Lipschitz, so `ρ_j(t) ≤ ρ_j(0) + V_j |t|`.
//! - Integrating: `‖p(t) − p(0)‖ ≤ A_l |t| + B_l t²`, `A_l = Σ_j |dq_j| ρ_j(0)`,
//!   `B_l = ½ Σ_j |dq_j| V_j`, backwards as forwards.
//!
//! For revolute chains only (a prismatic joint lengthens the levers of the joints above it;
//! such chains keep the linear bound). `A_l` is rounded up by 1e-12 of itself against the
//! round-off of the cross products.

use super::{CollisionModel, CollisionWorkspace};

impl CollisionModel {
    /// `(A_l, B_l)` of the module docs for link `l` at the placed configuration along `dq`,
    /// over the joints whose child is below chain link `above` (`0`: every joint; a robot–robot
    /// pair passes its near link's, as the joints above both move them rigidly together and
    /// the far link's motion relative to the near one is what counts).
    pub(super) fn link_lever(
        &self,
        ws: &CollisionWorkspace,
        l: usize,
        above: usize,
        dq: &[f64],
    ) -> (f64, f64) {
        let chain_link = self.links[l].chain_link;
        let (cx, cy, cz) = (ws.link_x[l], ws.link_y[l], ws.link_z[l]);
        let radius = self.link_r[l];
        // `v`: `V_j` of the joint before the current one (the sum runs from the link upwards).
        let (mut a_sum, mut b_sum, mut v) = (0.0, 0.0, 0.0);
        for j in (0..dq.len()).rev() {
            let c = self.joint_child[j];
            let w = dq[j].abs();
            if c > chain_link || c <= above || w == 0.0 {
                continue;
            }
            let (f, z) = (&ws.frames[c], &self.joint_axis[j]);
            let (zx, zy, zz) = (
                f[0] * z[0] + f[1] * z[1] + f[2] * z[2],
                f[4] * z[0] + f[5] * z[1] + f[6] * z[2],
                f[8] * z[0] + f[9] * z[1] + f[10] * z[2],
            );
            let (px, py, pz) = (cx - f[3], cy - f[7], cz - f[11]);
            let (ux, uy, uz) = (py * zz - pz * zy, pz * zx - px * zz, px * zy - py * zx);
            let rho = ((ux * ux + uy * uy + uz * uz).sqrt() + radius).min(self.joint_reach_m[j]);
            a_sum += w * rho;
            b_sum += w * v;
            v += w * self.joint_reach_m[j];
        }
        (a_sum * (1.0 + 1e-12), 0.5 * b_sum)
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use m2acd_kinematics::Robot;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::super::{CollisionModel, CollisionOptions};
    use crate::Scene;

    fn panda() -> CollisionModel {
        let mbm = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mbm");
        let urdf = std::fs::read_to_string(mbm.join("robot/panda_spherized.urdf")).unwrap();
        let robot = Robot::from_urdf_str(&urdf, "panda_link0", "panda_link8").unwrap();
        CollisionModel::new(&robot, &Scene::default(), &CollisionOptions::default()).unwrap()
    }

    /// The points of link `l` the test follows, in its chain link's frame: every sphere's
    /// centre and the six points of its surface on the frame's axes.
    fn link_points(model: &CollisionModel, l: usize) -> Vec<Vector3<f64>> {
        let mut points = Vec::new();
        for k in model.links[l].shapes.clone() {
            let c = Vector3::new(model.shape_lx[k], model.shape_ly[k], model.shape_lz[k]);
            points.push(c);
            for axis in 0..3 {
                for sign in [-1.0, 1.0] {
                    points.push(c + Vector3::ith(axis, sign * model.shape_r[k]));
                }
            }
        }
        points
    }

    /// The points `local` of chain link `c` at `q` in the frame of chain link `above` (`0`:
    /// the base), by the model's FK.
    fn placed(
        model: &CollisionModel,
        ws: &mut super::CollisionWorkspace,
        q: &[f64],
        (c, above): (usize, usize),
        local: &[Vector3<f64>],
    ) -> Vec<Vector3<f64>> {
        model.place(ws, q).unwrap();
        let (f, g) = (ws.frames[c], ws.frames[above]);
        local
            .iter()
            .map(|p| {
                let w = Vector3::new(
                    f[0] * p.x + f[1] * p.y + f[2] * p.z + f[3] - g[3],
                    f[4] * p.x + f[5] * p.y + f[6] * p.z + f[7] - g[7],
                    f[8] * p.x + f[9] * p.y + f[10] * p.z + f[11] - g[11],
                );
                // `Rᵀ w` with `R` rows first.
                Vector3::new(
                    g[0] * w.x + g[4] * w.y + g[8] * w.z,
                    g[1] * w.x + g[5] * w.y + g[9] * w.z,
                    g[2] * w.x + g[6] * w.y + g[10] * w.z,
                )
            })
            .collect()
    }

    /// Along random directions from random configurations, both ways, every followed point
    /// of every link stays within `A t + B t²` of where it started, in the base frame and, for
    /// the lever over the joints below a random chain link, in that link's frame (the
    /// motion a robot–robot pair sees; the largest displacement
    /// sampled at 100 parameters up to steps of 0.05–3 rad of the largest joint); and the
    /// lever is tighter than the linear bound `S_l` on most links, the point of it. (These
    /// random motions never needed the quadratic term: the ball radius in `ρ_j(0)` covers
    /// what the joints below add; it is there for the motions that carry a link away from an
    /// axis it starts on.)
    #[test]
    fn links_move_no_farther_than_their_levers_allow() {
        let model = panda();
        assert!(model.all_revolute);
        let mut ws = model.workspace();
        let robot = model.robot().clone();
        let (lo, hi) = (robot.lower_limits_rad(), robot.upper_limits_rad());
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut tighter, mut links_seen, mut worst_ratio) = (0, 0, 0.0_f64);
        for _ in 0..60 {
            let q: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
            let dq: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
            for l in 0..model.links.len() {
                let c = model.links[l].chain_link;
                // Every joint (an obstacle pair), or the joints below a random chain link
                // above this one (a robot–robot pair).
                let above = if rng.random_bool(0.5) || c == 0 {
                    0
                } else {
                    rng.random_range(0..c)
                };
                let local = link_points(&model, l);
                let start = placed(&model, &mut ws, &q, (c, above), &local);
                let (a, b) = model.link_lever(&ws, l, above, &dq);
                let s_l: f64 = (0..7)
                    .filter(|&j| model.joint_child[j] <= c && model.joint_child[j] > above)
                    .map(|j| model.joint_reach_m[j] * dq[j].abs())
                    .sum();
                links_seen += 1;
                if a < 0.9 * s_l {
                    tighter += 1;
                }
                assert!(a <= s_l * (1.0 + 1e-9), "link {l}: A {a} above S {s_l}");
                let largest = dq.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
                for reach_rad in [0.05, 0.3, 1.0, 3.0] {
                    let t_end = reach_rad / largest;
                    for sign in [-1.0, 1.0] {
                        for k in 1..=100 {
                            let t = t_end * k as f64 / 100.0;
                            let qt: Vec<f64> =
                                q.iter().zip(&dq).map(|(x, d)| x + sign * t * d).collect();
                            let now = placed(&model, &mut ws, &qt, (c, above), &local);
                            let moved = start
                                .iter()
                                .zip(&now)
                                .map(|(p0, p1)| (p1 - p0).norm())
                                .fold(0.0, f64::max);
                            let bound = a * t + b * t * t;
                            assert!(
                                moved <= bound * (1.0 + 1e-9) + 1e-12,
                                "link {l}, t {t}: moved {moved} m, bound {bound} m"
                            );
                            worst_ratio = worst_ratio.max(moved / bound);
                        }
                    }
                }
            }
        }
        assert!(
            tighter * 2 > links_seen,
            "the lever is tighter than S_l on {tighter} of {links_seen} links"
        );
        // Not vacuous: some sampled motion comes within a factor 3 of the bound.
        assert!(worst_ratio > 0.33, "largest moved / bound {worst_ratio}");
    }
}
