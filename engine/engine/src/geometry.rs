//! Closest-hit and any-hit queries over all shape tables.

use raystage_core::shape::{better, next_up};
use raystage_core::{
    BundleHits, DVec3, DirBox, LANES, LaneHits, LaneMask, Ray, RayBundle, RayPacket, ShapeHit,
    ShapeSet, SurfaceHit, SurfaceLanes, TraversalCost,
};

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

impl SceneHit {
    /// Lane `l`'s hit of a bundle query, if it has one.
    #[inline]
    #[must_use]
    pub fn from_lane(hits: &BundleHits, l: usize) -> Option<Self> {
        hits.found[l].then(|| Self {
            set: hits.set[l],
            prim: hits.prim[l],
            object: hits.object[l],
            hit: hits.hit(l),
        })
    }

    /// Writes the hit (or its absence) into lane `l` of `hits`.
    #[inline]
    pub fn to_lane(hit: &Option<Self>, hits: &mut BundleHits, l: usize) {
        hits.found[l] = hit.is_some();
        if let Some(h) = hit {
            hits.t[l] = h.hit.t;
            hits.object[l] = h.object;
            hits.set[l] = h.set;
            hits.prim[l] = h.prim;
            hits.param[l] = h.hit.param;
            hits.sub[l] = h.hit.sub;
        }
    }
}

/// Shape tables a group of rays skips ([`SceneGeometry::cone_cull`]): bit `i` for table `i`
/// (tables past 64 are never culled).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TableCull(u64);

impl TableCull {
    /// Nothing culled.
    pub const NONE: Self = Self(0);

    /// Whether table `i` is culled.
    #[inline]
    #[must_use]
    pub fn skips(self, i: usize) -> bool {
        i < 64 && self.0 >> i & 1 != 0
    }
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

    /// [`SceneGeometry::closest`] for each ray of a bundle, written to `out` lane by lane
    /// (lanes at or past `bundle.len()` and invalid rays get none): exactly the per-ray
    /// answers. Without a top level each table tests the whole bundle
    /// ([`ShapeSet::closest_bundle`]: origin terms shared, SIMD lanes, and whole-bundle culls
    /// such as a sphere outside the rays' cone); with one, the unbounded tables (planes) do,
    /// and the BVH goes ray by ray. `scratch` holds each primitive's lane hits (the caller
    /// makes it once for many queries).
    pub fn closest_bundle(
        &self,
        bundle: &RayBundle,
        t_max: f64,
        out: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        self.closest_bundle_culled(bundle, t_max, TableCull::NONE, out, scratch);
    }

    /// The tables that miss every ray from `origin` with a direction in `dirs` and
    /// `0 < t < t_max` ([`ShapeSet::misses_cone`]): a tile's camera rays ask once, and their
    /// bundles then skip those tables ([`SceneGeometry::closest_bundle_culled`]).
    #[must_use]
    pub fn cone_cull(&self, origin: DVec3, dirs: &DirBox, t_max: f64) -> TableCull {
        let mut cull = TableCull::NONE;
        for (si, set) in self.sets.iter().enumerate().take(64) {
            if set.misses_cone(origin, dirs, t_max) {
                cull.0 |= 1 << si;
            }
        }
        cull
    }

    /// The tables that miss every segment from a point of `from` to a point of `to`
    /// ([`ShapeSet::misses_segments`]): the shadow rays of a tile's hits toward one light
    /// ask once ([`SceneGeometry::occluded_packet_culled`]).
    #[must_use]
    pub fn segment_cull(&self, from: &DirBox, to: &DirBox) -> TableCull {
        let mut cull = TableCull::NONE;
        for (si, set) in self.sets.iter().enumerate().take(64) {
            if set.misses_segments(from, to) {
                cull.0 |= 1 << si;
            }
        }
        cull
    }

    /// [`SceneGeometry::closest_bundle`] for a bundle whose rays all lie in a cone that
    /// `cull` came from ([`SceneGeometry::cone_cull`]): the culled tables are not asked.
    pub fn closest_bundle_culled(
        &self,
        bundle: &RayBundle,
        t_max: f64,
        cull: TableCull,
        out: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        let mut active = [false; LANES];
        for (l, a) in active.iter_mut().enumerate() {
            *a = l < bundle.len();
        }
        let skip = skipped_lanes(bundle, &active);
        let active = skip.map(|s| !s);
        out.found = [false; LANES];
        // The whole tables: every table, or with a top level the unbounded ones (planes),
        // whose merge into the bundle's lanes equals per-ray `offer_set`s (the least
        // `(t, object)` wins either way).
        match &self.top {
            None => {
                for (si, set) in self.sets.iter().enumerate() {
                    if !cull.skips(si) {
                        set.closest_bundle(bundle, si as u32, t_max, &active, out, scratch);
                    }
                }
            }
            Some(top) => {
                for &si in &top.unbounded_sets {
                    if !cull.skips(si as usize) {
                        let set = &self.sets[si as usize];
                        set.closest_bundle(bundle, si, t_max, &active, out, scratch);
                    }
                }
                for l in 0..bundle.len() {
                    if active[l] {
                        let mut best = SceneHit::from_lane(out, l);
                        self.closest_top_rest(top, &bundle.ray(l), t_max, &mut best);
                        SceneHit::to_lane(&best, out, l);
                    }
                }
            }
        }
    }

