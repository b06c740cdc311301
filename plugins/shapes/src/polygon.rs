//! Planar polygons, convex or concave (`robustness.md` A.4): the plane is intersected like an
//! infinite plane, and "inside" is decided by an exact crossing-number test in ray space.
//!
//! The inside test projects the vertices along the ray, with the same translate-permute-shear
//! as the watertight triangle test, so the question becomes "is the origin of this 2-D polygon
//! inside it?". Its edge predicates are exact (Kahan's difference of products has the exact
//! sign) and ties are broken by one consistent perturbation of the point (half-open in y, and a
//! crossing exactly at the point does not count), so polygons that share an edge or a vertex
//! classify a ray through it identically from both sides: it hits exactly one of them. The test
//! depends only on the vertices and the ray, never on each polygon's own plane, so this holds
//! for coplanar neighbours and for folded ones alike.

use raystage_core::float::difference_of_products;

use crate::plane::PlaneShape;
use raystage_core::validate::{InField, Invalid, check_point};
use raystage_core::{Aabb, DVec2, DVec3, Ray, Shape, ShapeHit, SurfaceHit, Validate};
use raystage_engine::{
    BOUNDED_SHAPE, EngineBuilder, Phase, Plugin, Stage, StageContext, StageError,
};
use raystage_engine::{RegisterComponents as _, Render, SceneTables, StageExt as _, With};
use serde::{Deserialize, Serialize};

/// Largest distance of a vertex from the polygon's plane, relative to the polygon's size
/// (bounding-box diagonal), that still counts as planar: generous for hand-written files with
/// a few digits, far below anything visible.
pub const PLANARITY_TOLERANCE: f64 = 1e-6;

/// Smallest area, relative to the squared size, that is not "zero area".
const AREA_TOLERANCE: f64 = 1e-12;

/// Polygon component: 3 or more vertices in order, planar, convex or concave (the legacy
/// `object: poly`). Self-intersecting rings are filled by the even-odd rule.
///
/// The normal is the legacy one: the plane's normal oriented like the triangle of the first
/// three non-collinear vertices `a, b, c`, i.e. along `(a - b) x (a - c)`.
///
/// ```ron
/// { "Polygon": (vertices: [(0, 0, 0), (2, 0, 0), (2, 1, 0), (1, 1, 0), (1, 2, 0), (0, 2, 0)]),
///   "Solid": (color: (0.2, 0.6, 1)) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polygon {
    /// Vertices in ring order (either winding).
    pub vertices: Vec<DVec3>,
}

impl Validate for Polygon {
    fn validate(&self) -> Result<(), Invalid> {
        PolygonShape::try_new(self).map(|_| ()).in_field("vertices")
    }
}

/// A polygon prepared for intersection.
#[derive(Clone, Debug, PartialEq)]
pub struct PolygonShape {
    vertices: Box<[DVec3]>,
    /// The polygon's plane through the vertices' centroid, with the legacy normal (oriented by
    /// the first non-collinear triple); crossing, surface data and planar texture coordinates
    /// are the infinite plane's.
    plane: PlaneShape,
    bounds: Aabb,
}

impl PolygonShape {
    /// From the component; `Err` says what is wrong (too few vertices, non-finite or huge
    /// coordinates, zero area, not planar).
    pub fn try_new(poly: &Polygon) -> Result<Self, String> {
        let v = &poly.vertices;
        if v.len() < 3 {
            return Err(format!("polygon needs 3 or more vertices, got {}", v.len()));
        }
        for (i, p) in v.iter().enumerate() {
            check_point(&format!("polygon vertex {i}"), *p)?;
        }
        let bounds = v.iter().fold(Aabb::EMPTY, |b, p| b.grow(*p));
        let size = (bounds.max - bounds.min).length();
        let centroid = v.iter().sum::<DVec3>() / v.len() as f64;
        // Newell's method over the whole ring (relative to the centroid, for conditioning):
        // twice the area vector, robust where the first three vertices are collinear.
        let newell: DVec3 = (0..v.len())
            .map(|i| (v[i] - centroid).cross(v[(i + 1) % v.len()] - centroid))
            .sum();
        if !(newell.length() > AREA_TOLERANCE * size * size) {
            return Err(format!(
                "polygon has zero area (its {} vertices are collinear, coincide or cancel out \
                 as a symmetric bow-tie): it has no plane",
                v.len()
            ));
        }
        let plane_n = newell.normalize();
        for (i, p) in v.iter().enumerate() {
            let dist = plane_n.dot(*p - centroid).abs();
            if dist > PLANARITY_TOLERANCE * size {
                return Err(format!(
                    "polygon is not planar: vertex {i} {p} is {dist:.3e} from its mean plane \
                     (tolerance {:.3e} = {PLANARITY_TOLERANCE:e} x its size); split it into \
                     triangles or planar polygons",
                    PLANARITY_TOLERANCE * size
                ));
            }
        }
        let n = match legacy_triple_normal(v) {
            Some(t) if t.dot(plane_n) < 0.0 => -plane_n,
            _ => plane_n,
        };
        Ok(Self {
            vertices: v.clone().into_boxed_slice(),
            plane: PlaneShape::through(centroid, n),
            bounds,
        })
    }

