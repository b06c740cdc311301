//! The top level over objects (spheres, polygons, mesh instances): a binary SAH tree
//! collapsed to 4-wide nodes whose four child boxes are tested at once (SSE on x86-64,
//! the baseline, so no run-time dispatch), traversed with a closure. Tens to thousands of
//! objects: one 4-wide test costs about what one scalar slab test did, and the tree is
//! half as deep, so each ray does a third of the box work of a binary tree.
//!
//! Primitives may carry a group (the engine's shape table): each leaf holds its primitives
//! as runs of one group, so a caller that dispatches per group makes one call per run
//! ([`Bvh::traverse_groups`]), not one per primitive.

use std::ops::Range;

use std::mem::MaybeUninit;

use glam::Vec3;

use crate::aabb::Aabb;
use crate::build::{BinaryTree, BuildParams, MAX_DEPTH, build_binary};
use crate::ray::{PreparedRay, Ray};

const W: usize = 4;
/// Child reference: a leaf (`LEAF | index of its first run`), else an inner node index.
const LEAF: u32 = 1 << 31;
/// Set in [`Run::group`] on the last run of a leaf.
const LAST_RUN: u32 = 1 << 31;
/// Unused lane (its box is empty, so no ray ever reaches it).
const NONE: u32 = u32::MAX;

/// Four child boxes as rows `[min_x, max_x, min_y, max_y, min_z, max_z]`, one lane per child.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Node4 {
    b: [[f32; W]; 6],
    child: [u32; W],
}

const EMPTY_NODE: Node4 = Node4 {
    b: [
        [f32::INFINITY; W],
        [f32::NEG_INFINITY; W],
        [f32::INFINITY; W],
        [f32::NEG_INFINITY; W],
        [f32::INFINITY; W],
        [f32::NEG_INFINITY; W],
    ],
    child: [NONE; W],
};

impl Node4 {
    fn set(&mut self, lane: usize, b: &Aabb, child: u32) {
        for a in 0..3 {
            self.b[2 * a][lane] = b.min[a];
            self.b[2 * a + 1][lane] = b.max[a];
        }
        self.child[lane] = child;
    }

    fn lane_box(&self, lane: usize) -> Aabb {
        Aabb::new(
            Vec3::new(self.b[0][lane], self.b[2][lane], self.b[4][lane]),
            Vec3::new(self.b[1][lane], self.b[3][lane], self.b[5][lane]),
        )
    }
}

/// What [`Bvh::stats`] reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TopLevelStats {
    /// Nodes (inner and leaves).
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Longest root-to-leaf path in nodes.
    pub max_depth: usize,
    /// SAH cost relative to the root box (node visits cost 1, primitive tests 1).
    pub sah_cost: f64,
    /// `leaf_size_histogram[k]` = leaves with k primitives.
    pub leaf_size_histogram: Vec<usize>,
    /// Bytes of nodes and the primitive order.
    pub bytes_total: usize,
}

/// Primitives of one group in a leaf: positions `first..end` of [`Bvh::order`].
#[derive(Clone, Copy, Debug)]
struct Run {
    /// The group, with [`LAST_RUN`] on a leaf's last run.
    group: u32,
    first: u32,
    end: u32,
}

impl Run {
    fn positions(self) -> Range<usize> {
        self.first as usize..self.end as usize
    }
}

/// A BVH over primitive boxes; see [`Bvh::build`] and [`Bvh::build_grouped`].
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// Node 0 is the root (absent when there are no primitives).
    nodes: Vec<Node4>,
    /// Each leaf's runs, leaf after leaf.
    runs: Vec<Run>,
    /// The primitive at each position: leaf after leaf, inside a leaf by group.
    order: Vec<u32>,
    bounds: Aabb,
}

impl Bvh {
    /// Builds over `boxes` (primitive `i` has box `boxes[i]`), every primitive in group 0.
    /// Empty boxes and boxes with a non-finite coordinate are left out: keep unbounded
    /// primitives such as infinite planes outside the BVH (robustness.md B.8).
    #[must_use]
    pub fn build(boxes: &[Aabb]) -> Bvh {
        Self::build_grouped(boxes, |_| 0)
    }

