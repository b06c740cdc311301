//! Closest-hit and any-hit traversal of [`TriangleBvh`].
//!
//! One generic routine, monomorphised over the ray's dominant axis (so the
//! triangle test's permutation is compile-time), closest vs any hit, and
//! whether to count work (the counting copy costs the normal path nothing).

use std::mem::MaybeUninit;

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
const STACK_SIZE: usize = 3 * MAX_DEPTH as usize + 8;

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
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the CPU reports AVX2 (see `build`).
            return unsafe { self.dispatch_avx2::<ANY, COUNT>(&r, t_max, c) };
        }
        match r.kz {
            0 => self.traverse::<0, ANY, COUNT>(&r, t_max, c),
            1 => self.traverse::<1, ANY, COUNT>(&r, t_max, c),
            _ => self.traverse::<2, ANY, COUNT>(&r, t_max, c),
        }
    }

    /// The same traversal compiled for AVX2 (VEX 3-operand forms, fewer moves),
    /// chosen at run time, so no build flags are needed. Results are bit-identical:
    /// Rust never contracts a*b+c into an FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn dispatch_avx2<const ANY: bool, const COUNT: bool>(
        &self,
        r: &PreparedRay,
        t_max: f32,
        c: &mut TraversalCounters,
    ) -> Option<TriHit> {
        match r.kz {
            0 => self.traverse::<0, ANY, COUNT>(r, t_max, c),
            1 => self.traverse::<1, ANY, COUNT>(r, t_max, c),
            _ => self.traverse::<2, ANY, COUNT>(r, t_max, c),
        }
    }

    #[inline(always)]
    fn traverse<const KZ: usize, const ANY: bool, const COUNT: bool>(
        &self,
        r: &PreparedRay,
        t_max: f32,
        counters: &mut TraversalCounters,
    ) -> Option<TriHit> {
        // Uninitialised: only entries below `sp` are ever read, and each was written.
        // Zeroing 2.3 KB per ray cost ~3% of the run time.
        let mut stack = [MaybeUninit::<u64>::uninit(); STACK_SIZE];
        stack[0].write(1 << 32); // root (node 0) at t = +0 (key = bits + 1)
        let mut sp = 1usize;
        let mut closest = t_max;
        let mut best: Option<TriHit> = None;
        let (nx, ny, nz) = (r.near[0] as usize, r.near[1] as usize, r.near[2] as usize);
        let (fx, fy, fz) = (r.far[0] as usize, r.far[1] as usize, r.far[2] as usize);
        let o = r.org;
        while sp > 0 {
            sp -= 1;
            debug_assert!(sp < STACK_SIZE);
            // SAFETY: entries 0..sp+1 have been written (the root above, and
            // every push writes the slots it adds to sp).
            let entry = unsafe { stack[sp].assume_init() };
            let item = entry as u32;
            let t_enter = f32::from_bits(((entry >> 32) as u32).wrapping_sub(1));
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
            // Push hit children far-to-near so the nearest is popped first,
            // branch-free (random rays made the branchy insertion sort mispredict):
            // key = entry distance bits + 1 for a hit (t >= +0, so its bits sort
            // like the value), 0 for a miss; a descending sorting network on
            // (key << 32 | child) puts the n hits first, nearest last.
            let mut e = [0u64; 4];
            let mut n = 0;
            for k in 0..4 {
                let key = if hit[k] {
                    u64::from(tn[k].to_bits()) + 1
                } else {
                    0
                };
                e[k] = (key << 32) | u64::from(node.child[k]);
                n += usize::from(hit[k]);
                if hit[k] {
                    self.prefetch(node.child[k]);
                }
            }
            cswap(&mut e, 0, 1);
            cswap(&mut e, 2, 3);
            cswap(&mut e, 0, 2);
            cswap(&mut e, 1, 3);
            cswap(&mut e, 1, 2);
            // Fixed-size copy; slots beyond sp + n are scratch (STACK_SIZE has room).
            for (slot, e) in stack[sp..sp + 4].iter_mut().zip(e) {
                slot.write(e);
            }
            sp += n;
        }
        best
    }
}

impl TriangleBvh {
    /// Starts loading a child that will be visited (memory-level parallelism:
    /// for incoherent rays most node loads miss the L2 cache).
    #[inline(always)]
    fn prefetch(&self, child: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let p: *const i8 = if child & LEAF_BIT != 0 {
                self.tris
                    .as_ptr()
                    .wrapping_add((child & !LEAF_BIT) as usize)
                    .cast()
            } else {
                self.nodes.as_ptr().wrapping_add(child as usize).cast()
            };
            // SAFETY: a prefetch is a hint that never faults, even for a bad address.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(p);
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64));
            }
        }
    }
}

/// Orders `e[i] >= e[j]` (compiles to conditional moves).
#[inline(always)]
fn cswap(e: &mut [u64; 4], i: usize, j: usize) {
    let (a, b) = (e[i], e[j]);
    e[i] = a.max(b);
    e[j] = a.min(b);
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
