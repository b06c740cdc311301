//! The torus: component, validation and the [`Shape`] implementation.
//!
//! # Intersection method
//!
//! 1. **Torus frame.** The ray is moved into the frame of the torus (centre at 0, axis +z) and
//!    its direction normalised, so that the quartic's coefficients are all of the order of the
//!    torus's size; `t` is converted back to the caller's units at the end.
//! 2. **Bounding.** The ray is clipped to the bounding sphere `|p| <= R + r` (solved like the
//!    sphere, without cancellation) and the slab `|z| <= r`, both padded by a few ulps. A ray
//!    that misses them costs one quadratic. When the origin is outside, it is moved to the
//!    entry point, so a far-away origin does not scale the coefficients.
//! 3. **Root isolation.** On the clipped segment `[0, S]`, the real roots of the quartic's
//!    derivative (found from those of its second derivative, a quadratic) split `[0, S]` into
//!    at most four pieces on each of which the quartic is monotone: each holds at most one root,
//!    bracketed by a sign change ([`crate::roots`]).
//! 4. **Stable sign test.** The expanded quartic `(|p|^2 + R^2 - r^2)^2 - 4 R^2 (x^2 + y^2)`
//!    cancels catastrophically near the surface of a thin torus (its terms are `~R^4`, its
//!    value near the surface `~R^2 r d`). It factors as `q(p) * (positive)`, where
//!    `q = hypot(hypot(x, y) - R, z) - r` is the signed distance to the surface; the signs at
//!    the breakpoints, and the Newton refinement, use `q`, which is accurate to a few ulps of
//!    `R + r` whatever `r / R`. Only the breakpoints (where the quartic turns) come from the
//!    polynomial, and an error there can only merge or split a pair of roots that are closer
//!    than that error: a grazing touch, which may then be reported either way.
//! 5. **Refinement.** Safeguarded Newton on `q` inside the bracket, to one ulp.
//!
//! Closed forms (Ferrari, Descartes) are not used: they lose every digit for thin tori, for
//! far-away origins and for grazing rays.
//!
//! # Error
//!
//! `q` is computed with an absolute error of about `3 ulp(R + r)` plus the rounding of moving
//! the origin into the frame (`~ulp(|origin - center|)`), so the returned distance along the
//! ray is within that, divided by the cosine of the incidence angle, of the true root (the
//! tests measure it, see `tests/contract.rs`). [`Shape::surface`] re-projects the point onto
//! the torus, so the reported hit point does not inherit the error of `t`: its bound
//! [`SurfaceHit::p_error`] is `gamma(24) * (max|p| + max|center| + R + r)` on every axis,
//! which also covers re-evaluating the distance at a ray origin spawned from the point.

use std::f64::consts::TAU;

use raystage_core::float::gamma;
use raystage_core::validate::{InField, Invalid, check_point, check_positive};
use raystage_core::{Aabb, DVec2, DVec3, Ray, Shape, ShapeHit, SurfaceHit, UvKind, Validate};
use serde::{Deserialize, Serialize};

use crate::roots::{Quartic, critical_points, refine};

/// Torus component: the surface at distance `minor` from the circle of radius `major` around
/// `center` in the plane perpendicular to `axis`. Normals point outward (away from the
/// circle), also seen from inside the tube.
///
/// Texture coordinates use [`UvKind::Planar`] with `uv = (u, v)` in `[0, 1)`:
/// `u` = the angle around the axis / 2 pi (0 on the first axis of glam's
/// `any_orthonormal_pair` of `axis`, which is +x for the axis +z; increasing counter-clockwise
/// seen from the tip of `axis`), `v` = the angle around the tube / 2 pi (0
/// on the outer equator, 0.25 on the side `axis` points to). An `Image` with `scale: 1` wraps
/// once around the torus; `scale: 0.25` repeats it four times each way.
///
/// ```ron
/// { "Torus": (center: (0, 0, 0.5), axis: (0, 0, 1), major: 1.5, minor: 0.5) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Torus {
    /// Centre of the ring.
    pub center: DVec3,
    /// Axis of symmetry (any non-zero length; normalised when used).
    pub axis: DVec3,
    /// Radius of the ring (centre to tube centre), > `minor`.
    pub major: f64,
    /// Radius of the tube, > 0.
    pub minor: f64,
}

