//! The checks of single rays: aimed, spawned, free and bad rays, and the hits they return.

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use raystage_core::float::offset_ray_origin;
use raystage_core::shape::next_up;
use raystage_core::{
    DVec2, DVec3, LANES, LaneHits, Ray, RayBundle, RayPacket, Shape, ShapeHit, SurfaceHit,
    TraversalCost,
};

use super::probe::Probe;
use super::{ShapeContract, SurfacePoint};
use crate::ulps;

/// One case's shape, sampled point and scales, with the checks.
pub(super) struct Cx<'a, C, S> {
    pub(super) contract: &'a ShapeContract<C, S>,
    pub(super) case: &'a C,
    pub(super) shape: &'a S,
    pub(super) sp: &'a SurfacePoint,
    /// The shape's bounds' diagonal, or a length around the point for unbounded shapes.
    pub(super) size: f64,
}

/// The hit of an along-normal ray on the sampled point, for the lane checks.
pub(super) struct Front {
    pub(super) ray: Ray,
    pub(super) s: SurfaceHit,
}

impl<'a, C, S: Shape> Cx<'a, C, S> {
    pub(super) fn new(
        contract: &'a ShapeContract<C, S>,
        case: &'a C,
        shape: &'a S,
        sp: &'a SurfacePoint,
    ) -> Result<Self, TestCaseError> {
        let bounds = shape.bounds();
        let size = match bounds {
            Some(b) => {
                let pad = b.min.abs().max(b.max.abs()) * 4.0 * f64::EPSILON;
                prop_assert!(
                    sp.p.cmpge(b.min - pad).all() && sp.p.cmple(b.max + pad).all(),
                    "bounds {b:?} do not contain the surface point {}",
                    sp.p
                );
                let d = (b.max - b.min).length();
                prop_assert!(d.is_finite(), "bounds must be finite: {b:?}");
                d.max(f64::MIN_POSITIVE)
            }
            None => sp.clearance.min(1.0 + sp.p.abs().max_element()),
        };
        Ok(Self {
            contract,
            case,
            shape,
            sp,
            size,
        })
    }

    /// The scale of rounding for points `pts` on this shape: their largest coordinate plus
    /// the shape's size.
    pub(super) fn mag(&self, pts: &[DVec3]) -> f64 {
        pts.iter()
            .fold(self.size, |m, p| m.max(p.abs().max_element()))
            + self.size
    }

    /// Rays with a NaN part or a zero direction, and limits that are NaN or not positive,
    /// hit nothing in any query.
    pub(super) fn bad_rays(&self) -> Result<(), TestCaseError> {
        let (q, n) = (self.sp.p, self.sp.n);
        let o = q + n * self.size;
        let nan = DVec3::new(f64::NAN, 0.0, 0.0);
        let rays = [
            (Ray::new(DVec3::NAN, -n), f64::INFINITY),
            (Ray::new(o + nan, -n), f64::INFINITY),
            (Ray::new(o, nan - n), f64::INFINITY),
            (Ray::new(o, DVec3::ZERO), f64::INFINITY),
            (Ray::new(o, -n), f64::NAN),
            (Ray::new(o, -n), 0.0),
            (Ray::new(o, -n), -1.0),
        ];
        for (ray, t_max) in rays {
            let s = self.shape;
            prop_assert!(
                s.intersect(&ray, t_max).is_none(),
                "a bad ray hit: {ray:?}, t_max {t_max}"
            );
            prop_assert!(!s.occluded(&ray, t_max), "a bad ray was occluded: {ray:?}");
            let mut cost = TraversalCost::default();
            prop_assert!(s.intersect_counted(&ray, t_max, &mut cost).is_none());
            let b = RayBundle::from_dirs(ray.origin, &[ray.dir; LANES]);
            let mut done = [false; LANES];
            s.occluded_bundle(&b, t_max, &mut done);
            prop_assert!(!done.iter().any(|&d| d), "a bad bundle was occluded");
            let mut hits = LaneHits::default();
            s.intersect_bundle(&b, t_max, &mut hits);
            prop_assert!(!hits.hit.iter().any(|&h| h), "a bad bundle hit");
            let p = RayPacket::from_rays(&[ray; LANES]);
            s.intersect_packet(&p, t_max, &mut hits);
            prop_assert!(!hits.hit.iter().any(|&h| h), "a bad packet hit");
            s.occluded_packet(&p, t_max, &mut done);
            prop_assert!(!done.iter().any(|&d| d), "a bad packet was occluded");
        }
        Ok(())
    }

