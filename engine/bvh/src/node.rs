//! The triangle BVH's memory layout: 8-wide nodes with SoA child boxes
//! (256 bytes, four cache lines; one AVX2 register per plane) and triangles
//! copied into leaf order.

use glam::Vec3;
use raystage_core::PageBuf;
use raystage_core::simd::Isa;

use crate::aabb::Aabb;
use crate::build::{BinaryTree, BuildParams, build_binary};
use crate::stats::BvhStats;
use crate::triangle::{BLOCK, LAST_IN_LEAF, Tri4, triangle_is_valid};

/// Node width (children per node).
pub(crate) const WIDTH: usize = 8;

/// Set in [`Node8::child`] for a leaf: the low 31 bits index the first
/// [`Tri4`] block; the leaf runs to the block flagged [`LAST_IN_LEAF`].
pub(crate) const LEAF_BIT: u32 = 1 << 31;

/// An 8-wide node. `b` holds the children's boxes as
/// `[min_x, max_x, min_y, max_y, min_z, max_z]`, one lane per child, so a
/// ray's near plane on axis `a` is `b[2a + sign]` without a branch. Unused lanes
/// hold the empty box (min = +inf, max = −inf), which no valid ray can hit.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node8 {
    pub b: [[f32; WIDTH]; 6],
    pub child: [u32; WIDTH],
}

const EMPTY_NODE: Node8 = Node8 {
    b: [
        [f32::INFINITY; WIDTH],
        [f32::NEG_INFINITY; WIDTH],
        [f32::INFINITY; WIDTH],
        [f32::NEG_INFINITY; WIDTH],
        [f32::INFINITY; WIDTH],
        [f32::NEG_INFINITY; WIDTH],
    ],
    child: [LEAF_BIT; WIDTH],
};

impl Node8 {
    fn set(&mut self, lane: usize, bx: &Aabb, child: u32) {
        self.b[0][lane] = bx.min.x;
        self.b[1][lane] = bx.max.x;
        self.b[2][lane] = bx.min.y;
        self.b[3][lane] = bx.max.y;
        self.b[4][lane] = bx.min.z;
        self.b[5][lane] = bx.max.z;
        self.child[lane] = child;
    }

    /// The box of one lane.
    pub(crate) fn lane_box(&self, lane: usize) -> Aabb {
        Aabb::new(
            Vec3::new(self.b[0][lane], self.b[2][lane], self.b[4][lane]),
            Vec3::new(self.b[1][lane], self.b[3][lane], self.b[5][lane]),
        )
    }
}

/// Why a build failed.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum BuildError {
    /// More triangles than the layout can index (2^31 − 1).
    #[error("{0} triangles exceed the limit of 2^31 - 1")]
    TooManyTriangles(usize),
}

/// A BVH over an indexed triangle mesh (f32, object space). See the crate docs
/// for the conventions; build with [`TriangleBvh::build`].
#[derive(Clone, Debug)]
pub struct TriangleBvh {
    /// Root at 0; empty when no triangle is valid.
    /// (Both arrays are huge-page backed when large, see [`PageBuf`].)
    pub(crate) nodes: PageBuf<Node8>,
    pub(crate) tris: PageBuf<Tri4>,
    /// Triangles stored (valid input triangles).
    pub(crate) tri_count: usize,
    pub(crate) bounds: Aabb,
    /// Input triangles dropped by the validity filter.
    pub(crate) skipped: usize,
    /// Which compiled copy of the traversal to run ([`Isa::current`] at build time).
    pub(crate) isa: Isa,
}

/// SAH cost of a node visit relative to one 4-triangle block test.
pub(crate) const TRAV_COST: f64 = 1.0;

/// Largest leaf the builder makes (bounded even for a million copies of one triangle):
/// one [`Tri4`] block (1.5-2% faster than two blocks, BENCH_NOTES.md).
pub(crate) const MAX_LEAF: usize = 4;

