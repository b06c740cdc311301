//! The plugin-facing shape interface.
//!
//! A plugin implements [`Shape`] for one primitive (a sphere, a mesh instance); the engine keeps
//! each kind in a monomorphic [`ShapeTable`] and dispatches dynamically at most once per table
//! ([`ShapeSet`]), never per primitive.

mod hits;
mod table;

pub use hits::{BundleHits, LaneHits, SceneHit};
pub use table::ShapeTable;

use crate::bundle::{DirBox, LANES, LaneMask, RayBundle, RayPacket};
use crate::{Aabb, DVec3, Ray, ShapeHit, SurfaceHit, SurfaceLanes};

/// One kind of geometry. Required: [`Shape::intersect`] and [`Shape::surface`]; the rest has
/// defaults.
pub trait Shape: Send + Sync + 'static {
    /// Whether [`Shape::occluded_packet`] tests the lanes together (SIMD), so that shading
    /// gains by batching shadow rays into packets; the default per-ray loop does not.
    const PACKET_LANES: bool = false;

    /// The closest hit with `0 < t < t_max`, if any. Must be NaN-safe: an invalid ray misses.
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit>;

    /// Full surface data for a hit that [`Shape::intersect`] returned for the same ray.
    fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit;

    /// [`Shape::surface`] without texture coordinates (`uv_kind` may be `None`): what shading
    /// asks for when no texture will read them. Override when the coordinates are costly.
    fn surface_geometry(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.surface(ray, hit)
    }

    /// [`Shape::surface`] (where `uv[l]`) or [`Shape::surface_geometry`] of every lane `l`
    /// of a batched query's result with `lanes[l]` (hits on this shape), into lane `l` of
    /// `out` (the others are left as they were). Override to compute the lanes in SIMD.
    fn surface_lanes(
        &self,
        packet: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        uv: &LaneMask,
        out: &mut SurfaceLanes,
    ) {
        for l in 0..LANES {
            if lanes[l] {
                let (ray, hit) = (packet.ray(l), hits.hit(l));
                let s = if uv[l] {
                    self.surface(&ray, &hit)
                } else {
                    self.surface_geometry(&ray, &hit)
                };
                out.set(l, &s);
            }
        }
    }

    /// World-space bounds, or `None` for unbounded shapes (infinite planes), which stay outside
    /// any bounding volume hierarchy.
    fn bounds(&self) -> Option<Aabb> {
        None
    }

    /// Whether anything is hit with `0 < t < t_max` (shadow rays). Override when cheaper.
    fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.intersect(ray, t_max).is_some()
    }

    /// [`Shape::occluded`] for the rays of a bundle (the shadow rays of one shading point):
    /// sets `done[i]` for every ray `i < bundle.len()` not yet `done` that is occluded, with
    /// exactly the answers of `occluded` ray by ray. Override when the shared origin saves
    /// work (spheres and planes compute their origin terms once and test the lanes in SIMD).
    fn occluded_bundle(&self, bundle: &RayBundle, t_max: f64, done: &mut LaneMask) {
        occluded_each(
            bundle.len(),
            |l| bundle.ray(l),
            done,
            |r| self.occluded(r, t_max),
        );
    }

    /// [`Shape::occluded`] for the rays of a packet (own origins): sets `done[l]` for every
    /// ray `l < packet.len()` not yet `done` that is occluded, exactly as `occluded` ray by
    /// ray. Override to test the lanes in SIMD.
    fn occluded_packet(&self, packet: &RayPacket, t_max: f64, done: &mut LaneMask) {
        occluded_each(
            packet.len(),
            |l| packet.ray(l),
            done,
            |r| self.occluded(r, t_max),
        );
    }

    /// Whether no ray from `origin` with a direction in `dirs` can hit with `0 < t < t_max`
    /// (so whole groups of rays, such as a tile's camera rays, skip the shape). Must be
    /// conservative: `true` only where [`Shape::intersect`] would miss every such ray. The
    /// default never culls.
    fn misses_cone(&self, origin: DVec3, dirs: &DirBox, t_max: f64) -> bool {
        let _ = (origin, dirs, t_max);
        false
    }

    /// Whether no segment from a point of box `from` to a point of box `to` meets the shape
    /// (so a group of shadow rays, from a tile's hit points to one light, skips it). Must be
    /// conservative, as [`Shape::misses_cone`]. The default never culls.
    fn misses_segments(&self, from: &DirBox, to: &DirBox) -> bool {
        let _ = (from, to);
        false
    }

    /// [`Shape::intersect`] for each ray `l < bundle.len()` of a bundle: `out.hit[l]` and, for
    /// hits, `out.t[l]`, `out.param[l]`, `out.sub[l]`, exactly as `intersect` gives them
    /// (lanes past `len` are not hits). Override to test the lanes in SIMD.
    fn intersect_bundle(&self, bundle: &RayBundle, t_max: f64, out: &mut LaneHits) {
        for l in 0..LANES {
            out.hit[l] = false;
            if l < bundle.len()
                && let Some(h) = self.intersect(&bundle.ray(l), t_max)
            {
                out.set(l, &h);
            }
        }
    }

    /// [`Shape::intersect`] for each ray `l < packet.len()` of a packet (own origins), as
    /// [`Shape::intersect_bundle`] gives them. Override to test the lanes in SIMD.
    fn intersect_packet(&self, packet: &RayPacket, t_max: f64, out: &mut LaneHits) {
        for l in 0..LANES {
            out.hit[l] = false;
            if l < packet.len()
                && let Some(h) = self.intersect(&packet.ray(l), t_max)
            {
                out.set(l, &h);
            }
        }
    }

    /// [`Shape::intersect`] that also counts its work, for statistics and heat maps. The
    /// default counts one primitive test; shapes with inner structure (meshes) count nodes.
    fn intersect_counted(
        &self,
        ray: &Ray,
        t_max: f64,
        cost: &mut TraversalCost,
    ) -> Option<ShapeHit> {
        cost.primitives += 1;
        self.intersect(ray, t_max)
    }
}

