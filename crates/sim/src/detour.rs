//! The detour field: how much farther than the straight line the TCP has to travel to the
//! target around the episode's obstacles — the potential of the reward's optional detour term.
//!
//! # Why
//! TSR's shaping `Φ(d_prev) − Φ(d)` pays Euclidean progress. Behind a wall, over a shelf board
//! or out of a cage every path to the target first moves *away* from it, which that shaping
//! charges for; with γ = 0.9 the learner looks about ten steps ahead and settles in front of
//! the obstacle (the remaining failures of the obstacle policy are such stops, not contacts).
//! Paying progress along the obstacle-avoiding path instead turns the detour into the greedy
//! direction. The term is a potential difference like TSR's, so every closed loop still earns
//! nothing (Ng, Harada & Russell 1999).
//!
//! # The field
//! A lattice of nodes `n = o + h·(i, j, k)` (cell `h`, `base` frame) over the box of the
//! episode's start TCP and target grown by `margin` (clipped to the workspace), each joined to
//! the nodes of the 98 primitive moves within two cells (module `neighbour_offsets`).
//! * **Blocked nodes.** With the tool held down, the wrist and flange stand above the TCP: a
//!   node is blocked when the vertical probe from it up to `probe_height` (the lattice nodes
//!   of that column) comes within `probe_radius` of a non-support obstacle,
//!   `min_k sd(n + k·h·ẑ) < r`, `sd` the signed distance of
//!   [`CollisionModel::nearest_obstacle`] (the table is a support and never blocks).
//! * **Geodesic distance** `D(n)`: Dijkstra from the target over the free nodes. The 8 nodes of
//!   the target's cell start at their Euclidean distance to it (even when blocked); an edge
//!   costs its length and never enters a blocked node (nor jumps one: a two-cell move needs
//!   its halfway nodes free).
//! * **Free-space distance** `E(n)`: the same search on the same lattice without obstacles.
//! * **Detour** `δ(n) = max(0, D(n) − E(n))` at the nodes the search reached (the others,
//!   blocked or enclosed, are unknown): the lattice's own bias cancels, so on an unobstructed
//!   line of sight `δ ≈ 0`. `δ(p)` at any point is the trilinear interpolation of the known
//!   nodes of its cell, the weights renormalised (the point clamped into the lattice); with
//!   none known, the value of the nearest known node within three cells, else 0. In free
//!   space `D` is 1-Lipschitz and `E` too, so a step of length `s` changes `δ` by at most
//!   about `2s`: the term stays of the order of TSR's own shaping.
//!
//! An episode with no non-support obstacle has no field at all (`δ ≡ 0`).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use m2acd_scene::CollisionModel;

use crate::config::Aabb;
use crate::task::dist;
use crate::SimError;

/// The lattice parameters of a [`DetourField`] (the reward's `detour_*` fields).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetourParams {
    /// Lattice cell `h`, m.
    pub cell_m: f64,
    /// Radius `r` of the vertical probe above the TCP, m.
    pub probe_radius_m: f64,
    /// Height of the probe above the TCP, m (the nodes up to it are tested).
    pub probe_height_m: f64,
    /// The lattice spans the box of start TCP and target grown by this, m.
    pub margin_m: f64,
}

/// The detour potential of one episode (module docs).
#[derive(Debug, Clone)]
pub struct DetourField {
    origin_m: [f64; 3],
    cell_m: f64,
    dims: [usize; 3],
    /// `δ(n)` per node, index `i + nx (j + ny k)`.
    detour_m: Vec<f64>,
}

