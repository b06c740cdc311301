//! Watertight ray/triangle intersection (Woop, Benthin, Wald 2013, in pbrt-v4's
//! form) with NaN-safe acceptance; robustness.md section B.3.
//!
//! Difference from pbrt: the three 2D edge functions are evaluated in f64. The
//! products of two f32 values are exact in f64, so the sign of each edge function
//! is exact and pbrt's "recompute in double when an edge function is 0" fallback is
//! implied. Two triangles that share an edge compute exactly negated values for it,
//! which is what makes the test watertight.

use glam::Vec3;

use crate::ray::{PreparedRay, Ray, gamma};

/// Marks the last block of a leaf in lane 0 of [`Tri4::prim`].
pub(crate) const LAST_IN_LEAF: u32 = 1 << 31;

/// `KZ` of [`intersect4`] for the SIMD form, which takes the dominant axis
/// from the ray (one traversal copy for all three axes: no per-ray jump to
/// one of three copies, which random rays mispredict).
#[cfg(target_arch = "x86_64")]
pub(crate) const RAY_AXES: usize = 3;

/// Lanes of a [`Tri4`] block.
pub(crate) const BLOCK: usize = 4;

/// `Tri4::prim` of a padding lane (never a valid index: builds have fewer than
/// 2^31 − 1 triangles). Padding lanes hold the all-zero triangle, which the
/// watertight test always rejects (its three edge functions are exactly 0).
pub(crate) const PAD_PRIM: u32 = 0x7FFF_FFFF;

/// Four triangles of one leaf in SoA form: `p[vertex][axis][lane]`. A leaf is
/// a run of blocks; lane 0 of the leaf's last block has [`LAST_IN_LEAF`] set.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct Tri4 {
    pub p: [[[f32; BLOCK]; 3]; 3],
    /// Original triangle indices ([`PAD_PRIM`] for padding); bit 31 of lane 0
    /// marks the last block of a leaf.
    pub prim: [u32; BLOCK],
}

impl Tri4 {
    pub(crate) const EMPTY: Tri4 = Tri4 {
        p: [[[0.0; BLOCK]; 3]; 3],
        prim: [PAD_PRIM; BLOCK],
    };

    /// Triangle of one lane.
    #[inline(always)]
    pub(crate) fn lane(&self, k: usize) -> [[f32; 3]; 3] {
        let v = |i: usize| [self.p[i][0][k], self.p[i][1][k], self.p[i][2][k]];
        [v(0), v(1), v(2)]
    }

    #[inline(always)]
    pub(crate) fn prim(&self, k: usize) -> u32 {
        self.prim[k] & !LAST_IN_LEAF
    }

    #[inline(always)]
    pub(crate) fn is_last(&self) -> bool {
        self.prim[0] & LAST_IN_LEAF != 0
    }
}

/// The watertight test on the four lanes of a block against the same
/// `t_max`: the lane with the smallest `t` (the lowest such lane on a tie) as
/// `(lane, t, b1, b2)`. Per lane, the result is bit-identical to
/// [`intersect_wt`]. `SIMD` selects the SSE2 form on x86-64 (false: one
/// lane at a time, kept for tests and other targets); the SSE2 form reads the
/// axis permutation from the ray at run time, so `KZ` must equal `r.kz` only
/// for the lane-at-a-time form (the traversal passes [`RAY_AXES`] on x86-64).
/// `AVX` (only in code compiled with AVX enabled, i.e. inlined into the AVX2
/// traversal) computes the f64 edge functions four lanes at a time.
#[inline(always)]
pub(crate) fn intersect4<const KZ: usize, const SIMD: bool, const AVX: bool>(
    r: &PreparedRay,
    blk: &Tri4,
    t_max: f32,
) -> Option<(usize, f32, f32, f32)> {
    #[cfg(target_arch = "x86_64")]
    if SIMD {
        return intersect4_sse::<AVX>(r, blk, t_max);
    }
    debug_assert_eq!(KZ, usize::from(r.kz), "lane test needs the ray's axis");
    let mut best: Option<(usize, f32, f32, f32)> = None;
    for k in 0..BLOCK {
        if let Some((t, b1, b2)) = intersect_wt::<KZ>(r, &blk.lane(k), t_max)
            && best.is_none_or(|b| t < b.1)
        {
            best = Some((k, t, b1, b2));
        }
    }
    best
}

