//! The lane path of shading: a bundle of camera samples together, every level of their
//! bounces as one packet. Each level's hits are lit by one shadow-ray packet per point light;
//! where the scene only reflects, the reflected rays of a level are cast as one packet
//! ([`SceneGeometry::closest_packet`]) and shaded as the next level, and each sample's colour
//! is put together from its levels exactly as the per-sample recursion adds them up.

use raystage_core::sampler::PixelSampler;
use raystage_core::{
    BundleHits, DVec3, DirBox, LANES, LaneHits, LaneMask, Lanes3, Ray, RayBundle, RayPacket, Rgb,
    SurfaceLanes,
};

use super::level_lanes::{
    LaneMaterials, ShadowLanes, add_light, hit_point_box, level_colours, materials, origins_within,
    shadow_rays,
};
use super::{LazySampler, RAY_BUDGET, SHADOW_T_MAX, SampleCursor, SampleOut, SampleState, Shader};
use raystage_engine::{Counters, TableCull};

/// Deepest recursion whose bounces go level by level in lanes (each level keeps its colours
/// and weights until the sample is put together); deeper scenes bounce sample by sample.
pub(super) const MAX_LANE_LEVELS: u32 = 32;

/// One level's colours and reflection weights, by lane.
#[derive(Clone)]
struct Level {
    /// The level's own colour: `texture * lighting` of a hit, the sky of a miss.
    colour: Lanes3,
    /// `0.75 * reflection` where the lane's ray reflects on to the next level.
    weight: [f64; LANES],
}

/// Per-lane buffers of [`Shader::shade_lanes`], made once per tile: clearing them for every
/// bundle filled the store buffer.
pub(crate) struct LaneScratch {
    surf: SurfaceLanes,
    /// Own colour and lighting of the lanes that have them (read only there).
    own: Lanes3,
    light: Lanes3,
    shadow: ShadowLanes,
    /// The current level's rays and their hits.
    rays: RayPacket,
    hits: BundleHits,
    lane_hits: LaneHits,
    levels: Vec<Level>,
    /// The box of the tile's primary hit points and, per light, the tables its shadow
    /// rays from there all miss ([`LaneScratch::set_tile`]).
    tile_points: Option<DirBox>,
    light_culls: Vec<TableCull>,
    /// The current level's material values.
    mats: LaneMaterials,
    /// The primary level's hits, lighting and directions, for the per-sample bounces and
    /// the capture (set only where read).
    primary_hit: LaneMask,
    primary_obj: [u32; LANES],
    primary_light: Lanes3,
    primary_dirs: Lanes3,
}

impl Default for LaneScratch {
    fn default() -> Self {
        Self::new()
    }
}

// The scratch is overwritten per tile (`set_tile`): nothing to clear between tiles.
impl raystage_pipeline::ItemBuffer for LaneScratch {
    fn clear(&mut self) {}
}

impl LaneScratch {
    pub(super) fn new() -> Self {
        Self {
            surf: SurfaceLanes::default(),
            own: [[0.0; LANES]; 3],
            light: [[0.0; LANES]; 3],
            shadow: ShadowLanes::new(),
            rays: RayPacket::new(0),
            hits: BundleHits::default(),
            lane_hits: LaneHits::default(),
            levels: Vec::new(),
            tile_points: None,
            light_culls: Vec::new(),
            mats: LaneMaterials {
                hit: [false; LANES],
                own: [false; LANES],
                unlit: [false; LANES],
                reflects: [false; LANES],
                reflection: [0.0; LANES],
                textured: [false; LANES],
                texture: [0; LANES],
            },
            primary_hit: [false; LANES],
            primary_obj: [0; LANES],
            primary_light: [[0.0; LANES]; 3],
            primary_dirs: [[0.0; LANES]; 3],
        }
    }

    /// Culls for the primary shadow rays of a tile (camera `bundles` with their `hits`): the
    /// shape tables that miss every segment from the box of the hit points to each light.
    pub(super) fn set_tile(
        &mut self,
        shader: &Shader<'_>,
        bundles: &[RayBundle],
        hits: &[BundleHits],
    ) {
        self.tile_points = hit_point_box(bundles, hits);
        self.light_culls.clear();
        if let Some(points) = &self.tile_points {
            for li in shader.lights {
                let at = DirBox::new(li.position, li.position);
                self.light_culls
                    .push(shader.geometry.segment_cull(points, &at));
            }
        }
    }
}

/// The legacy sky of every lane's direction ([`super::sky_of`]).
fn sky_lanes(bundle: &RayBundle, col: &mut Lanes3) {
    for l in 0..LANES {
        let c = super::sky_of(bundle.dir(l));
        (col[0][l], col[1][l], col[2][l]) = (c.x, c.y, c.z);
    }
}

