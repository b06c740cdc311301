//! The lane path of shading: a pixel's samples together, their primary hits lit by one
//! shadow-ray packet per point light, the rest sample by sample as [`Shader::shade_hit`].

use raystage_core::sampler::PixelSampler;
use raystage_core::{BundleHits, DVec3, LANES, RayBundle, RayPacket, Rgb, SurfaceHit};

use super::{
    LazySampler, RAY_BUDGET, SHADOW_T_MAX, SampleOut, SampleState, Shader, lambert, shadow_ray,
    sky_of,
};
use crate::Counters;
use crate::tables::Material;

/// Per-lane buffers of [`Shader::shade_lanes`], made once per tile: clearing them for every
/// pixel filled the store buffer.
pub(super) struct LaneScratch {
    pub(super) surf: [SurfaceHit; LANES],
    /// Own colour and lighting of the lanes that have them (read only there).
    pub(super) own: [Rgb; LANES],
    pub(super) light: [Rgb; LANES],
    pub(super) packet: RayPacket,
    pub(super) dot: [f64; LANES],
    pub(super) to_light: [DVec3; LANES],
}

impl LaneScratch {
    pub(super) fn new() -> Self {
        Self {
            surf: [SurfaceHit::default(); LANES],
            own: [Rgb::ZERO; LANES],
            light: [Rgb::ZERO; LANES],
            packet: RayPacket::new(0),
            dot: [0.0; LANES],
            to_light: [DVec3::ZERO; LANES],
        }
    }
}

impl Shader<'_> {
    /// Whether every light is lit by one shadow ray to its centre (no soft shadows, not
    /// forced): lighting then draws no random numbers, so a pixel's primary hits can be lit
    /// together ([`Shader::shade_lanes`]).
    pub(super) fn point_lights_only(&self) -> bool {
        !(self.features.soft_shadows || self.features.forced_light_samples)
    }

    /// The samples of one bundle of camera rays (their pixels' samplers in `pixels`, lane 0
    /// at `cursor`, which advances past the bundle), as per-sample [`Shader::shade_hit`] would shade
    /// them, with the primary hits' shadow rays to each point light tested as one packet
    /// ([`SceneGeometry::occluded_packet`]). Requires [`Shader::point_lights_only`]. Each
    /// sample's colour and validity are pushed to `out`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn shade_lanes(
        &self,
        rays: &RayBundle,
        hits: &BundleHits,
        pixels: &[PixelSampler],
        cursor: &mut super::SampleCursor,
        want_direct: bool,
        counters: &mut Counters,
        scratch: &mut LaneScratch,
        out: &mut SampleOut,
    ) {
        debug_assert!(self.point_lights_only());
        let n = rays.len();
        let recursion = self.settings.recursion;
        // Primary surfaces, their own colours, and which need lighting.
        let mut mat: [Option<&Material>; LANES] = [None; LANES];
        let LaneScratch {
            surf,
            own,
            light,
            packet,
            dot,
            to_light,
        } = scratch;
        let mut lit = [false; LANES];
        let mut uv = [false; LANES];
        // Directions kept apart: rebuilt from the lanes for each use, they went through
        // memory in pieces just before being read whole (a stall per sample).
        let mut dirs = [DVec3::ZERO; LANES];
        for l in 0..n {
            dirs[l] = rays.dir(l);
            if hits.found[l] {
                let m = &self.shading.materials[hits.object[l] as usize];
                uv[l] = m.texture.is_some();
                mat[l] = Some(m);
            }
        }
        self.geometry
            .surface_bundle(rays, hits, &hits.found, &uv, surf);
        for l in 0..n {
            if let Some(m) = mat[l]
                && m.surface.reflection < 1.0
            {
                own[l] = self.own_colour(m, &surf[l], counters);
                lit[l] = !m.surface.unlit;
            }
        }
        // Lighting, light by light: [`Shader::light_sample`]'s values, one packet per light.
        if lit.iter().any(|&x| x) {
            for l in 0..n {
                if lit[l] {
                    light[l] = self.settings.ambient;
                }
            }
            // Lanes that cast nothing keep stale rays: they are inactive.
            packet.reset(n);
            for li in self.lights {
                let mut cast = [false; LANES];
                for l in 0..n {
                    if !lit[l] {
                        continue;
                    }
                    counters.light_samples += 1;
                    let ray;
                    (to_light[l], dot[l], ray) = shadow_ray(&surf[l], dirs[l], li.position);
                    if let Some(ray) = ray {
                        packet.set_ray(l, &ray);
                        cast[l] = true;
                        counters.shadow_rays += 1;
                    }
                }
                let blocked = self.geometry.occluded_packet(packet, SHADOW_T_MAX, &cast);
                for l in 0..n {
                    if lit[l] {
                        let v = if cast[l] && !blocked[l] {
                            lambert(dot[l], to_light[l])
                        } else {
                            0.0
                        };
                        light[l] += li.color * li.intensity * v;
                    }
                }
            }
        }
        // The rest, sample by sample in order.
        for l in 0..n {
            let c = out.slot();
            let (i, s) = cursor.next();
            let Some(m) = mat[l] else {
                // The sky needs no sample state.
                *c = sky_of(dirs[l]);
                out.finish(0, None, 0, counters);
                continue;
            };
            let before = counters.light_samples;
            let mut st = SampleState {
                rng: LazySampler::Pending(pixels[i], s),
                occlusion_calls: 0,
                counters,
                deepest: 0,
                direct: None,
                want_direct: want_direct && s == 0,
                rays_left: RAY_BUDGET,
            };
            let mut col = Rgb::ZERO;
            if m.surface.reflection < 1.0 {
                let lt = if m.surface.unlit { Rgb::ONE } else { light[l] };
                if st.want_direct {
                    st.direct = Some(lt);
                }
                col = own[l] * lt;
            }
            *c = self.secondary(dirs[l], &surf[l], m, recursion, col, &mut st);
            let (deepest, direct) = (st.deepest, st.direct);
            // The primary hit's light samples (one per light), and those of its bounces.
            let taken = if lit[l] { self.lights.len() as u64 } else { 0 };
            let taken = taken + counters.light_samples - before;
            out.finish(deepest, direct, taken, counters);
        }
    }
}
