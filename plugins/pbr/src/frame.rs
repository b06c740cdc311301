//! Shading frames: the local coordinates BSDFs work in (`z` along the shading normal).

use raystage_core::DVec3;

/// An orthonormal frame `(s, t, n)`; local `z` is `n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: DVec3,
    /// Second tangent (`n x s`).
    pub t: DVec3,
    /// Normal.
    pub n: DVec3,
}

impl Frame {
    /// A frame about unit normal `n`, continuous except where `n.z = -1` (Duff et al. 2017,
    /// "Building an orthonormal basis, revisited").
    #[must_use]
    pub fn from_normal(n: DVec3) -> Self {
        debug_assert!((n.length() - 1.0).abs() < 1e-6, "normal not unit: {n}");
        let sign = 1f64.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = DVec3::new(b, sign + n.y * n.y * a, -n.y);
        Self { s, t, n }
    }

    /// World vector `v` in local coordinates.
    #[inline]
    #[must_use]
    pub fn to_local(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local vector `v` in world coordinates.
    #[inline]
    #[must_use]
    pub fn to_world(&self, v: DVec3) -> DVec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// Cosine of a local direction's angle to the normal.
#[inline]
#[must_use]
pub fn cos_theta(w: DVec3) -> f64 {
    w.z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_everywhere() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            DVec3::new(0.3, -0.4, -0.866_025_403_784_438_6).normalize(),
            DVec3::new(1e-9, 0.0, -1.0).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!(f.s.dot(f.t).abs() < 1e-12 && f.s.dot(n).abs() < 1e-12);
            assert!((f.s.cross(f.t) - n).length() < 1e-12, "{n}: right-handed");
            let v = DVec3::new(0.2, -0.5, 0.7);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-12);
        }
    }
}