impl Validate for Torus {
    fn validate(&self) -> Result<(), Invalid> {
        check_point("torus center", self.center).in_field("center")?;
        check_point("torus axis", self.axis).in_field("axis")?;
        if self.axis.length_squared() == 0.0 || self.axis.try_normalize().is_none() {
            return Err(Invalid::field(
                "axis",
                format!("torus axis must be a non-zero vector, got {}", self.axis),
            ));
        }
        check_positive("torus major", self.major).in_field("major")?;
        check_positive("torus minor", self.minor).in_field("minor")?;
        if !(self.minor < self.major) {
            return Err(Invalid::field(
                "minor",
                format!(
                    "torus minor ({}) must be smaller than major ({}): a spindle or horn torus \
                 (minor >= major) is not supported",
                    self.minor, self.major
                ),
            ));
        }
        Ok(())
    }
}

/// An orthonormal frame with `w` along the torus axis.
#[derive(Clone, Copy)]
struct Frame {
    u: DVec3,
    v: DVec3,
    w: DVec3,
}

impl Frame {
    #[inline]
    fn to_local(self, p: DVec3) -> DVec3 {
        DVec3::new(p.dot(self.u), p.dot(self.v), p.dot(self.w))
    }

    #[inline]
    fn to_world(self, p: DVec3) -> DVec3 {
        self.u * p.x + self.v * p.y + self.w * p.z
    }
}

/// Signed distance to the torus of radii `(big_r, r)` in its own frame, with its derivative
/// along the unit direction `dir`.
#[inline]
fn distance(p: DVec3, dir: DVec3, big_r: f64, r: f64) -> (f64, f64) {
    let rho = p.x.hypot(p.y);
    let dr = rho - big_r;
    let dist = dr.hypot(p.z);
    let q = dist - r;
    // Derivative (for Newton only): d rho / ds = (x dx + y dy) / rho. At rho = 0 or on the
    // ring the derivative is undefined; `refine` then bisects (NaN or inf step).
    let drho = (p.x * dir.x + p.y * dir.y) / rho;
    let dq = (dr * drho + p.z * dir.z) / dist;
    (q, dq)
}

impl Torus {
    #[inline]
    fn frame(&self) -> Option<Frame> {
        let w = self.axis.try_normalize()?;
        let (u, v) = w.any_orthonormal_pair();
        Some(Frame { u, v, w })
    }

    /// Whether the shape's numbers allow intersection at all (the scene loader validates; this
    /// keeps shapes built in code from producing NaN).
    #[inline]
    fn usable(&self) -> bool {
        self.major.is_finite()
            && self.minor > 0.0
            && self.minor < self.major
            && self.center.is_finite()
    }

    /// The quartic in `s` (distance along the unit direction `d` from `o`, both local) whose
    /// roots are the ray's crossings of the torus.
    fn quartic(o: DVec3, d: DVec3, big_r: f64, r: f64) -> Quartic {
        let dd = d.length_squared();
        let b = o.dot(d);
        let k = o.length_squared() + (big_r - r) * (big_r + r);
        let w = d.x * d.x + d.y * d.y;
        let e = o.x * d.x + o.y * d.y;
        let f = o.x * o.x + o.y * o.y;
        let rr4 = 4.0 * big_r * big_r;
        [
            k * k - rr4 * f,
            4.0 * b * k - 2.0 * rr4 * e,
            4.0 * b * b + 2.0 * dd * k - rr4 * w,
            4.0 * dd * b,
            dd * dd,
        ]
    }

