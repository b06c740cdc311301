//! The GGX (Trowbridge-Reitz) microfacet distribution: normal density `D`, Smith's masking
//! `G1` and its separable `G`, and sampling of the normals visible from a direction
//! (Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4)), in the local
//! shading frame. Mitsuba 3's `ggx` with `sample_visible` has the same densities.

use std::f64::consts::{FRAC_1_PI, TAU};

use raystage_core::{DVec2, DVec3};

/// Smallest roughness used: below it the distribution's peak (`1 / (pi alpha^2)`) and a
/// mirror are indistinguishable in a render, and smaller values only lose precision
/// (Mitsuba clamps to the same floor).
pub const ALPHA_MIN: f64 = 1e-4;

/// A GGX distribution of roughness `alpha_x` along the local `x` axis and `alpha_y` along
/// `y` (equal for the isotropic case).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ggx {
    ax: f64,
    ay: f64,
}

impl Ggx {
    /// An isotropic distribution; `alpha` is clamped to at least [`ALPHA_MIN`].
    #[must_use]
    pub fn isotropic(alpha: f64) -> Self {
        Self::anisotropic(alpha, alpha)
    }

    /// A distribution of roughness `ax` along `x` and `ay` along `y`, each clamped to at
    /// least [`ALPHA_MIN`].
    #[must_use]
    pub fn anisotropic(ax: f64, ay: f64) -> Self {
        Self {
            ax: ax.max(ALPHA_MIN),
            ay: ay.max(ALPHA_MIN),
        }
    }

    /// The roughness along `x` and `y`, after clamping.
    #[must_use]
    pub fn alpha(&self) -> DVec2 {
        DVec2::new(self.ax, self.ay)
    }

    /// Density of microfacet normals `m` (unit) per projected area: `D(m)`, with
    /// `integral D(m) m.z dm = 1`; zero below the surface.
    #[must_use]
    pub fn d(&self, m: DVec3) -> f64 {
        if !(m.z > 0.0) {
            return 0.0;
        }
        let (x, y) = (m.x / self.ax, m.y / self.ay);
        // cos^4 (1 + tan^2 (cos^2 phi / ax^2 + sin^2 phi / ay^2))^2, written without tan.
        let s = x * x + y * y + m.z * m.z;
        FRAC_1_PI / (self.ax * self.ay * s * s)
    }

    /// `G1(v, m) / |v.z|`: Smith's masking of normal `m` seen from `v`, over the projected
    /// area; stays finite as `v` grazes the surface (where `G1` itself vanishes).
    #[must_use]
    pub fn g1_over_cos(&self, v: DVec3, m: DVec3) -> f64 {
        // A facet facing away from the side v is on cannot be seen.
        if !(v.dot(m) * v.z > 0.0) {
            return 0.0;
        }
        let (x, y) = (v.x * self.ax, v.y * self.ay);
        let z = v.z.abs();
        // 2 / (1 + sqrt(1 + alpha^2 tan^2)) / cos = 2 / (cos + sqrt(cos^2 + alpha^2 sin^2)).
        2.0 / (z + (z * z + x * x + y * y).sqrt())
    }

    /// Smith's masking `G1(v, m)` of normal `m` seen from `v`.
    #[must_use]
    pub fn g1(&self, v: DVec3, m: DVec3) -> f64 {
        (self.g1_over_cos(v, m) * v.z.abs()).min(1.0)
    }

    /// Separable Smith shadowing-masking `G1(wi, m) G1(wo, m)` (Mitsuba's form).
    #[must_use]
    pub fn g(&self, wi: DVec3, wo: DVec3, m: DVec3) -> f64 {
        self.g1(wi, m) * self.g1(wo, m)
    }

    /// Density of the normals visible from `wi` (`wi.z > 0`):
    /// `D_wi(m) = G1(wi, m) max(0, wi . m) D(m) / wi.z`, the density of
    /// [`Ggx::sample_visible`] in solid angle of `m`.
    #[must_use]
    pub fn visible_pdf(&self, wi: DVec3, m: DVec3) -> f64 {
        if !(wi.z > 0.0) {
            return 0.0;
        }
        let dot = wi.dot(m);
        if !(dot > 0.0) {
            return 0.0;
        }
        self.g1_over_cos(wi, m) * dot * self.d(m)
    }