/// Work done by counted queries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct TraversalCost {
    /// BVH nodes visited (top level and inside meshes).
    pub bvh_nodes: u64,
    /// Primitive tests (a mesh's triangles count one each).
    pub primitives: u64,
}

impl TraversalCost {
    /// Adds `other` into `self`.
    pub fn add(&mut self, other: &TraversalCost) {
        self.bvh_nodes += other.bvh_nodes;
        self.primitives += other.primitives;
    }
}

/// A type-erased table of primitives of one kind, each tagged with the scene object it
/// belongs to. The engine holds `Box<dyn ShapeSet>`; plugins normally use [`ShapeTable`].
pub trait ShapeSet: Send + Sync {
    /// Short kind name for statistics and dumps (`"sphere"`).
    fn kind(&self) -> &'static str;
    /// Number of primitives.
    fn len(&self) -> usize;
    /// True when the table holds no primitive.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Intersect primitive `prim` only.
    fn intersect_prim(&self, prim: u32, ray: &Ray, t_max: f64) -> Option<ShapeHit>;
    /// Any hit on primitive `prim` only.
    fn occluded_prim(&self, prim: u32, ray: &Ray, t_max: f64) -> bool;
    /// [`ShapeSet::intersect_prim`], counting its work.
    fn intersect_prim_counted(
        &self,
        prim: u32,
        ray: &Ray,
        t_max: f64,
        cost: &mut TraversalCost,
    ) -> Option<ShapeHit>;
    /// Surface data of a hit on `prim`.
    fn surface(&self, prim: u32, ray: &Ray, hit: &ShapeHit) -> SurfaceHit;
    /// Surface data without texture coordinates ([`Shape::surface_geometry`]).
    fn surface_geometry(&self, prim: u32, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.surface(prim, ray, hit)
    }
    /// [`ShapeSet::surface`] (with `uv`) or [`ShapeSet::surface_geometry`] written into
    /// `out`: the shape writes the fields in place, where a returned value would be copied
    /// after the call in wider pieces than it was written (a store-forwarding stall).
    fn surface_to(&self, prim: u32, ray: &Ray, hit: &ShapeHit, uv: bool, out: &mut SurfaceHit) {
        *out = if uv {
            self.surface(prim, ray, hit)
        } else {
            self.surface_geometry(prim, ray, hit)
        };
    }
    /// [`ShapeSet::surface_to`] for every lane `l` of a batched query's result with
    /// `lanes[l]` (a hit on this table), into `out[l]`, with texture coordinates where
    /// `uv[l]`. The default goes lane by lane; [`ShapeTable`] calls its shape directly.
    fn surface_packet(
        &self,
        packet: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        uv: &LaneMask,
        out: &mut SurfaceLanes,
    ) {
        for l in 0..LANES {
            if lanes[l] {
                let mut s = SurfaceHit::default();
                self.surface_to(hits.prim[l], &packet.ray(l), &hits.hit(l), uv[l], &mut s);
                out.set(l, &s);
            }
        }
    }
    /// Bounds of `prim` (`None`: unbounded).
    fn bounds(&self, prim: u32) -> Option<Aabb>;
    /// The scene object (material slot) of `prim`.
    fn object(&self, prim: u32) -> u32;

