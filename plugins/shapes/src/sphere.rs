//! Spheres: robust intersection (Haines et al., RTG ch. 7) and re-projected hit points with
//! error bounds (pbrt-v4).

use raystage_core::float::gamma;
use raystage_core::validate::{InField, Invalid, check_point, check_positive};
use raystage_core::{
    Aabb, BundleHits, DVec2, DVec3, DirBox, LANES, LaneHits, LaneMask, Ray, RayBundle, RayPacket,
    Shape, ShapeHit, SurfaceHit, SurfaceLanes, UvKind, Validate,
};
use raystage_engine::tables::gather_shapes;
use raystage_engine::{
    BOUNDED_SHAPE, EngineBuilder, Need, Phase, Plugin, Stage, StageContext, StageError,
};
use serde::{Deserialize, Serialize};

/// Sphere component. Normals point outward, also seen from inside.
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Centre.
    pub center: DVec3,
    /// Radius, > 0.
    pub radius: f64,
}

impl Validate for Sphere {
    fn validate(&self) -> Result<(), Invalid> {
        check_point("sphere center", self.center).in_field("center")?;
        check_positive("sphere radius", self.radius).in_field("radius")
    }
}

impl Sphere {
    /// The two roots of the ray's quadratic, ascending, without cancellation, and the square
    /// of the distance from 0 below which a root may be the ray's own starting surface.
    #[inline(always)]
    fn roots(&self, ray: &Ray) -> Option<(f64, f64, f64)> {
        let f = ray.origin - self.center;
        let d = ray.dir;
        let b2 = f.dot(d);
        let r = self.radius;
        let ff = f.length_squared();
        // Outside (c > 0) and moving away (b2 > 0): both roots are negative. Most shadow and
        // secondary rays end here, before any division or square root.
        if ff > r * r && b2 > 0.0 {
            return None;
        }
        let a = d.length_squared();
        let inv_a = 1.0 / a;
        // Part of f perpendicular to the ray: the discriminant without b^2 - ac cancellation.
        let fd = f - (b2 * inv_a) * d;
        let disc = a * (r * r - fd.length_squared());
        if !(disc >= 0.0) {
            return None; // also NaN
        }
        let c = ff - r * r;
        let s = disc.sqrt();
        let q = if b2 >= 0.0 { -s - b2 } else { s - b2 };
        let (t0, t1) = if q == 0.0 {
            (0.0, 0.0)
        } else {
            (c / q, q * inv_a)
        };
        // Roots closer to 0 than t_err = gamma(8) (|f| + r) / |d| could be the surface the ray
        // starts on: the origin's distance to the surface is known only to within the
        // rounding of |f| and r. Squared, with (|f| + r)^2 <= 2 (|f|^2 + r^2): no square roots.
        let t_err2 = 2.0 * gamma(8) * gamma(8) * (ff + r * r) * inv_a;
        Some((t0.min(t1), t0.max(t1), t_err2))
    }
}

impl Sphere {
    /// Whether no ray of a bundle can hit. The segments `origin + t d`, `0 < t < t_max` (to
    /// light points: `t_max <= 1`; camera rays: infinite), have `|d - c| <= r_box` (`c` the centre of
    /// the directions' box, `r_box` its half-diagonal), so the point at `t` lies within
    /// `t r_box` of `origin + t c`: inside a cone from the origin. The sphere is missed if
    /// `g(t) = |w - t c| - t r_box > radius` for every `t` in `[0, max(1, t_max)]` (`w` its centre from
    /// the origin); `g` is convex, and its minimum is at an end or where `g' = 0`, which is
    /// `t* = s0 + r_box h / (k |c|)` with value `h k / |c| - s0 r_box` (`s0 c` the foot of `w`
    /// on the axis, `h` the distance to it, `k = sqrt(|c|^2 - r_box^2)`). Wide cones
    /// (`|c| <= 2 r_box`) use the capsule around the axis segment instead (finite `t_max`). Culling needs
    /// a margin of 1e-9 of the magnitudes involved (the per-ray test's roundings are about
    /// 1e-16 of them). Non-finite input gives NaN, which never culls. One light's bundle from
    /// a point not next to a sphere is rejected by this alone; so is one leaving the sphere.
    #[inline(always)]
    fn bundle_misses(&self, b: &RayBundle, t_max: f64) -> bool {
        b.is_empty() || self.cone_misses(b.origin, &b.dir_box(), t_max)
    }

