//! Closest-hit and any-hit traversal of [`TriangleBvh`].
//!
//! One generic routine, monomorphised over closest vs any hit, whether to
//! count work (the counting copy costs the normal path nothing) and AVX2 or
//! not. On x86-64 the block test takes the ray's axis permutation at run time
//! (a register offset in its loads); elsewhere the routine is also
//! monomorphised over the ray's dominant axis for the lane-by-lane test.

use std::mem::MaybeUninit;

use crate::build::MAX_DEPTH;
use crate::node::{LEAF_BIT, Node8, TriangleBvh, WIDTH};
use crate::ray::{PreparedRay, Ray};
#[cfg(target_arch = "x86_64")]
use crate::triangle::RAY_AXES;
use crate::triangle::{BLOCK, intersect4};
#[cfg(target_arch = "x86_64")]
use raystage_core::simd::Isa;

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
    /// 8-wide nodes whose child boxes were tested.
    pub nodes_visited: u64,
    /// Ray/triangle tests (4 per leaf block, padding lanes included).
    pub triangles_tested: u64,
}

/// Each level pops one entry and pushes at most `WIDTH - 1` net, so
/// `(WIDTH - 1) * depth + WIDTH` entries suffice.
const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH as usize + WIDTH + 1;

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
        #[cfg(target_arch = "x86_64")]
        match self.isa {
            // SAFETY: `isa` is `Avx2` or `Avx512` only when the CPU reports
            // those features (`Isa::current`).
            Isa::Avx2 => return unsafe { self.dispatch_avx2::<ANY, COUNT>(ray, t_max, c) },
            // SAFETY: as above.
            Isa::Avx512 => return unsafe { self.dispatch_avx512::<ANY, COUNT>(ray, t_max, c) },
            Isa::Base => {}
        }
        let r = PreparedRay::new(ray);
        #[cfg(target_arch = "x86_64")]
        {
            self.traverse::<RAY_AXES, ANY, COUNT, false>(&r, t_max, c)
        }
        #[cfg(not(target_arch = "x86_64"))]
        match r.kz {
            0 => self.traverse::<0, ANY, COUNT, false>(&r, t_max, c),
            1 => self.traverse::<1, ANY, COUNT, false>(&r, t_max, c),
            _ => self.traverse::<2, ANY, COUNT, false>(&r, t_max, c),
        }
    }

    /// The traversal compiled for AVX2, with the 8-wide box test in AVX2
    /// intrinsics, chosen at run time, so no build flags are needed. Results are
    /// bit-identical to the scalar path: the same operations in the same order
    /// (Rust never contracts a*b+c into an FMA; `maxps`/`minps` are used with
    /// the operand order that matches the NaN-ignoring scalar max/min).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn dispatch_avx2<const ANY: bool, const COUNT: bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        c: &mut TraversalCounters,
    ) -> Option<TriHit> {
        // Prepared here, so the per-ray setup is VEX code in registers.
        let r = &PreparedRay::new(ray);
        self.traverse::<RAY_AXES, ANY, COUNT, true>(r, t_max, c)
    }

    /// [`TriangleBvh::dispatch_avx2`] compiled with AVX-512 enabled: the same
    /// source and the same operations, bit-identical results, but 32 vector
    /// registers (the AVX2 copy spills the per-ray constants to the stack),
    /// 2-3% less CPU time (BENCH_NOTES.md).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl,avx512bw,avx512dq")]
    fn dispatch_avx512<const ANY: bool, const COUNT: bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        c: &mut TraversalCounters,
    ) -> Option<TriHit> {
        let r = &PreparedRay::new(ray);
        self.traverse::<RAY_AXES, ANY, COUNT, true>(r, t_max, c)
    }

    #[inline(always)]
    fn traverse<const KZ: usize, const ANY: bool, const COUNT: bool, const AVX: bool>(
        &self,
        r: &PreparedRay,
        t_max: f32,
        counters: &mut TraversalCounters,
    ) -> Option<TriHit> {
        // Uninitialised: only entries below `sp` are ever read, and each was written.
        // Entry = (entry distance bits << 32) | child; distances are >= +0, so
        // their bits order like their values.
        let mut stack = [MaybeUninit::<u64>::uninit(); STACK_SIZE];
        let mut sp = 0usize;
        let mut closest = t_max;
        let mut best: Option<TriHit> = None;
        // Node 0 is always an inner node (a single leaf hangs off its lane 0).
        let mut cur: u32 = 0;
        loop {
            if cur & LEAF_BIT == 0 {
                debug_assert!((cur as usize) < self.nodes.len());
                // SAFETY: child references are built valid (`TriangleBvh::build`).
                let node = unsafe { self.nodes.get_unchecked(cur as usize) };
                // The child references are in the node's last cache line, read
                // only after the box test: start loading it now, alongside the
                // planes (a node reached without a prefetch would otherwise
                // wait for that line after the test).
                prefetch_line(node.child.as_ptr().cast());
                if COUNT {
                    counters.nodes_visited += 1;
                }
                let (mut m, tn) = node_test::<AVX>(node, r, closest);
                if m != 0 {
                    let k0 = m.trailing_zeros() as usize;
                    m &= m - 1;
                    if m == 0 {
                        // One hit: descend without touching the stack.
                        cur = node.child[k0];
                        continue;
                    }
                    let e0 = entry(tn[k0], node.child[k0]);
                    let k1 = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let e1 = entry(tn[k1], node.child[k1]);
                    if m == 0 {
                        // Two hits: push the far one, descend into the near one.
                        let (near, far) = (e0.min(e1), e0.max(e1));
                        self.prefetch(far as u32);
                        debug_assert!(sp < STACK_SIZE);
                        // SAFETY: the stack never holds more than STACK_SIZE entries.
                        unsafe { stack.get_unchecked_mut(sp).write(far) };
                        sp += 1;
                        cur = near as u32;
                        continue;
                    }
                    // Three or more: push all, sort them far-to-near (insertion
                    // sort on the few new entries), pop the nearest.
                    let base = sp;
                    stack[sp].write(e0);
                    stack[sp + 1].write(e1);
                    sp += 2;
                    while m != 0 {
                        let k = m.trailing_zeros() as usize;
                        m &= m - 1;
                        stack[sp].write(entry(tn[k], node.child[k]));
                        sp += 1;
                    }
                    for i in base + 1..sp {
                        // SAFETY: base..sp were written just above.
                        let x = unsafe { stack[i].assume_init() };
                        let mut j = i;
                        // SAFETY: j - 1 >= base, written above.
                        while j > base && unsafe { stack[j - 1].assume_init() } < x {
                            stack[j] = stack[j - 1];
                            j -= 1;
                        }
                        stack[j].write(x);
                    }
                    for slot in &stack[base..sp - 1] {
                        // SAFETY: written above.
                        self.prefetch(unsafe { slot.assume_init() } as u32);
                    }
                    sp -= 1;
                    // SAFETY: written above.
                    cur = unsafe { stack[sp].assume_init() } as u32;
                    continue;
                }
            } else {
                let mut i = (cur & !LEAF_BIT) as usize;
                loop {
                    debug_assert!(i < self.tris.len());
                    // SAFETY: leaf references are built valid (`TriangleBvh::build`).
                    let blk = unsafe { self.tris.get_unchecked(i) };
                    if COUNT {
                        counters.triangles_tested += BLOCK as u64;
                    }
                    if let Some((k, t, b1, b2)) = intersect4::<KZ, true, AVX>(r, blk, closest) {
                        closest = t;
                        best = Some(TriHit {
                            t,
                            prim: blk.prim(k),
                            b1,
                            b2,
                        });
                        if ANY {
                            return best;
                        }
                    }
                    if blk.is_last() {
                        break;
                    }
                    i += 1;
                }
            }
            // Pop the next entry still nearer than the closest hit.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                debug_assert!(sp < STACK_SIZE);
                // SAFETY: entries 0..sp+1 have been written (every push writes
                // the slots it adds to sp).
                let e = unsafe { stack[sp].assume_init() };
                if f32::from_bits((e >> 32) as u32) <= closest {
                    cur = e as u32;
                    break;
                }
            }
        }
    }
}

