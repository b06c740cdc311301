//! Closest-hit and any-hit traversal of [`TriangleBvh`].
//!
//! One generic routine, monomorphised over the ray's dominant axis (so the
//! triangle test's permutation is compile-time), closest vs any hit, and
//! whether to count work (the counting copy costs the normal path nothing).

use crate::build::MAX_DEPTH;
use crate::node::{LEAF_BIT, TriangleBvh};
use crate::ray::{PreparedRay, Ray};
use crate::triangle::{LAST_IN_LEAF, intersect_wt};

/// A closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    /// Ray parameter, in units of the ray's direction (`0 < t <= t_max`).
    pub t: f32,
    /// Index of the triangle in the slice given to [`TriangleBvh::build`].
    pub prim: u32,
    /// Barycentric coordinate of the triangle's second vertex.
    pub b1: f32,
    /// Barycentric coordinate of the triangle's third vertex.
    pub b2: f32,
}

/// Work done by counted queries, accumulated over calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalCounters {
    /// 4-wide nodes whose four child boxes were tested.
    pub nodes_visited: u64,
    /// Ray/triangle tests.
    pub triangles_tested: u64,
}

/// Each level pops one entry and pushes at most four, so `3 * depth + 1` entries suffice.
const STACK_SIZE: usize = 3 * MAX_DEPTH as usize + 4;

impl TriangleBvh {
    /// The closest hit with `0 < t <= t_max`, or None. Invalid rays (non-finite
    /// origin or direction, zero direction, `!(t_max > 0)`) never hit.
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<TriHit> {
        self.dispatch::<false, false>(ray, t_max, &mut TraversalCounters::default())
    }

    /// True when any triangle is hit with `0 < t <= t_max` (shadow rays).
    #[inline]
    #[must_use]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.dispatch::<true, false>(ray, t_max, &mut TraversalCounters::default())
            .is_some()
    }

    /// [`TriangleBvh::intersect`] that also adds its work to `counters` (heat maps).
    #[must_use]
    pub fn intersect_counted(
        &self,
        ray: &Ray,
        t_max: f32,
        counters: &mut TraversalCounters,
    ) -> Option<TriHit> {
        self.dispatch::<false, true>(ray, t_max, counters)
    }

    /// [`TriangleBvh::occluded`] that also adds its work to `counters`.
    #[must_use]
    pub fn occluded_counted(
        &self,
        ray: &Ray,
        t_max: f32,
        counters: &mut TraversalCounters,
    ) -> bool {
        self.dispatch::<true, true>(ray, t_max, counters).is_some()
    }

    #[inline]
    fn dispatch<const ANY: bool, const COUNT: bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        c: &mut TraversalCounters,
    ) -> Option<TriHit> {
        if self.nodes.is_empty() || !ray.is_valid(t_max) {
            return None;
        }
        let r = PreparedRay::new(ray);
        match r.kz {
            0 => self.traverse::<0, ANY, COUNT>(&r, t_max, c),
            1 => self.traverse::<1, ANY, COUNT>(&r, t_max, c),
            _ => self.traverse::<2, ANY, COUNT>(&r, t_max, c),
        }
    }

    fn traverse<const KZ: usize, const ANY: bool, const COUNT: bool>(
        &self,
        r: &PreparedRay,
        t_max: f32,
        counters: &mut TraversalCounters,
    ) -> Option<TriHit> {
        let mut stack = [(0u32, 0.0f32); STACK_SIZE];
        let mut sp = 1usize; // root (node 0) at t = 0
        let mut closest = t_max;
        let mut best: Option<TriHit> = None;
        let (nx, ny, nz) = (r.near[0] as usize, r.near[1] as usize, r.near[2] as usize);
        let (fx, fy, fz) = (r.far[0] as usize, r.far[1] as usize, r.far[2] as usize);
        let o = r.org;
        while sp > 0 {
            sp -= 1;
            let (item, t_enter) = stack[sp];
            if t_enter > closest {
                continue;
            }
            if item & LEAF_BIT != 0 {
                let mut i = (item & !LEAF_BIT) as usize;
                loop {
                    let tri = &self.tris[i];
                    if COUNT {
                        counters.triangles_tested += 1;
                    }
                    if let Some((t, b1, b2)) = intersect_wt::<KZ>(r, &tri.p, closest) {
                        closest = t;
                        best = Some(TriHit {
                            t,
                            prim: tri.prim & !LAST_IN_LEAF,
                            b1,
                            b2,
                        });
                        if ANY {
                            return best;
                        }
                    }
                    if tri.prim & LAST_IN_LEAF != 0 {
                        break;
                    }
                    i += 1;
                }
                continue;
            }
            let node = &self.nodes[item as usize];
            if COUNT {
                counters.nodes_visited += 1;
            }
            // Slab test on four boxes at once (robustness.md B.5): sign-selected
            // planes, NaN-ignoring max/min, conservative far distance, closed box.
            let mut tn = [0.0f32; 4];
            let mut hit = [false; 4];
            for k in 0..4 {
                let x0 = (node.b[nx][k] - o.x) * r.inv.x;
                let y0 = (node.b[ny][k] - o.y) * r.inv.y;
                let z0 = (node.b[nz][k] - o.z) * r.inv.z;
                let x1 = (node.b[fx][k] - o.x) * r.inv_far.x;
                let y1 = (node.b[fy][k] - o.y) * r.inv_far.y;
                let z1 = (node.b[fz][k] - o.z) * r.inv_far.z;
                let t0 = max_nan_ignoring(max_nan_ignoring(max_nan_ignoring(0.0, x0), y0), z0);
                let t1 = min_nan_ignoring(min_nan_ignoring(min_nan_ignoring(closest, x1), y1), z1);
                tn[k] = t0;
                hit[k] = t0 <= t1;
            }
            // Push hit children far-to-near so the nearest is popped first.
            let mut list = [(0u32, 0.0f32); 4];
            let mut n = 0;
            for k in 0..4 {
                if hit[k] {
                    // Insertion sort, descending by entry distance.
                    let e = (node.child[k], tn[k]);
                    let mut j = n;
                    while j > 0 && list[j - 1].1 < e.1 {
                        list[j] = list[j - 1];
                        j -= 1;
                    }
                    list[j] = e;
                    n += 1;
                }
            }
            stack[sp..sp + n].copy_from_slice(&list[..n]);
            sp += n;
        }
        best
    }
}

/// `max` that keeps `acc` when `x` is NaN (`0 * inf` on a slab plane).
#[inline(always)]
fn max_nan_ignoring(acc: f32, x: f32) -> f32 {
    if x > acc { x } else { acc }
}

/// `min` that keeps `acc` when `x` is NaN.
#[inline(always)]
fn min_nan_ignoring(acc: f32, x: f32) -> f32 {
    if x < acc { x } else { acc }
}
