//! Closest-hit and any-hit queries over all shape tables.

use raystage_core::shape::{better, next_up};
use raystage_core::{Ray, ShapeHit, ShapeSet, SurfaceHit};

/// A hit in the scene: which table, which primitive, and the shape's own hit record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneHit {
    /// Index of the shape table.
    pub set: u32,
    /// Primitive inside the table.
    pub prim: u32,
    /// Scene object the primitive belongs to.
    pub object: u32,
    /// The shape's hit.
    pub hit: ShapeHit,
}

/// The scene's geometry for ray queries; built by the link stage from the shape tables.
pub struct SceneGeometry {
    sets: Vec<Box<dyn ShapeSet>>,
}

impl SceneGeometry {
    /// Geometry over these tables (in table order).
    #[must_use]
    pub fn new(sets: Vec<Box<dyn ShapeSet>>) -> Self {
        Self { sets }
    }

    /// The tables.
    #[must_use]
    pub fn sets(&self) -> &[Box<dyn ShapeSet>] {
        &self.sets
    }

    /// Number of primitives over all tables.
    #[must_use]
    pub fn primitive_count(&self) -> usize {
        self.sets.iter().map(|s| s.len()).sum()
    }

    /// Closest hit with `0 < t < t_max`; ties go to the lower object id (file order).
    #[inline]
    #[must_use]
    pub fn closest(&self, ray: &Ray, t_max: f64) -> Option<SceneHit> {
        if !ray.is_valid() {
            return None;
        }
        let mut best: Option<SceneHit> = None;
        for (si, set) in self.sets.iter().enumerate() {
            let limit = best.map_or(t_max, |b| next_up(b.hit.t));
            let Some((prim, h)) = set.closest(ray, limit) else {
                continue;
            };
            let object = set.object(prim);
            if better(h.t, object, best.map(|b| (b.hit.t, b.object)), t_max) {
                best = Some(SceneHit {
                    set: si as u32,
                    prim,
                    object,
                    hit: h,
                });
            }
        }
        best
    }

    /// Whether anything is hit with `0 < t < t_max`.
    #[inline]
    #[must_use]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        ray.is_valid() && self.sets.iter().any(|set| set.occluded(ray, t_max))
    }

    /// Surface data of a hit.
    #[must_use]
    pub fn surface(&self, ray: &Ray, hit: &SceneHit) -> SurfaceHit {
        self.sets[hit.set as usize].surface(hit.prim, ray, &hit.hit)
    }
}