    /// The ray along `side * n` from below the clearance hits the point: `t`, normal, `sub`,
    /// the point's distance to the surface; rays spawned from the hit do not re-hit.
    pub(super) fn along_normal(&self, probe: &Probe, side: f64) -> Result<Front, TestCaseError> {
        let (q, n) = (self.sp.p, self.sp.n);
        let k = probe.approach * self.sp.clearance.min(self.size);
        let o = q + n * (k * side);
        let ray = Ray::new(o, (q - o) * (probe.len / k));
        let what = if side > 0.0 { "in front" } else { "behind" };
        let h = self.shape.intersect(&ray, f64::INFINITY);
        let Some(h) = h else {
            return Err(TestCaseError::fail(format!(
                "the ray along the normal from {k:e} {what} missed the point: {ray:?}"
            )));
        };
        let s = self.hit(&ray, f64::INFINITY, &h)?;
        self.queries(&ray, f64::INFINITY)?;
        let mag = self.mag(&[o, q]);
        let tol = self.contract.tolerance * mag;
        let dist = h.t * ray.dir.length();
        prop_assert!(
            (dist - k).abs() <= tol,
            "hit {what} at distance {dist:e}, want {k:e} (error {:e}, tolerance {tol:e})",
            (dist - k).abs()
        );
        prop_assert!(
            s.n.dot(n) > 1.0 - 1e-6,
            "normal {} {what}, the sampler says {n}",
            s.n
        );
        if let Some(sub) = self.sp.sub {
            prop_assert_eq!(h.sub, sub, "sub-primitive of the hit {}", what);
        }
        // Off the surface by no more than the bound says (what offset_ray_origin relies on).
        let off = n.dot(s.p - q).abs();
        let bound = s.n.abs().dot(s.p_error) + 16.0 * ulps(&[mag]);
        prop_assert!(
            off <= bound,
            "hit point {} is {off:e} off the surface along the normal, p_error allows {bound:e}",
            s.p
        );
        self.spawned(&s, probe)?;
        Ok(Front { ray, s })
    }

    /// Rays spawned from `s` to either side do not hit again within 1e-4 of the clearance.
    fn spawned(&self, s: &SurfaceHit, probe: &Probe) -> Result<(), TestCaseError> {
        for (tilt, side) in probe.tilt.iter().zip([1.0, -1.0]) {
            // At most about 72 degrees from the normal: nearer the tangent, a curved surface
            // is legitimately hit again close by.
            let t = *tilt - s.n * tilt.dot(s.n);
            let w = s.n * side + t * 3.0;
            let o = offset_ray_origin(s.p, s.p_error, s.n, w);
            let ray = Ray::new(o, w * probe.len);
            if let Some(h) = self.shape.intersect(&ray, f64::INFINITY) {
                let d = h.t * ray.dir.length();
                prop_assert!(
                    d > 1e-4 * self.sp.clearance,
                    "a ray spawned from {} (p_error {}) to the {} side hit again at {d:e} \
                     (clearance {:e}): {ray:?}",
                    s.p,
                    s.p_error,
                    if side > 0.0 { "normal's" } else { "other" },
                    self.sp.clearance
                );
                self.hit(&ray, f64::INFINITY, &h)?;
            }
            self.queries(&ray, f64::INFINITY)?;
        }
        Ok(())
    }

    /// A ray from afar aimed at the point hits it or something nearer, unless grazing.
    pub(super) fn aimed_from(&self, probe: &Probe) -> Result<(), TestCaseError> {
        let (q, n) = (self.sp.p, self.sp.n);
        let o = q + probe.view * (self.size * probe.view_dist);
        let ray = Ray::new(o, (q - o).normalize_or_zero() * probe.len);
        let cos = probe.view.dot(n).abs();
        self.queries(&ray, f64::INFINITY)?;
        let hit = self.shape.intersect(&ray, f64::INFINITY);
        let Some(h) = hit else {
            prop_assert!(
                cos < self.contract.grazing,
                "a ray aimed at the surface point {q} missed (cosine {cos:e}): {ray:?}"
            );
            return Ok(());
        };
        let target = (q - o).length();
        let beyond = h.t * ray.dir.length() - target;
        let tol = self.contract.tolerance * self.mag(&[o, q]) / cos.max(self.contract.grazing);
        prop_assert!(
            beyond <= tol,
            "a ray aimed at {q} hit {beyond:e} beyond it (cosine {cos:e}, tolerance {tol:e})"
        );
        Ok(())
    }

