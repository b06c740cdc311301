//! The batched queries of [`SceneGeometry`]: bundles (one origin) and packets (own origins)
//! tested table by table in SIMD lanes, their surfaces, and the group culls that let a
//! tile's rays skip whole tables ([`TableCull`]).

use raystage_core::{
    BundleHits, DVec3, DirBox, LANES, LaneHits, LaneMask, Ray, RayBundle, RayPacket, ShapeSet,
    SurfaceLanes,
};

use super::{SceneGeometry, SceneHit};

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

    /// Whether all of the first `n` tables are culled.
    #[inline]
    #[must_use]
    pub fn skips_all(self, n: usize) -> bool {
        n <= 64 && self.0 | u64::MAX.checked_shl(n as u32).unwrap_or(0) == u64::MAX
    }
}

impl SceneGeometry {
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

    /// Whether a culled query asks no table at all: `cull` skips every table and there is
    /// no top level (which a cull never covers).
    #[inline]
    fn asks_nothing(&self, cull: TableCull) -> bool {
        self.top.is_none() && cull.skips_all(self.sets.len())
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
        if self.asks_nothing(cull) {
            // A tile of sky: no lane hits, invalid rays included.
            out.found = [false; LANES];
            return;
        }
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
        if self.asks_nothing(cull) {
            // Nothing is occluded, as `occluded_lanes` would find.
            return [false; LANES];
        }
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
        raystage_core::bundle::for_each_group(lanes, &hits.set, |set, these| {
            self.sets[set as usize].surface_packet(packet, hits, these, uv, out);
        });
    }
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

#[cfg(test)]
mod tests {
    use super::TableCull;

    #[test]
    fn skips_all_needs_every_one_of_the_first_n_tables() {
        let cull = |bits: u64| TableCull(bits);
        assert!(TableCull::NONE.skips_all(0), "no tables: nothing to ask");
        assert!(!TableCull::NONE.skips_all(1));
        assert!(cull(0b11).skips_all(2));
        assert!(!cull(0b10).skips_all(2));
        assert!(cull(0b111).skips_all(2), "culls past n do not matter");
        assert!(cull(u64::MAX).skips_all(64));
        assert!(!cull(u64::MAX >> 1).skips_all(64));
        assert!(!cull(u64::MAX).skips_all(65), "table 64 is never culled");
    }
}
