//! Ray bundles: up to [`LANES`] rays sharing one origin, their directions stored as a
//! structure of arrays so that shapes test them in SIMD lanes with the origin's terms computed
//! once (the shadow rays of one shading point toward one light).

use crate::{DVec3, Ray};

/// Rays per bundle. Lane loops run over all of them (a fixed trip count vectorises without a
/// remainder loop); lanes at or past [`RayBundle::len`] hold finite filler and are ignored.
pub const LANES: usize = 16;

/// Vectors (points, colours) by lane as a structure of arrays: `[x, y, z][lane]`.
pub type Lanes3 = [[f64; LANES]; 3];

/// Per-lane flags of a bundle query: `true` = this ray is settled (occluded, or not to be
/// tested).
pub type LaneMask = [bool; LANES];

/// Rays `origin + t * dir(i)` for `i < len`.
#[derive(Clone, Debug)]
pub struct RayBundle {
    /// The shared origin.
    pub origin: DVec3,
    /// Direction components by lane.
    pub x: [f64; LANES],
    /// See `x`.
    pub y: [f64; LANES],
    /// See `x`.
    pub z: [f64; LANES],
    len: usize,
    /// A box declared to contain every direction ([`RayBundle::declare_bounds`]).
    bounds: Option<DirBox>,
}

/// A box of directions with its centre and half-diagonal (the radius of a ball around the
/// centre that holds the box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirBox {
    /// Lower corner.
    pub lo: DVec3,
    /// Upper corner.
    pub hi: DVec3,
    /// `(lo + hi) / 2`.
    pub centre: DVec3,
    /// `|hi - lo| / 2`.
    pub radius: f64,
}

impl DirBox {
    /// The box `lo..hi` with its centre and half-diagonal.
    #[inline(always)]
    #[must_use]
    pub fn new(lo: DVec3, hi: DVec3) -> Self {
        Self {
            lo,
            hi,
            centre: (lo + hi) * 0.5,
            radius: ((hi - lo) * 0.5).length(),
        }
    }
}

impl RayBundle {
    /// A bundle of `len` rays from `origin` whose directions the caller writes into `x`, `y`
    /// and `z` (all lanes start as zero).
    #[inline]
    #[must_use]
    pub fn new(origin: DVec3, len: usize) -> Self {
        debug_assert!(len <= LANES, "at most {LANES} rays per bundle");
        Self {
            origin,
            x: [0.0; LANES],
            y: [0.0; LANES],
            z: [0.0; LANES],
            len: len.min(LANES),
            bounds: None,
        }
    }

    /// Reuses the bundle for `len` rays from `origin` (the directions and declared bounds
    /// stay as they were).
    #[inline]
    pub fn reset(&mut self, origin: DVec3, len: usize) {
        debug_assert!(len <= LANES, "at most {LANES} rays per bundle");
        self.origin = origin;
        self.len = len.min(LANES);
    }

    /// Declares a box `(min, max)` that contains every direction below `len`, exactly (not
    /// up to rounding), now and after later [`RayBundle::reset`]s: the caller knows it
    /// without looking at the lanes (light points drawn from a cube), and
    /// [`RayBundle::dir_box`] then returns it instead of reducing the lanes.
    #[inline]
    pub fn declare_bounds(&mut self, lo: DVec3, hi: DVec3) {
        self.bounds = Some(DirBox::new(lo, hi));
    }

    /// A bundle from a list of directions (at most [`LANES`]).
    #[must_use]
    pub fn from_dirs(origin: DVec3, dirs: &[DVec3]) -> Self {
        let mut b = Self::new(origin, dirs.len());
        for (i, d) in dirs.iter().take(LANES).enumerate() {
            b.set_dir(i, *d);
        }
        b
    }

    /// Rays in the bundle.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// No rays.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Direction of lane `i`.
    #[inline]
    #[must_use]
    pub fn dir(&self, i: usize) -> DVec3 {
        DVec3::new(self.x[i], self.y[i], self.z[i])
    }

    /// Sets the direction of lane `i`.
    #[inline]
    pub fn set_dir(&mut self, i: usize, d: DVec3) {
        self.x[i] = d.x;
        self.y[i] = d.y;
        self.z[i] = d.z;
    }

