//! The hit records of the table queries: a scene's closest hit ([`SceneHit`]), and the lane
//! records of the batched queries ([`LaneHits`], [`BundleHits`]).

use super::better;
use crate::ShapeHit;
use crate::bundle::{LANES, LaneMask};

/// A hit in the scene: which table, which primitive, the scene object, and the shape's own
/// hit record. The closest-hit queries keep the best one so far in an `Option<SceneHit>`.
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

/// Per-lane results of [`Shape::intersect_bundle`](super::Shape::intersect_bundle).
#[derive(Clone, Debug, Default)]
pub struct LaneHits {
    /// Lane hit.
    pub hit: LaneMask,
    /// `t` of hit lanes.
    pub t: [f64; LANES],
    /// The shape's parameter of hit lanes ([`ShapeHit::param`]).
    pub param: [crate::DVec2; LANES],
    /// Sub-primitive of hit lanes ([`ShapeHit::sub`]).
    pub sub: [u32; LANES],
}

impl LaneHits {
    /// Lane `l` hits with `h`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, h: &ShapeHit) {
        self.hit[l] = true;
        self.t[l] = h.t;
        self.param[l] = h.param;
        self.sub[l] = h.sub;
    }
}

/// The closest hit so far of each ray of a bundle
/// ([`ShapeSet::closest_bundle`](super::ShapeSet::closest_bundle)).
#[derive(Clone, Debug, Default)]
pub struct BundleHits {
    /// Lane has a hit.
    pub found: LaneMask,
    /// Its `t`.
    pub t: [f64; LANES],
    /// Its scene object.
    pub object: [u32; LANES],
    /// Its table.
    pub set: [u32; LANES],
    /// Its primitive in the table.
    pub prim: [u32; LANES],
    /// The shape's parameter ([`ShapeHit::param`]).
    pub param: [crate::DVec2; LANES],
    /// The sub-primitive ([`ShapeHit::sub`]).
    pub sub: [u32; LANES],
}

impl BundleHits {
    /// Lane `l`'s hit as a [`ShapeHit`] (meaningful when `found[l]`).
    #[inline]
    #[must_use]
    pub fn hit(&self, l: usize) -> ShapeHit {
        ShapeHit {
            t: self.t[l],
            param: self.param[l],
            sub: self.sub[l],
        }
    }

    /// Offers hit `h` on `(set, prim, object)` to lane `l`: kept if `(t, object)` is less than
    /// the lane's best (with `t < t_max` for the first).
    #[inline(always)]
    pub fn offer(&mut self, l: usize, t_max: f64, set: u32, prim: u32, object: u32, h: &ShapeHit) {
        let key = self.found[l].then(|| (self.t[l], self.object[l]));
        if better(h.t, object, key, t_max) {
            self.found[l] = true;
            self.t[l] = h.t;
            self.object[l] = object;
            self.set[l] = set;
            self.prim[l] = prim;
            self.param[l] = h.param;
            self.sub[l] = h.sub;
        }
    }

    /// Merges one primitive's lane hits (branch-free, so it vectorises): the same as
    /// [`BundleHits::offer`] lane by lane for the `active` hit lanes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn merge(
        &mut self,
        hits: &LaneHits,
        active: &LaneMask,
        t_max: f64,
        set: u32,
        prim: u32,
        object: u32,
    ) {
        for l in 0..LANES {
            let t = hits.t[l];
            let wins = if self.found[l] {
                t < self.t[l] || (t == self.t[l] && object < self.object[l])
            } else {
                t < t_max
            };
            let take = hits.hit[l] & active[l] & wins;
            self.found[l] |= take;
            self.t[l] = if take { t } else { self.t[l] };
            self.object[l] = if take { object } else { self.object[l] };
            self.set[l] = if take { set } else { self.set[l] };
            self.prim[l] = if take { prim } else { self.prim[l] };
            self.param[l] = if take { hits.param[l] } else { self.param[l] };
            self.sub[l] = if take { hits.sub[l] } else { self.sub[l] };
        }
    }
}
