//! Structure statistics of a [`TriangleBvh`].

use crate::node::{LEAF_BIT, MAX_LEAF, Node8, TriangleBvh, WIDTH};
use crate::triangle::{PAD_PRIM, Tri4};

/// Statistics of a built [`TriangleBvh`].
#[derive(Clone, Debug, PartialEq)]
pub struct BvhStats {
    /// Interior (8-wide) nodes.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Longest root-to-leaf path counted in 8-wide interior nodes (1 = only the root).
    pub max_depth: usize,
    /// SAH cost relative to the root box: Σ area(node)/area(root) per node visit
    /// (cost 1) plus Σ area(leaf)/area(root) × triangles (cost 1 each).
    pub sah_cost: f64,
    /// `leaf_size_histogram[k]` = number of leaves with k triangles.
    pub leaf_size_histogram: Vec<usize>,
    /// Triangles stored.
    pub triangles: usize,
    /// Input triangles skipped as invalid (degenerate, non-finite, bad index).
    pub skipped_triangles: usize,
    /// Bytes of nodes plus triangle records.
    pub bytes_total: usize,
    /// `bytes_total / triangles` (0 without triangles).
    pub bytes_per_triangle: f64,
}

pub(crate) fn compute(bvh: &TriangleBvh) -> BvhStats {
    let mut s = BvhStats {
        nodes: bvh.nodes.len(),
        leaves: 0,
        max_depth: 0,
        sah_cost: 0.0,
        leaf_size_histogram: vec![0; MAX_LEAF + 1],
        triangles: bvh.tri_count,
        skipped_triangles: bvh.skipped,
        bytes_total: bvh.nodes.len() * size_of::<Node8>() + bvh.tris.len() * size_of::<Tri4>(),
        bytes_per_triangle: 0.0,
    };
    if bvh.tri_count > 0 {
        s.bytes_per_triangle = s.bytes_total as f64 / s.triangles as f64;
    }
    if bvh.nodes.is_empty() {
        return s;
    }
    let root_area = bvh.bounds.area().max(f64::MIN_POSITIVE);
    let mut stack = vec![(0u32, 1usize, root_area)];
    while let Some((n, depth, area)) = stack.pop() {
        s.sah_cost += area / root_area;
        s.max_depth = s.max_depth.max(depth);
        let node = &bvh.nodes[n as usize];
        for lane in 0..WIDTH {
            let bx = node.lane_box(lane);
            if bx.is_empty() {
                continue;
            }
            let c = node.child[lane];
            if c & LEAF_BIT != 0 {
                let first = (c & !LEAF_BIT) as usize;
                let blocks = bvh.tris[first..]
                    .iter()
                    .position(Tri4::is_last)
                    .map_or(0, |p| p + 1);
                let count = bvh.tris[first..first + blocks]
                    .iter()
                    .flat_map(|b| b.prim)
                    .filter(|&p| p != PAD_PRIM)
                    .count();
                s.leaves += 1;
                if count >= s.leaf_size_histogram.len() {
                    s.leaf_size_histogram.resize(count + 1, 0);
                }
                s.leaf_size_histogram[count] += 1;
                s.sah_cost += bx.area() / root_area * count as f64;
            } else {
                stack.push((c, depth + 1, bx.area()));
            }
        }
    }
    s
}
