//! The lane path of shading: a bundle of camera samples together, every level of their
//! bounces as one packet. Each level's hits are lit by one shadow-ray packet per point light;
//! where the scene only reflects, the reflected rays of a level are cast as one packet
//! ([`SceneGeometry::closest_packet`]) and shaded as the next level, and each sample's colour
//! is put together from its levels exactly as the per-sample recursion adds them up.

use raystage_core::sampler::PixelSampler;
use raystage_core::{BundleHits, DVec3, LANES, LaneHits, RayBundle, RayPacket, Rgb, SurfaceHit};

use super::{
    LazySampler, RAY_BUDGET, SHADOW_T_MAX, SampleCursor, SampleOut, SampleState, Shader, lambert,
    shadow_ray, sky_of, spawn,
};
use crate::Counters;
use crate::tables::Material;

/// Deepest recursion whose bounces go level by level in lanes (each level keeps its colours
/// and weights until the sample is put together); deeper scenes bounce sample by sample.
pub(super) const MAX_LANE_LEVELS: u32 = 32;

/// One level's colours and reflection weights, by lane.
#[derive(Clone)]
struct Level {
    /// The level's own colour: `texture * lighting` of a hit, the sky of a miss.
    colour: [Rgb; LANES],
    /// `0.75 * reflection` where the lane's ray reflects on to the next level.
    weight: [f64; LANES],
}

/// Per-lane buffers of [`Shader::shade_lanes`], made once per tile: clearing them for every
/// bundle filled the store buffer.
pub(super) struct LaneScratch {
    surf: [SurfaceHit; LANES],
    /// Own colour and lighting of the lanes that have them (read only there).
    own: [Rgb; LANES],
    light: [Rgb; LANES],
    shadow: RayPacket,
    dot: [f64; LANES],
    to_light: [DVec3; LANES],
    /// The current level's rays and their hits.
    rays: RayPacket,
    hits: BundleHits,
    lane_hits: LaneHits,
    levels: Vec<Level>,
}