/// [`intersect4`] with SSE2 intrinsics (baseline on x86-64, so this inlines into
/// every traversal copy; in the AVX2 copy it is VEX-encoded): the f32 steps four
/// lanes wide, the edge functions' exact products and single-rounded
/// differences in f64 two lanes at a time, the same operations in the same
/// order as [`intersect_wt`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::similar_names, reason = "the names follow intersect_wt")]
fn intersect4_sse<const AVX: bool>(
    r: &PreparedRay,
    blk: &Tri4,
    t_max: f32,
) -> Option<(usize, f32, f32, f32)> {
    use std::arch::x86_64::{
        __m128, __m128d, _mm_add_ps, _mm_and_ps, _mm_andnot_ps, _mm_cmpeq_ps, _mm_cmpge_ps,
        _mm_cmpgt_ps, _mm_cmple_ps, _mm_cmplt_ps, _mm_cmpneq_ps, _mm_cvtpd_ps, _mm_cvtps_pd,
        _mm_div_ps, _mm_load_ps, _mm_max_ps, _mm_movehl_ps, _mm_movelh_ps, _mm_movemask_ps,
        _mm_mul_pd, _mm_mul_ps, _mm_or_ps, _mm_set1_ps, _mm_setzero_ps, _mm_storeu_ps, _mm_sub_pd,
        _mm_sub_ps,
    };
    // SAFETY: SSE and SSE2 are part of the x86-64 baseline, so every intrinsic
    // below is available; the loads and stores are in bounds and aligned as
    // noted at each.
    unsafe {
        let [kx, ky, kz] = r.perm.map(usize::from);
        // Row `(v, a)` of `blk.p` is 4 f32 at a 16-byte aligned offset of a
        // 32-byte aligned block, as `_mm_load_ps` requires; `v < 3` here and
        // the axes in `perm` are < 3 (`PreparedRay::new`), so it is in bounds.
        let rows = blk.p.as_ptr().cast::<f32>();
        let ld = |v: usize, a: usize| -> __m128 { _mm_load_ps(rows.add((3 * v + a) * BLOCK)) };
        let [ox, oy, oz] = r.org_perm.map(|c| _mm_set1_ps(c));
        let (sx, sy, sz) = (_mm_set1_ps(r.sx), _mm_set1_ps(r.sy), _mm_set1_ps(r.sz));
        let az = _mm_sub_ps(ld(0, kz), oz);
        let bz = _mm_sub_ps(ld(1, kz), oz);
        let cz = _mm_sub_ps(ld(2, kz), oz);
        let ax = _mm_add_ps(_mm_sub_ps(ld(0, kx), ox), _mm_mul_ps(sx, az));
        let ay = _mm_add_ps(_mm_sub_ps(ld(0, ky), oy), _mm_mul_ps(sy, az));
        let bx = _mm_add_ps(_mm_sub_ps(ld(1, kx), ox), _mm_mul_ps(sx, bz));
        let by = _mm_add_ps(_mm_sub_ps(ld(1, ky), oy), _mm_mul_ps(sy, bz));
        let cx = _mm_add_ps(_mm_sub_ps(ld(2, kx), ox), _mm_mul_ps(sx, cz));
        let cy = _mm_add_ps(_mm_sub_ps(ld(2, ky), oy), _mm_mul_ps(sy, cz));
        // Edge function `p*q - u*v` per lane: exact f64 products, one rounding.
        let lo = |x: __m128| _mm_cvtps_pd(x);
        let hi = |x: __m128| _mm_cvtps_pd(_mm_movehl_ps(x, x));
        let edge = |p: __m128, q: __m128, u: __m128, v: __m128| -> __m128 {
            let f = |p: __m128d, q: __m128d, u: __m128d, v: __m128d| {
                _mm_cvtpd_ps(_mm_sub_pd(_mm_mul_pd(p, q), _mm_mul_pd(u, v)))
            };
            let l = f(lo(p), lo(q), lo(u), lo(v));
            let h = f(hi(p), hi(q), hi(u), hi(v));
            _mm_movelh_ps(l, h)
        };
        let (e0, e1, e2) = if AVX {
            // SAFETY: `AVX` is true only where the caller runs with AVX (the
            // AVX2 traversal copy, chosen after run-time detection).
            edges_avx(ax, ay, bx, by, cx, cy)
        } else {
            (
                edge(bx, cy, by, cx),
                edge(cx, ay, cy, ax),
                edge(ax, by, ay, bx),
            )
        };
        let zero = _mm_setzero_ps();
        let all_pos = _mm_and_ps(
            _mm_and_ps(_mm_cmpge_ps(e0, zero), _mm_cmpge_ps(e1, zero)),
            _mm_cmpge_ps(e2, zero),
        );
        let all_neg = _mm_and_ps(
            _mm_and_ps(_mm_cmple_ps(e0, zero), _mm_cmple_ps(e1, zero)),
            _mm_cmple_ps(e2, zero),
        );
        let det = _mm_add_ps(_mm_add_ps(e0, e1), e2);
        // `cmpneq` is true for NaN, like Rust's `!=`.
        let mut ok = _mm_and_ps(_mm_or_ps(all_pos, all_neg), _mm_cmpneq_ps(det, zero));
        if _mm_movemask_ps(ok) == 0 {
            return None;
        }
        let azs = _mm_mul_ps(az, sz);
        let bzs = _mm_mul_ps(bz, sz);
        let czs = _mm_mul_ps(cz, sz);
        let ts = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(e0, azs), _mm_mul_ps(e1, bzs)),
            _mm_mul_ps(e2, czs),
        );
        let tmd = _mm_mul_ps(_mm_set1_ps(t_max), det);
        let r_pos = _mm_and_ps(_mm_cmpgt_ps(ts, zero), _mm_cmple_ps(ts, tmd));
        let r_neg = _mm_and_ps(_mm_cmplt_ps(ts, zero), _mm_cmpge_ps(ts, tmd));
        let dpos = _mm_cmpgt_ps(det, zero);
        ok = _mm_and_ps(
            ok,
            _mm_or_ps(_mm_and_ps(dpos, r_pos), _mm_andnot_ps(dpos, r_neg)),
        );
        if _mm_movemask_ps(ok) == 0 {
            return None;
        }
        let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
        let t = _mm_mul_ps(ts, inv_det);
        let sign = _mm_set1_ps(-0.0);
        let abs = |x: __m128| _mm_andnot_ps(sign, x);
        // Operand order of max as in f32::max on non-NaN values (all finite here).
        let max_z = _mm_max_ps(_mm_max_ps(abs(azs), abs(bzs)), abs(czs));
        let max_x = _mm_max_ps(_mm_max_ps(abs(ax), abs(bx)), abs(cx));
        let max_y = _mm_max_ps(_mm_max_ps(abs(ay), abs(by)), abs(cy));
        let max_e = _mm_max_ps(_mm_max_ps(abs(e0), abs(e1)), abs(e2));
        let g = |n: i32| _mm_set1_ps(gamma(n));
        let dz = _mm_mul_ps(g(3), max_z);
        let dx = _mm_mul_ps(g(5), _mm_add_ps(max_x, max_z));
        let dy = _mm_mul_ps(g(5), _mm_add_ps(max_y, max_z));
        let de = _mm_mul_ps(
            _mm_set1_ps(2.0),
            _mm_add_ps(
                _mm_add_ps(
                    _mm_mul_ps(_mm_mul_ps(g(2), max_x), max_y),
                    _mm_mul_ps(dy, max_x),
                ),
                _mm_mul_ps(dx, max_y),
            ),
        );
        let dt = _mm_mul_ps(
            _mm_mul_ps(
                _mm_set1_ps(3.0),
                _mm_add_ps(
                    _mm_add_ps(
                        _mm_mul_ps(_mm_mul_ps(g(3), max_e), max_z),
                        _mm_mul_ps(de, max_z),
                    ),
                    _mm_mul_ps(dz, max_e),
                ),
            ),
            abs(inv_det),
        );
        ok = _mm_and_ps(ok, _mm_cmpgt_ps(t, dt));
        let m = _mm_movemask_ps(ok) as u32;
        if m == 0 {
            return None;
        }
        // Smallest t among the accepted lanes (lowest lane on a tie).
        let inf = _mm_set1_ps(f32::INFINITY);
        let tm = _mm_or_ps(_mm_and_ps(ok, t), _mm_andnot_ps(ok, inf));
        let mut tv = [0.0f32; BLOCK];
        // `tv`, `e1v`, ... hold 4 f32; `storeu` tolerates any alignment.
        _mm_storeu_ps(tv.as_mut_ptr(), tm);
        let tmin = tv[0].min(tv[1]).min(tv[2].min(tv[3]));
        let k = (_mm_movemask_ps(_mm_cmpeq_ps(tm, _mm_set1_ps(tmin))) as u32 & m).trailing_zeros()
            as usize;
        let (mut e1v, mut e2v, mut idv) = ([0.0f32; BLOCK], [0.0f32; BLOCK], [0.0f32; BLOCK]);
        _mm_storeu_ps(e1v.as_mut_ptr(), e1);
        _mm_storeu_ps(e2v.as_mut_ptr(), e2);
        _mm_storeu_ps(idv.as_mut_ptr(), inv_det);
        Some((k, tv[k], e1v[k] * idv[k], e2v[k] * idv[k]))
    }
}

