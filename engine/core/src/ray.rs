//! Rays with un-normalised directions.

use glam::DVec3;

/// A ray `origin + t * dir`. `dir` is deliberately **not** normalised: the legacy shading model
/// reads its length (the sky colour uses `dir.z` of the camera ray as generated), and a shadow ray
/// to a light uses `t in (0, 1)` for the segment to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: DVec3,
    /// Direction; any non-zero length.
    pub dir: DVec3,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    #[inline]
    #[must_use]
    pub const fn new(origin: DVec3, dir: DVec3) -> Self {
        Self { origin, dir }
    }

    /// The point at parameter `t`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }

    /// True when origin and direction are finite and the direction is not zero: only such rays
    /// are cast (others miss everything).
    #[inline]
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.dir.is_finite() && self.dir.length_squared() > 0.0
    }
}