    /// [`Bvh::build`] with primitive `i` in group `group(i)`: each leaf keeps its primitives
    /// by group, in one run per group ([`Bvh::traverse_groups`]); inside a run they keep the
    /// builder's order.
    ///
    /// # Panics
    /// If a group is not below 2^31.
    #[must_use]
    pub fn build_grouped(boxes: &[Aabb], group: impl Fn(u32) -> u32) -> Bvh {
        debug_assert!(boxes.len() < u32::MAX as usize);
        let prims: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&i| {
                let b = &boxes[i as usize];
                !b.is_empty() && b.is_finite()
            })
            .collect();
        let mut tree = build_binary(
            boxes,
            prims,
            BuildParams {
                max_leaf: 4,
                trav_cost: 1.0,
                block: 1,
            },
        );
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(tree.nodes.len() / 2 + 1),
            runs: Vec::new(),
            order: std::mem::take(&mut tree.order),
            bounds: tree.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds),
        };
        if tree.nodes.is_empty() {
            return bvh;
        }
        bvh.nodes.push(EMPTY_NODE);
        if tree.nodes[0].leaf {
            let leaf = bvh.leaf(&tree, 0, &group);
            bvh.nodes[0].set(0, &tree.nodes[0].bounds, leaf);
        } else {
            bvh.collapse(&tree, 0, 0, &group);
        }
        bvh
    }

    /// Sorts binary leaf `n`'s primitives by group (stably) and appends its runs.
    fn leaf(&mut self, tree: &BinaryTree, n: u32, group: &impl Fn(u32) -> u32) -> u32 {
        let b = &tree.nodes[n as usize];
        debug_assert!(b.leaf && b.b > 0);
        let (first, end) = (b.a, b.a + b.b);
        let prims = &mut self.order[first as usize..end as usize];
        prims.sort_by_key(|&p| group(p));
        let start = self.runs.len();
        for (k, &p) in prims.iter().enumerate() {
            let (g, at) = (group(p), first + k as u32);
            assert!(g < LAST_RUN, "group {g} is not below 2^31");
            let open = self.runs.len() > start;
            match self.runs.last_mut() {
                Some(run) if open && run.group == g => run.end = at + 1,
                _ => self.runs.push(Run {
                    group: g,
                    first: at,
                    end: at + 1,
                }),
            }
        }
        if let Some(last) = self.runs.last_mut() {
            last.group |= LAST_RUN;
        }
        LEAF | start as u32
    }

    /// Fills `self.nodes[out]` from binary inner node `n` and its subtree
    /// ([`BinaryTree::wide_children`] picks the four children).
    fn collapse(&mut self, tree: &BinaryTree, n: u32, out: usize, group: &impl Fn(u32) -> u32) {
        let (kids, k) = tree.wide_children::<W>(n);
        for (lane, &c) in kids[..k].iter().enumerate() {
            let cn = tree.nodes[c as usize];
            let child = if cn.leaf {
                self.leaf(tree, c, group)
            } else {
                let idx = self.nodes.len();
                self.nodes.push(EMPTY_NODE);
                self.collapse(tree, c, idx, group);
                idx as u32
            };
            self.nodes[out].set(lane, &cn.bounds, child);
        }
    }

    /// The runs of the leaf that starts at run `first`.
    fn leaf_runs(&self, first: usize) -> impl Iterator<Item = Run> + '_ {
        let n = self.runs[first..]
            .iter()
            .position(|r| r.group & LAST_RUN != 0)
            .map_or(0, |i| i + 1);
        self.runs[first..first + n].iter().copied()
    }

    /// Structure statistics: nodes, leaves, depth, SAH cost, leaf sizes, bytes.
    #[must_use]
    pub fn stats(&self) -> TopLevelStats {
        let leaves = self.runs.iter().filter(|r| r.group & LAST_RUN != 0).count();
        let mut st = TopLevelStats {
            nodes: self.nodes.len() + leaves,
            leaves,
            ..TopLevelStats::default()
        };
        if self.nodes.is_empty() {
            return st;
        }
        let root = self.bounds.area().max(f64::MIN_POSITIVE);
        // (node, relative area of its bounds, depth): a node visit costs 1 (one 4-wide test).
        let mut stack = vec![(0usize, 1.0, 1usize)];
        while let Some((i, rel, depth)) = stack.pop() {
            let n = &self.nodes[i];
            st.max_depth = st.max_depth.max(depth);
            st.sah_cost += rel;
            for lane in 0..W {
                let c = n.child[lane];
                if c == NONE {
                    continue;
                }
                let r = n.lane_box(lane).area() / root;
                if c & LEAF != 0 {
                    let k: usize = self
                        .leaf_runs((c & !LEAF) as usize)
                        .map(|r| r.positions().len())
                        .sum();
                    st.max_depth = st.max_depth.max(depth + 1);
                    st.sah_cost += r * k as f64;
                    if st.leaf_size_histogram.len() <= k {
                        st.leaf_size_histogram.resize(k + 1, 0);
                    }
                    st.leaf_size_histogram[k] += 1;
                } else {
                    stack.push((c as usize, r, depth + 1));
                }
            }
        }
        st.bytes_total = self.nodes.len() * std::mem::size_of::<Node4>()
            + self.runs.len() * std::mem::size_of::<Run>()
            + self.order.len() * 4;
        st
    }

    /// Number of primitives in the tree.
    #[must_use]
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True when the tree holds no primitive.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Bounds of all primitives (empty if none).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The primitive at each position (leaf after leaf, inside a leaf by group): the
    /// positions [`Bvh::traverse_groups`] hands out index it, and any array the caller keeps
    /// in this order.
    #[must_use]
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Closest-hit traversal. `hit(prim, t_max)` intersects primitive `prim`
    /// and returns `Some(t)` with `t <= t_max` when it hits closer; the tree
    /// then narrows to `t`. Returns the last accepted `(prim, t)`. Boxes are
    /// visited near to far; invalid rays (see [`Ray::is_valid`]) visit nothing.
    #[inline(always)]
    pub fn traverse(
        &self,
        ray: &Ray,
        t_max: f32,
        mut hit: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        let mut best = None;
        self.traverse_groups(ray, t_max, |_, run, mut closest| {
            let mut found = None;
            for &prim in &self.order[run] {
                if let Some(t) = hit(prim, closest) {
                    debug_assert!(t <= closest, "closure returned a farther hit");
                    if t <= closest {
                        closest = t;
                        best = Some((prim, t));
                        found = Some(t);
                    }
                }
            }
            found
        });
        best
    }

    /// Any-hit traversal: stops at the first primitive for which
    /// `hit(prim, t_max)` returns true, and returns whether that happened.
    #[inline(always)]
    pub fn traverse_any(
        &self,
        ray: &Ray,
        t_max: f32,
        mut hit: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        self.traverse_groups_any(ray, t_max, |_, run, t| {
            self.order[run].iter().any(|&prim| hit(prim, t))
        })
    }

    /// Closest-hit traversal by runs: for each leaf the ray reaches, near to far, each run of
    /// one group, `hit(group, positions, t_max)` (positions into [`Bvh::order`]) tests its
    /// primitives and returns `Some(t)` with `t <= t_max` when one hits closer; the tree
    /// then narrows to `t`. Returns the last accepted `t`.
    #[inline(always)]
    pub fn traverse_groups(
        &self,
        ray: &Ray,
        t_max: f32,
        mut hit: impl FnMut(u32, Range<usize>, f32) -> Option<f32>,
    ) -> Option<f32> {
        let mut best = None;
        let mut closest = t_max;
        self.walk(ray, t_max, |group, run, _| {
            if let Some(t) = hit(group, run, closest) {
                debug_assert!(t <= closest, "closure returned a farther hit");
                if t <= closest {
                    closest = t;
                    best = Some(t);
                }
            }
            (closest, false)
        });
        best
    }

    /// Any-hit traversal by runs (as [`Bvh::traverse_groups`]): stops at the first run for
    /// which `hit(group, positions, t_max)` returns true, and returns whether that happened.
    #[inline(always)]
    pub fn traverse_groups_any(
        &self,
        ray: &Ray,
        t_max: f32,
        mut hit: impl FnMut(u32, Range<usize>, f32) -> bool,
    ) -> bool {
        let mut found = false;
        self.walk(ray, t_max, |group, run, t| {
            found = hit(group, run, t);
            (t, found)
        });
        found
    }

    /// Visits leaves' runs in near-to-far box order; `visit(group, positions, t_max)`
    /// returns `(new t_max, stop)`.
    #[inline(always)]
    fn walk(
        &self,
        ray: &Ray,
        t_max: f32,
        mut visit: impl FnMut(u32, Range<usize>, f32) -> (f32, bool),
    ) {
        if self.nodes.is_empty() || !ray.is_valid(t_max) {
            return;
        }
        let r = Ray4::new(&PreparedRay::new(ray));
        let mut closest = t_max;
        // Each node pushes at most three entries above the one it replaces. Left
        // uninitialised: zeroing 2.3 KB per ray cost more than the traversal.
        let mut stack = [const { MaybeUninit::<(u32, f32)>::uninit() }; 3 * MAX_DEPTH as usize + 4];
        stack[0] = MaybeUninit::new((0, 0.0));
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            // SAFETY: entries below `sp` were all written (pushes write before `sp` grows).
            let (c, t_enter) = unsafe { stack[sp].assume_init() };
            if t_enter > closest {
                continue;
            }
            if c & LEAF != 0 {
                let mut k = (c & !LEAF) as usize;
                loop {
                    let run = self.runs[k];
                    let (t, stop) = visit(run.group & !LAST_RUN, run.positions(), closest);
                    closest = t;
                    if stop {
                        return;
                    }
                    if run.group & LAST_RUN != 0 {
                        break;
                    }
                    k += 1;
                }
                continue;
            }
            let node = &self.nodes[c as usize];
            let (mut mask, t) = r.test(node, closest);
            // Push the hit lanes far to near (ties: higher lane first), so the nearest pops first.
            let base = sp;
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let e = (node.child[lane], t[lane]);
                let mut k = sp;
                // SAFETY: `base <= k - 1 < sp`: a written entry.
                while k > base && unsafe { stack[k - 1].assume_init() }.1 < e.1 {
                    stack[k] = stack[k - 1];
                    k -= 1;
                }
                stack[k] = MaybeUninit::new(e);
                sp += 1;
            }
        }
    }
}

