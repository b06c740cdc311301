//! Infinite planes. They have no bounds, so they stay outside any BVH.

use raystage_core::float::gamma;
use raystage_core::validate::{InField, Invalid, check_point};
use raystage_core::{
    BundleHits, DVec2, DVec3, DirBox, LANES, LaneHits, LaneMask, Ray, RayBundle, RayPacket, Shape,
    ShapeHit, SurfaceHit, SurfaceLanes, UvKind, Validate,
};
use raystage_engine::{EngineBuilder, Phase, Plugin, Stage, StageContext, StageError};
use raystage_engine::{RegisterComponents as _, Render, SceneTables, StageExt as _, With};
use serde::{Deserialize, Serialize};

/// Infinite plane component: a point on it and its normal (normalised when used; the
/// normal's direction is the plane's "front" for the legacy model).
///
/// ```ron
/// { "Plane": (point: (0, 0, 0), normal: (0, 0, 1)) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plane {
    /// A point on the plane.
    pub point: DVec3,
    /// Normal, any non-zero length.
    pub normal: DVec3,
}

impl Validate for Plane {
    fn validate(&self) -> Result<(), Invalid> {
        check_point("plane point", self.point).in_field("point")?;
        check_point("plane normal", self.normal).in_field("normal")?;
        if self.normal.try_normalize().is_none() {
            return Err(Invalid::field("normal", "plane normal must be non-zero"));
        }
        Ok(())
    }
}

/// A plane prepared for intersection: unit normal and offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneShape {
    n: DVec3,
    point: DVec3,
    /// Tangent frame for planar texture coordinates (x and y for a z-up plane).
    t1: DVec3,
    t2: DVec3,
}

impl PlaneShape {
    /// From the component; `None` for a zero normal.
    #[must_use]
    pub fn try_new(p: &Plane) -> Option<Self> {
        Some(Self::through(p.point, p.normal.try_normalize()?))
    }

    /// The plane through `point` with unit normal `n` (polygons use it for their plane).
    #[must_use]
    pub fn through(point: DVec3, n: DVec3) -> Self {
        debug_assert!((n.length() - 1.0).abs() < 1e-9, "unit normal");
        // Planar mapping "in x and y": world x/y for horizontal planes, else the plane's frame.
        let (t1, t2) = if n.z.abs() > 0.999_999 {
            (DVec3::X, DVec3::Y)
        } else {
            let t1 = DVec3::Z.cross(n).normalize();
            (t1, n.cross(t1))
        };
        Self { n, point, t1, t2 }
    }

    /// Unit normal.
    #[must_use]
    pub fn normal(&self) -> DVec3 {
        self.n
    }
}

impl Shape for PlaneShape {
    const PACKET_LANES: bool = true;