impl TriangleBvh {
    /// Builds a BVH8 (a binary binned-SAH tree collapsed to 8-wide nodes, leaves of
    /// one 4-triangle block) over `triangles` (indices into `positions`).
    ///
    /// Triangles with an out-of-range index, a coordinate that is not finite or
    /// not below 1.844e18 in magnitude, or zero area are skipped (they can never
    /// be hit by the watertight test); [`BvhStats::skipped_triangles`] counts them.
    /// Hits report the index into `triangles`.
    pub fn build(positions: &[Vec3], triangles: &[[u32; 3]]) -> Result<TriangleBvh, BuildError> {
        if triangles.len() >= LEAF_BIT as usize {
            return Err(BuildError::TooManyTriangles(triangles.len()));
        }
        use rayon::prelude::*;
        let nv = positions.len();
        // Per-triangle box; invalid triangles get an empty box.
        let boxes: Vec<Aabb> = triangles
            .par_iter()
            .map(|t| {
                if t.iter().any(|&i| i as usize >= nv) {
                    return Aabb::EMPTY;
                }
                let [a, b, c] = t.map(|i| positions[i as usize]);
                if !triangle_is_valid(a, b, c) {
                    return Aabb::EMPTY;
                }
                Aabb::from_point(a).grow(b).grow(c)
            })
            .collect();
        let prims: Vec<u32> = (0..triangles.len() as u32)
            .filter(|&i| !boxes[i as usize].is_empty())
            .collect();
        let skipped = triangles.len() - prims.len();
        let tree = build_binary(
            &boxes,
            prims,
            BuildParams {
                max_leaf: std::env::var("XLEAF")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(MAX_LEAF),
                trav_cost: std::env::var("XTRAV")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(TRAV_COST),
                block: BLOCK as u32,
            },
        );
        let mut bvh = TriangleBvh {
            nodes: PageBuf::with_capacity(tree.nodes.len() / 6 + 1),
            // Exactly the blocks `emit_leaf` makes (so the huge pages of
            // `PageBuf` cover what is used).
            tris: PageBuf::with_capacity(
                tree.nodes
                    .iter()
                    .filter(|n| n.leaf)
                    .map(|n| (n.b as usize).div_ceil(BLOCK))
                    .sum(),
            ),
            tri_count: tree.order.len(),
            bounds: tree.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds),
            skipped,
            isa: Isa::current(),
        };
        if !tree.nodes.is_empty() {
            let src = |i: u32| -> [[f32; 3]; 3] {
                triangles[i as usize].map(|v| positions[v as usize].to_array())
            };
            bvh.nodes.push(EMPTY_NODE);
            if tree.nodes[0].leaf {
                let c = bvh.emit_leaf(&tree, 0, &src);
                bvh.nodes[0].set(0, &tree.nodes[0].bounds, c);
            } else {
                bvh.collapse(&tree, 0, 0, &src);
            }
        }
        Ok(bvh)
    }

    fn emit_leaf(&mut self, tree: &BinaryTree, n: u32, src: &impl Fn(u32) -> [[f32; 3]; 3]) -> u32 {
        let node = &tree.nodes[n as usize];
        let first = self.tris.len() as u32;
        let range = node.a as usize..(node.a + node.b) as usize;
        for chunk in tree.order[range].chunks(BLOCK) {
            let mut blk = Tri4::EMPTY;
            for (k, &prim) in chunk.iter().enumerate() {
                let p = src(prim);
                for (v, pv) in p.iter().enumerate() {
                    for (a, &c) in pv.iter().enumerate() {
                        blk.p[v][a][k] = c;
                    }
                }
                blk.prim[k] = prim;
            }
            self.tris.push(blk);
        }
        if let Some(last) = self.tris.last_mut() {
            last.prim[0] |= LAST_IN_LEAF;
        }
        LEAF_BIT | first
    }

    /// Fills `self.nodes[out]` from binary inner node `n` and its subtree
    /// ([`BinaryTree::wide_children`] picks the eight children).
    fn collapse(
        &mut self,
        tree: &BinaryTree,
        n: u32,
        out: usize,
        src: &impl Fn(u32) -> [[f32; 3]; 3],
    ) {
        let (kids, k) = tree.wide_children::<WIDTH>(n);
        for (lane, &c) in kids[..k].iter().enumerate() {
            let cn = tree.nodes[c as usize];
            let child = if cn.leaf {
                self.emit_leaf(tree, c, src)
            } else {
                let idx = self.nodes.len();
                self.nodes.push(EMPTY_NODE);
                self.collapse(tree, c, idx, src);
                idx as u32
            };
            self.nodes[out].set(lane, &cn.bounds, child);
        }
    }

    /// Bounds of all valid triangles (empty if none).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Number of triangles stored (input minus skipped).
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.tri_count
    }

    /// Structure statistics (walks the tree; not for hot paths).
    #[must_use]
    pub fn stats(&self) -> BvhStats {
        crate::stats::compute(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The traversal copy is the one the process-wide rule picks (`RAYSTAGE_ISA` caps it),
    /// so CI's forced runs traverse with the base copy.
    #[test]
    fn a_bvh_traverses_with_the_current_isa() {
        let positions = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let bvh = TriangleBvh::build(&positions, &[[0, 1, 2]]).expect("one triangle");
        assert_eq!(bvh.isa, Isa::current());
        if std::env::var("RAYSTAGE_ISA").as_deref() == Ok("sse2") {
            assert_eq!(bvh.isa, Isa::Base);
        }
    }
}