/// A stack entry: distance bits above the child reference (see `traverse`).
#[inline(always)]
fn entry(t: f32, child: u32) -> u64 {
    (u64::from(t.to_bits()) << 32) | u64::from(child)
}

/// Slab test of a ray against the eight child boxes of `node` (robustness.md
/// B.5): sign-selected planes, NaN-ignoring max/min, conservative far distance,
/// closed box. Returns the mask of hit lanes and each lane's entry distance.
#[inline(always)]
fn node_test<const AVX: bool>(node: &Node8, r: &PreparedRay, closest: f32) -> (u32, [f32; WIDTH]) {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        // SAFETY: `AVX` is true only in copies reached through `dispatch_avx2`
        // or `dispatch_avx512`, which run only when the CPU reports AVX2.
        return unsafe { node_test_avx2(node, r, closest) };
    }
    let (nx, ny, nz) = (r.near[0] as usize, r.near[1] as usize, r.near[2] as usize);
    let (fx, fy, fz) = (r.far[0] as usize, r.far[1] as usize, r.far[2] as usize);
    let o = r.org;
    let mut tn = [0.0f32; WIDTH];
    let mut m = 0u32;
    for (k, tn) in tn.iter_mut().enumerate() {
        let x0 = (node.b[nx][k] - o.x) * r.inv.x;
        let y0 = (node.b[ny][k] - o.y) * r.inv.y;
        let z0 = (node.b[nz][k] - o.z) * r.inv.z;
        let x1 = (node.b[fx][k] - o.x) * r.inv_far.x;
        let y1 = (node.b[fy][k] - o.y) * r.inv_far.y;
        let z1 = (node.b[fz][k] - o.z) * r.inv_far.z;
        let t0 = max_nan_ignoring(max_nan_ignoring(max_nan_ignoring(0.0, x0), y0), z0);
        let t1 = min_nan_ignoring(min_nan_ignoring(min_nan_ignoring(closest, x1), y1), z1);
        *tn = t0;
        m |= u32::from(t0 <= t1) << k;
    }
    (m, tn)
}