    #[inline]
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        let denom = ray.dir.dot(self.n);
        let w = self.point - ray.origin;
        let num = w.dot(self.n);
        // t = num / denom > 0 needs equal signs (a zero or NaN num or denom gives a t that
        // fails below anyway), so rays leaving the plane (about half) stop here, before the
        // error bound and the division. Both tests only reject, so their order is free.
        if (num > 0.0) != (denom > 0.0) {
            return None;
        }
        // The origin's signed distance is known only to within this: closer means "on it".
        let num_err = gamma(4) * (self.point.abs() + ray.origin.abs()).dot(self.n.abs());
        if !(num.abs() > num_err) {
            return None;
        }
        let t = num / denom;
        if t > 0.0 && t < t_max {
            Some(ShapeHit {
                t,
                param: DVec2::ZERO,
                sub: 0,
            })
        } else {
            None
        }
    }

    /// [`PlaneShape::intersect`] per ray with the origin's distance computed once.
    fn occluded_bundle(&self, bundle: &RayBundle, t_max: f64, done: &mut LaneMask) {
        let w = self.point - bundle.origin;
        let num = w.dot(self.n);
        let num_err = gamma(4) * (self.point.abs() + bundle.origin.abs()).dot(self.n.abs());
        if !(num.abs() > num_err) {
            return;
        }
        plane_simd(self.n, num, bundle, t_max, done);
    }

    /// [`PlaneShape::intersect`] on every lane, each with its own origin.
    fn occluded_packet(&self, packet: &RayPacket, t_max: f64, done: &mut LaneMask) {
        plane_packet_simd(self, packet, t_max, done);
    }

    /// No ray of the cone can hit when the origin lies on the plane to within its error, or
    /// when every direction's `d . n` has the sign that [`PlaneShape::intersect`] rejects:
    /// bounded over the box of directions, with a margin of 1e-9 of the terms' magnitudes
    /// (each ray's rounding is about 1e-16 of them).
    fn misses_cone(&self, origin: DVec3, dirs: &DirBox, t_max: f64) -> bool {
        let _ = t_max;
        let w = self.point - origin;
        let num = w.dot(self.n);
        let num_err = gamma(4) * (self.point.abs() + origin.abs()).dot(self.n.abs());
        if !(num.abs() > num_err) {
            return true;
        }
        let (a, b) = (dirs.lo * self.n, dirs.hi * self.n);
        let (dn_lo, dn_hi) = (a.min(b).element_sum(), a.max(b).element_sum());
        let margin = 1e-9 * (a.abs().max(b.abs())).element_sum();
        if num > 0.0 {
            dn_hi + margin <= 0.0
        } else {
            dn_lo - margin > 0.0
        }
    }

    /// [`PlaneShape::intersect`] on every lane, each with its own origin.
    fn intersect_packet(&self, packet: &RayPacket, t_max: f64, out: &mut LaneHits) {
        plane_packet_hits_simd(self, packet, t_max, out);
    }

    /// [`PlaneShape::intersect`] on every lane with the origin's distance computed once.
    fn intersect_bundle(&self, bundle: &RayBundle, t_max: f64, out: &mut LaneHits) {
        let w = self.point - bundle.origin;
        let num = w.dot(self.n);
        let num_err = gamma(4) * (self.point.abs() + bundle.origin.abs()).dot(self.n.abs());
        if !(num.abs() > num_err) {
            out.hit = [false; LANES];
            return;
        }
        plane_hits_simd(self.n, num, bundle, t_max, out);
    }

    fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let td = ray.dir * hit.t;
        let p = ray.origin + td;
        let p_error = gamma(7) * (ray.origin.abs() + td.abs()) + gamma(4) * self.point.abs();
        SurfaceHit {
            p,
            p_error,
            n: self.n,
            shading_n: self.n,
            uv: DVec2::new(p.dot(self.t1), p.dot(self.t2)),
            uv_kind: UvKind::Planar,
        }
    }

    /// [`PlaneShape::surface`] on every lane in SIMD.
    fn surface_lanes(
        &self,
        packet: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        uv: &LaneMask,
        out: &mut SurfaceLanes,
    ) {
        let _ = uv; // the coordinates cost two dot products: always computed
        plane_surface_simd(self, packet, hits, lanes, out);
    }
}

raystage_core::simd_dispatch!(
    /// [`plane_surface_lanes`] compiled for the widest SIMD the CPU has.
    fn plane_surface_simd(
        pl: &PlaneShape,
        p: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        out: &mut SurfaceLanes,
    ) => plane_surface_lanes
);

/// [`PlaneShape::surface`] lane by lane (written where `lanes` is set).
#[inline(always)]
fn plane_surface_lanes(
    pl: &PlaneShape,
    p: &RayPacket,
    hits: &BundleHits,
    lanes: &LaneMask,
    out: &mut SurfaceLanes,
) {
    let n = pl.n;
    let point_err = gamma(4) * pl.point.abs();
    for l in 0..LANES {
        let origin = DVec3::new(p.ox[l], p.oy[l], p.oz[l]);
        let td = DVec3::new(p.x[l], p.y[l], p.z[l]) * hits.t[l];
        let point = origin + td;
        let p_error = gamma(7) * (origin.abs() + td.abs()) + point_err;
        let uv = [point.dot(pl.t1), point.dot(pl.t2)];
        let k = lanes[l];
        for i in 0..3 {
            out.p[i][l] = if k { point[i] } else { out.p[i][l] };
            out.p_error[i][l] = if k { p_error[i] } else { out.p_error[i][l] };
            out.n[i][l] = if k { n[i] } else { out.n[i][l] };
            out.shading_n[i][l] = if k { n[i] } else { out.shading_n[i][l] };
        }
        for i in 0..2 {
            out.uv[i][l] = if k { uv[i] } else { out.uv[i][l] };
        }
        out.uv_kind[l] = if k { UvKind::Planar } else { out.uv_kind[l] };
    }
}

