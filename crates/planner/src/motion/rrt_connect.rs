//! RRT-Connect (Kuffner & LaValle, "RRT-Connect: An efficient approach to single-query path
//! planning", ICRA 2000) in joint space.
//!
//! Two trees grow towards each other: one rooted at the start, one at the goal configurations
//! (several roots when the goal is a pose with several IK solutions). Each iteration
//!
//! 1. draws `q_rand` uniformly within the joint limits (a seeded ChaCha8 stream),
//! 2. **extends** tree A from its nearest node towards `q_rand` by at most `range_rad`
//!    (Euclidean joint distance), keeping the new node if the motion is free (the segment
//!    check of `super::checker`),
//! 3. **connects** tree B to that new node: repeated extensions until it is reached (a path)
//!    or a motion collides,
//! 4. swaps the trees — unless **balance** ([`RrtConnect::balance`], the default) keeps a tree
//!    with fewer than half of the other's live nodes (those not cut) growing: the tree trapped in a narrow region
//!    (a start inside a cage or a shelf cell) gets the samples, not the one spreading through
//!    free space.
//!
//! **Dynamic domain** ([`RrtConnect::dynamic_domain`], the default; [`DynamicDomain`]). A
//! sample whose nearest node has failed to extend before and lies farther than that node's
//! radius is dropped after the nearest-node scan, before any collision test: nodes at an
//! obstacle stop drawing the samples that lie behind it (the Voronoi bias of RRTs, which sends
//! most samples to the boundary nodes, is what makes them slow in cages). Dropped samples
//! count as iterations.
//!
//! On the 105 MotionBenchMaker problems (seed 0) the two together cut the collision queries of
//! the searches from 327k to 78k and their instructions from 3.28 G to 1.24 G; balance alone
//! does most of it (125k queries), while the dynamic domain alone, with strict turns, makes it
//! worse (367k). See BENCHMARKS.
//!
//! **Lazy edges** ([`RrtConnect::lazy`], the default). While the trees grow, an edge gets only
//! the coarse contact tests of the segment check (its end and configurations at most 10 cm of
//! swept distance apart: a colliding edge usually fails there). When the trees meet, the
//! edges of the path between the two roots are certified by the conservative advancement
//! (the full segment check), from each root outwards; an edge that fails is cut from its tree
//! with everything below it, and the search goes on. The returned path is certified edge by
//! edge exactly as without laziness; the difference is that the many tree edges that never
//! lie on the path are not certified (most of the work in cluttered scenes).
//!
//! **Restarts** ([`RrtConnect::restart_iterations`]). After `b·L_r` iterations of run `r`
//! (`L` the Luby sequence 1, 1, 2, 1, 1, 2, 4, 1, …, `b` the base) the trees are dropped and
//! the search starts again from the roots with the next random stream (`seed`, then
//! `seed + (r − 1)·⌊2⁶⁴/φ⌋` for run `r`). Restarting by iterations, not by time, keeps the
//! search deterministic. What it buys is wall-clock time in the hardest searches: an
//! iteration's nearest-node scan is linear in the tree's size, so iterations of a tree of 25k
//! nodes cost about twice those of a fresh one, and bounded trees get through more of them
//! within a time limit. It is not fewer iterations: on the SCR3 shelf problem held-out 45,
//! 10 seeds need a median of 38k iterations without restarts and 79k with them (base 8,000);
//! but within 1 s RRT-Connect solves all 100 held-out shelf problems with them and 97–98
//! without (BENCHMARKS). A search that ends within the base never restarts and is unchanged.
//! (Luby, Sinclair & Zuckerman, "Optimal speedup of Las Vegas algorithms", 1993, for the
//! sequence.)
//!
//! Nearest neighbours are found by a linear scan — exact, allocation-free and faster than a
//! k-d tree at the few thousand nodes these problems need — over a copy of the nodes stored
//! joint by joint, so that the distances of a block of nodes are computed side by side.

use std::time::Instant;

