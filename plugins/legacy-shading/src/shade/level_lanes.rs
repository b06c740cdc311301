//! The SIMD lane loops of one shading level of the lane path ([`super::pixel_lanes`]): the
//! shadow rays toward a point light, the Lambert sums, and each lane's colour and reflected
//! ray. Each does [`Shader::light_sample`](super::Shader)'s, [`super::shadow_ray`]'s and
//! [`Shader::secondary`](super::Shader)'s IEEE operations in their order, branch-free, so the
//! lanes equal the per-sample path bit for bit.

use raystage_core::float::offset_ray_origin_lanes;

use crate::materials::MaterialColumns;
use raystage_core::{
    BundleHits, DVec3, DirBox, LANES, LaneMask, Lanes3, RayBundle, RayPacket, Rgb, SurfaceLanes,
};

/// The shadow rays of one level's hits toward one point light.
pub(super) struct ShadowLanes {
    /// The rays (lanes not in `cast` hold filler).
    pub(super) packet: RayPacket,
    /// Lanes that cast a ray (lit, and the light on the viewer's side).
    pub(super) cast: LaneMask,
    /// `shading_n . to_light`.
    pub(super) dot: [f64; LANES],
    /// `light - p`.
    pub(super) to_light: Lanes3,
}

impl ShadowLanes {
    pub(super) fn new() -> Self {
        Self {
            packet: RayPacket::new(LANES),
            cast: [false; LANES],
            dot: [0.0; LANES],
            to_light: [[0.0; LANES]; 3],
        }
    }
}

#[inline(always)]
fn v(a: &Lanes3, l: usize) -> DVec3 {
    DVec3::new(a[0][l], a[1][l], a[2][l])
}

raystage_core::simd_dispatch!(
    /// [`shadow_rays_lanes`] compiled for the widest SIMD the CPU has.
    pub(super) fn shadow_rays(
        s: &SurfaceLanes,
        rays: &RayPacket,
        lit: &LaneMask,
        target: DVec3,
        out: &mut ShadowLanes,
    ) => shadow_rays_lanes
);

/// [`super::shadow_ray`] on every lane: the rays from the `lit` hits `s` (seen along the
/// rays' directions) to `target`.
#[inline(always)]
fn shadow_rays_lanes(
    s: &SurfaceLanes,
    rays: &RayPacket,
    lit: &LaneMask,
    target: DVec3,
    out: &mut ShadowLanes,
) {
    for l in 0..LANES {
        let (p, n) = (v(&s.p, l), v(&s.n, l));
        let d = DVec3::new(rays.x[l], rays.y[l], rays.z[l]);
        let to_light = target - p;
        let dot = v(&s.shading_n, l).dot(to_light);
        out.cast[l] = lit[l] & ((dot < 0.0) != (n.dot(d) < 0.0));
        out.dot[l] = dot;
        (out.to_light[0][l], out.to_light[1][l], out.to_light[2][l]) =
            (to_light.x, to_light.y, to_light.z);
        let origin = offset_ray_origin_lanes(p, v(&s.p_error, l), n, to_light);
        let dir = target - origin;
        let pk = &mut out.packet;
        (pk.ox[l], pk.oy[l], pk.oz[l]) = (origin.x, origin.y, origin.z);
        (pk.x[l], pk.y[l], pk.z[l]) = (dir.x, dir.y, dir.z);
    }
}

raystage_core::simd_dispatch!(
    /// [`add_light_lanes`] compiled for the widest SIMD the CPU has.
    pub(super) fn add_light(
        sh: &ShadowLanes,
        blocked: &LaneMask,
        lit: &LaneMask,
        colour: DVec3,
        light: &mut Lanes3,
    ) => add_light_lanes
);

/// `light += colour * lambert` on the `lit` lanes, Lambert 0 where no ray was cast or it was
/// blocked ([`super::lambert`]); `colour` is the light's colour times its intensity.
#[inline(always)]
fn add_light_lanes(
    sh: &ShadowLanes,
    blocked: &LaneMask,
    lit: &LaneMask,
    colour: DVec3,
    light: &mut Lanes3,
) {
    for l in 0..LANES {
        let len = v(&sh.to_light, l).length();
        let lambert = if len > 0.0 && len.is_finite() {
            (sh.dot[l] / len).abs()
        } else {
            0.0
        };
        let val = if sh.cast[l] & !blocked[l] {
            lambert
        } else {
            0.0
        };
        let add = colour * val;
        for (c, light) in light.iter_mut().enumerate() {
            light[l] = if lit[l] { light[l] + add[c] } else { light[l] };
        }
    }
}

/// What the colour loop needs of each lane's material.
pub(super) struct LaneMaterials {
    /// The lane's ray hit something (at this level).
    pub(super) hit: LaneMask,
    /// `reflection < 1`: the surface shows its own colour.
    pub(super) own: LaneMask,
    /// Unlit: lighting 1.
    pub(super) unlit: LaneMask,
    /// The lane's ray reflects on to the next level.
    pub(super) reflects: LaneMask,
    /// Reflection coefficient.
    pub(super) reflection: [f64; LANES],
    /// The own colour is a texture's (lanes in `own` only).
    pub(super) textured: LaneMask,
    /// The texture slot ([`crate::materials::MaterialColumns::NO_TEXTURE`] for none).
    pub(super) texture: [u32; LANES],
}

