//! Binned SAH build of a binary tree (shared by the triangle BVH and the
//! top-level BVH), with the guards of robustness.md section B.8:
//! SAH costs in f64, a median split whenever SAH finds no usable split,
//! leaves bounded by `max_leaf`, and depth bounded by [`MAX_DEPTH`].

use glam::Vec3;

use crate::aabb::Aabb;

/// Number of SAH bins per axis.
const BINS: usize = 16;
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

struct Ctx<'a> {
    boxes: &'a [Aabb],
    centroids: &'a [Vec3],
    params: BuildParams,
}

/// Builds over `boxes[i]` with centroids `centroids[i]` for the primitives listed
/// in `prims` (all boxes finite and non-empty; the caller filters).
#[must_use]
pub(crate) fn build_binary(
    boxes: &[Aabb],
    centroids: &[Vec3],
    prims: Vec<u32>,
    params: BuildParams,
) -> BinaryTree {
    debug_assert_eq!(boxes.len(), centroids.len());
    debug_assert!(params.max_leaf >= 1);
    let mut order = prims;
    let mut nodes = Vec::new();
    if !order.is_empty() {
        let ctx = Ctx {
            boxes,
            centroids,
            params,
        };
        let (b, cb) = bounds_of(&ctx, &order);
        nodes.reserve(2 * order.len() / params.max_leaf.max(1) + 8);
        build_rec(&ctx, &mut order, 0, 0, b, cb, &mut nodes);
    }
    BinaryTree { nodes, order }
}

fn bounds_of(ctx: &Ctx, idx: &[u32]) -> (Aabb, Aabb) {
    let mut b = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for &i in idx {
        b = b.union(ctx.boxes[i as usize]);
        cb = cb.grow(ctx.centroids[i as usize]);
    }
    (b, cb)
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

/// Finds the best SAH split: `Some((axis, last bin of the left side))`, or None
/// when no split with a finite cost below the leaf cost separates anything.
fn find_split(
    ctx: &Ctx,
    idx: &[u32],
    bounds: &Aabb,
    cb: &Aabb,
) -> Option<(usize, usize, f32, f32)> {
    let ext = cb.extent();
    let mut scale = [0.0f32; 3];
    for a in 0..3 {
        if ext[a] > 0.0 {
            scale[a] = BINS as f32 * (1.0 - 1e-6) / ext[a];
        }
    }
    if scale == [0.0; 3] {
        return None; // all centroids coincide
    }
    let mut bins = [[Bin {
        bounds: Aabb::EMPTY,
        count: 0,
    }; BINS]; 3];
    let cmin = cb.min;
    for &i in idx {
        let c = ctx.centroids[i as usize];
        let bx = ctx.boxes[i as usize];
        for a in 0..3 {
            // `as usize` saturates (NaN -> 0); min() keeps the index in range.
            let k = (((c[a] - cmin[a]) * scale[a]) as usize).min(BINS - 1);
            let bin = &mut bins[a][k];
            bin.bounds = bin.bounds.union(bx);
            bin.count += 1;
        }
    }
    let n = idx.len() as f64;
    let parent_area = bounds.area();
    let leaf_cost = n;
    let mut best: Option<(usize, usize, f32, f32)> = None;
    let mut best_cost = f64::INFINITY;
    for a in 0..3 {
        if scale[a] == 0.0 {
            continue;
        }
        // Right-to-left sweep: cumulative areas x counts.
        let mut right_cost = [0.0f64; BINS];
        let mut acc = Aabb::EMPTY;
        let mut cnt = 0u32;
        for k in (1..BINS).rev() {
            acc = acc.union(bins[a][k].bounds);
            cnt += bins[a][k].count;
            right_cost[k] = acc.area() * cnt as f64;
        }
        let mut acc = Aabb::EMPTY;
        let mut cnt = 0u32;
        for k in 0..BINS - 1 {
            acc = acc.union(bins[a][k].bounds);
            cnt += bins[a][k].count;
            if cnt == 0 || cnt as usize == idx.len() {
                continue;
            }
            let cost = acc.area() * cnt as f64 + right_cost[k + 1];
            if cost < best_cost {
                best_cost = cost;
                best = Some((a, k, cmin[a], scale[a]));
            }
        }
    }
    let best = best?;
    let split_cost = if parent_area > 0.0 {
        ctx.params.trav_cost + best_cost / parent_area
    } else {
        f64::INFINITY
    };
    if !split_cost.is_finite() {
        return None;
    }
    if idx.len() <= ctx.params.max_leaf && split_cost >= leaf_cost {
        return None;
    }
    Some(best)
}

/// Builds the subtree over `idx` (entries `offset..offset+idx.len()` of the final
/// order) in pre-order into `out`; returns its root's index in `out`.
fn build_rec(
    ctx: &Ctx,
    idx: &mut [u32],
    offset: usize,
    depth: u32,
    bounds: Aabb,
    cb: Aabb,
    out: &mut Vec<BuildNode>,
) -> u32 {
    debug_assert!(!idx.is_empty());
    debug_assert!(depth < MAX_DEPTH);
    let me = out.len() as u32;
    let n = idx.len();
    let leaf = BuildNode {
        bounds,
        a: offset as u32,
        b: n as u32,
        leaf: true,
    };
    if n == 1 {
        out.push(leaf);
        return me;
    }
    let sah = if depth < SAH_DEPTH_CAP {
        find_split(ctx, idx, &bounds, &cb)
    } else {
        None
    };
    let mid = match sah {
        Some((axis, k, cmin, scale)) => {
            let mid = partition(idx, |i| {
                let c = ctx.centroids[i as usize][axis];
                (((c - cmin) * scale) as usize).min(BINS - 1) <= k
            });
            if mid == 0 || mid == n { n / 2 } else { mid }
        }
        None if n <= ctx.params.max_leaf => {
            out.push(leaf);
            return me;
        }
        None => {
            // Object median along the widest centroid axis (or by index when all
            // centroids coincide): halves n, so depth stays logarithmic.
            let ext = cb.extent();
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = n / 2;
            if ext[axis] > 0.0 {
                idx.select_nth_unstable_by(mid, |&p, &q| {
                    ctx.centroids[p as usize][axis].total_cmp(&ctx.centroids[q as usize][axis])
                });
            }
            mid
        }
    };
    out.push(BuildNode {
        bounds,
        a: 0,
        b: 0,
        leaf: false,
    });
    let (li, ri) = idx.split_at_mut(mid);
    let (lb, lcb) = bounds_of(ctx, li);
    let (rb, rcb) = bounds_of(ctx, ri);
    let (l, r) = if n >= PAR_THRESHOLD {
        let (mut lv, mut rv) = rayon::join(
            || {
                let mut v = Vec::new();
                build_rec(ctx, li, offset, depth + 1, lb, lcb, &mut v);
                v
            },
            || {
                let mut v = Vec::new();
                build_rec(ctx, ri, offset + mid, depth + 1, rb, rcb, &mut v);
                v
            },
        );
        let l = append(out, &mut lv);
        let r = append(out, &mut rv);
        (l, r)
    } else {
        let l = build_rec(ctx, li, offset, depth + 1, lb, lcb, out);
        let r = build_rec(ctx, ri, offset + mid, depth + 1, rb, rcb, out);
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

/// In-place partition; returns the number of elements for which `left` holds.
fn partition(idx: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    let mut j = idx.len();
    while i < j {
        if left(idx[i]) {
            i += 1;
        } else {
            j -= 1;
            idx.swap(i, j);
        }
    }
    i
}