/// The ray splatted for 4-wide box tests, with the near/far rows chosen per axis.
struct Ray4 {
    #[cfg(target_arch = "x86_64")]
    org: [std::arch::x86_64::__m128; 3],
    #[cfg(target_arch = "x86_64")]
    inv: [std::arch::x86_64::__m128; 3],
    #[cfg(target_arch = "x86_64")]
    inv_far: [std::arch::x86_64::__m128; 3],
    #[cfg(not(target_arch = "x86_64"))]
    org: [f32; 3],
    #[cfg(not(target_arch = "x86_64"))]
    inv: [f32; 3],
    #[cfg(not(target_arch = "x86_64"))]
    inv_far: [f32; 3],
    near: [usize; 3],
    far: [usize; 3],
}

impl Ray4 {
    #[inline(always)]
    fn new(r: &PreparedRay) -> Self {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of the x86-64 baseline.
        let splat = |v: Vec3| unsafe {
            use std::arch::x86_64::_mm_set1_ps;
            [_mm_set1_ps(v.x), _mm_set1_ps(v.y), _mm_set1_ps(v.z)]
        };
        #[cfg(not(target_arch = "x86_64"))]
        let splat = |v: Vec3| v.to_array();
        Self {
            org: splat(r.org),
            inv: splat(r.inv),
            inv_far: splat(r.inv_far),
            near: r.near.map(usize::from),
            far: r.far.map(usize::from),
        }
    }