raystage_core::simd_dispatch!(
    /// [`materials_lanes`] compiled for the widest SIMD the CPU has.
    pub(super) fn materials(
        cols: &MaterialColumns,
        alive: &LaneMask,
        hits: &BundleHits,
        bounce: bool,
        m: &mut LaneMaterials,
        uv: &mut LaneMask,
        own: &mut Lanes3,
    ) => materials_lanes
);

/// Each lane's material values gathered by object id (lanes that hit nothing gather row 0
/// and are masked), and the constant colours of the lanes that show one.
#[inline(always)]
fn materials_lanes(
    cols: &MaterialColumns,
    alive: &LaneMask,
    hits: &BundleHits,
    bounce: bool,
    m: &mut LaneMaterials,
    uv: &mut LaneMask,
    own: &mut Lanes3,
) {
    let last = cols.len() - 1;
    let mut hit = [false; LANES];
    for l in 0..LANES {
        hit[l] = alive[l] & hits.found[l];
    }
    // The common case, every hit lane on one object: its row read once for all lanes (the
    // general case gathers each lane's row).
    let first = hits.object[raystage_core::bundle::first_set(&hit).unwrap_or(0)];
    let mut one = true;
    for l in 0..LANES {
        one &= !hit[l] | (hits.object[l] == first);
    }
    if one {
        let row = MaterialRow::of(cols, (first as usize).min(last));
        for l in 0..LANES {
            row.write(l, hit[l], bounce, m, uv, own);
        }
        return;
    }
    for l in 0..LANES {
        let o = if hit[l] {
            (hits.object[l] as usize).min(last)
        } else {
            0
        };
        MaterialRow::of(cols, o).write(l, hit[l], bounce, m, uv, own);
    }
}

/// One object's material values ([`MaterialColumns`] row).
struct MaterialRow {
    flags: u32,
    reflection: f64,
    texture: u32,
    colour: [f64; 3],
}

impl MaterialRow {
    #[inline(always)]
    fn of(cols: &MaterialColumns, o: usize) -> Self {
        Self {
            flags: cols.flags[o],
            reflection: cols.reflection[o],
            texture: cols.texture[o],
            colour: [cols.color[0][o], cols.color[1][o], cols.color[2][o]],
        }
    }

    /// Lane `l`'s material values from this row (masked by whether the lane `hit`), and its
    /// constant colour where it shows one.
    #[inline(always)]
    fn write(
        &self,
        l: usize,
        hit: bool,
        bounce: bool,
        m: &mut LaneMaterials,
        uv: &mut LaneMask,
        own: &mut Lanes3,
    ) {
        let shows = hit & (self.flags & MaterialColumns::OWN != 0);
        let textured = self.flags & MaterialColumns::TEXTURED != 0;
        m.hit[l] = hit;
        m.own[l] = shows;
        m.unlit[l] = self.flags & MaterialColumns::UNLIT != 0;
        m.reflection[l] = self.reflection;
        m.reflects[l] = hit & bounce & (self.reflection > 0.0);
        m.textured[l] = shows & textured;
        m.texture[l] = self.texture;
        uv[l] = hit & textured;
        for (c, own) in own.iter_mut().enumerate() {
            own[l] = if shows & !textured {
                self.colour[c]
            } else {
                own[l]
            };
        }
    }
}

raystage_core::simd_dispatch!(
    /// [`level_colours_lanes`] compiled for the widest SIMD the CPU has.
    pub(super) fn level_colours(
        m: &LaneMaterials,
        s: &SurfaceLanes,
        own: &Lanes3,
        light: &Lanes3,
        rays: &mut RayPacket,
        colour: &mut Lanes3,
        weight: &mut [f64; LANES],
    ) => level_colours_lanes
);