/// Lane `l`'s colour `c_0 + w_0 (c_1 + w_1 (... c_last))` over its levels `0..=last[l]`,
/// innermost first, as the recursion adds them up.
fn combine_levels(levels: &[Level], last: &[usize; LANES], col: &mut Lanes3) {
    for (k, level) in levels.iter().enumerate().rev() {
        for l in 0..LANES {
            for (c, col) in col.iter_mut().enumerate() {
                let here = level.colour[c][l];
                col[l] = if k == last[l] {
                    here
                } else if k < last[l] {
                    here + col[l] * level.weight[l]
                } else {
                    col[l]
                };
            }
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
    pub(super) fn bounces_in_lanes(&self) -> bool {
        !(self.features.refraction || self.features.occlusion || self.detailed)
            && self.settings.recursion <= MAX_LANE_LEVELS
    }

    /// The samples of one bundle of camera rays (their pixels' samplers in `pixels`, lane 0
    /// at `cursor`, which advances past the bundle), as per-sample [`Shader::shade_hit`]
    /// would shade them. Requires [`Shader::point_lights_only`]. Each sample's colour and
    /// validity are pushed to `out`.
    #[allow(clippy::too_many_arguments)]
    // Inlined into the tile's lane loop (`lane_bundles`, compiled for AVX2), so its own lane
    // loops are compiled wide too.
    #[inline(always)]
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
        if !raystage_core::bundle::any_set(&hits.found) && !out.capturing() {
            // All sky (a third of a typical frame): nothing else to do.
            let mut col = [[0.0; LANES]; 3];
            sky_lanes(bundle, &mut col);
            out.push_lanes(&col, n, counters);
            cursor.skip(n);
            return;
        }
        let recursion = self.settings.recursion;
        let in_lanes = self.bounces_in_lanes();
        let levels = if in_lanes { recursion as usize + 1 } else { 1 };
        if scratch.levels.len() < levels {
            let zero = Level {
                colour: [[0.0; LANES]; 3],
                weight: [0.0; LANES],
            };
            scratch.levels.resize(levels, zero);
        }
        scratch.rays.set_from_bundle(bundle);
        // Lanes with a ray at the current level, and the level each lane's sample ends on.
        let mut alive = [true; LANES];
        if n < LANES {
            // A partial bundle (a tile's last, when spp is no multiple of 16): a full one
            // takes one constant store (the fill was a `memset` call, whose byte stores the
            // lane loops then reloaded as vectors).
            alive[n..].fill(false);
        }
        let mut last = [0usize; LANES];
        // The deepest level at which each lane hit something.
        let mut deepest = [0u32; LANES];
        // Light samples of each sample (for the capture's per-pixel count).
        let mut taken = [0u64; LANES];
        let mut level = 0usize;
        loop {
            // The camera rays' hits are read where they are; later levels' are the scratch's.
            let level_hits = (level == 0).then_some(hits);
            self.level_materials(&alive, level, in_lanes, level_hits, counters, scratch);
            let m = &scratch.mats;
            let reflects = m.reflects;
            let mut lit = [false; LANES];
            for l in 0..LANES {
                lit[l] = m.own[l] & !m.unlit[l];
            }
            if level > 0 {
                for l in 0..LANES {
                    last[l] = if alive[l] { level } else { last[l] };
                }
            }
            // Only the capture reads each sample's deepest level and light samples.
            if out.capturing() {
                let lights = self.lights.len() as u64;
                for l in 0..LANES {
                    deepest[l] = if m.hit[l] { level as u32 } else { deepest[l] };
                    taken[l] += if lit[l] { lights } else { 0 };
                }
            }
            self.level_lighting(&lit, level == 0, counters, scratch);
            if level == 0 && (!in_lanes || out.capturing()) {
                scratch.primary_hit = scratch.mats.hit;
                scratch.primary_obj = hits.object;
                scratch.primary_light = scratch.light;
                let r = &scratch.rays;
                scratch.primary_dirs = [r.x, r.y, r.z];
            }
            let LaneScratch {
                surf,
                own,
                light,
                rays,
                levels: store,
                mats,
                ..
            } = scratch;
            let Level { colour, weight } = &mut store[level];
            level_colours(mats, surf, own, light, rays, colour, weight);
            if !raystage_core::bundle::any_set(&reflects) {
                break;
            }
            counters.reflection_rays += reflects.iter().filter(|&&r| r).count() as u64;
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
        // Each sample's levels put together from the deepest up (the per-sample recursion's
        // `col += cast(reflected) * weight`), lane by lane.
        let mut col = [[0.0; LANES]; 3];
        if in_lanes {
            if level == 0 && !out.capturing() {
                // Nothing reflected: each sample is its one level's colour.
                out.push_lanes(&scratch.levels[0].colour, n, counters);
                cursor.skip(n);
                return;
            }
            combine_levels(&scratch.levels[..=level], &last, &mut col);
            if !out.capturing() {
                out.push_lanes(&col, n, counters);
                cursor.skip(n);
                return;
            }
        }
        // Sample by sample in order: with their capture records, or their bounces one by one.
        for l in 0..n {
            let c = out.slot();
            let (i, s) = cursor.next();
            let at = |k: usize| {
                let c = &scratch.levels[k].colour;
                Rgb::new(c[0][l], c[1][l], c[2][l])
            };
            let v = |a: &Lanes3| Rgb::new(a[0][l], a[1][l], a[2][l]);
            let mat = scratch.primary_hit[l]
                .then(|| &self.shading.materials[scratch.primary_obj[l] as usize]);
            let Some(m) = mat else {
                // The sky needs no sample state.
                *c = at(0);
                out.finish(0, None, 0, counters);
                continue;
            };
            let direct = (want_direct && s == 0 && m.surface.reflection < 1.0).then(|| {
                if m.surface.unlit {
                    Rgb::ONE
                } else {
                    v(&scratch.primary_light)
                }
            });
            if in_lanes {
                *c = Rgb::new(col[0][l], col[1][l], col[2][l]);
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
            let surf = scratch.surf.get(l);
            // Only the direction is read (the origin is never used by the bounces).
            let ray = Ray::new(DVec3::ZERO, v(&scratch.primary_dirs));
            *c = self.secondary(&ray, &surf, m, recursion, at(0), &mut st);
            let deepest = st.deepest;
            let bounces = counters.light_samples - before;
            out.finish(deepest, direct, taken[l] + bounces, counters);
        }
    }

    /// What the colour loop needs of the materials of the `alive` lanes' hits at `level`
    /// (`hits`, else the scratch's),
    /// their surfaces (texture coordinates where the texture reads them), and their own
    /// colours: their texture's (one call per texture the lanes use,
    /// [`Texture::eval_lanes`]), else their constant colour.
    #[inline(always)]
    fn level_materials(
        &self,
        alive: &LaneMask,
        level: usize,
        in_lanes: bool,
        hits: Option<&BundleHits>,
        counters: &mut Counters,
        scratch: &mut LaneScratch,
    ) {
        let mut uv = [false; LANES];
        let bounce = in_lanes && (level as u32) < self.settings.recursion;
        let hits = hits.unwrap_or(&scratch.hits);
        materials(
            &self.shading.columns,
            alive,
            hits,
            bounce,
            &mut scratch.mats,
            &mut uv,
            &mut scratch.own,
        );
        let m = &scratch.mats;
        self.geometry
            .surface_packet(&scratch.rays, hits, &m.hit, &uv, &mut scratch.surf);
        let (surf, own) = (&scratch.surf, &mut scratch.own);
        raystage_core::bundle::for_each_group(&m.textured, &m.texture, |t, these| {
            counters.texture_lookups += these.iter().filter(|&&x| x).count() as u64;
            self.shading.textures[t as usize].eval_lanes(surf, these, own);
        });
    }

    /// The lighting of the `lit` lanes into `scratch.light`: [`Shader::light_sample`]'s
    /// values light by light, each light's shadow rays tested as one packet.
    #[inline(always)]
    fn level_lighting(
        &self,
        lit: &LaneMask,
        primary: bool,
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
            rays,
            tile_points,
            light_culls,
            ..
        } = scratch;
        // Every lane starts at the ambient term: only the lit lanes' lighting is read.
        let ambient = self.settings.ambient;
        for (c, light) in light.iter_mut().enumerate() {
            *light = [ambient[c]; LANES];
        }
        let lit_count = lit.iter().filter(|&&x| x).count() as u64;
        for (i, li) in self.lights.iter().enumerate() {
            shadow_rays(surf, rays, lit, li.position, shadow);
            counters.light_samples += lit_count;
            counters.shadow_rays += shadow.cast.iter().filter(|&&x| x).count() as u64;
            // The tile's cull holds for primary shadow rays that start in its box of points.
            let cull = match tile_points {
                Some(points) if primary && origins_within(shadow, points) => light_culls[i],
                _ => TableCull::NONE,
            };
            let blocked = self.geometry.occluded_packet_culled(
                &shadow.packet,
                SHADOW_T_MAX,
                &shadow.cast,
                cull,
            );
            add_light(shadow, &blocked, lit, li.color * li.intensity, light);
        }
    }
}