    /// The first crossing along the local ray `o + s d` (`|d| = 1`) with `s_min < s`, or
    /// `None` when there is none or the ray reaches the torus only beyond about `s_max`.
    fn first_root(&self, o: DVec3, d: DVec3, s_min: f64, s_max: f64) -> Option<f64> {
        let (big_r, r) = (self.major, self.minor);
        // Bounding sphere |p| <= R + r: the half-chord from the perpendicular part of o,
        // without b^2 - c cancellation.
        let pad = 1.0 + gamma(8);
        let rb = (big_r + r) * pad;
        let b = o.dot(d);
        let perp = o - b * d;
        let disc = rb * rb - perp.length_squared();
        if !(disc >= 0.0) {
            return None;
        }
        let h = disc.sqrt();
        let (mut lo, mut hi) = (-b - h, -b + h);
        // Slab |z| <= r, padded by the rounding of z itself.
        let zb = r * pad + gamma(8) * (big_r + r);
        if d.z != 0.0 {
            let (a0, a1) = ((-zb - o.z) / d.z, (zb - o.z) / d.z);
            lo = lo.max(a0.min(a1));
            hi = hi.min(a0.max(a1));
        } else if !(o.z.abs() <= zb) {
            return None;
        }
        lo = lo.max(0.0);
        // The segment does not depend on s_max (only whether to look at all, with slack for
        // rounding): the refined root is then the same for every limit, so that
        // `intersect(ray, next_up(t))` finds the hit at t again. The caller compares it with
        // its limit.
        if !(lo <= hi && lo < s_max * (1.0 + gamma(4))) {
            return None;
        }
        // Restart from the entry point: the coefficients then scale with the torus, not with
        // how far away the origin is.
        let q0 = o + d * lo;
        let span = hi - lo;
        let c = Self::quartic(q0, d, big_r, r);
        let mut crit = [0.0; 3];
        let n = critical_points(&c, span, &mut crit);
        let mut edges = [0.0; 5];
        edges[1..=n].copy_from_slice(&crit[..n]);
        edges[n + 1] = span;
        let dist = |s: f64| distance(q0 + d * s, d, big_r, r);
        let mut prev = edges[0];
        let mut q_prev = dist(prev).0;
        for &next in &edges[1..=n + 1] {
            let q_next = dist(next).0;
            let crosses = (q_prev < 0.0 && q_next >= 0.0) || (q_prev > 0.0 && q_next <= 0.0);
            if crosses {
                let s = if q_next == 0.0 {
                    next
                } else {
                    refine(dist, prev, next, q_prev)
                };
                let s_total = lo + s;
                if s_total > s_min {
                    return Some(s_total);
                }
            }
            prev = next;
            q_prev = q_next;
        }
        None
    }
}