raystage_core::simd_dispatch!(
    /// [`plane_lanes`] compiled for the widest SIMD the CPU has.
    fn plane_simd(n: DVec3, num: f64, b: &RayBundle, t_max: f64, done: &mut LaneMask) => plane_lanes
);

/// The per-ray part of [`PlaneShape::occluded_bundle`] over every lane: `t = num / (d . n)`.
#[inline(always)]
fn plane_lanes(n: DVec3, num: f64, b: &RayBundle, t_max: f64, done: &mut LaneMask) {
    let len = b.len();
    for (i, done) in done.iter_mut().enumerate() {
        let d = DVec3::new(b.x[i], b.y[i], b.z[i]);
        let t = num / d.dot(n);
        *done |= t > 0.0 && t < t_max && i < len;
    }
}

raystage_core::simd_dispatch!(
    /// [`plane_hits_lanes`] compiled for the widest SIMD the CPU has.
    fn plane_hits_simd(n: DVec3, num: f64, b: &RayBundle, t_max: f64, out: &mut LaneHits) => plane_hits_lanes
);

/// The per-ray part of [`PlaneShape::intersect_bundle`]: the sign test, then
/// `t = num / (d . n)`.
#[inline(always)]
fn plane_hits_lanes(n: DVec3, num: f64, b: &RayBundle, t_max: f64, out: &mut LaneHits) {
    let len = b.len();
    for l in 0..LANES {
        let denom = DVec3::new(b.x[l], b.y[l], b.z[l]).dot(n);
        let t = num / denom;
        out.hit[l] = ((num > 0.0) == (denom > 0.0)) & (t > 0.0) & (t < t_max) & (l < len);
        out.t[l] = t;
    }
    out.param = [DVec2::ZERO; LANES];
    out.sub = [0; LANES];
}

raystage_core::simd_dispatch!(
    /// [`plane_packet_lanes`] compiled for the widest SIMD the CPU has.
    fn plane_packet_simd(pl: &PlaneShape, p: &RayPacket, t_max: f64, done: &mut LaneMask) => plane_packet_lanes
);

/// [`PlaneShape::intersect`]'s tests, branch-free, lane by lane.
#[inline(always)]
fn plane_packet_lanes(pl: &PlaneShape, p: &RayPacket, t_max: f64, done: &mut LaneMask) {
    let len = p.len();
    for (l, done) in done.iter_mut().enumerate() {
        let (hit, _) = plane_lane(pl, p, l, t_max);
        *done |= hit & (l < len);
    }
}

/// [`PlaneShape::intersect`]'s tests and `t` for lane `l` of a packet, branch-free.
#[inline(always)]
fn plane_lane(pl: &PlaneShape, p: &RayPacket, l: usize, t_max: f64) -> (bool, f64) {
    let (n, point) = (pl.n, pl.point);
    let origin = DVec3::new(p.ox[l], p.oy[l], p.oz[l]);
    let denom = DVec3::new(p.x[l], p.y[l], p.z[l]).dot(n);
    let num = (point - origin).dot(n);
    let num_err = gamma(4) * (point.abs() + origin.abs()).dot(n.abs());
    let t = num / denom;
    let hit = ((num > 0.0) == (denom > 0.0)) & (num.abs() > num_err) & (t > 0.0) & (t < t_max);
    (hit, t)
}

raystage_core::simd_dispatch!(
    /// [`plane_packet_hits_lanes`] compiled for the widest SIMD the CPU has.
    fn plane_packet_hits_simd(pl: &PlaneShape, p: &RayPacket, t_max: f64, out: &mut LaneHits) => plane_packet_hits_lanes
);

/// [`PlaneShape::intersect`]'s tests and `t`, branch-free, lane by lane.
#[inline(always)]
fn plane_packet_hits_lanes(pl: &PlaneShape, p: &RayPacket, t_max: f64, out: &mut LaneHits) {
    let len = p.len();
    for l in 0..LANES {
        let (hit, t) = plane_lane(pl, p, l, t_max);
        out.hit[l] = hit & (l < len);
        out.t[l] = t;
    }
    out.param = [DVec2::ZERO; LANES];
    out.sub = [0; LANES];
}

/// Registers `Plane` and the `gather-planes` stage.
pub struct PlanePlugin;