/// The three edge functions of [`intersect4_sse`] with the f64 steps four
/// lanes wide: the same exact products and single-rounded differences, then
/// the same f64 -> f32 conversion, so bit-identical to the SSE2 form.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn edges_avx(
    ax: std::arch::x86_64::__m128,
    ay: std::arch::x86_64::__m128,
    bx: std::arch::x86_64::__m128,
    by: std::arch::x86_64::__m128,
    cx: std::arch::x86_64::__m128,
    cy: std::arch::x86_64::__m128,
) -> (
    std::arch::x86_64::__m128,
    std::arch::x86_64::__m128,
    std::arch::x86_64::__m128,
) {
    use std::arch::x86_64::{_mm256_cvtpd_ps, _mm256_cvtps_pd, _mm256_mul_pd, _mm256_sub_pd};
    let (ax, ay) = (_mm256_cvtps_pd(ax), _mm256_cvtps_pd(ay));
    let (bx, by) = (_mm256_cvtps_pd(bx), _mm256_cvtps_pd(by));
    let (cx, cy) = (_mm256_cvtps_pd(cx), _mm256_cvtps_pd(cy));
    let e0 = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_mul_pd(bx, cy), _mm256_mul_pd(by, cx)));
    let e1 = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_mul_pd(cx, ay), _mm256_mul_pd(cy, ax)));
    let e2 = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_mul_pd(ax, by), _mm256_mul_pd(ay, bx)));
    (e0, e1, e2)
}