impl DetourField {
    /// Builds the field of the episode from `start_m` to `target_m` (TCP positions, `base`
    /// frame) among the obstacles of `model`, on the lattice of `params` inside `workspace`.
    /// `None` when the model has no non-support obstacle (the detour is then 0 everywhere).
    pub fn build(
        model: &CollisionModel,
        start_m: [f64; 3],
        target_m: [f64; 3],
        workspace: &Aabb,
        params: &DetourParams,
    ) -> Result<Option<Self>, SimError> {
        if model.nearest_obstacle(target_m).is_none() {
            return Ok(None);
        }
        let h = params.cell_m;
        let mut origin_m = [0.0; 3];
        let mut dims = [0usize; 3];
        for a in 0..3 {
            let lo = (start_m[a].min(target_m[a]) - params.margin_m).max(workspace.min_m[a]);
            let hi = (start_m[a].max(target_m[a]) + params.margin_m).min(workspace.max_m[a]);
            origin_m[a] = lo;
            dims[a] = ((hi - lo) / h).ceil().max(1.0) as usize + 1;
        }
        let [nx, ny, nz] = dims;
        let count = nx * ny * nz;
        if count > 4_000_000 {
            return Err(SimError::InvalidConfig(format!(
                "reward: the detour lattice would have {count} nodes; raise detour_cell_m"
            )));
        }
        let node = |i: usize, j: usize, k: usize| -> [f64; 3] {
            [
                origin_m[0] + h * i as f64,
                origin_m[1] + h * j as f64,
                origin_m[2] + h * k as f64,
            ]
        };
        // Signed distance of every node, then the vertical probe's minimum over its column.
        let mut sd = vec![f64::INFINITY; count];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if let Some(n) = model.nearest_obstacle(node(i, j, k)) {
                        sd[i + nx * (j + ny * k)] = n.signed_distance_m;
                    }
                }
            }
        }
        let column = (params.probe_height_m / h).round() as usize;
        let mut blocked = vec![false; count];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let top = (k + column).min(nz - 1);
                    blocked[i + nx * (j + ny * k)] =
                        (k..=top).any(|kk| sd[i + nx * (j + ny * kk)] < params.probe_radius_m);
                }
            }
        }
        let offsets = neighbour_offsets(h);
        // The start nodes: the corners of the target's cell (clamped into the lattice).
        let cell_of = |p: f64, a: usize| -> usize {
            (((p - origin_m[a]) / h).floor().max(0.0) as usize).min(dims[a] - 1)
        };
        let (ti, tj, tk) = (
            cell_of(target_m[0], 0),
            cell_of(target_m[1], 1),
            cell_of(target_m[2], 2),
        );
        let mut seeds: Vec<(usize, f64)> = Vec::with_capacity(8);
        for dk in 0..2 {
            for dj in 0..2 {
                for di in 0..2 {
                    let (i, j, k) = (
                        (ti + di).min(nx - 1),
                        (tj + dj).min(ny - 1),
                        (tk + dk).min(nz - 1),
                    );
                    let id = i + nx * (j + ny * k);
                    if !seeds.iter().any(|s| s.0 == id) {
                        seeds.push((id, dist(node(i, j, k), target_m)));
                    }
                }
            }
        }
        // D over the free nodes, E on the same lattice without obstacles.
        let geo = lattice_distances(dims, &seeds, &offsets, Some(&blocked));
        let free = lattice_distances(dims, &seeds, &offsets, None);
        // Unknown (NaN): blocked nodes, and free ones the search never reached (enclosed).
        let detour_m = geo
            .iter()
            .zip(&free)
            .map(|(d, e)| {
                if d.is_finite() {
                    (d - e).max(0.0)
                } else {
                    f64::NAN
                }
            })
            .collect();
        Ok(Some(Self {
            origin_m,
            cell_m: h,
            dims,
            detour_m,
        }))
    }

    /// The detour `δ(p)` at a point (m, `base` frame): trilinear in the nodes of its cell, the
    /// point clamped into the lattice.
    pub fn detour_m(&self, p_m: [f64; 3]) -> f64 {
        let [nx, ny, nz] = self.dims;
        let mut base = [0usize; 3];
        let mut frac = [0.0f64; 3];
        for a in 0..3 {
            let n = self.dims[a];
            let u = ((p_m[a] - self.origin_m[a]) / self.cell_m).clamp(0.0, (n - 1) as f64);
            let b = (u.floor() as usize).min(n.saturating_sub(2));
            base[a] = b;
            frac[a] = if n > 1 { u - b as f64 } else { 0.0 };
        }
        let (mut v, mut weight) = (0.0, 0.0);
        for dk in 0..2 {
            for dj in 0..2 {
                for di in 0..2 {
                    let (i, j, k) = (
                        (base[0] + di).min(nx - 1),
                        (base[1] + dj).min(ny - 1),
                        (base[2] + dk).min(nz - 1),
                    );
                    let d = self.detour_m[i + nx * (j + ny * k)];
                    if d.is_nan() {
                        continue;
                    }
                    let w = (if di == 1 { frac[0] } else { 1.0 - frac[0] })
                        * (if dj == 1 { frac[1] } else { 1.0 - frac[1] })
                        * (if dk == 1 { frac[2] } else { 1.0 - frac[2] });
                    v += w * d;
                    weight += w;
                }
            }
        }
        if weight > 1e-9 {
            return v / weight;
        }
        // Every corner unknown (the point inside an obstacle's probe margin): the nearest known
        // node within three cells, else no detour.
        let mut best = (f64::INFINITY, 0.0);
        let lo = |b: usize| b.saturating_sub(2);
        for k in lo(base[2])..(base[2] + 4).min(nz) {
            for j in lo(base[1])..(base[1] + 4).min(ny) {
                for i in lo(base[0])..(base[0] + 4).min(nx) {
                    let d = self.detour_m[i + nx * (j + ny * k)];
                    if d.is_nan() {
                        continue;
                    }
                    let q = [
                        self.origin_m[0] + self.cell_m * i as f64,
                        self.origin_m[1] + self.cell_m * j as f64,
                        self.origin_m[2] + self.cell_m * k as f64,
                    ];
                    let r = dist(q, p_m);
                    if r < best.0 {
                        best = (r, d);
                    }
                }
            }
        }
        best.1
    }

    /// Number of lattice nodes per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
}

