//! Closest-hit and any-hit queries over all shape tables (per ray here; over bundles and
//! packets in [`batched`]).

mod batched;

pub use batched::TableCull;

pub use raystage_core::SceneHit;
use raystage_core::shape::{better, next_up};
use raystage_core::{Ray, ShapeSet, SurfaceHit, TraversalCost};

/// The scene's geometry for ray queries; built by the link stage from the shape tables.
/// Without a top-level BVH every query scans every table (fastest for a handful of objects);
/// [`SceneGeometry::build_top_level`] adds one over the bounded primitives, and unbounded ones
/// (infinite planes) stay outside it. Every query calls a table once for a group of its
/// primitives (a whole table, or a top-level leaf's primitives of that table), never once
/// per primitive.
pub struct SceneGeometry {
    sets: Vec<Box<dyn ShapeSet>>,
    top: Option<TopLevel>,
    /// `0, 1, 2, ...` up to the longest table: a whole table as a primitive list.
    all: Vec<u32>,
}

/// Primitives `start..end` of a primitive list, all of table `set`.
#[derive(Clone, Copy, Debug)]
struct Group {
    set: u32,
    start: u32,
    end: u32,
}

impl Group {
    #[inline]
    fn of<'a>(&self, prims: &'a [u32]) -> &'a [u32] {
        &prims[self.start as usize..self.end as usize]
    }
}

struct TopLevel {
    /// Over the bounded primitives, grouped by table: each leaf is one run per table.
    bvh: raystage_bvh::Bvh,
    /// The table's primitive at each BVH position ([`raystage_bvh::Bvh::order`]), so a run
    /// is a slice of it.
    prims: Vec<u32>,
    /// Unbounded primitives, table by table (in table and primitive order).
    unbounded_prims: Vec<u32>,
    /// Every table's unbounded primitives (the counted queries test them so).
    unbounded: Vec<Group>,
    /// Tables with no bounded primitive (planes): queried whole, one virtual call each.
    unbounded_sets: Vec<u32>,
    /// The unbounded primitives of the other tables.
    unbounded_rest: Vec<Group>,
}

/// What building the top-level BVH did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TopLevelSummary {
    /// Primitives in the BVH.
    pub bounded: usize,
    /// Primitives kept outside (no bounds).
    pub unbounded: usize,
    /// Build time in seconds.
    pub build_seconds: f64,
    /// Nodes of the tree.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Longest root-to-leaf path.
    pub max_depth: usize,
    /// SAH cost relative to the root box.
    pub sah_cost: f64,
    /// `leaf_sizes[k]` = leaves holding k primitives.
    pub leaf_sizes: Vec<usize>,
    /// Bytes of the tree.
    pub bytes: usize,
}

/// f32 boxes that contain the f64 ones, widened so that the f32 rounding of a ray cannot make
/// the box test reject a primitive the exact f64 test would hit.
fn conservative_boxes(boxes: &[raystage_core::Aabb]) -> Vec<raystage_bvh::Aabb> {
    let magnitude = boxes
        .iter()
        .map(|b| b.min.abs().max(b.max.abs()).max_element())
        .fold(1.0f64, f64::max);
    // A ray converted to f32 is off by about 2^-24 of its coordinates; allow 64x that.
    let pad = magnitude * 2f64.powi(-18);
    boxes
        .iter()
        .map(|b| {
            let lo = (b.min - pad).as_vec3();
            let hi = (b.max + pad).as_vec3();
            raystage_bvh::Aabb::new(lo.map(f32::next_down), hi.map(f32::next_up))
        })
        .collect()
}

#[inline]
fn up32(t: f64) -> f32 {
    let f = t as f32;
    if f.is_finite() { f.next_up() } else { f }
}

impl SceneGeometry {
    /// Geometry over these tables (in table order).
    #[must_use]
    pub fn new(sets: Vec<Box<dyn ShapeSet>>) -> Self {
        let longest = sets.iter().map(|s| s.len()).max().unwrap_or(0);
        Self {
            sets,
            top: None,
            all: (0..longest as u32).collect(),
        }
    }