    /// Robust slab test (robustness.md B.5) of the four lanes: a mask of the boxes hit
    /// with `t_enter <= t_max`, and their entry distances. Per lane exactly the scalar
    /// `t0 = if tn > t0 { tn } else { t0 }` / `t1 = if tf < t1 { tf } else { t1 }`
    /// (NaN ignored), which is what `maxps(tn, t0)` / `minps(tf, t1)` compute.
    #[inline(always)]
    fn test(&self, n: &Node4, t_max: f32) -> (u32, [f32; W]) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of the x86-64 baseline; the loads are of 16-byte aligned
        // `[f32; 4]` rows (`Node4` is `align(16)`).
        unsafe {
            use std::arch::x86_64::*;
            let mut t0 = _mm_setzero_ps();
            let mut t1 = _mm_set1_ps(t_max);
            for a in 0..3 {
                let bn = _mm_load_ps(n.b[self.near[a]].as_ptr());
                let bf = _mm_load_ps(n.b[self.far[a]].as_ptr());
                let tn = _mm_mul_ps(_mm_sub_ps(bn, self.org[a]), self.inv[a]);
                let tf = _mm_mul_ps(_mm_sub_ps(bf, self.org[a]), self.inv_far[a]);
                t0 = _mm_max_ps(tn, t0);
                t1 = _mm_min_ps(tf, t1);
            }
            let mask = _mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32;
            let mut t = [0.0f32; W];
            _mm_storeu_ps(t.as_mut_ptr(), t0);
            (mask, t)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut mask = 0;
            let mut t = [0.0f32; W];
            for lane in 0..W {
                let mut t0 = 0.0f32;
                let mut t1 = t_max;
                for a in 0..3 {
                    let tn = (n.b[self.near[a]][lane] - self.org[a]) * self.inv[a];
                    let tf = (n.b[self.far[a]][lane] - self.org[a]) * self.inv_far[a];
                    t0 = if tn > t0 { tn } else { t0 };
                    t1 = if tf < t1 { tf } else { t1 };
                }
                if t0 <= t1 {
                    mask |= 1 << lane;
                }
                t[lane] = t0;
            }
            (mask, t)
        }
    }
}

#[cfg(test)]
#[path = "top_level/tests.rs"]
mod tests;