    /// Every query of `ray` agrees with `intersect`, and its hit passes [`Cx::hit`].
    pub(super) fn queries(&self, ray: &Ray, t_max: f64) -> Result<(), TestCaseError> {
        let s = self.shape;
        let h = s.intersect(ray, t_max);
        prop_assert_eq!(
            s.occluded(ray, t_max),
            h.is_some(),
            "occluded disagrees with intersect: {:?}, t_max {}",
            ray,
            t_max
        );
        let mut cost = TraversalCost::default();
        prop_assert_eq!(
            s.intersect_counted(ray, t_max, &mut cost),
            h,
            "intersect_counted disagrees with intersect: {:?}",
            ray
        );
        // `t_max` only cuts: the closest hit is the same with any limit above it (its `t`
        // up to the tolerance: a root finder may stop at another ulp when the interval
        // changes), and `next_up(t)` finds it again (how ties between objects are found).
        let tol = self.contract.tolerance;
        let near = |a: f64, b: f64| (a - b).abs() <= tol * b.abs();
        let unbounded = s.intersect(ray, f64::INFINITY);
        let Some(h) = h else {
            prop_assert!(
                unbounded.is_none_or(|u| !(u.t < t_max * (1.0 - tol))),
                "no hit below t_max {t_max}, but one at {:?} without a limit",
                unbounded
            );
            return Ok(());
        };
        self.hit(ray, t_max, &h)?;
        prop_assert!(
            unbounded.is_some_and(|u| near(u.t, h.t)),
            "the closest hit changed with t_max: {h:?} below {t_max}, {unbounded:?} without"
        );
        let again = s.intersect(ray, next_up(h.t));
        prop_assert!(
            again.is_some_and(|a| near(a.t, h.t)),
            "t_max just above the hit's t {} lost it: {again:?}",
            h.t
        );
        prop_assert!(
            s.intersect(ray, h.t).is_none(),
            "t_max equal to the hit's t kept it (hits need t < t_max)"
        );
        // Shadow rays' limits are never exactly an occluder's t: `occluded` may round the
        // limit within the tolerance (meshes test in f32).
        prop_assert!(
            !s.occluded(ray, h.t * (1.0 - tol)) && s.occluded(ray, h.t * (1.0 + tol)),
            "occluded does not switch at the hit's t {} (within {tol:e} of it)",
            h.t
        );
        Ok(())
    }

    /// The hit `h` of `ray` and its surface data: finite, unit normals, on the ray, in the
    /// bounds, on the surface (by the test's distance).
    pub(super) fn hit(
        &self,
        ray: &Ray,
        t_max: f64,
        h: &ShapeHit,
    ) -> Result<SurfaceHit, TestCaseError> {
        prop_assert!(
            h.t.is_finite() && h.t > 0.0 && h.t < t_max,
            "hit t {} outside (0, {t_max})",
            h.t
        );
        let s = self.shape.surface(ray, h);
        let g = self.shape.surface_geometry(ray, h);
        prop_assert!(
            same(s.p, g.p)
                && same(s.p_error, g.p_error)
                && same(s.n, g.n)
                && same(s.shading_n, g.shading_n),
            "surface_geometry {g:?} differs from surface {s:?}"
        );
        prop_assert!(
            s.p.is_finite()
                && s.p_error.is_finite()
                && s.p_error.cmpge(DVec3::ZERO).all()
                && s.uv.is_finite(),
            "bad surface data {s:?}"
        );
        prop_assert!(
            (s.n.length() - 1.0).abs() < 1e-9 && (s.shading_n.length() - 1.0).abs() < 1e-9,
            "normals must be unit vectors: {s:?}"
        );
        prop_assert!(
            s.shading_n.dot(s.n) >= 0.0,
            "shading normal on the other side: {s:?}"
        );
        let at = ray.at(h.t);
        let mag = self.mag(&[ray.origin, at]);
        // Distance to the ray's line (along it, t's error may be larger near tangents).
        let dir = ray.dir.normalize();
        let w = s.p - ray.origin;
        let off_line = (w - dir * w.dot(dir)).length();
        let tol = self.contract.tolerance * mag;
        prop_assert!(
            off_line <= tol,
            "hit point {} is {off_line:e} off the ray {ray:?} (tolerance {tol:e})",
            s.p
        );
        if let Some(b) = self.shape.bounds() {
            let pad = s.p_error + 4.0 * ulps(&[mag]);
            prop_assert!(
                s.p.cmpge(b.min - pad).all() && s.p.cmple(b.max + pad).all(),
                "hit point {} outside the bounds {b:?}",
                s.p
            );
        }
        if let Some(distance) = &self.contract.distance {
            let d = distance(self.case, s.p);
            let bound = 2.0 * s.p_error.length() + 8.0 * ulps(&[s.p.abs().max_element(), mag]);
            prop_assert!(
                d.abs() <= bound,
                "hit point {} is {d:e} from the surface, p_error {} allows {bound:e}",
                s.p,
                s.p_error
            );
        }
        Ok(s)
    }

    /// Rays from an interior point all hit, one by one and as a bundle.
    pub(super) fn watertight(&self, inside: DVec3, probe: &Probe) -> Result<(), TestCaseError> {
        let dirs: Vec<DVec3> = probe
            .jitter
            .iter()
            .map(|j| j.normalize_or(DVec3::Z) * probe.len)
            .collect();
        for d in &dirs {
            let r = Ray::new(inside, *d);
            prop_assert!(
                self.shape.intersect(&r, f64::INFINITY).is_some(),
                "a ray from inside the closed surface escaped: {r:?}"
            );
        }
        let b = RayBundle::from_dirs(inside, &dirs);
        let mut done = [false; LANES];
        self.shape.occluded_bundle(&b, f64::INFINITY, &mut done);
        prop_assert!(done.iter().all(|&d| d), "a bundle from inside escaped");
        Ok(())
    }
}

/// Bit-for-bit equality of vectors (NaN equal to itself, -0 not equal to 0).
pub(super) fn same(a: DVec3, b: DVec3) -> bool {
    a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)
}

pub(super) fn same2(a: DVec2, b: DVec2) -> bool {
    a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)
}