    /// Ray of lane `i`.
    #[inline]
    #[must_use]
    pub fn ray(&self, i: usize) -> Ray {
        Ray::new(self.origin, self.dir(i))
    }

    /// A box containing the directions below `len`: the declared one, else their bounds
    /// (`f64::min`: NaN components are ignored; `lo = inf, hi = -inf` when empty).
    #[inline(always)]
    #[must_use]
    pub fn dir_box(&self) -> DirBox {
        if let Some(b) = self.bounds {
            debug_assert!(
                (0..self.len).all(|i| {
                    let d = self.dir(i);
                    !(d.cmplt(b.lo).any() || d.cmpgt(b.hi).any())
                }),
                "a direction lies outside the declared bounds"
            );
            return b;
        }
        masked_box(&self.x, &self.y, &self.z, &below(self.len))
    }

    /// Whether every lane below `len` is set in `mask`.
    #[inline]
    #[must_use]
    pub fn all(&self, mask: &LaneMask) -> bool {
        all_below(mask, self.len)
    }
}

/// The box of every direction of `bundles` below each one's length (NaN components
/// ignored, as [`RayBundle::dir_box`]), or `None` when they do not all share one origin (bit
/// for bit) or there are none. Lane-wise across the bundles in SIMD, then one reduction.
#[must_use]
pub fn common_dir_box(bundles: &[RayBundle]) -> Option<(DVec3, DirBox)> {
    let origin = bundles.first()?.origin;
    let same = |o: DVec3| o.to_array().map(f64::to_bits) == origin.to_array().map(f64::to_bits);
    if !bundles.iter().all(|b| same(b.origin)) {
        return None;
    }
    let mut lo = [[f64::INFINITY; LANES]; 3];
    let mut hi = [[f64::NEG_INFINITY; LANES]; 3];
    widen(bundles, &mut lo, &mut hi);
    let keep = [true; LANES];
    let (lx, _) = masked_min_max(&lo[0], &keep);
    let (ly, _) = masked_min_max(&lo[1], &keep);
    let (lz, _) = masked_min_max(&lo[2], &keep);
    let (_, hx) = masked_min_max(&hi[0], &keep);
    let (_, hy) = masked_min_max(&hi[1], &keep);
    let (_, hz) = masked_min_max(&hi[2], &keep);
    Some((
        origin,
        DirBox::new(DVec3::new(lx, ly, lz), DVec3::new(hx, hy, hz)),
    ))
}

crate::simd_dispatch!(
    /// [`widen_lanes`] compiled for the widest SIMD the CPU has.
    fn widen(bundles: &[RayBundle], lo: &mut Lanes3, hi: &mut Lanes3) => widen_lanes
);

/// Lane-wise `lo = min(lo, d)`, `hi = max(hi, d)` over every bundle's rays below its length
/// (one call for all: a call per bundle cost more than its lanes).
#[inline(always)]
fn widen_lanes(bundles: &[RayBundle], lo: &mut Lanes3, hi: &mut Lanes3) {
    // Full bundles (all but a tile's last, at most) fold every lane into local
    // accumulators, which stay in registers; through the callers' arrays, each bundle's
    // masked stores were reloaded by the next.
    let (mut l, mut h) = (*lo, *hi);
    for b in bundles {
        let d = [&b.x, &b.y, &b.z];
        if b.len == LANES {
            for axis in 0..3 {
                for k in 0..LANES {
                    l[axis][k] = l[axis][k].min(d[axis][k]);
                    h[axis][k] = h[axis][k].max(d[axis][k]);
                }
            }
            continue;
        }
        for axis in 0..3 {
            for k in 0..LANES {
                let inside = k < b.len;
                l[axis][k] = if inside {
                    l[axis][k].min(d[axis][k])
                } else {
                    l[axis][k]
                };
                h[axis][k] = if inside {
                    h[axis][k].max(d[axis][k])
                } else {
                    h[axis][k]
                };
            }
        }
    }
    (*lo, *hi) = (l, h);
}

