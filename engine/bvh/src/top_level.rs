//! The top level over objects (spheres, polygons, mesh instances): a binary SAH tree
//! collapsed to 4-wide nodes whose four child boxes are tested at once (SSE on x86-64,
//! the baseline, so no run-time dispatch), traversed with a closure. Tens to thousands of
//! objects: one 4-wide test costs about what one scalar slab test did, and the tree is
//! half as deep, so each ray does a third of the box work of a binary tree.

use std::mem::MaybeUninit;

use glam::Vec3;

use crate::aabb::Aabb;
use crate::build::{BinaryTree, BuildParams, MAX_DEPTH, build_binary};
use crate::ray::{PreparedRay, Ray};

const W: usize = 4;
/// Child reference: a leaf (`LEAF | index into leaves`), else an inner node index.
const LEAF: u32 = 1 << 31;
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

/// A BVH over primitive boxes; see [`Bvh::build`].
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// Node 0 is the root (absent when there are no primitives).
    nodes: Vec<Node4>,
    /// `(first, count)` into `order`.
    leaves: Vec<(u32, u32)>,
    order: Vec<u32>,
    bounds: Aabb,
}

impl Bvh {
    /// Builds over `boxes` (primitive `i` has box `boxes[i]`). Empty boxes and boxes
    /// with a non-finite coordinate are left out: keep unbounded primitives such
    /// as infinite planes outside the BVH (robustness.md B.8).
    #[must_use]
    pub fn build(boxes: &[Aabb]) -> Bvh {
        debug_assert!(boxes.len() < u32::MAX as usize);
        let prims: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&i| {
                let b = &boxes[i as usize];
                !b.is_empty() && b.is_finite()
            })
            .collect();
        let tree = build_binary(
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
            leaves: Vec::new(),
            order: Vec::new(),
            bounds: tree.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds),
        };
        if tree.nodes.is_empty() {
            return bvh;
        }
        bvh.nodes.push(EMPTY_NODE);
        if tree.nodes[0].leaf {
            let leaf = bvh.leaf(&tree, 0);
            bvh.nodes[0].set(0, &tree.nodes[0].bounds, leaf);
        } else {
            bvh.collapse(&tree, 0, 0);
        }
        bvh.order = tree.order;
        bvh
    }

    fn leaf(&mut self, tree: &BinaryTree, n: u32) -> u32 {
        let b = &tree.nodes[n as usize];
        debug_assert!(b.leaf);
        self.leaves.push((b.a, b.b));
        LEAF | (self.leaves.len() - 1) as u32
    }

    /// Fills `self.nodes[out]` from binary inner node `n` and its subtree
    /// ([`BinaryTree::wide_children`] picks the four children).
    fn collapse(&mut self, tree: &BinaryTree, n: u32, out: usize) {
        let (kids, k) = tree.wide_children::<W>(n);
        for (lane, &c) in kids[..k].iter().enumerate() {
            let cn = tree.nodes[c as usize];
            let child = if cn.leaf {
                self.leaf(tree, c)
            } else {
                let idx = self.nodes.len();
                self.nodes.push(EMPTY_NODE);
                self.collapse(tree, c, idx);
                idx as u32
            };
            self.nodes[out].set(lane, &cn.bounds, child);
        }
    }

    /// Structure statistics: nodes, leaves, depth, SAH cost, leaf sizes, bytes.
    #[must_use]
    pub fn stats(&self) -> TopLevelStats {
        let mut st = TopLevelStats {
            nodes: self.nodes.len() + self.leaves.len(),
            leaves: self.leaves.len(),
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
                    let k = self.leaves[(c & !LEAF) as usize].1 as usize;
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
            + self.leaves.len() * 8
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
        let mut closest = t_max;
        self.walk(ray, t_max, |prim, _| {
            if let Some(t) = hit(prim, closest) {
                debug_assert!(t <= closest, "closure returned a farther hit");
                if t <= closest {
                    closest = t;
                    best = Some((prim, t));
                }
            }
            (closest, false)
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
        let mut found = false;
        self.walk(ray, t_max, |prim, t| {
            found = hit(prim, t);
            (t, found)
        });
        found
    }

    /// Visits leaves' primitives in near-to-far box order; `visit(prim, t_max)`
    /// returns `(new t_max, stop)`.
    #[inline(always)]
    fn walk(&self, ray: &Ray, t_max: f32, mut visit: impl FnMut(u32, f32) -> (f32, bool)) {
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
                let (first, count) = self.leaves[(c & !LEAF) as usize];
                for &prim in &self.order[first as usize..(first + count) as usize] {
                    let (t, stop) = visit(prim, closest);
                    closest = t;
                    if stop {
                        return;
                    }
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
mod tests {
    use super::*;

    /// The scalar slab test the 4-wide one must agree with lane by lane.
    fn slab(r: &PreparedRay, b: &Aabb, t_max: f32) -> Option<f32> {
        let b = [b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z];
        let (mut t0, mut t1) = (0.0f32, t_max);
        for a in 0..3 {
            let tn = (b[r.near[a] as usize] - r.org[a]) * r.inv[a];
            let tf = (b[r.far[a] as usize] - r.org[a]) * r.inv_far[a];
            t0 = if tn > t0 { tn } else { t0 };
            t1 = if tf < t1 { tf } else { t1 };
        }
        (t0 <= t1).then_some(t0)
    }

    struct Lcg(u64);
    impl Lcg {
        fn f(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// Closest and any-hit traversal over boxes-as-primitives equal brute force, for many
    /// tree sizes (one leaf, a root of leaves, deep trees), including axis-parallel rays and
    /// rays starting inside boxes.
    #[test]
    fn traversal_matches_brute_force() {
        let mut g = Lcg(7);
        for n in [1usize, 2, 3, 4, 5, 9, 17, 64, 300] {
            let boxes: Vec<Aabb> = (0..n)
                .map(|_| {
                    let c = Vec3::new(g.f(), g.f(), g.f()) * 20.0 - 10.0;
                    let e = Vec3::new(g.f(), g.f(), g.f()) * 2.0;
                    Aabb::new(c - e, c + e)
                })
                .collect();
            let bvh = Bvh::build(&boxes);
            assert_eq!(bvh.len(), n);
            for k in 0..2000 {
                let o = Vec3::new(g.f(), g.f(), g.f()) * 30.0 - 15.0;
                let mut d = Vec3::new(g.f(), g.f(), g.f()) * 2.0 - 1.0;
                if k % 7 == 0 {
                    d.x = 0.0;
                }
                if k % 11 == 0 {
                    d.y = -0.0;
                }
                let ray = Ray::new(o, d);
                let r = PreparedRay::new(&ray);
                let t_max = 5.0 + 40.0 * g.f();
                let brute = boxes
                    .iter()
                    .enumerate()
                    .filter_map(|(i, b)| slab(&r, b, t_max).map(|t| (t, i as u32)))
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let got = bvh.traverse(&ray, t_max, |p, limit| {
                    slab(&r, &boxes[p as usize], limit).filter(|&t| {
                        // Ties go to the lower index, as brute force's order does.
                        t < limit || p < u32::MAX
                    })
                });
                assert_eq!(
                    got.map(|g| g.1),
                    brute.map(|b| b.0),
                    "n {n} ray {k}: closest distance"
                );
                let any = bvh.traverse_any(&ray, t_max, |p, _| {
                    slab(&r, &boxes[p as usize], t_max).is_some()
                });
                assert_eq!(any, brute.is_some(), "n {n} ray {k}: any hit");
            }
            let st = bvh.stats();
            assert_eq!(
                st.leaf_size_histogram
                    .iter()
                    .enumerate()
                    .map(|(k, c)| k * c)
                    .sum::<usize>(),
                n
            );
        }
    }
}
