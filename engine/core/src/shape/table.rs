//! [`ShapeTable`]: the engine's monomorphic table of one shape kind, the one [`ShapeSet`]
//! the shape plugins use (its batched queries call each shape's lane methods directly).

use super::{BundleHits, LaneHits, Shape, ShapeSet, TraversalCost, better, next_up};
use crate::bundle::{DirBox, LaneMask, RayBundle, RayPacket};
use crate::{Aabb, DVec3, Ray, ShapeHit, SurfaceHit, SurfaceLanes};

/// A monomorphic table of one shape type with the object id of each entry.
pub struct ShapeTable<S: Shape> {
    kind: &'static str,
    shapes: Vec<S>,
    objects: Vec<u32>,
}

impl<S: Shape> ShapeTable<S> {
    /// An empty table for shapes of kind `kind`.
    #[must_use]
    pub fn new(kind: &'static str) -> Self {
        Self {
            kind,
            shapes: Vec::new(),
            objects: Vec::new(),
        }
    }

    /// Adds a shape belonging to scene object `object`.
    pub fn push(&mut self, shape: S, object: u32) {
        self.shapes.push(shape);
        self.objects.push(object);
    }

    /// The shapes in insertion order.
    #[must_use]
    pub fn shapes(&self) -> &[S] {
        &self.shapes
    }
}

impl<S: Shape> ShapeSet for ShapeTable<S> {
    fn kind(&self) -> &'static str {
        self.kind
    }
    fn len(&self) -> usize {
        self.shapes.len()
    }
    #[inline]
    fn intersect_prim(&self, prim: u32, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        self.shapes[prim as usize].intersect(ray, t_max)
    }
    #[inline]
    fn occluded_prim(&self, prim: u32, ray: &Ray, t_max: f64) -> bool {
        self.shapes[prim as usize].occluded(ray, t_max)
    }
    fn intersect_prim_counted(
        &self,
        prim: u32,
        ray: &Ray,
        t_max: f64,
        cost: &mut TraversalCost,
    ) -> Option<ShapeHit> {
        self.shapes[prim as usize].intersect_counted(ray, t_max, cost)
    }
    fn surface(&self, prim: u32, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.shapes[prim as usize].surface(ray, hit)
    }
    fn surface_geometry(&self, prim: u32, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.shapes[prim as usize].surface_geometry(ray, hit)
    }
    #[inline]
    fn surface_to(&self, prim: u32, ray: &Ray, hit: &ShapeHit, uv: bool, out: &mut SurfaceHit) {
        let shape = &self.shapes[prim as usize];
        *out = if uv {
            shape.surface(ray, hit)
        } else {
            shape.surface_geometry(ray, hit)
        };
    }
    fn surface_packet(
        &self,
        packet: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        uv: &LaneMask,
        out: &mut SurfaceLanes,
    ) {
        // Primitive by primitive (a pixel's lanes mostly hit one).
        crate::bundle::for_each_group(lanes, &hits.prim, |prim, these| {
            self.shapes[prim as usize].surface_lanes(packet, hits, these, uv, out);
        });
    }
    fn bounds(&self, prim: u32) -> Option<Aabb> {
        self.shapes[prim as usize].bounds()
    }
    fn object(&self, prim: u32) -> u32 {
        self.objects[prim as usize]
    }

    #[inline]
    fn closest(&self, ray: &Ray, t_max: f64) -> Option<(u32, ShapeHit)> {
        // The best hit's parts kept in separate scalars (not an `Option` of a tuple updated
        // in place): the in-place copy compiled to overlapping stack stores and loads that
        // stalled store forwarding on every accepted hit.
        let mut found = false;
        let (mut best_i, mut best_t, mut best_object) = (0usize, 0.0f64, 0u32);
        let (mut best_param, mut best_sub) = (crate::DVec2::ZERO, 0u32);
        let mut limit = next_up(t_max);
        for (i, (shape, &object)) in self.shapes.iter().zip(&self.objects).enumerate() {
            if let Some(h) = shape.intersect(ray, limit) {
                let key = found.then_some((best_t, best_object));
                if better(h.t, object, key, t_max) {
                    found = true;
                    (best_i, best_t, best_object) = (i, h.t, object);
                    (best_param, best_sub) = (h.param, h.sub);
                    limit = next_up(h.t);
                }
            }
        }
        found.then_some((
            best_i as u32,
            ShapeHit {
                t: best_t,
                param: best_param,
                sub: best_sub,
            },
        ))
    }

    #[inline]
    fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.shapes.iter().any(|s| s.occluded(ray, t_max))
    }

    fn occluded_bundle(&self, bundle: &RayBundle, t_max: f64, done: &mut LaneMask) {
        for s in &self.shapes {
            s.occluded_bundle(bundle, t_max, done);
            if bundle.all(done) {
                break;
            }
        }
    }

    fn misses_cone(&self, origin: DVec3, dirs: &DirBox, t_max: f64) -> bool {
        // Small tables only: a tile asks once, and a long table's answer is "no" anyway.
        self.shapes.len() <= 16
            && self
                .shapes
                .iter()
                .all(|s| s.misses_cone(origin, dirs, t_max))
    }

    fn misses_segments(&self, from: &DirBox, to: &DirBox) -> bool {
        self.shapes.len() <= 16 && self.shapes.iter().all(|s| s.misses_segments(from, to))
    }

    fn packet_lanes(&self) -> bool {
        S::PACKET_LANES
    }

    fn occluded_packet(&self, packet: &RayPacket, t_max: f64, done: &mut LaneMask) {
        for s in &self.shapes {
            s.occluded_packet(packet, t_max, done);
            if packet.all(done) {
                break;
            }
        }
    }

    fn closest_bundle(
        &self,
        bundle: &RayBundle,
        set: u32,
        t_max: f64,
        active: &LaneMask,
        best: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        self.merge_each(set, t_max, active, best, scratch, |shape, hits| {
            shape.intersect_bundle(bundle, t_max, hits);
        });
    }

    fn closest_packet(
        &self,
        packet: &RayPacket,
        set: u32,
        t_max: f64,
        active: &LaneMask,
        best: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        self.merge_each(set, t_max, active, best, scratch, |shape, hits| {
            shape.intersect_packet(packet, t_max, hits);
        });
    }
}

impl<S: Shape> ShapeTable<S> {
    /// Each primitive's lane hits (`test` writes them into `hits`) merged into `best`.
    #[inline(always)]
    fn merge_each(
        &self,
        set: u32,
        t_max: f64,
        active: &LaneMask,
        best: &mut BundleHits,
        hits: &mut LaneHits,
        test: impl Fn(&S, &mut LaneHits),
    ) {
        for (i, (shape, &object)) in self.shapes.iter().zip(&self.objects).enumerate() {
            test(shape, hits);
            // A culled or missed group (the common case) has nothing to merge.
            if crate::bundle::any_set(&hits.hit) {
                best.merge(hits, active, t_max, set, i as u32, object);
            }
        }
    }
}