impl Plugin<Render> for PlanePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_component::<Plane>("Plane");
        b.add_stage(
            Stage::world("gather-planes", Phase::Extract, gather)
                .about("copy Plane components into a flat plane table (kept outside the BVH)")
                .needs::<With<Plane>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    raystage_engine::tables::gather_shapes_with(cx, "plane", |p: &Plane| {
        PlaneShape::try_new(p).ok_or_else(|| "plane normal must be non-zero".to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use raystage_core::LANES;
    use raystage_core::float::offset_ray_origin;

    #[test]
    fn hit_from_both_sides() {
        let p = PlaneShape::try_new(&Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z * 3.0,
        })
        .unwrap();
        let h = p
            .intersect(&Ray::new(DVec3::new(0.0, 0.0, 2.0), -DVec3::Z), 1e9)
            .unwrap();
        assert!((h.t - 2.0).abs() < 1e-12);
        assert!(
            p.intersect(&Ray::new(DVec3::new(0.0, 0.0, -2.0), DVec3::Z), 1e9)
                .is_some()
        );
        assert!(
            p.intersect(&Ray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::X), 1e9)
                .is_none()
        );
    }

    proptest! {
        #[test]
        fn aimed_rays_hit_and_spawned_rays_do_not_rehit(
            scale_exp in -3.0f64..5.0, far in 0.0f64..1e5, tx in -1.0f64..1.0, ty in -1.0f64..1.0,
            ox in -1.0f64..1.0, oy in -1.0f64..1.0, oz in 0.05f64..1.0, nx in -1.0f64..1.0, ny in -1.0f64..1.0,
        ) {
            let s = 10f64.powf(scale_exp);
            let n = DVec3::new(nx, ny, 1.0).normalize();
            let base = DVec3::new(far, -far, far * 0.5);
            let plane = PlaneShape::try_new(&Plane { point: base, normal: n }).unwrap();
            let (t1, t2) = (plane.t1, plane.t2);
            let target = base + (t1 * tx + t2 * ty) * s;
            let origin = target + (t1 * ox + t2 * oy + n * oz) * s * 2.0;
            let ray = Ray::new(origin, target - origin);
            let h = plane.intersect(&ray, f64::INFINITY);
            prop_assert!(h.is_some());
            let sh = plane.surface(&ray, &h.unwrap());
            let d = ray.dir;
            let refl = d - 2.0 * d.dot(sh.n) * sh.n;
            let o = offset_ray_origin(sh.p, sh.p_error, sh.n, refl);
            prop_assert!(plane.intersect(&Ray::new(o, refl), f64::INFINITY).is_none(), "re-hit");
            // Transmitted: continues through and does not hit again either.
            let o = offset_ray_origin(sh.p, sh.p_error, sh.n, d);
            prop_assert!(plane.intersect(&Ray::new(o, d), f64::INFINITY).is_none(), "re-hit through");
        }
    }

    proptest! {
        /// The bundle test gives exactly the per-ray answers, also from a point on the plane.
        #[test]
        fn occluded_bundle_matches_per_ray(
            nx in -1.0f64..1.0, ny in -1.0f64..1.0, off in -1e3f64..1e3, on in proptest::bool::ANY,
            dirs in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 1..=LANES),
            t_max in 0.1f64..10.0,
        ) {
            let p = PlaneShape::try_new(&Plane {
                point: DVec3::new(off, 0.0, 1.0),
                normal: DVec3::new(nx, ny, 1.0),
            })
            .unwrap();
            let origin = if on { DVec3::new(off, 0.0, 1.0) } else { DVec3::new(1.0, 2.0, 3.0 + off) };
            let dirs: Vec<DVec3> = dirs.iter().map(|&(x, y, z)| DVec3::new(x, y, z) * 5.0).collect();
            let b = RayBundle::from_dirs(origin, &dirs);
            let mut done = [false; LANES];
            p.occluded_bundle(&b, t_max, &mut done);
            for (i, d) in dirs.iter().enumerate() {
                prop_assert_eq!(done[i], p.occluded(&Ray::new(origin, *d), t_max), "ray {}", i);
            }
            for t_max in [t_max, f64::INFINITY] {
                let mut hits = LaneHits::default();
                p.intersect_bundle(&b, t_max, &mut hits);
                for (i, d) in dirs.iter().enumerate() {
                    let want = p.intersect(&Ray::new(origin, *d), t_max);
                    prop_assert_eq!(hits.hit[i], want.is_some(), "ray {} hit", i);
                    if let Some(h) = want {
                        prop_assert_eq!(hits.t[i].to_bits(), h.t.to_bits(), "ray {} t", i);
                    }
                }
            }
        }
    }
}