    /// Offers the primitives `prims` (in order) to `best` as table `set`: each is tested
    /// below `next_up` of the best `t` so far (`t_max` before any hit) and replaces `best`
    /// where [`better`] says so, exactly as one call per primitive would. Returns whether
    /// `best` changed. The top-level BVH calls this once per leaf and table (dynamic dispatch
    /// per group of primitives, never per primitive); the loop is compiled for each
    /// implementation, so [`ShapeTable`]'s calls its shapes directly.
    fn closest_among(
        &self,
        set: u32,
        prims: &[u32],
        ray: &Ray,
        t_max: f64,
        best: &mut Option<SceneHit>,
    ) -> bool {
        offer_each(self, set, prims, t_max, best, |table, p, limit| {
            table.intersect_prim(p, ray, limit)
        })
    }

    /// [`ShapeSet::closest_among`], counting its work ([`ShapeSet::intersect_prim_counted`]).
    fn closest_among_counted(
        &self,
        set: u32,
        prims: &[u32],
        ray: &Ray,
        t_max: f64,
        best: &mut Option<SceneHit>,
        cost: &mut TraversalCost,
    ) -> bool {
        offer_each(self, set, prims, t_max, best, |table, p, limit| {
            table.intersect_prim_counted(p, ray, limit, cost)
        })
    }

    /// Whether any of the primitives `prims` is hit with `0 < t < t_max` (one call per leaf
    /// and table, as [`ShapeSet::closest_among`]).
    fn occluded_among(&self, prims: &[u32], ray: &Ray, t_max: f64) -> bool {
        prims.iter().any(|&p| self.occluded_prim(p, ray, t_max))
    }

    /// Closest hit over every primitive with `t <= t_max`: `(prim, hit)`. Equal `t` goes to the
    /// lower object id. Override with a monomorphic loop (as [`ShapeTable`] does).
    fn closest(&self, ray: &Ray, t_max: f64) -> Option<(u32, ShapeHit)> {
        let mut best: Option<(u32, ShapeHit)> = None;
        let mut t_best = t_max;
        for prim in 0..self.len() as u32 {
            if let Some(h) = self.intersect_prim(prim, ray, next_up(t_best))
                && better(
                    h.t,
                    self.object(prim),
                    best.map(|(p, b)| (b.t, self.object(p))),
                    t_max,
                )
            {
                t_best = h.t;
                best = Some((prim, h));
            }
        }
        best
    }

