//! Sampling points of a shape's surface as seen from a reference point: what an area
//! emitter needs from its shape. Spheres sample the cone they subtend; triangle meshes
//! (OBJ meshes, rectangles, cubes) sample their area uniformly.

use std::f64::consts::PI;

use raystage_core::float::gamma;
use raystage_core::{DVec2, DVec3};

use crate::frame::Frame;
use crate::warp;

/// A sampled surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position.
    pub p: DVec3,
    /// Bound on its rounding error.
    pub p_error: DVec3,
    /// Unit geometric normal (the shape's outward side).
    pub n: DVec3,
    /// Solid-angle density at the reference point.
    pub pdf: f64,
}

/// A shape's surface, sampled by solid angle from a reference point.
pub trait SurfaceSampler: Send + Sync + std::fmt::Debug {
    /// A point with uniform numbers `u`, as seen from `reference`; `None` if the sample
    /// degenerates (the reference on the surface).
    fn sample(&self, reference: DVec3, u: DVec2) -> Option<SurfacePoint>;

    /// The solid-angle density of [`SurfaceSampler::sample`] from `reference` at the point
    /// `p` with normal `n`, reached in unit direction `wi` at distance `dist`.
    fn pdf(&self, reference: DVec3, p: DVec3, n: DVec3, wi: DVec3, dist: f64) -> f64;

    /// Total area.
    fn area(&self) -> f64;
}

/// Area density to solid angle: `dist^2 / |cos|` at the surface.
fn area_to_solid_angle(pdf_area: f64, n: DVec3, wi: DVec3, dist: f64) -> f64 {
    let cos = n.dot(wi).abs();
    if cos > 0.0 {
        pdf_area * dist * dist / cos
    } else {
        0.0
    }
}

/// A sphere: the cone it subtends from outside, its area from inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereSurface {
    /// Centre.
    pub center: DVec3,
    /// Radius (> 0).
    pub radius: f64,
    /// Normals point inward.
    pub flip: bool,
}

impl SphereSurface {
    fn point(&self, dir: DVec3) -> (DVec3, DVec3, DVec3) {
        let pl = dir * self.radius;
        let p = self.center + pl;
        let err = gamma(5) * pl.abs() + gamma(2) * (self.center.abs() + pl.abs());
        let n = if self.flip { -dir } else { dir };
        (p, err, n)
    }
}

impl SurfaceSampler for SphereSurface {
    fn sample(&self, reference: DVec3, u: DVec2) -> Option<SurfacePoint> {
        let to_c = self.center - reference;
        let d2 = to_c.length_squared();
        let r2 = self.radius * self.radius;
        if d2 <= r2 * (1.0 + 1e-9) {
            // Inside (or on) the sphere: uniform area.
            let dir = warp::square_to_uniform_sphere(u);
            let (p, p_error, n) = self.point(dir);
            let v = p - reference;
            let dist = v.length();
            if !(dist > 0.0) {
                return None;
            }
            let pdf = area_to_solid_angle(1.0 / self.area(), n, v / dist, dist);
            return Some(SurfacePoint { p, p_error, n, pdf });
        }
        let d = d2.sqrt();
        let sin2_max = r2 / d2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let axis = to_c / d;
        let local = warp::square_to_uniform_cone(u, cos_max);
        let w = Frame::from_normal(axis).to_world(local);
        // The nearer intersection of the ray (reference, w) with the sphere; at the cone's
        // rim the discriminant rounds to about zero.
        let b = w.dot(to_c);
        let disc = (r2 - (d2 - b * b)).max(0.0);
        let t = b - disc.sqrt();
        let dir = (reference + w * t - self.center).normalize();
        let (p, p_error, n) = self.point(dir);
        Some(SurfacePoint {
            p,
            p_error,
            n,
            pdf: warp::uniform_cone_pdf(cos_max),
        })
    }

    fn pdf(&self, reference: DVec3, _p: DVec3, n: DVec3, wi: DVec3, dist: f64) -> f64 {
        let d2 = (self.center - reference).length_squared();
        let r2 = self.radius * self.radius;
        if d2 <= r2 * (1.0 + 1e-9) {
            return area_to_solid_angle(1.0 / self.area(), n, wi, dist);
        }
        let cos_max = (1.0 - r2 / d2).max(0.0).sqrt();
        warp::uniform_cone_pdf(cos_max)
    }

    fn area(&self) -> f64 {
        4.0 * PI * self.radius * self.radius
    }
}

/// World-space triangles sampled by area (a triangle chosen in proportion to its area, then
/// a uniform point of it).
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleSurface {
    triangles: Vec<[DVec3; 3]>,
    /// Running sums of the triangles' areas.
    cdf: Vec<f64>,
    area: f64,
    /// Largest coordinate magnitude of the triangles.
    magnitude: f64,
    /// The intersection routine that finds these triangles works in f32 (meshes): a
    /// sampled point's error bound is then the mesh's f32 one, so that a shadow ray ending
    /// there stops short of the surface whatever the f32 test reports.
    f32_hits: bool,
}