impl Shape for Torus {
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        if !ray.is_valid() || !(t_max > 0.0) || !self.usable() {
            return None;
        }
        let frame = self.frame()?;
        let len = ray.dir.length();
        let d = frame.to_local(ray.dir / len);
        let o = frame.to_local(ray.origin - self.center);
        // Roots this close to the origin may be the surface the ray starts on: the origin's
        // distance to the surface is known only to the rounding of moving it into the frame.
        let s_err = gamma(8) * (o.abs().max_element() + self.major + self.minor);
        let s = self.first_root(o, d, s_err, t_max * len)?;
        let t = s / len;
        (t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            param: DVec2::ZERO,
            sub: 0,
        })
    }

    fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let frame = self.frame().unwrap_or(Frame {
            u: DVec3::X,
            v: DVec3::Y,
            w: DVec3::Z,
        });
        let (big_r, r) = (self.major, self.minor);
        let pl = frame.to_local(ray.at(hit.t) - self.center);
        // Re-project onto the torus: nearest ring point, then out by the tube radius, so the
        // point's error is a few ulps of its size, not the error of t.
        let rho = pl.x.hypot(pl.y);
        let radial = if rho > 0.0 {
            DVec3::new(pl.x / rho, pl.y / rho, 0.0)
        } else {
            DVec3::X // on the axis: every ring point is equally near
        };
        let ring = radial * big_r;
        let n_local = (pl - ring).try_normalize().unwrap_or(radial);
        let pl = ring + n_local * r;
        let p = self.center + frame.to_world(pl);
        let err = gamma(24) * (p.abs().max_element() + self.center.abs().max_element() + big_r + r);
        let n = frame.to_world(n_local).normalize_or(frame.u);
        let phi = pl.y.atan2(pl.x).rem_euclid(TAU);
        let theta = n_local
            .z
            .atan2(n_local.x * radial.x + n_local.y * radial.y)
            .rem_euclid(TAU);
        // rem_euclid can round up to exactly TAU: keep [0, 1).
        let frac = |a: f64| {
            let f = a / TAU;
            if f < 1.0 { f } else { 0.0 }
        };
        SurfaceHit {
            p,
            p_error: DVec3::splat(err),
            n,
            shading_n: n,
            uv: DVec2::new(frac(phi), frac(theta)),
            uv_kind: UvKind::Planar,
        }
    }

    fn bounds(&self) -> Option<Aabb> {
        let w = self.axis.try_normalize()?;
        // The ring's extent along world axis i is R * sqrt(1 - w_i^2); the tube adds r.
        let ext = (DVec3::ONE - w * w).max(DVec3::ZERO);
        let ext = DVec3::new(ext.x.sqrt(), ext.y.sqrt(), ext.z.sqrt()) * self.major
            + DVec3::splat(self.minor);
        let ext = ext * (1.0 + gamma(8));
        Some(Aabb::from_corners(self.center - ext, self.center + ext))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn torus(major: f64, minor: f64) -> Torus {
        Torus {
            center: DVec3::ZERO,
            axis: DVec3::Z,
            major,
            minor,
        }
    }

    #[test]
    fn validation_names_the_problem() {
        assert!(torus(2.0, 0.5).validate().is_ok());
        let err = |t: Torus| t.validate().unwrap_err().message;
        assert!(err(torus(1.0, 1.0)).contains("smaller than major"));
        assert!(err(torus(1.0, 0.0)).contains("minor"));
        assert!(err(torus(f64::NAN, 0.5)).contains("major"));
        assert!(
            err(Torus {
                axis: DVec3::ZERO,
                ..torus(2.0, 0.5)
            })
            .contains("non-zero")
        );
        assert!(
            err(Torus {
                center: DVec3::new(f64::INFINITY, 0.0, 0.0),
                ..torus(2.0, 0.5)
            })
            .contains("finite")
        );
    }

    #[test]
    fn parses_from_ron() {
        let t: Torus =
            ron::from_str("(center: (0, 0, 0.5), axis: (0, 0, 1), major: 1.5, minor: 0.5)")
                .unwrap();
        assert_eq!(t.major, 1.5);
        assert!(
            ron::from_str::<Torus>("(center: (0, 0, 0), axis: (0, 0, 1), major: 1, minr: 0.5)")
                .is_err()
        );
    }

    #[test]
    fn bounds_are_tight_for_axis_aligned_tori() {
        let b = torus(2.0, 0.5).bounds().unwrap();
        assert!((b.max - DVec3::new(2.5, 2.5, 0.5)).abs().max_element() < 1e-12);
        let b = Torus {
            axis: DVec3::X,
            ..torus(2.0, 0.5)
        }
        .bounds()
        .unwrap();
        assert!((b.max - DVec3::new(0.5, 2.5, 2.5)).abs().max_element() < 1e-12);
    }

    #[test]
    fn uv_are_the_two_angles() {
        let t = torus(2.0, 0.5);
        // Straight down onto the top of the tube at +y: phi = pi/2, theta = pi/2.
        let ray = Ray::new(DVec3::new(0.0, 2.0, 5.0), -DVec3::Z);
        let h = t.intersect(&ray, f64::INFINITY).unwrap();
        let s = t.surface(&ray, &h);
        assert!((h.t - 4.5).abs() < 1e-12);
        assert!((s.n - DVec3::Z).length() < 1e-12);
        assert_eq!(s.uv_kind, UvKind::Planar);
        // Axis +z: u = 0 on +x, so +y is a quarter turn.
        assert!((s.uv.y - 0.25).abs() < 1e-12, "{}", s.uv);
        assert!((s.uv.x - 0.25).abs() < 1e-12, "{}", s.uv);
    }
}
