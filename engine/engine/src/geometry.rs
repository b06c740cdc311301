//! Closest-hit and any-hit queries over all shape tables (per ray here; over bundles and
//! packets in [`batched`]).

mod batched;

pub use batched::TableCull;

use raystage_core::shape::{better, next_up};
use raystage_core::{Ray, ShapeHit, ShapeSet, SurfaceHit, TraversalCost};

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
/// Without a top-level BVH every query scans every table (fastest for a handful of objects);
/// [`SceneGeometry::build_top_level`] adds one over the bounded primitives, and unbounded ones
/// (infinite planes) stay outside it.
pub struct SceneGeometry {
    sets: Vec<Box<dyn ShapeSet>>,
    top: Option<TopLevel>,
}

struct TopLevel {
    bvh: raystage_bvh::Bvh,
    /// `[table, primitive, object]` of each BVH primitive (the object stored so that a
    /// candidate costs one virtual call, not two).
    refs: Vec<[u32; 3]>,
    /// Every unbounded primitive (the counted queries test them one by one).
    unbounded: Vec<(u32, u32)>,
    /// Tables with no bounded primitive (planes): queried whole, one virtual call each.
    unbounded_sets: Vec<u32>,
    /// Unbounded primitives of the other tables.
    unbounded_rest: Vec<(u32, u32)>,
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
        Self { sets, top: None }
    }

    /// Builds the top-level BVH over every bounded primitive.
    pub fn build_top_level(&mut self) -> TopLevelSummary {
        let start = std::time::Instant::now();
        let mut refs = Vec::new();
        let mut unbounded = Vec::new();
        let mut boxes = Vec::new();
        for (si, set) in self.sets.iter().enumerate() {
            for p in 0..set.len() as u32 {
                match set.bounds(p) {
                    Some(b) if !b.is_empty() && b.min.is_finite() && b.max.is_finite() => {
                        refs.push([si as u32, p, set.object(p)]);
                        boxes.push(b);
                    }
                    _ => unbounded.push((si as u32, p)),
                }
            }
        }
        let bvh = raystage_bvh::Bvh::build(&conservative_boxes(&boxes));
        let build_seconds = start.elapsed().as_secs_f64();
        let st = bvh.stats();
        let summary = TopLevelSummary {
            bounded: refs.len(),
            unbounded: unbounded.len(),
            build_seconds,
            nodes: st.nodes,
            leaves: st.leaves,
            max_depth: st.max_depth,
            sah_cost: st.sah_cost,
            leaf_sizes: st.leaf_size_histogram,
            bytes: st.bytes_total,
        };
        let whole = |s: u32| {
            let n = self.sets[s as usize].len();
            unbounded.iter().filter(|u| u.0 == s).count() == n
        };
        let mut unbounded_sets: Vec<u32> = unbounded.iter().map(|u| u.0).collect();
        unbounded_sets.dedup();
        unbounded_sets.retain(|&s| whole(s));
        let unbounded_rest = unbounded
            .iter()
            .copied()
            .filter(|u| !unbounded_sets.contains(&u.0))
            .collect();
        self.top = Some(TopLevel {
            bvh,
            refs,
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
        for &(s, p) in &top.unbounded_rest {
            let object = self.sets[s as usize].object(p);
            self.offer(s, p, object, ray, t_max, best);
        }
        let r32 = raystage_bvh::Ray::new(ray.origin.as_vec3(), ray.dir.as_vec3());
        let start = best.map_or(t_max, |b| b.hit.t);
        top.bvh.traverse(&r32, up32(start), |i, _| {
            let [s, p, object] = top.refs[i as usize];
            self.offer(s, p, object, ray, t_max, best)
                .then(|| up32(best.map_or(t_max, |b| b.hit.t)))
        });
    }

    /// Tests one primitive; replaces `best` and returns true if it is closer.
    #[inline]
    fn offer(
        &self,
        s: u32,
        p: u32,
        object: u32,
        ray: &Ray,
        t_max: f64,
        best: &mut Option<SceneHit>,
    ) -> bool {
        self.offer_with(s, p, object, t_max, best, |set, limit| {
            set.intersect_prim(p, ray, limit)
        })
    }

    /// [`SceneGeometry::offer`] with the primitive test given (plain or counted).
    #[inline]
    fn offer_with(
        &self,
        s: u32,
        p: u32,
        object: u32,
        t_max: f64,
        best: &mut Option<SceneHit>,
        intersect: impl FnOnce(&dyn ShapeSet, f64) -> Option<ShapeHit>,
    ) -> bool {
        let set = &*self.sets[s as usize];
        let limit = best.map_or(t_max, |b| next_up(b.hit.t));
        let Some(h) = intersect(set, limit) else {
            return false;
        };
        let win = better(h.t, object, best.map(|b| (b.hit.t, b.object)), t_max);
        if win {
            *best = Some(SceneHit {
                set: s,
                prim: p,
                object,
                hit: h,
            });
        }
        win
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
        let offer = |s: u32, p: u32, best: &mut Option<SceneHit>, cost: &mut TraversalCost| {
            let object = self.sets[s as usize].object(p);
            self.offer_with(s, p, object, t_max, best, |set, limit| {
                set.intersect_prim_counted(p, ray, limit, cost)
            })
        };
        match &self.top {
            Some(top) => {
                for &(s, p) in &top.unbounded {
                    offer(s, p, &mut best, cost);
                }
                let r32 = raystage_bvh::Ray::new(ray.origin.as_vec3(), ray.dir.as_vec3());
                let start = best.map_or(t_max, |b| b.hit.t);
                top.bvh.traverse(&r32, up32(start), |i, _| {
                    cost.bvh_nodes += 1; // the top level counts the leaf entries it reaches
                    let [s, p, _] = top.refs[i as usize];
                    offer(s, p, &mut best, cost).then(|| up32(best.map_or(t_max, |b| b.hit.t)))
                });
            }
            None => {
                for (s, set) in self.sets.iter().enumerate() {
                    for p in 0..set.len() as u32 {
                        offer(s as u32, p, &mut best, cost);
                    }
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
        if top
            .unbounded_rest
            .iter()
            .any(|&(s, p)| self.sets[s as usize].occluded_prim(p, ray, t_max))
        {
            return true;
        }
        let r32 = raystage_bvh::Ray::new(ray.origin.as_vec3(), ray.dir.as_vec3());
        top.bvh.traverse_any(&r32, up32(t_max), |i, _| {
            let [s, p, _] = top.refs[i as usize];
            self.sets[s as usize].occluded_prim(p, ray, t_max)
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