impl TriangleSurface {
    /// From triangles wound counter-clockwise about their emitting side, which rays meet
    /// through an f32 test (`f32_hits`, meshes) or an f64 one; `None` if the total area is
    /// zero.
    #[must_use]
    pub fn new(triangles: Vec<[DVec3; 3]>, f32_hits: bool) -> Option<Self> {
        let mut cdf = Vec::with_capacity(triangles.len());
        let mut sum = 0.0;
        let mut magnitude = 0.0f64;
        for [a, b, c] in &triangles {
            sum += 0.5 * (*b - *a).cross(*c - *a).length();
            cdf.push(sum);
            magnitude = magnitude.max(a.abs().max(b.abs()).max(c.abs()).max_element());
        }
        (sum > 0.0 && sum.is_finite()).then_some(Self {
            triangles,
            cdf,
            area: sum,
            magnitude,
            f32_hits,
        })
    }
}

impl SurfaceSampler for TriangleSurface {
    fn sample(&self, reference: DVec3, u: DVec2) -> Option<SurfacePoint> {
        // Pick a triangle by area, then reuse the fraction of u.x inside its interval.
        let target = u.x * self.area;
        let i = self
            .cdf
            .partition_point(|&c| c <= target)
            .min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let width = self.cdf[i] - lo;
        let ux = if width > 0.0 {
            ((target - lo) / width).clamp(0.0, 1.0 - f64::EPSILON / 2.0)
        } else {
            0.0
        };
        let [a, b, c] = self.triangles[i];
        let bc = warp::square_to_triangle(DVec2::new(ux, u.y));
        let b0 = 1.0 - bc.x - bc.y;
        let p = a * b0 + b * bc.x + c * bc.y;
        let p_error = if self.f32_hits {
            // The mesh test's own padding: its f32 local ray is off from the exact one by a
            // few 2^-24 of the magnitudes involved, well inside 2^-18 of them.
            DVec3::splat((reference.abs().max_element() + self.magnitude) / f64::from(1 << 18))
        } else {
            gamma(6) * ((a * b0).abs() + (b * bc.x).abs() + (c * bc.y).abs())
        };
        let n = (b - a).cross(c - a).normalize_or_zero();
        let v = p - reference;
        let dist = v.length();
        if !(dist > 0.0) || n == DVec3::ZERO {
            return None;
        }
        let pdf = area_to_solid_angle(1.0 / self.area, n, v / dist, dist);
        (pdf > 0.0 && pdf.is_finite()).then_some(SurfacePoint { p, p_error, n, pdf })
    }

    fn pdf(&self, _reference: DVec3, _p: DVec3, n: DVec3, wi: DVec3, dist: f64) -> f64 {
        area_to_solid_angle(1.0 / self.area, n, wi, dist)
    }

    fn area(&self) -> f64 {
        self.area
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean of 1/pdf over samples is the solid angle the surface subtends.
    fn solid_angle(s: &dyn SurfaceSampler, reference: DVec3, n: usize) -> f64 {
        let mut sum = 0.0;
        let m = (n as f64).sqrt() as usize;
        for i in 0..m {
            for j in 0..m {
                let u = DVec2::new((i as f64 + 0.5) / m as f64, (j as f64 + 0.5) / m as f64);
                let sp = s.sample(reference, u).unwrap();
                let v = sp.p - reference;
                let pdf = s.pdf(reference, sp.p, sp.n, v.normalize(), v.length());
                assert!((pdf - sp.pdf).abs() <= 1e-9 * pdf, "{pdf} vs {}", sp.pdf);
                sum += 1.0 / sp.pdf;
            }
        }
        sum / (m * m) as f64
    }

    #[test]
    fn sphere_cone_covers_its_solid_angle() {
        let s = SphereSurface {
            center: DVec3::new(0.0, 0.0, 4.0),
            radius: 1.0,
            flip: false,
        };
        let expect = 2.0 * PI * (1.0 - (15.0f64 / 16.0).sqrt());
        let got = solid_angle(&s, DVec3::ZERO, 10_000);
        assert!((got - expect).abs() < 1e-9 * expect, "{got} vs {expect}");
    }

    #[test]
    fn square_subtends_its_closed_form() {
        // The unit square [0,1]^2 at height 1 above a corner: 2 triangles.
        let t = TriangleSurface::new(
            vec![
                [
                    DVec3::new(0.0, 0.0, 1.0),
                    DVec3::new(1.0, 0.0, 1.0),
                    DVec3::new(1.0, 1.0, 1.0),
                ],
                [
                    DVec3::new(0.0, 0.0, 1.0),
                    DVec3::new(1.0, 1.0, 1.0),
                    DVec3::new(0.0, 1.0, 1.0),
                ],
            ],
            false,
        )
        .unwrap();
        // Solid angle of a 1 x 1 rectangle at distance 1 from a corner: atan(1 / sqrt(3)).
        let expect = (1.0f64 / 3.0f64.sqrt()).atan();
        let got = solid_angle(&t, DVec3::ZERO, 250_000);
        assert!((got - expect).abs() < 2e-3 * expect, "{got} vs {expect}");
    }
}