/// The lattice moves `(di, dj, dk)` with components in `−2..=2`, primitive (their gcd is 1:
/// no move repeats a shorter one), and their lengths `h·‖(di, dj, dk)‖`: 98 directions, whose
/// path lengths overestimate a straight segment by at most a few per cent (the 26-neighbour
/// lattice: up to 8 %, too coarse for the difference `D − E` of two bent paths).
fn neighbour_offsets(h: f64) -> Vec<([isize; 3], f64)> {
    fn gcd(a: isize, b: isize) -> isize {
        if b == 0 {
            a.abs()
        } else {
            gcd(b, a % b)
        }
    }
    let mut out = Vec::with_capacity(98);
    for dk in -2isize..=2 {
        for dj in -2isize..=2 {
            for di in -2isize..=2 {
                if gcd(gcd(di, dj), dk) == 1 {
                    let len = h * ((di * di + dj * dj + dk * dk) as f64).sqrt();
                    out.push(([di, dj, dk], len));
                }
            }
        }
    }
    out
}

/// Dijkstra on the lattice from `seeds` (node, initial distance); an edge costs its length.
/// With `blocked`, no edge enters a blocked node, and a two-cell move also needs both nodes
/// halfway along it free (so it cannot jump a blocked layer one node thick). Costs are
/// non-negative, so their bit patterns order like the values.
fn lattice_distances(
    dims: [usize; 3],
    seeds: &[(usize, f64)],
    offsets: &[([isize; 3], f64)],
    blocked: Option<&[bool]>,
) -> Vec<f64> {
    let [nx, ny, nz] = dims;
    let inside = |i: isize, j: isize, k: isize| {
        i >= 0 && j >= 0 && k >= 0 && i < nx as isize && j < ny as isize && k < nz as isize
    };
    let id_of = |i: isize, j: isize, k: isize| i as usize + nx * (j as usize + ny * k as usize);
    let mut d = vec![f64::INFINITY; nx * ny * nz];
    let mut heap = BinaryHeap::new();
    for &(id, d0) in seeds {
        if d0 < d[id] {
            d[id] = d0;
            heap.push(Reverse((d0.to_bits(), id)));
        }
    }
    while let Some(Reverse((bits, id))) = heap.pop() {
        let di = f64::from_bits(bits);
        if di > d[id] {
            continue;
        }
        let at = [
            (id % nx) as isize,
            ((id / nx) % ny) as isize,
            (id / (nx * ny)) as isize,
        ];
        for &(off, len) in offsets {
            let (i, j, k) = (at[0] + off[0], at[1] + off[1], at[2] + off[2]);
            if !inside(i, j, k) {
                continue;
            }
            let nid = id_of(i, j, k);
            if let Some(b) = blocked {
                if b[nid] {
                    continue;
                }
                if off.iter().any(|c| c.abs() == 2) {
                    // The halfway nodes: each component halved, rounded towards and away from 0.
                    let near = off.map(|c| c / 2);
                    let far = off.map(|c| c - c / 2);
                    let free = |h: [isize; 3]| {
                        let (a, bb, c) = (at[0] + h[0], at[1] + h[1], at[2] + h[2]);
                        !b[id_of(a, bb, c)]
                    };
                    if !free(near) || !free(far) {
                        continue;
                    }
                }
            }
            let nd = di + len;
            if nd < d[nid] {
                d[nid] = nd;
                heap.push(Reverse((nd.to_bits(), nid)));
            }
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lattice_has_the_98_primitive_moves_within_two_cells() {
        let offsets = neighbour_offsets(0.5);
        assert_eq!(offsets.len(), 98);
        // 26 unit-cube moves, then 72 with a component of 2 (all primitive).
        assert_eq!(
            offsets
                .iter()
                .filter(|(o, _)| o.iter().all(|c| c.abs() <= 1))
                .count(),
            26
        );
        for (o, len) in &offsets {
            let n = ((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) as f64).sqrt();
            assert_eq!(*len, 0.5 * n);
        }
    }

    /// Straight along an axis the lattice distance is exact, and a blocked layer one node
    /// thick is gone round, not jumped by a two-cell move.
    #[test]
    fn a_blocked_layer_one_node_thick_is_not_jumped() {
        let dims = [7, 5, 1];
        let offsets: Vec<_> = neighbour_offsets(1.0)
            .into_iter()
            .filter(|(o, _)| o[2] == 0)
            .collect();
        let seeds = [(0usize, 0.0)];
        let free = lattice_distances(dims, &seeds, &offsets, None);
        assert_eq!(free[6], 6.0);
        // A wall at i = 3 for j = 0..=3 (open at j = 4).
        let mut blocked = vec![false; 35];
        for j in 0..4 {
            blocked[3 + 7 * j] = true;
        }
        let geo = lattice_distances(dims, &seeds, &offsets, Some(&blocked));
        assert!(geo[3].is_infinite());
        // Round the open end: (0,0) → (3,4) → (6,0), each leg no shorter than its chord.
        let chord = 2.0 * 5.0f64;
        assert!(geo[6] >= chord - 1e-12, "{}", geo[6]);
        assert!(geo[6] < chord * 1.03, "{}", geo[6]);
    }

    #[test]
    fn unknown_corners_are_left_out_of_the_interpolation() {
        let field = DetourField {
            origin_m: [0.0; 3],
            cell_m: 1.0,
            dims: [2, 2, 2],
            detour_m: vec![1.0, f64::NAN, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        };
        assert_eq!(field.detour_m([0.9, 0.1, 0.1]), 1.0);
        let all_unknown = DetourField {
            detour_m: vec![f64::NAN; 8],
            ..field
        };
        assert_eq!(all_unknown.detour_m([0.5, 0.5, 0.5]), 0.0);
    }
}