/// The watertight test for a ray whose dominant axis is `KZ`. Returns
/// `(t, b1, b2)` for a hit with `0 < t <= t_max` (t above its error bound).
///
/// Precondition (checked at build): the triangle is not degenerate, i.e.
/// `|(p2-p0)×(p1-p0)|² > 0` and all coordinates are finite and below 1.844e18.
#[inline(always)]
#[allow(
    clippy::neg_cmp_op_on_partial_ord,
    reason = "`!(x > y)` is the NaN-safe form: it rejects NaN (robustness.md case 14)"
)]
pub(crate) fn intersect_wt<const KZ: usize>(
    r: &PreparedRay,
    tri: &[[f32; 3]; 3],
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let kx = (KZ + 1) % 3;
    let ky = (kx + 1) % 3;
    let o = [r.org.x, r.org.y, r.org.z];
    // Translate to the ray origin, permute so the dominant axis is z, shear.
    let a = &tri[0];
    let b = &tri[1];
    let c = &tri[2];
    let az = a[KZ] - o[KZ];
    let bz = b[KZ] - o[KZ];
    let cz = c[KZ] - o[KZ];
    let ax = (a[kx] - o[kx]) + r.sx * az;
    let ay = (a[ky] - o[ky]) + r.sy * az;
    let bx = (b[kx] - o[kx]) + r.sx * bz;
    let by = (b[ky] - o[ky]) + r.sy * bz;
    let cx = (c[kx] - o[kx]) + r.sx * cz;
    let cy = (c[ky] - o[ky]) + r.sy * cz;
    // Edge functions: exact products in f64, one rounding for the difference.
    let e0 = (bx as f64 * cy as f64 - by as f64 * cx as f64) as f32;
    let e1 = (cx as f64 * ay as f64 - cy as f64 * ax as f64) as f32;
    let e2 = (ax as f64 * by as f64 - ay as f64 * bx as f64) as f32;
    // Positive forms, so NaN rejects.
    let all_pos = e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0;
    let all_neg = e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0;
    if !(all_pos || all_neg) {
        return None;
    }
    let det = e0 + e1 + e2;
    if !(det != 0.0) {
        return None;
    }
    let az = az * r.sz;
    let bz = bz * r.sz;
    let cz = cz * r.sz;
    let ts = e0 * az + e1 * bz + e2 * cz;
    let in_range = if det > 0.0 {
        ts > 0.0 && ts <= t_max * det
    } else {
        ts < 0.0 && ts >= t_max * det
    };
    if !in_range {
        return None;
    }
    let inv_det = 1.0 / det;
    let t = ts * inv_det;
    // Conservative "in front of the origin" (pbrt-v4).
    let max_z = az.abs().max(bz.abs()).max(cz.abs());
    let max_x = ax.abs().max(bx.abs()).max(cx.abs());
    let max_y = ay.abs().max(by.abs()).max(cy.abs());
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let dz = gamma(3) * max_z;
    let dx = gamma(5) * (max_x + max_z);
    let dy = gamma(5) * (max_y + max_z);
    let de = 2.0 * (gamma(2) * max_x * max_y + dy * max_x + dx * max_y);
    let dt = 3.0 * (gamma(3) * max_e * max_z + de * max_z + dz * max_e) * inv_det.abs();
    if !(t > dt) {
        return None;
    }
    Some((t, e1 * inv_det, e2 * inv_det))
}