    /// Builds the top-level BVH over every bounded primitive.
    pub fn build_top_level(&mut self) -> TopLevelSummary {
        let start = std::time::Instant::now();
        // `(table, primitive)` of each BVH primitive.
        let mut refs = Vec::new();
        let mut unbounded_prims = Vec::new();
        let mut unbounded = Vec::new();
        let mut boxes = Vec::new();
        for (si, set) in self.sets.iter().enumerate() {
            let first = unbounded_prims.len() as u32;
            for p in 0..set.len() as u32 {
                match set.bounds(p) {
                    Some(b) if !b.is_empty() && b.min.is_finite() && b.max.is_finite() => {
                        refs.push((si as u32, p));
                        boxes.push(b);
                    }
                    _ => unbounded_prims.push(p),
                }
            }
            let end = unbounded_prims.len() as u32;
            if end > first {
                unbounded.push(Group {
                    set: si as u32,
                    start: first,
                    end,
                });
            }
        }
        let bvh =
            raystage_bvh::Bvh::build_grouped(&conservative_boxes(&boxes), |i| refs[i as usize].0);
        let prims = bvh.order().iter().map(|&i| refs[i as usize].1).collect();
        let build_seconds = start.elapsed().as_secs_f64();
        let st = bvh.stats();
        let summary = TopLevelSummary {
            bounded: refs.len(),
            unbounded: unbounded_prims.len(),
            build_seconds,
            nodes: st.nodes,
            leaves: st.leaves,
            max_depth: st.max_depth,
            sah_cost: st.sah_cost,
            leaf_sizes: st.leaf_size_histogram,
            bytes: st.bytes_total,
        };
        let whole = |g: &Group| (g.end - g.start) as usize == self.sets[g.set as usize].len();
        let unbounded_sets = unbounded
            .iter()
            .filter(|g| whole(g))
            .map(|g| g.set)
            .collect();
        let unbounded_rest = unbounded.iter().copied().filter(|g| !whole(g)).collect();
        self.top = Some(TopLevel {
            bvh,
            prims,
            unbounded_prims,
            unbounded,
            unbounded_sets,
            unbounded_rest,
        });
        summary
    }

    /// Whether queries go through a top-level BVH.
    #[must_use]
    pub fn has_top_level(&self) -> bool {
        self.top.is_some()
    }