/// [`node_test`] in AVX2: one 256-bit register per plane. `_mm256_max_ps(x, acc)`
/// returns `acc` when either is NaN, exactly `max_nan_ignoring(acc, x)`; likewise
/// `_mm256_min_ps(x, acc)` is `min_nan_ignoring(acc, x)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn node_test_avx2(node: &Node8, r: &PreparedRay, closest: f32) -> (u32, [f32; WIDTH]) {
    use std::arch::x86_64::{
        _CMP_LE_OQ, _mm256_cmp_ps, _mm256_load_ps, _mm256_max_ps, _mm256_min_ps,
        _mm256_movemask_ps, _mm256_mul_ps, _mm256_set1_ps, _mm256_setzero_ps, _mm256_storeu_ps,
        _mm256_sub_ps,
    };
    // SAFETY: each row of `node.b` is 8 f32 at a 32-byte aligned offset of a
    // 64-byte aligned node, as `_mm256_load_ps` requires; the plane indices
    // are < 6 by construction (`PreparedRay::new`).
    let (bx0, by0, bz0, bx1, by1, bz1) = unsafe {
        let p = node.b.as_ptr();
        (
            _mm256_load_ps(p.add(r.near[0] as usize).cast()),
            _mm256_load_ps(p.add(r.near[1] as usize).cast()),
            _mm256_load_ps(p.add(r.near[2] as usize).cast()),
            _mm256_load_ps(p.add(r.far[0] as usize).cast()),
            _mm256_load_ps(p.add(r.far[1] as usize).cast()),
            _mm256_load_ps(p.add(r.far[2] as usize).cast()),
        )
    };
    let (ox, oy, oz) = (
        _mm256_set1_ps(r.org.x),
        _mm256_set1_ps(r.org.y),
        _mm256_set1_ps(r.org.z),
    );
    let x0 = _mm256_mul_ps(_mm256_sub_ps(bx0, ox), _mm256_set1_ps(r.inv.x));
    let y0 = _mm256_mul_ps(_mm256_sub_ps(by0, oy), _mm256_set1_ps(r.inv.y));
    let z0 = _mm256_mul_ps(_mm256_sub_ps(bz0, oz), _mm256_set1_ps(r.inv.z));
    let x1 = _mm256_mul_ps(_mm256_sub_ps(bx1, ox), _mm256_set1_ps(r.inv_far.x));
    let y1 = _mm256_mul_ps(_mm256_sub_ps(by1, oy), _mm256_set1_ps(r.inv_far.y));
    let z1 = _mm256_mul_ps(_mm256_sub_ps(bz1, oz), _mm256_set1_ps(r.inv_far.z));
    let (t0, t1) = if r.inv_finite {
        // No distance is NaN (finite plane minus finite origin, times a finite
        // reciprocal), so max and min are associative and the tree below (two
        // dependent steps instead of three) gives the same values as the chain.
        // Signed zeros: `maxps(a, b)` returns `b` on a tie, and the last step
        // takes `b = max(z0, +0)`, so `t0` is never −0, as in the chain; `t1`
        // is compared only, never stored.
        (
            _mm256_max_ps(
                _mm256_max_ps(x0, y0),
                _mm256_max_ps(z0, _mm256_setzero_ps()),
            ),
            _mm256_min_ps(
                _mm256_min_ps(x1, y1),
                _mm256_min_ps(z1, _mm256_set1_ps(closest)),
            ),
        )
    } else {
        (
            _mm256_max_ps(
                z0,
                _mm256_max_ps(y0, _mm256_max_ps(x0, _mm256_setzero_ps())),
            ),
            _mm256_min_ps(
                z1,
                _mm256_min_ps(y1, _mm256_min_ps(x1, _mm256_set1_ps(closest))),
            ),
        )
    };
    let m = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32;
    let mut tn = [0.0f32; WIDTH];
    // SAFETY: `tn` holds 8 f32; the store is unaligned-tolerant.
    unsafe { _mm256_storeu_ps(tn.as_mut_ptr(), t0) };
    (m, tn)
}

impl TriangleBvh {
    /// Starts loading a child that will be visited later (memory-level
    /// parallelism: for incoherent rays most node loads miss the L2 cache).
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
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(128));
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(192));
            }
        }
    }
}

/// A hint to load the cache line at `p` (never faults).
#[inline(always)]
fn prefetch_line(p: *const i8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that never faults, even for a bad address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p);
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