    /// [`SceneGeometry::closest`] for each `active` ray of a packet (own origins), written
    /// to `out` lane by lane (other lanes and invalid rays get none): exactly the per-ray
    /// answers, each table testing the whole packet ([`ShapeSet::closest_packet`]); beside a
    /// top level, the unbounded tables do and the BVH goes ray by ray.
    pub fn closest_packet(
        &self,
        packet: &RayPacket,
        t_max: f64,
        active: &LaneMask,
        out: &mut BundleHits,
        scratch: &mut LaneHits,
    ) {
        let skip = skipped_packet_lanes(packet, active);
        let mut active = skip.map(|s| !s);
        for (l, a) in active.iter_mut().enumerate() {
            *a &= l < packet.len();
        }
        out.found = [false; LANES];
        match &self.top {
            None => {
                for (si, set) in self.sets.iter().enumerate() {
                    set.closest_packet(packet, si as u32, t_max, &active, out, scratch);
                }
            }
            Some(top) => {
                for &si in &top.unbounded_sets {
                    let set = &self.sets[si as usize];
                    set.closest_packet(packet, si, t_max, &active, out, scratch);
                }
                for l in 0..packet.len() {
                    if active[l] {
                        let mut best = SceneHit::from_lane(out, l);
                        self.closest_top_rest(top, &packet.ray(l), t_max, &mut best);
                        SceneHit::to_lane(&best, out, l);
                    }
                }
            }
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

    /// [`SceneGeometry::occluded`] for the `active` rays of a bundle: lane `i` of the result
    /// is whether ray `i` is occluded, exactly as ray by ray (false for inactive lanes and
    /// lanes past `bundle.len()`). Each table tests the whole bundle at once, so origin terms
    /// are shared; with a top-level BVH the unbounded tables do, and the BVH goes ray by ray.
    #[must_use]
    pub fn occluded_bundle(&self, bundle: &RayBundle, t_max: f64, active: &LaneMask) -> LaneMask {
        self.occluded_lanes(
            bundle.len(),
            |l| bundle.ray(l),
            || skipped_lanes(bundle, active),
            |_, set, done| set.occluded_bundle(bundle, t_max, done),
            t_max,
        )
    }

    /// [`SceneGeometry::occluded`] for the `active` rays of a packet (each with its own
    /// origin): lane `l` of the result is whether ray `l` is occluded, exactly as ray by ray
    /// (false for inactive lanes and lanes past `packet.len()`). Without a top level each
    /// table tests the whole packet; with one, the unbounded tables do and the BVH goes ray
    /// by ray.
    #[must_use]
    pub fn occluded_packet(&self, packet: &RayPacket, t_max: f64, active: &LaneMask) -> LaneMask {
        self.occluded_packet_culled(packet, t_max, active, TableCull::NONE)
    }

    /// [`SceneGeometry::occluded_packet`] for rays whose segments all lie in a group that
    /// `cull` came from ([`SceneGeometry::segment_cull`]): the culled tables are not asked.
    #[must_use]
    pub fn occluded_packet_culled(
        &self,
        packet: &RayPacket,
        t_max: f64,
        active: &LaneMask,
        cull: TableCull,
    ) -> LaneMask {
        self.occluded_lanes(
            packet.len(),
            |l| packet.ray(l),
            || skipped_packet_lanes(packet, active),
            |si, set, done| {
                if !cull.skips(si) {
                    set.occluded_packet(packet, t_max, done);
                }
            },
            t_max,
        )
    }

    /// The shared body of the batched shadow queries: the lanes to skip (invalid rays are
    /// never occluded, inactive ones are not asked about) start done, each table tested
    /// whole (every table, or the unbounded ones beside a top level) settles what it
    /// occludes, the BVH takes the remaining lanes ray by ray, and the skipped lanes are
    /// cleared.
    #[inline(always)]
    fn occluded_lanes(
        &self,
        len: usize,
        ray: impl Fn(usize) -> Ray,
        skipped: impl FnOnce() -> LaneMask,
        test: impl Fn(usize, &dyn ShapeSet, &mut LaneMask),
        t_max: f64,
    ) -> LaneMask {
        let skip = skipped();
        let mut out = skip;
        // The whole tables: every table, or with a top level the unbounded ones (planes).
        let whole: &mut dyn Iterator<Item = usize> = match &self.top {
            None => &mut (0..self.sets.len()),
            Some(top) => &mut top.unbounded_sets.iter().map(|&s| s as usize),
        };
        for si in whole {
            if raystage_core::bundle::all_below(&out, len) {
                break;
            }
            test(si, &*self.sets[si], &mut out);
        }
        if let Some(top) = &self.top {
            for l in 0..len {
                if !out[l] {
                    out[l] = self.occluded_top_rest(top, &ray(l), t_max);
                }
            }
        }
        for l in 0..LANES {
            out[l] &= !skip[l];
        }
        out
    }

    /// [`SceneGeometry::surface`] (with `uv`) or [`SceneGeometry::surface_geometry`],
    /// written into `out` ([`ShapeSet::surface_to`]).
    #[inline]
    pub fn surface_to(&self, ray: &Ray, hit: &SceneHit, uv: bool, out: &mut SurfaceHit) {
        self.sets[hit.set as usize].surface_to(hit.prim, ray, &hit.hit, uv, out);
    }

    /// [`SceneGeometry::surface_to`] for every lane `l` of a batched query's result with
    /// `lanes[l]` (texture coordinates where `uv[l]`), into `out[l]`: one call per table the
    /// lanes hit ([`ShapeSet::surface_packet`]).
    pub fn surface_packet(
        &self,
        packet: &RayPacket,
        hits: &BundleHits,
        lanes: &LaneMask,
        uv: &LaneMask,
        out: &mut SurfaceLanes,
    ) {
        let mut left = *lanes;
        while let Some(first) = left.iter().position(|&x| x) {
            let set = hits.set[first];
            let (these, rest) = split_lanes(&left, &hits.set, set);
            self.sets[set as usize].surface_packet(packet, hits, &these, uv, out);
            left = rest;
        }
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

/// The lanes of `left` whose `key` is `k`, and the others of `left`.
#[inline(always)]
#[must_use]
pub fn split_lanes(left: &LaneMask, key: &[u32; LANES], k: u32) -> (LaneMask, LaneMask) {
    let mut these = [false; LANES];
    let mut rest = [false; LANES];
    for l in 0..LANES {
        let same = key[l] == k;
        these[l] = left[l] & same;
        rest[l] = left[l] & !same;
    }
    (these, rest)
}

raystage_core::simd_dispatch!(
    /// [`skipped_lanes_of`] compiled for the widest SIMD the CPU has.
    fn skipped_lanes(bundle: &RayBundle, active: &LaneMask) -> LaneMask => skipped_lanes_of
);

/// Lanes a bundle query leaves out: inactive ones and invalid rays ([`Ray::is_valid`]).
#[inline(always)]
fn skipped_lanes_of(bundle: &RayBundle, active: &LaneMask) -> LaneMask {
    let origin_ok = bundle.origin.is_finite();
    let mut skip = [false; LANES];
    for (i, skip) in skip.iter_mut().enumerate() {
        let d = DVec3::new(bundle.x[i], bundle.y[i], bundle.z[i]);
        let ok = d.is_finite() & (d.length_squared() > 0.0);
        *skip = !(ok & origin_ok & active[i]);
    }
    skip
}

raystage_core::simd_dispatch!(
    /// [`skipped_packet_lanes_of`] compiled for the widest SIMD the CPU has.
    fn skipped_packet_lanes(packet: &RayPacket, active: &LaneMask) -> LaneMask => skipped_packet_lanes_of
);

/// Lanes a packet query leaves out: inactive ones and invalid rays ([`Ray::is_valid`]).
#[inline(always)]
fn skipped_packet_lanes_of(p: &RayPacket, active: &LaneMask) -> LaneMask {
    let mut skip = [false; LANES];
    for (l, skip) in skip.iter_mut().enumerate() {
        let o = DVec3::new(p.ox[l], p.oy[l], p.oz[l]);
        let d = DVec3::new(p.x[l], p.y[l], p.z[l]);
        let ok = o.is_finite() & d.is_finite() & (d.length_squared() > 0.0);
        *skip = !(ok & active[l]);
    }
    skip
}