use m2acd_scene::{CollisionModel, CollisionWorkspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::checker::Checker;
use super::{Budget, MotionError, MotionPlanner, SearchStats};

/// The RRT-Connect planner and its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtConnect {
    /// Longest extension, rad (Euclidean norm of the joint step; default 1.0).
    pub range_rad: f64,
    /// Certify only the edges of a candidate path (see the module docs; default `true`).
    /// `false` certifies every edge as it is added.
    pub lazy: bool,
    /// Base `b` of the Luby restarts (see the module docs), iterations (default 8,000, chosen
    /// on the SCR3 held-out problems against 1,000, 3,000 and 16,000 with the plain search —
    /// before the dynamic domain, whose dropped samples count as iterations, and not tuned
    /// again since; most problems need far fewer and never restart); 0: never restart.
    pub restart_iterations: u64,
    /// Dynamic-domain sampling (see the module docs); `None`: plain uniform sampling.
    pub dynamic_domain: Option<DynamicDomain>,
    /// Grow the smaller tree (see the module docs; default `true`); `false`: the trees
    /// alternate strictly.
    pub balance: bool,
}

impl Default for RrtConnect {
    fn default() -> Self {
        Self {
            range_rad: 1.0,
            lazy: true,
            restart_iterations: 8000,
            dynamic_domain: Some(DynamicDomain::default()),
            balance: true,
        }
    }
}

impl RrtConnect {
    /// Checks the parameters: `range_rad` finite and `> 0`; a dynamic domain with
    /// `0 < min_radius_rad ≤ radius_rad < ∞` and `0 ≤ alpha < 1`.
    pub fn validate(&self) -> Result<(), MotionError> {
        if !(self.range_rad.is_finite() && self.range_rad > 0.0) {
            return Err(MotionError::InvalidInput(format!(
                "range_rad must be finite and > 0, got {}",
                self.range_rad
            )));
        }
        if let Some(dd) = &self.dynamic_domain {
            let ok = dd.radius_rad.is_finite()
                && dd.min_radius_rad > 0.0
                && dd.min_radius_rad <= dd.radius_rad
                && (0.0..1.0).contains(&dd.alpha);
            if !ok {
                return Err(MotionError::InvalidInput(format!(
                    "dynamic domain: need 0 < min_radius_rad <= radius_rad < inf and \
                     0 <= alpha < 1, got {dd:?}"
                )));
            }
        }
        Ok(())
    }
}

/// The adaptive dynamic domain of Jaillet, Yershova, LaValle & Siméon ("Adaptive tuning of the
/// sampling domain for dynamic-domain RRTs", IROS 2005): each node `n` has a radius `R_n`,
/// `∞` until an extension from it fails. A sample whose nearest node `n` lies farther than `R_n`
/// is dropped before any collision test. A failed extension from `n` sets `R_n = radius_rad`
/// (first failure) or `R_n ← max((1 − α) R_n, min_radius_rad)`; a successful one from a node
/// with a finite radius `R_n ← (1 + α) R_n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicDomain {
    /// `R` after a node's first failed extension, rad (default 4.0).
    pub radius_rad: f64,
    /// Smallest radius, rad (default 1.0).
    pub min_radius_rad: f64,
    /// `α`, the relative change per extension (default 1e-4).
    pub alpha: f64,
}

impl DynamicDomain {
    /// The radius `r` of a node after an extension from it (`trapped`: the motion collided).
    pub fn update(&self, r: &mut f64, trapped: bool) {
        if trapped {
            *r = if r.is_finite() {
                (*r * (1.0 - self.alpha)).max(self.min_radius_rad)
            } else {
                self.radius_rad
            };
        } else if r.is_finite() {
            *r *= 1.0 + self.alpha;
        }
    }
}

impl Default for DynamicDomain {
    fn default() -> Self {
        Self {
            radius_rad: 4.0,
            min_radius_rad: 1.0,
            alpha: 1e-4,
        }
    }
}

/// The Luby sequence `L_r` for `r = 1, 2, …`: 1, 1, 2, 1, 1, 2, 4, 1, 1, 2, 1, 1, 2, 4, 8, …
/// (`L_r = 2^(k−1)` if `r = 2^k − 1`, else `L_{r − 2^(k−1) + 1}` for `2^(k−1) ≤ r < 2^k − 1`).
fn luby(mut r: u64) -> u64 {
    loop {
        // The smallest k with r ≤ 2^k − 1.
        let mut k = 1u32;
        while (1u64 << k) - 1 < r {
            k += 1;
        }
        if r == (1u64 << k) - 1 {
            return 1u64 << (k - 1);
        }
        r -= (1u64 << (k - 1)) - 1;
    }
}

const NO_PARENT: u32 = u32::MAX;

