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
    BOUNDED_SHAPE, EngineBuilder, Phase, Plugin, Stage, StageContext, StageError,
};
use raystage_engine::{RegisterComponents as _, Render, SceneTables, StageExt as _, With};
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

impl Plugin<Render> for SpherePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Sphere>("Sphere", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-spheres", Phase::Extract, gather)
                .about("copy Sphere components into a flat sphere table")
                .needs::<With<Sphere>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    gather_shapes::<Sphere>(cx, "sphere")
}

#[cfg(test)]
mod tests;
