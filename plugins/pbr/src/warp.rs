//! Warps from the unit square to directions and points, each with its density.

use std::f64::consts::{FRAC_1_PI, PI};

use raystage_core::{DVec2, DVec3};

/// A point of the unit disk, area-preserving and continuous (Shirley and Chiu's concentric map).
#[must_use]
pub fn square_to_disk(u: DVec2) -> DVec2 {
    let (x, y) = (2.0 * u.x - 1.0, 2.0 * u.y - 1.0);
    if x == 0.0 && y == 0.0 {
        return DVec2::ZERO;
    }
    let (r, phi) = if x.abs() > y.abs() {
        (x, PI / 4.0 * (y / x))
    } else {
        (y, PI / 2.0 - PI / 4.0 * (x / y))
    };
    DVec2::new(r * phi.cos(), r * phi.sin())
}

/// A cosine-weighted direction about `+z`.
#[must_use]
pub fn square_to_cosine_hemisphere(u: DVec2) -> DVec3 {
    let d = square_to_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    DVec3::new(d.x, d.y, z)
}

/// Density of [`square_to_cosine_hemisphere`] (solid angle).
#[must_use]
pub fn cosine_hemisphere_pdf(w: DVec3) -> f64 {
    if w.z > 0.0 { w.z * FRAC_1_PI } else { 0.0 }
}

/// A uniform direction on the sphere.
#[must_use]
pub fn square_to_uniform_sphere(u: DVec2) -> DVec3 {
    let z = 1.0 - 2.0 * u.y;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.x;
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A uniform direction in the cone of directions within `acos(cos_max)` of `+z`.
#[must_use]
pub fn square_to_uniform_cone(u: DVec2, cos_max: f64) -> DVec3 {
    let cos_t = 1.0 - u.y * (1.0 - cos_max);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * u.x;
    DVec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
}

/// Density of [`square_to_uniform_cone`] inside the cone (solid angle).
#[must_use]
pub fn uniform_cone_pdf(cos_max: f64) -> f64 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Barycentric coordinates `(b1, b2)` of a uniform point of a triangle (`b0 = 1 - b1 - b2`).
#[must_use]
pub fn square_to_triangle(u: DVec2) -> DVec2 {
    // Heitz's low-distortion map (2019): no square root, one branch.
    let (b0, b1) = if u.y > u.x {
        let b0 = u.x / 2.0;
        (b0, u.y - b0)
    } else {
        let b1 = u.y / 2.0;
        (u.x - b1, b1)
    };
    // b2 = 1 - b0 - b1 can round to a tiny negative.
    DVec2::new(b1, (1.0 - b0 - b1).max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_and_hemisphere_stay_in_range() {
        for i in 0..64 {
            for j in 0..64 {
                let u = DVec2::new(f64::from(i) / 63.0, f64::from(j) / 63.0);
                assert!(square_to_disk(u).length() <= 1.0 + 1e-12);
                let w = square_to_cosine_hemisphere(u);
                assert!((w.length() - 1.0).abs() < 1e-12 && w.z >= 0.0);
                let b = square_to_triangle(u);
                assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-12);
                let c = square_to_uniform_cone(u, 0.8);
                assert!(c.z >= 0.8 - 1e-12);
            }
        }
    }
}