/// True when the triangle can be hit: finite coordinates below Embree's
/// `FLT_LARGE` (1.844e18, so products of coordinate differences stay finite)
/// and a non-zero area (robustness.md B.8 / case 31).
#[inline]
#[must_use]
pub fn triangle_is_valid(p0: Vec3, p1: Vec3, p2: Vec3) -> bool {
    const FLT_LARGE: f32 = 1.844e18;
    let ok = |p: Vec3| p.abs().cmplt(Vec3::splat(FLT_LARGE)).all(); // false for NaN
    if !(ok(p0) && ok(p1) && ok(p2)) {
        return false;
    }
    // Area test in f64 so tiny but real triangles are not flushed to zero.
    let e1 = (p1 - p0).as_dvec3();
    let e2 = (p2 - p0).as_dvec3();
    e2.cross(e1).length_squared() > 0.0
}

/// Intersects one triangle (watertight, NaN-safe): `(t, b1, b2)` with
/// `0 < t <= t_max`, where `b1`, `b2` are the barycentrics of `p1` and `p2`.
/// Invalid rays and triangles (see [`triangle_is_valid`]) never hit.
#[must_use]
pub fn intersect_triangle(
    ray: &Ray,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    if !ray.is_valid(t_max) || !triangle_is_valid(p0, p1, p2) {
        return None;
    }
    let r = PreparedRay::new(ray);
    let tri = [p0.to_array(), p1.to_array(), p2.to_array()];
    match r.kz {
        0 => intersect_wt::<0>(&r, &tri, t_max),
        1 => intersect_wt::<1>(&r, &tri, t_max),
        _ => intersect_wt::<2>(&r, &tri, t_max),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(target_arch = "x86_64")]
    use raystage_core::simd::Isa;

    /// The SIMD block test agrees bit for bit with the lane-by-lane test,
    /// including shared edges and vertices (small integer grids make many
    /// edge functions exactly 0) and padding lanes.
    #[test]
    fn block_test_matches_lane_test() {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = move |k: u64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % k) as f32
        };
        let mut hits = 0;
        for it in 0..200_000 {
            let mut blk = Tri4::EMPTY;
            let lanes = 1 + it % BLOCK;
            for k in 0..lanes {
                for v in 0..3 {
                    for a in 0..3 {
                        blk.p[v][a][k] = rnd(5) - 2.0;
                    }
                }
                blk.prim[k] = k as u32;
            }
            let o = Vec3::new(rnd(9) - 4.0, rnd(9) - 4.0, rnd(9) - 4.0) * 0.5;
            let d = Vec3::new(rnd(9) - 4.0, rnd(9) - 4.0, rnd(9) - 4.0);
            let ray = Ray::new(o, d);
            if !ray.is_valid(1e30) {
                continue;
            }
            let r = PreparedRay::new(&ray);
            let t_max = if it % 3 == 0 { 1.0 } else { f32::INFINITY };
            let (a, b) = match r.kz {
                0 => (
                    intersect4::<0, true, false>(&r, &blk, t_max),
                    intersect4::<0, false, false>(&r, &blk, t_max),
                ),
                1 => (
                    intersect4::<1, true, false>(&r, &blk, t_max),
                    intersect4::<1, false, false>(&r, &blk, t_max),
                ),
                _ => (
                    intersect4::<2, true, false>(&r, &blk, t_max),
                    intersect4::<2, false, false>(&r, &blk, t_max),
                ),
            };
            let bits = |h: Option<(usize, f32, f32, f32)>| {
                h.map(|(k, t, b1, b2)| (k, t.to_bits(), b1.to_bits(), b2.to_bits()))
            };
            assert_eq!(bits(a), bits(b), "iteration {it}");
            #[cfg(target_arch = "x86_64")]
            if Isa::supported() >= Isa::Avx2 {
                // SAFETY: the CPU has AVX2 (`Isa::supported`).
                let c = unsafe { block_test_avx2(&r, &blk, t_max) };
                assert_eq!(bits(c), bits(b), "iteration {it} (AVX)");
            }
            #[cfg(target_arch = "x86_64")]
            if Isa::supported() == Isa::Avx512 {
                // SAFETY: the CPU has AVX-512 F/VL/BW/DQ, which imply AVX2 (`Isa::supported`).
                let c = unsafe { block_test_avx512(&r, &blk, t_max) };
                assert_eq!(bits(c), bits(b), "iteration {it} (AVX-512)");
            }
            assert!(a.is_none_or(|h| h.0 < lanes), "padding lane hit");
            hits += usize::from(a.is_some());
        }
        assert!(hits > 10_000, "{hits}");
    }

    /// The block test as compiled into the AVX-512 traversal.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl,avx512bw,avx512dq")]
    fn block_test_avx512(
        r: &PreparedRay,
        blk: &Tri4,
        t_max: f32,
    ) -> Option<(usize, f32, f32, f32)> {
        intersect4::<RAY_AXES, true, true>(r, blk, t_max)
    }

    /// The block test as compiled into the AVX2 traversal.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn block_test_avx2(r: &PreparedRay, blk: &Tri4, t_max: f32) -> Option<(usize, f32, f32, f32)> {
        match r.kz {
            0 => intersect4::<0, true, true>(r, blk, t_max),
            1 => intersect4::<1, true, true>(r, blk, t_max),
            _ => intersect4::<2, true, true>(r, blk, t_max),
        }
    }
}