    /// [`Sphere::bundle_misses`] for any rays from `origin` with directions in `bx`.
    #[inline(always)]
    fn cone_misses(&self, origin: DVec3, bx: &DirBox, t_max: f64) -> bool {
        // The cone is followed to t = 1 at least (conservative for shorter segments), so
        // shadow rays of any t_max <= 1 share one test; camera rays follow it to infinity.
        let t_end = if t_max <= 1.0 { 1.0 } else { t_max };
        if t_end.is_nan() {
            return false;
        }
        let (c, r_box) = (bx.centre, bx.radius);
        let w = self.center - origin;
        let cc = c.length_squared();
        let rr = r_box * r_box;
        let scale = origin.abs().max_element()
            + self.center.abs().max_element()
            + c.abs().max_element()
            + self.radius
            + r_box;
        // The clearance g must exceed this. Every test compares squares of non-negative
        // sides (no square roots, one division).
        let reach = self.radius + 1e-9 * scale;
        let far = |g_base2: f64, extra: f64| g_base2 > (reach + extra) * (reach + extra);
        let culled = if cc > 4.0 * rr {
            let inv_cc = 1.0 / cc;
            let s0 = w.dot(c) * inv_cc;
            let h2 = (w - c * s0).length_squared();
            let kk = cc - rr;
            // t* <= 0 and t* >= t_end, from t* = s0 + r_box h / (k |c|).
            let before = s0 <= 0.0 && rr * h2 <= s0 * s0 * kk * cc;
            let beyond = t_end.is_finite()
                && (t_end - s0 <= 0.0 || rr * h2 >= (t_end - s0) * (t_end - s0) * kk * cc);
            if before {
                far(w.length_squared(), 0.0)
            } else if beyond {
                far((w - c * t_end).length_squared(), r_box * t_end)
            } else {
                // h k / |c| - s0 r_box > reach, squared when the right side is positive.
                let q = reach + s0 * r_box;
                q < 0.0 || h2 * kk > q * q * cc
            }
        } else if t_end.is_finite() {
            // Wide cones: the capsule of radius t_end r_box around [0, t_end c].
            let s = if cc > 0.0 {
                (w.dot(c) / cc).clamp(0.0, t_end)
            } else {
                0.0
            };
            far((w - c * s).length_squared(), r_box * t_end)
        } else {
            false
        };
        if culled {
            return true;
        }
        // Leaving the sphere from outside (shadow rays from a point on it): the per-ray test
        // rejects a ray when `|f|^2 > r^2` and `f . d > 0` (`f = -w`, computed alike), and
        // every `f . d` is at least `f . c - |f| r_box`, kept clear of its rounding (about
        // 3e-16 |f| |d|) by a margin of 1e-9 |f| (|c|_1 + r_box): squared, as above.
        let f = origin - self.center;
        let ff = f.length_squared();
        let fc = f.dot(c);
        let need = r_box + 1e-9 * (c.abs().element_sum() + r_box);
        ff > self.radius * self.radius && fc > 0.0 && fc * fc > ff * need * need
    }
}

impl Shape for Sphere {
    const PACKET_LANES: bool = true;

