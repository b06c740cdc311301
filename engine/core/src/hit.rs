//! What shapes report: a cheap candidate hit, and the full surface description of the winner.

use glam::{DVec2, DVec3};

/// A candidate intersection, as cheap as a shape can make it. Only the closest one is
/// turned into a [`SurfaceHit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    /// Ray parameter of the hit, in units of the ray's (un-normalised) direction.
    pub t: f64,
    /// Shape-defined parameters (e.g. barycentrics) that [`crate::Shape::surface`] reads back.
    pub param: DVec2,
    /// Shape-defined sub-primitive (e.g. the triangle inside a mesh), 0 for simple shapes.
    pub sub: u32,
}

/// How a shape parameterises its surface, so that textures pick the legacy mapping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UvKind {
    /// No parameterisation: textures use the 3-D hit point.
    #[default]
    None,
    /// Sphere angles: `uv = (ax / 2, ay)` with the legacy `ax` in [0, 2) and `ay` in [0, 1].
    Spherical,
    /// Plane coordinates: `uv = (x, y)` of the hit point in world units.
    Planar,
    /// Interpolated per-vertex texture coordinates (fractions of the image, v down).
    Barycentric,
}

/// Everything shading needs about the closest hit.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SurfaceHit {
    /// Hit point.
    pub p: DVec3,
    /// Conservative per-axis bound on the error of `p` (for spawning rays).
    pub p_error: DVec3,
    /// Unit geometric normal with the legacy orientation (sphere: outward; plane: as given;
    /// triangle: `(v0 - v1) x (v0 - v2)`). Not flipped towards the ray: shading decides.
    pub n: DVec3,
    /// Unit shading normal (interpolated for smooth meshes, else `n`).
    pub shading_n: DVec3,
    /// Surface parameters, meaning given by `uv_kind`.
    pub uv: DVec2,
    /// Which mapping `uv` is for.
    pub uv_kind: UvKind,
}

/// [`SurfaceHit`]s of up to [`LANES`](crate::LANES) rays as a structure of arrays (x, y, z
/// per vector), so that shading reads them in SIMD lanes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceLanes {
    /// Hit points.
    pub p: [[f64; crate::LANES]; 3],
    /// Their error bounds.
    pub p_error: [[f64; crate::LANES]; 3],
    /// Geometric normals.
    pub n: [[f64; crate::LANES]; 3],
    /// Shading normals.
    pub shading_n: [[f64; crate::LANES]; 3],
    /// Surface parameters.
    pub uv: [[f64; crate::LANES]; 2],
    /// Which mapping `uv` is for.
    pub uv_kind: [UvKind; crate::LANES],
}

impl SurfaceLanes {
    /// Lane `l`'s surface.
    #[inline]
    #[must_use]
    pub fn get(&self, l: usize) -> SurfaceHit {
        let v = |a: &[[f64; crate::LANES]; 3]| DVec3::new(a[0][l], a[1][l], a[2][l]);
        SurfaceHit {
            p: v(&self.p),
            p_error: v(&self.p_error),
            n: v(&self.n),
            shading_n: v(&self.shading_n),
            uv: DVec2::new(self.uv[0][l], self.uv[1][l]),
            uv_kind: self.uv_kind[l],
        }
    }

    /// Sets lane `l` to `s`.
    #[inline]
    pub fn set(&mut self, l: usize, s: &SurfaceHit) {
        for i in 0..3 {
            self.p[i][l] = s.p[i];
            self.p_error[i][l] = s.p_error[i];
            self.n[i][l] = s.n[i];
            self.shading_n[i][l] = s.shading_n[i];
        }
        (self.uv[0][l], self.uv[1][l]) = (s.uv.x, s.uv.y);
        self.uv_kind[l] = s.uv_kind;
    }
}
