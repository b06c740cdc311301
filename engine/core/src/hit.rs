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