    #[inline(always)]
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        let (t0, t1, t_err2) = self.roots(ray)?;
        let t = if t0 > 0.0 && t0 * t0 > t_err2 { t0 } else { t1 };
        if t > 0.0 && t * t > t_err2 && t < t_max {
            Some(ShapeHit {
                t,
                param: DVec2::ZERO,
                sub: 0,
            })
        } else {
            None
        }
    }

    /// The same arithmetic as [`Sphere::intersect`], ray by ray, with the origin's terms
    /// computed once and no early exits, so the loop runs in SIMD lanes (4- or 8-wide in the
    /// copies chosen at run time; the same IEEE operations either way, so the same answers).
    fn occluded_bundle(&self, bundle: &RayBundle, t_max: f64, done: &mut LaneMask) {
        occluded_bundle_simd(self, bundle, t_max, done);
    }

    /// [`Sphere::intersect`]'s operations lane by lane with each lane's origin terms, after a
    /// whole-packet cull (the capsule around the packet's segments).
    fn occluded_packet(&self, packet: &RayPacket, t_max: f64, done: &mut LaneMask) {
        occluded_packet_simd(self, packet, t_max, done);
    }

    /// [`Sphere::intersect`]'s operations lane by lane (as for `occluded_bundle`), after the
    /// bundle cull, which follows camera rays' cone to infinity.
    fn intersect_bundle(&self, bundle: &RayBundle, t_max: f64, out: &mut LaneHits) {
        intersect_bundle_simd(self, bundle, t_max, out);
    }

    /// [`Sphere::intersect`]'s operations lane by lane with each lane's origin terms (none
    /// when every ray starts outside and moves away: reflections off the sphere itself).
    fn intersect_packet(&self, packet: &RayPacket, t_max: f64, out: &mut LaneHits) {
        intersect_packet_simd(self, packet, t_max, out);
    }

    fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let mut s = self.surface_geometry(ray, hit);
        s.uv = spherical_uv(s.n);
        s.uv_kind = UvKind::Spherical;
        s
    }

    fn surface_geometry(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let mut pl = ray.at(hit.t) - self.center;
        // Re-project onto the sphere: the error is then a few ulps of |p|, not of |t d|.
        pl *= self.radius / pl.length();
        let p = self.center + pl;
        let p_error = gamma(5) * pl.abs() + gamma(2) * (self.center.abs() + pl.abs());
        let n = pl / self.radius;
        SurfaceHit {
            p,
            p_error,
            n,
            shading_n: n,
            // No texture reads them: skip the atan2 and asin.
            uv: DVec2::ZERO,
            uv_kind: UvKind::None,
        }
    }

    /// [`Sphere::surface_geometry`]'s operations on every lane in SIMD, then the angles of
    /// the lanes whose texture reads them ([`spherical_uv`]).
    fn surface_lanes(
        &self,
        packet: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        uv: &LaneMask,
        out: &mut SurfaceLanes,
    ) {
        sphere_surface_simd(self, packet, hits, lanes, out);
        for l in 0..LANES {
            if lanes[l] && uv[l] {
                let n = DVec3::new(out.n[0][l], out.n[1][l], out.n[2][l]);
                let a = spherical_uv(n);
                (out.uv[0][l], out.uv[1][l]) = (a.x, a.y);
                out.uv_kind[l] = UvKind::Spherical;
            }
        }
    }

    /// The packet cull's capsule test (the one `occluded_packet` runs) for a whole group of segments.
    fn misses_segments(&self, from: &DirBox, to: &DirBox) -> bool {
        self.capsule_misses(from, to)
    }

    /// The bundle cone test (the one `intersect_bundle` runs) for a whole cone of rays.
    fn misses_cone(&self, origin: DVec3, dirs: &DirBox, t_max: f64) -> bool {
        self.cone_misses(origin, dirs, t_max)
    }

    fn bounds(&self) -> Option<Aabb> {
        let r = DVec3::splat(self.radius);
        Some(Aabb::from_corners(self.center - r, self.center + r))
    }
}

raystage_core::simd_dispatch!(
    /// [`culled_bundle_lanes`] compiled for the widest SIMD the CPU has.
    fn occluded_bundle_simd(s: &Sphere, b: &RayBundle, t_max: f64, done: &mut LaneMask) => culled_bundle_lanes
);

/// [`Sphere::bundle_misses`], then [`occluded_bundle_lanes`] unless it culled.
#[inline(always)]
fn culled_bundle_lanes(s: &Sphere, b: &RayBundle, t_max: f64, done: &mut LaneMask) {
    if !s.bundle_misses(b, t_max) {
        occluded_bundle_lanes(s, b, t_max, done);
    }
}

/// The terms of [`Sphere::intersect`] that depend on the origin only.
struct OriginTerms {
    f: DVec3,
    r2: f64,
    /// Not outside the sphere: rays moving away may still hit.
    away_ok: bool,
    c: f64,
    k: f64,
}

impl OriginTerms {
    #[inline(always)]
    fn new(s: &Sphere, origin: DVec3) -> Self {
        let f = origin - s.center;
        let r = s.radius;
        let ff = f.length_squared();
        let r2 = r * r;
        Self {
            f,
            r2,
            away_ok: !(ff > r2),
            c: ff - r2,
            k: 2.0 * gamma(8) * gamma(8) * (ff + r2),
        }
    }

