//! A binary SAH BVH over boxes, traversed with a closure: the top level over
//! objects (spheres, polygons, mesh instances). Tens to thousands of objects, so
//! it favours simplicity: 32-byte nodes, siblings stored next to each other.

use glam::Vec3;

use crate::aabb::Aabb;
use crate::build::{BuildParams, MAX_DEPTH, build_binary};
use crate::ray::{PreparedRay, Ray};

/// 32 bytes. Inner (`count == 0`): children at `first` and `first + 1`.
/// Leaf: primitives `order[first..first + count]`.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node2 {
    min: [f32; 3],
    first: u32,
    max: [f32; 3],
    count: u32,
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
    nodes: Vec<Node2>,
    order: Vec<u32>,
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
            nodes: Vec::with_capacity(tree.nodes.len()),
            order: tree.order,
        };
        if tree.nodes.is_empty() {
            return bvh;
        }
        // Breadth-first flattening so that siblings are adjacent.
        let node_of = |b: &crate::build::BuildNode| Node2 {
            min: b.bounds.min.to_array(),
            max: b.bounds.max.to_array(),
            first: if b.leaf { b.a } else { 0 },
            count: if b.leaf { b.b } else { 0 },
        };
        bvh.nodes.push(node_of(&tree.nodes[0]));
        let mut queue = std::collections::VecDeque::from([(0usize, 0u32)]);
        while let Some((out, src)) = queue.pop_front() {
            let b = &tree.nodes[src as usize];
            if b.leaf {
                continue;
            }
            let first = bvh.nodes.len();
            bvh.nodes[out].first = first as u32;
            for (k, c) in [b.a, b.b].into_iter().enumerate() {
                bvh.nodes.push(node_of(&tree.nodes[c as usize]));
                queue.push_back((first + k, c));
            }
        }
        bvh
    }

    /// Structure statistics: nodes, leaves, depth, SAH cost, leaf sizes, bytes.
    #[must_use]
    pub fn stats(&self) -> TopLevelStats {
        let mut st = TopLevelStats {
            nodes: self.nodes.len(),
            ..TopLevelStats::default()
        };
        if self.nodes.is_empty() {
            return st;
        }
        let area = |n: &Node2| {
            let d = Vec3::from_array(n.max) - Vec3::from_array(n.min);
            f64::from(d.x * d.y + d.y * d.z + d.z * d.x)
        };
        let root = area(&self.nodes[0]).max(f64::MIN_POSITIVE);
        let mut stack = vec![(0usize, 1usize)];
        while let Some((i, depth)) = stack.pop() {
            let n = &self.nodes[i];
            st.max_depth = st.max_depth.max(depth);
            let rel = area(n) / root;
            if n.count > 0 {
                st.leaves += 1;
                st.sah_cost += rel * f64::from(n.count);
                let k = n.count as usize;
                if st.leaf_size_histogram.len() <= k {
                    st.leaf_size_histogram.resize(k + 1, 0);
                }
                st.leaf_size_histogram[k] += 1;
            } else {
                st.sah_cost += rel;
                stack.push((n.first as usize, depth + 1));
                stack.push((n.first as usize + 1, depth + 1));
            }
        }
        st.bytes_total = self.nodes.len() * std::mem::size_of::<Node2>() + self.order.len() * 4;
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
        self.nodes.first().map_or(Aabb::EMPTY, |n| {
            Aabb::new(Vec3::from_array(n.min), Vec3::from_array(n.max))
        })
    }

    /// Closest-hit traversal. `hit(prim, t_max)` intersects primitive `prim`
    /// and returns `Some(t)` with `t <= t_max` when it hits closer; the tree
    /// then narrows to `t`. Returns the last accepted `(prim, t)`. Boxes are
    /// visited near to far; invalid rays (see [`Ray::is_valid`]) visit nothing.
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
    #[inline]
    fn walk(&self, ray: &Ray, t_max: f32, mut visit: impl FnMut(u32, f32) -> (f32, bool)) {
        if self.nodes.is_empty() || !ray.is_valid(t_max) {
            return;
        }
        let r = PreparedRay::new(ray);
        let mut closest = t_max;
        let Some(t_root) = slab(&r, &self.nodes[0], closest) else {
            return;
        };
        let mut stack = [(0u32, 0.0f32); MAX_DEPTH as usize + 2];
        stack[0] = (0, t_root);
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let (n, t_enter) = stack[sp];
            if t_enter > closest {
                continue;
            }
            let node = &self.nodes[n as usize];
            if node.count > 0 {
                for &prim in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    let (t, stop) = visit(prim, closest);
                    closest = t;
                    if stop {
                        return;
                    }
                }
                continue;
            }
            let a = node.first;
            let ta = slab(&r, &self.nodes[a as usize], closest);
            let tb = slab(&r, &self.nodes[a as usize + 1], closest);
            match (ta, tb) {
                (Some(ta), Some(tb)) => {
                    let (near, far) = if ta <= tb {
                        ((a, ta), (a + 1, tb))
                    } else {
                        ((a + 1, tb), (a, ta))
                    };
                    stack[sp] = far;
                    stack[sp + 1] = near;
                    sp += 2;
                }
                (Some(t), None) => {
                    stack[sp] = (a, t);
                    sp += 1;
                }
                (None, Some(t)) => {
                    stack[sp] = (a + 1, t);
                    sp += 1;
                }
                (None, None) => {}
            }
        }
    }
}

/// Robust slab test (robustness.md B.5); the entry distance on a hit.
#[inline]
fn slab(r: &PreparedRay, n: &Node2, t_max: f32) -> Option<f32> {
    let b = [n.min[0], n.max[0], n.min[1], n.max[1], n.min[2], n.max[2]];
    let o = r.org.to_array();
    let inv = r.inv.to_array();
    let inv_far = r.inv_far.to_array();
    let mut t0 = 0.0f32;
    let mut t1 = t_max;
    for a in 0..3 {
        let tn = (b[r.near[a] as usize] - o[a]) * inv[a];
        let tf = (b[r.far[a] as usize] - o[a]) * inv_far[a];
        t0 = if tn > t0 { tn } else { t0 };
        t1 = if tf < t1 { tf } else { t1 };
    }
    (t0 <= t1).then_some(t0)
}
