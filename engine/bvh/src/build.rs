//! Binned SAH build of a binary tree (shared by the triangle BVH and the
//! top-level BVH), with the guards of robustness.md section B.8:
//! SAH costs in f64, a median split whenever SAH finds no usable split,
//! leaves bounded by `max_leaf`, and depth bounded by [`MAX_DEPTH`].

use glam::{BVec4A, UVec4, Vec4};

use crate::aabb::Aabb;

/// Number of SAH bins per axis (most; small nodes use fewer, see `bins_for`).
const BINS: usize = 16;

/// Bins for a node of `n` primitives: 16, down to 8 below 64 primitives (the
/// three 16-bin sweeps cost more than binning a small node).
#[inline]
fn bins_for(n: usize) -> usize {
    if n < SMALL_NODE { BINS / 2 } else { BINS }
}
const SMALL_NODE: usize = 64;
/// Below this depth SAH decides; deeper nodes take index-median splits only, so
/// the depth stays below `SAH_DEPTH_CAP + log2(n)` even for adversarial inputs
/// (robustness.md case 34).
const SAH_DEPTH_CAP: u32 = 48;
/// Hard bound on the depth of any tree built here (`SAH_DEPTH_CAP` + 32 median
/// levels for up to 2^32 primitives); traversal stacks are sized from it.
pub const MAX_DEPTH: u32 = 96;
/// Subtrees at least this large are built on two rayon tasks.
const PAR_THRESHOLD: usize = 4096;

/// Build parameters.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BuildParams {
    /// Leaves never hold more primitives than this.
    pub max_leaf: usize,
    /// SAH cost of one traversal step, relative to one primitive test.
    pub trav_cost: f64,
    /// Primitives tested together (SIMD leaves): the SAH counts a leaf of `n`
    /// primitives as `ceil(n / block)` tests. 1 for scalar leaves.
    pub block: u32,
}

impl BuildParams {
    #[inline]
    fn blocks(&self, n: u32) -> f64 {
        f64::from(n.div_ceil(self.block))
    }
}

/// A node of the binary build tree. Inner: `a` = left child, `b` = right child.
/// Leaf: `a` = first entry in [`BinaryTree::order`], `b` = count.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BuildNode {
    pub bounds: Aabb,
    pub a: u32,
    pub b: u32,
    pub leaf: bool,
}

/// The binary tree; node 0 is the root (absent when there are no primitives).
pub(crate) struct BinaryTree {
    pub nodes: Vec<BuildNode>,
    /// Primitive indices in leaf order.
    pub order: Vec<u32>,
}

impl BinaryTree {
    /// The children of binary inner node `n` for a `W`-wide node, and how many: opens the
    /// inner child with the largest surface area (the one most rays would descend into, so
    /// the one whose removal saves most SAH cost) until `W` are gathered or all are leaves.
    pub fn wide_children<const W: usize>(&self, n: u32) -> ([u32; W], usize) {
        let node = &self.nodes[n as usize];
        debug_assert!(!node.leaf && W >= 2);
        let mut kids = [0u32; W];
        kids[0] = node.a;
        kids[1] = node.b;
        let mut k = 2;
        while k < W {
            let mut best = None;
            let mut best_area = -1.0;
            for (i, &c) in kids[..k].iter().enumerate() {
                let cn = &self.nodes[c as usize];
                if !cn.leaf && cn.bounds.area() > best_area {
                    best_area = cn.bounds.area();
                    best = Some(i);
                }
            }
            let Some(i) = best else { break };
            let cn = self.nodes[kids[i] as usize];
            kids[i] = cn.a;
            kids[k] = cn.b;
            k += 1;
        }
        (kids, k)
    }
}

/// A primitive's box as the builder moves it around, so partitions move
/// contiguous records instead of chasing indices. The w lanes are 0: an index
/// stored there as float bits would be a denormal, and SIMD arithmetic on
/// denormals made the build 4x slower.
#[derive(Clone, Copy)]
#[repr(C)]
struct PrimRef {
    lo: Vec4,
    hi: Vec4,
    id: u32,
}