    /// [`Sphere::intersect`]'s operations in the same order, branch-free, for direction `d`:
    /// the root it would report and whether it passes every test but `t < t_max`.
    #[inline(always)]
    fn root(&self, d: DVec3) -> (f64, bool) {
        let f = self.f;
        let b2 = f.dot(d);
        let a = d.length_squared();
        let inv_a = 1.0 / a;
        let fd = f - (b2 * inv_a) * d;
        let disc = a * (self.r2 - fd.length_squared());
        let sq = disc.sqrt();
        let q = if b2 >= 0.0 { -sq - b2 } else { sq - b2 };
        let (t0, t1) = if q == 0.0 {
            (0.0, 0.0)
        } else {
            (self.c / q, q * inv_a)
        };
        let t_err2 = self.k * inv_a;
        let (lo, hi) = (t0.min(t1), t0.max(t1));
        let t = if lo > 0.0 && lo * lo > t_err2 { lo } else { hi };
        let ok = (self.away_ok || !(b2 > 0.0)) && disc >= 0.0 && t > 0.0 && t * t > t_err2;
        (t, ok)
    }
}

/// The bundle loop of [`Sphere::occluded_bundle`] over every lane (lanes past `len` compute
/// filler and are masked).
#[inline(always)]
fn occluded_bundle_lanes(s: &Sphere, b: &RayBundle, t_max: f64, done: &mut LaneMask) {
    let o = OriginTerms::new(s, b.origin);
    let len = b.len();
    for (i, done) in done.iter_mut().enumerate() {
        let (t, ok) = o.root(DVec3::new(b.x[i], b.y[i], b.z[i]));
        *done |= ok & (t < t_max) & (i < len);
    }
}

raystage_core::simd_dispatch!(
    /// [`intersect_bundle_lanes`] compiled for the widest SIMD the CPU has.
    fn intersect_bundle_simd(s: &Sphere, b: &RayBundle, t_max: f64, out: &mut LaneHits) => intersect_bundle_lanes
);

/// [`Sphere::intersect`] on every lane, after the bundle cull.
#[inline(always)]
fn intersect_bundle_lanes(s: &Sphere, b: &RayBundle, t_max: f64, out: &mut LaneHits) {
    if s.bundle_misses(b, t_max) {
        out.hit = [false; LANES];
        return;
    }
    let o = OriginTerms::new(s, b.origin);
    let len = b.len();
    // Plain arrays of scalars only (a `DVec2` store in the loop kept it from vectorising).
    for l in 0..LANES {
        let (t, ok) = o.root(DVec3::new(b.x[l], b.y[l], b.z[l]));
        out.hit[l] = ok & (t < t_max) & (l < len);
        out.t[l] = t;
    }
    out.param = [DVec2::ZERO; LANES];
    out.sub = [0; LANES];
}

impl Sphere {
    /// Whether no ray of a packet not yet `settled` can hit: every segment `o + t d`,
    /// `0 < t < t_max`, runs
    /// from the box of the origins (centre `a`, half-diagonal `r_a`) to the box of the points
    /// `o + t_end d` (`b`, `r_b`; `t_end = max(1, t_max)`, so shadow rays end at their light
    /// point), so its points `(1 - s) o + s e` lie within `(1 - s) r_a + s r_b <= max(r_a,
    /// r_b)` of `(1 - s) a + s b`: in the capsule of that radius around `[a, b]`. A sphere
    /// farther from that segment than its radius plus the capsule's, by a margin of 1e-9 of
    /// the magnitudes involved, is missed by every ray. Non-finite input never culls.
    #[inline(always)]
    fn packet_misses(&self, p: &RayPacket, t_max: f64, settled: &LaneMask) -> bool {
        if p.all(settled) {
            return true;
        }
        let t_end = if t_max <= 1.0 { 1.0 } else { t_max };
        if !t_end.is_finite() {
            return false;
        }
        let (a, b) = p.segment_boxes(t_end, settled);
        self.capsule_misses(&a, &b)
    }