    /// Whether [`SceneGeometry::occluded_packet`] tests packets in SIMD lanes: no top level,
    /// and every table batches ([`ShapeSet::packet_lanes`]). Otherwise packets go ray by ray
    /// and batching shadow rays only costs.
    #[must_use]
    pub fn packets_pay_off(&self) -> bool {
        // With a top level the BVH part goes ray by ray: measured, the lane path then cost
        // `pyramid` 1-8% even with its planes in lanes.
        self.top.is_none() && self.sets.iter().all(|s| s.packet_lanes())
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
    ///
    /// The validity test is inlined into the caller, where the ray's components are still in
    /// registers: done in the callee, it reloaded them (two at a time) right after the caller
    /// had stored them one at a time, which stalled store forwarding on every secondary ray.
    #[inline(always)]
    #[must_use]
    pub fn closest(&self, ray: &Ray, t_max: f64) -> Option<SceneHit> {
        let mut hit = None;
        self.closest_to(ray, t_max, &mut hit);
        hit
    }

    /// [`SceneGeometry::closest`] written to `out`: the queries write the result's fields
    /// straight into its final place (a hit buffer), where returning it by value had them
    /// written to a temporary and copied in wider pieces at once (a store-forwarding stall).
    #[inline(always)]
    pub fn closest_to(&self, ray: &Ray, t_max: f64, out: &mut Option<SceneHit>) {
        if !ray.is_valid() {
            *out = None;
            return;
        }
        match &self.top {
            Some(top) => self.closest_top(top, ray, t_max, out),
            None => self.closest_flat(ray, t_max, out),
        }
    }

    /// [`SceneGeometry::closest`] over every table (no top level), for a valid ray.
    fn closest_flat(&self, ray: &Ray, t_max: f64, out: &mut Option<SceneHit>) {
        *out = None;
        for si in 0..self.sets.len() {
            self.offer_set(si, ray, t_max, out);
        }
    }

    /// Merges table `si`'s closest hit into `best`.
    #[inline]
    fn offer_set(&self, si: usize, ray: &Ray, t_max: f64, best: &mut Option<SceneHit>) {
        let set = &self.sets[si];
        let limit = best.map_or(t_max, |b| next_up(b.hit.t));
        let Some((prim, h)) = set.closest(ray, limit) else {
            return;
        };
        let object = set.object(prim);
        if better(h.t, object, best.map(|b| (b.hit.t, b.object)), t_max) {
            *best = Some(SceneHit {
                set: si as u32,
                prim,
                object,
                hit: h,
            });
        }
    }

    /// [`SceneGeometry::closest`] through the top-level BVH. Out of line: the traversal's
    /// stack must not enlarge the frames of the shading recursion.
    #[inline(never)]
    fn closest_top(&self, top: &TopLevel, ray: &Ray, t_max: f64, best: &mut Option<SceneHit>) {
        *best = None;
        for &s in &top.unbounded_sets {
            self.offer_set(s as usize, ray, t_max, best);
        }
        self.closest_top_rest(top, ray, t_max, best);
    }

    /// The part of [`SceneGeometry::closest_top`] after the unbounded tables: the other
    /// unbounded primitives, then the BVH, starting from `best`.
    #[inline]
    fn closest_top_rest(&self, top: &TopLevel, ray: &Ray, t_max: f64, best: &mut Option<SceneHit>) {
        for g in &top.unbounded_rest {
            let set = &self.sets[g.set as usize];
            set.closest_among(g.set, g.of(&top.unbounded_prims), ray, t_max, best);
        }
        let r32 = raystage_bvh::Ray::new(ray.origin.as_vec3(), ray.dir.as_vec3());
        let start = best.map_or(t_max, |b| b.hit.t);
        top.bvh.traverse_groups(&r32, up32(start), |s, run, _| {
            self.sets[s as usize]
                .closest_among(s, &top.prims[run], ray, t_max, best)
                .then(|| up32(best.map_or(t_max, |b| b.hit.t)))
        });
    }

    /// [`SceneGeometry::closest`] that counts the work: top-level BVH candidates and what each
    /// primitive reports (mesh BVH nodes). Slower; for statistics and heat maps.
    #[must_use]
    pub fn closest_counted(
        &self,
        ray: &Ray,
        t_max: f64,
        cost: &mut TraversalCost,
    ) -> Option<SceneHit> {
        if !ray.is_valid() {
            return None;
        }
        let mut best: Option<SceneHit> = None;
        let offer = |s: u32, prims: &[u32], best: &mut Option<SceneHit>, cost: &mut _| {
            self.sets[s as usize].closest_among_counted(s, prims, ray, t_max, best, cost)
        };
        match &self.top {
            Some(top) => {
                for g in &top.unbounded {
                    offer(g.set, g.of(&top.unbounded_prims), &mut best, cost);
                }
                let r32 = raystage_bvh::Ray::new(ray.origin.as_vec3(), ray.dir.as_vec3());
                let start = best.map_or(t_max, |b| b.hit.t);
                top.bvh.traverse_groups(&r32, up32(start), |s, run, _| {
                    let prims = &top.prims[run];
                    // The top level counts the leaf entries it reaches.
                    cost.bvh_nodes += prims.len() as u64;
                    offer(s, prims, &mut best, cost).then(|| up32(best.map_or(t_max, |b| b.hit.t)))
                });
            }
            None => {
                for (s, set) in self.sets.iter().enumerate() {
                    offer(s as u32, &self.all[..set.len()], &mut best, cost);
                }
            }
        }
        best
    }

    /// Whether anything is hit with `0 < t < t_max`.
    /// The validity test is inlined into the caller, as for [`SceneGeometry::closest`].
    #[inline(always)]
    #[must_use]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        if !ray.is_valid() {
            return false;
        }
        match &self.top {
            Some(top) => self.occluded_top(top, ray, t_max),
            None => self.occluded_flat(ray, t_max),
        }
    }

    /// [`SceneGeometry::occluded`] over every table (no top level), for a valid ray.
    fn occluded_flat(&self, ray: &Ray, t_max: f64) -> bool {
        self.sets.iter().any(|set| set.occluded(ray, t_max))
    }

    /// [`SceneGeometry::occluded`] through the top-level BVH (out of line, as `closest_top`).
    #[inline(never)]
    fn occluded_top(&self, top: &TopLevel, ray: &Ray, t_max: f64) -> bool {
        top.unbounded_sets
            .iter()
            .any(|&s| self.sets[s as usize].occluded(ray, t_max))
            || self.occluded_top_rest(top, ray, t_max)
    }

    /// The part of [`SceneGeometry::occluded_top`] after the unbounded tables: the other
    /// unbounded primitives, then the BVH.
    #[inline]
    fn occluded_top_rest(&self, top: &TopLevel, ray: &Ray, t_max: f64) -> bool {
        if top.unbounded_rest.iter().any(|g| {
            self.sets[g.set as usize].occluded_among(g.of(&top.unbounded_prims), ray, t_max)
        }) {
            return true;
        }
        let r32 = raystage_bvh::Ray::new(ray.origin.as_vec3(), ray.dir.as_vec3());
        top.bvh.traverse_groups_any(&r32, up32(t_max), |s, run, _| {
            self.sets[s as usize].occluded_among(&top.prims[run], ray, t_max)
        })
    }

    /// [`SceneGeometry::surface`] (with `uv`) or [`SceneGeometry::surface_geometry`],
    /// written into `out` ([`ShapeSet::surface_to`]).
    #[inline]
    pub fn surface_to(&self, ray: &Ray, hit: &SceneHit, uv: bool, out: &mut SurfaceHit) {
        self.sets[hit.set as usize].surface_to(hit.prim, ray, &hit.hit, uv, out);
    }

    /// Surface data of a hit without texture coordinates (cheaper for some shapes).
    #[must_use]
    pub fn surface_geometry(&self, ray: &Ray, hit: &SceneHit) -> SurfaceHit {
        self.sets[hit.set as usize].surface_geometry(hit.prim, ray, &hit.hit)
    }

    /// Surface data of a hit.
    #[must_use]
    pub fn surface(&self, ray: &Ray, hit: &SceneHit) -> SurfaceHit {
        self.sets[hit.set as usize].surface(hit.prim, ray, &hit.hit)
    }
}

#[cfg(test)]
mod tests;