impl LaneScratch {
    pub(super) fn new() -> Self {
        Self {
            surf: [SurfaceHit::default(); LANES],
            own: [Rgb::ZERO; LANES],
            light: [Rgb::ZERO; LANES],
            shadow: RayPacket::new(0),
            dot: [0.0; LANES],
            to_light: [DVec3::ZERO; LANES],
            rays: RayPacket::new(0),
            hits: BundleHits::default(),
            lane_hits: LaneHits::default(),
            levels: Vec::new(),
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

    /// Whether bounces go level by level in lanes: reflection is all that follows a hit (no
    /// refraction, no occlusion), the recursion is at most [`MAX_LANE_LEVELS`] (far below
    /// [`RAY_BUDGET`], so no sample runs out of rays), and no query is counted.
    fn bounces_in_lanes(&self) -> bool {
        !(self.features.refraction || self.features.occlusion || self.detailed)
            && self.settings.recursion <= MAX_LANE_LEVELS
    }

    /// The samples of one bundle of camera rays (their pixels' samplers in `pixels`, lane 0
    /// at `cursor`, which advances past the bundle), as per-sample [`Shader::shade_hit`]
    /// would shade them. Requires [`Shader::point_lights_only`]. Each sample's colour and
    /// validity are pushed to `out`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn shade_lanes(
        &self,
        bundle: &RayBundle,
        hits: &BundleHits,
        pixels: &[PixelSampler],
        cursor: &mut SampleCursor,
        want_direct: bool,
        counters: &mut Counters,
        scratch: &mut LaneScratch,
        out: &mut SampleOut,
    ) {
        debug_assert!(self.point_lights_only());
        let n = bundle.len();
        let recursion = self.settings.recursion;
        let in_lanes = self.bounces_in_lanes();
        let levels = if in_lanes { recursion as usize + 1 } else { 1 };
        if scratch.levels.len() < levels {
            let zero = Level {
                colour: [Rgb::ZERO; LANES],
                weight: [0.0; LANES],
            };
            scratch.levels.resize(levels, zero);
        }
        scratch.rays.set_from_bundle(bundle);
        scratch.hits.clone_from(hits);
        // Lanes with a ray at the current level, and the level each lane's sample ends on.
        let mut alive = [false; LANES];
        alive[..n].fill(true);
        let mut last = [0usize; LANES];
        // The deepest level at which each lane hit something.
        let mut deepest = [0u32; LANES];
        // Light samples of each sample (for the capture's per-pixel count).
        let mut taken = [0u64; LANES];
        // The primary level's materials and lighting, for the per-sample bounces.
        let mut primary: [Option<&Material>; LANES] = [None; LANES];
        let mut primary_light = [Rgb::ZERO; LANES];
        let mut primary_dirs = [DVec3::ZERO; LANES];
        let mut level = 0usize;
        loop {
            let mut lit = [false; LANES];
            let mat = self.level_surfaces(&alive, &mut lit, counters, scratch);
            self.level_lighting(&lit, counters, scratch);
            let LaneScratch {
                surf,
                own,
                light,
                rays,
                levels: store,
                ..
            } = scratch;
            let mut reflects = [false; LANES];
            for l in 0..n {
                if !alive[l] {
                    continue;
                }
                last[l] = level;
                let d = rays.dir(l);
                let Some(m) = mat[l] else {
                    store[level].colour[l] = sky_of(d);
                    continue;
                };
                deepest[l] = level as u32;
                if lit[l] {
                    taken[l] += self.lights.len() as u64;
                }
                let mut col = Rgb::ZERO;
                if m.surface.reflection < 1.0 {
                    let lt = if m.surface.unlit { Rgb::ONE } else { light[l] };
                    col = own[l] * lt;
                }
                store[level].colour[l] = col;
                if level == 0 {
                    (primary[l], primary_light[l], primary_dirs[l]) = (Some(m), light[l], d);
                }
                if in_lanes && (level as u32) < recursion && m.surface.reflection > 0.0 {
                    let s = &surf[l];
                    let r = d - 2.0 * d.dot(s.n) * s.n;
                    // In place: lane `l`'s ray at this level is needed no more.
                    rays.set_ray(l, &spawn(s, r));
                    store[level].weight[l] = m.surface.reflection * 0.75;
                    reflects[l] = true;
                    counters.reflection_rays += 1;
                }
            }
            if !in_lanes || !raystage_core::bundle::any_set(&reflects) {
                break;
            }
            self.geometry.closest_packet(
                &scratch.rays,
                f64::INFINITY,
                &reflects,
                &mut scratch.hits,
                &mut scratch.lane_hits,
            );
            alive = reflects;
            level += 1;
        }
        // Each sample in order: its levels put together from the deepest up (the per-sample
        // recursion's `col += cast(reflected) * weight`), or its bounces sample by sample.
        for l in 0..n {
            let c = out.slot();
            let (i, s) = cursor.next();
            let Some(m) = primary[l] else {
                // The sky needs no sample state.
                *c = scratch.levels[0].colour[l];
                out.finish(0, None, 0, counters);
                continue;
            };
            let direct = (want_direct && s == 0).then(|| {
                if m.surface.unlit {
                    Rgb::ONE
                } else {
                    primary_light[l]
                }
            });
            let direct = direct.filter(|_| m.surface.reflection < 1.0);
            if in_lanes {
                let mut col = scratch.levels[last[l]].colour[l];
                for k in (0..last[l]).rev() {
                    let level = &scratch.levels[k];
                    col = level.colour[l] + col * level.weight[l];
                }
                *c = col;
                out.finish(deepest[l], direct, taken[l], counters);
                continue;
            }
            let before = counters.light_samples;
            let mut st = SampleState {
                rng: LazySampler::Pending(pixels[i], s),
                occlusion_calls: 0,
                counters,
                deepest: 0,
                direct: None,
                want_direct: false,
                rays_left: RAY_BUDGET,
            };
            let col = scratch.levels[0].colour[l];
            *c = self.secondary(
                primary_dirs[l],
                &scratch.surf[l],
                m,
                recursion,
                col,
                &mut st,
            );
            let deepest = st.deepest;
            let bounces = counters.light_samples - before;
            out.finish(deepest, direct, taken[l] + bounces, counters);
        }
    }

    /// The surfaces of the `alive` lanes' hits at the current level, their own colours, and
    /// which need lighting (`lit`); returns each lane's material (`None`: a miss).
    fn level_surfaces(
        &self,
        alive: &[bool; LANES],
        lit: &mut [bool; LANES],
        counters: &mut Counters,
        scratch: &mut LaneScratch,
    ) -> [Option<&Material>; LANES] {
        let mut mat: [Option<&Material>; LANES] = [None; LANES];
        let mut uv = [false; LANES];
        let mut found = [false; LANES];
        let hits = &scratch.hits;
        for l in 0..LANES {
            found[l] = alive[l] & hits.found[l];
            if found[l] {
                let m = &self.shading.materials[hits.object[l] as usize];
                uv[l] = m.texture.is_some();
                mat[l] = Some(m);
            }
        }
        self.geometry
            .surface_packet(&scratch.rays, hits, &found, &uv, &mut scratch.surf);
        for l in 0..LANES {
            if let Some(m) = mat[l]
                && m.surface.reflection < 1.0
            {
                scratch.own[l] = self.own_colour(m, &scratch.surf[l], counters);
                lit[l] = !m.surface.unlit;
            }
        }
        mat
    }

    /// The lighting of the `lit` lanes into `scratch.light`: [`Shader::light_sample`]'s
    /// values light by light, each light's shadow rays tested as one packet.
    fn level_lighting(
        &self,
        lit: &[bool; LANES],
        counters: &mut Counters,
        scratch: &mut LaneScratch,
    ) {
        if !raystage_core::bundle::any_set(lit) {
            return;
        }
        let LaneScratch {
            surf,
            light,
            shadow,
            dot,
            to_light,
            rays,
            ..
        } = scratch;
        for l in 0..LANES {
            if lit[l] {
                light[l] = self.settings.ambient;
            }
        }
        // Lanes that cast nothing keep stale rays: they are inactive.
        shadow.reset(LANES);
        for li in self.lights {
            let mut cast = [false; LANES];
            for l in 0..LANES {
                if !lit[l] {
                    continue;
                }
                counters.light_samples += 1;
                let ray;
                (to_light[l], dot[l], ray) = shadow_ray(&surf[l], rays.dir(l), li.position);
                if let Some(ray) = ray {
                    shadow.set_ray(l, &ray);
                    cast[l] = true;
                    counters.shadow_rays += 1;
                }
            }
            let blocked = self.geometry.occluded_packet(shadow, SHADOW_T_MAX, &cast);
            for l in 0..LANES {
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
}