    /// Whether any primitive is hit with `0 < t < t_max`.
    fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        (0..self.len() as u32).any(|p| self.occluded_prim(p, ray, t_max))
    }

    /// [`Shape::occluded_bundle`] over every primitive.
    fn occluded_bundle(&self, bundle: &RayBundle, t_max: f64, done: &mut LaneMask) {
        occluded_each(
            bundle.len(),
            |l| bundle.ray(l),
            done,
            |r| self.occluded(r, t_max),
        );
    }

    /// [`Shape::occluded_packet`] over every primitive.
    fn occluded_packet(&self, packet: &RayPacket, t_max: f64, done: &mut LaneMask) {
        occluded_each(
            packet.len(),
            |l| packet.ray(l),
            done,
            |r| self.occluded(r, t_max),
        );
    }

    /// Whether every primitive misses every ray from `origin` with a direction in `dirs`
    /// ([`Shape::misses_cone`]); the default never culls.
    fn misses_cone(&self, origin: DVec3, dirs: &DirBox, t_max: f64) -> bool {
        let _ = (origin, dirs, t_max);
        false
    }

    /// Whether every primitive misses every segment from box `from` to box `to`
    /// ([`Shape::misses_segments`]); the default never culls.
    fn misses_segments(&self, from: &DirBox, to: &DirBox) -> bool {
        let _ = (from, to);
        false
    }

    /// Whether [`ShapeSet::occluded_packet`] tests the lanes together ([`Shape::PACKET_LANES`]).
    fn packet_lanes(&self) -> bool {
        false
    }

    /// Merges this table's closest hit of every `active` ray of `bundle` into `best` (as
    /// table `set`): afterwards each lane holds what per-ray queries of every table so far
    /// would hold, the least `(t, object)` with `t < t_max`, the first one offered on a tie.
    /// The default asks [`ShapeSet::closest`] ray by ray; [`ShapeTable`] tests each primitive
    /// on the whole bundle ([`Shape::intersect_bundle`]) into `scratch` (the caller's, made
    /// once: making one per call cost a memset per table and bundle).
    fn closest_bundle(
        &self,
        bundle: &RayBundle,
        set: u32,
        t_max: f64,
        active: &LaneMask,
        best: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        let _ = scratch;
        closest_each(
            self,
            bundle.len(),
            |l| bundle.ray(l),
            set,
            t_max,
            active,
            best,
        );
    }

    /// [`ShapeSet::closest_bundle`] for a packet (own origins). The default asks
    /// [`ShapeSet::closest`] ray by ray; [`ShapeTable`] tests each primitive on the whole
    /// packet ([`Shape::intersect_packet`]).
    fn closest_packet(
        &self,
        packet: &RayPacket,
        set: u32,
        t_max: f64,
        active: &LaneMask,
        best: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        let _ = scratch;
        closest_each(
            self,
            packet.len(),
            |l| packet.ray(l),
            set,
            t_max,
            active,
            best,
        );
    }
}

/// The loop of [`ShapeSet::closest_among`]: `intersect(table, prim, limit)` tests one
/// primitive below `limit`.
#[inline(always)]
fn offer_each<T: ShapeSet + ?Sized>(
    table: &T,
    set: u32,
    prims: &[u32],
    t_max: f64,
    best: &mut Option<SceneHit>,
    mut intersect: impl FnMut(&T, u32, f64) -> Option<ShapeHit>,
) -> bool {
    let mut won = false;
    for &prim in prims {
        let limit = best.map_or(t_max, |b| next_up(b.hit.t));
        let Some(hit) = intersect(table, prim, limit) else {
            continue;
        };
        let object = table.object(prim);
        if better(hit.t, object, best.map(|b| (b.hit.t, b.object)), t_max) {
            *best = Some(SceneHit {
                set,
                prim,
                object,
                hit,
            });
            won = true;
        }
    }
    won
}

/// The per-ray default of the batched closest-hit queries: each `active` lane `l < len`
/// offers `set.closest(ray(l))` (below its best so far) to `best`.
#[inline]
fn closest_each<T: ShapeSet + ?Sized>(
    table: &T,
    len: usize,
    ray: impl Fn(usize) -> Ray,
    set: u32,
    t_max: f64,
    active: &LaneMask,
    best: &mut BundleHits,
) {
    for l in 0..len {
        if !active[l] {
            continue;
        }
        let limit = if best.found[l] {
            next_up(best.t[l])
        } else {
            t_max
        };
        if let Some((prim, h)) = table.closest(&ray(l), limit) {
            best.offer(l, t_max, set, prim, table.object(prim), &h);
        }
    }
}

/// The per-ray default of the batched shadow queries: lane `l < len` not yet `done` gets
/// `occluded(ray(l))`.
#[inline]
fn occluded_each(
    len: usize,
    ray: impl Fn(usize) -> Ray,
    done: &mut LaneMask,
    occluded: impl Fn(&Ray) -> bool,
) {
    for (l, done) in done.iter_mut().enumerate().take(len) {
        if !*done {
            *done = occluded(&ray(l));
        }
    }
}

/// The next float above `t` (identity for infinities): lets `intersect(.., next_up(t))` report
/// hits at exactly `t`, so that ties can be broken by object id.
#[inline]
#[must_use]
pub fn next_up(t: f64) -> f64 {
    if t.is_finite() { t.next_up() } else { t }
}

/// Whether a hit at `t` on `object` beats the current best `(t, object)`.
#[inline]
#[must_use]
pub fn better(t: f64, object: u32, best: Option<(f64, u32)>, t_max: f64) -> bool {
    match best {
        None => t < t_max,
        Some((bt, bo)) => t < bt || (t == bt && object < bo),
    }
}
