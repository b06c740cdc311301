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

/// Marks the last triangle of a leaf in [`TriRecord::prim`].
pub(crate) const LAST_IN_LEAF: u32 = 1 << 31;

/// One triangle in leaf order: the three vertices and the original index.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub(crate) struct TriRecord {
    pub p: [[f32; 3]; 3],
    /// Original triangle index; bit 31 set on the last triangle of a leaf.
    pub prim: u32,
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