/// Nodes whose distances [`Tree::nearest`] computes side by side.
const BLOCK: usize = 16;
/// Joints summed before [`Tree::nearest`] tests a block against the best distance (once).
/// Chosen by instruction counts of the searches of the MotionBenchMaker cage problems
/// (callgrind): a test after 2, 3, 4, 5 or 6 joints or none at all cost 345, 303, 280, 257, 297
/// and 354 M instructions in the scans; earlier tests rarely prune and cost their compares.
const FIRST: usize = 5;

/// A tree: nodes as rows of a flat array, each with its parent's index (parents come
/// first), whether the edge from its parent is certified, and whether it is still in the
/// tree (a node below a rejected edge is not).
struct Tree {
    dof: usize,
    /// Node configurations, row-major.
    q: Vec<f64>,
    /// The same by joint: `by_joint[j][i]` is joint `j` of node `i` (the nearest-node scan).
    by_joint: Vec<Vec<f64>>,
    parent: Vec<u32>,
    certified: Vec<bool>,
    alive: Vec<bool>,
    /// The dynamic-domain radius of each node, rad (`∞`: unbounded).
    radius: Vec<f64>,
    /// Nodes still in the tree (what the balance compares).
    live: usize,
}

impl Tree {
    /// Drops every node (the capacity stays).
    fn clear(&mut self) {
        self.q.clear();
        for j in &mut self.by_joint {
            j.clear();
        }
        self.parent.clear();
        self.certified.clear();
        self.alive.clear();
        self.radius.clear();
        self.live = 0;
    }

    fn new(dof: usize) -> Self {
        Self {
            dof,
            q: Vec::with_capacity(dof * 1024),
            by_joint: vec![Vec::with_capacity(1024); dof],
            parent: Vec::with_capacity(1024),
            certified: Vec::with_capacity(1024),
            alive: Vec::with_capacity(1024),
            radius: Vec::with_capacity(1024),
            live: 0,
        }
    }

    /// Removes node `k` and every node below it.
    fn cut(&mut self, k: usize) {
        self.live -= usize::from(self.alive[k]);
        self.alive[k] = false;
        for i in k + 1..self.len() {
            let p = self.parent[i];
            if p != NO_PARENT && !self.alive[p as usize] && self.alive[i] {
                self.alive[i] = false;
                self.live -= 1;
            }
        }
    }

    fn len(&self) -> usize {
        self.parent.len()
    }

    /// Euclidean distance from node `i` to `x`, rad.
    fn distance(&self, i: usize, x: &[f64]) -> f64 {
        self.node(i)
            .iter()
            .zip(x)
            .map(|(a, b)| (b - a) * (b - a))
            .sum::<f64>()
            .sqrt()
    }

    fn node(&self, i: usize) -> &[f64] {
        &self.q[i * self.dof..(i + 1) * self.dof]
    }

    fn push(&mut self, q: &[f64], parent: u32, certified: bool) -> usize {
        self.q.extend_from_slice(q);
        for (col, &v) in self.by_joint.iter_mut().zip(q) {
            col.push(v);
        }
        self.parent.push(parent);
        self.certified.push(certified);
        self.alive.push(true);
        self.radius.push(f64::INFINITY);
        self.live += 1;
        self.parent.len() - 1
    }

    /// Index of the live node nearest to `x` (squared Euclidean distance, summed joint by
    /// joint in order; the first on ties).
    ///
    /// A block of nodes whose partial sums (the first joints' terms) are all already at least
    /// the best full distance is left: the remaining terms are `≥ 0` and a rounded sum never
    /// decreases when one is added, so none of its nodes could become the nearest (the answer
    /// is exactly that of the full scan).
    fn nearest(&self, x: &[f64]) -> usize {
        let mut best = (0, f64::INFINITY);
        let n = self.len();
        let full = n - n % BLOCK;
        for start in (0..full).step_by(BLOCK) {
            self.nearest_in_block::<BLOCK>(x, start, &mut best);
        }
        for start in full..n {
            self.nearest_in_block::<1>(x, start, &mut best);
        }
        best.0
    }

    /// [`Self::nearest`] over nodes `start..start + B` (fixed-size arrays, so the sums of a
    /// block are computed side by side).
    #[inline(always)]
    fn nearest_in_block<const B: usize>(&self, x: &[f64], start: usize, best: &mut (usize, f64)) {
        let mut d = [0.0_f64; B];
        for (j, (col, &xj)) in self.by_joint.iter().zip(x).enumerate() {
            let col: &[f64; B] = col[start..start + B]
                .try_into()
                .expect("a block lies within the tree");
            for (dk, &c) in d.iter_mut().zip(col) {
                let e = c - xj;
                *dk += e * e;
            }
            if B > 1 && j + 1 == FIRST && j + 1 < self.dof {
                let mut below = false;
                for &dk in &d {
                    below |= dk < best.1;
                }
                if !below {
                    return;
                }
            }
        }
        for (k, &dk) in d.iter().enumerate() {
            if dk < best.1 && self.alive[start + k] {
                *best = (start + k, dk);
            }
        }
    }

