//! Fresnel reflectance of dielectric and conducting interfaces, and refraction, in the local
//! shading frame (`z` along the normal), with Mitsuba 3's conventions: `eta` is the interior's
//! index of refraction over the exterior's, and the interior is on the `-z` side.

use raystage_core::{DVec3, Rgb};

/// What [`dielectric`] finds at an interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricFresnel {
    /// Unpolarised reflectance in [0, 1] (1 under total internal reflection).
    pub r: f64,
    /// Cosine of the transmitted direction: the opposite sign of the incident cosine (the
    /// transmitted ray is on the other side), 0 under total internal reflection.
    pub cos_t: f64,
    /// Relative index of refraction of the crossing: the index of the side entered over that
    /// of the side left (`eta` from outside, `1 / eta` from inside).
    pub eta_it: f64,
    /// `1 / eta_it`.
    pub eta_ti: f64,
}

/// Fresnel reflectance of a smooth dielectric interface for a direction at cosine `cos_i` to
/// the normal (positive: arriving from outside), `eta` the interior over the exterior index.
/// A total internal reflection has `r = 1` and `cos_t = 0`.
#[must_use]
pub fn dielectric(cos_i: f64, eta: f64) -> DielectricFresnel {
    let outside = cos_i >= 0.0;
    let (eta_it, eta_ti) = if outside {
        (eta, 1.0 / eta)
    } else {
        (1.0 / eta, eta)
    };
    let ci = cos_i.abs().min(1.0);
    // Snell: sin_t = sin_i / eta_it.
    let cos_t2 = 1.0 - (1.0 - ci * ci) * eta_ti * eta_ti;
    if !(cos_t2 > 0.0) {
        return DielectricFresnel {
            r: 1.0,
            cos_t: 0.0,
            eta_it,
            eta_ti,
        };
    }
    let ct = cos_t2.sqrt();
    let (s_num, s_den) = (ci - eta_it * ct, ci + eta_it * ct);
    let (p_num, p_den) = (eta_it * ci - ct, eta_it * ci + ct);
    // The denominators vanish only together with ci (and then eta_it = 1: no interface).
    let r = if s_den > 0.0 && p_den > 0.0 {
        let (rs, rp) = (s_num / s_den, p_num / p_den);
        (0.5 * (rs * rs + rp * rp)).min(1.0)
    } else {
        0.0
    };
    DielectricFresnel {
        r,
        cos_t: if outside { -ct } else { ct },
        eta_it,
        eta_ti,
    }
}

/// The refraction of `wi` (pointing away from the surface) through the interface, given the
/// transmitted cosine and `eta_ti` from [`dielectric`].
#[inline]
#[must_use]
pub fn refract(wi: DVec3, cos_t: f64, eta_ti: f64) -> DVec3 {
    DVec3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_t)
}

/// A complex number, only as much as conductor Fresnel needs.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn scale(self, s: f64) -> Self {
        Self::new(self.re * s, self.im * s)
    }
    fn norm2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    /// Principal square root (non-negative real part).
    fn sqrt(self) -> Self {
        let m = self.norm2().sqrt();
        let re = (0.5 * (m + self.re)).max(0.0).sqrt();
        let im = (0.5 * (m - self.re)).max(0.0).sqrt();
        Self::new(re, if self.im < 0.0 { -im } else { im })
    }
}

/// `|num|^2 / |den|^2`, or 1 when both vanish (the grazing limit of a reflection).
fn ratio2(num: Complex, den: Complex) -> f64 {
    let d = den.norm2();
    if d > 0.0 {
        (num.norm2() / d).min(1.0)
    } else {
        1.0
    }
}

/// Unpolarised Fresnel reflectance of a conductor of complex index `eta + i k` (relative to
/// the exterior) for a direction at cosine `cos_i` (taken in absolute value) to the normal.
#[must_use]
pub fn conductor_channel(cos_i: f64, eta: f64, k: f64) -> f64 {
    let c = cos_i.abs().min(1.0);
    let s2 = 1.0 - c * c;
    let n = Complex::new(eta, k);
    let n2 = n.mul(n);
    // eta cos_t = sqrt(eta^2 - sin_i^2): no division by eta, so eta + ik = 0 is no special case.
    let w = n2.sub(Complex::new(s2, 0.0)).sqrt();
    let ci = Complex::new(c, 0.0);
    let rs = ratio2(ci.sub(w), ci.add(w));
    let n2c = n2.scale(c);
    let rp = ratio2(n2c.sub(w), n2c.add(w));
    0.5 * (rs + rp)
}

/// [`conductor_channel`] for each of the three channels of `eta` and `k`.
#[must_use]
pub fn conductor(cos_i: f64, eta: Rgb, k: Rgb) -> Rgb {
    Rgb::new(
        conductor_channel(cos_i, eta.x, k.x),
        conductor_channel(cos_i, eta.y, k.y),
        conductor_channel(cos_i, eta.z, k.z),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_normal_incidence_and_symmetry() {
        let f = dielectric(1.0, 1.5);
        let want = ((1.5f64 - 1.0) / 2.5).powi(2);
        assert!((f.r - want).abs() < 1e-15, "{f:?}");
        assert_eq!(f.cos_t, -1.0);
        // Inside looking out at normal incidence: the same reflectance.
        let g = dielectric(-1.0, 1.5);
        assert!((g.r - want).abs() < 1e-15 && g.cos_t == 1.0 && g.eta_it == 1.0 / 1.5);
        // No interface, no reflection.
        let h = dielectric(0.3, 1.0);
        assert!(h.r.abs() < 1e-15 && (h.cos_t + 0.3).abs() < 1e-15);
    }

    #[test]
    fn dielectric_total_internal_reflection_and_reciprocity() {
        // Critical angle from inside glass: sin = 1 / 1.5.
        let crit = (1.0f64 - 1.0 / 2.25).sqrt();
        assert_eq!(dielectric(-(crit - 1e-6), 1.5).r, 1.0);
        assert!(dielectric(-(crit + 1e-3), 1.5).r < 1.0);
        // Reflectance is the same for a pair of directions related by Snell's law.
        let f = dielectric(0.6, 1.5);
        let g = dielectric(f.cos_t, 1.5);
        assert!((f.r - g.r).abs() < 1e-14, "{f:?} vs {g:?}");
        assert!((g.cos_t - 0.6).abs() < 1e-14);
        let wt = refract(DVec3::new(0.8, 0.0, 0.6), f.cos_t, f.eta_ti);
        assert!((wt.length() - 1.0).abs() < 1e-14 && (wt.x * 1.5 + 0.8).abs() < 1e-14);
    }

    #[test]
    fn conductor_limits() {
        // eta = 0, k = 1 is Mitsuba's perfect mirror; k = 0 is a dielectric.
        for c in [1.0, 0.7, 0.1, 1e-9, 0.0] {
            assert!((conductor_channel(c, 0.0, 1.0) - 1.0).abs() < 1e-14, "{c}");
            let d = dielectric(c, 1.5).r;
            assert!((conductor_channel(c, 1.5, 0.0) - d).abs() < 1e-14, "{c}");
        }
        // Normal incidence: ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2).
        let (n, k) = (0.143, 3.983);
        let want = ((n - 1.0) * (n - 1.0) + k * k) / ((n + 1.0) * (n + 1.0) + k * k);
        assert!((conductor_channel(1.0, n, k) - want).abs() < 1e-14);
        assert_eq!(conductor_channel(0.5, 0.0, 0.0), 1.0);
    }
}