/// Each lane's colour at this level, `own * lighting` of a hit (0 where it only reflects),
/// the sky `(1 - d.z, 1 - d.z, 1)` of a miss; and for lanes in `m.reflects`, the reflected
/// ray (written over the lane's ray) and its weight `0.75 * reflection`.
#[inline(always)]
fn level_colours_lanes(
    m: &LaneMaterials,
    s: &SurfaceLanes,
    own: &Lanes3,
    light: &Lanes3,
    rays: &mut RayPacket,
    colour: &mut Lanes3,
    weight: &mut [f64; LANES],
) {
    for l in 0..LANES {
        let d = DVec3::new(rays.x[l], rays.y[l], rays.z[l]);
        let lt = if m.unlit[l] { Rgb::ONE } else { v(light, l) };
        let lit_col = v(own, l) * lt;
        let hit_col = if m.own[l] { lit_col } else { Rgb::ZERO };
        let col = if m.hit[l] { hit_col } else { super::sky_of(d) };
        (colour[0][l], colour[1][l], colour[2][l]) = (col.x, col.y, col.z);
        weight[l] = m.reflection[l] * 0.75;
    }
    if !raystage_core::bundle::any_set(&m.reflects) {
        return;
    }
    for l in 0..LANES {
        // The reflection (`Shader::secondary`), computed on every lane, kept on some.
        let d = DVec3::new(rays.x[l], rays.y[l], rays.z[l]);
        let n = v(&s.n, l);
        let r = d - 2.0 * d.dot(n) * n;
        let o = offset_ray_origin_lanes(v(&s.p, l), v(&s.p_error, l), n, r);
        let k = m.reflects[l];
        rays.ox[l] = if k { o.x } else { rays.ox[l] };
        rays.oy[l] = if k { o.y } else { rays.oy[l] };
        rays.oz[l] = if k { o.z } else { rays.oz[l] };
        rays.x[l] = if k { r.x } else { rays.x[l] };
        rays.y[l] = if k { r.y } else { rays.y[l] };
        rays.z[l] = if k { r.z } else { rays.z[l] };
    }
}

/// The box of the hit points `origin + t d` of every bundle's hit lanes, padded by `1e-9`
/// of its magnitude (a shadow ray's origin sits within its hit's error bound of that point;
/// origins outside the box are caught by [`origins_within`]), or `None` without hits.
pub(super) fn hit_point_box(bundles: &[RayBundle], hits: &[BundleHits]) -> Option<DirBox> {
    let mut lo = [[f64::INFINITY; LANES]; 3];
    let mut hi = [[f64::NEG_INFINITY; LANES]; 3];
    widen_points(bundles, hits, &mut lo, &mut hi);
    let fold = |a: &[f64; LANES], min: bool| {
        a.iter()
            .copied()
            .reduce(|x, y| if min { x.min(y) } else { x.max(y) })
            .unwrap_or(f64::NAN)
    };
    let lo = DVec3::new(fold(&lo[0], true), fold(&lo[1], true), fold(&lo[2], true));
    let hi = DVec3::new(
        fold(&hi[0], false),
        fold(&hi[1], false),
        fold(&hi[2], false),
    );
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let pad = 1e-9 * (lo.abs().max(hi.abs()).max_element() + 1e-300);
    Some(DirBox::new(lo - pad, hi + pad))
}

raystage_core::simd_dispatch!(
    /// [`widen_points_lanes`] compiled for the widest SIMD the CPU has.
    fn widen_points(
        bundles: &[RayBundle],
        hits: &[BundleHits],
        lo: &mut Lanes3,
        hi: &mut Lanes3,
    ) => widen_points_lanes
);

/// Lane-wise `lo = min(lo, p)`, `hi = max(hi, p)` over the hit points of every bundle's
/// hit lanes (one call for all bundles).
#[inline(always)]
fn widen_points_lanes(
    bundles: &[RayBundle],
    hits: &[BundleHits],
    lo: &mut Lanes3,
    hi: &mut Lanes3,
) {
    // Local accumulators, every lane folded (a missed lane folds an infinity): no
    // conditional store, so they stay in registers (through the callers' arrays, each
    // bundle's masked stores were reloaded by the next, a store-forwarding stall apiece).
    // One pass: the tile's bundles are read once.
    let (mut l, mut h) = (*lo, *hi);
    for (b, hit) in bundles.iter().zip(hits) {
        let o = [b.origin.x, b.origin.y, b.origin.z];
        let d = [&b.x, &b.y, &b.z];
        for axis in 0..3 {
            for k in 0..LANES {
                let v = o[axis] + d[axis][k] * hit.t[k];
                let (v_lo, v_hi) = if hit.found[k] {
                    (v, v)
                } else {
                    (f64::INFINITY, f64::NEG_INFINITY)
                };
                l[axis][k] = l[axis][k].min(v_lo);
                h[axis][k] = h[axis][k].max(v_hi);
            }
        }
    }
    (*lo, *hi) = (l, h);
}

raystage_core::simd_dispatch!(
    /// [`origins_within_lanes`] compiled for the widest SIMD the CPU has.
    pub(super) fn origins_within(sh: &ShadowLanes, bx: &DirBox) -> bool => origins_within_lanes
);

/// Whether the origin of every cast shadow ray lies in `bx` (NaN: no).
#[inline(always)]
fn origins_within_lanes(sh: &ShadowLanes, bx: &DirBox) -> bool {
    let p = &sh.packet;
    let mut ok = [false; LANES];
    for l in 0..LANES {
        let o = DVec3::new(p.ox[l], p.oy[l], p.oz[l]);
        let inside = (o.x >= bx.lo.x) & (o.y >= bx.lo.y) & (o.z >= bx.lo.z);
        let inside = inside & (o.x <= bx.hi.x) & (o.y <= bx.hi.y) & (o.z <= bx.hi.z);
        ok[l] = inside | !sh.cast[l];
    }
    ok.iter().all(|&x| x)
}