    /// The node indices from node `i` up to its root.
    fn branch(&self, mut i: usize) -> Vec<usize> {
        let mut out = Vec::new();
        loop {
            out.push(i);
            let p = self.parent[i];
            if p == NO_PARENT {
                return out;
            }
            i = p as usize;
        }
    }
}

#[derive(Debug, PartialEq, Eq)]
enum Extend {
    /// The target itself was added.
    Reached(usize),
    /// A node `range_rad` towards the target was added.
    Advanced(usize),
    /// The motion collides.
    Trapped,
}

/// Scratch of one search.
struct Search<'a> {
    model: &'a CollisionModel,
    ws: &'a mut CollisionWorkspace,
    range_rad: f64,
    lazy: bool,
    q_new: Vec<f64>,
    ck: Checker,
    stats: SearchStats,
    /// The search's start and time limit, s: CONNECT stops at it too (a tiny `range_rad` makes
    /// one CONNECT many steps long).
    clock: (Instant, f64),
}

impl Search<'_> {
    /// One extension of `tree` towards `target` (paper: EXTEND), from its nearest node, or
    /// from `near` when the caller knows that one is the nearest.
    fn extend(
        &mut self,
        tree: &mut Tree,
        target: &[f64],
        near: Option<usize>,
    ) -> Result<Extend, MotionError> {
        let near = near.unwrap_or_else(|| tree.nearest(target));
        let dist = tree.distance(near, target);
        let q_near = tree.node(near);
        let reached = dist <= self.range_rad;
        if reached {
            self.q_new.copy_from_slice(target);
        } else {
            let s = self.range_rad / dist;
            for ((v, a), b) in self.q_new.iter_mut().zip(q_near).zip(target) {
                *v = a + (b - a) * s;
            }
        }
        self.stats.motion_checks += 1;
        let free = if self.lazy {
            self.ck
                .coarse_free(self.model, self.ws, q_near, &self.q_new)?
        } else {
            self.ck
                .segment_free(self.model, self.ws, q_near, &self.q_new)?
        };
        if !free {
            return Ok(Extend::Trapped);
        }
        let i = tree.push(&self.q_new, near as u32, !self.lazy);
        Ok(if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        })
    }

    /// Certifies the uncertified edges from the root of `tree` down to node `i` (`branch`
    /// lists `i` first); cuts the first edge that fails, with everything below it.
    fn certify_branch(&mut self, tree: &mut Tree, branch: &[usize]) -> Result<bool, MotionError> {
        for &k in branch.iter().rev() {
            if tree.certified[k] {
                continue;
            }
            let p = tree.parent[k] as usize;
            if self
                .ck
                .certify(self.model, self.ws, tree.node(p), tree.node(k))?
            {
                tree.certified[k] = true;
            } else {
                tree.cut(k);
                self.stats.rejected_edges += 1;
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// One iteration on the sample `q_rand`: EXTEND `a` towards it (unless the dynamic domain
    /// drops it), CONNECT `b` to the new node, and certify the path if they met. `Some`: the
    /// certified path from `a`'s root to `b`'s.
    fn iterate(
        &mut self,
        a: &mut Tree,
        b: &mut Tree,
        q_rand: &[f64],
        domain: Option<&DynamicDomain>,
    ) -> Result<Option<Vec<Vec<f64>>>, MotionError> {
        let near = a.nearest(q_rand);
        if domain.is_some() && a.distance(near, q_rand) > a.radius[near] {
            // Outside the nearest node's domain: dropped before any collision test.
            self.stats.rejected_samples += 1;
            return Ok(None);
        }
        let extended = self.extend(a, q_rand, Some(near))?;
        if let Some(dd) = domain {
            dd.update(&mut a.radius[near], extended == Extend::Trapped);
        }
        let (Extend::Reached(i) | Extend::Advanced(i)) = extended else {
            return Ok(None);
        };
        let q = a.node(i).to_vec();
        let Extend::Reached(j) = self.connect(b, &q)? else {
            return Ok(None);
        };
        // `a` node `i` and `b` node `j` hold the same configuration.
        let (branch_a, branch_b) = (a.branch(i), b.branch(j));
        if !(self.certify_branch(a, &branch_a)? && self.certify_branch(b, &branch_b)?) {
            return Ok(None);
        }
        let mut path: Vec<Vec<f64>> = branch_a.iter().rev().map(|&k| a.node(k).to_vec()).collect();
        path.extend(branch_b.iter().skip(1).map(|&k| b.node(k).to_vec()));
        Ok(Some(path))
    }

    /// Extensions of `tree` towards `target` until reached or trapped (paper: CONNECT).
    ///
    /// After the first, each extension starts from the node the one before added, without a
    /// nearest-node scan: that node is the nearest. (If the nearest node `n` is at distance
    /// `d` from the target, every node is at least `d` away, and the new node, `range_rad`
    /// along the straight line from `n`, at `d − range_rad`.) Past the search's time limit it
    /// stops as if trapped, so a small `range_rad` cannot hold the search beyond its budget.
    fn connect(&mut self, tree: &mut Tree, target: &[f64]) -> Result<Extend, MotionError> {
        let mut near = None;
        loop {
            if near.is_some() && self.clock.0.elapsed().as_secs_f64() >= self.clock.1 {
                // Out of time: the search loop ends on its own budget check.
                return Ok(Extend::Trapped);
            }
            match self.extend(tree, target, near)? {
                Extend::Advanced(i) => {
                    debug_assert_eq!(
                        tree.nearest(target),
                        i,
                        "the node just added is the nearest"
                    );
                    near = Some(i);
                }
                other => return Ok(other),
            }
        }
    }
}

/// Empties both trees and roots them again: `start` in `a`, every goal in `b`.
fn plant(a: &mut Tree, b: &mut Tree, start: &[f64], goals: &[Vec<f64>]) {
    a.clear();
    b.clear();
    a.push(start, NO_PARENT, true);
    for g in goals {
        b.push(g, NO_PARENT, true);
    }
}

impl MotionPlanner for RrtConnect {
    fn name(&self) -> &'static str {
        "rrt-connect"
    }

    fn solve(
        &self,
        model: &CollisionModel,
        ws: &mut CollisionWorkspace,
        start: &[f64],
        goals: &[Vec<f64>],
        budget: &Budget,
        seed: u64,
    ) -> Result<(Vec<Vec<f64>>, SearchStats), MotionError> {
        self.validate()?;
        let t0 = Instant::now();
        let dof = model.dof();
        let robot = model.robot();
        // Sampling box: the joint limits; for an unlimited joint, half a turn beyond the
        // start's and the goals' values (pose goals are unwound to within half a turn of the
        // start, `goal::unwind_continuous`).
        let (lo, hi): (Vec<f64>, Vec<f64>) = robot
            .lower_limits_rad()
            .iter()
            .zip(robot.upper_limits_rad())
            .enumerate()
            .map(|(j, (&l, &h))| {
                if l.is_finite() && h.is_finite() {
                    (l, h)
                } else {
                    let values = goals.iter().map(|g| g[j]).chain([start[j]]);
                    let (min, max) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |m, v| {
                        (m.0.min(v), m.1.max(v))
                    });
                    (min - std::f64::consts::PI, max + std::f64::consts::PI)
                }
            })
            .unzip();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut a = Tree::new(dof);
        let mut b = Tree::new(dof);
        plant(&mut a, &mut b, start, goals);
        // `a` is the start tree while `a_is_start`.
        let mut a_is_start = true;
        // Restarts: run `run`, which ends after iteration `run_end`.
        let mut run = 1u64;
        let mut run_end = self.restart_iterations.saturating_mul(luby(run)) as usize;
        let mut search = Search {
            model,
            ws,
            range_rad: self.range_rad,
            lazy: self.lazy,
            q_new: vec![0.0; dof],
            ck: Checker::new(dof),
            stats: SearchStats::default(),
            clock: (t0, budget.time_limit_s),
        };
        let mut q_rand = vec![0.0; dof];
        loop {
            if search.stats.iterations >= budget.max_iterations
                || t0.elapsed().as_secs_f64() >= budget.time_limit_s
            {
                return Err(MotionError::NoPlan {
                    queries: search.ck.queries,
                    elapsed_s: t0.elapsed().as_secs_f64(),
                    iterations: search.stats.iterations,
                });
            }
            if self.restart_iterations > 0 && search.stats.iterations >= run_end {
                run += 1;
                run_end = run_end
                    .saturating_add(self.restart_iterations.saturating_mul(luby(run)) as usize);
                rng = ChaCha8Rng::seed_from_u64(
                    seed.wrapping_add((run - 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)),
                );
                plant(&mut a, &mut b, start, goals);
                a_is_start = true;
                search.stats.restarts += 1;
            }
            search.stats.iterations += 1;
            for ((v, l), h) in q_rand.iter_mut().zip(&lo).zip(&hi) {
                *v = rng.random_range(*l..=*h);
            }
            if let Some(mut path) =
                search.iterate(&mut a, &mut b, &q_rand, self.dynamic_domain.as_ref())?
            {
                if !a_is_start {
                    path.reverse();
                }
                search.stats.nodes = a.len() + b.len();
                search.stats.collision_queries = search.ck.queries;
                return Ok((path, search.stats));
            }
            // The trees take turns, except that one with less than half of the other's
            // nodes grows again.
            if !(self.balance && 2 * a.live < b.live) {
                std::mem::swap(&mut a, &mut b);
                a_is_start = !a_is_start;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Luby sequence's first 31 terms (Luby, Sinclair & Zuckerman 1993).
    #[test]
    fn luby_sequence() {
        let got: Vec<u64> = (1..=31).map(luby).collect();
        let want = [
            1, 1, 2, 1, 1, 2, 4, 1, 1, 2, 1, 1, 2, 4, 8, 1, 1, 2, 1, 1, 2, 4, 1, 1, 2, 1, 1, 2, 4,
            8, 16,
        ];
        assert_eq!(got, want);
    }

    /// The blocked, pruned scan returns exactly the brute-force nearest live node (the first
    /// on ties), for trees across block boundaries, with dead nodes and duplicated nodes.
    #[test]
    fn nearest_is_the_brute_force_nearest() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for dof in [2usize, 5, 6, 7] {
            for n in [1usize, 5, 15, 16, 17, 33, 100, 257] {
                let mut t = Tree::new(dof);
                t.push(&vec![0.0; dof], NO_PARENT, true);
                for i in 1..n {
                    let q: Vec<f64> = if i % 9 == 0 {
                        t.node(i / 2).to_vec() // an exact duplicate: a tie
                    } else {
                        (0..dof).map(|_| rng.random_range(-3.0..3.0)).collect()
                    };
                    t.push(&q, rng.random_range(0..i) as u32, false);
                }
                // Several cuts, so that dead nodes lie among the nearest ones.
                for k in (1..n).step_by(7) {
                    t.cut(k);
                }
                for m in 0..200 {
                    let x: Vec<f64> = if m % 4 == 0 && n > 1 {
                        // Right at a node (often a dead one): a query whose nearest is hidden.
                        t.node(rng.random_range(1..n)).to_vec()
                    } else {
                        (0..dof).map(|_| rng.random_range(-3.5..3.5)).collect()
                    };
                    let d2 = |i: usize| -> f64 {
                        t.node(i)
                            .iter()
                            .zip(&x)
                            .map(|(a, b)| (a - b) * (a - b))
                            .sum()
                    };
                    let want = (0..n)
                        .filter(|&i| t.alive[i])
                        .fold(None::<usize>, |b, i| match b {
                            Some(b) if d2(b) <= d2(i) => Some(b),
                            _ => Some(i),
                        })
                        .expect("the root is alive");
                    assert_eq!(t.nearest(&x), want, "dof {dof}, n {n}");
                }
            }
        }
    }

    /// A cut removes the node and exactly its descendants, and `nearest` no longer returns
    /// them.
    #[test]
    fn cut_removes_the_subtree_only() {
        // 0 ─ 1 ─ 2 ─ 4
        //   └ 3     └ 5 (child of 2)
        let mut t = Tree::new(1);
        t.push(&[0.0], NO_PARENT, true);
        t.push(&[1.0], 0, false);
        t.push(&[2.0], 1, false);
        t.push(&[-1.0], 0, false);
        t.push(&[3.0], 2, false);
        t.push(&[2.5], 2, false);
        assert_eq!(t.nearest(&[2.1]), 2);
        t.cut(1);
        assert_eq!(t.alive, [true, false, false, true, false, false]);
        assert_eq!(t.live, 2, "the live count follows the cut");
        t.cut(2); // already dead: nothing changes
        assert_eq!(t.live, 2);
        assert_eq!(t.nearest(&[2.1]), 0);
        assert_eq!(t.nearest(&[-0.9]), 3);
    }
}