/// Calls `f(k, lanes with key k)` for each distinct `key` among the set lanes of `lanes`, in
/// order of first appearance (a bundle's hits mostly share one table, primitive or texture:
/// one call then).
#[inline]
pub fn for_each_group(lanes: &LaneMask, key: &[u32; LANES], mut f: impl FnMut(u32, &LaneMask)) {
    // As bits: finding the next group is a count of trailing zeros, not a scan of flags.
    let mut left = lane_bits(lanes);
    while left != 0 {
        let k = key[left.trailing_zeros() as usize];
        let mut same = 0u32;
        for (l, &x) in key.iter().enumerate() {
            same |= u32::from(x == k) << l;
        }
        let these = left & same;
        left &= !same;
        let mut mask = [false; LANES];
        for (l, m) in mask.iter_mut().enumerate() {
            *m = these >> l & 1 != 0;
        }
        f(k, &mask);
    }
}

/// The first set lane of `mask`, if any (a count of trailing zeros, not a scan of flags).
#[inline]
#[must_use]
pub fn first_set(mask: &LaneMask) -> Option<usize> {
    let bits = lane_bits(mask);
    (bits != 0).then(|| bits.trailing_zeros() as usize)
}

/// The flags of `mask` as the low bits of an integer (lane `l` in bit `l`).
#[inline(always)]
fn lane_bits(mask: &LaneMask) -> u32 {
    const { assert!(LANES == 16) };
    // Eight flags (bytes of 0 or 1) at a time: the product sums each byte's bit into the
    // top byte at its lane's place, and no two terms carry into each other.
    let pack = |bytes: [u8; 8]| {
        (u64::from_le_bytes(bytes).wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32
    };
    let b = mask.map(u8::from);
    let (lo, hi) = b.split_at(8);
    pack(lo.try_into().expect("8 flags")) | pack(hi.try_into().expect("8 flags")) << 8
}

/// Up to [`LANES`] rays with their own origins (the shadow rays of one pixel's samples toward
/// one point light), origins and directions stored as structures of arrays.
#[derive(Clone, Debug)]
pub struct RayPacket {
    /// Origin components by lane.
    pub ox: [f64; LANES],
    /// See `ox`.
    pub oy: [f64; LANES],
    /// See `ox`.
    pub oz: [f64; LANES],
    /// Direction components by lane.
    pub x: [f64; LANES],
    /// See `x`.
    pub y: [f64; LANES],
    /// See `x`.
    pub z: [f64; LANES],
    len: usize,
}

impl RayPacket {
    /// A packet of `len` rays whose origins and directions the caller writes (all lanes
    /// start as zero).
    #[inline]
    #[must_use]
    pub fn new(len: usize) -> Self {
        debug_assert!(len <= LANES, "at most {LANES} rays per packet");
        Self {
            ox: [0.0; LANES],
            oy: [0.0; LANES],
            oz: [0.0; LANES],
            x: [0.0; LANES],
            y: [0.0; LANES],
            z: [0.0; LANES],
            len: len.min(LANES),
        }
    }

    /// Reuses the packet for `len` rays (the lanes keep their rays until set).
    #[inline]
    pub fn reset(&mut self, len: usize) {
        debug_assert!(len <= LANES, "at most {LANES} rays per packet");
        self.len = len.min(LANES);
    }

    /// Becomes the bundle's rays (its origin in every lane).
    #[inline]
    pub fn set_from_bundle(&mut self, b: &RayBundle) {
        self.ox = [b.origin.x; LANES];
        self.oy = [b.origin.y; LANES];
        self.oz = [b.origin.z; LANES];
        (self.x, self.y, self.z) = (b.x, b.y, b.z);
        self.len = b.len();
    }

    /// A packet from a list of rays (at most [`LANES`]).
    #[must_use]
    pub fn from_rays(rays: &[Ray]) -> Self {
        let mut p = Self::new(rays.len());
        for (l, r) in rays.iter().take(LANES).enumerate() {
            p.set_ray(l, r);
        }
        p
    }

    /// Rays in the packet.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// No rays.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sets lane `l`.
    #[inline]
    pub fn set_ray(&mut self, l: usize, r: &Ray) {
        (self.ox[l], self.oy[l], self.oz[l]) = (r.origin.x, r.origin.y, r.origin.z);
        (self.x[l], self.y[l], self.z[l]) = (r.dir.x, r.dir.y, r.dir.z);
    }

    /// Origin of lane `l`.
    #[inline]
    #[must_use]
    pub fn origin(&self, l: usize) -> DVec3 {
        DVec3::new(self.ox[l], self.oy[l], self.oz[l])
    }

    /// Direction of lane `l`.
    #[inline]
    #[must_use]
    pub fn dir(&self, l: usize) -> DVec3 {
        DVec3::new(self.x[l], self.y[l], self.z[l])
    }

    /// Ray of lane `l`.
    #[inline]
    #[must_use]
    pub fn ray(&self, l: usize) -> Ray {
        Ray::new(self.origin(l), self.dir(l))
    }

    /// Whether every lane below `len` is set in `mask`.
    #[inline]
    #[must_use]
    pub fn all(&self, mask: &LaneMask) -> bool {
        all_below(mask, self.len)
    }

    /// Boxes of the origins and of the points `origin + t_end dir` of the lanes below `len`
    /// not set in `settled` (`f64::min`: NaN components are ignored; empty boxes are
    /// `inf..-inf`).
    #[inline(always)]
    #[must_use]
    pub fn segment_boxes(&self, t_end: f64, settled: &LaneMask) -> (DirBox, DirBox) {
        let mut keep = [false; LANES];
        let mut ex = [0.0; LANES];
        let mut ey = [0.0; LANES];
        let mut ez = [0.0; LANES];
        for l in 0..LANES {
            keep[l] = (l < self.len) & !settled[l];
            ex[l] = self.ox[l] + t_end * self.x[l];
            ey[l] = self.oy[l] + t_end * self.y[l];
            ez[l] = self.oz[l] + t_end * self.z[l];
        }
        (
            masked_box(&self.ox, &self.oy, &self.oz, &keep),
            masked_box(&ex, &ey, &ez, &keep),
        )
    }
}

/// Whether any flag of `mask` is set (one integer test).
#[inline]
#[must_use]
pub fn any_set(mask: &LaneMask) -> bool {
    u128::from_le_bytes(mask.map(u8::from)) != 0
}

/// Whether the first `len` flags of `mask` are all set.
#[inline]
#[must_use]
pub fn all_below(mask: &LaneMask, len: usize) -> bool {
    // The 16 flags as the bytes of one integer (`bool` is 0 or 1): no loop, no branch.
    const { assert!(LANES == 16) };
    let v = u128::from_le_bytes(mask.map(u8::from));
    let want = if len == 0 {
        0
    } else {
        u128::from_le_bytes([1; 16]) & (u128::MAX >> (8 * (LANES - len)))
    };
    v & want == want
}

/// The lanes below `len`.
#[inline(always)]
fn below(len: usize) -> LaneMask {
    let mut m = [false; LANES];
    for (l, m) in m.iter_mut().enumerate() {
        *m = l < len;
    }
    m
}

#[inline(always)]
fn masked_box(x: &[f64; LANES], y: &[f64; LANES], z: &[f64; LANES], keep: &LaneMask) -> DirBox {
    let (x0, x1) = masked_min_max(x, keep);
    let (y0, y1) = masked_min_max(y, keep);
    let (z0, z1) = masked_min_max(z, keep);
    DirBox::new(DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1))
}