    /// Unit legacy normal.
    #[must_use]
    pub fn normal(&self) -> DVec3 {
        self.plane.normal()
    }

    /// Whether the line of `ray` passes through the polygon (exact crossing-number test in the
    /// ray's sheared frame; see the module docs). `None` for a ray with a zero or NaN direction.
    #[must_use]
    pub fn ray_passes_inside(&self, ray: &Ray) -> Option<bool> {
        let d = ray.dir;
        let ad = d.abs();
        let kz = if ad.x > ad.y {
            if ad.x > ad.z { 0 } else { 2 }
        } else if ad.y > ad.z {
            1
        } else {
            2
        };
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        if !(d[kz] != 0.0) {
            return None;
        }
        let sx = -d[kx] / d[kz];
        let sy = -d[ky] / d[kz];
        // Same expression as the triangle test, so shared vertices shear identically.
        let sheared = |v: DVec3| {
            let q = v - ray.origin;
            DVec2::new(q[kx] + sx * q[kz], q[ky] + sy * q[kz])
        };
        let mut inside = false;
        let mut a = sheared(self.vertices[self.vertices.len() - 1]);
        for v in &self.vertices {
            let b = sheared(*v);
            // Half-open in y: the point sits just above y = 0.
            let (a_up, b_up) = (a.y > 0.0, b.y > 0.0);
            if a_up != b_up {
                // The edge crosses y = 0 at x = e / (b.y - a.y): right of the point iff e has
                // the sign of b.y - a.y. e == 0 (through the point) does not count: the point
                // also sits just right of x = 0.
                let e = difference_of_products(a.x, b.y, a.y, b.x);
                if (b_up && e > 0.0) || (a_up && e < 0.0) {
                    inside = !inside;
                }
            }
            a = b;
        }
        Some(inside)
    }
}

/// The legacy orientation: `(a - b) x (a - c)` of the first three non-collinear vertices, with
/// `a` the first vertex.
fn legacy_triple_normal(v: &[DVec3]) -> Option<DVec3> {
    let a = v[0];
    for j in 1..v.len() {
        for k in j + 1..v.len() {
            let (ab, ac) = (a - v[j], a - v[k]);
            let c = ab.cross(ac);
            // Relative test: sine of the angle at `a` above 1e-9.
            if c.length() > 1e-9 * ab.length() * ac.length() {
                return c.try_normalize();
            }
        }
    }
    None
}

impl Shape for PolygonShape {
    #[inline]
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        // The plane first (cheap), exactly as infinite planes do; then inside or not.
        let hit = self.plane.intersect(ray, t_max)?;
        self.ray_passes_inside(ray)?.then_some(hit)
    }

    fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.plane.surface(ray, hit)
    }

    fn bounds(&self) -> Option<Aabb> {
        Some(self.bounds)
    }
}

/// Registers `Polygon` and the `gather-polygons` stage.
pub struct PolygonPlugin;

impl Plugin<Render> for PolygonPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Polygon>("Polygon", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-polygons", Phase::Extract, gather)
                .about("copy Polygon components into a flat polygon table")
                .needs::<With<Polygon>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    raystage_engine::tables::gather_shapes_with(cx, "polygon", PolygonShape::try_new)
}

#[cfg(test)]
mod tests;