impl PrimRef {
    #[inline]
    fn id(&self) -> u32 {
        self.id
    }
    /// Twice the centroid (the 0.5 is folded into the bin scale).
    #[inline]
    fn c2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// Box accumulator over 4 lanes (lane w is ignored).
#[derive(Clone, Copy)]
struct B4 {
    lo: Vec4,
    hi: Vec4,
}

impl B4 {
    const EMPTY: B4 = B4 {
        lo: Vec4::splat(f32::INFINITY),
        hi: Vec4::splat(f32::NEG_INFINITY),
    };
    #[inline]
    fn union(self, o: B4) -> B4 {
        B4 {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }
    #[inline]
    fn grow_box(&mut self, p: &PrimRef) {
        self.lo = self.lo.min(p.lo);
        self.hi = self.hi.max(p.hi);
    }
    #[inline]
    fn grow_point(&mut self, c: Vec4) {
        self.lo = self.lo.min(c);
        self.hi = self.hi.max(c);
    }
    /// Half the surface area, in f32: the input filter keeps coordinates below
    /// 1.844e18, so extents stay below 3.7e18 and their products below 1.4e37.
    /// Only valid for a non-empty box.
    #[inline]
    fn half_area(&self) -> f32 {
        let e = self.hi - self.lo;
        e.x * e.y + e.y * e.z + e.z * e.x
    }
    fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.truncate(), self.hi.truncate())
    }
}

/// Builds over `boxes` for the primitives listed in `prims` (their boxes finite
/// and non-empty; the caller filters). Centroids are box centres.
#[must_use]
pub(crate) fn build_binary(boxes: &[Aabb], prims: Vec<u32>, params: BuildParams) -> BinaryTree {
    debug_assert!(params.max_leaf >= 1);
    let mut refs: Vec<PrimRef> = prims
        .iter()
        .map(|&i| {
            let b = &boxes[i as usize];
            debug_assert!(!b.is_empty() && b.is_finite());
            PrimRef {
                lo: b.min.extend(0.0),
                hi: b.max.extend(0.0),
                id: i,
            }
        })
        .collect();
    let mut nodes = Vec::new();
    if !refs.is_empty() {
        let (b, cb) = bounds_of(&refs);
        // Typically about n / 2 nodes; n avoids a reallocating copy.
        nodes.reserve(refs.len() + 8);
        build_rec(&params, &mut refs, 0, 0, b, cb, &mut nodes);
    }
    BinaryTree {
        nodes,
        order: refs.iter().map(PrimRef::id).collect(),
    }
}

/// Box bounds and doubled-centroid bounds.
fn bounds_of(refs: &[PrimRef]) -> (B4, B4) {
    let mut b = B4::EMPTY;
    let mut cb = B4::EMPTY;
    for r in refs {
        b.grow_box(r);
        cb.grow_point(r.c2());
    }
    (b, cb)
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: B4,
    count: u32,
}

/// A chosen split: primitives whose bin on `axis` is `<= last_left` go left.
#[derive(Clone, Copy)]
struct Split {
    axis: usize,
    last_left: u32,
    cmin: Vec4,
    scale: Vec4,
    max_bin: u32,
}