    /// A normal drawn from the normals visible from `wi` (`wi.z > 0`) with density
    /// [`Ggx::visible_pdf`], from `u` in `[0, 1)^2`.
    #[must_use]
    pub fn sample_visible(&self, wi: DVec3, u: DVec2) -> DVec3 {
        // Stretch to the configuration of roughness 1, where visible normals are a
        // hemisphere's projection onto the plane perpendicular to the view.
        let v = DVec3::new(self.ax * wi.x, self.ay * wi.y, wi.z).normalize();
        let len2 = v.x * v.x + v.y * v.y;
        let t1 = if len2 > 0.0 {
            DVec3::new(-v.y, v.x, 0.0) / len2.sqrt()
        } else {
            DVec3::X
        };
        let t2 = v.cross(t1);
        // A uniform point of the unit disk, its lower half squashed to the projected part
        // of the hemisphere that is not hidden behind the view.
        let r = u.x.sqrt();
        let phi = TAU * u.y;
        let p1 = r * phi.cos();
        let mut p2 = r * phi.sin();
        let s = 0.5 * (1.0 + v.z);
        p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
        let pz = (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        let n = t1 * p1 + t2 * p2 + v * pz;
        // Unstretch.
        DVec3::new(self.ax * n.x, self.ay * n.y, n.z.max(0.0)).normalize()
    }
}

/// The reflection of `w` about the unit normal `m`.
#[inline]
#[must_use]
pub fn reflect_about(w: DVec3, m: DVec3) -> DVec3 {
    2.0 * w.dot(m) * m - w
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint-rule integral over the hemisphere in (cos theta, phi).
    fn hemisphere_integral(n: usize, f: impl Fn(DVec3) -> f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            // cos theta = 1 - t^2 puts the nodes near the pole, where GGX peaks.
            let t = (i as f64 + 0.5) / n as f64;
            let c = 1.0 - t * t;
            let s = (1.0 - c * c).max(0.0).sqrt();
            for j in 0..n {
                let phi = TAU * (j as f64 + 0.5) / n as f64;
                let m = DVec3::new(s * phi.cos(), s * phi.sin(), c);
                sum += f(m) * 2.0 * t;
            }
        }
        sum * TAU / (n * n) as f64
    }

    #[test]
    fn projected_normals_and_visible_normals_integrate_to_one() {
        for alpha in [0.3, 1.0] {
            let g = Ggx::isotropic(alpha);
            let proj = hemisphere_integral(800, |m| g.d(m) * m.z);
            assert!((proj - 1.0).abs() < 1e-3, "alpha {alpha}: {proj}");
            let wi = DVec3::new(0.6, 0.2, 0.3).normalize();
            let vis = hemisphere_integral(800, |m| g.visible_pdf(wi, m));
            assert!((vis - 1.0).abs() < 2e-3, "alpha {alpha}: {vis}");
        }
    }

    #[test]
    fn masking_limits() {
        let g = Ggx::isotropic(0.5);
        assert!((g.g1(DVec3::Z, DVec3::Z) - 1.0).abs() < 1e-15);
        let graze = DVec3::new(1.0, 0.0, 1e-12).normalize();
        assert!(g.g1(graze, DVec3::Z) < 1e-11);
        assert!(g.g1_over_cos(graze, DVec3::Z).is_finite());
        // Facet facing away from the viewer.
        let m = DVec3::new(-0.9, 0.0, 0.1).normalize();
        assert_eq!(g.g1(DVec3::new(0.9, 0.0, 0.1).normalize(), m), 0.0);
        // alpha = 1: G1 = 2 cos / (1 + cos).
        let one = Ggx::isotropic(1.0);
        let v = DVec3::new(0.8, 0.0, 0.6);
        assert!((one.g1(v, DVec3::Z) - 1.2 / 1.6).abs() < 1e-15);
    }

    #[test]
    fn visible_normals_face_the_viewer() {
        let g = Ggx::isotropic(0.7);
        for wi in [DVec3::Z, DVec3::new(1.0, 0.0, 1e-9).normalize()] {
            for i in 0..32 {
                for j in 0..32 {
                    let u = DVec2::new(f64::from(i) / 32.0, f64::from(j) / 32.0);
                    let m = g.sample_visible(wi, u);
                    assert!((m.length() - 1.0).abs() < 1e-12 && m.z >= 0.0, "{m}");
                    assert!(wi.dot(m) >= -1e-12, "{wi} {m}");
                }
            }
        }
    }
}