    /// Whether no segment from a point of box `a` to a point of box `b` meets the sphere
    /// (the capsule test of [`Sphere::packet_misses`]).
    #[inline(always)]
    fn capsule_misses(&self, a: &DirBox, b: &DirBox) -> bool {
        let r_box = a.radius.max(b.radius);
        let axis = b.centre - a.centre;
        let w = self.center - a.centre;
        let aa = axis.length_squared();
        let s = if aa > 0.0 {
            (w.dot(axis) / aa).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dist2 = (w - axis * s).length_squared();
        let scale = a.centre.abs().max_element()
            + b.centre.abs().max_element()
            + self.center.abs().max_element()
            + self.radius
            + r_box;
        let reach = self.radius + r_box + 1e-9 * scale;
        dist2 > reach * reach
    }
}

raystage_core::simd_dispatch!(
    /// [`occluded_packet_lanes`] compiled for the widest SIMD the CPU has.
    fn occluded_packet_simd(s: &Sphere, p: &RayPacket, t_max: f64, done: &mut LaneMask) => occluded_packet_lanes
);

/// [`Sphere::intersect`]'s operations on every lane with its own origin terms, unless every
/// lane starts outside and moves away (which the per-ray test rejects first: the shadow
/// rays of the sphere's own lit side) or [`Sphere::packet_misses`] culls the other lanes.
/// The cheap per-lane test goes first: the capsule test's boxes cost more.
#[inline(always)]
fn occluded_packet_lanes(s: &Sphere, p: &RayPacket, t_max: f64, done: &mut LaneMask) {
    let len = p.len();
    let mut away = [false; LANES];
    for l in 0..LANES {
        let f = DVec3::new(p.ox[l], p.oy[l], p.oz[l]) - s.center;
        let d = DVec3::new(p.x[l], p.y[l], p.z[l]);
        away[l] =
            (f.length_squared() > s.radius * s.radius && f.dot(d) > 0.0) | (l >= len) | done[l];
    }
    if away.iter().all(|&a| a) || s.packet_misses(p, t_max, &away) {
        return;
    }
    for l in 0..LANES {
        let o = OriginTerms::new(s, DVec3::new(p.ox[l], p.oy[l], p.oz[l]));
        let (t, ok) = o.root(DVec3::new(p.x[l], p.y[l], p.z[l]));
        done[l] |= ok & (t < t_max) & (l < len);
    }
}

raystage_core::simd_dispatch!(
    /// [`intersect_packet_lanes`] compiled for the widest SIMD the CPU has.
    fn intersect_packet_simd(s: &Sphere, p: &RayPacket, t_max: f64, out: &mut LaneHits) => intersect_packet_lanes
);

/// [`Sphere::intersect`]'s operations on every lane with its own origin terms, after the
/// test that rejects a packet whose every ray starts outside and moves away.
#[inline(always)]
fn intersect_packet_lanes(s: &Sphere, p: &RayPacket, t_max: f64, out: &mut LaneHits) {
    let len = p.len();
    let mut away = [false; LANES];
    for l in 0..LANES {
        let f = DVec3::new(p.ox[l], p.oy[l], p.oz[l]) - s.center;
        let d = DVec3::new(p.x[l], p.y[l], p.z[l]);
        away[l] = (f.length_squared() > s.radius * s.radius && f.dot(d) > 0.0) | (l >= len);
    }
    if away.iter().all(|&a| a) {
        out.hit = [false; LANES];
        return;
    }
    for l in 0..LANES {
        let o = OriginTerms::new(s, DVec3::new(p.ox[l], p.oy[l], p.oz[l]));
        let (t, ok) = o.root(DVec3::new(p.x[l], p.y[l], p.z[l]));
        out.hit[l] = ok & (t < t_max) & (l < len);
        out.t[l] = t;
    }
    out.param = [DVec2::ZERO; LANES];
    out.sub = [0; LANES];
}

raystage_core::simd_dispatch!(
    /// [`sphere_surface_lanes`] compiled for the widest SIMD the CPU has.
    fn sphere_surface_simd(
        s: &Sphere,
        p: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        out: &mut SurfaceLanes,
    ) => sphere_surface_lanes
);

/// [`Sphere::surface_geometry`] lane by lane (written where `lanes` is set).
#[inline(always)]
fn sphere_surface_lanes(
    s: &Sphere,
    p: &RayPacket,
    hits: &BundleHits,
    lanes: &LaneMask,
    out: &mut SurfaceLanes,
) {
    for l in 0..LANES {
        let ray = Ray::new(
            DVec3::new(p.ox[l], p.oy[l], p.oz[l]),
            DVec3::new(p.x[l], p.y[l], p.z[l]),
        );
        let mut pl = ray.at(hits.t[l]) - s.center;
        pl *= s.radius / pl.length();
        let point = s.center + pl;
        let p_error = gamma(5) * pl.abs() + gamma(2) * (s.center.abs() + pl.abs());
        let n = pl / s.radius;
        let k = lanes[l];
        for i in 0..3 {
            out.p[i][l] = if k { point[i] } else { out.p[i][l] };
            out.p_error[i][l] = if k { p_error[i] } else { out.p_error[i][l] };
            out.n[i][l] = if k { n[i] } else { out.n[i][l] };
            out.shading_n[i][l] = if k { n[i] } else { out.shading_n[i][l] };
        }
        for i in 0..2 {
            out.uv[i][l] = if k { 0.0 } else { out.uv[i][l] };
        }
        out.uv_kind[l] = if k { UvKind::None } else { out.uv_kind[l] };
    }
}

/// Legacy sphere angles from the outward unit normal: `ax = atan2(n.y, n.x) / pi` in [0, 2),
/// `ay = asin(|n.z|) / pi + 0.5`, mirrored below the equator. Returned as `(ax / 2, ay)`.
#[must_use]
pub fn spherical_uv(n: DVec3) -> DVec2 {
    use std::f64::consts::PI;
    let mut ax = n.y.atan2(n.x) / PI;
    if ax < 0.0 {
        ax += 2.0;
    }
    let mut ay = n.z.abs().min(1.0).asin() / PI + 0.5;
    if n.z < 0.0 {
        ay = 1.0 - ay;
    }
    DVec2::new(ax / 2.0, ay)
}

/// Registers `Sphere` and the `gather-spheres` stage.
pub struct SpherePlugin;

impl Plugin for SpherePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Sphere>("Sphere", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-spheres", Phase::Extract, gather)
                .about("copy Sphere components into a flat sphere table")
                .needs(Need::entities::<Sphere>("Sphere"))
                .needs(Need::Resource("scene-tables"))
                .writes(&["shape-table:sphere"]),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    gather_shapes::<Sphere>(cx, "sphere")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use raystage_core::LANES;
    use raystage_core::float::offset_ray_origin;

    fn unit_dir(theta: f64, phi: f64) -> DVec3 {
        DVec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    }

    #[test]
    fn hits_from_outside_and_inside() {
        let s = Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        };
        let h = s
            .intersect(
                &Ray::new(DVec3::new(0.0, 0.0, -5.0), DVec3::Z),
                f64::INFINITY,
            )
            .unwrap();
        assert!((h.t - 4.0).abs() < 1e-12);
        let h = s
            .intersect(&Ray::new(DVec3::ZERO, DVec3::Z * 2.0), f64::INFINITY)
            .unwrap();
        assert!((h.t - 0.5).abs() < 1e-12, "t in units of the direction");
        let sh = s.surface(&Ray::new(DVec3::ZERO, DVec3::Z), &ShapeHit { t: 1.0, ..h });
        assert!(
            (sh.n - DVec3::Z).length() < 1e-12,
            "outward normal from inside"
        );
    }