#[inline(always)]
fn masked_min_max(v: &[f64; LANES], keep: &LaneMask) -> (f64, f64) {
    const { assert!(LANES == 16) };
    let mut lo = [f64::INFINITY; LANES];
    let mut hi = [f64::NEG_INFINITY; LANES];
    for i in 0..LANES {
        let inside = keep[i];
        lo[i] = if inside { v[i] } else { f64::INFINITY };
        hi[i] = if inside { v[i] } else { f64::NEG_INFINITY };
    }
    // A tree of fixed widths (8, 4, 2, 1), each a plain lane loop.
    fold::<8>(&mut lo, &mut hi);
    fold::<4>(&mut lo, &mut hi);
    fold::<2>(&mut lo, &mut hi);
    fold::<1>(&mut lo, &mut hi);
    (lo[0], hi[0])
}

#[inline(always)]
fn fold<const W: usize>(lo: &mut [f64; LANES], hi: &mut [f64; LANES]) {
    for i in 0..W {
        lo[i] = lo[i].min(lo[i + W]);
        hi[i] = hi[i].max(hi[i + W]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_and_first_lanes_as_by_scanning_the_flags() {
        let mut state = 0x9e37_79b9_u64;
        for _ in 0..5000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            let bits = (state >> 20) as u32;
            let mut mask = [false; LANES];
            let mut key = [0u32; LANES];
            for l in 0..LANES {
                mask[l] = bits >> l & 1 != 0;
                // Few distinct keys, so groups have several lanes.
                key[l] = (state >> (l % 8 * 3)) as u32 & 3;
            }
            assert_eq!(first_set(&mask), mask.iter().position(|&m| m));
            // The groups: each key once, in order of first appearance, with its lanes.
            let mut want: Vec<(u32, LaneMask)> = Vec::new();
            for l in (0..LANES).filter(|&l| mask[l]) {
                match want.iter_mut().find(|(k, _)| *k == key[l]) {
                    Some((_, m)) => m[l] = true,
                    None => {
                        let mut m = [false; LANES];
                        m[l] = true;
                        want.push((key[l], m));
                    }
                }
            }
            let mut got = Vec::new();
            for_each_group(&mask, &key, |k, these| got.push((k, *these)));
            assert_eq!(got, want);
        }
    }

    #[test]
    fn common_dir_box_needs_one_origin_bit_for_bit_and_bounds_every_ray() {
        let o = DVec3::new(1.0, 0.0, -2.0);
        let dirs: Vec<DVec3> = (0..LANES + 5)
            .map(|i| DVec3::new(i as f64 + 1.0, 2.0 + i as f64 * 0.5, -(i as f64) - 1.0))
            .collect();
        let a = RayBundle::from_dirs(o, &dirs[..LANES]);
        let b = RayBundle::from_dirs(o, &dirs[LANES..]);
        let (origin, bx) = common_dir_box(&[a.clone(), b.clone()]).expect("one origin");
        assert_eq!(origin, o);
        let lo = dirs.iter().fold(DVec3::INFINITY, |m, d| m.min(*d));
        let hi = dirs.iter().fold(DVec3::NEG_INFINITY, |m, d| m.max(*d));
        assert_eq!(
            (bx.lo, bx.hi),
            (lo, hi),
            "lanes past a bundle's length left out"
        );
        let mut other = b.clone();
        other.origin.y = -0.0; // equal as a number, not as bits
        assert!(common_dir_box(&[a.clone(), other]).is_none());
        let mut nan = b;
        nan.origin.x = f64::NAN;
        assert!(common_dir_box(&[a, nan]).is_none());
        assert!(common_dir_box(&[]).is_none());
    }

    #[test]
    fn all_looks_at_the_lanes_below_len_only() {
        for len in 0..=LANES {
            let b = RayBundle::new(DVec3::ZERO, len);
            for lane in 0..LANES {
                let mut mask = [true; LANES];
                mask[lane] = false;
                assert_eq!(b.all(&mask), lane >= len, "len {len} lane {lane}");
            }
            assert!(b.all(&[true; LANES]));
            assert_eq!(b.all(&[false; LANES]), len == 0);
        }
    }

    #[test]
    fn dir_bounds_cover_the_rays_below_len_only() {
        let dirs: Vec<DVec3> = (0..LANES)
            .map(|i| DVec3::new(i as f64, -(i as f64), (i as f64 - 5.0).abs()))
            .collect();
        for len in 1..=LANES {
            let mut b = RayBundle::from_dirs(DVec3::ZERO, &dirs);
            b.reset(DVec3::ZERO, len);
            let bx = b.dir_box();
            let mut want = (dirs[0], dirs[0]);
            for d in &dirs[1..len] {
                want = (want.0.min(*d), want.1.max(*d));
            }
            assert_eq!((bx.lo, bx.hi), want, "len {len}");
        }
        let bx = RayBundle::new(DVec3::ZERO, 0).dir_box();
        assert_eq!((bx.lo, bx.hi), (DVec3::INFINITY, DVec3::NEG_INFINITY));
    }
}