impl Split {
    #[inline]
    fn bins(cmin: Vec4, scale: Vec4, max_bin: u32, p: &PrimRef) -> UVec4 {
        // Clamped in float (centroids are finite, so no NaN), then truncated:
        // one `cvttps2dq` instead of a scalar saturating f32 -> u32 per lane.
        let v = ((p.c2() - cmin) * scale)
            .max(Vec4::ZERO)
            .min(Vec4::splat(max_bin as f32));
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{__m128i, _mm_cvttps_epi32};
            // SAFETY: SSE2 is part of the x86-64 baseline; the lanes are in
            // 0..=max_bin, so the truncation is exact and non-negative.
            let i: __m128i = unsafe { _mm_cvttps_epi32(v.into()) };
            // SAFETY: `__m128i` and `UVec4` are both four 32-bit lanes.
            unsafe { std::mem::transmute::<__m128i, UVec4>(i) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        v.as_uvec4()
    }
}

/// Finds the best SAH split, or None when no split with a finite cost (below the
/// leaf cost, for small nodes) separates anything.
fn find_split(params: &BuildParams, refs: &[PrimRef], bounds: &B4, cb: &B4) -> Option<Split> {
    // The bin arrays are sized at compile time: clearing two sets of 16 bins
    // for every small node cost more than binning it.
    if bins_for(refs.len()) == BINS {
        find_split_n::<BINS>(params, refs, bounds, cb)
    } else {
        find_split_n::<{ BINS / 2 }>(params, refs, bounds, cb)
    }
}

/// [`find_split`] with `NB` bins.
fn find_split_n<const NB: usize>(
    params: &BuildParams,
    refs: &[PrimRef],
    bounds: &B4,
    cb: &B4,
) -> Option<Split> {
    let ext = (cb.hi - cb.lo).truncate();
    let nb = NB;
    let max_bin = nb as u32 - 1;
    let mut scale = Vec4::ZERO;
    for a in 0..3 {
        if ext[a] > 0.0 {
            scale[a] = nb as f32 * (1.0 - 1e-6) / ext[a];
        }
    }
    if scale == Vec4::ZERO {
        return None; // all centroids coincide
    }
    let cmin = cb.lo;
    const EMPTY_BIN: Bin = Bin {
        bounds: B4::EMPTY,
        count: 0,
    };
    // Two sets of bins, alternating between primitives, so that consecutive
    // primitives in the same bin do not wait on each other's stores.
    let mut bins = [[EMPTY_BIN; NB]; 3];
    let mut bins2 = [[EMPTY_BIN; NB]; 3];
    let add = |bins: &mut [[Bin; NB]; 3], p: &PrimRef| {
        let k = Split::bins(cmin, scale, max_bin, p);
        for a in 0..3 {
            let bin = &mut bins[a][k[a] as usize];
            bin.bounds.grow_box(p);
            bin.count += 1;
        }
    };
    let mut pairs = refs.chunks_exact(2);
    for pq in &mut pairs {
        add(&mut bins, &pq[0]);
        add(&mut bins2, &pq[1]);
    }
    if let [p] = pairs.remainder() {
        add(&mut bins, p);
    }
    for a in 0..3 {
        for k in 0..nb {
            bins[a][k].bounds = bins[a][k].bounds.union(bins2[a][k].bounds);
            bins[a][k].count += bins2[a][k].count;
        }
    }
    let n = refs.len();
    let parent_area = f64::from(bounds.half_area());
    let mut best: Option<Split> = None;
    let mut best_cost = f64::INFINITY;
    for a in 0..3 {
        if scale[a] == 0.0 {
            continue;
        }
        // Right-to-left sweep of area x count (f64: cannot overflow).
        let mut right_cost = [0.0f64; NB];
        let mut acc = B4::EMPTY;
        let mut cnt = 0u32;
        for k in (1..nb).rev() {
            acc = acc.union(bins[a][k].bounds);
            cnt += bins[a][k].count;
            right_cost[k] = if cnt == 0 {
                0.0
            } else {
                f64::from(acc.half_area()) * params.blocks(cnt)
            };
        }
        let mut acc = B4::EMPTY;
        let mut cnt = 0u32;
        for k in 0..nb - 1 {
            acc = acc.union(bins[a][k].bounds);
            cnt += bins[a][k].count;
            if cnt == 0 || cnt as usize == n {
                continue;
            }
            let cost = f64::from(acc.half_area()) * params.blocks(cnt) + right_cost[k + 1];
            if cost < best_cost {
                best_cost = cost;
                best = Some(Split {
                    axis: a,
                    last_left: k as u32,
                    cmin,
                    scale,
                    max_bin,
                });
            }
        }
    }
    let best = best?;
    let split_cost = if parent_area > 0.0 {
        params.trav_cost + best_cost / parent_area
    } else {
        f64::INFINITY
    };
    if !split_cost.is_finite() {
        return None;
    }
    if n <= params.max_leaf && split_cost >= params.blocks(n as u32) {
        return None;
    }
    Some(best)
}

/// Builds the subtree over `refs` (entries `offset..offset + refs.len()` of the
/// final order) in pre-order into `out`; returns its root's index in `out`.
fn build_rec(
    params: &BuildParams,
    refs: &mut [PrimRef],
    offset: usize,
    depth: u32,
    bounds: B4,
    cb: B4,
    out: &mut Vec<BuildNode>,
) -> u32 {
    debug_assert!(!refs.is_empty());
    debug_assert!(depth < MAX_DEPTH);
    let me = out.len() as u32;
    let n = refs.len();
    let leaf = BuildNode {
        bounds: bounds.aabb(),
        a: offset as u32,
        b: n as u32,
        leaf: true,
    };
    // A leaf of at most one block costs 1, and any split costs at least the
    // traversal step: SAH would make this a leaf anyway.
    if n == 1 || (n <= params.block as usize && n <= params.max_leaf && params.trav_cost >= 1.0) {
        out.push(leaf);
        return me;
    }
    let sah = if depth < SAH_DEPTH_CAP {
        find_split(params, refs, &bounds, &cb)
    } else {
        None
    };
    // The SAH partition also accumulates both sides' bounds (saves a pass).
    let mut sides = None;
    let mut mid = match sah {
        Some(s) => {
            let (mid, l, r) = partition_bounds(refs, |p| {
                Split::bins(s.cmin, s.scale, s.max_bin, p)[s.axis] <= s.last_left
            });
            sides = Some((l, r));
            mid
        }
        None if n <= params.max_leaf => {
            out.push(leaf);
            return me;
        }
        None => n / 2,
    };
    if sah.is_none() || mid == 0 || mid == n {
        // Object median along the widest centroid axis (by index when all
        // centroids coincide): halves n, so depth stays logarithmic.
        mid = n / 2;
        sides = None;
        let ext = (cb.hi - cb.lo).truncate();
        let axis = ext.max_position();
        if ext[axis] > 0.0 {
            refs.select_nth_unstable_by(mid, |p, q| p.c2()[axis].total_cmp(&q.c2()[axis]));
        }
    }
    out.push(BuildNode {
        bounds: bounds.aabb(),
        a: 0,
        b: 0,
        leaf: false,
    });
    let (li, ri) = refs.split_at_mut(mid);
    let ((lb, lcb), (rb, rcb)) = sides.unwrap_or_else(|| (bounds_of(li), bounds_of(ri)));
    // One thread: build in place (the per-task vectors only cost copies).
    let (l, r) = if n >= PAR_THRESHOLD && rayon::current_num_threads() > 1 {
        let (mut lv, mut rv) = rayon::join(
            || {
                let mut v = Vec::new();
                build_rec(params, li, offset, depth + 1, lb, lcb, &mut v);
                v
            },
            || {
                let mut v = Vec::new();
                build_rec(params, ri, offset + mid, depth + 1, rb, rcb, &mut v);
                v
            },
        );
        let l = append(out, &mut lv);
        let r = append(out, &mut rv);
        (l, r)
    } else {
        let l = build_rec(params, li, offset, depth + 1, lb, lcb, out);
        let r = build_rec(params, ri, offset + mid, depth + 1, rb, rcb, out);
        (l, r)
    };
    out[me as usize].a = l;
    out[me as usize].b = r;
    me
}

/// Appends a subtree built in its own vector (root at 0); returns the new root index.
fn append(out: &mut Vec<BuildNode>, sub: &mut Vec<BuildNode>) -> u32 {
    let base = out.len() as u32;
    for n in sub.iter_mut() {
        if !n.leaf {
            n.a += base;
            n.b += base;
        }
    }
    out.append(sub);
    base
}

/// In-place partition; returns the number of elements for which `left` holds
/// and the (box, doubled-centroid) bounds of the left and right parts.
#[allow(clippy::type_complexity, reason = "private helper")]
fn partition_bounds(
    refs: &mut [PrimRef],
    left: impl Fn(&PrimRef) -> bool,
) -> (usize, (B4, B4), (B4, B4)) {
    let (mut lb, mut lcb, mut rb, mut rcb) = (B4::EMPTY, B4::EMPTY, B4::EMPTY, B4::EMPTY);
    // Branch-free Lomuto: [0, i) is left, [i, k) right. The side of a
    // primitive is unpredictable, so select instead of branching.
    let mut i = 0;
    for k in 0..refs.len() {
        let p = refs[k];
        let l = left(&p);
        let c = p.c2();
        let ml = BVec4A::splat(l);
        lb.lo = Vec4::select(ml, lb.lo.min(p.lo), lb.lo);
        lb.hi = Vec4::select(ml, lb.hi.max(p.hi), lb.hi);
        lcb.lo = Vec4::select(ml, lcb.lo.min(c), lcb.lo);
        lcb.hi = Vec4::select(ml, lcb.hi.max(c), lcb.hi);
        rb.lo = Vec4::select(ml, rb.lo, rb.lo.min(p.lo));
        rb.hi = Vec4::select(ml, rb.hi, rb.hi.max(p.hi));
        rcb.lo = Vec4::select(ml, rcb.lo, rcb.lo.min(c));
        rcb.hi = Vec4::select(ml, rcb.hi, rcb.hi.max(c));
        refs[k] = refs[i];
        refs[i] = p;
        i += usize::from(l);
    }
    (i, (lb, lcb), (rb, rcb))
}