    #[test]
    fn nan_and_zero_rays_miss() {
        let s = Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        };
        assert!(s.intersect(&Ray::new(DVec3::NAN, DVec3::Z), 1e9).is_none());
        assert!(
            s.intersect(&Ray::new(DVec3::new(0.0, 0.0, -5.0), DVec3::ZERO), 1e9)
                .is_none()
        );
    }

    #[test]
    fn huge_sphere_tangent_precision() {
        // A 1e5-radius ground sphere: a ray straight down from 1 unit above must hit at t = 1.
        let s = Sphere {
            center: DVec3::new(0.0, 0.0, -1e5),
            radius: 1e5,
        };
        let h = s
            .intersect(&Ray::new(DVec3::new(0.0, 0.0, 1.0), -DVec3::Z), 1e9)
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-9, "t = {}", h.t);
    }

    proptest! {
        #[test]
        fn aimed_rays_hit_and_spawned_rays_do_not_rehit(
            scale_exp in -3.0f64..5.0, cx in -1e3f64..1e3, cy in -1e3f64..1e3,
            theta in 0.01f64..3.13, phi in 0.0f64..std::f64::consts::TAU, theta2 in 0.01f64..3.13, phi2 in 0.0f64..std::f64::consts::TAU,
        ) {
            let r = 10f64.powf(scale_exp);
            let center = DVec3::new(cx, cy, 0.0) * r;
            let s = Sphere { center, radius: r };
            let target = center + unit_dir(theta, phi) * r;
            let origin = center + unit_dir(theta2, phi2) * r * 3.0;
            let ray = Ray::new(origin, target - origin);
            let h = s.intersect(&ray, f64::INFINITY);
            prop_assert!(h.is_some(), "aimed ray missed");
            let h = h.unwrap();
            let sh = s.surface(&ray, &h);
            // Reflected ray leaves outward: it must not hit the sphere again.
            let d = ray.dir;
            let refl = d - 2.0 * d.dot(sh.n) * sh.n;
            let o = offset_ray_origin(sh.p, sh.p_error, sh.n, refl);
            prop_assert!(s.intersect(&Ray::new(o, refl), f64::INFINITY).is_none(), "re-hit");
            // A ray going inward from the hit must hit the far side, not the near side again.
            let inward = -sh.n + unit_dir(theta, phi2) * 0.3;
            let o = offset_ray_origin(sh.p, sh.p_error, sh.n, inward);
            let h2 = s.intersect(&Ray::new(o, inward), f64::INFINITY);
            prop_assert!(h2.is_some_and(|h2| h2.t * inward.length() > r * 0.1), "self-hit inward");
        }
    }

    /// Light-sample bundles whose capsule passes the sphere at about its culling distance:
    /// culled or not, the bundle answers equal the per-ray answers, and both outcomes occur.
    #[test]
    fn bundle_culling_near_the_threshold_matches_per_ray() {
        let mut seed = 12345u64;
        let mut u = move || {
            seed = raystage_core::sampling::mix64(seed.wrapping_add(1));
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tally = [0usize; 3];
        for _ in 0..20000 {
            let s = Sphere {
                center: DVec3::new(u() * 10.0, u() * 10.0, u() * 10.0),
                radius: 0.1 + u() * 3.0,
            };
            let origin = DVec3::new(u() * 40.0 - 20.0, u() * 40.0 - 20.0, -5.0);
            // A light cube of half-size h whose axis segment passes the sphere at about
            // radius + cube radius.
            let h = u() * 1.0;
            let side = unit_dir(u() * 3.0 + 0.05, u() * std::f64::consts::TAU);
            let miss = s.radius + h * 3f64.sqrt() + (u() - 0.5) * 0.5;
            let through = s.center + side * miss;
            let light = origin + (through - origin) * (1.2 + u());
            check_light_bundle(&s, origin, &cube_dirs(&mut u, light, h, origin), &mut tally);
        }
        assert_both_outcomes(tally);
    }

    /// Light-sample bundles leaving a point on the sphere (its spawned shadow-ray origin on
    /// either side), toward cubes around the tangent plane: culled or not, the bundle answers
    /// equal the per-ray answers, and both outcomes occur.
    #[test]
    fn bundles_leaving_the_sphere_match_per_ray() {
        let mut seed = 777u64;
        let mut u = move || {
            seed = raystage_core::sampling::mix64(seed.wrapping_add(1));
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tally = [0usize; 3];
        for _ in 0..20000 {
            let r = 10f64.powf(u() * 4.0 - 2.0);
            let s = Sphere {
                center: DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 100.0 * r,
                radius: r,
            };
            let n = unit_dir(u() * 3.1 + 0.02, u() * std::f64::consts::TAU);
            let hit = Ray::new(s.center + n * 3.0 * r, -n);
            let Some(h) = s.intersect(&hit, f64::INFINITY) else {
                continue;
            };
            let sh = s.surface(&hit, &h);
            // A light above the tangent plane, grazing it, or below it.
            let t = unit_dir(u() * 3.1 + 0.02, u() * std::f64::consts::TAU);
            let tangent = (t - n * t.dot(n)).normalize();
            let elevation = (u() - 0.3) * 0.4;
            let dist = r * (2.0 + 20.0 * u());
            let light = sh.p + (tangent + n * elevation).normalize() * dist;
            let half = dist * 0.05 * u();
            let side = if u() < 0.8 { sh.n } else { -sh.n };
            let origin = offset_ray_origin(sh.p, sh.p_error, sh.n, side);
            let dirs = cube_dirs(&mut u, light, half, origin);
            check_light_bundle(&s, origin, &dirs, &mut tally);
        }
        assert_both_outcomes(tally);
    }

    /// Directions from `origin` to `LANES` random points of the cube of half-size `half`
    /// around `light`.
    fn cube_dirs(
        u: &mut impl FnMut() -> f64,
        light: DVec3,
        half: f64,
        origin: DVec3,
    ) -> Vec<DVec3> {
        (0..LANES)
            .map(|_| {
                light + DVec3::new(u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0) * half
                    - origin
            })
            .collect()
    }

    /// Culled and kept bundles and hit rays all occur often (the tests are not vacuous).
    fn assert_both_outcomes([culled, kept, hits]: [usize; 3]) {
        assert!(
            culled > 1000 && kept > 1000 && hits > 1000,
            "{culled} {kept} {hits}"
        );
    }

    /// One shadow-ray bundle (to light points) against the per-ray answers, as a bundle and
    /// as a packet; tallies `[culled, kept, rays hit]`.
    fn check_light_bundle(s: &Sphere, origin: DVec3, dirs: &[DVec3], tally: &mut [usize; 3]) {
        let t_max = 1.0 - 1.0 / f64::from(1u32 << 30);
        let b = RayBundle::from_dirs(origin, dirs);
        tally[usize::from(!s.bundle_misses(&b, t_max))] += 1;
        let mut done = [false; LANES];
        s.occluded_bundle(&b, t_max, &mut done);
        // The same rays as a packet (own origins: here all equal).
        let rays: Vec<Ray> = dirs.iter().map(|d| Ray::new(origin, *d)).collect();
        let mut packet_done = [false; LANES];
        s.occluded_packet(&RayPacket::from_rays(&rays), t_max, &mut packet_done);
        for (i, r) in rays.iter().enumerate() {
            let want = s.occluded(r, t_max);
            assert_eq!(done[i], want, "bundle lane {i}");
            assert_eq!(packet_done[i], want, "packet lane {i}");
            tally[2] += usize::from(want);
        }
    }

    proptest! {
        /// The bundle test gives exactly the per-ray answers, for origins outside, inside
        /// and on the sphere (a spawned shadow-ray origin), SIMD copy or not.
        #[test]
        fn occluded_bundle_matches_per_ray(
            scale_exp in -3.0f64..5.0, cx in -1e3f64..1e3,
            theta in 0.01f64..3.13, phi in 0.0f64..std::f64::consts::TAU,
            where_ in 0u8..3, dirs in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, 0.01f64..4.0), 1..=LANES),
            t_max in 0.1f64..10.0,
        ) {
            let r = 10f64.powf(scale_exp);
            let s = Sphere { center: DVec3::new(cx, 0.5 * cx, -cx), radius: r };
            let n = unit_dir(theta, phi);
            let origin = match where_ {
                0 => s.center + n * r * 3.0,
                1 => s.center + n * r * 0.3,
                _ => s.center + n * r,
            };
            // Scattered directions, or a light-sample bundle: points of a small cube
            // somewhere around the sphere (where culling decides).
            let aim = s.center + unit_dir(phi / 2.0 + 0.3, theta * 2.0) * r * (1.5 + 3.0 * t_max) - origin;
            let dirs: Vec<DVec3> = dirs
                .iter()
                .map(|&(x, y, z, l)| {
                    if where_ == 0 && l > 2.0 {
                        aim + DVec3::new(x, y, z) * r * 0.2
                    } else {
                        DVec3::new(x, y, z) * l * r
                    }
                })
                .collect();
            let t_max = if where_ == 0 && t_max > 5.0 { 1.0 - 1e-9 } else { t_max };
            let b = RayBundle::from_dirs(origin, &dirs);
            let mut done = [false; LANES];
            s.occluded_bundle(&b, t_max, &mut done);
            let mut lanes = [false; LANES];
            occluded_bundle_lanes(&s, &b, t_max, &mut lanes);
            for (i, d) in dirs.iter().enumerate() {
                let want = s.occluded(&Ray::new(origin, *d), t_max);
                prop_assert_eq!(done[i], want, "ray {}", i);
                prop_assert_eq!(lanes[i], want, "ray {} (portable copy)", i);
            }
            prop_assert!(done[dirs.len()..].iter().all(|&d| !d), "lanes past the bundle stay clear");
            // Closest hits lane by lane, for this segment and for unbounded rays.
            for t_max in [t_max, f64::INFINITY] {
                let mut hits = LaneHits::default();
                s.intersect_bundle(&b, t_max, &mut hits);
                for (i, d) in dirs.iter().enumerate() {
                    let want = s.intersect(&Ray::new(origin, *d), t_max);
                    prop_assert_eq!(hits.hit[i], want.is_some(), "ray {} hit", i);
                    if let Some(h) = want {
                        prop_assert_eq!(hits.t[i].to_bits(), h.t.to_bits(), "ray {} t", i);
                    }
                }
                prop_assert!(hits.hit[dirs.len()..].iter().all(|&h| !h));
            }
        }
    }
}
